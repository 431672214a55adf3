//! Many key schedules at once, across threads. Each run is independent and
//! starts from a copy of the same spawn state, so results do not depend on
//! the number of threads or on which thread ran which schedule.

use crate::interrupt;
use crate::lockstep::{self, LaneRun};
use crate::prefix::{effective_schedule, PrefixCache};
use crate::qwop::Game;
use crate::run::{mask_at, play, spawn_game, spawn_game_after, Outcome, RunResult};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Runs one schedule from spawn until the game ends or `max_updates` pass,
/// the first click coming `pre_click` updates after the runner appeared.
/// `trace`, when given, receives the state after every update (index 0 =
/// spawn), `(max_updates + 1) * 72` values; entries after the end are left
/// as they are (the caller fills them with NaN).
pub fn run_one(
    schedule: &[u8],
    max_updates: usize,
    looped: bool,
    pre_click: u32,
    mut trace: Option<&mut [f64]>,
) -> RunResult {
    let mut game = spawn_game_after(pre_click);
    if let Some(t) = trace.as_deref_mut() {
        write_state(&game, &mut t[0..72]);
    }
    let keys = |u: usize, _: &Game| mask_at(schedule, u, looped);
    let after = |u: usize, game: &Game, _: u8| {
        if let Some(t) = trace.as_deref_mut() {
            let k = u + 1;
            write_state(game, &mut t[k * 72..(k + 1) * 72]);
        }
    };
    play(&mut game, 0, max_updates, keys, after)
}

/// Like [`run_one`] without a trace, but starting from the longest snapshot
/// in `cache` whose effective schedule prefix this schedule shares, and
/// leaving snapshots for later runs. The result is the same bit for bit.
pub fn run_one_cached(
    schedule: &[u8],
    max_updates: usize,
    looped: bool,
    cache: &Mutex<PrefixCache>,
) -> RunResult {
    let (effective, hashes) = effective_schedule(schedule, max_updates, looped);
    let known = cache
        .lock()
        .expect("the prefix cache is never poisoned")
        .known_outcome(&effective, &hashes);
    match known {
        Some(result) => result,
        None => play_cached(schedule, looped, cache, &effective, &hashes).0,
    }
}

/// [`run_one_cached`] played out (kept outcomes are not consulted, but this
/// run's is kept), also returning the game as the run left it.
pub fn run_game_cached(
    schedule: &[u8],
    max_updates: usize,
    looped: bool,
    cache: &Mutex<PrefixCache>,
) -> (RunResult, Game) {
    let (effective, hashes) = effective_schedule(schedule, max_updates, looped);
    play_cached(schedule, looped, cache, &effective, &hashes)
}

/// Plays a schedule whose effective keys up to its limit are `effective`
/// (`hashes` their prefix hashes), from the longest cached start, leaving
/// snapshots and the run's outcome in `cache`.
fn play_cached(
    schedule: &[u8],
    looped: bool,
    cache: &Mutex<PrefixCache>,
    effective: &[u8],
    hashes: &[u64],
) -> (RunResult, Game) {
    let max_updates = effective.len();
    let lock = || cache.lock().expect("the prefix cache is never poisoned");
    let (found, config) = {
        let mut c = lock();
        (c.longest(effective, hashes), c.config())
    };
    let (mut game, start) = found.unwrap_or_else(|| (spawn_game(), 0));
    let keys = |u: usize, _: &Game| mask_at(schedule, u, looped);
    let after = |u: usize, game: &Game, _: u8| {
        let k = u + 1;
        if let Some(is_final) = config.snapshot_at(k, max_updates) {
            if !game.ended {
                lock().insert(effective, hashes, k, game, is_final);
            }
        }
    };
    let result = play(&mut game, start, max_updates, keys, after);
    let mut c = lock();
    c.played_updates += u64::from(result.updates) - start as u64;
    c.insert_outcome(effective, hashes, result);
    drop(c);
    (result, game)
}

fn write_state(game: &Game, out: &mut [f64]) {
    let s = game.state();
    for (p, row) in s.iter().enumerate() {
        out[p * 6..p * 6 + 6].copy_from_slice(row);
    }
}

