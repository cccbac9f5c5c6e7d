//! What the demonstrator knows about each object: the physical properties
//! that shape its handling (see [`motion`](super::motion)).
//!
//! - **width** (cm): how wide the hand opens in the pre-shape.
//! - **grasp**: the finger pattern of the pre-shape and of the closing
//!   (power, precision, pinch, or a handle, which also turns the wrist).
//! - **height** (cm): where the hand aims above the table, so the approach
//!   elevation of the shoulder and wrist and how far the head looks down.
//! - **mass** (kg): how fast the object is lifted, and how far the elbow and
//!   wrist sag under its load once it is held.
//!
//! Table III's objects have fixed values (the README's table); any other
//! noun gets values from its name's hash. Each demonstration varies the
//! continuous properties by up to ±10% (a person does not grasp the same way
//! twice), from the demonstration's seed.

use crate::samples::{mix, noise};

/// How the hand takes an object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Grasp {
    /// The whole hand wraps around it: all fingers flex, the thumb opposes.
    Power,
    /// Fingertips of the thumb, index and middle; the pinky tucks away.
    Precision,
    /// Thumb and index only; the middle finger and pinky curl in.
    Pinch,
    /// A fist around a thin handle, with the wrist turned (pronated).
    Handle,
}

impl Grasp {
    /// The name in `demos.csv` and the README.
    pub fn name(self) -> &'static str {
        match self {
            Grasp::Power => "power",
            Grasp::Precision => "precision",
            Grasp::Pinch => "pinch",
            Grasp::Handle => "handle",
        }
    }
}

/// The properties of one object (or of one demonstration's handling of it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Object {
    /// Width the hand opens to, cm.
    pub width_cm: f64,
    /// Height above the table that the hand aims at, cm.
    pub height_cm: f64,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Grasp type.
    pub grasp: Grasp,
}

/// Table III's objects: (noun, width cm, height cm, mass kg, grasp). Values
/// are spread so that no two objects share a grasp type with a width and
/// height within ±10% of each other, which keeps the nine apart in the
/// approach even with the per-demonstration variation.
const TABLE3: [(&str, f64, f64, f64, Grasp); 9] = [
    ("tractor", 9.0, 8.0, 0.45, Grasp::Power),
    ("hammer", 2.5, 3.0, 0.35, Grasp::Handle),
    ("ball", 6.0, 5.0, 0.05, Grasp::Power),
    ("bus", 7.0, 12.0, 0.30, Grasp::Power),
    ("modi", 4.0, 10.0, 0.10, Grasp::Precision),
    ("car", 4.5, 4.5, 0.15, Grasp::Pinch),
    ("cup", 3.5, 7.0, 0.20, Grasp::Handle),
    ("cubes", 2.5, 2.5, 0.03, Grasp::Pinch),
    ("spiky", 7.5, 7.0, 0.08, Grasp::Precision),
];

/// Ranges of the properties, for nouns outside Table III.
const WIDTH_CM: (f64, f64) = (2.0, 9.5);
const HEIGHT_CM: (f64, f64) = (2.5, 12.0);
const MASS_KG: (f64, f64) = (0.03, 0.45);
const GRASPS: [Grasp; 4] = [Grasp::Power, Grasp::Precision, Grasp::Pinch, Grasp::Handle];

impl Object {
    /// The object a noun names: Table III's values, or for another noun
    /// values from its name's hash (the same noun always gets the same).
    pub fn of(noun: &str) -> Object {
        if let Some(&(_, width_cm, height_cm, mass_kg, grasp)) =
            TABLE3.iter().find(|(n, ..)| *n == noun)
        {
            return Object {
                width_cm,
                height_cm,
                mass_kg,
                grasp,
            };
        }
        let h = noun.bytes().fold(7u64, |h, b| mix(h ^ u64::from(b)));
        let pick = |salt: u64, (lo, hi): (f64, f64)| {
            lo + (hi - lo) * (mix(h ^ salt) % 1000) as f64 / 1000.0
        };
        Object {
            width_cm: pick(1, WIDTH_CM),
            height_cm: pick(2, HEIGHT_CM),
            mass_kg: pick(3, MASS_KG),
            grasp: GRASPS[(mix(h ^ 4) % GRASPS.len() as u64) as usize],
        }
    }

    /// This object as one demonstration handles it: each continuous property
    /// scaled by a factor in [0.9, 1.1) drawn from `seed`.
    pub fn varied(self, seed: u64) -> Object {
        self.varied_by(seed, 1.0)
    }

    /// [`Object::varied`] with the variation scaled by `scale` (0: none).
    pub fn varied_by(self, seed: u64, scale: f64) -> Object {
        let vary = |v: f64, k: u64| v * (1.0 + 0.1 * scale * noise(seed, k));
        Object {
            width_cm: vary(self.width_cm, 21),
            height_cm: vary(self.height_cm, 22),
            mass_kg: vary(self.mass_kg, 23),
            grasp: self.grasp,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variation_stays_within_ten_percent_and_keeps_the_grasp() {
        let ball = Object::of("ball");
        for seed in 0..200 {
            let v = ball.varied(seed);
            assert_eq!(v.grasp, Grasp::Power);
            for (a, b) in [
                (v.width_cm, ball.width_cm),
                (v.height_cm, ball.height_cm),
                (v.mass_kg, ball.mass_kg),
            ] {
                assert!((a / b - 1.0).abs() <= 0.1, "{a} vs {b}");
            }
        }
        assert_ne!(ball.varied(1), ball.varied(2));
        assert_eq!(ball.varied(1), ball.varied(1));
    }

    #[test]
    fn other_nouns_get_stable_values_in_range() {
        let a = Object::of("teapot");
        assert_eq!(a, Object::of("teapot"));
        assert_ne!(a, Object::of("kettle"));
        assert!((WIDTH_CM.0..=WIDTH_CM.1).contains(&a.width_cm));
        assert!((HEIGHT_CM.0..=HEIGHT_CM.1).contains(&a.height_cm));
        assert!((MASS_KG.0..=MASS_KG.1).contains(&a.mass_kg));
    }

    #[test]
    fn no_two_table3_objects_share_a_grasp_and_a_similar_size_and_height() {
        // Within ±10% each, two values a < b can meet when b / a <= 1.1 / 0.9.
        let close = |a: f64, b: f64| a.max(b) / a.min(b) <= 1.1 / 0.9;
        for (i, a) in TABLE3.iter().enumerate() {
            for b in &TABLE3[i + 1..] {
                assert!(
                    a.4 != b.4 || !close(a.1, b.1) || !close(a.2, b.2),
                    "{} and {}",
                    a.0,
                    b.0
                );
            }
        }
    }
}
