//! Deterministic generators of yarpdatadumper data: the shipped sample
//! sessions under `data/samples/` (inputs of the golden tests) and large
//! data.log files for the parser benchmark. No randomness crate: a fixed
//! integer hash keeps the bytes identical across platforms and versions,
//! which the committed goldens depend on.

use std::fmt::Write as _;
use std::path::Path;

use mtdata_dataset::error::{Error, Result};

/// SplitMix64: a fixed, well-known integer mix for reproducible jitter.
pub(crate) fn mix(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    x ^ (x >> 31)
}

/// A number in [-1, 1) from `(seed, i)`.
pub(crate) fn noise(seed: u64, i: u64) -> f64 {
    (mix(seed.wrapping_mul(0x1_0000_0001) ^ i) >> 11) as f64 / (1u64 << 52) as f64 - 1.0
}

/// A data.log of an arm `state:o` port (16 joints, ~100 Hz) of at least
/// `target_bytes`, formatted as the dumper writes it.
pub fn synth_arm_log(target_bytes: usize) -> Vec<u8> {
    let mut out = String::with_capacity(target_bytes + 256);
    let mut i: u64 = 0;
    while out.len() < target_bytes {
        let t_us = 1_489_817_504_000_000 + i * 10_000 + (mix(i) % 500);
        let _ = write!(
            out,
            "{} {}.{:06}",
            953 + i,
            t_us / 1_000_000,
            t_us % 1_000_000
        );
        for j in 0..16u64 {
            let phase = i as f64 * 0.01 + j as f64;
            let value = 30.0 * phase.sin() + 0.001 * noise(j, i);
            let _ = write!(out, " {value:.6}");
        }
        out.push('\n');
        i += 1;
    }
    out.into_bytes()
}

/// A per-sequence joint file as `numpy.savetxt` writes it (`%.18e`,
/// single spaces, no header): `rows` steps of `cols` smooth joint angles,
/// sequence `seed` (each seed its own phases). For `mtdata bench parse
/// --arrays`.
pub fn synth_savetxt(rows: usize, cols: usize, seed: u64) -> Vec<u8> {
    let mut out = String::with_capacity(rows * cols * 25);
    for i in 0..rows as u64 {
        for j in 0..cols as u64 {
            let phase = i as f64 * 0.05 + j as f64 + seed as f64 * 0.37;
            let value = 30.0 * phase.sin() + 0.001 * noise(j + 64 * seed, i);
            if j > 0 {
                out.push(' ');
            }
            push_numpy_e(&mut out, value);
        }
        out.push('\n');
    }
    out.into_bytes()
}

/// `value` as numpy's `%.18e` prints it: `-1.234567890123456789e+01`
/// (Rust's `{:.18e}` gives `e1`; C's printf a sign and two digits).
fn push_numpy_e(out: &mut String, value: f64) {
    let text = format!("{value:.18e}");
    let (mantissa, exponent) = text.split_once('e').unwrap_or((&text, "0"));
    let exponent: i32 = exponent.parse().unwrap_or(0);
    let sign = if exponent < 0 { '-' } else { '+' };
    let _ = write!(out, "{mantissa}e{sign}{:02}", exponent.unsigned_abs());
}

/// One port of a sample session.
struct PortSpec<'a> {
    folder: &'a str,
    port: &'a str,
    joints: usize,
    period_us: u64,
    /// Write `stateExt:o` groups `( ... ) [ok] ( ... ) [ok]`.
    grouped: bool,
    /// Write tx and rx stamps.
    two_stamps: bool,
    /// Envelope counter `-1` (sender without envelope).
    no_envelope: bool,
}

/// What varies between sample sessions.
struct SessionSpec<'a> {
    name: &'a str,
    seed: u64,
    start_us: u64,
    duration_us: u64,
    /// A disconnect from..to, microseconds after start.
    hole_us: Option<(u64, u64)>,
    /// Cut the last line of this folder's data.log mid-write.
    cut_tail: Option<&'a str>,
    /// command.txt or words.txt content.
    command_file: (&'a str, &'a str),
    /// Add a 10 Hz camera port (frame references, no frame files).
    camera: bool,
    ports: Vec<PortSpec<'a>>,
}

/// Writes the sample sessions shipped in `data/samples/` into `dir`.
pub fn write_sample_sessions(dir: &Path) -> Result<()> {
    let arm = |folder, port, grouped| PortSpec {
        folder,
        port,
        joints: 16,
        period_us: 10_000,
        grouped,
        two_stamps: false,
        no_envelope: false,
    };
    let sessions = [
        SessionSpec {
            name: "lift-ball",
            seed: 1,
            start_us: 1_700_000_000_000_000,
            duration_us: 3_000_000,
            hole_us: None,
            cut_tail: Some("left_arm/left_arm"),
            command_file: ("command.txt", "Lift the ball."),
            camera: true,
            ports: vec![
                PortSpec {
                    folder: "head/head",
                    port: "/icub/head/state:o",
                    joints: 6,
                    period_us: 10_000,
                    grouped: false,
                    two_stamps: false,
                    no_envelope: false,
                },
                PortSpec {
                    folder: "torso/torso",
                    port: "/icub/torso/state:o",
                    joints: 3,
                    period_us: 20_000,
                    grouped: false,
                    two_stamps: false,
                    no_envelope: true,
                },
                arm("left_arm/left_arm", "/icub/left_arm/state:o", false),
                arm("right_arm/right_arm", "/icub/right_arm/state:o", false),
            ],
        },
        SessionSpec {
            name: "push-car-reconnect",
            seed: 2,
            start_us: 1_700_000_100_000_000,
            duration_us: 5_000_000,
            hole_us: Some((2_000_000, 3_000_000)),
            cut_tail: None,
            command_file: ("words.txt", "push,red,car"),
            camera: false,
            ports: vec![
                PortSpec {
                    folder: "head/head",
                    port: "/icub/head/stateExt:o",
                    joints: 6,
                    period_us: 10_000,
                    grouped: true,
                    two_stamps: true,
                    no_envelope: false,
                },
                PortSpec {
                    folder: "torso/torso",
                    port: "/icub/torso/state:o",
                    joints: 3,
                    period_us: 20_000,
                    grouped: false,
                    two_stamps: false,
                    no_envelope: false,
                },
                arm("left_arm/left_arm", "/icub/left_arm/stateExt:o", true),
                arm("right_arm/right_arm", "/icub/right_arm/state:o", false),
            ],
        },
    ];
    for session in &sessions {
        write_session(&dir.join(session.name), session)?;
    }
    Ok(())
}

