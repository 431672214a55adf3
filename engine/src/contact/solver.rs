//! The contact constraint solver: friction before normal, the two-point block solver,
//! and per-point position correction with "equalized" masses.

use crate::body::Body;
use crate::collide::{world_manifold, Manifold, ManifoldKind};
use crate::math::{clamp, game_max, game_min, Mat22, Vec2};
use crate::step::{pair_mut, StepInfo, LINEAR_SLOP};

pub const MAX_LINEAR_CORRECTION: f64 = 0.2;
pub const VELOCITY_THRESHOLD: f64 = 1.0;
/// The game's contact Baumgarte factor (stock engines use 0.2).
pub const CONTACT_BAUMGARTE: f64 = 1.0;

#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct ConstraintPoint {
    pub(crate) local_point: Vec2,
    pub(crate) ra: Vec2,
    pub(crate) rb: Vec2,
    pub(crate) normal_impulse: f64,
    pub(crate) tangent_impulse: f64,
    pub(crate) normal_mass: f64,
    pub(crate) tangent_mass: f64,
    pub(crate) equalized_mass: f64,
    pub(crate) velocity_bias: f64,
}

#[derive(Clone, Debug)]
pub(crate) struct ContactConstraint {
    pub(crate) contact: usize,
    pub(crate) a: usize,
    pub(crate) b: usize,
    pub(crate) normal: Vec2,
    pub(crate) local_normal: Vec2,
    pub(crate) local_point: Vec2,
    pub(crate) kind: ManifoldKind,
    pub(crate) radius: f64,
    pub(crate) friction: f64,
    pub(crate) restitution: f64,
    pub(crate) points: [ConstraintPoint; 2],
    pub(crate) count: usize,
    pub(crate) k: Mat22,
    pub(crate) normal_mass: Mat22,
}

