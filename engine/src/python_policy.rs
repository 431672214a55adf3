//! Python bindings of [`crate::policy`]: the observation, batched policy
//! runs and the native vector of games (validation lives in Python).

use crate::policy::{
    clock_period, learned_n_params, observe, run_pilots, run_policies, Net, Pilot, PolicySpec,
    RunStart, VecGame, FEATURES, OBS_CLIP, OBS_DIM,
};
use crate::python::{lane_width, NativeGame};
use crate::python_boundary::{guarded, interruptible};
use crate::rollout::default_threads;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

fn state_of(bodies: &PyReadonlyArray2<'_, f64>) -> PyResult<[[f64; 6]; 12]> {
    let a = bodies.as_array();
    if a.shape() != [12, 6] {
        return Err(PyValueError::new_err(format!(
            "bodies must have shape (12, 6), got {:?}",
            a.shape()
        )));
    }
    let mut s = [[0.0; 6]; 12];
    for (i, row) in s.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = a[[i, j]];
        }
    }
    Ok(s)
}

/// The observation (float64, length OBS_DIM) of a (12, 6) bodies array at
/// update `updates`, with a clock of `period` updates.
#[pyfunction]
fn observe_bodies<'py>(
    py: Python<'py>,
    bodies: PyReadonlyArray2<'py, f64>,
    updates: u32,
    period: f64,
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let s = state_of(&bodies)?;
    let mut out = [0.0; OBS_DIM];
    observe(&s, updates, period, &mut out);
    Ok(out.to_vec().into_pyarray(py))
}

/// Parameters of a policy with `hidden` tanh units (0: linear).
#[pyfunction]
fn policy_n_params(hidden: usize) -> usize {
    PolicySpec {
        hidden,
        decision_interval: 1,
    }
    .n_params()
}

/// The clock period (updates) encoded by a clock gene.
#[pyfunction]
fn policy_clock_period(gene: f64) -> f64 {
    clock_period(gene)
}

type PolicyOutput<'py> = crate::python::OutcomesAnd<'py, PyArray2<u8>>;

/// Runs one policy per row of `params` from spawn, in native threads with the
/// GIL released. Returns (outcome codes: 0 fallen, 1 finished, 2 timeout; end
/// updates; distances; game seconds; (n, max_updates) masks held, or None).
#[pyfunction]
#[pyo3(signature = (params, hidden, max_updates, decision_interval, record_masks, threads=None))]
fn run_policy_batch<'py>(
    py: Python<'py>,
    params: PyReadonlyArray2<'py, f64>,
    hidden: usize,
    max_updates: usize,
    decision_interval: usize,
    record_masks: bool,
    threads: Option<usize>,
) -> PyResult<PolicyOutput<'py>> {
    let spec = PolicySpec {
        hidden,
        decision_interval: decision_interval.max(1),
    };
    let a = params.as_array();
    if a.ncols() != spec.n_params() {
        return Err(PyValueError::new_err(format!(
            "a policy with {hidden} hidden units has {} parameters, got rows of {}",
            spec.n_params(),
            a.ncols()
        )));
    }
    let n = a.nrows();
    let flat: Vec<f64> = a.iter().copied().collect();
    let threads = threads.unwrap_or_else(default_threads);
    let mut masks: Option<Vec<u8>> = record_masks.then(|| vec![0u8; n * max_updates]);
    let results = interruptible(py, n.saturating_mul(max_updates), || {
        run_policies(spec, &flat, max_updates, threads, masks.as_deref_mut())
    })?;
    let (status, updates, distance, seconds) = crate::python::outcome_arrays(py, &results);
    let masks = match masks {
        Some(m) => Some(
            Array2::from_shape_vec((n, max_updates), m)
                .map_err(|e| PyValueError::new_err(e.to_string()))?
                .into_pyarray(py),
        ),
        None => None,
    };
    Ok((status, updates, distance, seconds, masks))
}

/// Parameters of a learned policy with these hidden layer sizes.
#[pyfunction]
fn learned_policy_n_params(hidden: Vec<usize>) -> usize {
    learned_n_params(&hidden)
}

