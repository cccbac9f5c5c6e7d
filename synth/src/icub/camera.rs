//! A synthetic camera for `synth icub --camera`: the robot's left eye at
//! 30 Hz, written as the yarpdatadumper writes an image port (`cam/left`:
//! `info.log` with `Type: Image;`, `data.log` lines `seq stamp NNNNNNNN.ppm
//! [rgb]`, one binary PPM per frame). Each frame is a simple table scene
//! seen from the head: a wall, the table top, and the object drawn at its
//! location, its shape and colour given by the noun, moving in the image as
//! the head and eyes turn towards it.

use std::fmt::Write as _;
use std::path::Path;

use super::Demo;
use super::motion;
use crate::samples::mix;
use mtdata_dataset::error::{Error, Result};

/// Frame size, pixels.
pub const WIDTH: usize = 320;
/// Frame size, pixels.
pub const HEIGHT: usize = 240;
/// Frame period, microseconds (30 Hz).
pub const PERIOD_US: u64 = 33_333;
/// The port's folder in a session and its name.
pub const FOLDER: &str = "cam/left";
/// The port name in info.log.
pub const PORT: &str = "/icub/cam/left";
/// The camera's `sensor_msgs/Image` topic in ROS recordings.
pub const TOPIC: &str = "/icub/cam/left/image_raw";

/// Horizontal field of view, degrees.
const FOV_DEG: f64 = 60.0;
const WALL: [u8; 3] = [205, 205, 214];
const TABLE: [u8; 3] = [150, 108, 66];

/// The object's colour and shape (0 disc, 1 square, 2 triangle), by noun.
fn look_of(noun: &str) -> ([u8; 3], usize) {
    const COLOURS: [[u8; 3]; 8] = [
        [214, 39, 40],
        [31, 119, 180],
        [44, 160, 44],
        [255, 127, 14],
        [148, 103, 189],
        [227, 119, 194],
        [23, 190, 207],
        [188, 189, 34],
    ];
    let h = noun.bytes().fold(0u64, |h, b| mix(h ^ u64::from(b)));
    (COLOURS[(h % 8) as usize], ((h / 8) % 3) as usize)
}

/// Where the object is in the image at fraction `s` of the demonstration:
/// (column, row) of its centre and its radius, pixels.
pub fn object_at(demo: &Demo, s: f64) -> (f64, f64, f64) {
    let pose = motion::pose(demo, s);
    // Gaze: neck plus eyes (yaw: neck_yaw + eyes_version; pitch: neck_pitch + eyes_tilt).
    let yaw = pose.head[2] + pose.head[4];
    let pitch = pose.head[0] + pose.head[3];
    let px_per_deg = WIDTH as f64 / FOV_DEG;
    // Near objects lie lower in view than far ones.
    let elevation = -(28.0 + 10.0 * (1.0 - demo.distance));
    let x = WIDTH as f64 / 2.0 + (demo.azimuth_deg - yaw) * px_per_deg;
    let y = HEIGHT as f64 / 2.0 - (elevation - pitch) * px_per_deg;
    let radius = (demo.object.width_cm * 1.5).clamp(6.0, 40.0);
    (x, y, radius)
}

/// One frame of `demo` at fraction `s`, RGB row-major.
pub fn render(demo: &Demo, s: f64) -> Vec<u8> {
    let (x0, y0, r) = object_at(demo, s);
    let pose = motion::pose(demo, s);
    let pitch = pose.head[0] + pose.head[3];
    let px_per_deg = WIDTH as f64 / FOV_DEG;
    // The table's far edge sits 20 degrees below the horizon.
    let edge = HEIGHT as f64 / 2.0 - (-20.0 - pitch) * px_per_deg;
    let (colour, shape) = look_of(&demo.noun);
    let mut out = Vec::with_capacity(WIDTH * HEIGHT * 3);
    for row in 0..HEIGHT {
        for col in 0..WIDTH {
            let (dx, dy) = (col as f64 - x0, row as f64 - y0);
            let inside = match shape {
                0 => dx * dx + dy * dy <= r * r,
                1 => dx.abs() <= r && dy.abs() <= r,
                _ => dy <= r && dy >= -r && dx.abs() <= (dy + r) / 2.0,
            };
            let px = if inside {
                colour
            } else if (row as f64) >= edge {
                TABLE
            } else {
                WALL
            };
            out.extend_from_slice(&px);
        }
    }
    out
}

/// One frame the camera grabs: its envelope counter, its stamp, and the
/// fraction of the demonstration it shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Grab {
    /// The sender's counter (it skips the dropped frames).
    pub seq: u64,
    /// Stamp, microseconds since the epoch.
    pub stamp_us: u64,
    /// Fraction of the demonstration, for [`render`].
    pub s: f64,
}

/// The frames of `demo`'s camera, the recording starting at `start_us`.
/// About one frame in 100 is dropped (the seq jumps), and stamps jitter by
/// up to 2 ms, as a real grabber's do. Every format writes these frames.
pub fn grabs(demo: &Demo, start_us: u64) -> Vec<Grab> {
    let seed = mix(demo.seed ^ 0xCA3E);
    let mut out = Vec::new();
    let (mut seq, mut t) = (0u64, 3_000u64);
    while t < demo.duration_us {
        seq += 1;
        let i = t / PERIOD_US;
        if !mix(seed ^ i).is_multiple_of(100) {
            let jitter = mix(seed.wrapping_add(i)) % 2_000;
            out.push(Grab {
                seq,
                stamp_us: start_us + t + jitter,
                s: t as f64 / demo.duration_us as f64,
            });
        }
        t += PERIOD_US;
    }
    out
}

/// Writes the camera port of `demo` under `root` (a session folder), the
/// recording starting at `start_us`: one binary PPM per [`grabs`] frame.
pub fn write_camera(root: &Path, demo: &Demo, start_us: u64) -> Result<()> {
    let dir = root.join(FOLDER);
    std::fs::create_dir_all(&dir).map_err(|error| Error::Io {
        path: dir.clone(),
        error,
    })?;
    let write = |name: &str, bytes: &[u8]| {
        let path = dir.join(name);
        std::fs::write(&path, bytes).map_err(|error| Error::Io { path, error })
    };
    let stamp = |us: u64| format!("{}.{:06}", us / 1_000_000, us % 1_000_000);
    let mut data = String::new();
    for (frame, grab) in grabs(demo, start_us).iter().enumerate() {
        let name = format!("{frame:08}.ppm");
        let mut ppm = format!("P6\n{WIDTH} {HEIGHT}\n255\n").into_bytes();
        ppm.extend(render(demo, grab.s));
        write(&name, &ppm)?;
        let _ = writeln!(data, "{} {} {name} [rgb]", grab.seq, stamp(grab.stamp_us));
    }
    let info = format!(
        "Type: Image;\n[{}] {PORT} [connected]\n[{}] {PORT} [disconnected]\n",
        stamp(start_us),
        stamp(start_us + demo.duration_us + 50_000)
    );
    write("info.log", info.as_bytes())?;
    write("data.log", data.as_bytes())
}
