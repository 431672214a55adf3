//! The Python bindings (`totter._engine`): games, batches, continuations, the
//! prefix cache and the engine's facts. Their arguments are checked in
//! `totter.game` before they get here; the checks left here guard the calls
//! that come another way (the controllers and the vector environment call the
//! engine directly) and turn each into a `ValueError` naming the problem.

use crate::continuation::{continue_many_in_lanes, Row, FEATURES_PER_ROW};
use crate::lockstep::{default_lanes, LANE_WIDTHS};
use crate::prefix::{PrefixCache, PrefixCacheConfig};
use crate::python_boundary::{guarded, interruptible, WATCHED_UPDATES};
use crate::qwop::{part_half_extents, Game, GAME_VERSION, PART_NAMES};
use crate::rollout::{default_threads, run_many_in_lanes, Batch};
use crate::run::{spawn_game_after, RunResult};
use crate::snapshot;
use numpy::ndarray::{Array2, Array3, Array4};
use numpy::{
    IntoPyArray, PyArray1, PyArray2, PyArray3, PyArray4, PyReadonlyArray1, PyReadonlyArray2,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyBytes;
use std::sync::{Arc, Mutex};

/// One QWOP game, stepped update by update.
#[pyclass(name = "NativeGame", module = "totter._engine")]
pub(crate) struct NativeGame {
    pub(crate) game: Game,
}

#[pymethods]
impl NativeGame {
    /// A fresh game whose first click came `pre_click_updates` updates after
    /// the runner appeared (0: before any update, as the reference runs).
    #[new]
    #[pyo3(signature = (pre_click_updates=0))]
    fn new(pre_click_updates: u32) -> Self {
        NativeGame {
            game: spawn_game_after(pre_click_updates),
        }
    }

    /// Back to the spawn state of a fresh page load, with `pre_click_updates`
    /// updates before the first click.
    #[pyo3(signature = (pre_click_updates=0))]
    fn reset(&mut self, pre_click_updates: u32) {
        self.game = spawn_game_after(pre_click_updates);
    }

    /// Runs `n` updates with the key mask `mask`, in slices between which
    /// Python's signal handlers run (so Ctrl-C stops a long call).
    fn step(&mut self, py: Python<'_>, mask: u8, n: usize) -> PyResult<()> {
        let mut left = n;
        while left > 0 {
            let now = left.min(WATCHED_UPDATES);
            let game = &mut self.game;
            guarded(py, || {
                for _ in 0..now {
                    game.update(mask);
                }
            })?;
            left -= now;
            if left > 0 {
                py.check_signals()?;
            }
        }
        Ok(())
    }

    /// (12, 6) float64: x, y, angle, vx, vy, omega of each part.
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let s = self.game.state();
        let a = Array2::from_shape_fn((12, 6), |(i, j)| s[i][j]);
        a.into_pyarray(py)
    }

    #[getter]
    fn fallen(&self) -> bool {
        self.game.fallen
    }
    #[getter]
    fn finished(&self) -> bool {
        self.game.finished
    }
    #[getter]
    fn ended(&self) -> bool {
        self.game.ended
    }
    #[getter]
    fn jumped(&self) -> bool {
        self.game.jumped
    }
    #[getter]
    fn score(&self) -> f64 {
        self.game.score
    }
    #[getter]
    fn score_time(&self) -> f64 {
        self.game.score_time
    }
    #[getter]
    fn updates(&self) -> u32 {
        self.game.updates
    }
    #[getter]
    fn end_update(&self) -> Option<u32> {
        self.game.end_update
    }
    #[getter]
    fn head_torque(&self) -> f64 {
        self.game.head_torque()
    }
    #[getter]
    fn camera_x(&self) -> f64 {
        self.game.cam_x
    }
    /// Centre x of the three floor segments.
    #[getter]
    fn track_x(&self) -> Vec<f64> {
        self.game
            .layout
            .track
            .iter()
            .map(|&i| self.game.world.bodies[i].c.x)
            .collect()
    }
    /// Bit i set = part i is awake.
    #[getter]
    fn awake_mask(&self) -> u32 {
        (0..12)
            .filter(|&p| self.game.part(p).awake)
            .fold(0, |m, p| m | (1 << p))
    }
    /// (2, 6) float64: x, y, angle, vx, vy, omega of the hurdle's base, then
    /// its top.
    #[getter]
    fn hurdle<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let ids = [self.game.layout.hurdle_base, self.game.layout.hurdle_top];
        let a = Array2::from_shape_fn((2, 6), |(i, j)| {
            let b = &self.game.world.bodies[ids[i]];
            [b.c.x, b.c.y, b.a, b.v.x, b.v.y, b.w][j]
        });
        a.into_pyarray(py)
    }

    /// Every world body's state: `[x, y, angle, vx, vy, omega, awake,
    /// sleep time]`, in world order (track segments, back wall, hurdle base,
    /// hurdle top, then the parts in creation order).
    fn world_bodies(&self) -> Vec<[f64; 8]> {
        self.game
            .world
            .bodies
            .iter()
            .map(|b| {
                [
                    b.c.x,
                    b.c.y,
                    b.a,
                    b.v.x,
                    b.v.y,
                    b.w,
                    f64::from(u8::from(b.awake)),
                    b.sleep_time,
                ]
            })
            .collect()
    }

    /// The last island the step solved: world body indices in the order they
    /// were added, contact indices into the touching-contact list in solver
    /// order, and world joint indices in solver order.
    fn island_internals(&self) -> (Vec<usize>, Vec<usize>, Vec<usize>) {
        let w = &self.game.world;
        let (bodies, _, joints) = w.last_island();
        // A contact is known by its body pair (the world holds at most one
        // per pair); indices into the list would be stale, as the step's
        // last broad-phase pass inserts new contacts at its front.
        let touching: Vec<(usize, usize)> = w
            .contacts
            .iter()
            .filter(|c| c.touching)
            .map(|c| (c.a, c.b))
            .collect();
        let contacts = w
            .island
            .constraints
            .iter()
            .map(|cc| {
                touching
                    .iter()
                    .position(|&pair| pair == (cc.a, cc.b))
                    .unwrap_or(usize::MAX)
            })
            .collect();
        (bodies.to_vec(), contacts, joints.to_vec())
    }

    /// Solver internals of the runner's joints (creation order), then the
    /// hurdle's joint, for debugging against the real game's recorded
    /// internals.
    fn joint_internals(&self) -> Vec<std::collections::HashMap<&'static str, Vec<f64>>> {
        self.game
            .layout
            .joints
            .iter()
            .chain(std::iter::once(&self.game.layout.hurdle_joint))
            .map(|&ji| {
                let j = &self.game.world.joints[ji];
                let mut m = std::collections::HashMap::new();
                m.insert("pivotForce", vec![j.pivot_force.x, j.pivot_force.y]);
                m.insert("motorForce", vec![j.motor_force]);
                m.insert("limitForce", vec![j.limit_force]);
                m.insert("limitPositionImpulse", vec![j.limit_position_impulse]);
                m.insert("motorMass", vec![j.motor_mass]);
                m.insert(
                    "pivotMass",
                    vec![
                        j.pivot_mass.c1x,
                        j.pivot_mass.c2x,
                        j.pivot_mass.c1y,
                        j.pivot_mass.c2y,
                    ],
                );
                m.insert("localAnchorA", vec![j.local_anchor_a.x, j.local_anchor_a.y]);
                m.insert("localAnchorB", vec![j.local_anchor_b.x, j.local_anchor_b.y]);
                m.insert("limitState", vec![j.limit_state as u8 as f64]);
                m
            })
            .collect()
    }

    /// Touching contacts in world-list order: (body A index, body B index,
    /// [local point x, y, normal impulse, tangent impulse, key] per point).
    fn contact_internals(&self) -> Vec<(usize, usize, Vec<Vec<f64>>)> {
        self.game
            .world
            .contacts
            .iter()
            .filter(|c| c.touching)
            .map(|c| {
                let pts = (0..c.manifold.count)
                    .map(|k| {
                        let p = &c.manifold.points[k];
                        vec![
                            p.local_point.x,
                            p.local_point.y,
                            p.normal_impulse,
                            p.tangent_impulse,
                            p.key as f64,
                        ]
                    })
                    .collect();
                (c.a, c.b, pts)
            })
            .collect()
    }

    /// The last island's contact constraints: (a, b, count, per point
    /// [rA.x, rA.y, rB.x, rB.y, normalMass, tangentMass, equalizedMass]).
    fn constraint_internals(&self) -> Vec<(usize, usize, usize, Vec<Vec<f64>>)> {
        self.game
            .world
            .island
            .constraints
            .iter()
            .map(|c| {
                let pts = (0..c.count)
                    .map(|k| {
                        let p = &c.points[k];
                        vec![
                            p.ra.x,
                            p.ra.y,
                            p.rb.x,
                            p.rb.y,
                            p.normal_mass,
                            p.tangent_mass,
                            p.equalized_mass,
                        ]
                    })
                    .collect();
                (c.a, c.b, c.count, pts)
            })
            .collect()
    }

    /// Every contact (touching or not) in world-list order: (a, b, creation
    /// sequence number, touching).
    fn contact_list(&self) -> Vec<(usize, usize, u64, bool)> {
        self.game
            .world
            .contacts
            .iter()
            .map(|c| (c.a, c.b, c.seq, c.touching))
            .collect()
    }

    fn copy(&self) -> NativeGame {
        NativeGame {
            game: self.game.clone(),
        }
    }

    /// The whole game as bytes (see `snapshot.rs`): `from_bytes` gives back
    /// the same game, bit for bit.
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = guarded(py, || snapshot::to_bytes(&self.game))?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// The game that `to_bytes` wrote; ValueError naming what is wrong with
    /// bytes that are not one.
    #[staticmethod]
    fn from_bytes(py: Python<'_>, data: &[u8]) -> PyResult<NativeGame> {
        guarded(py, || snapshot::from_bytes(data))?
            .map(|game| NativeGame { game })
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }
}

