#![allow(clippy::unwrap_used)]
//! Bad input to `mtdata ingest`: every kind of broken session must fail with
//! one `error: ...` line on stderr that names the offending file (and line,
//! and column where there is one), exit code 1, and leave no output file and
//! no temporary file behind. The lenient cases must succeed and say what they
//! skipped or reordered.
//!
//! Each test builds a valid iCub yarpdatadumper session in a temporary folder
//! (head, torso and both arms at 50 Hz for 2 s), breaks one thing, and runs
//! the real binary.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// First stamp of every port, unix microseconds.
const T0_US: i64 = 1_489_817_504_137_543;
/// 50 Hz.
const STEP_US: i64 = 20_000;
/// 2 s at 50 Hz.
const SAMPLES: usize = 100;
/// A command the shipped Table III vocab encodes.
const COMMAND: &str = "grasp the ball";

/// Port folder, port name, values per sample: what the icub43 layout needs.
const PORTS: [(&str, &str, usize); 4] = [
    ("head", "/icub/head/state:o", 6),
    ("torso", "/icub/torso/state:o", 3),
    ("left_arm", "/icub/left_arm/state:o", 16),
    ("right_arm", "/icub/right_arm/state:o", 16),
];

/// The shipped layout, to make a broken copy of.
const ICUB43: &str = include_str!("../data/layouts/icub43.toml");

/// `%.6f` of a unix time given in microseconds, exactly.
fn stamp(us: i64) -> String {
    format!("{}.{:06}", us / 1_000_000, us % 1_000_000)
}

/// The stamp of sample `k` (line `k + 1`).
fn stamp_of(k: usize) -> String {
    stamp(T0_US + k as i64 * STEP_US)
}

/// The values of sample `k` of a port of `width` values: phase-shifted sines.
fn values_of(k: usize, width: usize) -> Vec<String> {
    let t = k as f64 * STEP_US as f64 * 1e-6;
    (0..width)
        .map(|j| {
            let v = 30.0 * (std::f64::consts::TAU * 0.5 * t + 0.7 * j as f64).sin();
            format!("{v:.6}")
        })
        .collect()
}

/// Data line of sample `k`: `<seq> <stamp> <v1> ... <vn>`.
fn data_line(k: usize, width: usize) -> String {
    format!("{k} {} {}", stamp_of(k), values_of(k, width).join(" "))
}

/// A session folder in its own temporary folder, plus an output folder.
struct Session {
    _tmp: tempfile::TempDir,
    /// The session folder (the `INPUT`).
    root: PathBuf,
    /// The folder the output goes to, checked for stray temporary files.
    out_dir: PathBuf,
    /// The output Parquet file.
    out: PathBuf,
}

impl Session {
    /// A valid session: four ports at 50 Hz for 2 s.
    fn new() -> Session {
        let tmp = tempfile::tempdir().unwrap();
        let root = tmp.path().join("session");
        let out_dir = tmp.path().join("out");
        fs::create_dir_all(&out_dir).unwrap();
        for (folder, port, width) in PORTS {
            let dir = root.join(folder);
            fs::create_dir_all(&dir).unwrap();
            let info = format!(
                "Type: Bottle;\n[{}] {port} [connected]\n[{}] {port} [disconnected]\n",
                stamp(T0_US - 40_000),
                stamp(T0_US + SAMPLES as i64 * STEP_US + 100_000),
            );
            fs::write(dir.join("info.log"), info).unwrap();
            let lines: Vec<String> = (0..SAMPLES).map(|k| data_line(k, width)).collect();
            write_lines(&dir.join("data.log"), &lines);
        }
        let out = out_dir.join("out.parquet");
        Session {
            _tmp: tmp,
            root,
            out_dir,
            out,
        }
    }

    fn port_dir(&self, folder: &str) -> PathBuf {
        self.root.join(folder)
    }

    fn data_log(&self, folder: &str) -> PathBuf {
        self.port_dir(folder).join("data.log")
    }

    fn info_log(&self, folder: &str) -> PathBuf {
        self.port_dir(folder).join("info.log")
    }

    fn width(folder: &str) -> usize {
        PORTS.iter().find(|p| p.0 == folder).unwrap().2
    }

    fn lines(&self, folder: &str) -> Vec<String> {
        fs::read_to_string(self.data_log(folder))
            .unwrap()
            .lines()
            .map(str::to_string)
            .collect()
    }

