//! Continuing many games from given states with given keys, across threads:
//! the primitive under every search. A continued game is the game that
//! stepping from spawn would have reached, bit for bit, because a copy of a
//! game is the whole game (the step's scratch space is rebuilt every step).

use crate::lockstep::LaneRun;
use crate::qwop::{Game, Status};
use crate::rollout::play_shared;
use std::sync::Mutex;

/// Where one continued game stands after its keys (or at its end).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Continued {
    pub status: Status,
    /// The game's update count (from spawn) where it stopped.
    pub updates: u32,
    /// The game's score (metres) and timer (seconds) there.
    pub score: f64,
    pub score_time: f64,
}

/// One row of work: start from `starts[start]`, then press `keys[..length]`
/// (stopping early when the game ends).
pub struct Row<'a> {
    pub start: usize,
    pub keys: &'a [u8],
}

/// Values written per row when the caller asks for features: every part's
/// (x, y, angle, vx, vy, omega) as in [`Game::state`].
pub const FEATURES_PER_ROW: usize = 72;

/// Continues every row on up to `threads` threads, `lanes` rows at a time in
/// lock-step ([`crate::lockstep::play`]; 1: each row alone), every thread's lanes
/// taking the next row of one shared queue. With `keep`, also returns each row's
/// final game; with `features`, fills `FEATURES_PER_ROW` values per row. The
/// results do not depend on the number of threads, and are the same bits for any
/// `lanes`.
pub fn continue_many_in_lanes(
    starts: &[Game],
    rows: &[Row<'_>],
    threads: usize,
    keep: bool,
    features: Option<&mut [f64]>,
    lanes: usize,
) -> Vec<(Continued, Option<Game>)> {
    // Each row's part of the features, for whichever thread takes the row.
    let outs: Vec<Mutex<Option<&mut [f64]>>> = match features {
        Some(f) => f
            .chunks_mut(FEATURES_PER_ROW)
            .take(rows.len())
            .map(|c| Mutex::new(Some(c)))
            .collect(),
        None => Vec::new(),
    };
    play_shared(
        rows.len(),
        threads,
        lanes,
        |i| Pressing {
            index: i,
            game: starts[rows[i].start].clone(),
            keys: rows[i].keys,
            next: 0,
        },
        |r| {
            let game = r.game;
            let out = outs
                .get(r.index)
                .and_then(|m| m.lock().expect("a features slot is never poisoned").take());
            if let Some(out) = out {
                for (p, state) in game.state().iter().enumerate() {
                    out[p * 6..p * 6 + 6].copy_from_slice(state);
                }
            }
            let continued = Continued {
                status: game.status(),
                updates: game.updates,
                score: game.score,
                score_time: game.score_time,
            };
            (r.index, (continued, keep.then_some(game)))
        },
    )
}

/// One row being continued: its game presses its keys in turn, stopping
/// when the game ends (as [`crate::run::press`]).
struct Pressing<'a> {
    index: usize,
    game: Game,
    keys: &'a [u8],
    next: usize,
}

impl LaneRun for Pressing<'_> {
    fn game(&mut self) -> &mut Game {
        &mut self.game
    }

    fn next_mask(&mut self) -> Option<u8> {
        if self.game.ended {
            return None;
        }
        self.keys.get(self.next).copied()
    }

    fn after_update(&mut self, _: u8) {
        self.next += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::spawn_game;

    fn keys(n: usize, seed: u8) -> Vec<u8> {
        (0..n)
            .map(|u| [9u8, 6, 12, 3, 0][(u / 6 + seed as usize) % 5])
            .collect()
    }

    #[test]
    fn continuing_equals_stepping_from_spawn_on_any_thread_count() {
        let first = keys(40, 0);
        let mut mid = spawn_game();
        for &m in &first {
            mid.update(m);
        }
        let tails: Vec<Vec<u8>> = (0..6).map(|s| keys(90, s)).collect();
        let rows: Vec<Row> = tails.iter().map(|k| Row { start: 0, keys: k }).collect();
        let one = continue_many_in_lanes(std::slice::from_ref(&mid), &rows, 1, true, None, 1);
        let two = continue_many_in_lanes(std::slice::from_ref(&mid), &rows, 2, true, None, 1);
        for (i, tail) in tails.iter().enumerate() {
            let mut g = spawn_game();
            for &m in first.iter().chain(tail) {
                if g.ended {
                    break;
                }
                g.update(m);
            }
            for (c, kept) in [&one[i], &two[i]] {
                let kept = kept.as_ref().unwrap();
                assert_eq!(kept.state(), g.state());
                assert_eq!(c.updates, g.updates);
                assert_eq!(c.score.to_bits(), g.score.to_bits());
            }
        }
    }
}
