//! Snapshots of games part-way through their schedules, so that a later run
//! whose schedule begins the same way starts from the snapshot instead of
//! from spawn, and how runs ended, so that a later run with the same keys up
//! to that end is answered without playing.
//!
//! What the cache keeps (the defaults of [`PrefixCacheConfig`]): a
//! checkpoint every 10 updates up to update 450, the last state of runs of
//! at most 900 updates that reach their limit standing (the seeding runs,
//! which budget runs of the same genomes continue), and the outcomes of
//! 20 000 runs; each kind first in, first out.
//!
//! The game is deterministic and a snapshot is a complete copy of it, so a
//! run resumed from a snapshot ends exactly as the same run from spawn would
//! (bit for bit): the cache changes how long a batch takes, never its results.
//! Two schedules are compared by their *effective* masks: the game gives Q
//! priority over W and O over P (the game spec, shared/spec/qwop.md, section
//! 8), so `Q+W` acts as `Q` and `O+P` as `O`, and only the four key bits are
//! read.
//!
//! GA children share a prefix with a parent up to the first gene that differs,
//! and a seeded population's budget runs share their first seconds with the
//! seeding runs of the same genomes. On the paper's study, kept outcomes and
//! snapshots together saved about 13 % of the updates the run's memo left
//! (engine counters, trial 0 of every arm); the start a run shares with any
//! earlier run of the study covers 7.5 % of its distinct runs' updates, of
//! which these snapshots can use 6.6 % (docs/experiments.md).

use crate::qwop::Game;
use crate::run::{mask_at, Outcome, RunResult};
use std::collections::{BTreeMap, BTreeSet, HashMap, VecDeque};

/// The mask with the same effect as `mask` (its home is the game's keys).
pub use crate::qwop::effective_mask;

/// One step of the prefix hash (collisions are harmless: a hit is confirmed
/// by comparing the stored prefix itself).
#[inline]
fn hash_step(h: u64, mask: u8) -> u64 {
    (h ^ u64::from(mask)).wrapping_mul(0x0100_0000_01b3)
}

/// An ended run: its effective keys up to its end, and how it ended.
type KeptOutcome = (Box<[u8]>, RunResult);

struct Snapshot {
    /// The effective masks of updates `0..prefix.len()`.
    prefix: Vec<u8>,
    game: Game,
}

/// How a [`PrefixCache`] takes and keeps snapshots.
#[derive(Clone, Copy, Debug)]
pub struct PrefixCacheConfig {
    /// A snapshot every this many updates...
    pub every: usize,
    /// ...up to this update count (children and parents rarely share more).
    pub horizon: usize,
    /// Checkpoint snapshots kept (first in, first out).
    pub checkpoints: usize,
    /// Runs of at most this many updates that reach their limit without
    /// ending leave a snapshot of their last state (seeding runs, which the
    /// budget runs of the same genomes continue)...
    pub final_max_updates: usize,
    /// ...and this many of those are kept.
    pub finals: usize,
    /// How runs ended, kept for this many runs: a run whose effective keys
    /// equal an ended run's up to its end ends the same way, unplayed.
    pub outcomes: usize,
}

impl PrefixCacheConfig {
    /// Whether a run should snapshot its game after `k` updates (of at most
    /// `limit`), and if so whether as a final snapshot.
    #[inline]
    pub fn snapshot_at(&self, k: usize, limit: usize) -> Option<bool> {
        if k > 0 && k <= self.horizon && k.is_multiple_of(self.every) {
            Some(false)
        } else if k == limit && limit <= self.final_max_updates {
            Some(true)
        } else {
            None
        }
    }
}

impl Default for PrefixCacheConfig {
    /// About 17 kB per snapshot and at most 1.4 kB per outcome: some 90 MB in
    /// all at most.
    fn default() -> Self {
        PrefixCacheConfig {
            every: 10,
            horizon: 450,
            checkpoints: 3000,
            final_max_updates: 900,
            finals: 600,
            outcomes: 20000,
        }
    }
}

/// A bounded cache of game snapshots keyed by effective schedule prefix.
pub struct PrefixCache {
    config: PrefixCacheConfig,
    slots: HashMap<u64, Vec<Snapshot>>,
    checkpoints: VecDeque<u64>,
    finals: VecDeque<u64>,
    /// Lengths of the final snapshots taken so far (few: one per time limit).
    final_lengths: BTreeSet<usize>,
    /// Ended runs by the hash of their effective keys up to the end.
    outcomes: HashMap<u64, Vec<KeptOutcome>>,
    outcome_queue: VecDeque<u64>,
    /// How many kept outcomes end after each number of updates.
    outcome_lengths: BTreeMap<usize, usize>,
    /// Runs that started from a snapshot, and the updates they skipped.
    pub hits: u64,
    pub skipped_updates: u64,
    /// Runs answered from a kept outcome without playing.
    pub known: u64,
    /// Updates played by runs that went through this cache.
    pub played_updates: u64,
}

impl PrefixCache {
    pub fn new(config: PrefixCacheConfig) -> PrefixCache {
        PrefixCache {
            config: PrefixCacheConfig {
                every: config.every.max(1),
                ..config
            },
            slots: HashMap::new(),
            checkpoints: VecDeque::new(),
            finals: VecDeque::new(),
            final_lengths: BTreeSet::new(),
            outcomes: HashMap::new(),
            outcome_queue: VecDeque::new(),
            outcome_lengths: BTreeMap::new(),
            hits: 0,
            skipped_updates: 0,
            known: 0,
            played_updates: 0,
        }
    }

    pub fn config(&self) -> PrefixCacheConfig {
        self.config
    }

