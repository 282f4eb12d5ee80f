//! physics/geometry: the robot's topology and initial pose as plain f64 data.
//!
//! Owns: the string list in thesis Figure 39 numbering (inner 0-11 then outer 12-35), the 20
//! faces of the icosahedron (8 closed all-string triangles, 12 open ones), and the initial
//! placement of the nodes (face-down or symmetric, yaw, lifted above the terrain). No rapier.

use super::model_file::{ModelFile, StartPose};
use super::terrain::Terrain;

/// A 3-vector in f64.
pub type V3 = [f64; 3];

/// What a string end is attached to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// A strut node (0-11).
    Node(usize),
    /// The payload anchor of inner string i (at the centre when `payload.anchor_radius` is 0,
    /// else on the payload surface facing node i at the start).
    Payload(usize),
}

/// One string: from `a` to `b` (inner strings go from the payload to the node).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StringDef {
    /// First end.
    pub a: Anchor,
    /// Second end.
    pub b: Anchor,
    /// Initial rest length in m.
    pub rest: f64,
}

/// Number of inner strings.
pub const INNER: usize = 12;
/// Number of strings.
pub const STRINGS: usize = 36;

/// The 36 strings: string i < 12 joins the payload to node i, string 12 + j is outer pair j.
pub fn strings(m: &ModelFile) -> Vec<StringDef> {
    let mut out: Vec<StringDef> = (0..INNER)
        .map(|i| StringDef { a: Anchor::Payload(i), b: Anchor::Node(i), rest: m.strings.inner_rest })
        .collect();
    out.extend(m.strings.outer.iter().map(|p| StringDef {
        a: Anchor::Node(p[0] as usize),
        b: Anchor::Node(p[1] as usize),
        rest: m.strings.outer_rest,
    }));
    out
}

/// The 20 triangular faces: 0-7 the closed (all-string) triangles, 8-19 the open ones
/// (bounded by an edge between the ends of two parallel struts). Derived from the topology:
/// a face is a node triple pairwise joined by an outer string or a short non-strut edge.
pub fn faces(m: &ModelFile) -> Vec<[usize; 3]> {
    let outer: Vec<(usize, usize)> = m.strings.outer.iter().map(|p| (p[0] as usize, p[1] as usize)).collect();
    let is_string = |a: usize, b: usize| outer.iter().any(|&(x, y)| (x, y) == (a, b) || (y, x) == (a, b));
    let is_strut = |a: usize, b: usize| {
        m.struts
            .pairs
            .iter()
            .any(|p| (p[0] as usize, p[1] as usize) == (a, b) || (p[1] as usize, p[0] as usize) == (a, b))
    };
    let pos = &m.nodes.positions;
    // Open edges: node pairs that are neither strut nor string and closer than the strut length.
    let is_open =
        |a: usize, b: usize| !is_string(a, b) && !is_strut(a, b) && dist(pos[a], pos[b]) < 0.8 * m.struts.length;
    let mut closed = Vec::new();
    let mut open = Vec::new();
    for a in 0..12 {
        for b in a + 1..12 {
            for c in b + 1..12 {
                let e = [(a, b), (b, c), (a, c)];
                let strings = e.iter().filter(|&&(x, y)| is_string(x, y)).count();
                let opens = e.iter().filter(|&&(x, y)| is_open(x, y)).count();
                if strings == 3 {
                    closed.push([a, b, c]);
                } else if strings == 2 && opens == 1 {
                    open.push([a, b, c]);
                }
            }
        }
    }
    closed.extend(open);
    closed
}

/// Euclidean distance.
pub fn dist(a: V3, b: V3) -> f64 {
    norm(sub(a, b))
}

/// a - b.
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// a + b.
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// s a.
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// a · b.
pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// a × b.
pub fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// |a|.
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}

/// A unit quaternion `[w, x, y, z]`.
pub type Quat = [f64; 4];

/// Rotates `v` by `q`.
pub fn rotate(q: Quat, v: V3) -> V3 {
    let u = [q[1], q[2], q[3]];
    let t = scale(cross(u, v), 2.0);
    add(add(v, scale(t, q[0])), cross(u, t))
}

/// q1 q2 (apply q2 first).
pub fn qmul(a: Quat, b: Quat) -> Quat {
    [
        a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3],
        a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
        a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1],
        a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0],
    ]
}

/// The shortest rotation taking unit vector `from` to unit vector `to` (only sqrt: portable).
pub fn rotation_between(from: V3, to: V3) -> Quat {
    let d = dot(from, to);
    if d < -0.999_999 {
        let axis = if from[0].abs() < 0.9 { cross(from, [1.0, 0.0, 0.0]) } else { cross(from, [0.0, 1.0, 0.0]) };
        let n = norm(axis);
        return [0.0, axis[0] / n, axis[1] / n, axis[2] / n];
    }
    let c = cross(from, to);
    let q = [1.0 + d, c[0], c[1], c[2]];
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    [q[0] / n, q[1] / n, q[2] / n, q[3] / n]
}

/// Rotation about +y by `deg` degrees (libm: portable).
pub fn yaw(deg: f64) -> Quat {
    let half = deg.to_radians() / 2.0;
    [libm::cos(half), 0.0, libm::sin(half), 0.0]
}

/// The initial world positions of the 12 nodes and of the payload centre: the chosen pose,
/// yawed, tilted with the slope, lifted `clearance` above the terrain.
pub fn initial_pose(m: &ModelFile, terrain: &Terrain) -> (Vec<V3>, V3) {
    let q0 = match m.start.pose {
        StartPose::Symmetric => [1.0, 0.0, 0.0, 0.0],
        StartPose::Face => face_down(m),
    };
    // Tilt with the slope so the resting face lies flat on the incline.
    let th = -terrain.slope() / 2.0;
    let tilt = [libm::cos(th), 0.0, 0.0, libm::sin(th)];
    let q = qmul(tilt, qmul(yaw(m.start.yaw_deg), q0));
    let rel: Vec<V3> = m.nodes.positions.iter().map(|p| rotate(q, *p)).collect();
    let (x, z) = (m.start.position[0], m.start.position[1]);
    // Lift so the lowest cap clears the terrain under every node by `clearance`.
    let lift = rel.iter().map(|p| terrain.height(x + p[0], z + p[2]) - p[1]).fold(f64::NEG_INFINITY, f64::max);
    let centre = [x, lift + m.struts.radius + m.start.clearance, z];
    (rel.iter().map(|p| add(centre, *p)).collect(), centre)
}

/// The rotation that puts the first closed face down: its outward normal (from the centre
/// to the face centroid) maps to -y.
fn face_down(m: &ModelFile) -> Quat {
    let f = faces(m)[0];
    let p = &m.nodes.positions;
    let c = scale(add(add(p[f[0]], p[f[1]]), p[f[2]]), 1.0 / 3.0);
    let n = norm(c);
    rotation_between(scale(c, 1.0 / n), [0.0, -1.0, 0.0])
}