    /// Replaces 1-based line `n` of a port's data.log.
    fn set_line(&self, folder: &str, n: usize, text: &str) {
        let mut lines = self.lines(folder);
        lines[n - 1] = text.to_string();
        write_lines(&self.data_log(folder), &lines);
    }

    /// `mtdata ingest SESSION -o OUT --command COMMAND EXTRA...`.
    fn ingest(&self, extra: &[&str]) -> Output {
        let mut args: Vec<&str> = vec!["--command", COMMAND];
        args.extend_from_slice(extra);
        self.ingest_without_command(&args)
    }

    /// `mtdata ingest SESSION -o OUT EXTRA...`.
    fn ingest_without_command(&self, extra: &[&str]) -> Output {
        run_ingest(&self.root, &self.out, extra)
    }

    /// Runs the valid session and checks it converts; returns stdout.
    fn assert_ingests(&self, extra: &[&str]) -> String {
        let output = self.ingest(extra);
        assert_success(&output, &self.out);
        assert_no_temp_files(&self.out_dir);
        String::from_utf8(output.stdout).unwrap()
    }

    /// Checks a failed run: exit code 1, one `error:` line containing every
    /// `wants`, no output, no temporary file. Returns the message.
    fn assert_fails(&self, output: &Output, wants: &[&str]) -> String {
        let message = assert_error(output, wants);
        assert!(
            !self.out.exists(),
            "a failed run left an output file {}; stderr: {message}",
            self.out.display()
        );
        assert_no_temp_files(&self.out_dir);
        message
    }
}

fn write_lines(path: &Path, lines: &[String]) {
    let mut text = lines.join("\n");
    text.push('\n');
    fs::write(path, text).unwrap();
}

pub(crate) fn run_ingest(input: &Path, out: &Path, extra: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .arg("ingest")
        .arg(input)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

pub(crate) fn assert_success(output: &Output, out: &Path) {
    assert!(
        output.status.success(),
        "expected success, got {:?}\nstdout: {}\nstderr: {}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(out.is_file(), "no output file {}", out.display());
}

/// Exit code 1 and exactly one stderr line `error: ...` holding every `wants`.
pub(crate) fn assert_error(output: &Output, wants: &[&str]) -> String {
    let stderr = String::from_utf8_lossy(&output.stderr);
    let message = stderr.trim();
    assert!(
        !output.status.success(),
        "expected a failure, the run succeeded\nstdout: {}\nstderr: {message}",
        String::from_utf8_lossy(&output.stdout)
    );
    assert_eq!(
        output.status.code(),
        Some(1),
        "exit code, stderr: {message}"
    );
    assert!(
        !message.contains('\n'),
        "stderr is not one line:\n{message}"
    );
    assert!(
        message.starts_with("error:"),
        "stderr does not start with `error:`: {message}"
    );
    crate::common::assert_short(message);
    for want in wants {
        assert!(message.contains(want), "stderr lacks `{want}`:\n{message}");
    }
    if let Some(clause) = repeated_clause(message) {
        panic!("stderr says `{clause}` twice:\n{message}");
    }
    message.to_string()
}

/// A `: `-separated clause that appears twice in a message, as when an error
/// prints its cause and the error chain prints it again.
fn repeated_clause(message: &str) -> Option<&str> {
    let clauses: Vec<&str> = message.split(": ").collect();
    clauses
        .iter()
        .enumerate()
        .find(|(i, c)| c.len() >= 8 && clauses[..*i].contains(c))
        .map(|(_, c)| *c)
}

pub(crate) fn assert_no_temp_files(dir: &Path) {
    let stray: Vec<String> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".mtdata-"))
        .collect();
    assert!(
        stray.is_empty(),
        "stray temporary files in {}: {stray:?}",
        dir.display()
    );
}

fn display(path: &Path) -> String {
    path.display().to_string()
}

/// 1-based byte column of `needle` in `line`.
fn column_of(line: &str, needle: &str) -> usize {
    line.find(needle).unwrap() + 1
}

#[test]
fn valid_session_ingests() {
    let s = Session::new();
    // -v lists every stream; the default only those with something to report.
    let stdout = s.assert_ingests(&["-v"]);
    for (_, port, width) in PORTS {
        assert!(
            stdout.contains(&format!("{port}: {SAMPLES} samples, {width} values")),
            "{stdout}"
        );
    }
    assert!(stdout.contains("wrote "), "{stdout}");
}

