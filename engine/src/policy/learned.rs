//! Learned closed-loop policies (`totter train-policy`) and the perturbed
//! starts they are judged on.
//!
//! A learned policy is a multilayer perceptron over [`FEATURES`] numbers: the
//! observation of [`observe`] (with a clock of `period` updates) followed by
//! the game's time (`updates / 1500`) and the torso's x (`x / 1000`, about the
//! fraction of the race run), so that it knows when the hurdle comes. Its
//! parameters are one `f64` vector: the input's offset and scale (`D` each;
//! the network sees `(x - offset) * scale`), then per layer its weights
//! (row-major, one row per output) and biases. Hidden layers are `tanh`, the
//! last layer gives the four logits (Q, W, O, P); a key is held while its
//! logit is above 0. The policy decides every `interval` updates and holds
//! its keys in between.
//!
//! A [`Pilot`] drives a run: such a network, or an open-loop schedule (the
//! same harness judges both). A run starts from a game (spawn after
//! `pre_click` updates, or any state), may first press forced keys, and then
//! follows its pilot; with `delay_prob > 0` each change of the held keys is,
//! with that probability, applied one update late (a draw of the run's own
//! generator per change). Runs are played in lock-step lanes on several
//! threads ([`crate::rollout::play_shared`]); each run's bits are its own.

use super::network::mask_of_logits;
use super::observation::{observe, OBS_DIM};
use crate::lockstep::LaneRun;
use crate::qwop::Game;
use crate::run::{Outcome, RunResult};

/// Inputs of a learned policy: the observation, the time and the torso's x.
pub const FEATURES: usize = OBS_DIM + 2;
/// Updates that the time feature divides by (50 game seconds).
pub const TIME_SCALE: f64 = 1500.0;
/// World units that the torso-x feature divides by (about 100 m).
pub const X_SCALE: f64 = 1000.0;

/// The features of a game (see the module docs).
pub fn features(game: &Game, period: f64, out: &mut [f64; FEATURES]) {
    let state = game.state();
    let mut obs = [0.0; OBS_DIM];
    observe(&state, game.updates, period, &mut obs);
    out[..OBS_DIM].copy_from_slice(&obs);
    out[OBS_DIM] = game.updates as f64 / TIME_SCALE;
    let x = state[0][0] / X_SCALE;
    out[OBS_DIM + 1] = if x.is_finite() {
        x.clamp(-10.0, 10.0)
    } else {
        0.0
    };
}

/// The layer sizes of a network: `FEATURES`, the hidden sizes, then 4.
pub fn layer_sizes(hidden: &[usize]) -> Vec<usize> {
    let mut sizes = vec![FEATURES];
    sizes.extend_from_slice(hidden);
    sizes.push(4);
    sizes
}

/// Parameters of a network with these hidden layer sizes.
pub fn n_params(hidden: &[usize]) -> usize {
    let sizes = layer_sizes(hidden);
    2 * FEATURES + sizes.windows(2).map(|w| w[1] * w[0] + w[1]).sum::<usize>()
}

/// A network over borrowed parameters.
#[derive(Clone, Debug)]
pub struct Net<'a> {
    sizes: Vec<usize>,
    params: &'a [f64],
}

