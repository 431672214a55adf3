//! Many runs played in lock-step, a few lanes at a time ([`Game::update_lanes`]):
//! each lane holds one run until it is done, then the next run takes the lane.
//! Each run's bits equal that run played alone, so the lane width and the
//! grouping of runs into lanes change nothing but the speed.

use crate::qwop::Game;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Mutex, MutexGuard};
use std::time::Duration;

/// How full the lanes were: counted by every [`play`] of this process.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LaneCounters {
    /// Lock-step updates (one update of every busy lane; a game stepped
    /// alone counts one).
    pub steps: u64,
    /// Games stepped in them (busy lanes summed over the steps).
    pub games: u64,
    /// Lanes the steps had (the driver's width at each step; busy or not).
    pub lanes: u64,
}

static STEPS: AtomicU64 = AtomicU64::new(0);
static GAMES: AtomicU64 = AtomicU64::new(0);
static LANES: AtomicU64 = AtomicU64::new(0);

/// The lane counters of this process so far (they only grow; callers
/// measure a stretch of work as the difference of two readings).
pub fn lane_counters() -> LaneCounters {
    LaneCounters {
        steps: STEPS.load(Ordering::Relaxed),
        games: GAMES.load(Ordering::Relaxed),
        lanes: LANES.load(Ordering::Relaxed),
    }
}

/// Adds a driver's counts to the process's, once per [`play`] (not per
/// step: threads would contend for the counters' cache line).
fn count(local: &LaneCounters) {
    STEPS.fetch_add(local.steps, Ordering::Relaxed);
    GAMES.fetch_add(local.games, Ordering::Relaxed);
    LANES.fetch_add(local.lanes, Ordering::Relaxed);
}

/// One run the lock-step driver plays one update at a time.
pub trait LaneRun {
    /// The game it plays.
    fn game(&mut self) -> &mut Game;
    /// The mask of its next update, or `None` when it is done. Asking again
    /// before the update gives the same answer.
    fn next_mask(&mut self) -> Option<u8>;
    /// Called after each of its updates, with that update's mask.
    fn after_update(&mut self, mask: u8);
}

/// The lane widths [`play`] is compiled for.
pub const LANE_WIDTHS: [usize; 5] = [1, 2, 4, 8, 16];

/// The lane width batches use when the caller does not say: the environment
/// variable `TOTTER_LANES` when it names one of [`LANE_WIDTHS`], else the
/// width that pays on this processor: 16 with AVX-512, 8 with AVX2 and FMA
/// (x86-64; the lane solver is compiled for both and chosen at run time,
/// which `TOTTER_VECTOR_UNITS` can narrow), else 1 (every run alone, the
/// scalar path). Each is two registers a value: the lane solver's passes are
/// chains of dependent operations, and two groups in flight keep the vector
/// units busier than one (engine/NOTES.md). The tail of a batch costs the
/// wider lanes little: they narrow as runs end, and threads hand runs to each
/// other ([`Handoff`]). Asked once.
pub fn default_lanes() -> usize {
    static LANES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *LANES.get_or_init(|| {
        let asked = std::env::var("TOTTER_LANES")
            .ok()
            .and_then(|v| v.trim().parse::<usize>().ok())
            .filter(|w| LANE_WIDTHS.contains(w));
        asked.unwrap_or(if crate::island_lanes::wide_vector_units() {
            16
        } else if crate::island_lanes::vector_units() {
            8
        } else {
            1
        })
    })
}

/// Plays every run of `runs` until it is done, `lanes` at a time (one of
/// [`LANE_WIDTHS`]; 1 plays each alone with [`Game::update`]), handing each
/// to `done` when it is done, in the order they finish. Once no run is left
/// to take a free lane and at most half the lanes are busy, the runs left go
/// on in half as many lanes (no lane computes for nothing).
pub fn play<R: LaneRun>(runs: impl IntoIterator<Item = R>, lanes: usize, done: impl FnMut(R)) {
    let mut counts = LaneCounters::default();
    play_counted(runs, lanes, done, &mut counts, None, false);
    count(&counts);
}

