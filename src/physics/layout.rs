//! physics/layout: which ports a plant has and where their values live.
//!
//! Owns: the list of output and input ports of the tensegrity plant (names, shapes, units,
//! meanings, CSV column names) and the typed handles the plant uses to fill them.

use super::model_file::{ModelFile, MotorMode};
use super::ports::{Cols, Direction, PortId, PortTable};

const XYZ: &[&str] = &["x", "y", "z"];
const VXYZ: &[&str] = &["vx", "vy", "vz"];
const WXYZ: &[&str] = &["wx", "wy", "wz"];
const QUAT: &[&str] = &["qw", "qx", "qy", "qz"];

/// Handles of the output ports the plant fills (one per port, named after it).
#[allow(missing_docs)]
#[derive(Clone, Debug)]
pub struct Outs {
    pub time: PortId,
    pub node_pos: PortId,
    pub node_height: PortId,
    pub length: PortId,
    pub rest: PortId,
    pub tension: PortId,
    pub rate: PortId,
    pub rest_rate: PortId,
    pub dir: PortId,
    pub height: PortId,
    pub payload_pos: PortId,
    pub payload_vel: PortId,
    pub payload_quat: PortId,
    pub payload_angvel: PortId,
    pub payload_height: PortId,
    pub com_pos: PortId,
    pub com_vel: PortId,
    pub heading_vel: PortId,
    pub face: PortId,
    pub face_nodes: PortId,
    pub face_closed: PortId,
    pub strut_pos: PortId,
    pub strut_vel: PortId,
    pub strut_angvel: PortId,
    pub max_speed: PortId,
}

/// Handles of the input ports the plant reads.
#[allow(missing_docs)]
#[derive(Clone, Debug)]
pub struct Ins {
    pub target: PortId,
    pub torque: PortId,
    pub torque_body: PortId,
    pub heading: PortId,
    /// t0, stiffness, viscosity, v0 (impedance mode only).
    pub impedance: Option<[PortId; 4]>,
}