fn write_session(root: &Path, s: &SessionSpec<'_>) -> Result<()> {
    let write = |path: &Path, bytes: &[u8]| -> Result<()> {
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(|error| Error::Io {
                path: parent.to_path_buf(),
                error,
            })?;
        }
        std::fs::write(path, bytes).map_err(|error| Error::Io {
            path: path.to_path_buf(),
            error,
        })
    };
    write(
        &root.join(s.command_file.0),
        format!("{}\n", s.command_file.1).as_bytes(),
    )?;
    if s.camera {
        let stamp = |us: u64| format!("{}.{:06}", us / 1_000_000, us % 1_000_000);
        let info = format!(
            "Type: Image;\n[{}] /icub/cam/left [connected]\n",
            stamp(s.start_us)
        );
        let mut data = String::new();
        for (k, t) in (0..s.duration_us).step_by(100_000).enumerate() {
            let _ = writeln!(
                data,
                "{} {} {k:08}.ppm [rgb]",
                500 + k,
                stamp(s.start_us + t + 7_000)
            );
        }
        write(&root.join("cam/left/info.log"), info.as_bytes())?;
        write(&root.join("cam/left/data.log"), data.as_bytes())?;
    }
    for (p, port) in s.ports.iter().enumerate() {
        let seed = s.seed * 100 + p as u64;
        let stamp = |us: u64| format!("{}.{:06}", us / 1_000_000, us % 1_000_000);
        let offset = 1_000 + mix(seed) % 5_000;
        let mut info = String::from("Type: Bottle;\n");
        info += if port.two_stamps {
            "Stamp: tx+rx;\n"
        } else {
            "Stamp: rx;\n"
        };
        let _ = writeln!(info, "[{}] {} [connected]", stamp(s.start_us), port.port);
        if let Some((a, b)) = s.hole_us {
            let _ = writeln!(
                info,
                "[{}] {} [disconnected]",
                stamp(s.start_us + a + 1_000),
                port.port
            );
            let _ = writeln!(
                info,
                "[{}] {} [connected]",
                stamp(s.start_us + b - 1_000),
                port.port
            );
        }
        let _ = writeln!(
            info,
            "[{}] {} [disconnected]",
            stamp(s.start_us + s.duration_us + 50_000),
            port.port
        );
        let mut data = String::new();
        let mut t = offset;
        let mut seq = 100 * p as i64;
        while t < s.duration_us {
            let i = t / port.period_us;
            seq += 1;
            let in_hole = s.hole_us.is_some_and(|(a, b)| t > a && t < b);
            // About one sample in 37 is dropped, as a lossy port does: seq jumps.
            if in_hole || mix(seed ^ i).is_multiple_of(37) {
                t += port.period_us;
                continue;
            }
            let jitter = mix(seed.wrapping_add(i)) % 2_000;
            let tx = s.start_us + t + jitter;
            let seq_text = if port.no_envelope {
                "-1".to_string()
            } else {
                seq.to_string()
            };
            let _ = write!(data, "{seq_text} {}", stamp(tx));
            if port.two_stamps {
                let _ = write!(data, " {}", stamp(tx + 300 + mix(i) % 700));
            }
            let values: Vec<String> = (0..port.joints)
                .map(|j| {
                    let x = (t as f64) * 1e-6;
                    let v = 20.0 * (x * (0.5 + 0.1 * j as f64) + seed as f64).sin()
                        + 0.01 * noise(seed + j as u64, i);
                    format!("{v:.6}")
                })
                .collect();
            if port.grouped {
                let _ = write!(
                    data,
                    " ({}) [ok] ({}) [ok]",
                    values.join(" "),
                    vec!["0.0"; port.joints].join(" ")
                );
            } else {
                let _ = write!(data, " {}", values.join(" "));
            }
            data.push('\n');
            t += port.period_us;
        }
        if s.cut_tail == Some(port.folder) {
            let _ = write!(
                data,
                "{} {}.12",
                seq + 1,
                (s.start_us + s.duration_us) / 1_000_000
            );
        }
        let dir = root.join(port.folder);
        write(&dir.join("info.log"), info.as_bytes())?;
        write(&dir.join("data.log"), data.as_bytes())?;
    }
    Ok(())
}