/// [`play`] for one of several threads sharing a batch: once no run is left
/// for a free lane, half the runs in its lanes go to `share` whenever another
/// thread waits there for runs (so that the batch's tail is not one thread's).
pub(crate) fn play_sharing<R: LaneRun>(
    runs: impl IntoIterator<Item = R>,
    lanes: usize,
    done: impl FnMut(R),
    share: &Handoff<R>,
) {
    let mut counts = LaneCounters::default();
    play_counted(runs, lanes, done, &mut counts, Some(share), false);
    count(&counts);
}

/// Runs handed between the threads of one batch (`rollout::play_shared`): a
/// thread whose lanes are empty waits here ([`Handoff::wait`]) while another
/// still plays, and one that plays two runs or more once no fresh run is left
/// gives it half of them. Each run's bits are its own, so which thread plays
/// it changes nothing but the time.
pub(crate) struct Handoff<R> {
    pool: Mutex<Vec<R>>,
    /// Threads in [`Handoff::wait`].
    waiting: AtomicUsize,
    /// Threads playing (not waiting, not finished).
    playing: AtomicUsize,
    /// Runs given so far (counted for the tests).
    #[cfg(test)]
    given: AtomicUsize,
}

impl<R> Handoff<R> {
    /// A handoff for `threads` threads, all playing.
    pub(crate) fn new(threads: usize) -> Self {
        Handoff {
            pool: Mutex::new(Vec::new()),
            waiting: AtomicUsize::new(0),
            playing: AtomicUsize::new(threads),
            #[cfg(test)]
            given: AtomicUsize::new(0),
        }
    }

    fn pool(&self) -> MutexGuard<'_, Vec<R>> {
        // A run is moved in or out whole: a panic elsewhere leaves the pool sound.
        self.pool.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// A run another thread gave, if one is left.
    pub(crate) fn take(&self) -> Option<R> {
        self.pool().pop()
    }

    /// Whether a thread waits for runs and none is there for it yet.
    fn wanted(&self) -> bool {
        self.waiting.load(Ordering::SeqCst) > 0 && self.pool().is_empty()
    }

    fn give(&self, runs: Vec<R>) {
        #[cfg(test)]
        self.given.fetch_add(runs.len(), Ordering::Relaxed);
        self.pool().extend(runs);
    }

    /// Runs given from one thread to another so far.
    #[cfg(test)]
    pub(crate) fn given(&self) -> usize {
        self.given.load(Ordering::Relaxed)
    }

    /// A guard for a thread of the batch: should the thread panic, it stops
    /// counting as playing, so that the others do not wait for it (and the
    /// panic reaches the batch's caller when the threads are joined).
    pub(crate) fn leave_on_panic(&self) -> LeaveOnPanic<'_, R> {
        LeaveOnPanic(self)
    }

    /// Called by a thread that has no run in its lanes and found none to take:
    /// waits until another thread gives some (true: take them) or no thread
    /// plays any more (false: the batch is done).
    pub(crate) fn wait(&self) -> bool {
        self.waiting.fetch_add(1, Ordering::SeqCst);
        self.playing.fetch_sub(1, Ordering::SeqCst);
        let got = loop {
            if !self.pool().is_empty() {
                break true;
            }
            // No thread plays, so none can give: the pool is final.
            if self.playing.load(Ordering::SeqCst) == 0 {
                break !self.pool().is_empty();
            }
            std::thread::sleep(Duration::from_micros(50));
        };
        if got {
            self.playing.fetch_add(1, Ordering::SeqCst);
        }
        self.waiting.fetch_sub(1, Ordering::SeqCst);
        got
    }
}

/// See [`Handoff::leave_on_panic`].
pub(crate) struct LeaveOnPanic<'a, R>(&'a Handoff<R>);