#[test]
fn empty_data_log() {
    let s = Session::new();
    fs::write(s.data_log("torso"), "").unwrap();
    let output = s.ingest(&[]);
    let message = s.assert_fails(&output, &[&display(&s.data_log("torso"))]);
    assert!(message.contains("no samples"), "{message}");
}

#[test]
fn garbage_line_names_line_and_column() {
    let s = Session::new();
    let line = format!("49 {} 1.0 abc 3.0", stamp_of(49));
    s.set_line("torso", 50, &line);
    let output = s.ingest(&[]);
    let at = format!("line 50, column {}", column_of(&line, "abc"));
    s.assert_fails(&output, &[&display(&s.data_log("torso")), &at, "abc"]);
}

#[test]
fn garbage_line_of_the_brief_names_line_and_column() {
    // The literal line `12 1489817504.5 1.0 abc 3.0` at line 13: its stamp is
    // still after line 12's, so the bad value is what must be reported.
    let s = Session::new();
    let line = "12 1489817504.5 1.0 abc 3.0";
    s.set_line("torso", 13, line);
    let output = s.ingest(&[]);
    let at = format!("line 13, column {}", column_of(line, "abc"));
    s.assert_fails(&output, &[&display(&s.data_log("torso")), &at, "abc"]);
}

#[test]
fn garbage_line_lenient_is_skipped_and_reported() {
    let s = Session::new();
    s.set_line("torso", 50, &format!("49 {} 1.0 abc 3.0", stamp_of(49)));
    let stdout = s.assert_ingests(&["--lenient"]);
    assert!(stdout.contains("1 line skipped"), "{stdout}");
    assert!(
        stdout.contains(&format!(
            "/icub/torso/state:o: {} samples, 3 values; 1 line skipped",
            SAMPLES - 1
        )),
        "{stdout}"
    );
}

/// Swaps the stamps of lines 30 and 31 of the left arm: line 31 goes back in time.
fn swap_stamps(s: &Session) -> String {
    let width = Session::width("left_arm");
    let line30 = format!("29 {} {}", stamp_of(30), values_of(29, width).join(" "));
    let line31 = format!("30 {} {}", stamp_of(29), values_of(30, width).join(" "));
    s.set_line("left_arm", 30, &line30);
    s.set_line("left_arm", 31, &line31);
    line31
}

#[test]
fn out_of_order_stamps_name_the_line() {
    let s = Session::new();
    let line31 = swap_stamps(&s);
    let output = s.ingest(&[]);
    let at = format!("line 31, column {}", column_of(&line31, &stamp_of(29)));
    s.assert_fails(
        &output,
        &[&display(&s.data_log("left_arm")), &at, "--lenient"],
    );
}

#[test]
fn out_of_order_stamps_lenient_are_reordered_and_reported() {
    let s = Session::new();
    swap_stamps(&s);
    let stdout = s.assert_ingests(&["--lenient"]);
    assert!(
        stdout.contains("/icub/left_arm/state:o: 100 samples, 16 values; 2 reordered"),
        "{stdout}"
    );
}

/// Failure 2 of issue 14: a real iCub dump whose `rightArm` port has 4 pairs
/// of consecutive lines with the same stamp was refused without `--lenient`.
#[test]
fn equal_stamps_keep_the_last_sample_and_are_counted_without_a_flag() {
    let s = Session::new();
    let width = Session::width("right_arm");
    for k in [10, 30, 50, 70] {
        // Sample k + 1 repeats the stamp of sample k, with its own values.
        let line = format!(
            "{} {} {}",
            k + 1,
            stamp_of(k),
            values_of(k + 1, width).join(" ")
        );
        s.set_line("right_arm", k + 2, &line);
    }
    let stdout = s.assert_ingests(&[]);
    assert!(
        stdout.contains(
            "/icub/right_arm/state:o: 96 samples, 16 values; 4 samples dropped for repeated stamps"
        ),
        "{stdout}"
    );
    // The count is in the summary JSON, which is what mtdata.sources holds.
    let json = s.assert_ingests(&["--json", "--force"]);
    let v: serde_json::Value = serde_json::from_str(&json).unwrap();
    let streams = v["inputs"][0]["streams"].as_array().unwrap();
    let right = streams
        .iter()
        .find(|st| st["group"] == "right_arm")
        .unwrap();
    assert_eq!(right["duplicates_dropped"], 4, "{right}");
}