/// Continuation results: (status codes 0 running, 1 fallen, 2 finished;
/// update counts; scores; timers; final games or None; features or None).
type ContinueOutput<'py> = (
    Bound<'py, PyArray1<u8>>,
    Bound<'py, PyArray1<u32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Option<Vec<NativeGame>>,
    Option<Bound<'py, PyArray3<f64>>>,
);

/// Continues games in native threads with the GIL released: row i copies
/// `starts[start[i]]` and presses `keys[i, :lengths[i]]`, stopping early
/// when the game ends. Validation lives in `totter.game.continue_games`.
#[pyfunction]
#[pyo3(signature = (starts, start, keys, lengths, threads=None, keep=false, features=false, lanes=None))]
#[allow(clippy::too_many_arguments)]
fn continue_games<'py>(
    py: Python<'py>,
    starts: Vec<PyRef<'py, NativeGame>>,
    start: PyReadonlyArray1<'py, i64>,
    keys: PyReadonlyArray2<'py, u8>,
    lengths: PyReadonlyArray1<'py, i64>,
    threads: Option<usize>,
    keep: bool,
    features: bool,
    lanes: Option<usize>,
) -> PyResult<ContinueOutput<'py>> {
    let lanes = lane_width(lanes)?;
    let games: Vec<Game> = starts.iter().map(|g| g.game.clone()).collect();
    let keys = keys.as_array();
    let (n, width) = keys.dim();
    let (start, lengths) = (start.as_slice()?, lengths.as_slice()?);
    if start.len() != n || lengths.len() != n {
        return Err(PyValueError::new_err(
            "start, keys and lengths need one row each",
        ));
    }
    let mut flat: Vec<u8> = Vec::with_capacity(n * width);
    flat.extend(keys.iter());
    let mut rows = Vec::with_capacity(n);
    for i in 0..n {
        let (s, len) = (start[i], lengths[i]);
        if s < 0 || s as usize >= games.len() || len < 0 || len as usize > width {
            return Err(PyValueError::new_err(format!(
                "row {i}: start {s} or length {len} out of range"
            )));
        }
        rows.push(Row {
            start: s as usize,
            keys: &flat[i * width..i * width + len as usize],
        });
    }
    let threads = threads.unwrap_or_else(default_threads);
    let mut feature_buf = features.then(|| vec![0.0; n * FEATURES_PER_ROW]);
    let work: usize = rows.iter().map(|r| r.keys.len()).sum();
    let results = interruptible(py, work, || {
        continue_many_in_lanes(
            &games,
            &rows,
            threads,
            keep,
            feature_buf.as_deref_mut(),
            lanes,
        )
    })?;
    let status: Vec<u8> = results.iter().map(|(c, _)| c.status as u8).collect();
    let updates: Vec<u32> = results.iter().map(|(c, _)| c.updates).collect();
    let score: Vec<f64> = results.iter().map(|(c, _)| c.score).collect();
    let timer: Vec<f64> = results.iter().map(|(c, _)| c.score_time).collect();
    let kept = keep.then(|| {
        results
            .into_iter()
            .map(|(_, g)| NativeGame {
                game: g.expect("kept games are returned"),
            })
            .collect()
    });
    let feats = match feature_buf {
        Some(buf) => Some(
            Array3::from_shape_vec((n, 12, 6), buf)
                .map_err(|e| PyValueError::new_err(e.to_string()))?
                .into_pyarray(py),
        ),
        None => None,
    };
    Ok((
        status.into_pyarray(py),
        updates.into_pyarray(py),
        score.into_pyarray(py),
        timer.into_pyarray(py),
        kept,
        feats,
    ))
}

