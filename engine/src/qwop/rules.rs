//! One game update in the game's order (the game spec, shared/spec/qwop.md,
//! section 9), the keys (section 8) and the fall and finish rules (sections
//! 9.1 and 9.2).

use serde::{Deserialize, Serialize};
use std::sync::OnceLock;

use super::layout::{
    build_world, JointId, Layout, CAMERA_LEAD, CAMERA_MAX_PX, CAMERA_MIN_PX, CAMERA_RISE_Y,
    CAMERA_Y_OFFSET_PX, FALL_PARTS, FINISH_LINE_PX, HEAD, JUMP_LINE_PX, LEFT_FOOT, PIXELS_PER_UNIT,
    SCREEN_WIDTH_PX, TORSO, TRACK_SEGMENT_WIDTH, TRACK_Y,
};
use super::{KEY_O, KEY_P, KEY_Q, KEY_W, PHYSICS_DT, UPDATE_SECONDS};
use crate::body::Tag;
use crate::math::Vec2;
use crate::world::World;

/// How a run stands.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Running = 0,
    Fallen = 1,
    Finished = 2,
}

/// What one update changed, for callers that stop at the end of a game.
#[derive(Clone, Copy, Debug)]
pub struct UpdateReport {
    pub ended_now: bool,
}

/// The game: world plus the game's own state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Game {
    pub world: World,
    pub layout: Layout,
    pub(crate) cam_x: f64,
    pub(crate) cam_y: f64,
    pub score: f64,
    pub(crate) score_time: f64,
    pub fallen: bool,
    pub(crate) jumped: bool,
    pub finished: bool,
    pub ended: bool,
    pub(crate) paused: bool,
    pub updates: u32,
    pub(crate) end_update: Option<u32>,
}

/// JavaScript's `Math.round`: half rounds up.
fn js_round(x: f64) -> f64 {
    (x + 0.5).floor()
}

impl Default for Game {
    fn default() -> Self {
        Game::new()
    }
}

impl Game {
    /// A fresh game, as after a page load and the first click.
    pub fn new() -> Game {
        let (world, layout) = build_world();
        let mut g = Game {
            world,
            layout,
            cam_x: -200.0,
            cam_y: -200.0,
            score: 0.0,
            score_time: 0.0,
            fallen: false,
            jumped: false,
            finished: false,
            ended: false,
            paused: false,
            updates: 0,
            end_update: None,
        };
        g.score = js_round(g.part(TORSO).c.x) / 10.0;
        g
    }

    /// A fresh game whose first click came `n` updates after the runner
    /// appeared (the game spec, shared/spec/qwop.md, section 8: the head
    /// torque). Each update before the click runs the game's update without the
    /// physics step, so only the head's torque moves: it gains
    /// −4 · (θ_head + 0.2) each time, and the first step carries all of it.
    /// `n = 0` is [`Game::new`]; a person's game always has `n > 0`.
    pub fn with_pre_click_updates(n: u32) -> Game {
        let mut g = Game::new();
        g.pre_click_updates(n);
        g
    }

    /// Runs `n` of the updates the game runs before the first click, with no
    /// keys held: the floor follows the pre-click camera, the head torque
    /// accumulates, and the world does not step, so the timer and the update
    /// count stay at 0.
    pub fn pre_click_updates(&mut self, n: u32) {
        for _ in 0..n {
            self.reposition_floor();
            self.accumulate_head_torque();
            self.apply_keys(0);
        }
    }

    fn accumulate_head_torque(&mut self) {
        if !self.fallen {
            let head = self.layout.parts[HEAD];
            let a = self.world.bodies[head].a;
            self.world.bodies[head].apply_torque(-4.0 * (a + 0.2));
        }
    }

