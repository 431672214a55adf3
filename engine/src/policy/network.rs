//! The policy network: a genome's clock gene and weights, and the keys they
//! press for an observation.
//!
//! A genome is a vector of `f64`: a clock gene `g` (period
//! `30 * 2^clamp(g, -2, 2)` updates, 0.25 to 4 game seconds), then the
//! weights. With `hidden = 0` the policy is linear, `z = b + s W x`; with
//! `hidden = h > 0` it is `z = b2 + s2 W2 tanh(b1 + s1 W1 x)`, where `s`
//! is `1 / sqrt(fan-in)` so that weights of unit size give logits of unit
//! size. Key k (Q, W, O, P) is held while `z_k > 0`. Matrices are row-major
//! (one row per output), laid out in the order W1, b1, W2, b2 (or W, b).
//! The policy decides every `decision_interval` updates and holds its keys
//! in between (the environment's frame skip).

use super::observation::OBS_DIM;
use crate::qwop::{KEY_O, KEY_P, KEY_Q, KEY_W};

/// Keys of the four policy outputs, in order.
pub const OUTPUT_KEYS: [u8; 4] = [KEY_Q, KEY_W, KEY_O, KEY_P];
/// Clock period of a clock gene of 0, in updates (one game second).
pub const BASE_PERIOD_UPDATES: f64 = 30.0;

/// The clock period (in updates) a clock gene encodes.
pub fn clock_period(gene: f64) -> f64 {
    let g = if gene.is_nan() {
        0.0
    } else {
        gene.clamp(-2.0, 2.0)
    };
    BASE_PERIOD_UPDATES * libm::exp2(g)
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
    pub(crate) period: f64,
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

    /// Updates each decision holds its keys for.
    pub fn decision_interval(&self) -> usize {
        self.spec.decision_interval.max(1)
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