#[test]
fn cut_off_last_line_is_skipped_and_reported() {
    let s = Session::new();
    let mut text = fs::read_to_string(s.data_log("right_arm")).unwrap();
    text.push_str(&format!("100 {} 12.5 -3.", stamp_of(100)));
    fs::write(s.data_log("right_arm"), text).unwrap();
    let stdout = s.assert_ingests(&[]);
    assert!(
        stdout.contains(&format!("cut-off last line {} skipped", SAMPLES + 1)),
        "{stdout}"
    );
}

#[test]
fn missing_port_lists_the_ports_found() {
    let s = Session::new();
    fs::remove_dir_all(s.port_dir("torso")).unwrap();
    let output = s.ingest(&[]);
    s.assert_fails(
        &output,
        &[
            &display(&s.root),
            "torso",
            "/icub*/torso/state*",
            "/icub/head/state:o",
            "/icub/left_arm/state:o",
            "/icub/right_arm/state:o",
        ],
    );
}

#[test]
fn too_few_values_names_the_data_log() {
    let s = Session::new();
    let lines: Vec<String> = (0..SAMPLES).map(|k| data_line(k, 5)).collect();
    write_lines(&s.data_log("head"), &lines);
    let output = s.ingest(&[]);
    s.assert_fails(
        &output,
        &[&display(&s.data_log("head")), "6 channels", "5 values"],
    );
}

#[test]
fn width_change_mid_file_names_the_line() {
    let s = Session::new();
    s.set_line("torso", 40, &format!("39 {} 1.0 2.0", stamp_of(39)));
    let output = s.ingest(&[]);
    s.assert_fails(
        &output,
        &[&display(&s.data_log("torso")), "line 40", "2 values"],
    );
}

/// The head folder made unreadable. As a normal user that is `chmod 000`;
/// root reads through any mode (CI runs as root), so there the data.log is
/// replaced by a dangling symlink instead. Either way the error must name the
/// path that cannot be read.
#[test]
fn unreadable_port_folder_names_the_path() {
    use std::os::unix::fs::PermissionsExt;
    let s = Session::new();
    let dir = s.port_dir("head");
    fs::set_permissions(&dir, fs::Permissions::from_mode(0o000)).unwrap();
    let blocked = fs::read_dir(&dir).is_err() && fs::read(s.data_log("head")).is_err();
    if blocked {
        let output = s.ingest(&[]);
        fs::set_permissions(&dir, fs::Permissions::from_mode(0o755)).unwrap();
        s.assert_fails(&output, &[&display(&dir)]);
    } else {
        // Running as root: chmod does not block reads.
        fs::set_permissions(&dir, fs::Permissions::from_mode(0o755)).unwrap();
        fs::remove_file(s.data_log("head")).unwrap();
        std::os::unix::fs::symlink(dir.join("lost-data.log"), s.data_log("head")).unwrap();
        assert!(fs::read(s.data_log("head")).is_err());
        let output = s.ingest(&[]);
        s.assert_fails(&output, &[&display(&s.data_log("head"))]);
    }
}

#[test]
fn data_log_that_is_a_folder_names_the_path() {
    let s = Session::new();
    fs::remove_file(s.data_log("head")).unwrap();
    fs::create_dir(s.data_log("head")).unwrap();
    let output = s.ingest(&[]);
    s.assert_fails(&output, &[&display(&s.data_log("head"))]);
}

#[test]
fn info_log_unknown_type_names_the_line() {
    let s = Session::new();
    let info = fs::read_to_string(s.info_log("head")).unwrap();
    fs::write(
        s.info_log("head"),
        info.replacen("Type: Bottle;", "Type: Sound;", 1),
    )
    .unwrap();
    let output = s.ingest(&[]);
    s.assert_fails(
        &output,
        &[&display(&s.info_log("head")), "Sound", "line 1, column 1"],
    );
}

#[test]
fn info_log_garbage_line_names_the_line() {
    let s = Session::new();
    let mut info = fs::read_to_string(s.info_log("torso")).unwrap();
    info.push_str("hello there\n");
    fs::write(s.info_log("torso"), info).unwrap();
    let output = s.ingest(&[]);
    s.assert_fails(
        &output,
        &[&display(&s.info_log("torso")), "hello there", "line 4"],
    );
}