    /// Whether this game could have been reached by playing: its world is
    /// well formed (see [`World::check_consistent`]) with the structure of a
    /// freshly built game (the same bodies, joints and layout), its numbers
    /// are finite and its flags agree with each other. A decoded snapshot is
    /// refused otherwise, so that nothing later can panic or loop on it.
    pub fn check_consistent(&self) -> Result<(), &'static str> {
        static BUILT: OnceLock<(World, Layout)> = OnceLock::new();
        let (world, layout) = BUILT.get_or_init(build_world);
        self.world.check_consistent()?;
        if !self.world.same_structure(world) {
            return Err("the world's bodies or joints are not the game's");
        }
        if self.layout != *layout {
            return Err("the layout is not the game's");
        }
        let numbers = [self.cam_x, self.cam_y, self.score, self.score_time];
        if !numbers.iter().all(|v| v.is_finite()) {
            return Err("the camera, score or timer is not finite");
        }
        if self.ended != (self.fallen || self.finished)
            || (self.finished && !self.jumped)
            || (self.paused && !self.finished)
        {
            return Err("the game's end flags disagree");
        }
        match self.end_update {
            Some(u) if !self.ended || u > self.updates => {
                Err("the game's end update is after its update count")
            }
            None if self.ended => Err("an ended game has no end update"),
            _ => Ok(()),
        }
    }

    #[inline]
    pub fn part(&self, p: usize) -> &crate::body::Body {
        &self.world.bodies[self.layout.parts[p]]
    }

    pub fn status(&self) -> Status {
        if self.finished {
            Status::Finished
        } else if self.fallen {
            Status::Fallen
        } else {
            Status::Running
        }
    }

    /// The (x, y, angle, vx, vy, omega) of every part in public order.
    pub fn state(&self) -> [[f64; 6]; 12] {
        let mut out = [[0.0; 6]; 12];
        for (p, row) in out.iter_mut().enumerate() {
            let b = self.part(p);
            *row = [b.c.x, b.c.y, b.a, b.v.x, b.v.y, b.w];
        }
        out
    }

    pub fn head_torque(&self) -> f64 {
        self.part(HEAD).torque
    }

    fn joint_mut(&mut self, j: JointId) -> &mut crate::revolute::RevoluteJoint {
        let idx = self.layout.joints[j as usize];
        &mut self.world.joints[idx]
    }

    fn apply_keys(&mut self, mask: u8) {
        // Q beats W and O beats P (see `effective_mask`).
        let m = super::effective_mask(mask);
        let (q, w, o, p) = (
            m & KEY_Q != 0,
            m & KEY_W != 0,
            m & KEY_O != 0,
            m & KEY_P != 0,
        );
        let (hip, shoulder) = if q {
            (2.5, 2.0)
        } else if w {
            (-2.5, -2.0)
        } else {
            (0.0, 0.0)
        };
        self.joint_mut(JointId::RightHip).motor_speed = hip;
        self.joint_mut(JointId::LeftHip).motor_speed = -hip;
        self.joint_mut(JointId::RightShoulder).motor_speed = -shoulder;
        self.joint_mut(JointId::LeftShoulder).motor_speed = shoulder;
        // The elbow speeds the game sets act on disabled motors: no effect.
        if o {
            self.joint_mut(JointId::RightKnee).motor_speed = 2.5;
            self.joint_mut(JointId::LeftKnee).motor_speed = -2.5;
            self.set_hip_limits((-1.0, 1.0), (-1.3, 0.7));
        } else if p {
            self.joint_mut(JointId::RightKnee).motor_speed = -2.5;
            self.joint_mut(JointId::LeftKnee).motor_speed = 2.5;
            self.set_hip_limits((-1.5, 0.5), (-0.8, 1.2));
        } else {
            self.joint_mut(JointId::RightKnee).motor_speed = 0.0;
            self.joint_mut(JointId::LeftKnee).motor_speed = 0.0;
        }
    }

    /// Sets the (lower, upper) limits of the left and the right hip.
    fn set_hip_limits(&mut self, left: (f64, f64), right: (f64, f64)) {
        for (id, (lower, upper)) in [(JointId::LeftHip, left), (JointId::RightHip, right)] {
            let hip = self.joint_mut(id);
            hip.lower = lower;
            hip.upper = upper;
        }
    }

    fn end_game(&mut self) {
        self.ended = true;
        self.end_update = Some(self.updates);
        for j in [JointId::LeftHip, JointId::RightHip] {
            let jm = self.joint_mut(j);
            jm.motor_speed = 0.0;
            jm.enable_motor = false;
        }
        for j in [
            JointId::LeftKnee,
            JointId::RightKnee,
            JointId::LeftShoulder,
            JointId::RightShoulder,
        ] {
            let jm = self.joint_mut(j);
            jm.enable_limit = false;
            jm.enable_motor = false;
        }
    }

    fn reposition_floor(&mut self) {
        let k = (self.cam_x / SCREEN_WIDTH_PX).floor();
        for i in 0..self.layout.track.len() {
            let id = self.layout.track[i];
            let x = (k + i as f64) * TRACK_SEGMENT_WIDTH;
            if self.world.bodies[id].c.x != x {
                self.world
                    .set_position_and_angle(id, Vec2::new(x, TRACK_Y), 0.0);
            }
        }
    }

    fn handle_events(&mut self) {
        let events = std::mem::take(&mut self.world.events);
        for e in &events {
            if self.world.bodies[e.a].tag != Tag::Track {
                continue;
            }
            let Tag::Part(part) = self.world.bodies[e.b].tag else {
                continue;
            };
            if FALL_PARTS.contains(&part) && !self.fallen {
                self.fallen = true;
                self.score = js_round(e.max_x) / 10.0;
                if self.jumped && !self.finished {
                    self.finished = true;
                }
            }
            if part == LEFT_FOOT && !self.ended && !self.fallen {
                if !self.jumped && e.max_x * PIXELS_PER_UNIT > JUMP_LINE_PX {
                    self.jumped = true;
                }
                if self.jumped && !self.finished && e.max_x * PIXELS_PER_UNIT > FINISH_LINE_PX {
                    self.finished = true;
                    self.score = js_round(e.max_x) / 10.0;
                }
            }
        }
        let mut events = events;
        events.clear();
        self.world.events = events;
    }

    /// One game update with the given key mask (Q = 8, W = 4, O = 2, P = 1).
    pub fn update(&mut self, mask: u8) -> UpdateReport {
        let was_ended = self.ended;
        if self.before_step(mask) {
            self.world.step(PHYSICS_DT);
            self.handle_events();
        }
        self.after_step(was_ended)
    }

    /// One update of each present one of `L` games with its mask: the same
    /// as [`Game::update`] on each, their physics stepped in lock-step
    /// ([`World::step_lanes`]). An empty lane's report says nothing ended.
    pub fn update_lanes<const L: usize>(
        games: &mut [Option<&mut Game>; L],
        masks: [u8; L],
    ) -> [UpdateReport; L] {
        let mut was_ended = [false; L];
        let mut steps = [false; L];
        for (i, g) in games.iter_mut().enumerate() {
            if let Some(g) = g {
                was_ended[i] = g.ended;
                steps[i] = g.before_step(masks[i]);
            }
        }
        {
            // A paused (finished) game does not step.
            let mut worlds: [Option<&mut World>; L] = std::array::from_fn(|_| None);
            for ((w, g), &s) in worlds.iter_mut().zip(games.iter_mut()).zip(&steps) {
                if let (true, Some(g)) = (s, g.as_deref_mut()) {
                    *w = Some(&mut g.world);
                }
            }
            World::step_lanes(&mut worlds, PHYSICS_DT);
        }
        std::array::from_fn(|i| match games[i].as_deref_mut() {
            Some(g) => {
                if steps[i] {
                    g.handle_events();
                }
                g.after_step(was_ended[i])
            }
            None => UpdateReport { ended_now: false },
        })
    }

    /// The update's work before the physics step: the clock, the floor, the
    /// head's torque and the keys. Whether the world steps (not paused).
    fn before_step(&mut self, mask: u8) -> bool {
        if !self.paused && !self.ended {
            self.score_time += UPDATE_SECONDS;
        }
        self.reposition_floor();
        self.accumulate_head_torque();
        self.apply_keys(mask);
        if self.paused {
            return false;
        }
        self.updates += 1;
        true
    }

    /// The update's work after the physics step: camera, score and the end.
    fn after_step(&mut self, was_ended: bool) -> UpdateReport {
        let torso = self.part(TORSO).c;
        if torso.y < CAMERA_RISE_Y {
            self.cam_y = torso.y * PIXELS_PER_UNIT - CAMERA_Y_OFFSET_PX;
        } else if !self.fallen {
            self.cam_x =
                ((torso.x - CAMERA_LEAD) * PIXELS_PER_UNIT).clamp(CAMERA_MIN_PX, CAMERA_MAX_PX);
        }
        if !self.finished {
            self.score = js_round(torso.x) / 10.0;
        }
        if self.finished && !self.ended {
            self.paused = true;
            self.end_game();
        } else if self.fallen && !self.ended {
            self.end_game();
        }
        UpdateReport {
            ended_now: self.ended && !was_ended,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qwop::layout::PART_NAMES;

    /// Moves the whole runner by `dx` and puts the camera (and so the floor)
    /// under it, as if it had run there.
    fn runner_at(dx: f64) -> Game {
        let mut g = Game::new();
        for p in 0..PART_NAMES.len() {
            let id = g.layout.parts[p];
            let b = &g.world.bodies[id];
            let (c, a) = (b.c, b.a);
            g.world
                .set_position_and_angle(id, Vec2::new(c.x + dx, c.y), a);
        }
        g.cam_x = (g.part(TORSO).c.x - CAMERA_LEAD) * PIXELS_PER_UNIT;
        g
    }

    fn left_foot_x(g: &Game) -> f64 {
        g.part(LEFT_FOOT).c.x
    }

    #[test]
    fn spawn_score_and_clock() {
        let g = Game::new();
        assert_eq!(g.score, 0.3);
        assert_eq!(g.score_time, 0.0);
        assert!(!g.fallen && !g.finished && !g.ended);
    }

    #[test]
    fn updates_before_the_click_add_head_torque_and_nothing_else() {
        let spawn = Game::new();
        let late = Game::with_pre_click_updates(4);
        assert_eq!(late.state(), spawn.state());
        assert_eq!((late.updates, late.score_time), (0, 0.0));
        let theta = spawn.part(HEAD).a;
        let mut torque = spawn.head_torque();
        for _ in 0..4 {
            torque += -4.0 * (theta + 0.2);
        }
        assert_eq!(late.head_torque(), torque);
        let mut a = Game::with_pre_click_updates(0);
        let mut b = Game::new();
        a.update(KEY_Q);
        b.update(KEY_Q);
        assert_eq!(
            a.state(),
            b.state(),
            "0 updates before the click is the plain game"
        );
    }

    #[test]
    fn left_foot_landing_beyond_100m_finishes_and_freezes() {
        let mut g = runner_at(1000.5 - 3.93);
        assert!(left_foot_x(&g) > 1000.0);
        for _ in 0..30 {
            g.update(0);
            if g.ended {
                break;
            }
        }
        assert!(
            g.jumped && g.finished && g.ended && g.paused,
            "finished: {:?}",
            g.status()
        );
        assert!(g.score >= 100.0, "score {}", g.score);
        let (score, time, state) = (g.score, g.score_time, g.state());
        for _ in 0..10 {
            g.update(8);
        }
        // The world pauses after a finish: nothing moves, the clock stops.
        assert_eq!(g.score, score);
        assert_eq!(g.score_time, time);
        assert_eq!(g.state(), state);
    }

    #[test]
    fn landing_between_98_9_and_100m_only_jumps() {
        let mut g = runner_at(995.0 - 3.93);
        for _ in 0..30 {
            g.update(0);
        }
        assert!(g.jumped, "the left foot touched beyond 98.9 m");
        assert!(!g.finished && !g.ended);
    }

    #[test]
    fn fall_after_jump_counts_as_a_finish() {
        let mut g = runner_at(995.0 - 3.93);
        for _ in 0..30 {
            g.update(0);
        }
        assert!(g.jumped && !g.ended);
        // Holding O alone topples the runner.
        for _ in 0..200 {
            g.update(KEY_O);
            if g.ended {
                break;
            }
        }
        assert!(g.fallen && g.finished, "status {:?}", g.status());
    }

    #[test]
    fn only_the_left_foot_on_the_track_finishes() {
        use crate::contact::BeginContact;
        let mut g = Game::new();
        let track = g.layout.track[1];
        let event = |part: usize| BeginContact {
            a: track,
            b: g.layout.parts[part],
            max_x: 1001.0,
        };
        let (right, left, torso) = (event(11), event(LEFT_FOOT), event(TORSO));
        g.world.events.push(right);
        g.world.events.push(torso);
        g.handle_events();
        assert!(
            !g.jumped && !g.finished && !g.fallen,
            "right foot and torso never count"
        );
        g.world.events.push(left);
        g.handle_events();
        assert!(g.jumped && g.finished);
        assert_eq!(g.score, 100.1);
    }

    #[test]
    fn head_arms_and_forearms_fall_but_legs_do_not() {
        use crate::contact::BeginContact;
        for (part, name) in PART_NAMES.iter().enumerate() {
            let mut g = Game::new();
            let track = g.layout.track[1];
            g.world.events.push(BeginContact {
                a: track,
                b: g.layout.parts[part],
                max_x: 3.0,
            });
            g.handle_events();
            assert_eq!(g.fallen, FALL_PARTS.contains(&part), "{name}");
        }
        // A contact whose fixture A is not the track never counts.
        let mut g = Game::new();
        let block = g.layout.block;
        g.world.events.push(BeginContact {
            a: block,
            b: g.layout.parts[HEAD],
            max_x: -40.0,
        });
        g.handle_events();
        assert!(!g.fallen);
    }

    #[test]
    fn fall_freezes_camera_and_ends_game_but_physics_runs_on() {
        let mut g = Game::new();
        let mut n = 0;
        while !g.ended && n < 200 {
            g.update(KEY_O);
            n += 1;
        }
        assert!(g.fallen && !g.finished);
        assert_eq!(g.end_update, Some(48));
        let cam = g.cam_x;
        let time = g.score_time;
        let before = g.state();
        for _ in 0..5 {
            g.update(0);
        }
        assert_eq!(g.cam_x, cam, "the camera freezes after a fall");
        assert_eq!(g.score_time, time, "the timer stops at the end");
        assert_ne!(g.state(), before, "physics keeps running after a fall");
        let hip = &g.world.joints[g.layout.joints[JointId::LeftHip as usize]];
        assert!(!hip.enable_motor && hip.enable_limit);
        let knee = &g.world.joints[g.layout.joints[JointId::LeftKnee as usize]];
        assert!(!knee.enable_motor && !knee.enable_limit);
    }

    #[test]
    fn hurdle_sleeps_until_touched() {
        let g0 = Game::new();
        assert!(!g0.world.bodies[g0.layout.hurdle_top].awake);
        // Drop the runner onto the hurdle.
        let mut g = runner_at(500.0 - 2.5);
        for p in 0..PART_NAMES.len() {
            let id = g.layout.parts[p];
            let (c, a) = (g.world.bodies[id].c, g.world.bodies[id].a);
            g.world
                .set_position_and_angle(id, Vec2::new(c.x, c.y - 6.0), a);
        }
        let top0 = g.world.bodies[g.layout.hurdle_top].c;
        for _ in 0..60 {
            g.update(0);
        }
        let top = &g.world.bodies[g.layout.hurdle_top];
        assert!(top.c != top0, "the hurdle moved once the runner hit it");
    }
}