impl<R> Drop for LeaveOnPanic<'_, R> {
    fn drop(&mut self) {
        // A thread panics only while it plays (waiting runs no caller's code).
        if std::thread::panicking() {
            self.0.playing.fetch_sub(1, Ordering::SeqCst);
        }
    }
}

/// `last`: `runs` are the last of the batch and all fit the lanes (the
/// runs left when lanes narrow), so the queue is dry once they are in.
fn play_counted<R: LaneRun>(
    runs: impl IntoIterator<Item = R>,
    lanes: usize,
    done: impl FnMut(R),
    counts: &mut LaneCounters,
    share: Option<&Handoff<R>>,
    last: bool,
) {
    match lanes {
        2 => play_in_lanes::<R, 2>(runs, done, counts, share, last),
        4 => play_in_lanes::<R, 4>(runs, done, counts, share, last),
        8 => play_in_lanes::<R, 8>(runs, done, counts, share, last),
        16 => play_in_lanes::<R, 16>(runs, done, counts, share, last),
        _ => play_alone(runs, done, counts),
    }
}

fn play_alone<R: LaneRun>(
    runs: impl IntoIterator<Item = R>,
    mut done: impl FnMut(R),
    counts: &mut LaneCounters,
) {
    let mut updates = 0u64;
    for mut r in runs {
        while let Some(mask) = r.next_mask() {
            r.game().update(mask);
            r.after_update(mask);
            updates += 1;
        }
        done(r);
    }
    counts.steps += updates;
    counts.games += updates;
    counts.lanes += updates;
}

fn play_in_lanes<R: LaneRun, const L: usize>(
    runs: impl IntoIterator<Item = R>,
    mut done: impl FnMut(R),
    counts: &mut LaneCounters,
    share: Option<&Handoff<R>>,
    last: bool,
) {
    let mut queue = runs.into_iter();
    let mut lane: [Option<R>; L] = std::array::from_fn(|_| None);
    let mut masks = [0u8; L];
    let mut drained = false;
    loop {
        // Fill every lane with a run that has an update to make.
        for (slot, mask) in lane.iter_mut().zip(masks.iter_mut()) {
            loop {
                if slot.is_none() && !drained {
                    *slot = queue.next();
                    drained = slot.is_none();
                }
                let Some(r) = slot.as_mut() else { break };
                match r.next_mask() {
                    Some(m) => {
                        *mask = m;
                        break;
                    }
                    None => done(slot.take().expect("the lane holds a run")),
                }
            }
        }
        // Narrowed lanes may all be full, so that no empty one finds the
        // queue dry: it is, and the runs may still be shared.
        drained |= last;
        let mut busy = lane.iter().filter(|r| r.is_some()).count();
        if busy == 0 {
            return;
        }
        if let Some(share) = share.filter(|s| drained && busy >= 2 && s.wanted()) {
            // The last lanes' runs go to a thread with none (each asks for its
            // mask again there).
            let given: Vec<R> = lane
                .iter_mut()
                .rev()
                .filter_map(Option::take)
                .take(busy / 2)
                .collect();
            busy -= given.len();
            share.give(given);
        }
        if drained && L > 2 && busy <= L / 2 {
            // Each run asks for the same mask again in the narrower lanes.
            let left: Vec<R> = lane.into_iter().flatten().collect();
            return play_counted(left, L / 2, done, counts, share, true);
        }
        counts.steps += 1;
        counts.games += busy as u64;
        counts.lanes += L as u64;
        if busy == 1 {
            // One run left: no lanes to share.
            let i = lane_index(&lane);
            let (r, m) = (lane[i].as_mut().expect("lane i is busy"), masks[i]);
            r.game().update(m);
            r.after_update(m);
            continue;
        }
        {
            let mut games: [Option<&mut Game>; L] = std::array::from_fn(|_| None);
            for (g, r) in games.iter_mut().zip(lane.iter_mut()) {
                *g = r.as_mut().map(|r| r.game());
            }
            Game::update_lanes(&mut games, masks);
        }
        for (r, &m) in lane.iter_mut().zip(&masks) {
            if let Some(r) = r {
                r.after_update(m);
            }
        }
    }
}