impl<'a> Net<'a> {
    /// A network with `hidden` layer sizes over `params` (length [`n_params`]).
    pub fn new(hidden: &[usize], params: &'a [f64]) -> Net<'a> {
        assert_eq!(params.len(), n_params(hidden), "parameter count");
        Net {
            sizes: layer_sizes(hidden),
            params,
        }
    }

    /// The four logits for the features `x`, in `f64`, summing in index order.
    pub fn logits(&self, x: &[f64; FEATURES]) -> [f64; 4] {
        let (offset, rest) = self.params.split_at(FEATURES);
        let (scale, mut rest) = rest.split_at(FEATURES);
        let mut a: Vec<f64> = (0..FEATURES)
            .map(|i| (x[i] - offset[i]) * scale[i])
            .collect();
        let layers = self.sizes.len() - 1;
        for l in 0..layers {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let (w, r) = rest.split_at(n_in * n_out);
            let (b, r) = r.split_at(n_out);
            rest = r;
            let last = l + 1 == layers;
            a = (0..n_out)
                .map(|j| {
                    let row = &w[j * n_in..(j + 1) * n_in];
                    let z = row.iter().zip(&a).fold(b[j], |s, (p, q)| s + p * q);
                    if last {
                        z
                    } else {
                        libm::tanh(z)
                    }
                })
                .collect();
        }
        [a[0], a[1], a[2], a[3]]
    }
}

/// What chooses a run's keys.
#[derive(Clone, Debug)]
pub enum Pilot<'a> {
    /// A learned network deciding every `interval` updates, its clock of
    /// `period` updates.
    Net {
        net: Net<'a>,
        interval: usize,
        period: f64,
    },
    /// An evolved feedback controller (`totter.gaits.controller`): its own
    /// observation clock and decision interval.
    Controller(super::network::Policy<'a>),
    /// An open-loop schedule (0 past its end).
    Schedule(&'a [u8]),
}

/// The recorded course of a run: the mask held at each update it ran (from
/// its start), and the features at each of its pilot's decisions.
#[derive(Clone, Debug, Default)]
pub struct Course {
    pub masks: Vec<u8>,
    pub features: Vec<f64>,
    /// The update (from spawn) of each decision.
    pub decided_at: Vec<u32>,
    /// The mask the pilot wanted at each decision.
    pub wanted: Vec<u8>,
}

/// One run under a pilot, perturbed by delayed key changes.
pub struct PilotRun<'a> {
    pub index: usize,
    pub game: Game,
    pilot: Pilot<'a>,
    forced: &'a [u8],
    /// Updates (from the run's start) played so far.
    step: usize,
    max_updates: usize,
    wanted: u8,
    held: u8,
    delayed: bool,
    delay_prob: f64,
    rng: u64,
    next: Option<u8>,
    course: Option<Course>,
    record_interval: usize,
    record_period: f64,
}

impl<'a> PilotRun<'a> {
    /// A run of `pilot` from `game` (already clicked), first pressing
    /// `forced`, until the game ends or its update count reaches
    /// `max_updates`. `record` keeps its [`Course`].
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        index: usize,
        game: Game,
        pilot: Pilot<'a>,
        forced: &'a [u8],
        max_updates: usize,
        delay_prob: f64,
        delay_seed: u64,
        record: bool,
    ) -> PilotRun<'a> {
        PilotRun {
            index,
            game,
            pilot,
            forced,
            step: 0,
            max_updates,
            wanted: 0,
            held: 0,
            delayed: false,
            delay_prob,
            rng: delay_seed,
            next: None,
            course: record.then(Course::default),
            record_interval: 1,
            record_period: 30.0,
        }
    }

    /// The pilot's mask for the coming update (deciding when it is time).
    fn pilot_mask(&mut self) -> u8 {
        let u = self.game.updates as usize;
        let since = self.step - self.forced.len().min(self.step);
        let (interval, period) = match &self.pilot {
            Pilot::Net {
                interval, period, ..
            } => (*interval, *period),
            Pilot::Controller(p) => (p.decision_interval(), p.period),
            Pilot::Schedule(_) => (self.record_interval, self.record_period),
        };
        if !since.is_multiple_of(interval) {
            if let Pilot::Schedule(s) = &self.pilot {
                self.wanted = s.get(u).copied().unwrap_or(0);
            }
            return self.wanted;
        }
        // A decision: a network decides; a schedule's course records what it saw.
        let mut x = [0.0; FEATURES];
        let see = !matches!(self.pilot, Pilot::Schedule(_)) || self.course.is_some();
        if see {
            features(&self.game, period, &mut x);
        }
        self.wanted = match &mut self.pilot {
            Pilot::Net { net, .. } => mask_of_logits(&net.logits(&x)),
            Pilot::Controller(policy) => {
                let obs: &[f64; OBS_DIM] = x[..OBS_DIM].try_into().expect("OBS_DIM entries");
                policy.act(obs)
            }
            Pilot::Schedule(s) => s.get(u).copied().unwrap_or(0),
        };
        if let Some(c) = self.course.as_mut() {
            c.features.extend_from_slice(&x);
            c.decided_at.push(u as u32);
            c.wanted.push(self.wanted);
        }
        self.wanted
    }

    /// A schedule's course records its features every `interval` updates with a
    /// clock of `period` updates (as a network of that shape would see them).
    pub fn record_every(mut self, interval: usize, period: f64) -> Self {
        self.record_interval = interval.max(1);
        self.record_period = period;
        self
    }

    /// The next draw of the run's generator in [0, 1) (splitmix64).
    fn draw(&mut self) -> f64 {
        self.rng = self.rng.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.rng;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// How the run ended (or stands, at its time limit).
    pub fn result(&self) -> RunResult {
        let outcome = if self.game.ended {
            Outcome::of_ended(&self.game)
        } else {
            Outcome::Timeout
        };
        RunResult {
            outcome,
            updates: self.game.updates,
            distance: self.game.score,
            game_seconds: self.game.score_time,
        }
    }

    /// The recorded course (empty unless recorded).
    pub fn take_course(&mut self) -> Course {
        self.course.take().unwrap_or_default()
    }
}

