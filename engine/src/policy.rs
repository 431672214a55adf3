//! Feedback controllers run inside the engine's update loop, the observation
//! they (and the Gymnasium environment) see, and a vector of games stepped
//! together.
//!
//! # Observation
//! [`observe`] turns the 12 parts' state and the update counter into
//! [`OBS_DIM`] = 85 numbers, each clipped to `[-OBS_CLIP, OBS_CLIP]`
//! (scales chosen so that a normal run stays within about ±3):
//!
//! | index          | value                                                  |
//! |----------------|--------------------------------------------------------|
//! | 0              | torso height above the track: `(TRACK_Y - y) / 10`     |
//! | 1, 2           | `sin`, `cos` of the torso angle                        |
//! | 3, 4           | torso velocity `vx / 10`, `vy / 10`                    |
//! | 5              | torso angular velocity `omega / 5`                     |
//! | 6 + 7(p-1) + 0 | part p's x relative to the torso, `/ 5`                |
//! | 6 + 7(p-1) + 1 | part p's y relative to the torso, `/ 5`                |
//! | 6 + 7(p-1) + 2 | `sin` of part p's angle                                |
//! | 6 + 7(p-1) + 3 | `cos` of part p's angle                                |
//! | 6 + 7(p-1) + 4 | part p's vx relative to the torso's, `/ 10`            |
//! | 6 + 7(p-1) + 5 | part p's vy relative to the torso's, `/ 10`            |
//! | 6 + 7(p-1) + 6 | part p's angular velocity `/ 5`                        |
//! | 83, 84         | clock: `sin`, `cos` of `2 pi updates / period`         |
//!
//! for the parts p = 1..=11 in the public order (head, left arm, ...). World
//! units, +y down; velocities per physics second.
//!
//! # Policy
//! A genome is a vector of `f64`: a clock gene `g` (period
//! `30 * 2^clamp(g, -2, 2)` updates, 0.25 to 4 game seconds), then the
//! weights. With `hidden = 0` the policy is linear, `z = b + s W x`; with
//! `hidden = h > 0` it is `z = b2 + s2 W2 tanh(b1 + s1 W1 x)`, where `s`
//! is `1 / sqrt(fan-in)` so that weights of unit size give logits of unit
//! size. Key k (Q, W, O, P) is held while `z_k > 0`. Matrices are row-major
//! (one row per output), laid out in the order W1, b1, W2, b2 (or W, b).
//! The policy decides every `decision_interval` updates and holds its keys
//! in between (the environment's frame skip).

use crate::qwop::Status;
use crate::qwop::{Game, KEY_O, KEY_P, KEY_Q, KEY_W};
use crate::rollout::run_parallel;
use crate::run::{spawn_game, Outcome, RunResult};

/// Length of an observation.
pub const OBS_DIM: usize = 85;
/// Every observation entry lies in `[-OBS_CLIP, OBS_CLIP]`.
pub const OBS_CLIP: f64 = 10.0;
/// The track's y in world units (the game's floor level).
pub const TRACK_Y: f64 = 10.74275;
/// Keys of the four policy outputs, in order.
pub const OUTPUT_KEYS: [u8; 4] = [KEY_Q, KEY_W, KEY_O, KEY_P];
/// Clock period of a clock gene of 0, in updates (one game second).
pub const BASE_PERIOD_UPDATES: f64 = 30.0;

/// Fewest game updates a vector step hands to one thread.
const MIN_UPDATES_PER_THREAD: usize = 64;

const POS_SCALE: f64 = 5.0;
const VEL_SCALE: f64 = 10.0;
const OMEGA_SCALE: f64 = 5.0;

/// The clock period (in updates) a clock gene encodes.
pub fn clock_period(gene: f64) -> f64 {
    let g = if gene.is_nan() {
        0.0
    } else {
        gene.clamp(-2.0, 2.0)
    };
    BASE_PERIOD_UPDATES * libm::exp2(g)
}

#[inline]
fn clip(v: f64) -> f64 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(-OBS_CLIP, OBS_CLIP)
    }
}

