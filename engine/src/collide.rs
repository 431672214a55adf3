//! Box polygons and the box-box contact manifold (reference face, incident
//! edge, clipping), with feature ids for warm starting, and the manifold's
//! points in world space. Pure geometry: it knows transforms, not bodies.

use serde::{Deserialize, Serialize};

use crate::math::{game_max, game_min, Aabb, Transform, Vec2};

/// Skin radius of every polygon (the game's `linearSlop`).
pub const POLYGON_RADIUS: f64 = 0.005;

/// A box polygon centred on its body origin.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct BoxShape {
    pub(crate) hx: f64,
    pub(crate) hy: f64,
    pub(crate) vertices: [Vec2; 4],
    pub(crate) normals: [Vec2; 4],
    pub(crate) radius: f64,
}

impl BoxShape {
    pub fn new(hx: f64, hy: f64) -> BoxShape {
        BoxShape {
            hx,
            hy,
            vertices: [
                Vec2::new(-hx, -hy),
                Vec2::new(hx, -hy),
                Vec2::new(hx, hy),
                Vec2::new(-hx, hy),
            ],
            normals: [
                Vec2::new(0.0, -1.0),
                Vec2::new(1.0, 0.0),
                Vec2::new(0.0, 1.0),
                Vec2::new(-1.0, 0.0),
            ],
            radius: POLYGON_RADIUS,
        }
    }

    /// The bits of the vertices and normals (to compare shapes exactly).
    pub(crate) fn points_bits(&self) -> [u64; 16] {
        let mut out = [0; 16];
        for (i, v) in self.vertices.iter().chain(&self.normals).enumerate() {
            out[2 * i] = v.x.to_bits();
            out[2 * i + 1] = v.y.to_bits();
        }
        out
    }

    /// Area, and rotational inertia about the origin per unit density,
    /// accumulated over the triangle fan from the origin as the game's engine
    /// does (the rounding of this sum is part of every later result).
    pub fn mass_properties(&self) -> (f64, f64) {
        let k_inv3 = 1.0 / 3.0;
        let mut area = 0.0;
        let mut inertia = 0.0;
        for i in 0..4 {
            let e1 = self.vertices[i];
            let e2 = self.vertices[(i + 1) % 4];
            let d = e1.x * e2.y - e1.y * e2.x;
            area += 0.5 * d;
            let intx2 = k_inv3
                * (0.25 * (e1.x * e1.x + e2.x * e1.x + e2.x * e2.x) + (0.0 * e1.x + 0.0 * e2.x))
                + 0.5 * 0.0 * 0.0;
            let inty2 = k_inv3
                * (0.25 * (e1.y * e1.y + e2.y * e1.y + e2.y * e2.y) + (0.0 * e1.y + 0.0 * e2.y))
                + 0.5 * 0.0 * 0.0;
            inertia += d * (intx2 + inty2);
        }
        (area, inertia)
    }

    /// Tight bounds at a transform, grown by the skin radius.
    pub fn aabb(&self, xf: &Transform) -> Aabb {
        let v0 = xf.apply(self.vertices[0]);
        let (mut lx, mut ly, mut ux, mut uy) = (v0.x, v0.y, v0.x, v0.y);
        for v in &self.vertices[1..] {
            let w = xf.apply(*v);
            lx = game_min(lx, w.x);
            ly = game_min(ly, w.y);
            ux = game_max(ux, w.x);
            uy = game_max(uy, w.y);
        }
        Aabb {
            lo: Vec2::new(lx - self.radius, ly - self.radius),
            hi: Vec2::new(ux + self.radius, uy + self.radius),
        }
    }
}

/// Which body owns the reference face of a manifold.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ManifoldKind {
    FaceA,
    FaceB,
}

/// One manifold point: the clip point in the incident body's frame, its
/// feature key and the impulses accumulated for it.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct ManifoldPoint {
    pub(crate) local_point: Vec2,
    pub(crate) normal_impulse: f64,
    pub(crate) tangent_impulse: f64,
    /// referenceEdge + 256 incidentEdge + 65536 incidentVertex + 2^24 flip.
    pub(crate) key: u32,
}

/// A contact manifold of at most two points.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct Manifold {
    pub(crate) kind: ManifoldKind,
    pub(crate) local_normal: Vec2,
    pub(crate) local_point: Vec2,
    pub(crate) points: [ManifoldPoint; 2],
    pub(crate) count: usize,
}

impl Manifold {
    /// Whether the point count is at most two and every number finite (a
    /// decoded snapshot is refused otherwise).
    pub(crate) fn is_valid(&self) -> bool {
        let vecs = [self.local_normal, self.local_point];
        self.count <= 2
            && vecs
                .iter()
                .flat_map(|v| [v.x, v.y])
                .chain(self.points.iter().flat_map(|p| {
                    [
                        p.local_point.x,
                        p.local_point.y,
                        p.normal_impulse,
                        p.tangent_impulse,
                    ]
                }))
                .all(f64::is_finite)
    }
}

