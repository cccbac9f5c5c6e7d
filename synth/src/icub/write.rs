//! Writing demonstrations as the iCub yarpdatadumper lays them out:
//! `head/head`, `torso/torso`, `left_arm/left_arm`, `right_arm/right_arm`,
//! each with an `info.log` naming `/icub/<part>/state:o` and a `data.log`,
//! plus the session's `command.txt`. The whole set goes to a temporary
//! folder first and is renamed into place, so a failed run leaves nothing.

use std::fmt::Write as _;
use std::path::Path;

use super::Demo;
use super::motion::{self, Pose};
use crate::samples::{mix, noise};
use mtdata_dataset::error::{Error, Result};
use mtdata_vocab::Vocab;

/// One port: folder, port name, which part of the pose, period.
pub(super) struct SynthPort {
    pub(super) folder: &'static str,
    pub(super) name: &'static str,
    part: fn(&Pose) -> &[f64],
    period_us: u64,
}

/// One sample a port sends.
pub(super) struct Sample {
    /// Envelope counter; it jumps over dropped packets.
    pub(super) seq: u64,
    /// Send time, unix microseconds (with jitter).
    pub(super) stamp_us: u64,
    /// Joint angles, degrees, with sensor noise.
    pub(super) values: Vec<f64>,
}

/// Everything port `p` of `demo` sends, the same for every output format.
pub(super) fn samples(demo: &Demo, p: usize, start_us: u64) -> Vec<Sample> {
    let port = &PORTS[p];
    let seed = mix(demo.seed ^ (p as u64 + 1));
    // Ports start a few ms apart, as separately connected dumpers do.
    let offset_us = 1_000 + mix(seed) % 5_000;
    let mut out = Vec::new();
    let mut seq = 0u64;
    let mut t = offset_us;
    while t < demo.duration_us {
        let i = t / port.period_us;
        seq += 1;
        // About one packet in 200 is lost: the seq jumps over it.
        if !mix(seed ^ i).is_multiple_of(200) {
            let jitter = mix(seed.wrapping_add(i)) % 1_000;
            let pose = motion::pose(demo, t as f64 / demo.duration_us as f64);
            let values = (port.part)(&pose)
                .iter()
                .enumerate()
                .map(|(j, v)| v + 0.05 * noise(seed ^ ((j as u64 + 1) << 20), i))
                .collect();
            out.push(Sample {
                seq,
                stamp_us: start_us + t + jitter,
                values,
            });
        }
        t += port.period_us;
    }
    out
}

pub(super) const PORTS: [SynthPort; 4] = [
    SynthPort {
        folder: "head/head",
        name: "/icub/head/state:o",
        part: |p| &p.head,
        period_us: 10_000,
    },
    SynthPort {
        folder: "torso/torso",
        name: "/icub/torso/state:o",
        part: |p| &p.torso,
        period_us: 20_000,
    },
    SynthPort {
        folder: "left_arm/left_arm",
        name: "/icub/left_arm/state:o",
        part: |p| &p.left_arm,
        period_us: 10_000,
    },
    SynthPort {
        folder: "right_arm/right_arm",
        name: "/icub/right_arm/state:o",
        part: |p| &p.right_arm,
        period_us: 10_000,
    },
];

/// Unix time of the first demonstration; each next one starts 10 s later.
pub(super) const START_US: u64 = 1_700_000_000_000_000;

/// How demonstrations are written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// yarpdatadumper session folders.
    Yarp,
    /// One ROS 2 MCAP file per demonstration.
    Ros2Mcap,
    /// One ROS1 bag per demonstration.
    Ros1,
}