/// The number of threads to use when the caller does not say.
pub fn default_threads() -> usize {
    std::thread::available_parallelism()
        .map(|n| n.get())
        .unwrap_or(1)
}

/// One job's output slot: its result and, when the caller wants one, its
/// own part of an output buffer.
type Slot<'a, R, T> = (Option<R>, Option<&'a mut [T]>);

/// Runs `n` independent jobs on up to `threads` threads and returns their
/// results in job order. Job `i` gets the `i`-th chunk of `per` values of
/// `outputs`, when given. Threads take jobs one at a time from a shared
/// counter and each job writes only its own slot, so the output is the same
/// for any thread count. Under an interrupt request (see [`crate::interrupt`])
/// no job starts once it is set, and the batch unwinds instead of returning.
pub fn run_parallel<T: Send, R: Send>(
    n: usize,
    threads: usize,
    outputs: Option<&mut [T]>,
    per: usize,
    job: impl Fn(usize, Option<&mut [T]>) -> R + Sync,
) -> Vec<R> {
    let threads = threads.max(1).min(n.max(1));
    let request = interrupt::current();
    let slots: Vec<Mutex<Slot<R, T>>> = match outputs {
        Some(o) => o
            .chunks_mut(per.max(1))
            .take(n)
            .map(|c| Mutex::new((None, Some(c))))
            .collect(),
        None => (0..n).map(|_| Mutex::new((None, None))).collect(),
    };
    if threads == 1 {
        // One thread: run here, without spawning one.
        return slots
            .into_iter()
            .enumerate()
            .map(|(i, m)| {
                if interrupt::requested(&request) {
                    interrupt::stop();
                }
                let mut slot = m.into_inner().expect("a job's slot is never poisoned");
                job(i, slot.1.as_deref_mut())
            })
            .collect();
    }
    let next = AtomicUsize::new(0);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                if i >= n || interrupt::requested(&request) {
                    break;
                }
                let mut slot = slots[i].lock().expect("a job's slot is never poisoned");
                let result = job(i, slot.1.as_deref_mut());
                slot.0 = Some(result);
            });
        }
    });
    if interrupt::requested(&request) {
        interrupt::stop();
    }
    slots
        .into_iter()
        .map(|m| {
            m.into_inner()
                .expect("a job's slot is never poisoned")
                .0
                .expect("every job completes")
        })
        .collect()
}

/// Runs every schedule; `trace`, when given, holds `(max_updates + 1) * 72`
/// values per schedule. `pre_click` gives the updates before the first click,
/// one for all schedules or one per schedule. A `cache` (used only without a
/// trace) lets runs start from snapshots of earlier ones; results are the
/// same. The cache holds games clicked at once, so a run with updates before
/// its click plays without it.
pub fn run_many(
    schedules: &[&[u8]],
    max_updates: usize,
    looped: bool,
    pre_click: &[u32],
    threads: usize,
    trace: Option<&mut [f64]>,
    cache: Option<&Mutex<PrefixCache>>,
) -> Vec<RunResult> {
    let batch = Batch {
        max_updates,
        looped,
        pre_click,
    };
    run_many_in_lanes(schedules, &batch, threads, trace, cache, 1)
}

/// What every schedule of a batch shares: its limit, whether it loops, and
/// the updates before the first click (one for all, or one per schedule).
#[derive(Clone, Copy, Debug)]
pub struct Batch<'a> {
    pub max_updates: usize,
    pub looped: bool,
    pub pre_click: &'a [u32],
}

impl Batch<'_> {
    /// The updates before schedule `i`'s first click.
    fn pre(&self, i: usize) -> u32 {
        self.pre_click[if self.pre_click.len() == 1 { 0 } else { i }]
    }
}

