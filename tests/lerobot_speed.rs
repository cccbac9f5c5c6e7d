//! Export speed in MB of raw yarp log per second, ingest + export, against
//! the < 5 min/GB target of issue 9. Ignored by default (it writes a large
//! generated session); run it with
//!
//!     MTDATA_SPEED_MB=256 cargo test --release --test tests lerobot_speed:: -- --ignored --nocapture
//!
//! The session is four iCub `state:o` ports (head, torso, arms), each a
//! `mtdata_synth::samples::synth_arm_log` of MTDATA_SPEED_MB / 4 (16 joints at
//! 100 Hz, formatted as yarpdatadumper writes them).
#![allow(clippy::unwrap_used)]

use std::process::Command;
use std::time::Instant;

#[test]
#[ignore]
fn ingest_and_export_speed() {
    let mb: usize = std::env::var("MTDATA_SPEED_MB")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(256);
    let tmp = tempfile::tempdir().unwrap();
    let session = tmp.path().join("big");
    let log = mtdata_synth::samples::synth_arm_log(mb * 1_000_000 / 4);
    let mut raw_bytes = 0;
    for part in ["head", "torso", "left_arm", "right_arm"] {
        let port = session.join(part).join(part);
        std::fs::create_dir_all(&port).unwrap();
        let info = format!("Type: Bottle;\n[1489817504.000000] /icub/{part}/state:o [connected]\n");
        std::fs::write(port.join("info.log"), info).unwrap();
        std::fs::write(port.join("data.log"), &log).unwrap();
        raw_bytes += log.len();
    }
    let raw_mb = raw_bytes as f64 / 1e6;
    let dataset = tmp.path().join("big.parquet");
    let lr = tmp.path().join("lr");
    let run = |args: &[&std::ffi::OsStr]| {
        let start = Instant::now();
        let out = Command::new(env!("CARGO_BIN_EXE_mtdata"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        start.elapsed().as_secs_f64()
    };
    let ingest_s = run(&[
        "ingest".as_ref(),
        session.as_os_str(),
        "--command".as_ref(),
        "grasp the ball".as_ref(),
        "-o".as_ref(),
        dataset.as_os_str(),
    ]);
    let export_s = run(&[
        "export".as_ref(),
        "lerobot".as_ref(),
        dataset.as_os_str(),
        "-o".as_ref(),
        lr.as_os_str(),
    ]);
    let total_s = ingest_s + export_s;
    let mb_per_s = raw_mb / total_s;
    println!(
        "{} build: {raw_mb:.0} MB raw yarp log: ingest {ingest_s:.2} s + export {export_s:.2} s = {total_s:.2} s: {mb_per_s:.1} MB/s, {:.2} min/GB (target < 5 min/GB)",
        if cfg!(debug_assertions) {
            "debug"
        } else {
            "release"
        },
        1000.0 / mb_per_s / 60.0
    );
}
