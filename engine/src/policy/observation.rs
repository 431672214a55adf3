//! The observation a feedback controller (and the Gymnasium environment)
//! sees of a game.
//!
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

/// Length of an observation.
pub const OBS_DIM: usize = 85;
/// Every observation entry lies in `[-OBS_CLIP, OBS_CLIP]`.
pub const OBS_CLIP: f64 = 10.0;
/// The track's y in world units (the game's floor level).
pub use crate::qwop::TRACK_Y;

const POS_SCALE: f64 = 5.0;
const VEL_SCALE: f64 = 10.0;
const OMEGA_SCALE: f64 = 5.0;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::spawn_game;

    #[test]
    fn observation_is_bounded_and_finite() {
        let g = spawn_game();
        let mut obs = [0.0; OBS_DIM];
        observe(&g.state(), g.updates, 30.0, &mut obs);
        assert!(obs.iter().all(|v| v.is_finite() && v.abs() <= OBS_CLIP));
        assert_eq!(obs[84], 1.0);
    }
}