/// The learned policy's features (float64, length FEATURES) of a game, with a
/// clock of `period` updates.
#[pyfunction]
fn learned_features<'py>(
    py: Python<'py>,
    game: PyRef<'py, NativeGame>,
    period: f64,
) -> Bound<'py, PyArray1<f64>> {
    let mut x = [0.0; FEATURES];
    crate::policy::features(&game.game, period, &mut x);
    x.to_vec().into_pyarray(py)
}

/// The key mask a learned policy (`params`, `hidden` layers, clock of
/// `period` updates) presses in a game's state: the engine's own decision.
#[pyfunction]
fn learned_policy_act(
    params: PyReadonlyArray1<'_, f64>,
    hidden: Vec<usize>,
    period: f64,
    game: PyRef<'_, NativeGame>,
) -> PyResult<u8> {
    let p = params.as_slice()?;
    if p.len() != learned_n_params(&hidden) {
        return Err(PyValueError::new_err(format!(
            "a policy with hidden layers {hidden:?} has {} parameters, got {}",
            learned_n_params(&hidden),
            p.len()
        )));
    }
    let mut x = [0.0; FEATURES];
    crate::policy::features(&game.game, period, &mut x);
    Ok(crate::policy::mask_of_logits(
        &Net::new(&hidden, p).logits(&x),
    ))
}

/// One run's recorded course: (masks held, (k, FEATURES) features at its k
/// decisions, their updates, the masks wanted there).
type CourseArrays<'py> = (
    Bound<'py, PyArray1<u8>>,
    Bound<'py, PyArray2<f64>>,
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<u8>>,
);

type PilotOutput<'py> = crate::python::OutcomesAnd<'py, pyo3::types::PyList>;

