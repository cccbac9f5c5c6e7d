//! Synthetic iCub demonstrations of verb x object commands (the paper's Case 2
//! task; its recordings are not public), written as yarpdatadumper sessions
//! that `mtdata ingest` reads like real ones.
//!
//! **This data is synthetic.** One session per demonstration (verbs x objects x
//! table locations x repeats). The motion depends on the command as the paper
//! describes: the head turns to the object's location, the torso leans with
//! the reach, the acting arm (the one on the object's side) runs the verb's
//! primitive towards the object, and the other arm stays at rest (see
//! [`motion`]). Each object has physical properties ([`objects`]): a width
//! the hand opens to, a grasp type (power, precision, pinch, handle) that
//! sets the finger pattern ([`hand`]), a height the arm and head aim at, and
//! a mass that slows whatever moves it and makes the lifting arm sag. They show from the
//! approach on, for every verb, as a demonstrator pre-shapes the hand and
//! aims while reaching. Repeats vary the placement, the duration and each
//! property (±10%). Ports run at different rates
//! (head and arms 100 Hz, torso 50 Hz) with stamp jitter, an occasional
//! dropped packet (the seq jumps) and sensor noise. Everything derives from
//! the seed, with the same integer hash as the shipped samples, so a set is
//! byte-identical across runs and platforms.

/// The fields of `sensor_msgs/JointState` after its header, as ROS 1 and
/// ROS 2 both define them (`bag.rs` and `mcap.rs` add their own header).
macro_rules! joint_state_fields {
    () => {
        "string[] name
float64[] position
float64[] velocity
float64[] effort
"
    };
}

/// The fields of `sensor_msgs/Image` after its header, as ROS 1 and ROS 2
/// both define them.
macro_rules! image_fields {
    () => {
        "uint32 height
uint32 width
string encoding
uint8 is_bigendian
uint32 step
uint8[] data
"
    };
}

mod bag;
pub mod camera;
pub mod hand;
mod mcap;
pub mod motion;
pub mod objects;
mod write;

use mtdata_vocab::{Kind, Vocab};

use crate::samples::{mix, noise};
use mtdata_dataset::error::{Error, Result};

pub use objects::{Grasp, Object};

/// A `--verbs`/`--objects` value: `all` (`None`: every entry of the
/// vocabulary), or words separated by commas.
pub fn word_list(text: &str) -> Option<Vec<String>> {
    (text.trim() != "all").then(|| text.split(',').map(|s| s.trim().to_owned()).collect())
}
pub use write::{Format, is_synth_entry, write_sessions};

/// What to generate.
#[derive(Debug, Clone)]
pub struct SynthOptions {
    /// Verbs (vocabulary phrases or aliases); `None`: every verb.
    pub verbs: Option<Vec<String>>,
    /// Objects (nouns); `None`: every noun.
    pub objects: Option<Vec<String>>,
    /// Table locations, spread from the robot's left to its right.
    pub locations: usize,
    /// Demonstrations per verb, object and location.
    pub repeats: usize,
    /// Seed of everything random.
    pub seed: u64,
    /// Scale of the per-demonstration variation of placement, duration and
    /// object properties: 1 as described above, 0 for none (every repeat
    /// the command's nominal demonstration: the truth a generated one is
    /// scored against). Stamp jitter, drops and sensor noise stay.
    pub variation: f64,
}

/// One demonstration to generate.
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    /// Session folder name, e.g. `lift-ball-az+35.0-r0`.
    pub name: String,
    /// Canonical verb.
    pub verb: String,
    /// Canonical noun.
    pub noun: String,
    /// Location index.
    pub location: usize,
    /// Repeat index.
    pub repeat: usize,
    /// Direction of the object from the robot, degrees (negative: its left).
    pub azimuth_deg: f64,
    /// The location's nominal azimuth (degrees), which names it; the
    /// repeats vary around it.
    pub location_deg: f64,
    /// How far the object is, 0 (near) to 1 (far).
    pub distance: f64,
    /// The object as this demonstration handles it: its properties, each
    /// varied by up to ±10% from the object's own.
    pub object: Object,
    /// Whether the right arm acts (objects on the right half).
    pub right_arm: bool,
    /// Length of the demonstration, microseconds.
    pub duration_us: u64,
    /// The spoken command, as a person might say it.
    pub command: String,
    /// Seed of this demonstration's jitter, drops and noise.
    pub seed: u64,
}

/// Resolves a list of phrases to canonical entries of `kind`.
fn entries(vocab: &Vocab, kind: Kind, wanted: &Option<Vec<String>>) -> Result<Vec<String>> {
    let all = || {
        vocab
            .entries(kind)
            .iter()
            .map(|e| e.phrase.clone())
            .collect()
    };
    let Some(wanted) = wanted else {
        return Ok(all());
    };
    let mut out: Vec<String> = Vec::new();
    for w in wanted {
        match vocab.lookup(w) {
            Some((k, entry)) if k == kind.to_string() => {
                if !out.contains(&entry.phrase) {
                    out.push(entry.phrase.clone());
                }
            }
            _ => {
                let known: Vec<String> = all();
                return Err(Error::Synth {
                    problem: format!(
                        "{w:?} is not a {kind} of the vocabulary; the {kind}s are: {}",
                        known.join(", ")
                    ),
                });
            }
        }
    }
    Ok(out)
}

