//! The motion model: joint angles (degrees) of one demonstration at time t.
//!
//! A demonstration has three phases over its duration: approach (the arm
//! goes from rest to the object, the head turns to it, the torso leans),
//! action (the verb's primitive), and return (back towards rest). Every
//! joint is a smooth function of time, so the aligned sequences resemble
//! kinaesthetic demonstrations rather than steps.

use super::Demo;

/// Head: neck_pitch, neck_roll, neck_yaw, eyes_tilt, eyes_version, eyes_vergence.
pub const HEAD: usize = 6;
/// Torso, control-board order: yaw, roll, pitch.
pub const TORSO: usize = 3;
/// Arm: shoulder pitch/roll/yaw, elbow, wrist prosup/pitch/yaw, hand_finger,
/// thumb oppose/proximal/distal, index proximal/distal, middle proximal/distal, pinky.
pub const ARM: usize = 16;

/// iCub joint limits in degrees (iCub v2 control boards), to clamp every joint.
const HEAD_LIMITS: [(f64, f64); HEAD] = [
    (-40.0, 30.0),
    (-20.0, 20.0),
    (-45.0, 45.0),
    (-35.0, 15.0),
    (-50.0, 50.0),
    (0.0, 90.0),
];
const TORSO_LIMITS: [(f64, f64); TORSO] = [(-50.0, 50.0), (-30.0, 30.0), (-10.0, 70.0)];
const ARM_LIMITS: [(f64, f64); ARM] = [
    (-95.0, 10.0),
    (0.0, 160.0),
    (-37.0, 80.0),
    (15.0, 106.0),
    (-60.0, 60.0),
    (-80.0, 25.0),
    (-20.0, 25.0),
    (0.0, 60.0),
    (0.0, 90.0),
    (0.0, 90.0),
    (0.0, 180.0),
    (0.0, 90.0),
    (0.0, 180.0),
    (0.0, 90.0),
    (0.0, 180.0),
    (0.0, 270.0),
];

/// Arm at rest: hanging forward a little, hand open.
const REST: [f64; ARM] = [
    -25.0, 20.0, 0.0, 50.0, 0.0, 0.0, 0.0, 0.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
];

/// Joint angles of the four parts at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Pose {
    /// Head joints.
    pub head: [f64; HEAD],
    /// Torso joints.
    pub torso: [f64; TORSO],
    /// Left arm joints.
    pub left_arm: [f64; ARM],
    /// Right arm joints.
    pub right_arm: [f64; ARM],
}

/// 0 -> 1 with zero slope at both ends.
fn smooth(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * (3.0 - 2.0 * x)
}

/// How far the arm is out: rises in the approach, holds, falls in the return.
fn extension(s: f64) -> f64 {
    smooth(s / 0.35) * (1.0 - smooth((s - 0.8) / 0.2))
}

/// Progress of the action phase, 0 before it, 1 after.
fn action(s: f64) -> f64 {
    smooth((s - 0.35) / 0.4)
}

/// The pose of `demo` at fraction `s` (0..1) of its duration.
pub fn pose(demo: &Demo, s: f64) -> Pose {
    let az = demo.azimuth_deg;
    let e = extension(s);
    let a = action(s);
    let look = smooth(s / 0.2);
    let head = [
        -25.0 * look - 5.0 * e,
        0.0,
        0.7 * az * look,
        -10.0 * look,
        0.4 * az * look,
        10.0 + 8.0 * look,
    ];
    // The torso leans forward with the reach and turns a little towards it.
    let torso = [0.3 * az * e, 0.0, 15.0 * e];
    let acting = arm(demo, e, a);
    let (left_arm, right_arm) = if demo.right_arm {
        (REST, acting)
    } else {
        (acting, REST)
    };
    let mut pose = Pose {
        head,
        torso,
        left_arm,
        right_arm,
    };
    clamp(&mut pose.head, &HEAD_LIMITS);
    clamp(&mut pose.torso, &TORSO_LIMITS);
    clamp(&mut pose.left_arm, &ARM_LIMITS);
    clamp(&mut pose.right_arm, &ARM_LIMITS);
    pose
}

fn clamp<const N: usize>(joints: &mut [f64; N], limits: &[(f64, f64); N]) {
    for (j, (lo, hi)) in joints.iter_mut().zip(limits) {
        *j = j.clamp(*lo, *hi);
    }
}

/// The acting arm: reach towards the object by extension `e`, then the
/// verb's primitive by action progress `a`.
fn arm(demo: &Demo, e: f64, a: f64) -> [f64; ARM] {
    // Side of the body the object is on, mirrored for the left arm, so the
    // shoulder yaw points at the object with either arm.
    let side = if demo.right_arm { 1.0 } else { -1.0 };
    let yaw_to_object = side * demo.azimuth_deg * 0.8;
    let mut q = REST;
    let out = |rest: f64, target: f64| rest + (target - rest) * e;
    q[0] = out(REST[0], -45.0 - 10.0 * demo.distance);
    q[1] = out(REST[1], 25.0 + 10.0 * demo.distance);
    q[2] = out(REST[2], yaw_to_object);
    q[3] = out(REST[3], 45.0 - 15.0 * demo.distance);
    q[5] = out(REST[5], -10.0);
    // Pre-shape: the hand opens as wide as the object before the action.
    let open = 20.0 * demo.size * e;
    q[8] = 10.0 + 40.0 * e;
    q[9] = (20.0 - open).max(0.0);
    let close = |amount: f64, q: &mut [f64; ARM]| {
        let c = amount * (1.0 - 0.5 * demo.size);
        q[7] += 50.0 * c;
        q[9] += 50.0 * c;
        q[10] += 80.0 * c;
        q[11] += 60.0 * c;
        q[12] += 90.0 * c;
        q[13] += 60.0 * c;
        q[14] += 90.0 * c;
        q[15] += 180.0 * c;
    };
    match demo.verb.as_str() {
        "slide left" => q[2] -= side * 25.0 * a * e,
        "slide right" => q[2] += side * 25.0 * a * e,
        // Touch: a brief extra extension to make contact, then back.
        "touch" => q[3] -= 15.0 * (std::f64::consts::PI * a).sin() * e,
        "reach" => {}
        "push" => {
            q[3] -= 20.0 * a * e;
            q[0] -= 10.0 * a * e;
        }
        "pull" => {
            q[3] += 25.0 * a * e;
            q[0] += 10.0 * a * e;
        }
        "point" => {
            // Higher than the object, index open, the other fingers closed.
            q[0] -= 20.0 * e;
            q[7] += 50.0 * e;
            q[13] += 70.0 * e;
            q[14] += 100.0 * e;
            q[15] += 200.0 * e;
        }
        "grasp" => close(a, &mut q),
        "lift" => {
            close(smooth(a * 2.0), &mut q);
            // Raise the arm after the hand has closed.
            q[0] -= 30.0 * smooth(a * 2.0 - 1.0) * e;
            q[5] += 10.0 * smooth(a * 2.0 - 1.0) * e;
        }
        // Verbs outside Table III: reach, so a custom vocabulary still works.
        _ => {}
    }
    q
}