    /// Snapshots held.
    pub fn len(&self) -> usize {
        self.checkpoints.len() + self.finals.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Outcomes kept.
    pub fn outcome_count(&self) -> usize {
        self.outcome_queue.len()
    }

    /// How a run of `effective` (its keys up to its limit) ends, if a kept
    /// outcome says: a fall or finish after `e` updates whose keys this run
    /// shares up to `e`, or a time-out at this very limit with the same keys.
    pub fn known_outcome(&mut self, effective: &[u8], hashes: &[u64]) -> Option<RunResult> {
        let limit = effective.len();
        for (&e, _) in self.outcome_lengths.range(..=limit) {
            let Some(list) = self.outcomes.get(&hashes[e]) else {
                continue;
            };
            let found = list.iter().find(|(prefix, r)| {
                prefix[..] == effective[..e] && (r.outcome != Outcome::Timeout || e == limit)
            });
            if let Some((_, r)) = found {
                self.known += 1;
                return Some(*r);
            }
        }
        None
    }

    /// Keeps how a run of `effective` ended.
    pub fn insert_outcome(&mut self, effective: &[u8], hashes: &[u64], result: RunResult) {
        let e = result.updates as usize;
        if self.config.outcomes == 0 || e > effective.len() {
            return;
        }
        let list = self.outcomes.entry(hashes[e]).or_default();
        if list.iter().any(|(prefix, _)| prefix[..] == effective[..e]) {
            return;
        }
        list.push((effective[..e].into(), result));
        *self.outcome_lengths.entry(e).or_default() += 1;
        self.outcome_queue.push_back(hashes[e]);
        if self.outcome_queue.len() > self.config.outcomes {
            let old = self
                .outcome_queue
                .pop_front()
                .expect("the queue is not empty");
            let list = self
                .outcomes
                .get_mut(&old)
                .expect("a queued outcome is kept");
            let (prefix, _) = list.remove(0);
            if list.is_empty() {
                self.outcomes.remove(&old);
            }
            let n = self
                .outcome_lengths
                .get_mut(&prefix.len())
                .expect("a kept outcome's length is counted");
            *n -= 1;
            if *n == 0 {
                self.outcome_lengths.remove(&prefix.len());
            }
        }
    }

    /// A copy of the game after the longest cached prefix of `effective`
    /// (`hashes[k]` hashes `effective[..k]`), and that prefix's length.
    pub fn longest(&mut self, effective: &[u8], hashes: &[u64]) -> Option<(Game, usize)> {
        let top = effective.len();
        let c = self.config;
        let mut candidates: Vec<usize> = self
            .final_lengths
            .iter()
            .copied()
            .filter(|&k| k <= top)
            .collect();
        let last = top.min(c.horizon) / c.every * c.every;
        candidates.extend((1..=last / c.every).map(|i| i * c.every));
        candidates.sort_unstable_by(|a, b| b.cmp(a));
        candidates.dedup();
        for k in candidates {
            if let Some(list) = self.slots.get(&hashes[k]) {
                if let Some(s) = list.iter().find(|s| s.prefix[..] == effective[..k]) {
                    self.hits += 1;
                    self.skipped_updates += k as u64;
                    return Some((s.game.clone(), k));
                }
            }
        }
        None
    }

    /// Keeps a snapshot of `game` after the updates `effective[..k]`.
    pub fn insert(
        &mut self,
        effective: &[u8],
        hashes: &[u64],
        k: usize,
        game: &Game,
        is_final: bool,
    ) {
        let (hash, prefix) = (hashes[k], &effective[..k]);
        if self
            .slots
            .get(&hash)
            .is_some_and(|list| list.iter().any(|s| s.prefix[..] == *prefix))
        {
            return;
        }
        let (queue, capacity) = if is_final {
            (&mut self.finals, self.config.finals)
        } else {
            (&mut self.checkpoints, self.config.checkpoints)
        };
        if capacity == 0 {
            return;
        }
        let evicted = if queue.len() >= capacity {
            queue.pop_front()
        } else {
            None
        };
        queue.push_back(hash);
        if let Some(old) = evicted {
            // Snapshots under one hash are queued in the order they were
            // pushed, so the oldest is the one leaving the queue.
            if let Some(list) = self.slots.get_mut(&old) {
                list.remove(0);
                if list.is_empty() {
                    self.slots.remove(&old);
                }
            }
        }
        if is_final {
            self.final_lengths.insert(k);
        }
        self.slots.entry(hash).or_default().push(Snapshot {
            prefix: prefix.to_vec(),
            game: game.clone(),
        });
    }
}

/// The effective masks of updates `0..n` of a schedule, and the prefix
/// hashes: `hashes[k]` covers updates `0..k`.
pub fn effective_schedule(schedule: &[u8], n: usize, looped: bool) -> (Vec<u8>, Vec<u64>) {
    let mut effective = Vec::with_capacity(n);
    let mut hashes = Vec::with_capacity(n + 1);
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    hashes.push(h);
    for u in 0..n {
        let m = effective_mask(mask_at(schedule, u, looped));
        effective.push(m);
        h = hash_step(h, m);
        hashes.push(h);
    }
    (effective, hashes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn effective_masks_follow_the_key_priorities() {
        assert_eq!(effective_mask(8 | 4), 8);
        assert_eq!(effective_mask(2 | 1), 2);
        assert_eq!(effective_mask(15), 10);
        assert_eq!(effective_mask(4 | 1), 5);
        assert_eq!(effective_mask(0x30 | 4), 4);
        for m in 0..16u8 {
            assert_eq!(effective_mask(effective_mask(m)), effective_mask(m));
        }
    }
}