/// Per-run outcome arrays: codes (0 fallen, 1 finished, 2 timeout), end
/// updates, distances, game seconds.
pub(crate) type OutcomeArrays<'py> = (
    Bound<'py, PyArray1<u8>>,
    Bound<'py, PyArray1<i32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
);

/// The outcome arrays of a batch of runs, in run order.
pub(crate) fn outcome_arrays<'py>(py: Python<'py>, results: &[RunResult]) -> OutcomeArrays<'py> {
    let status: Vec<u8> = results.iter().map(|r| r.outcome as u8).collect();
    let updates: Vec<i32> = results.iter().map(|r| r.updates as i32).collect();
    let distance: Vec<f64> = results.iter().map(|r| r.distance).collect();
    let seconds: Vec<f64> = results.iter().map(|r| r.game_seconds).collect();
    (
        status.into_pyarray(py),
        updates.into_pyarray(py),
        distance.into_pyarray(py),
        seconds.into_pyarray(py),
    )
}

/// A batch's outcome arrays (as `outcome_arrays` makes them) and one more
/// array, of what the batch recorded when asked to.
pub(crate) type OutcomesAnd<'py, Recorded> = (
    Bound<'py, PyArray1<u8>>,
    Bound<'py, PyArray1<i32>>,
    Bound<'py, PyArray1<f64>>,
    Bound<'py, PyArray1<f64>>,
    Option<Bound<'py, Recorded>>,
);