/// [`run_many`] with the schedules played `lanes` at a time in lock-step
/// ([`play_shared`]: every thread's lanes take the next schedule of one
/// shared queue); the same results for any `lanes` (with a
/// cache, a run may find fewer snapshots of the runs played beside it, so
/// the cache's counters may differ, never a result).
pub fn run_many_in_lanes(
    schedules: &[&[u8]],
    batch: &Batch<'_>,
    threads: usize,
    trace: Option<&mut [f64]>,
    cache: Option<&Mutex<PrefixCache>>,
    lanes: usize,
) -> Vec<RunResult> {
    assert!(
        batch.pre_click.len() == 1 || batch.pre_click.len() == schedules.len(),
        "one pre-click count, or one per schedule"
    );
    if lanes <= 1 {
        return run_many_alone(schedules, batch, threads, trace, cache);
    }
    let Batch {
        max_updates,
        looped,
        ..
    } = *batch;
    let n = schedules.len();
    match cache.filter(|_| trace.is_none()) {
        Some(cache) => play_shared(
            n,
            threads,
            lanes,
            |i| CachedRun::new(i, schedules[i], max_updates, looped, batch.pre(i), cache),
            |r| (r.index, r.finish()),
        ),
        None => {
            let per = (max_updates + 1) * 72;
            // Each run's part of the trace, for whichever thread takes the run.
            let traces: Vec<Mutex<Option<&mut [f64]>>> = match trace {
                Some(t) => t
                    .chunks_mut(per)
                    .take(n)
                    .map(|c| Mutex::new(Some(c)))
                    .collect(),
                None => Vec::new(),
            };
            play_shared(
                n,
                threads,
                lanes,
                |i| {
                    let game = spawn_game_after(batch.pre(i));
                    let mut t = traces
                        .get(i)
                        .and_then(|m| m.lock().expect("a trace slot is never poisoned").take());
                    if let Some(t) = t.as_deref_mut() {
                        write_state(&game, &mut t[0..72]);
                    }
                    Scheduled {
                        index: i,
                        game,
                        schedule: schedules[i],
                        looped,
                        next: 0,
                        max_updates,
                        trace: t,
                    }
                },
                |r| (r.index, result_of(&r.game, r.next, max_updates)),
            )
        }
    }
}

/// Plays runs `0..n` in lock-step lanes ([`lockstep::play`], `lanes` wide)
/// on up to `threads` threads, all of whose lanes take the next run from one
/// queue: a thread's lanes stay full until the whole batch runs out (no
/// share of the batch leaves a half-empty tail of its own), and the threads
/// end together. `make(i)` builds run `i` on the thread that takes it;
/// `finish` gives a done run's index and result. Returns the results in run
/// order: the same for any thread count, lane width or order of play, as
/// each run's bits are its own. Under an interrupt request (see
/// [`crate::interrupt`]) no run starts once it is set, the runs in the lanes
/// finish, and the batch unwinds instead of returning.
pub(crate) fn play_shared<R: LaneRun + Send, O: Send>(
    n: usize,
    threads: usize,
    lanes: usize,
    make: impl Fn(usize) -> R + Sync,
    finish: impl Fn(R) -> (usize, O) + Sync,
) -> Vec<O> {
    let threads = threads.max(1).min(n.max(1));
    let request = interrupt::current();
    let next = AtomicUsize::new(0);
    let share = lockstep::Handoff::new(threads);
    let worker = || {
        let _leaves = share.leave_on_panic();
        let mut done: Vec<(usize, O)> = Vec::new();
        loop {
            // Fresh runs first (none once an interrupt is asked for), then the
            // runs other threads gave: those have started, and finish.
            let runs = std::iter::from_fn(|| {
                if !interrupt::requested(&request) {
                    let i = next.fetch_add(1, Ordering::Relaxed);
                    if i < n {
                        return Some(make(i));
                    }
                }
                share.take()
            });
            if threads == 1 {
                lockstep::play(runs, lanes, |r| done.push(finish(r)));
                break;
            }
            lockstep::play_sharing(runs, lanes, |r| done.push(finish(r)), &share);
            if !share.wait() {
                break;
            }
        }
        done
    };
    let parts: Vec<Vec<(usize, O)>> = if threads == 1 {
        // One thread: run here, without spawning one.
        vec![worker()]
    } else {
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..threads).map(|_| scope.spawn(worker)).collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|p| std::panic::resume_unwind(p)))
                .collect()
        })
    };
    #[cfg(test)]
    tests::HANDED_HERE.with(|c| c.set(c.get() + share.given()));
    if interrupt::requested(&request) {
        interrupt::stop();
    }
    let mut results: Vec<Option<O>> = (0..n).map(|_| None).collect();
    for (i, o) in parts.into_iter().flatten() {
        results[i] = Some(o);
    }
    results
        .into_iter()
        .map(|o| o.expect("every run is played"))
        .collect()
}

