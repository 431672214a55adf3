//! Feedback controllers run inside the engine's update loop: the observation
//! they see ([`observation`]), the policy network that turns it into keys
//! ([`network`]), whole runs of many policies across threads (here), and a
//! vector of games stepped together for the Gymnasium environment
//! ([`vec_game`]).

mod learned;
mod network;
mod observation;
mod vec_game;

pub use learned::n_params as learned_n_params;
pub use learned::{
    features, layer_sizes, run_pilots, Course, Net, Pilot, PilotRun, RunStart, FEATURES,
};
pub use network::{
    clock_period, mask_of_logits, Policy, PolicySpec, BASE_PERIOD_UPDATES, OUTPUT_KEYS,
};
pub use observation::{observe, OBS_CLIP, OBS_DIM, TRACK_Y};
pub use vec_game::{step_game, VecGame};

use crate::qwop::Game;
use crate::rollout::run_parallel;
use crate::run::{play, spawn_game, RunResult};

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
    let mut obs = [0.0; OBS_DIM];
    let mut mask = 0u8;
    let keys = |u: usize, game: &Game| {
        if u.is_multiple_of(interval) {
            observe(&game.state(), game.updates, policy.period, &mut obs);
            mask = policy.act(&obs);
        }
        mask
    };
    let after = |u: usize, _: &Game, mask: u8| {
        if let Some(m) = masks.as_deref_mut() {
            m[u] = mask;
        }
    };
    play(&mut spawn_game(), 0, max_updates, keys, after)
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
        let s = crate::rollout::run_one(masks, r.updates as usize, false, 0, None);
        assert_eq!(s.distance.to_bits(), r.distance.to_bits());
        assert_eq!(s.updates, r.updates);
    }
}
