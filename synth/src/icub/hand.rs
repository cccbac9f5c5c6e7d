//! The hand: finger patterns of each grasp type, opened to the object's
//! width, and how far each joint flexes to close on it.
//!
//! The nine hand joints are the arm's joints 7..16 in control-board order:
//! finger spread (`hand_finger`), thumb oppose/proximal/distal, index
//! proximal/distal, middle proximal/distal, and pinky (ring and little
//! together, so its range is twice a finger's).

use super::objects::{Grasp, Object};

/// Number of hand joints.
pub const FINGERS: usize = 9;

/// Angles of the hand joints, degrees.
pub type Hand = [f64; FINGERS];

/// The hand at rest: open, the thumb a little opposed.
pub const OPEN: Hand = [0.0, 10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];

/// Pointing: index straight, middle finger and pinky curled in.
const POINTING: Hand = [0.0, 40.0, 30.0, 30.0, 0.0, 0.0, 80.0, 100.0, 220.0];

/// The widest object the hand opens fully for, cm.
const FULL_OPEN_CM: f64 = 10.0;

/// The pre-shape for `object`: its grasp's finger pattern, opened to its
/// width. A narrower object leaves the participating fingers more flexed.
pub fn preshape(object: &Object) -> Hand {
    let open = (object.width_cm / FULL_OPEN_CM).clamp(0.1, 1.0);
    let c = 1.0 - open;
    match object.grasp {
        // Every finger takes part, spread as wide as the object.
        Grasp::Power => [
            10.0 + 40.0 * open,
            55.0,
            10.0 + 40.0 * c,
            10.0 + 30.0 * c,
            5.0 + 60.0 * c,
            10.0 + 40.0 * c,
            5.0 + 60.0 * c,
            10.0 + 40.0 * c,
            20.0 + 120.0 * c,
        ],
        // Fingertips: the distal joints stay straight, the pinky tucks away.
        Grasp::Precision => [
            15.0 + 20.0 * open,
            80.0,
            10.0 + 45.0 * c,
            5.0,
            10.0 + 60.0 * c,
            5.0,
            10.0 + 60.0 * c,
            5.0,
            160.0,
        ],
        // Thumb and index only; the rest curl in.
        Grasp::Pinch => [
            5.0,
            65.0,
            10.0 + 45.0 * c,
            10.0,
            5.0 + 60.0 * c,
            15.0,
            75.0,
            90.0,
            210.0,
        ],
        // A loose fist that the handle slides into; the thumb lies along it.
        Grasp::Handle => [
            0.0,
            25.0,
            20.0 + 30.0 * c,
            25.0,
            20.0 + 50.0 * c,
            25.0 + 40.0 * c,
            20.0 + 50.0 * c,
            25.0 + 40.0 * c,
            100.0 + 80.0 * c,
        ],
    }
}

/// How far each joint flexes from the pre-shape to a firm hold: only the
/// fingers the grasp uses close.
pub fn closing(grasp: Grasp) -> Hand {
    match grasp {
        Grasp::Power => [5.0, 10.0, 25.0, 35.0, 35.0, 45.0, 35.0, 45.0, 90.0],
        Grasp::Precision => [0.0, 5.0, 20.0, 20.0, 20.0, 20.0, 20.0, 20.0, 0.0],
        Grasp::Pinch => [0.0, 5.0, 20.0, 25.0, 25.0, 30.0, 0.0, 0.0, 0.0],
        Grasp::Handle => [0.0, 10.0, 25.0, 40.0, 25.0, 55.0, 25.0, 55.0, 80.0],
    }
}

/// Wrist pronation of the grasp, degrees: a handle lying on the table is
/// taken with the hand turned.
pub fn prosup(grasp: Grasp) -> f64 {
    match grasp {
        Grasp::Handle => -35.0,
        Grasp::Power | Grasp::Precision | Grasp::Pinch => 0.0,
    }
}

/// `hand` moved a fraction `k` of the way towards pointing: the index
/// straightens, the other fingers curl and the thumb folds over them; the
/// spread and the thumb's opposition keep the pre-shape.
pub fn towards_pointing(hand: &Hand, k: f64) -> Hand {
    let mut out = *hand;
    for j in 2..FINGERS {
        out[j] += (POINTING[j] - out[j]) * k;
    }
    out
}

/// The index straightened by a fraction `k` (a fingertip touch).
pub fn index_out(hand: &Hand, k: f64) -> Hand {
    let mut out = *hand;
    out[4] *= 1.0 - k;
    out[5] *= 1.0 - k;
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn object(width_cm: f64, grasp: Grasp) -> Object {
        Object {
            width_cm,
            height_cm: 5.0,
            mass_kg: 0.1,
            grasp,
        }
    }

    #[test]
    fn a_wider_object_leaves_the_fingers_less_flexed() {
        for grasp in [Grasp::Power, Grasp::Precision, Grasp::Pinch, Grasp::Handle] {
            let (narrow, wide) = (preshape(&object(3.0, grasp)), preshape(&object(8.0, grasp)));
            // Thumb and index proximal: the aperture of every grasp.
            assert!(wide[2] < narrow[2] && wide[4] < narrow[4], "{grasp:?}");
        }
    }

    #[test]
    fn grasps_use_different_fingers() {
        // Pinch curls the middle finger in before closing and never flexes
        // it further; power closes it.
        assert!(preshape(&object(5.0, Grasp::Pinch))[6] > 60.0);
        assert_eq!(closing(Grasp::Pinch)[6], 0.0);
        assert!(closing(Grasp::Power)[6] > 20.0);
        // Precision keeps the distal joints straight in the pre-shape.
        assert!(preshape(&object(5.0, Grasp::Precision))[5] < 10.0);
    }
}