fn run_many_alone(
    schedules: &[&[u8]],
    batch: &Batch<'_>,
    threads: usize,
    trace: Option<&mut [f64]>,
    cache: Option<&Mutex<PrefixCache>>,
) -> Vec<RunResult> {
    let (max_updates, looped) = (batch.max_updates, batch.looped);
    let per = (max_updates + 1) * 72;
    match (cache, trace.is_none()) {
        (Some(cache), true) => run_parallel(
            schedules.len(),
            threads,
            None::<&mut [f64]>,
            0,
            |i, _| match batch.pre(i) {
                0 => run_one_cached(schedules[i], max_updates, looped, cache),
                n => run_one(schedules[i], max_updates, looped, n, None),
            },
        ),
        _ => run_parallel(schedules.len(), threads, trace, per, |i, out| {
            run_one(schedules[i], max_updates, looped, batch.pre(i), out)
        }),
    }
}

/// How a run stands when it is done after `updates` updates from spawn, with
/// `max_updates` its limit: as [`play`] reports it.
fn result_of(game: &Game, updates: usize, max_updates: usize) -> RunResult {
    let (outcome, updates) = if game.ended {
        (Outcome::of_ended(game), updates as u32)
    } else {
        (Outcome::Timeout, max_updates as u32)
    };
    RunResult {
        outcome,
        updates,
        distance: game.score,
        game_seconds: game.score_time,
    }
}

/// A schedule being played (as [`run_one`]).
struct Scheduled<'a> {
    index: usize,
    game: Game,
    schedule: &'a [u8],
    looped: bool,
    /// The next update (0-based from spawn).
    next: usize,
    max_updates: usize,
    trace: Option<&'a mut [f64]>,
}

impl LaneRun for Scheduled<'_> {
    fn game(&mut self) -> &mut Game {
        &mut self.game
    }

    fn next_mask(&mut self) -> Option<u8> {
        (!self.game.ended && self.next < self.max_updates)
            .then(|| mask_at(self.schedule, self.next, self.looped))
    }

    fn after_update(&mut self, _: u8) {
        self.next += 1;
        if let Some(t) = self.trace.as_deref_mut() {
            let k = self.next;
            write_state(&self.game, &mut t[k * 72..(k + 1) * 72]);
        }
    }
}

/// A schedule played with a prefix cache (as [`run_one_cached`]): answered
/// outright when its outcome is known, else played from the longest cached
/// start, leaving snapshots and its outcome. A game clicked after some
/// updates plays from its own spawn and leaves nothing (as in
/// [`run_many`]).
struct CachedRun<'a> {
    index: usize,
    /// The game played (none when the outcome is known).
    game: Option<Game>,
    schedule: &'a [u8],
    looped: bool,
    next: usize,
    effective: Vec<u8>,
    hashes: Vec<u64>,
    start: usize,
    known: Option<RunResult>,
    /// The cache, unless the game was clicked after some updates.
    cache: Option<&'a Mutex<PrefixCache>>,
    config: crate::prefix::PrefixCacheConfig,
}