impl Default for Manifold {
    fn default() -> Self {
        Manifold {
            kind: ManifoldKind::FaceA,
            local_normal: Vec2::ZERO,
            local_point: Vec2::ZERO,
            points: [ManifoldPoint::default(); 2],
            count: 0,
        }
    }
}

#[derive(Clone, Copy, Debug, Default)]
struct ClipVertex {
    v: Vec2,
    key: u32,
}

fn feature_key(reference_edge: usize, incident_edge: usize, incident_vertex: u32) -> u32 {
    reference_edge as u32 + 256 * incident_edge as u32 + 65536 * incident_vertex
}

/// The index of the first of `vs` with the least dot product with `n` (the
/// vertex deepest along `n`, or the normal most against it).
fn least_along(vs: &[Vec2; 4], n: Vec2) -> usize {
    let mut index = 0;
    let mut min_dot = f64::MAX;
    for (i, v) in vs.iter().enumerate() {
        let dot = v.dot(n);
        if dot < min_dot {
            min_dot = dot;
            index = i;
        }
    }
    index
}

/// Separation of `poly2` from edge `edge1` of `poly1`.
fn edge_separation(
    p1: &BoxShape,
    xf1: &Transform,
    edge1: usize,
    p2: &BoxShape,
    xf2: &Transform,
) -> f64 {
    let n_world = xf1.r.mul(p1.normals[edge1]);
    let n = xf2.r.mul_t(n_world);
    let index = least_along(&p2.vertices, n);
    let v1 = xf1.apply(p1.vertices[edge1]);
    let v2 = xf2.apply(p2.vertices[index]);
    (v2.x - v1.x) * n_world.x + (v2.y - v1.y) * n_world.y
}

/// The edge of `p1` with the largest separation from `p2`, by hill climbing
/// from the edge facing `p2`'s centre.
fn find_max_separation(
    p1: &BoxShape,
    xf1: &Transform,
    p2: &BoxShape,
    xf2: &Transform,
) -> (usize, f64) {
    // Both centroids are the body origins.
    let d = Vec2::new(xf2.p.x - xf1.p.x, xf2.p.y - xf1.p.y);
    let d_local = xf1.r.mul_t(d);
    let mut edge = 0;
    let mut max_dot = -f64::MAX;
    for (i, n) in p1.normals.iter().enumerate() {
        let dot = n.x * d_local.x + n.y * d_local.y;
        if dot > max_dot {
            max_dot = dot;
            edge = i;
        }
    }
    let s = edge_separation(p1, xf1, edge, p2, xf2);
    let prev = if edge == 0 { 3 } else { edge - 1 };
    let s_prev = edge_separation(p1, xf1, prev, p2, xf2);
    let next = if edge == 3 { 0 } else { edge + 1 };
    let s_next = edge_separation(p1, xf1, next, p2, xf2);
    let (increment, mut best_edge, mut best_sep): (i32, usize, f64);
    if s_prev > s && s_prev > s_next {
        increment = -1;
        best_edge = prev;
        best_sep = s_prev;
    } else if s_next > s {
        increment = 1;
        best_edge = next;
        best_sep = s_next;
    } else {
        return (edge, s);
    }
    loop {
        let e = if increment == -1 {
            if best_edge == 0 {
                3
            } else {
                best_edge - 1
            }
        } else if best_edge == 3 {
            0
        } else {
            best_edge + 1
        };
        let s = edge_separation(p1, xf1, e, p2, xf2);
        if s > best_sep {
            best_edge = e;
            best_sep = s;
        } else {
            break;
        }
    }
    (best_edge, best_sep)
}

fn find_incident_edge(
    p1: &BoxShape,
    xf1: &Transform,
    edge1: usize,
    p2: &BoxShape,
    xf2: &Transform,
) -> [ClipVertex; 2] {
    let n = xf2.r.mul_t(xf1.r.mul(p1.normals[edge1]));
    let i1 = least_along(&p2.normals, n);
    let i2 = if i1 + 1 < 4 { i1 + 1 } else { 0 };
    [
        ClipVertex {
            v: xf2.apply(p2.vertices[i1]),
            key: feature_key(edge1, i1, 0),
        },
        ClipVertex {
            v: xf2.apply(p2.vertices[i2]),
            key: feature_key(edge1, i2, 1),
        },
    ]
}

/// Clips a segment to the half plane `normal . x <= offset`.
fn clip_segment(v_in: &[ClipVertex; 2], normal: Vec2, offset: f64) -> ([ClipVertex; 2], usize) {
    let mut out = [ClipVertex::default(); 2];
    let mut n = 0;
    let d0 = normal.x * v_in[0].v.x + normal.y * v_in[0].v.y - offset;
    let d1 = normal.x * v_in[1].v.x + normal.y * v_in[1].v.y - offset;
    if d0 <= 0.0 {
        out[n] = v_in[0];
        n += 1;
    }
    if d1 <= 0.0 {
        out[n] = v_in[1];
        n += 1;
    }
    if d0 * d1 < 0.0 && n < 2 {
        let interp = d0 / (d0 - d1);
        let v = Vec2::new(
            v_in[0].v.x + interp * (v_in[1].v.x - v_in[0].v.x),
            v_in[0].v.y + interp * (v_in[1].v.y - v_in[0].v.y),
        );
        // The new point carries the id of the vertex that was clipped away.
        let key = if d0 > 0.0 { v_in[0].key } else { v_in[1].key };
        out[n] = ClipVertex { v, key };
        n += 1;
    }
    (out, n)
}

