#![allow(clippy::unwrap_used)]
//! `mtdata synth icub`: the synthetic demonstrations read back through the
//! real `inspect` and `ingest`, and the motion depends on the command as the
//! generator promises (simple statistics over a generated set).

use std::fs;
use std::path::Path;

use mtdata_dataset::dataset::Dataset;
use mtdata_vocab::Vocab;

use crate::common::{mtdata, ok};

/// The names of 3 locations: their nominal azimuths.
const AZ3: [&str; 3] = ["az-35.0", "az+0.0", "az+35.0"];

/// 3 verbs x 2 objects x 3 locations, ingested into `d.parquet`.
fn generated(dir: &Path) -> Dataset {
    let d = generate(dir, "lift,reach,push", "ball,cup", "3", 18);
    assert_eq!(d.sequences.len(), 18);
    d
}

/// `synth icub` of these verbs x objects x locations (seed 5; `count`
/// sessions) into `demos/`, every session ingested into `d.parquet`.
fn generate(dir: &Path, verbs: &str, objects: &str, locations: &str, count: usize) -> Dataset {
    let args = [
        "synth",
        "icub",
        "-o",
        "demos",
        "--verbs",
        verbs,
        "--objects",
        objects,
        "--locations",
        locations,
        "--seed",
        "5",
    ];
    let out = ok(mtdata(&args, dir));
    assert!(
        out.contains(&format!("{count} synthetic demonstrations")),
        "{out}"
    );
    let mut sessions: Vec<String> = fs::read_dir(dir.join("demos"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| p.display().to_string())
        .collect();
    sessions.sort();
    let mut args = vec!["ingest".to_owned()];
    args.extend(sessions);
    args.extend(["-o".to_owned(), "d.parquet".to_owned()]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    ok(mtdata(&args, dir));
    Dataset::read(&dir.join("d.parquet")).unwrap()
}

/// The channel prefix of the arm that acts in `session`, from `demos.csv`:
/// the one on the object's side, which at the centre depends on the placement.
fn acting(dir: &Path, session: &str) -> &'static str {
    let index = fs::read_to_string(dir.join("demos/demos.csv")).unwrap();
    let line = index
        .lines()
        .find(|l| l.starts_with(&format!("{session},")))
        .unwrap();
    if line.split(',').nth(7) == Some("right") {
        "right_arm.r_"
    } else {
        "left_arm.l_"
    }
}

/// Values of one channel of one sequence.
fn channel(d: &Dataset, seq: &str, name: &str) -> Vec<f64> {
    let c = d.channels.iter().position(|x| x == name).unwrap();
    let s = d.sequences.iter().find(|s| s.id == seq).unwrap();
    s.values
        .chunks(d.channels.len())
        .map(|row| row[c])
        .collect()
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn sessions_look_like_the_icub_dumper_to_inspect() {
    let dir = tempfile::tempdir().unwrap();
    generated(dir.path());
    let json = ok(mtdata(
        &["inspect", "demos/lift-ball-az-35.0-r0", "--json"],
        dir.path(),
    ));
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let streams = v["streams"].as_array().unwrap();
    let find = |port: &str| streams.iter().find(|s| s["port"] == port).unwrap();
    for (port, width, rate) in [
        ("/icub/head/state:o", 6, 100.0),
        ("/icub/torso/state:o", 3, 50.0),
        ("/icub/left_arm/state:o", 16, 100.0),
        ("/icub/right_arm/state:o", 16, 100.0),
    ] {
        let s = find(port);
        assert_eq!(s["width"], width, "{port}");
        let measured = s["rate_hz"].as_f64().unwrap();
        assert!((measured - rate).abs() < 2.0, "{port}: {measured} Hz");
    }
    let command =
        fs::read_to_string(dir.path().join("demos/lift-ball-az-35.0-r0/command.txt")).unwrap();
    assert_eq!(Vocab::table3().encode(&command).unwrap().verb(), "lift");
}

#[test]
fn ingest_gives_one_sequence_per_demonstration_with_its_command() {
    let dir = tempfile::tempdir().unwrap();
    let d = generated(dir.path());
    assert_eq!(d.sequences.len(), 18);
    assert_eq!(d.channels.len(), 43);
    let vocab = Vocab::table3();
    for s in &d.sequences {
        let (verb, rest) = s.id.split_once('-').unwrap();
        let noun = rest.split('-').next().unwrap();
        let verb_value = vocab.lookup(verb).unwrap().1.value;
        let noun_value = vocab.lookup(noun).unwrap().1.value;
        assert!(
            channel(&d, &s.id, "command.verb")
                .iter()
                .all(|&v| v == verb_value),
            "{}",
            s.id
        );
        assert!(
            channel(&d, &s.id, "command.noun")
                .iter()
                .all(|&v| v == noun_value),
            "{}",
            s.id
        );
        assert!(s.len() >= 30, "{}: {} steps", s.id, s.len());
    }
}

#[test]
fn the_head_follows_the_location_and_the_verb_shapes_the_arm() {
    let dir = tempfile::tempdir().unwrap();
    let d = generated(dir.path());
    // Neck yaw: object on the robot's left (loc0) < centre (loc1) < right (loc2).
    for verb in ["lift", "reach", "push"] {
        let yaw: Vec<f64> = (0..3)
            .map(|l| {
                mean(&channel(
                    &d,
                    &format!("{verb}-ball-{}-r0", AZ3[l]),
                    "head.neck_yaw",
                ))
            })
            .collect();
        assert!(
            yaw[0] < -5.0 && yaw[2] > 5.0 && yaw[0] < yaw[1] && yaw[1] < yaw[2],
            "{verb}: {yaw:?}"
        );
    }
    // Right half: the right arm acts and the left rests (it barely moves).
    let spread = |v: &[f64]| {
        v.iter().cloned().fold(f64::MIN, f64::max) - v.iter().cloned().fold(f64::MAX, f64::min)
    };
    let right = channel(&d, "reach-ball-az+35.0-r0", "right_arm.r_shoulder_pitch");
    let left = channel(&d, "reach-ball-az+35.0-r0", "left_arm.l_shoulder_pitch");
    assert!(
        spread(&right) > 10.0 && spread(&left) < 1.0,
        "{} {}",
        spread(&right),
        spread(&left)
    );
    // Lift raises the arm higher than reach (more negative shoulder pitch)
    // and closes the hand (the index flexes; the spread, hand_finger, is
    // the grasp's and need not change); push extends the elbow further
    // than reach.
    let min = |seq: &str, ch: &str| {
        channel(&d, seq, ch)
            .iter()
            .cloned()
            .fold(f64::MAX, f64::min)
    };
    let max = |seq: &str, ch: &str| {
        channel(&d, seq, ch)
            .iter()
            .cloned()
            .fold(f64::MIN, f64::max)
    };
    let joint = |seq: &str, j: &str| format!("{}{j}", acting(dir.path(), seq));
    for loc in AZ3 {
        let (lift, reach, push) = (
            format!("lift-cup-{loc}-r0"),
            format!("reach-cup-{loc}-r0"),
            format!("push-cup-{loc}-r0"),
        );
        let (p_lift, p_reach) = (
            min(&lift, &joint(&lift, "shoulder_pitch")),
            min(&reach, &joint(&reach, "shoulder_pitch")),
        );
        assert!(
            p_lift < p_reach - 15.0,
            "loc {loc}: shoulder pitch {p_lift} vs {p_reach}"
        );
        let (f_lift, f_reach) = (
            max(&lift, &joint(&lift, "index_distal")),
            max(&reach, &joint(&reach, "index_distal")),
        );
        assert!(
            f_lift > f_reach + 10.0,
            "loc {loc}: hand {f_lift} vs {f_reach}"
        );
        let (e_push, e_reach) = (
            min(&push, &joint(&push, "elbow")),
            min(&reach, &joint(&reach, "elbow")),
        );
        assert!(
            e_push < e_reach - 10.0,
            "loc {loc}: elbow {e_push} vs {e_reach}"
        );
    }
}

/// The value of `name` in `seq` at fraction `s` of its steps (the nearest).
fn at(d: &Dataset, seq: &str, name: &str, s: f64) -> f64 {
    let v = channel(d, seq, name);
    v[((v.len() - 1) as f64 * s).round() as usize]
}

/// Each object property acts on the joints as the README's table says, and
/// already at the end of the approach (s = 0.35) for the verbs that never
/// grasp (push, point) as well as for those that do. The objects are paired
/// to differ in the property under test: tractor (9 cm) and ball (6 cm),
/// both power grasps, in width; bus (12 cm high) and ball (5 cm), both
/// power, in height; tractor (0.45 kg) and ball (0.05 kg) in mass; ball,
/// cubes, spiky and hammer in grasp type (power, pinch, precision, handle).
#[test]
fn each_object_property_acts_on_the_joints_as_documented() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let objects = "ball,tractor,bus,cubes,spiky,hammer";
    let d = generate(dir, "grasp,lift,push,point", objects, "2", 48);
    assert_eq!(d.sequences.len(), 48);
    let session = |verb: &str, noun: &str, loc: usize| {
        format!("{verb}-{noun}-{}-r0", ["az-35.0", "az+35.0"][loc])
    };
    // Joint `j` of the acting arm at fraction `s` of `verb` on `noun`.
    let arm = |verb: &str, noun: &str, loc: usize, j: &str, s: f64| {
        let seq = session(verb, noun, loc);
        at(&d, &seq, &format!("{}{j}", acting(dir, &seq)), s)
    };
    const APPROACHED: f64 = 0.35;
    for loc in 0..2 {
        for verb in ["grasp", "lift", "push", "point"] {
            let q = |noun: &str, j: &str| arm(verb, noun, loc, j, APPROACHED);
            let at_loc = format!("{verb} loc{loc}");
            // Width: the hand spreads wider for the wider object.
            let (wide, narrow) = (q("tractor", "hand_finger"), q("ball", "hand_finger"));
            assert!(wide > narrow + 3.0, "{at_loc}: spread {wide} vs {narrow}");
            // Height: a taller object raises the shoulder (more negative
            // pitch) and the wrist, and the head looks less far down.
            let (tall, low) = (q("bus", "shoulder_pitch"), q("ball", "shoulder_pitch"));
            assert!(tall < low - 4.0, "{at_loc}: shoulder {tall} vs {low}");
            let (tall, low) = (q("bus", "wrist_pitch"), q("ball", "wrist_pitch"));
            assert!(tall > low + 8.0, "{at_loc}: wrist {tall} vs {low}");
            let neck =
                |noun: &str| at(&d, &session(verb, noun, loc), "head.neck_pitch", APPROACHED);
            let (tall, low) = (neck("bus"), neck("ball"));
            assert!(tall > low + 4.0, "{at_loc}: neck {tall} vs {low}");
            // Grasp type: a pinch curls the middle finger in while a power
            // grasp keeps it open; a handle turns the wrist.
            let (pinch, power) = (q("cubes", "middle_proximal"), q("ball", "middle_proximal"));
            assert!(pinch > power + 5.0, "{at_loc}: middle {pinch} vs {power}");
            let (handle, power) = (q("hammer", "wrist_prosup"), q("ball", "wrist_prosup"));
            assert!(
                handle < -10.0 && power.abs() < 3.0,
                "{at_loc}: prosup {handle} vs {power}"
            );
            // A precision grasp keeps the fingertips straight (pointing
            // straightens every index anyway).
            if verb != "point" {
                let (precision, power) = (q("spiky", "index_distal"), q("ball", "index_distal"));
                assert!(
                    precision < power - 5.0,
                    "{at_loc}: index distal {precision} vs {power}"
                );
            }
        }
        // Closing (grasp, from the approach to the hold): only the fingers
        // the grasp uses flex.
        let closing = |noun: &str, j: &str| {
            arm("grasp", noun, loc, j, 0.75) - arm("grasp", noun, loc, j, APPROACHED)
        };
        for (noun, middle_closes, pinky_closes) in [
            ("ball", true, true),
            ("hammer", true, true),
            ("spiky", true, false),
            ("cubes", false, false),
        ] {
            let (index, middle, pinky) = (
                closing(noun, "index_proximal"),
                closing(noun, "middle_proximal"),
                closing(noun, "pinky"),
            );
            assert!(index > 10.0, "{noun} loc{loc}: index closes by {index}");
            assert_eq!(
                middle > 10.0,
                middle_closes,
                "{noun} loc{loc}: middle {middle}"
            );
            assert!(
                middle_closes || middle.abs() < 1.0,
                "{noun} loc{loc}: middle {middle}"
            );
            assert_eq!(pinky > 10.0, pinky_closes, "{noun} loc{loc}: pinky {pinky}");
            assert!(
                pinky_closes || pinky.abs() < 1.0,
                "{noun} loc{loc}: pinky {pinky}"
            );
        }
        // Mass (lift): the heavy tractor comes up more slowly than the
        // light ball (the fastest rise of the shoulder per unit of the
        // demonstration), and its load makes the elbow sag while held.
        let rise = |noun: &str| {
            let seq = session("lift", noun, loc);
            let v = channel(&d, &seq, &format!("{}shoulder_pitch", acting(dir, &seq)));
            let n = v.len() - 1;
            (n * 45 / 100..n * 80 / 100)
                .map(|k| (v[k] - v[k + 1]) * n as f64)
                .fold(f64::MIN, f64::max)
        };
        let (heavy, light) = (rise("tractor"), rise("ball"));
        assert!(heavy < 0.7 * light, "loc{loc}: rise {heavy} vs {light}");
        let sag = |noun: &str| {
            arm("lift", noun, loc, "elbow", 0.78) - arm("lift", noun, loc, "elbow", 0.45)
        };
        let (heavy, light) = (sag("tractor"), sag("ball"));
        assert!(
            heavy < light - 4.0,
            "loc{loc}: elbow moves {heavy} vs {light}"
        );
    }
    // demos.csv says how each demonstration handled its object.
    let index = fs::read_to_string(dir.join("demos/demos.csv")).unwrap();
    assert!(
        index.starts_with("session,verb,noun,location,location_deg,repeat,azimuth_deg,arm,duration_s,grasp,width_cm,height_cm,mass_kg,command\n"),
        "{index}"
    );
    let row = index
        .lines()
        .find(|l| l.starts_with("grasp-hammer-az-35.0-r0,"))
        .unwrap();
    let fields: Vec<&str> = row.split(',').collect();
    assert_eq!(fields[9], "handle", "{row}");
    let width: f64 = fields[10].parse().unwrap();
    assert!((2.25..=2.75).contains(&width), "{row}");
}

#[test]
fn a_seed_gives_the_same_bytes_and_another_seed_other_bytes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let run = |out: &str, seed: &str| {
        ok(mtdata(
            &[
                "synth",
                "icub",
                "-o",
                out,
                "--verbs",
                "grasp",
                "--objects",
                "car",
                "--locations",
                "1",
                "--seed",
                seed,
            ],
            d,
        ));
        fs::read(
            d.join(out)
                .join("grasp-car-az+0.0-r0/right_arm/right_arm/data.log"),
        )
        .unwrap()
    };
    assert_eq!(run("a", "1"), run("b", "1"));
    assert_ne!(run("a2", "1"), run("c", "2"));
}