/// The observation of a state (see the module docs). `period` is the clock
/// period in updates; `updates` the game's update counter.
pub fn observe(state: &[[f64; 6]; 12], updates: u32, period: f64, out: &mut [f64; OBS_DIM]) {
    let t = &state[0];
    out[0] = clip((TRACK_Y - t[1]) / 10.0);
    out[1] = libm::sin(t[2]);
    out[2] = libm::cos(t[2]);
    out[3] = clip(t[3] / VEL_SCALE);
    out[4] = clip(t[4] / VEL_SCALE);
    out[5] = clip(t[5] / OMEGA_SCALE);
    for (p, s) in state.iter().enumerate().skip(1) {
        let o = 6 + 7 * (p - 1);
        out[o] = clip((s[0] - t[0]) / POS_SCALE);
        out[o + 1] = clip((s[1] - t[1]) / POS_SCALE);
        out[o + 2] = libm::sin(s[2]);
        out[o + 3] = libm::cos(s[2]);
        out[o + 4] = clip((s[3] - t[3]) / VEL_SCALE);
        out[o + 5] = clip((s[4] - t[4]) / VEL_SCALE);
        out[o + 6] = clip(s[5] / OMEGA_SCALE);
    }
    let phase = 2.0 * std::f64::consts::PI * (updates as f64) / period;
    out[83] = libm::sin(phase);
    out[84] = libm::cos(phase);
    for v in out.iter_mut() {
        if v.is_nan() {
            *v = 0.0;
        }
    }
}

/// The shape of a policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PolicySpec {
    /// Hidden tanh units (0: linear policy).
    pub hidden: usize,
    /// Updates each decision holds its keys for (at least 1).
    pub decision_interval: usize,
}

impl PolicySpec {
    /// Parameters of a genome of this shape, the clock gene included.
    pub fn n_params(&self) -> usize {
        if self.hidden == 0 {
            1 + 4 * OBS_DIM + 4
        } else {
            1 + self.hidden * OBS_DIM + self.hidden + 4 * self.hidden + 4
        }
    }
}

/// A policy: a spec and its parameters.
#[derive(Clone, Debug)]
pub struct Policy<'a> {
    spec: PolicySpec,
    params: &'a [f64],
    /// Clock period in updates.
    pub period: f64,
    hidden: Vec<f64>,
}

impl<'a> Policy<'a> {
    /// A policy over `params` (length `spec.n_params()`; checked by the caller).
    pub fn new(spec: PolicySpec, params: &'a [f64]) -> Policy<'a> {
        assert_eq!(params.len(), spec.n_params(), "parameter count");
        Policy {
            spec,
            params,
            period: clock_period(params[0]),
            hidden: vec![0.0; spec.hidden],
        }
    }

    /// The four logits (Q, W, O, P) for an observation.
    pub fn logits(&mut self, obs: &[f64; OBS_DIM]) -> [f64; 4] {
        let w = &self.params[1..];
        let mut z = [0.0; 4];
        if self.spec.hidden == 0 {
            let s = 1.0 / (OBS_DIM as f64).sqrt();
            let bias = &w[4 * OBS_DIM..];
            for (k, zk) in z.iter_mut().enumerate() {
                *zk = bias[k] + s * dot(&w[k * OBS_DIM..(k + 1) * OBS_DIM], obs);
            }
        } else {
            let h = self.spec.hidden;
            let s1 = 1.0 / (OBS_DIM as f64).sqrt();
            let s2 = 1.0 / (h as f64).sqrt();
            let w1 = &w[..h * OBS_DIM];
            let b1 = &w[h * OBS_DIM..h * OBS_DIM + h];
            let w2 = &w[h * OBS_DIM + h..h * OBS_DIM + h + 4 * h];
            let b2 = &w[h * OBS_DIM + h + 4 * h..];
            for (j, hj) in self.hidden.iter_mut().enumerate() {
                *hj = libm::tanh(b1[j] + s1 * dot(&w1[j * OBS_DIM..(j + 1) * OBS_DIM], obs));
            }
            for (k, zk) in z.iter_mut().enumerate() {
                *zk = b2[k] + s2 * dot(&w2[k * h..(k + 1) * h], &self.hidden);
            }
        }
        z
    }

    /// The key mask for an observation: key k held while logit k > 0.
    pub fn act(&mut self, obs: &[f64; OBS_DIM]) -> u8 {
        let z = self.logits(obs);
        mask_of_logits(&z)
    }
}

/// The key mask of four logits (Q, W, O, P): a key is held when its logit is
/// above 0.
pub fn mask_of_logits(z: &[f64; 4]) -> u8 {
    z.iter()
        .zip(OUTPUT_KEYS)
        .filter(|(v, _)| **v > 0.0)
        .fold(0, |m, (_, k)| m | k)
}

/// Sum of products in index order.
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |acc, (x, y)| acc + x * y)
}