impl ContactConstraint {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        contact: usize,
        a: usize,
        b: usize,
        m: &Manifold,
        bodies: &[Body],
    ) -> ContactConstraint {
        let ba = &bodies[a];
        let bb = &bodies[b];
        let ra = ba.shape.radius;
        let rb = bb.shape.radius;
        let friction = (ba.friction * bb.friction).sqrt();
        let restitution = game_max(ba.restitution, bb.restitution);
        let (normal, wp) = world_manifold(m, &ba.xf, ra, &bb.xf, rb);
        let mut cc = ContactConstraint {
            contact,
            a,
            b,
            normal,
            local_normal: m.local_normal,
            local_point: m.local_point,
            kind: m.kind,
            radius: ra + rb,
            friction,
            restitution,
            points: [ConstraintPoint::default(); 2],
            count: m.count,
            k: Mat22::default(),
            normal_mass: Mat22::default(),
        };
        let (nx, ny) = (normal.x, normal.y);
        for ((p, mp), w) in cc.points.iter_mut().zip(&m.points[..m.count]).zip(wp) {
            p.normal_impulse = mp.normal_impulse;
            p.tangent_impulse = mp.tangent_impulse;
            p.local_point = mp.local_point;
            p.ra = Vec2::new(w.x - ba.c.x, w.y - ba.c.y);
            p.rb = Vec2::new(w.x - bb.c.x, w.y - bb.c.y);
            let mut rn_a = p.ra.x * ny - p.ra.y * nx;
            let mut rn_b = p.rb.x * ny - p.rb.y * nx;
            rn_a *= rn_a;
            rn_b *= rn_b;
            let k_normal = ba.inv_mass + bb.inv_mass + ba.inv_i * rn_a + bb.inv_i * rn_b;
            p.normal_mass = 1.0 / k_normal;
            let mut k_eq = ba.mass * ba.inv_mass + bb.mass * bb.inv_mass;
            k_eq += ba.mass * ba.inv_i * rn_a + bb.mass * bb.inv_i * rn_b;
            p.equalized_mass = 1.0 / k_eq;
            let (tx, ty) = (ny, -nx);
            let mut rt_a = p.ra.x * ty - p.ra.y * tx;
            let mut rt_b = p.rb.x * ty - p.rb.y * tx;
            rt_a *= rt_a;
            rt_b *= rt_b;
            let k_tangent = ba.inv_mass + bb.inv_mass + ba.inv_i * rt_a + bb.inv_i * rt_b;
            p.tangent_mass = 1.0 / k_tangent;
            p.velocity_bias = 0.0;
            let dvx = bb.v.x + (-bb.w * p.rb.y) - ba.v.x - (-ba.w * p.ra.y);
            let dvy = bb.v.y + (bb.w * p.rb.x) - ba.v.y - (ba.w * p.ra.x);
            let v_rel = nx * dvx + ny * dvy;
            if v_rel < -VELOCITY_THRESHOLD {
                p.velocity_bias += -cc.restitution * v_rel;
            }
        }
        if cc.count == 2 {
            let (p1, p2) = (cc.points[0], cc.points[1]);
            let (ima, iia, imb, iib) = (ba.inv_mass, ba.inv_i, bb.inv_mass, bb.inv_i);
            let rn1a = p1.ra.x * ny - p1.ra.y * nx;
            let rn1b = p1.rb.x * ny - p1.rb.y * nx;
            let rn2a = p2.ra.x * ny - p2.ra.y * nx;
            let rn2b = p2.rb.x * ny - p2.rb.y * nx;
            let k11 = ima + imb + iia * rn1a * rn1a + iib * rn1b * rn1b;
            let k22 = ima + imb + iia * rn2a * rn2a + iib * rn2b * rn2b;
            let k12 = ima + imb + iia * rn1a * rn2a + iib * rn1b * rn2b;
            const MAX_CONDITION_NUMBER: f64 = 100.0;
            if k11 * k11 < MAX_CONDITION_NUMBER * (k11 * k22 - k12 * k12) {
                cc.k = Mat22 {
                    c1x: k11,
                    c1y: k12,
                    c2x: k12,
                    c2y: k22,
                };
                cc.normal_mass = cc.k.inverse();
            } else {
                cc.count = 1;
            }
        }
        cc
    }

    pub(crate) fn warm_start(&mut self, bodies: &mut [Body], step: &StepInfo) {
        let (ba, bb) = pair_mut(bodies, self.a, self.b);
        let (nx, ny) = (self.normal.x, self.normal.y);
        let (tx, ty) = (ny, -nx);
        for p in self.points[..self.count].iter_mut() {
            p.normal_impulse *= step.dt_ratio;
            p.tangent_impulse *= step.dt_ratio;
            let px = p.normal_impulse * nx + p.tangent_impulse * tx;
            let py = p.normal_impulse * ny + p.tangent_impulse * ty;
            ba.w -= ba.inv_i * (p.ra.x * py - p.ra.y * px);
            ba.v.x -= ba.inv_mass * px;
            ba.v.y -= ba.inv_mass * py;
            bb.w += bb.inv_i * (p.rb.x * py - p.rb.y * px);
            bb.v.x += bb.inv_mass * px;
            bb.v.y += bb.inv_mass * py;
        }
    }

    pub(crate) fn solve_velocity(&mut self, bodies: &mut [Body]) {
        let (ba, bb) = pair_mut(bodies, self.a, self.b);
        let mut wa = ba.w;
        let mut wb = bb.w;
        let (ima, iia, imb, iib) = (ba.inv_mass, ba.inv_i, bb.inv_mass, bb.inv_i);
        let (nx, ny) = (self.normal.x, self.normal.y);
        let (tx, ty) = (ny, -nx);
        let friction = self.friction;
        // Friction first.
        for p in self.points[..self.count].iter_mut() {
            let dvx = bb.v.x - wb * p.rb.y - ba.v.x + wa * p.ra.y;
            let dvy = bb.v.y + wb * p.rb.x - ba.v.y - wa * p.ra.x;
            let vt = dvx * tx + dvy * ty;
            let mut lambda = p.tangent_mass * -vt;
            let max_friction = friction * p.normal_impulse;
            let new_impulse = clamp(p.tangent_impulse + lambda, -max_friction, max_friction);
            lambda = new_impulse - p.tangent_impulse;
            let px = lambda * tx;
            let py = lambda * ty;
            ba.v.x -= ima * px;
            ba.v.y -= ima * py;
            wa -= iia * (p.ra.x * py - p.ra.y * px);
            bb.v.x += imb * px;
            bb.v.y += imb * py;
            wb += iib * (p.rb.x * py - p.rb.y * px);
            p.tangent_impulse = new_impulse;
        }
        if self.count == 1 {
            let p = &mut self.points[0];
            let dvx = bb.v.x + (-wb * p.rb.y) - ba.v.x - (-wa * p.ra.y);
            let dvy = bb.v.y + (wb * p.rb.x) - ba.v.y - (wa * p.ra.x);
            let vn = dvx * nx + dvy * ny;
            let mut lambda = -p.normal_mass * (vn - p.velocity_bias);
            let mut new_impulse = p.normal_impulse + lambda;
            new_impulse = game_max(new_impulse, 0.0);
            lambda = new_impulse - p.normal_impulse;
            let px = lambda * nx;
            let py = lambda * ny;
            ba.v.x -= ima * px;
            ba.v.y -= ima * py;
            wa -= iia * (p.ra.x * py - p.ra.y * px);
            bb.v.x += imb * px;
            bb.v.y += imb * py;
            wb += iib * (p.rb.x * py - p.rb.y * px);
            p.normal_impulse = new_impulse;
        } else {
            let (c1, c2) = (self.points[0], self.points[1]);
            let ax = c1.normal_impulse;
            let ay = c2.normal_impulse;
            let dv1x = bb.v.x - wb * c1.rb.y - ba.v.x + wa * c1.ra.y;
            let dv1y = bb.v.y + wb * c1.rb.x - ba.v.y - wa * c1.ra.x;
            let dv2x = bb.v.x - wb * c2.rb.y - ba.v.x + wa * c2.ra.y;
            let dv2y = bb.v.y + wb * c2.rb.x - ba.v.y - wa * c2.ra.x;
            let vn1 = dv1x * nx + dv1y * ny;
            let vn2 = dv2x * nx + dv2y * ny;
            let mut bx = vn1 - c1.velocity_bias;
            let mut by = vn2 - c2.velocity_bias;
            let k = self.k;
            bx -= k.c1x * ax + k.c2x * ay;
            by -= k.c1y * ax + k.c2y * ay;
            let nm = self.normal_mass;
            let mut solution: Option<(f64, f64)> = None;
            // Case 1: both points active.
            let xx = -(nm.c1x * bx + nm.c2x * by);
            let xy = -(nm.c1y * bx + nm.c2y * by);
            if xx >= 0.0 && xy >= 0.0 {
                solution = Some((xx, xy));
            }
            if solution.is_none() {
                // Case 2: only the first point active.
                let xx = -c1.normal_mass * bx;
                let vn2 = k.c1y * xx + by;
                if xx >= 0.0 && vn2 >= 0.0 {
                    solution = Some((xx, 0.0));
                }
            }
            if solution.is_none() {
                // Case 3: only the second point active.
                let xy = -c2.normal_mass * by;
                let vn1 = k.c2x * xy + bx;
                if xy >= 0.0 && vn1 >= 0.0 {
                    solution = Some((0.0, xy));
                }
            }
            if solution.is_none() && bx >= 0.0 && by >= 0.0 {
                // Case 4: neither point active.
                solution = Some((0.0, 0.0));
            }
            if let Some((xx, xy)) = solution {
                let dx = xx - ax;
                let dy = xy - ay;
                let p1x = dx * nx;
                let p1y = dx * ny;
                let p2x = dy * nx;
                let p2y = dy * ny;
                ba.v.x -= ima * (p1x + p2x);
                ba.v.y -= ima * (p1y + p2y);
                wa -= iia * (c1.ra.x * p1y - c1.ra.y * p1x + c2.ra.x * p2y - c2.ra.y * p2x);
                bb.v.x += imb * (p1x + p2x);
                bb.v.y += imb * (p1y + p2y);
                wb += iib * (c1.rb.x * p1y - c1.rb.y * p1x + c2.rb.x * p2y - c2.rb.y * p2x);
                self.points[0].normal_impulse = xx;
                self.points[1].normal_impulse = xy;
            }
        }
        ba.w = wa;
        bb.w = wb;
    }

    /// One position iteration for this contact; returns its smallest separation.
    /// Both points' positions and separations are taken from the transforms
    /// at the start of the iteration, before either point is corrected.
    pub(crate) fn solve_position(&self, bodies: &mut [Body], baumgarte: f64) -> f64 {
        let (ba, bb) = pair_mut(bodies, self.a, self.b);
        let ima = ba.mass * ba.inv_mass;
        let iia = ba.mass * ba.inv_i;
        let imb = bb.mass * bb.inv_mass;
        let iib = bb.mass * bb.inv_i;
        let (reference, incident) = match self.kind {
            ManifoldKind::FaceA => (&ba.xf, &bb.xf),
            ManifoldKind::FaceB => (&bb.xf, &ba.xf),
        };
        let n = reference.r.mul(self.local_normal);
        let pp = reference.apply(self.local_point);
        let mut points = [Vec2::ZERO; 2];
        let mut separations = [0.0; 2];
        for j in 0..self.count {
            let cp = incident.apply(self.points[j].local_point);
            separations[j] = (cp.x - pp.x) * n.x + (cp.y - pp.y) * n.y - self.radius;
            points[j] = cp;
        }
        let normal = match self.kind {
            ManifoldKind::FaceA => n,
            ManifoldKind::FaceB => Vec2::new(-n.x, -n.y),
        };
        let mut min_sep = 0.0f64;
        for j in 0..self.count {
            let (point, separation) = (points[j], separations[j]);
            let rax = point.x - ba.c.x;
            let ray = point.y - ba.c.y;
            let rbx = point.x - bb.c.x;
            let rby = point.y - bb.c.y;
            min_sep = game_min(min_sep, separation);
            let c = clamp(
                baumgarte * (separation + LINEAR_SLOP),
                -MAX_LINEAR_CORRECTION,
                0.0,
            );
            let impulse = -self.points[j].equalized_mass * c;
            let px = impulse * normal.x;
            let py = impulse * normal.y;
            ba.c.x -= ima * px;
            ba.c.y -= ima * py;
            ba.a -= iia * (rax * py - ray * px);
            bb.c.x += imb * px;
            bb.c.y += imb * py;
            bb.a += iib * (rbx * py - rby * px);
        }
        // Both points were measured before either was corrected, so the
        // transforms need updating only once.
        ba.synchronize_transform();
        bb.synchronize_transform();
        min_sep
    }
}