/// The index of the first busy lane.
fn lane_index<R, const L: usize>(lane: &[Option<R>; L]) -> usize {
    lane.iter()
        .position(Option::is_some)
        .expect("a lane is busy")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::spawn_game;
    use std::sync::atomic::AtomicBool;
    use std::thread::ThreadId;
    use std::time::Instant;

    /// A run that goes on until some run is seen on a thread other than the
    /// one that made it (then `tail` updates more), or until `deadline`.
    struct UntilMoved<'a> {
        game: Game,
        maker: ThreadId,
        moved: &'a AtomicBool,
        deadline: Instant,
        tail: u32,
        played_on: Vec<ThreadId>,
    }

    impl LaneRun for UntilMoved<'_> {
        fn game(&mut self) -> &mut Game {
            &mut self.game
        }
        fn next_mask(&mut self) -> Option<u8> {
            let here = std::thread::current().id();
            if here != self.maker {
                self.moved.store(true, Ordering::SeqCst);
            }
            if self.moved.load(Ordering::SeqCst) {
                if self.tail == 0 {
                    return None;
                }
                self.tail -= 1;
            } else if Instant::now() > self.deadline {
                return None;
            }
            Some(0)
        }
        fn after_update(&mut self, _: u8) {
            let here = std::thread::current().id();
            if self.played_on.last() != Some(&here) {
                self.played_on.push(here);
            }
        }
    }

    #[test]
    fn an_idle_thread_is_handed_half_of_a_busy_ones_runs_and_each_finishes_once() {
        // One thread holds two runs that never end by themselves; the other
        // has none and waits. However the threads are scheduled, the busy one
        // must give it one run (its lanes are not full and its queue is dry),
        // and the batch then ends with every run played once, to its end.
        let moved = AtomicBool::new(false);
        let deadline = Instant::now() + Duration::from_secs(30);
        for lanes in [4, 16] {
            moved.store(false, Ordering::SeqCst);
            let share: Handoff<UntilMoved<'_>> = Handoff::new(2);
            let (busy, idle) = std::thread::scope(|scope| {
                let busy = scope.spawn(|| {
                    let maker = std::thread::current().id();
                    let runs: Vec<_> = (0..2)
                        .map(|_| UntilMoved {
                            game: spawn_game(),
                            maker,
                            moved: &moved,
                            deadline,
                            tail: 40,
                            played_on: Vec::new(),
                        })
                        .collect();
                    let mut played = Vec::new();
                    play_sharing(runs, lanes, |r| played.push(r), &share);
                    assert!(!share.wait(), "nothing comes back to the giver");
                    played
                });
                let idle = scope.spawn(|| {
                    let mut played = Vec::new();
                    while share.wait() {
                        let runs = std::iter::from_fn(|| share.take());
                        play_sharing(runs, lanes, |r| played.push(r), &share);
                    }
                    played
                });
                let busy = busy.join().expect("the busy thread does not panic");
                (busy, idle.join().expect("the idle thread does not panic"))
            });
            assert!(
                Instant::now() < deadline,
                "{lanes} lanes: no run was handed"
            );
            assert_eq!((busy.len(), idle.len()), (1, 1), "{lanes} lanes");
            assert_eq!(share.given(), 1, "{lanes} lanes: half of two runs");
            // The handed run was made by the busy thread (whose lanes may
            // have stepped it before giving it) and finished on the other.
            let handed = &idle[0];
            assert_eq!(handed.maker, busy[0].maker, "{lanes} lanes");
            assert!(handed.played_on.last() != Some(&handed.maker));
            assert!(handed.played_on.len() <= 2, "{lanes} lanes: handed once");
            assert!(handed.tail == 0 && busy[0].tail == 0, "{lanes} lanes");
            assert_eq!(busy[0].played_on, vec![busy[0].maker]);
        }
    }
}