/// Runs pilots from start games (see `policy::learned`). Pilot `p` is row
/// `p` of `params` (a network with `hidden` layers), or schedule
/// `p - params.nrows()`, or, with `controllers`, first the evolved controllers
/// of those rows and then the schedules. Run `i` copies `games[game_index[i]]`, presses
/// `forced[i]` (when given), then follows pilot `pilot_index[i]` (for at most
/// `limits[i]` updates from its start, when given), each key
/// change late by one update with probability `delay_prob` (generator seed
/// `delay_seed[i]`), until its game ends or reaches `max_updates` updates.
/// Returns (outcome codes, end updates, distances, game seconds, the
/// courses with `record`, else None). Validation lives in Python.
#[pyfunction]
#[pyo3(signature = (params, hidden, interval, period, schedules, games, pilot_index, game_index, forced, delay_seed, delay_prob, max_updates, record, threads=None, lanes=None, controllers=None, controller_hidden=0, controller_interval=3, limits=None))]
#[allow(clippy::too_many_arguments)]
fn run_pilot_batch<'py>(
    py: Python<'py>,
    params: PyReadonlyArray2<'py, f64>,
    hidden: Vec<usize>,
    interval: usize,
    period: f64,
    schedules: Vec<PyReadonlyArray1<'py, u8>>,
    games: Vec<PyRef<'py, NativeGame>>,
    pilot_index: Vec<usize>,
    game_index: Vec<usize>,
    forced: Option<Vec<PyReadonlyArray1<'py, u8>>>,
    delay_seed: Vec<u64>,
    delay_prob: f64,
    max_updates: usize,
    record: bool,
    threads: Option<usize>,
    lanes: Option<usize>,
    controllers: Option<PyReadonlyArray2<'py, f64>>,
    controller_hidden: usize,
    controller_interval: usize,
    limits: Option<Vec<usize>>,
) -> PyResult<PilotOutput<'py>> {
    let lanes = lane_width(lanes)?;
    let spec = PolicySpec {
        hidden: controller_hidden,
        decision_interval: controller_interval.max(1),
    };
    let ctrl: Vec<f64> = match &controllers {
        Some(c) => {
            let c = c.as_array();
            if c.nrows() > 0 && c.ncols() != spec.n_params() {
                return Err(PyValueError::new_err(format!(
                    "a controller with {controller_hidden} hidden units has {} parameters, got rows of {}",
                    spec.n_params(),
                    c.ncols()
                )));
            }
            c.iter().copied().collect()
        }
        None => Vec::new(),
    };
    let n_ctrl = ctrl.len() / spec.n_params();
    let a = params.as_array();
    let n_nets = a.nrows();
    if n_nets > 0 && a.ncols() != learned_n_params(&hidden) {
        return Err(PyValueError::new_err(format!(
            "a policy with hidden layers {hidden:?} has {} parameters, got rows of {}",
            learned_n_params(&hidden),
            a.ncols()
        )));
    }
    let flat: Vec<f64> = a.iter().copied().collect();
    let sched: Vec<Vec<u8>> = schedules
        .iter()
        .map(|s| s.as_array().iter().copied().collect())
        .collect();
    let forced: Vec<Vec<u8>> = match forced {
        Some(f) => f
            .iter()
            .map(|k| k.as_array().iter().copied().collect())
            .collect(),
        None => vec![Vec::new(); pilot_index.len()],
    };
    let n = pilot_index.len();
    let limits = limits.unwrap_or_else(|| vec![usize::MAX; n]);
    if game_index.len() != n || delay_seed.len() != n || forced.len() != n || limits.len() != n {
        return Err(PyValueError::new_err(
            "pilot_index, game_index, forced and delay_seed need one entry per run",
        ));
    }
    let n_pilots = n_nets + n_ctrl + sched.len();
    if pilot_index.iter().any(|&p| p >= n_pilots) || game_index.iter().any(|&g| g >= games.len()) {
        return Err(PyValueError::new_err(
            "a pilot or game index is out of range",
        ));
    }
    let np = learned_n_params(&hidden);
    let mut pilots: Vec<Pilot<'_>> = (0..n_nets)
        .map(|p| Pilot::Net {
            net: Net::new(&hidden, &flat[p * np..(p + 1) * np]),
            interval: interval.max(1),
            period,
        })
        .collect();
    let cp = spec.n_params();
    pilots.extend((0..n_ctrl).map(|c| {
        Pilot::Controller(crate::policy::Policy::new(
            spec,
            &ctrl[c * cp..(c + 1) * cp],
        ))
    }));
    pilots.extend(sched.iter().map(|s| Pilot::Schedule(s)));
    let start_games: Vec<crate::qwop::Game> = games.iter().map(|g| g.game.clone()).collect();
    let starts: Vec<RunStart<'_>> = (0..n)
        .map(|i| RunStart {
            pilot: pilot_index[i],
            game: game_index[i],
            forced: &forced[i],
            delay_seed: delay_seed[i],
            limit: limits[i],
        })
        .collect();
    let threads = threads.unwrap_or_else(default_threads);
    let results = interruptible(py, n.saturating_mul(max_updates), || {
        run_pilots(
            &pilots,
            &start_games,
            &starts,
            max_updates,
            delay_prob,
            record,
            (threads, lanes),
            (interval.max(1), period),
        )
    })?;
    let plain: Vec<crate::run::RunResult> = results.iter().map(|(r, _)| *r).collect();
    let (status, updates, distance, seconds) = crate::python::outcome_arrays(py, &plain);
    let courses = if record {
        let mut items: Vec<CourseArrays<'py>> = Vec::with_capacity(n);
        for (_, c) in results {
            let k = c.decided_at.len();
            let feats = Array2::from_shape_vec((k, FEATURES), c.features)
                .map_err(|e| PyValueError::new_err(e.to_string()))?;
            items.push((
                c.masks.into_pyarray(py),
                feats.into_pyarray(py),
                c.decided_at.into_pyarray(py),
                c.wanted.into_pyarray(py),
            ));
        }
        Some(pyo3::types::PyList::new(py, items)?)
    } else {
        None
    };
    Ok((status, updates, distance, seconds, courses))
}

/// Many QWOP games stepped with one call.
#[pyclass(name = "NativeVecGame", module = "totter._engine")]
struct NativeVecGame {
    inner: VecGame,
}

#[pymethods]
impl NativeVecGame {
    #[new]
    fn new(n: usize) -> Self {
        NativeVecGame {
            inner: VecGame::new(n),
        }
    }