fn outcome_of(game: &Game) -> Outcome {
    match game.status() {
        Status::Finished => Outcome::Finished,
        _ => Outcome::Fallen,
    }
}

/// Runs one policy from spawn until the game ends or `max_updates` pass.
/// `masks`, when given (length `max_updates`), receives the mask held at
/// every update; entries after the end are left as they are.
pub fn run_policy(
    spec: PolicySpec,
    params: &[f64],
    max_updates: usize,
    mut masks: Option<&mut [u8]>,
) -> RunResult {
    let mut policy = Policy::new(spec, params);
    let interval = spec.decision_interval.max(1);
    let mut game = spawn_game();
    let mut obs = [0.0; OBS_DIM];
    let mut mask = 0u8;
    let mut outcome = Outcome::Timeout;
    let mut updates = max_updates as u32;
    for u in 0..max_updates {
        if u % interval == 0 {
            observe(&game.state(), game.updates, policy.period, &mut obs);
            mask = policy.act(&obs);
        }
        game.update(mask);
        if let Some(m) = masks.as_deref_mut() {
            m[u] = mask;
        }
        if game.ended {
            outcome = outcome_of(&game);
            updates = (u + 1) as u32;
            break;
        }
    }
    RunResult {
        outcome,
        updates,
        distance: game.score,
        game_seconds: game.score_time,
    }
}

/// Runs `params.len() / spec.n_params()` policies (one per consecutive
/// block of parameters), each from spawn. `masks`, when given, holds
/// `max_updates` entries per policy. Threads take runs one at a time from a
/// shared counter and each run writes only its own slot, so the output is
/// the same for any thread count.
pub fn run_policies(
    spec: PolicySpec,
    params: &[f64],
    max_updates: usize,
    threads: usize,
    masks: Option<&mut [u8]>,
) -> Vec<RunResult> {
    let np = spec.n_params();
    assert_eq!(params.len() % np, 0, "parameter block size");
    let n = params.len() / np;
    run_parallel(n, threads, masks, max_updates, |i, out| {
        run_policy(spec, &params[i * np..(i + 1) * np], max_updates, out)
    })
}

/// Many games stepped together. Each game is stepped on its own, so the
/// result of a step does not depend on the number of threads.
#[derive(Clone, Debug)]
pub struct VecGame {
    pub games: Vec<Game>,
}

impl VecGame {
    /// `n` games at the spawn state.
    pub fn new(n: usize) -> VecGame {
        VecGame {
            games: (0..n).map(|_| spawn_game()).collect(),
        }
    }

    /// Puts game `i` back at the spawn state.
    pub fn reset(&mut self, i: usize) {
        self.games[i] = spawn_game();
    }

    /// Steps every game `i` for up to `counts[i]` updates holding `masks[i]`,
    /// stopping early when the game ends (0: not stepped). Returns the
    /// updates each game ran.
    pub fn step(&mut self, masks: &[u8], counts: &[u32], threads: usize) -> Vec<u32> {
        let n = self.games.len();
        assert_eq!(masks.len(), n, "one mask per game");
        assert_eq!(counts.len(), n, "one update count per game");
        let mut ran = vec![0u32; n];
        // A thread costs more to start than a few updates: give each one at least
        // MIN_UPDATES_PER_THREAD updates of work (the results do not depend on it).
        let work_updates: usize = counts.iter().map(|&c| c as usize).sum();
        let threads = threads
            .max(1)
            .min(n.max(1))
            .min((work_updates / MIN_UPDATES_PER_THREAD).max(1));
        let chunk = n.div_ceil(threads).max(1);
        let work = |games: &mut [Game], masks: &[u8], counts: &[u32], ran: &mut [u32]| {
            for (((g, &m), &c), r) in games.iter_mut().zip(masks).zip(counts).zip(ran) {
                *r = step_game(g, m, c as usize);
            }
        };
        if threads == 1 {
            work(&mut self.games, masks, counts, &mut ran);
        } else {
            std::thread::scope(|scope| {
                for (((g, m), c), r) in self
                    .games
                    .chunks_mut(chunk)
                    .zip(masks.chunks(chunk))
                    .zip(counts.chunks(chunk))
                    .zip(ran.chunks_mut(chunk))
                {
                    scope.spawn(move || work(g, m, c, r));
                }
            });
        }
        ran
    }

