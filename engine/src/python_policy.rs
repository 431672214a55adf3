//! Python bindings of [`crate::policy`]: the observation, batched policy
//! runs and the native vector of games (validation lives in Python).

use crate::policy::{clock_period, observe, run_policies, PolicySpec, VecGame, OBS_CLIP, OBS_DIM};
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
    m.add("OBS_DIM", OBS_DIM)?;
    m.add("OBS_CLIP", OBS_CLIP)?;
    Ok(())
}