/// Plans every demonstration: verbs x objects x locations x repeats, in that order.
pub fn plan(vocab: &Vocab, options: &SynthOptions) -> Result<Vec<Demo>> {
    if options.locations == 0 || options.repeats == 0 {
        return Err(Error::Synth {
            problem: "setting `locations` and setting `repeats` must be at least 1".to_owned(),
        });
    }
    if !(options.variation.is_finite() && (0.0..=2.0).contains(&options.variation)) {
        return Err(Error::Synth {
            problem: format!(
                "setting `variation` is {}; it must be between 0 (no per-demonstration variation) and 2 (twice the usual), 1 by default",
                options.variation
            ),
        });
    }
    let verbs = entries(vocab, Kind::Verb, &options.verbs)?;
    let nouns = entries(vocab, Kind::Noun, &options.objects)?;
    let mut demos = Vec::new();
    for verb in &verbs {
        for noun in &nouns {
            for location in 0..options.locations {
                for repeat in 0..options.repeats {
                    let seed = mix(options.seed ^ mix(demos.len() as u64 + 1));
                    demos.push(demo(vocab, verb, noun, location, repeat, options, seed));
                }
            }
        }
    }
    Ok(demos)
}

fn demo(
    vocab: &Vocab,
    verb: &str,
    noun: &str,
    location: usize,
    repeat: usize,
    options: &SynthOptions,
    seed: u64,
) -> Demo {
    let spread = if options.locations > 1 {
        location as f64 / (options.locations - 1) as f64
    } else {
        0.5
    };
    // Each repeat places the object a little differently around the
    // location's nominal azimuth, which names it.
    let nominal_deg = -35.0 + 70.0 * spread;
    let vary = options.variation;
    let azimuth_deg = nominal_deg + 3.0 * vary * noise(seed, 1);
    let distance =
        (0.3 + 0.4 * (location % 2) as f64 + 0.1 * vary * noise(seed, 2)).clamp(0.0, 1.0);
    let duration_us = (4_000_000.0 * (1.0 + 0.2 * vary * noise(seed, 3))) as u64;
    Demo {
        name: format!(
            "{}-{}-{}-r{repeat}",
            verb.replace(' ', "_"),
            noun.replace(' ', "_"),
            location_name(nominal_deg)
        ),
        verb: verb.to_owned(),
        noun: noun.to_owned(),
        location,
        repeat,
        azimuth_deg,
        location_deg: nominal_deg,
        distance,
        object: Object::of(noun).varied_by(seed, vary),
        right_arm: azimuth_deg >= 0.0,
        duration_us,
        command: spoken(vocab, verb, noun, seed),
        seed,
    }
}

/// A location's name in session names: its nominal azimuth, `az-35.0`,
/// `az+0.0`, so that a name always means one place, whatever the
/// `--locations` count (location 0 of 1 is at +0.0, of 2 at -35.0).
pub fn location_name(nominal_deg: f64) -> String {
    // -0.0 prints as "-0.0"; a location at 0 is "+0.0".
    let deg = if nominal_deg == 0.0 { 0.0 } else { nominal_deg };
    format!("az{deg:+.1}")
}

/// A way to say the command: the entry or one of its aliases, with the
/// stopwords people add ("please", "the") when the vocabulary has them.
fn spoken(vocab: &Vocab, verb: &str, noun: &str, seed: u64) -> String {
    let say = |kind: Kind, phrase: &str, salt: u64| -> String {
        let aliases = vocab
            .entries(kind)
            .iter()
            .find(|e| e.phrase == phrase)
            .map(|e| e.aliases.clone())
            .unwrap_or_default();
        let pick = mix(seed ^ salt);
        if !aliases.is_empty() && pick.is_multiple_of(4) {
            aliases[(pick / 4) as usize % aliases.len()].clone()
        } else {
            phrase.to_owned()
        }
    };
    let (v, n) = (say(Kind::Verb, verb, 11), say(Kind::Noun, noun, 13));
    let has = |w: &str| vocab.stopwords().iter().any(|s| s == w);
    let the = if has("the") { "the " } else { "" };
    match mix(seed ^ 17) % 4 {
        0 if has("please") => format!("please {v} {the}{n}"),
        1 => format!("{v} {n}"),
        2 => {
            let mut s = format!("{v} {the}{n}.");
            if let Some(first) = s.get(..1) {
                s = first.to_uppercase() + &s[1..];
            }
            s
        }
        _ => format!("{v} {the}{n}"),
    }
}