/// Writes every demonstration under `dir`, with a `demos.csv` index of what
/// each session shows. The folder is built as `DIR.mtdata-tmp` and renamed
/// into place when complete. An existing, non-empty `dir` is refused unless
/// `force`, and even then only when it holds nothing but what this writes
/// (see [`is_synth_entry`]).
///
/// With `camera`, each yarp session also gets a 30 Hz `cam/left` image port
/// ([`super::camera`]), and each MCAP file and ROS1 bag a `sensor_msgs/Image`
/// topic `/icub/cam/left/image_raw` with the same frames.
pub fn write_sessions(
    dir: &Path,
    demos: &[Demo],
    format: Format,
    camera: bool,
    force: bool,
    vocab: Option<&Vocab>,
) -> Result<()> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |error| Error::Io { path, error }
    };
    let dir = mtdata_output::Target::dir(dir, is_synth_entry)
        .check(&[], force)?
        .path()
        .to_path_buf();
    let tmp = mtdata_output::AtomicDir::create(&dir)?;
    let mut index = String::from(
        "session,verb,noun,location,location_deg,repeat,azimuth_deg,arm,duration_s,grasp,width_cm,height_cm,mass_kg,command\n",
    );
    match format {
        Format::Ros2Mcap => super::mcap::write_mcap(tmp.path(), demos, camera)?,
        Format::Ros1 => {
            super::bag::write_bags(tmp.path(), demos, &super::mcap::joint_names()?, camera)?
        }
        Format::Yarp => {}
    }
    for (k, demo) in demos.iter().enumerate() {
        if format == Format::Yarp {
            let start_us = START_US + k as u64 * 10_000_000;
            write_session(&tmp.path().join(&demo.name), demo, start_us)?;
            if camera {
                super::camera::write_camera(&tmp.path().join(&demo.name), demo, start_us)?;
            }
        }
        let _ = writeln!(
            index,
            "{},{},{},{},{:.1},{},{:.3},{},{:.3},{},{:.3},{:.3},{:.3},\"{}\"",
            demo.name,
            demo.verb,
            demo.noun,
            demo.location,
            demo.location_deg,
            demo.repeat,
            demo.azimuth_deg,
            if demo.right_arm { "right" } else { "left" },
            demo.duration_us as f64 * 1e-6,
            demo.object.grasp.name(),
            demo.object.width_cm,
            demo.object.height_cm,
            demo.object.mass_kg,
            demo.command
        );
    }
    let csv = tmp.path().join("demos.csv");
    std::fs::write(&csv, index).map_err(io(&csv))?;
    // A vocabulary other than Table III goes beside the sessions, where
    // `mtdata ingest` finds it to suggest when their words are unknown.
    if let Some(v) = vocab {
        let file = tmp.path().join("vocab.toml");
        std::fs::write(&file, v.to_toml_string()).map_err(io(&file))?;
    }
    tmp.commit()?;
    Ok(())
}

/// The entries `synth icub` writes: `demos.csv`, `vocab.toml` (with
/// `--vocab`), session folders (with a `command.txt`), `.mcap` files and
/// `.bag` files.
pub fn is_synth_entry(entry: &Path) -> bool {
    let name = entry.file_name().and_then(|n| n.to_str()).unwrap_or("");
    name == "demos.csv"
        || name == "vocab.toml"
        || name.ends_with(".mcap")
        || name.ends_with(".bag")
        || entry.join("command.txt").is_file()
}

fn write_session(root: &Path, demo: &Demo, start_us: u64) -> Result<()> {
    let write = |path: &Path, text: &str| -> Result<()> {
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|error| Error::Io {
                path: parent.to_path_buf(),
                error,
            })?;
        }
        std::fs::write(path, text).map_err(|error| Error::Io {
            path: path.to_path_buf(),
            error,
        })
    };
    let stamp = |us: u64| format!("{}.{:06}", us / 1_000_000, us % 1_000_000);
    write(&root.join("command.txt"), &format!("{}\n", demo.command))?;
    for (p, port) in PORTS.iter().enumerate() {
        let info = format!(
            "Type: Bottle;\nStamp: rx;\n[{}] {} [connected]\n[{}] {} [disconnected]\n",
            stamp(start_us),
            port.name,
            stamp(start_us + demo.duration_us + 50_000),
            port.name
        );
        let mut data = String::new();
        for sample in samples(demo, p, start_us) {
            let _ = write!(data, "{} {}", sample.seq, stamp(sample.stamp_us));
            for v in &sample.values {
                let _ = write!(data, " {v:.6}");
            }
            data.push('\n');
        }
        let dir = root.join(port.folder);
        write(&dir.join("info.log"), &info)?;
        write(&dir.join("data.log"), &data)?;
    }
    Ok(())
}