fn rows<'a>(prefix: &'a str, suffix: &'a str, comps: &'a [&'a str]) -> Cols<'a> {
    Cols::Rows { prefix, first: 0, suffix, comps }
}

/// Declares every port of the plant for model `m`.
pub fn declare(m: &ModelFile) -> (PortTable, Outs, Ins) {
    let mut t = PortTable::default();
    let o = outputs(&mut t);
    output_views(&mut t);
    let i = inputs(&mut t, m);
    (t, o, i)
}

fn outputs(t: &mut PortTable) -> Outs {
    use Direction::Output as O;
    Outs {
        time: t.add("time", O, 1, 1, "s", "simulated time", Cols::Scalar),
        node_pos: t.add(
            "nodes.pos",
            O,
            12,
            3,
            "m",
            "node (strut end) positions, world frame, y up",
            rows("node", "", XYZ),
        ),
        node_height: t.add(
            "nodes.height",
            O,
            12,
            1,
            "m",
            "downward ray distance from each node to the ground (IR sensors; ~strut radius when touching)",
            rows("node", "height", &[]),
        ),
        length: t.add(
            "strings.length",
            O,
            36,
            1,
            "m",
            "string lengths (inner 0-11, outer 12-35)",
            rows("string", "length", &[]),
        ),
        rest: t.add(
            "strings.rest",
            O,
            36,
            1,
            "m",
            "string rest lengths (motor positions)",
            rows("string", "rest", &[]),
        ),
        tension: t.add(
            "strings.tension",
            O,
            36,
            1,
            "N",
            "string tensions (spring + clamped damping; 0 when slack)",
            rows("string", "tension", &[]),
        ),
        rate: t.add("strings.rate", O, 36, 1, "m/s", "string length rates", rows("string", "rate", &[])),
        rest_rate: t.add(
            "strings.rest_rate",
            O,
            36,
            1,
            "m/s",
            "motor speeds (rest-length rates)",
            rows("string", "rest_rate", &[]),
        ),
        dir: t.add(
            "strings.dir",
            O,
            36,
            3,
            "1",
            "unit directions from first to second end (inner: payload to node)",
            rows("string", "dir", XYZ),
        ),
        height: t.add(
            "strings.height",
            O,
            36,
            1,
            "m",
            "string heights: mean of its two end heights (inner: node and payload)",
            rows("string", "height", &[]),
        ),
        payload_pos: t.add("payload.pos", O, 1, 3, "m", "payload centre position", Cols::Comps("payload", XYZ)),
        payload_vel: t.add("payload.vel", O, 1, 3, "m/s", "payload velocity", Cols::Comps("payload", VXYZ)),
        payload_quat: t.add(
            "payload.quat",
            O,
            1,
            4,
            "1",
            "payload orientation quaternion (w, x, y, z)",
            Cols::Comps("payload", QUAT),
        ),
        payload_angvel: t.add(
            "payload.angvel",
            O,
            1,
            3,
            "rad/s",
            "payload angular velocity, world frame",
            Cols::Comps("payload", WXYZ),
        ),
        payload_height: t.add(
            "payload.height",
            O,
            1,
            1,
            "m",
            "downward ray distance from the payload centre to the ground",
            Cols::Scalar,
        ),
        com_pos: t.add("com.pos", O, 1, 3, "m", "centre of mass of struts and payload", Cols::Comps("com", XYZ)),
        com_vel: t.add("com.vel", O, 1, 3, "m/s", "centre-of-mass velocity", Cols::Comps("com", VXYZ)),
        heading_vel: t.add(
            "com.heading_vel",
            O,
            1,
            1,
            "m/s",
            "thesis eq. 6.1: heading · (com(n) - com(n-1)) / dt (0 at t = 0)",
            Cols::Scalar,
        ),
        face: t.add(
            "contact.face",
            O,
            1,
            1,
            "1",
            "face on the ground: the one whose nodes have the least summed height (0-7 closed, 8-19 open)",
            Cols::Scalar,
        ),
        face_nodes: t.add(
            "contact.nodes",
            O,
            1,
            3,
            "1",
            "the three nodes of contact.face",
            Cols::Comps("contact.node", &["a", "b", "c"]),
        ),
        face_closed: t.add(
            "contact.closed",
            O,
            1,
            1,
            "1",
            "1 if contact.face is a closed (all-string) triangle, else 0",
            Cols::Scalar,
        ),
        strut_pos: t.add("struts.pos", O, 6, 3, "m", "strut centres (struts.pairs order)", rows("strut", "", XYZ)),
        strut_vel: t.add("struts.vel", O, 6, 3, "m/s", "strut centre velocities", rows("strut", "", VXYZ)),
        strut_angvel: t.add(
            "struts.angvel",
            O,
            6,
            3,
            "rad/s",
            "strut angular velocities, world frame",
            rows("strut", "", WXYZ),
        ),
        max_speed: t.add("bodies.max_speed", O, 1, 1, "m/s", "largest centre speed of any body", Cols::Scalar),
    }
}

fn output_views(t: &mut PortTable) {
    for (group, first, n) in [("inner", 0usize, 12usize), ("outer", 12, 24)] {
        for (what, unit_meaning) in [
            ("length", "lengths"),
            ("rest", "rest lengths"),
            ("tension", "tensions"),
            ("dir", "unit directions"),
            ("height", "heights"),
        ] {
            let c = Cols::Rows { prefix: "string", first, suffix: what, comps: XYZ };
            t.alias(
                &format!("{group}.{what}"),
                &format!("strings.{what}"),
                first,
                n,
                &format!("{group} string {unit_meaning}"),
                c,
            );
        }
    }
}

fn inputs(t: &mut PortTable, m: &ModelFile) -> Ins {
    use Direction::Input as I;
    let imp = m.motors.mode == MotorMode::Impedance;
    let meaning = if imp {
        "control lengths l_ctrl of the impedance law (eq. 6.3)"
    } else {
        "target rest lengths (motor commands)"
    };
    let target = t.add("strings.target", I, 36, 1, "m", meaning, rows("string", "target", &[]));
    t.alias(
        "inner.target",
        "strings.target",
        0,
        12,
        "inner string targets (strings 0-11)",
        Cols::Rows { prefix: "string", first: 0, suffix: "target", comps: &[] },
    );
    t.alias(
        "outer.target",
        "strings.target",
        12,
        24,
        "outer string targets (strings 12-35)",
        Cols::Rows { prefix: "string", first: 12, suffix: "target", comps: &[] },
    );
    let torque = t.add(
        "payload.torque",
        I,
        1,
        3,
        "N·m",
        "torque on the payload, world frame (thesis 6.5; reaches the strings only if payload.anchor_radius > 0)",
        Cols::Comps("payload.torque", XYZ),
    );
    let torque_body = t.add(
        "payload.torque_body",
        I,
        1,
        3,
        "N·m",
        "torque on the payload in its own frame (turns with it; added to payload.torque)",
        Cols::Comps("payload.torque_body", XYZ),
    );
    let heading = t.add(
        "heading",
        I,
        1,
        3,
        "1",
        "heading vector v of eq. 6.1 (normalised by the plant)",
        Cols::Comps("heading", XYZ),
    );
    let impedance = imp.then(|| {
        [
            t.add("impedance.t0", I, 36, 1, "N", "offset tension T0", rows("string", "t0", &[])),
            t.add(
                "impedance.stiffness",
                I,
                36,
                1,
                "N/m",
                "impedance stiffness K (tension rises as l exceeds l_ctrl)",
                rows("string", "stiffness", &[]),
            ),
            t.add(
                "impedance.viscosity",
                I,
                36,
                1,
                "N·s/m",
                "impedance viscosity eta",
                rows("string", "viscosity", &[]),
            ),
            t.add("impedance.v0", I, 36, 1, "m/s", "reference length rate v0", rows("string", "v0", &[])),
        ]
    });
    Ins { target, torque, torque_body, heading, impedance }
}

/// The port listing of a model, one line per port (`tensile ports`).
pub fn listing(m: &ModelFile) -> String {
    let (table, _, _) = declare(m);
    let mut out = format!("{:<6} {:<20} {:>5}  {:<7} meaning\n", "dir", "port", "shape", "unit");
    for p in table.ports() {
        out.push_str(&format!("{p}\n"));
    }
    out
}
