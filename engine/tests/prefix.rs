//! The prefix cache changes nothing but speed: runs resumed from snapshots end
//! exactly as the same runs from spawn, in outcome, timing, score and every
//! float of the final state.

use std::sync::Mutex;
use totter_engine::prefix::{PrefixCache, PrefixCacheConfig};
use totter_engine::rollout::{run_game_cached, run_many, run_one};
use totter_engine::run::RunResult;

/// A tiny deterministic generator (no crate needed).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> u32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 33) as u32
    }
}

/// Parents, and children that copy a parent up to a random point and differ
/// after it: the shape of a GA's batches. Some children differ from their
/// parent only by masks with the same effect (Q+W for Q, O+P for O).
fn family(seed: u64, parents: usize, children: usize) -> Vec<Vec<u8>> {
    let mut rng = Lcg(seed);
    let mut out: Vec<Vec<u8>> = Vec::new();
    for _ in 0..parents {
        let letters = 15 + (rng.next() % 25) as usize;
        let genes: Vec<u8> = (0..letters).map(|_| (rng.next() % 16) as u8).collect();
        out.push((0..letters * 5).map(|k| genes[k / 5]).collect());
    }
    for c in 0..children {
        let parent = out[c % parents].clone();
        let cut = (rng.next() as usize) % parent.len();
        let mut child = parent.clone();
        if c % 3 == 0 {
            // Same effect, other bits: W added to Q, P added to O.
            for m in child.iter_mut().skip(cut) {
                if *m & 8 != 0 {
                    *m |= 4;
                }
                if *m & 2 != 0 {
                    *m |= 1;
                }
            }
        } else {
            for m in child.iter_mut().skip(cut) {
                *m = (rng.next() % 16) as u8;
            }
        }
        out.push(child);
    }
    out
}

fn same(a: &RunResult, b: &RunResult) -> bool {
    a.outcome == b.outcome
        && a.updates == b.updates
        && a.distance.to_bits() == b.distance.to_bits()
        && a.game_seconds.to_bits() == b.game_seconds.to_bits()
}

/// Plays `schedules` (looped, `max_updates` long) from spawn, then as one
/// batch through `cache` on each of `threads` in turn: every cached batch
/// ends exactly as from spawn, and `after` checks the cache after each.
fn cached_batches_are_exact(
    schedules: &[Vec<u8>],
    max_updates: usize,
    cache: &Mutex<PrefixCache>,
    threads: &[usize],
    after: impl Fn(&PrefixCache),
) {
    let refs: Vec<&[u8]> = schedules.iter().map(|s| s.as_slice()).collect();
    let plain = run_many(&refs, max_updates, true, &[0], 1, None, None);
    for &n in threads {
        let cached = run_many(&refs, max_updates, true, &[0], n, None, Some(cache));
        for (a, b) in plain.iter().zip(&cached) {
            assert!(same(a, b), "{a:?} vs {b:?} on {n} threads");
        }
        after(&cache.lock().unwrap());
    }
}

#[test]
fn resumed_runs_equal_runs_from_spawn_bit_for_bit() {
    let schedules = family(11, 6, 60);
    let cache = Mutex::new(PrefixCache::new(PrefixCacheConfig::default()));
    for limit in [600usize, 1350] {
        for s in &schedules {
            let mut trace = vec![f64::NAN; (limit + 1) * 72];
            let plain = run_one(s, limit, true, 0, Some(&mut trace));
            let (cached, game) = run_game_cached(s, limit, true, &cache);
            assert!(same(&plain, &cached), "{plain:?} vs {cached:?}");
            let end = plain.updates as usize;
            let state = game.state();
            for (p, row) in state.iter().enumerate() {
                for (i, x) in row.iter().enumerate() {
                    let want = trace[end * 72 + p * 6 + i];
                    assert_eq!(x.to_bits(), want.to_bits(), "part {p} value {i}");
                }
            }
        }
    }
    let c = cache.lock().unwrap();
    // The children must really have started from snapshots, including the
    // 45 s runs from the 20 s runs' final states, or this proves nothing.
    assert!(c.hits > 60, "only {} runs resumed", c.hits);
    assert!(
        c.skipped_updates > 60 * 100,
        "{} updates skipped",
        c.skipped_updates
    );
}

#[test]
fn a_tiny_cache_evicts_and_stays_exact_on_many_threads() {
    let config = PrefixCacheConfig {
        checkpoints: 7,
        finals: 2,
        ..PrefixCacheConfig::default()
    };
    let cache = Mutex::new(PrefixCache::new(config));
    cached_batches_are_exact(&family(5, 4, 40), 700, &cache, &[1, 2, 3], |c| {
        assert!(c.len() <= 9, "{} snapshots kept", c.len());
    });
    assert!(cache.lock().unwrap().hits > 0);
}

#[test]
fn a_schedule_shorter_than_the_run_plays_no_keys_after_it() {
    // Unlooped: the masks after the schedule are 0 for both paths.
    let cache = Mutex::new(PrefixCache::new(PrefixCacheConfig::default()));
    let s: Vec<u8> = (0..80)
        .map(|k| if (k / 8) % 2 == 0 { 9 } else { 6 })
        .collect();
    for _ in 0..2 {
        let plain = run_one(&s, 400, false, 0, None);
        let (cached, _) = run_game_cached(&s, 400, false, &cache);
        assert!(same(&plain, &cached));
    }
    assert_eq!(cache.lock().unwrap().hits, 1);
}

#[test]
fn kept_outcomes_answer_repeats_and_respect_the_limit() {
    use totter_engine::rollout::run_one_cached;
    // Holding O falls at update 48: its outcome is kept...
    let cache = Mutex::new(PrefixCache::new(PrefixCacheConfig::default()));
    let o = [2u8];
    let fall = run_one_cached(&o, 1350, true, &cache);
    assert_eq!(fall.updates, 48);
    // ...and answers a run with the same effective keys (O+P) up to the fall,
    // different after it, and a longer limit.
    let mut other = vec![3u8; 48];
    other.extend([8u8; 100]);
    let again = run_one_cached(&other, 2000, true, &cache);
    assert!(same(&again, &run_one(&other, 2000, true, 0, None)));
    assert_eq!(cache.lock().unwrap().known, 1);
    // A run stopped before the fall times out instead: not answered by it.
    let short = run_one_cached(&o, 40, true, &cache);
    assert!(same(&short, &run_one(&o, 40, true, 0, None)));
    assert_eq!(cache.lock().unwrap().known, 1);
    // A time-out answers only a run of the same limit.
    let q = [8u8];
    let t = run_one_cached(&q, 300, true, &cache);
    let t2 = run_one_cached(&[12u8], 300, true, &cache);
    assert!(same(&t, &t2) && same(&t, &run_one(&q, 300, true, 0, None)));
    assert_eq!(cache.lock().unwrap().known, 2);
    let longer = run_one_cached(&q, 310, true, &cache);
    assert!(same(&longer, &run_one(&q, 310, true, 0, None)));
    assert_eq!(cache.lock().unwrap().known, 2);
}

#[test]
fn repeated_batches_are_answered_from_kept_outcomes() {
    let config = PrefixCacheConfig {
        outcomes: 20,
        ..PrefixCacheConfig::default()
    };
    let cache = Mutex::new(PrefixCache::new(config));
    cached_batches_are_exact(&family(21, 5, 30), 900, &cache, &[2, 2, 2], |_| {});
    let c = cache.lock().unwrap();
    assert!(c.known > 35, "{} runs answered", c.known);
    assert!(
        c.outcome_count() <= 20,
        "{} outcomes kept",
        c.outcome_count()
    );
}