    fn __len__(&self) -> usize {
        self.inner.games.len()
    }

    /// Puts the games where `which` is true back at spawn.
    fn reset(&mut self, which: PyReadonlyArray1<'_, bool>) -> PyResult<()> {
        let w = which.as_slice()?;
        if w.len() != self.inner.games.len() {
            return Err(PyValueError::new_err("one reset flag per game"));
        }
        for (i, &r) in w.iter().enumerate() {
            if r {
                self.inner.reset(i);
            }
        }
        Ok(())
    }

    /// Steps game `i` for up to `counts[i]` updates holding `masks[i]`,
    /// stopping early at the end of a game (0: not stepped), in native
    /// threads with the GIL released. Returns the updates each game ran.
    #[pyo3(signature = (masks, counts, threads=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        masks: PyReadonlyArray1<'py, u8>,
        counts: PyReadonlyArray1<'py, u32>,
        threads: Option<usize>,
    ) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let n = self.inner.games.len();
        let m = masks.as_slice()?.to_vec();
        let c = counts.as_slice()?.to_vec();
        if m.len() != n || c.len() != n {
            return Err(PyValueError::new_err(format!(
                "expected {n} masks and {n} update counts, got {} and {}",
                m.len(),
                c.len()
            )));
        }
        if m.iter().any(|&x| x > 15) {
            return Err(PyValueError::new_err("key masks must be in 0-15"));
        }
        let threads = threads.unwrap_or_else(default_threads);
        let inner = &mut self.inner;
        let ran = guarded(py, || inner.step(&m, &c, threads))?;
        Ok(ran.into_pyarray(py))
    }

    /// (n, OBS_DIM) float64 observations with a clock of `period` updates.
    fn observe<'py>(&self, py: Python<'py>, period: f64) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.inner.games.len();
        let mut out = vec![0.0; n * OBS_DIM];
        self.inner.observe_all(period, &mut out);
        Ok(Array2::from_shape_vec((n, OBS_DIM), out)
            .map_err(|e| PyValueError::new_err(e.to_string()))?
            .into_pyarray(py))
    }

    /// (12, 6) float64 bodies of game `i`.
    fn bodies<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let g = self
            .inner
            .games
            .get(i)
            .ok_or_else(|| PyValueError::new_err(format!("no game {i}")))?;
        let s = g.state();
        Ok(Array2::from_shape_fn((12, 6), |(a, b)| s[a][b]).into_pyarray(py))
    }

    /// Torso x (world units) of every game.
    fn torso_x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.inner.games.iter().map(|g| g.state()[0][0]).collect();
        v.into_pyarray(py)
    }

    /// The game's score (metres) of every game.
    fn score<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.inner.games.iter().map(|g| g.score).collect();
        v.into_pyarray(py)
    }

    /// The game's timer of every game.
    fn game_seconds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let v: Vec<f64> = self.inner.games.iter().map(|g| g.score_time).collect();
        v.into_pyarray(py)
    }

    /// Update counter of every game.
    fn updates<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        let v: Vec<u32> = self.inner.games.iter().map(|g| g.updates).collect();
        v.into_pyarray(py)
    }

    /// Per game: 0 running, 1 fallen, 2 finished.
    fn status<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        let v: Vec<u8> = self.inner.games.iter().map(|g| g.status() as u8).collect();
        v.into_pyarray(py)
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeVecGame>()?;
    m.add_function(wrap_pyfunction!(observe_bodies, m)?)?;
    m.add_function(wrap_pyfunction!(policy_n_params, m)?)?;
    m.add_function(wrap_pyfunction!(policy_clock_period, m)?)?;
    m.add_function(wrap_pyfunction!(run_policy_batch, m)?)?;
    m.add_function(wrap_pyfunction!(run_pilot_batch, m)?)?;
    m.add_function(wrap_pyfunction!(learned_policy_n_params, m)?)?;
    m.add_function(wrap_pyfunction!(learned_features, m)?)?;
    m.add_function(wrap_pyfunction!(learned_policy_act, m)?)?;
    m.add("LEARNED_FEATURES", FEATURES)?;
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("OBS_CLIP", OBS_CLIP)?;
    Ok(())
}
