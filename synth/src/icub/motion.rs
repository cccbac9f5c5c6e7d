//! The motion model: joint angles (degrees) of one demonstration at time t.
//!
//! A demonstration has three phases over its duration: approach (the arm
//! goes from rest to the object, the head turns to it, the torso leans),
//! action (the verb's primitive), and return (back towards rest). Every
//! joint is a smooth function of time, so the aligned sequences resemble
//! kinaesthetic demonstrations rather than steps.
//!
//! The object shapes the motion as a demonstrator's handling would (its
//! properties are in [`objects`](super::objects)). Already in the approach,
//! whatever the verb, the arm aims at the object's height (shoulder pitch,
//! elbow, wrist pitch; the head looks less far down at a tall one) and the
//! hand pre-shapes for its grasp ([`hand`]: the grasp's finger
//! pattern opened to its width, the wrist turned for a handle), fully for
//! the verbs that take it and partly for those that only contact it. The
//! verb sets up its contact on the way in too (beside the object for a
//! slide, the palm facing it for a push, over it for a pull, a fingertip for
//! a touch, just short of it for a reach). Mass acts once the object moves:
//! a heavy one gives way more slowly to a slide, push or pull and comes up
//! more slowly in a lift, where its load makes the elbow and wrist sag.

use super::Demo;
use super::hand::{self, Hand, OPEN};
use super::objects::Object;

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
    let look = smooth(s / 0.2);
    // The head looks down at the object, less so at a tall one.
    let above_cm = demo.object.height_cm - MID_HEIGHT_CM;
    // Turning the head down and sideways rolls it a little too.
    let head = [
        (-25.0 + 1.5 * above_cm) * look - 5.0 * e,
        0.08 * az * look,
        0.7 * az * look,
        (-10.0 + 1.0 * above_cm) * look,
        0.4 * az * look,
        10.0 + 8.0 * look,
    ];
    // The torso leans forward with the reach, turns a little towards it and
    // tilts to the reaching side.
    let torso = [0.3 * az * e, 0.15 * az * e, 15.0 * e];
    let acting = arm(demo, s);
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

/// The height (cm) an approach aims at with no correction; taller objects
/// raise the arm above this, shorter ones lower it.
const MID_HEIGHT_CM: f64 = 6.0;

/// How much of the object's grasp pre-shape the hand takes on the way:
/// fully when it will be taken, partly when the verb only contacts it.
fn preshape_weight(verb: &str) -> f64 {
    match verb {
        "grasp" | "lift" => 1.0,
        "touch" => 0.7,
        "slide left" | "slide right" | "point" => 0.6,
        "push" => 0.5,
        // Reach and pull, and verbs outside Table III (which move as reach).
        _ => 0.8,
    }
}

/// The acting arm at fraction `s`: the reach towards the object (aimed at
/// its height, the hand pre-shaping for its grasp and the verb's contact),
/// then the verb's primitive.
fn arm(demo: &Demo, s: f64) -> [f64; ARM] {
    let object = &demo.object;
    let e = extension(s);
    let a = action(s);
    // Side of the body the object is on, mirrored for the left arm, so the
    // shoulder yaw points at the object with either arm.
    let side = if demo.right_arm { 1.0 } else { -1.0 };
    let yaw_to_object = side * demo.azimuth_deg * 0.8;
    let above_cm = object.height_cm - MID_HEIGHT_CM;
    let mut q = REST;
    let out = |rest: f64, target: f64| rest + (target - rest) * e;
    q[0] = out(REST[0], -45.0 - 10.0 * demo.distance - 1.5 * above_cm);
    q[1] = out(REST[1], 25.0 + 10.0 * demo.distance);
    q[2] = out(REST[2], yaw_to_object);
    q[3] = out(REST[3], 45.0 - 15.0 * demo.distance + 0.5 * above_cm);
    q[5] = out(REST[5], -10.0 + 2.5 * above_cm);
    // The wrist deviates against the shoulder's yaw, keeping the hand in
    // line with the object.
    q[6] = out(REST[6], -0.2 * yaw_to_object);
    let w = preshape_weight(&demo.verb) * e;
    q[4] += hand::prosup(object.grasp) * w;
    let pre = hand::preshape(object);
    let mut fingers: Hand = std::array::from_fn(|j| OPEN[j] + (pre[j] - OPEN[j]) * w);
    // The demonstrator sets up the contact the verb needs on the way in,
    // and a heavier object slides or rolls more slowly under the same push.
    let stroke = smooth((s - 0.35) / (0.4 * (1.0 + 1.2 * object.mass_kg)));
    match demo.verb.as_str() {
        // Beside the object, palm turned towards the way it will go.
        "slide left" => {
            q[2] += side * (10.0 * e - 25.0 * stroke * e);
            q[4] += side * 25.0 * e;
            q[6] += side * 8.0 * e;
        }
        "slide right" => {
            q[2] -= side * (10.0 * e - 25.0 * stroke * e);
            q[4] -= side * 25.0 * e;
            q[6] -= side * 8.0 * e;
        }
        // Fingertip down onto it, then a brief extra extension to make contact.
        "touch" => {
            q[5] -= 15.0 * e;
            q[3] -= 15.0 * (std::f64::consts::PI * a).sin() * e;
            fingers = hand::index_out(&fingers, 0.5 * e);
        }
        // The palm faces its near side (the wrist bent back), stopping
        // short, then the arm extends.
        "push" => {
            q[5] += 15.0 * e;
            q[3] += (10.0 - 20.0 * stroke) * e;
            q[0] -= 10.0 * stroke * e;
        }
        // Over it to the far side, then draw it back.
        "pull" => {
            q[3] += (-10.0 + 25.0 * stroke) * e;
            q[0] += (-8.0 + 10.0 * stroke) * e;
        }
        // Higher than the object, the index out, the other fingers curled.
        "point" => {
            q[0] -= 20.0 * e;
            fingers = hand::towards_pointing(&fingers, 0.7 * e);
        }
        "grasp" => close(&mut fingers, object, a),
        // From above, so that it can come up with the hand.
        "lift" => {
            q[0] -= 4.0 * e;
            q[5] -= 12.0 * e;
            let closed = smooth(a * 2.0);
            close(&mut fingers, object, closed);
            // Raise once the hand has closed; a heavier object comes up
            // more slowly, and its load makes the elbow and wrist sag.
            let raised = smooth((a - 0.5) / (0.2 + object.mass_kg)) * e;
            q[0] -= 25.0 * raised;
            q[5] += 10.0 * raised;
            let load = object.mass_kg * closed * raised;
            q[0] += 10.0 * load;
            q[3] -= 25.0 * load;
            q[5] -= 20.0 * load;
        }
        // Reach, and verbs outside Table III, so that a custom vocabulary
        // still works: the hand stops just short of the object.
        _ => q[3] += 8.0 * e,
    }
    q[7..].copy_from_slice(&fingers);
    q
}

/// Closes the pre-shaped hand a fraction `amount` of the way to a firm hold.
fn close(fingers: &mut Hand, object: &Object, amount: f64) {
    for (f, c) in fingers.iter_mut().zip(hand::closing(object.grasp)) {
        *f += c * amount;
    }
}