impl LaneRun for PilotRun<'_> {
    fn game(&mut self) -> &mut Game {
        &mut self.game
    }

    fn next_mask(&mut self) -> Option<u8> {
        if self.game.ended || self.game.updates as usize >= self.max_updates {
            return None;
        }
        if let Some(m) = self.next {
            return Some(m);
        }
        let mask = if self.step < self.forced.len() {
            self.held = self.forced[self.step];
            self.held
        } else {
            let want = self.pilot_mask();
            if want != self.held {
                if !self.delayed && self.delay_prob > 0.0 && self.draw() < self.delay_prob {
                    self.delayed = true; // this change comes one update late
                } else {
                    self.held = want;
                    self.delayed = false;
                }
            }
            self.held
        };
        self.next = Some(mask);
        Some(mask)
    }

    fn after_update(&mut self, mask: u8) {
        self.next = None;
        self.step += 1;
        if let Some(c) = self.course.as_mut() {
            c.masks.push(mask);
        }
    }
}

/// Where one run of a batch starts and what perturbs it.
#[derive(Clone, Copy, Debug)]
pub struct RunStart<'a> {
    /// Index of its pilot.
    pub pilot: usize,
    /// Index of its start game.
    pub game: usize,
    /// Keys pressed before the pilot takes over (never delayed).
    pub forced: &'a [u8],
    /// Seed of its delay generator.
    pub delay_seed: u64,
    /// Most updates it plays from its start (`usize::MAX`: to `max_updates`).
    pub limit: usize,
}