type RolloutOutput<'py> = OutcomesAnd<'py, PyArray4<f64>>;

/// Snapshots of games part-way through their schedules (see `prefix.rs`);
/// `rollout` runs given one start from the longest shared prefix.
#[pyclass(name = "PrefixCache", module = "totter._engine")]
struct PyPrefixCache {
    inner: Arc<Mutex<PrefixCache>>,
}

#[pymethods]
impl PyPrefixCache {
    #[new]
    #[pyo3(signature = (every, horizon, checkpoints, final_max_updates, finals, outcomes))]
    fn new(
        every: usize,
        horizon: usize,
        checkpoints: usize,
        final_max_updates: usize,
        finals: usize,
        outcomes: usize,
    ) -> Self {
        let config = PrefixCacheConfig {
            every,
            horizon,
            checkpoints,
            final_max_updates,
            finals,
            outcomes,
        };
        PyPrefixCache {
            inner: Arc::new(Mutex::new(PrefixCache::new(config))),
        }
    }

    /// (runs that started from a snapshot, updates they skipped, snapshots
    /// held, runs answered from a kept outcome, updates played).
    fn stats(&self) -> (u64, u64, usize, u64, u64) {
        let c = self
            .inner
            .lock()
            .expect("the prefix cache is never poisoned");
        (
            c.hits,
            c.skipped_updates,
            c.len(),
            c.known,
            c.played_updates,
        )
    }

    /// The defaults: (every, horizon, checkpoints, final_max_updates, finals,
    /// outcomes).
    #[staticmethod]
    fn defaults() -> (usize, usize, usize, usize, usize, usize) {
        let d = PrefixCacheConfig::default();
        (
            d.every,
            d.horizon,
            d.checkpoints,
            d.final_max_updates,
            d.finals,
            d.outcomes,
        )
    }
}

/// Runs schedules from spawn in native threads with the GIL released.
/// Returns (outcome codes: 0 fallen, 1 finished, 2 timeout; end updates;
/// distances; game seconds; trace or None). With a `cache` (and no trace)
/// runs start from snapshots of earlier runs with the same effective prefix;
/// the results are the same.
#[pyfunction]
#[pyo3(signature = (schedules, max_updates, looped, trace, threads=None, cache=None, pre_click=vec![0], lanes=None))]
#[allow(clippy::too_many_arguments)]
fn rollout<'py>(
    py: Python<'py>,
    schedules: Vec<PyReadonlyArray1<'py, u8>>,
    max_updates: usize,
    looped: bool,
    trace: bool,
    threads: Option<usize>,
    cache: Option<PyRef<'py, PyPrefixCache>>,
    pre_click: Vec<u32>,
    lanes: Option<usize>,
) -> PyResult<RolloutOutput<'py>> {
    let lanes = lane_width(lanes)?;
    if pre_click.len() != 1 && pre_click.len() != schedules.len() {
        return Err(pyo3::exceptions::PyValueError::new_err(
            "pre_click needs one count, or one per schedule",
        ));
    }
    let cache: Option<Arc<Mutex<PrefixCache>>> = cache.map(|c| Arc::clone(&c.inner));
    let owned: Vec<Vec<u8>> = schedules
        .iter()
        .map(|s| s.as_slice().map(|x| x.to_vec()))
        .collect::<Result<_, _>>()?;
    let n = owned.len();
    let threads = threads.unwrap_or_else(default_threads);
    let per = (max_updates + 1) * 72;
    let mut trace_buf: Option<Vec<f64>> = if trace {
        Some(vec![f64::NAN; n * per])
    } else {
        None
    };
    let results = interruptible(py, n.saturating_mul(max_updates), || {
        let refs: Vec<&[u8]> = owned.iter().map(|v| v.as_slice()).collect();
        let batch = Batch {
            max_updates,
            looped,
            pre_click: &pre_click,
        };
        run_many_in_lanes(
            &refs,
            &batch,
            threads,
            trace_buf.as_deref_mut(),
            cache.as_deref(),
            lanes,
        )
    })?;
    let (status, updates, distance, seconds) = outcome_arrays(py, &results);
    let trace_arr = match trace_buf {
        Some(buf) => {
            let a = Array4::from_shape_vec((n, max_updates + 1, 12, 6), buf)
                .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?;
            Some(a.into_pyarray(py))
        }
        None => None,
    };
    Ok((status, updates, distance, seconds, trace_arr))
}