impl<'a> CachedRun<'a> {
    fn new(
        index: usize,
        schedule: &'a [u8],
        max_updates: usize,
        looped: bool,
        pre_click: u32,
        cache: &'a Mutex<PrefixCache>,
    ) -> CachedRun<'a> {
        let (effective, hashes) = effective_schedule(schedule, max_updates, looped);
        let mut c = lock(cache);
        if pre_click > 0 {
            return CachedRun {
                index,
                game: Some(spawn_game_after(pre_click)),
                schedule,
                looped,
                next: 0,
                effective,
                hashes,
                start: 0,
                known: None,
                cache: None,
                config: c.config(),
            };
        }
        let config = c.config();
        let known = c.known_outcome(&effective, &hashes);
        let (game, start) = match known {
            Some(_) => (None, 0),
            None => {
                let (g, k) = c
                    .longest(&effective, &hashes)
                    .unwrap_or_else(|| (spawn_game(), 0));
                (Some(g), k)
            }
        };
        drop(c);
        CachedRun {
            index,
            game,
            schedule,
            looped,
            next: start,
            effective,
            hashes,
            start,
            known,
            cache: Some(cache),
            config,
        }
    }

    /// The run's result, its outcome kept in the cache.
    fn finish(self) -> RunResult {
        if let Some(r) = self.known {
            return r;
        }
        let game = self.game.as_ref().expect("an unknown run has a game");
        let result = result_of(game, self.next, self.effective.len());
        let Some(cache) = self.cache else {
            return result;
        };
        let mut c = lock(cache);
        c.played_updates += u64::from(result.updates) - self.start as u64;
        c.insert_outcome(&self.effective, &self.hashes, result);
        result
    }
}

fn lock(cache: &Mutex<PrefixCache>) -> std::sync::MutexGuard<'_, PrefixCache> {
    cache.lock().expect("the prefix cache is never poisoned")
}