    /// Writes every game's observation (rows of [`OBS_DIM`]) with the clock
    /// period `period` (updates).
    pub fn observe_all(&self, period: f64, out: &mut [f64]) {
        let mut obs = [0.0; OBS_DIM];
        for (g, row) in self.games.iter().zip(out.chunks_mut(OBS_DIM)) {
            observe(&g.state(), g.updates, period, &mut obs);
            row.copy_from_slice(&obs);
        }
    }
}

/// Runs up to `n` updates of `game` holding `mask`, stopping when the game
/// ends (a game that has already ended is not stepped). Returns the updates
/// run.
pub fn step_game(game: &mut Game, mask: u8, n: usize) -> u32 {
    let mut ran = 0;
    for _ in 0..n {
        if game.ended {
            break;
        }
        game.update(mask);
        ran += 1;
    }
    ran
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params(spec: PolicySpec, seed: u64) -> Vec<f64> {
        // A small deterministic generator (xorshift) for test weights.
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        (0..spec.n_params())
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
            })
            .collect()
    }

    #[test]
    fn observation_is_bounded_and_finite() {
        let g = spawn_game();
        let mut obs = [0.0; OBS_DIM];
        observe(&g.state(), g.updates, 30.0, &mut obs);
        assert!(obs.iter().all(|v| v.is_finite() && v.abs() <= OBS_CLIP));
        assert_eq!(obs[84], 1.0);
    }

    #[test]
    fn threads_do_not_change_results() {
        for hidden in [0, 6] {
            let spec = PolicySpec {
                hidden,
                decision_interval: 2,
            };
            let all: Vec<f64> = (0..5).flat_map(|s| params(spec, s)).collect();
            let mut m1 = vec![0u8; 5 * 200];
            let mut m3 = vec![0u8; 5 * 200];
            let a = run_policies(spec, &all, 200, 1, Some(&mut m1));
            let b = run_policies(spec, &all, 200, 3, Some(&mut m3));
            assert_eq!(m1, m3);
            for (x, y) in a.iter().zip(&b) {
                assert_eq!(x.updates, y.updates);
                assert_eq!(x.distance.to_bits(), y.distance.to_bits());
            }
        }
    }

    #[test]
    fn recorded_masks_replay_to_the_same_run() {
        let spec = PolicySpec {
            hidden: 0,
            decision_interval: 1,
        };
        let p = params(spec, 7);
        let mut masks = vec![0u8; 300];
        let r = run_policy(spec, &p, 300, Some(&mut masks));
        let masks = &masks[..r.updates as usize];
        let s = crate::rollout::run_one(masks, r.updates as usize, false, None);
        assert_eq!(s.distance.to_bits(), r.distance.to_bits());
        assert_eq!(s.updates, r.updates);
    }

    #[test]
    fn vec_game_matches_single_games() {
        // 40 games x 4 updates: enough work for 2 threads.
        let mut v = VecGame::new(40);
        let mut singles: Vec<Game> = (0..40).map(|_| spawn_game()).collect();
        for t in 0..30u8 {
            let masks: Vec<u8> = (0..40u8).map(|i| (t / 5 + i * 3) % 16).collect();
            v.step(&masks, &[4; 40], 2);
            for (g, &m) in singles.iter_mut().zip(&masks) {
                step_game(g, m, 4);
            }
        }
        for (a, b) in v.games.iter().zip(&singles) {
            assert_eq!(a.state(), b.state());
        }
    }
}