/// The lane width asked for (`None`: the one that pays here), checked.
pub(crate) fn lane_width(lanes: Option<usize>) -> PyResult<usize> {
    match lanes {
        None => Ok(default_lanes()),
        Some(l) if LANE_WIDTHS.contains(&l) => Ok(l),
        Some(l) => Err(PyValueError::new_err(format!(
            "lanes must be one of {LANE_WIDTHS:?}, got {l}"
        ))),
    }
}

/// The lane width batches use when the caller does not say (1: the scalar
/// path), and every width there is.
#[pyfunction]
fn lane_widths() -> (usize, Vec<usize>) {
    (default_lanes(), LANE_WIDTHS.to_vec())
}

/// The vector units the lane solver uses on this processor: `"avx512"`,
/// `"avx2"` (with FMA) or `"none"` (the portable code; see
/// `TOTTER_VECTOR_UNITS`).
#[pyfunction]
fn lane_solver_units() -> &'static str {
    crate::island_lanes::units_in_use()
}

/// The lock-step driver's counters of this process so far: (lock-step
/// updates, games stepped in them, lanes they had).
#[pyfunction]
fn lane_counters() -> (u64, u64, u64) {
    let c = crate::lockstep::lane_counters();
    (c.steps, c.games, c.lanes)
}

type SinesCosines<'py> = (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>);

/// The engine's sine and cosine (`trig.rs`, the game's `Math.sin` and
/// `Math.cos`) of every angle: (sines, cosines).
#[pyfunction]
fn sin_cos<'py>(
    py: Python<'py>,
    angles: PyReadonlyArray1<'py, f64>,
) -> PyResult<SinesCosines<'py>> {
    let angles = angles.as_array();
    let (mut s, mut c) = (
        Vec::with_capacity(angles.len()),
        Vec::with_capacity(angles.len()),
    );
    py.allow_threads(|| {
        for &x in angles.iter() {
            let (sx, cx) = crate::trig::sin_cos(x);
            s.push(sx);
            c.push(cx);
        }
    });
    Ok((s.into_pyarray(py), c.into_pyarray(py)))
}

#[pymodule]
fn _engine(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<NativeGame>()?;
    m.add_class::<PyPrefixCache>()?;
    m.add_function(wrap_pyfunction!(rollout, m)?)?;
    m.add_function(wrap_pyfunction!(continue_games, m)?)?;
    m.add(
        "EngineError",
        crate::python_boundary::engine_error_type(m.py())?,
    )?;
    m.add_function(wrap_pyfunction!(sin_cos, m)?)?;
    m.add_function(wrap_pyfunction!(lane_widths, m)?)?;
    m.add_function(wrap_pyfunction!(lane_solver_units, m)?)?;
    m.add_function(wrap_pyfunction!(lane_counters, m)?)?;
    m.add("GAME_VERSION", GAME_VERSION)?;
    m.add("SCENE", crate::qwop::scene_facts())?;
    m.add("PART_NAMES", PART_NAMES.to_vec())?;
    m.add("PART_HALF_EXTENTS", part_half_extents().to_vec())?;
    let effective: Vec<u8> = (0..16u8).map(crate::prefix::effective_mask).collect();
    m.add("EFFECTIVE_MASKS", effective)?;
    crate::python_policy::register(m)?;
    Ok(())
}