#[test]
fn bad_requests_are_clear_errors_that_write_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = mtdata(&["synth", "icub", "-o", "x", "--verbs", "fly"], d);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("\"fly\" is not a verb of the vocabulary; the verbs are: slide left"),
        "{err}"
    );
    assert!(!d.join("x").exists());
    // An existing folder with something in it is refused without --force
    // (an empty one counts as absent), and nothing is left behind.
    fs::create_dir(d.join("y")).unwrap();
    fs::write(d.join("y/notes.txt"), "mine").unwrap();
    let out = mtdata(
        &[
            "synth",
            "icub",
            "-o",
            "y",
            "--verbs",
            "lift",
            "--objects",
            "cup",
        ],
        d,
    );
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(
        err.contains("already exists; replace it with --force"),
        "{err}"
    );
    assert_eq!(
        fs::read_dir(d).unwrap().count(),
        1,
        "something was left behind"
    );
    assert_eq!(fs::read_dir(d.join("y")).unwrap().count(), 1);
}

#[test]
fn ros_outputs_ingest_to_the_yarp_dataset() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let synth = |out: &str, format: &str| {
        let args = [
            "synth",
            "icub",
            "-o",
            out,
            "--verbs",
            "lift,point",
            "--objects",
            "cup",
            "--locations",
            "2",
            "--seed",
            "9",
            "--format",
            format,
        ];
        ok(mtdata(&args, d));
    };
    synth("y", "yarp");
    synth("r", "ros2-mcap");
    synth("b", "ros1");
    let layout = concat!(env!("CARGO_MANIFEST_DIR"), "/data/layouts/icub43-ros.toml");
    let mut sessions: Vec<String> = fs::read_dir(d.join("y"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| p.display().to_string())
        .collect();
    sessions.sort();
    let bags: Vec<String> = sessions
        .iter()
        .map(|s| s.replace("/y/", "/r/") + ".mcap")
        .collect();
    let ingest = |inputs: &[String], extra: &[&str], out: &str| {
        let mut args: Vec<&str> = vec!["ingest"];
        args.extend(inputs.iter().map(String::as_str));
        args.extend_from_slice(extra);
        args.extend_from_slice(&["-o", out]);
        ok(mtdata(&args, d));
        Dataset::read(&d.join(out)).unwrap()
    };
    let yarp = ingest(&sessions, &[], "y.parquet");
    let native = ingest(&bags, &["--layout", layout], "native.parquet");
    // rosbags (a reader nobody here wrote) decodes the same file: the CDR is right.
    let python = ingest(
        &bags,
        &["--layout", layout, "--reader", "python"],
        "python.parquet",
    );
    assert_eq!(yarp.channels, native.channels);
    assert_eq!(yarp.sequences.len(), 4);
    for ((y, n), p) in yarp
        .sequences
        .iter()
        .zip(&native.sequences)
        .zip(&python.sequences)
    {
        assert_eq!(y.id, n.id);
        assert_eq!(y.stamp_ns, n.stamp_ns, "{}", y.id);
        assert_eq!(n.values, p.values, "{}", y.id);
        // yarp text keeps 6 decimals of a degree; MCAP keeps the f64.
        let worst = y
            .values
            .iter()
            .zip(&n.values)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-5, "{}: {worst}", y.id);
    }
}