/// The manifold between two boxes, A and B (A is the lower proxy).
pub fn collide_boxes(pa: &BoxShape, xfa: &Transform, pb: &BoxShape, xfb: &Transform) -> Manifold {
    let mut m = Manifold::default();
    let total_radius = pa.radius + pb.radius;
    let (edge_a, sep_a) = find_max_separation(pa, xfa, pb, xfb);
    if sep_a > total_radius {
        return m;
    }
    let (edge_b, sep_b) = find_max_separation(pb, xfb, pa, xfa);
    if sep_b > total_radius {
        return m;
    }
    const RELATIVE_TOL: f64 = 0.98;
    const ABSOLUTE_TOL: f64 = 0.001;
    let (p1, xf1, p2, xf2, edge1, flip) = if sep_b > RELATIVE_TOL * sep_a + ABSOLUTE_TOL {
        m.kind = ManifoldKind::FaceB;
        (pb, xfb, pa, xfa, edge_b, 1u32)
    } else {
        m.kind = ManifoldKind::FaceA;
        (pa, xfa, pb, xfb, edge_a, 0u32)
    };
    let incident = find_incident_edge(p1, xf1, edge1, p2, xf2);
    let v11 = p1.vertices[edge1];
    let v12 = p1.vertices[if edge1 + 1 < 4 { edge1 + 1 } else { 0 }];
    let tx = v12.x - v11.x;
    let ty = v12.y - v11.y;
    let len = (tx * tx + ty * ty).sqrt();
    let inv = 1.0 / len;
    let local_tangent = Vec2::new(tx * inv, ty * inv);
    let local_normal = Vec2::new(local_tangent.y, -local_tangent.x);
    let plane_point = Vec2::new(0.5 * (v11.x + v12.x), 0.5 * (v11.y + v12.y));
    let tangent = xf1.r.mul(local_tangent);
    let normal = Vec2::new(tangent.y, -tangent.x);
    let w11 = xf1.apply(v11);
    let w12 = xf1.apply(v12);
    let front_offset = normal.x * w11.x + normal.y * w11.y;
    let side1 = -(tangent.x * w11.x + tangent.y * w11.y) + total_radius;
    let side2 = (tangent.x * w12.x + tangent.y * w12.y) + total_radius;
    let (clip1, n1) = clip_segment(&incident, Vec2::new(-tangent.x, -tangent.y), side1);
    if n1 < 2 {
        return m;
    }
    let (clip2, n2) = clip_segment(&clip1, tangent, side2);
    if n2 < 2 {
        return m;
    }
    m.local_normal = local_normal;
    m.local_point = plane_point;
    let mut count = 0;
    for cv in clip2.iter() {
        let separation = (normal.x * cv.v.x + normal.y * cv.v.y) - front_offset;
        if separation <= total_radius {
            let mp = &mut m.points[count];
            mp.local_point = xf2.apply_inv(cv.v);
            mp.key = cv.key | (flip << 24);
            count += 1;
        }
    }
    m.count = count;
    m
}

/// The world points of a face manifold, each midway between the incident
/// point and the reference face (`xf_face`'s, of radius `r_face`); returns the
/// face's world normal.
fn face_points(
    m: &Manifold,
    xf_face: &Transform,
    r_face: f64,
    xf_incident: &Transform,
    r_incident: f64,
    pts: &mut [Vec2; 2],
) -> Vec2 {
    let n = xf_face.r.mul(m.local_normal);
    let pp = xf_face.apply_flat(m.local_point);
    for (pt, mp) in pts.iter_mut().zip(&m.points[..m.count]) {
        let cp = xf_incident.apply_flat(mp.local_point);
        let s = r_face - (cp.x - pp.x) * n.x - (cp.y - pp.y) * n.y - r_incident;
        *pt = Vec2::new(cp.x + 0.5 * s * n.x, cp.y + 0.5 * s * n.y);
    }
    n
}

/// World-space normal and points of a manifold: each point midway between
/// the two skin surfaces.
pub fn world_manifold(
    m: &Manifold,
    xfa: &Transform,
    ra: f64,
    xfb: &Transform,
    rb: f64,
) -> (Vec2, [Vec2; 2]) {
    let mut pts = [Vec2::ZERO; 2];
    match m.kind {
        ManifoldKind::FaceA => {
            let n = face_points(m, xfa, ra, xfb, rb, &mut pts);
            (n, pts)
        }
        ManifoldKind::FaceB => {
            let n = face_points(m, xfb, rb, xfa, ra, &mut pts);
            // Ensure the normal points from A to B.
            (Vec2::new(-n.x, -n.y), pts)
        }
    }
}