#[test]
fn input_that_does_not_exist() {
    let s = Session::new();
    let missing = s.root.join("no-such-session");
    let output = run_ingest(&missing, &s.out, &["--command", COMMAND]);
    s.assert_fails(&output, &[&display(&missing), "No such file"]);
}

/// Without `--command`, a missing input must still be reported as missing,
/// not as an input without a command.
#[test]
fn input_that_does_not_exist_without_command() {
    let s = Session::new();
    let missing = s.root.join("no-such-session");
    let output = run_ingest(&missing, &s.out, &[]);
    let message = s.assert_fails(&output, &[&display(&missing)]);
    let lower = message.to_lowercase();
    assert!(
        lower.contains("no such file") || lower.contains("does not exist"),
        "the message does not say the input is missing: {message}"
    );
}

#[test]
fn command_the_vocab_cannot_encode() {
    let s = Session::new();
    let output = s.ingest_without_command(&["--command", "dance the ball"]);
    s.assert_fails(
        &output,
        &[&display(&s.root), "dance", "found", "\"ball\"", "closest"],
    );
}

#[test]
fn no_command_says_how_to_give_one() {
    let s = Session::new();
    let output = s.ingest_without_command(&[]);
    s.assert_fails(
        &output,
        &[&display(&s.root), "--command", "--manifest", "command.txt"],
    );
}

#[test]
fn non_finite_value_names_line_and_column() {
    let s = Session::new();
    let mut values = values_of(19, 6);
    values[2] = "nan".to_string();
    let line = format!("19 {} {}", stamp_of(19), values.join(" "));
    s.set_line("head", 20, &line);
    let output = s.ingest(&[]);
    let at = format!("line 20, column {}", column_of(&line, "nan"));
    s.assert_fails(
        &output,
        &[&display(&s.data_log("head")), &at, "non-finite", "nan"],
    );
}

#[test]
fn layout_with_a_typo_names_the_line() {
    let s = Session::new();
    // The torso group's yarp_port, misspelt.
    let target = "yarp_port = \"/icub*/torso/state*\"";
    let line = ICUB43.lines().position(|l| l.contains(target)).unwrap() + 1;
    let text = ICUB43.replacen(target, "yarp_prot = \"/icub*/torso/state*\"", 1);
    let layout = s.out_dir.parent().unwrap().join("bad.toml");
    fs::write(&layout, text).unwrap();
    let output = s.ingest(&["--layout", layout.to_str().unwrap()]);
    s.assert_fails(
        &output,
        &[&display(&layout), &format!("line {line}"), "yarp_prot"],
    );
}

/// Drops head samples 31..=69: a 0.8 s hole, above icub43's max_gap_s (0.5 s).
fn cut_a_gap(s: &Session) {
    let lines: Vec<String> = s
        .lines("head")
        .into_iter()
        .enumerate()
        .filter(|(k, _)| !(31..70).contains(k))
        .map(|(_, l)| l)
        .collect();
    write_lines(&s.data_log("head"), &lines);
}

#[test]
fn gap_with_on_gap_error_suggests_split() {
    let s = Session::new();
    cut_a_gap(&s);
    let output = s.ingest(&["--on-gap", "error"]);
    s.assert_fails(
        &output,
        &[&display(&s.root), "/icub/head/state:o", "--on-gap split"],
    );
    // The same session splits by default.
    let stdout = s.assert_ingests(&[]);
    assert!(stdout.contains("gap in /icub/head/state:o"), "{stdout}");
    // Where, in seconds into the recording, not only as a unix stamp.
    assert!(stdout.contains("s into the recording (unix "), "{stdout}");
}

#[test]
fn failed_run_leaves_previous_output_untouched() {
    let s = Session::new();
    s.assert_ingests(&[]);
    let before = fs::read(&s.out).unwrap();
    let line = format!("49 {} 1.0 abc 3.0", stamp_of(49));
    s.set_line("torso", 50, &line);
    // With --force, since the output exists: a failed run must still keep it.
    let output = s.ingest(&["--force"]);
    assert_error(&output, &[&display(&s.data_log("torso")), "line 50", "abc"]);
    assert_eq!(
        fs::read(&s.out).unwrap(),
        before,
        "a failed run changed the existing output"
    );
    assert_no_temp_files(&s.out_dir);
}