impl LaneRun for CachedRun<'_> {
    fn game(&mut self) -> &mut Game {
        self.game
            .as_mut()
            .expect("only a run with a game is stepped")
    }

    fn next_mask(&mut self) -> Option<u8> {
        let game = self.game.as_ref()?;
        (!game.ended && self.next < self.effective.len())
            .then(|| mask_at(self.schedule, self.next, self.looped))
    }

    fn after_update(&mut self, _: u8) {
        self.next += 1;
        let k = self.next;
        let game = self
            .game
            .as_ref()
            .expect("only a run with a game is stepped");
        let Some(cache) = self.cache else { return };
        if let Some(is_final) = self.config.snapshot_at(k, self.effective.len()) {
            if !game.ended {
                lock(cache).insert(&self.effective, &self.hashes, k, game, is_final);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    thread_local! {
        /// Runs handed between threads by the batches this thread asked for.
        pub(super) static HANDED_HERE: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
    }

    fn bits(rs: &[RunResult]) -> Vec<(Outcome, u32, u64, u64)> {
        rs.iter()
            .map(|r| {
                (
                    r.outcome,
                    r.updates,
                    r.distance.to_bits(),
                    r.game_seconds.to_bits(),
                )
            })
            .collect()
    }

    fn gaits(n: usize) -> Vec<Vec<u8>> {
        (0..n)
            .map(|r| {
                (0..400)
                    .map(|k| [9u8, 6, 12, 3, 0, 8][(k / (4 + r % 5) + r) % 6])
                    .collect()
            })
            .collect()
    }

    /// A looped batch of `max_updates` from the spawn state, and each of
    /// `refs` played alone in it.
    fn looped_and_alone(refs: &[&[u8]], max_updates: usize) -> (Batch<'static>, Vec<RunResult>) {
        let batch = Batch {
            max_updates,
            looped: true,
            pre_click: &[0],
        };
        let alone = refs
            .iter()
            .map(|s| run_one(s, max_updates, true, 0, None))
            .collect();
        (batch, alone)
    }

    #[test]
    fn shared_lanes_give_every_run_its_own_result_in_run_order() {
        let schedules = gaits(23);
        let refs: Vec<&[u8]> = schedules.iter().map(|s| &s[..]).collect();
        let (batch, alone) = looped_and_alone(&refs, 400);
        for threads in [1, 2, 3, 40] {
            for lanes in [2, 4, 8, 16] {
                let got = run_many_in_lanes(&refs, &batch, threads, None, None, lanes);
                assert_eq!(bits(&got), bits(&alone), "{threads} threads, {lanes} lanes");
            }
        }
        // Traces: each run's part of the buffer, whichever thread played it.
        let per = 401 * 72;
        let mut one = vec![0.0; per * refs.len()];
        let mut three = vec![0.0; per * refs.len()];
        run_many_in_lanes(&refs, &batch, 1, Some(&mut one), None, 1);
        run_many_in_lanes(&refs, &batch, 3, Some(&mut three), None, 4);
        assert!(one
            .iter()
            .zip(&three)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
        assert!(run_many_in_lanes(&[], &batch, 2, None, None, 4).is_empty());
    }

    #[test]
    fn runs_handed_between_threads_keep_their_results() {
        // Runs 0-3 stand (no key: the whole limit); 4-15 fall at once (O held).
        // The thread that takes the falls runs out of runs while the other has
        // standing ones in its lanes, and is often handed some (whether it is
        // depends on when the threads start: lockstep's own test makes it
        // certain); every result stays its own either way.
        let schedules: Vec<Vec<u8>> = (0..16).map(|i| vec![if i < 4 { 0 } else { 2 }]).collect();
        let refs: Vec<&[u8]> = schedules.iter().map(|s| &s[..]).collect();
        let (batch, alone) = looped_and_alone(&refs, 900);
        assert!(alone[..4].iter().all(|r| r.updates == 900));
        assert!(alone[4..].iter().all(|r| r.updates < 200));
        for _ in 0..5 {
            for lanes in [4, 16] {
                let got = run_many_in_lanes(&refs, &batch, 2, None, None, lanes);
                assert_eq!(bits(&got), bits(&alone), "{lanes} lanes");
            }
        }
        HANDED_HERE.with(|c| c.set(0));
        let one = run_many_in_lanes(&refs, &batch, 1, None, None, 16);
        assert_eq!(bits(&one), bits(&alone));
        assert_eq!(
            HANDED_HERE.with(std::cell::Cell::get),
            0,
            "one thread hands nothing"
        );
    }

    /// A run that panics before its `panic_at`-th update (if it has one).
    struct Failing {
        game: Game,
        left: u32,
        panic_at: Option<u32>,
    }

    impl LaneRun for Failing {
        fn game(&mut self) -> &mut Game {
            &mut self.game
        }
        fn next_mask(&mut self) -> Option<u8> {
            assert!(self.panic_at != Some(self.left), "a run fails");
            (self.left > 0).then_some(0)
        }
        fn after_update(&mut self, _: u8) {
            self.left -= 1;
        }
    }

    #[test]
    fn a_thread_that_panics_is_not_waited_for() {
        // Whichever thread plays the failing run, the other must not wait for
        // it: the batch ends, and its caller sees the panic.
        let (sent, got) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let played = std::panic::catch_unwind(|| {
                play_shared(
                    12,
                    2,
                    4,
                    |i| Failing {
                        game: spawn_game(),
                        left: if i < 4 { 400 } else { 30 },
                        panic_at: (i == 7).then_some(10),
                    },
                    |r| (0, r.left),
                )
            });
            sent.send(played.is_err()).expect("the test waits");
        });
        let panicked = got
            .recv_timeout(std::time::Duration::from_secs(60))
            .expect("the batch ended");
        assert!(panicked, "the run's panic reaches the caller");
    }

    #[test]
    fn shared_lanes_play_each_run_once_and_end_when_the_queue_is_empty() {
        let played = std::sync::atomic::AtomicUsize::new(0);
        let schedules = gaits(9);
        let out = play_shared(
            schedules.len(),
            4,
            4,
            |i| {
                played.fetch_add(1, Ordering::Relaxed);
                Scheduled {
                    index: i,
                    game: spawn_game(),
                    schedule: &schedules[i],
                    looped: true,
                    next: 0,
                    max_updates: 30 + i,
                    trace: None,
                }
            },
            |r| (r.index, r.next),
        );
        assert_eq!(played.load(Ordering::Relaxed), 9);
        // Each run stopped at its own limit (or its fall), in run order.
        for (i, &n) in out.iter().enumerate() {
            assert!(n <= 30 + i && n > 0);
        }
    }
}