/// Plays every run of `starts` (copies of its start game, driven by its
/// pilot) until its game ends or reaches `max_updates` updates from spawn,
/// in lock-step lanes on `threads` threads. Returns each run's result and,
/// with `record`, its course, in run order: the same for any `threads` and
/// `lanes`.
#[allow(clippy::too_many_arguments)]
pub fn run_pilots(
    pilots: &[Pilot<'_>],
    games: &[Game],
    starts: &[RunStart<'_>],
    max_updates: usize,
    delay_prob: f64,
    record: bool,
    (threads, lanes): (usize, usize),
    (interval, period): (usize, f64),
) -> Vec<(RunResult, Course)> {
    crate::rollout::play_shared(
        starts.len(),
        threads,
        lanes,
        |i| {
            let s = starts[i];
            let game = games[s.game].clone();
            let limit = (game.updates as usize).saturating_add(s.limit);
            PilotRun::new(
                i,
                game,
                pilots[s.pilot].clone(),
                s.forced,
                max_updates.min(limit),
                delay_prob,
                s.delay_seed,
                record,
            )
            .record_every(interval, period)
        },
        |mut r| {
            let course = r.take_course();
            (r.index, (r.result(), course))
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lockstep::{self};
    use crate::run::{spawn_game, spawn_game_after};

    fn net_params(hidden: &[usize], seed: u64) -> Vec<f64> {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut p: Vec<f64> = (0..n_params(hidden))
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 7;
                x ^= x << 17;
                (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
            })
            .collect();
        p[FEATURES..2 * FEATURES].fill(1.0);
        p
    }

    fn play(runs: Vec<PilotRun<'_>>, lanes: usize) -> Vec<(RunResult, Course)> {
        let mut out = Vec::new();
        lockstep::play(runs, lanes, |mut r| {
            let c = r.take_course();
            out.push((r.index, r.result(), c));
        });
        out.sort_by_key(|o| o.0);
        out.into_iter().map(|(_, r, c)| (r, c)).collect()
    }

    /// A recorded run of a schedule from spawn, its changes late with `prob`.
    fn play_schedule(sched: &[u8], prob: f64, seed: u64) -> (RunResult, Course) {
        let pilot = Pilot::Schedule(sched);
        let run = PilotRun::new(0, spawn_game(), pilot, &[], sched.len(), prob, seed, true);
        play(vec![run], 1).remove(0)
    }

    #[test]
    fn a_schedule_without_delays_is_the_schedule() {
        let sched: Vec<u8> = (0..200).map(|u| ((u / 11) % 16) as u8).collect();
        let (r, c) = play_schedule(&sched, 0.0, 1);
        let mut g = spawn_game();
        let ran = crate::run::press(&mut g, sched.iter().copied());
        assert_eq!(r.updates, ran);
        assert_eq!(c.masks, sched[..ran as usize].to_vec());
        assert_eq!(r.distance.to_bits(), g.score.to_bits());
    }

    #[test]
    fn delays_hold_the_old_keys_one_update() {
        let sched: Vec<u8> = (0..300).map(|u| ((u / 7) % 16) as u8).collect();
        let (_, c) = play_schedule(&sched, 0.5, 9);
        let mut late = 0;
        for u in 1..c.masks.len() {
            if c.masks[u] != sched[u] {
                late += 1;
                // A late change holds the previous update's keys, then catches up.
                assert_eq!(c.masks[u], c.masks[u - 1]);
                assert_eq!(c.masks[u + 1], sched[u + 1]);
            }
        }
        let changes = (1..c.masks.len())
            .filter(|&u| sched[u] != sched[u - 1])
            .count();
        assert!(
            changes >= 8,
            "the run is long enough to judge ({changes} changes)"
        );
        assert!(
            4 * late >= changes && 4 * late <= 3 * changes,
            "about half of {changes} changes are late, got {late}"
        );
    }

    #[test]
    fn lanes_and_order_do_not_change_a_run() {
        let hidden = [8];
        let p = net_params(&hidden, 3);
        let make = || -> Vec<PilotRun<'_>> {
            (0..7)
                .map(|i| {
                    let pilot = Pilot::Net {
                        net: Net::new(&hidden, &p),
                        interval: 2,
                        period: 30.0,
                    };
                    let game = spawn_game_after(i as u32 * 5);
                    PilotRun::new(i, game, pilot, &[], 250, 0.1, i as u64, true)
                })
                .collect()
        };
        let one = play(make(), 1);
        let four = play(make(), 4);
        let games: Vec<Game> = (0..7).map(|i| spawn_game_after(i * 5)).collect();
        let pilot = Pilot::Net {
            net: Net::new(&hidden, &p),
            interval: 2,
            period: 30.0,
        };
        let starts: Vec<RunStart<'_>> = (0..7)
            .map(|i| RunStart {
                pilot: 0,
                game: i,
                forced: &[],
                delay_seed: i as u64,
                limit: usize::MAX,
            })
            .collect();
        let threaded = run_pilots(&[pilot], &games, &starts, 250, 0.1, true, (2, 8), (2, 30.0));
        for ((a, ca), (b, cb)) in one.iter().zip(&threaded) {
            assert_eq!(a.distance.to_bits(), b.distance.to_bits());
            assert_eq!(ca.masks, cb.masks);
        }
        for ((a, ca), (b, cb)) in one.iter().zip(&four) {
            assert_eq!(a.updates, b.updates);
            assert_eq!(a.distance.to_bits(), b.distance.to_bits());
            assert_eq!(ca.masks, cb.masks);
            assert_eq!(ca.features, cb.features);
        }
    }
}
