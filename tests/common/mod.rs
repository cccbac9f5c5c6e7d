//! Helpers shared by the end-to-end tests that run the real `mtdata` binary.
#![allow(dead_code, clippy::unwrap_used)]

use std::path::Path;
use std::process::{Command, Output};

/// Runs `mtdata ARGS` in `dir`.
pub fn mtdata(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

/// Stdout as text.
pub fn stdout(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Stderr as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Asserts success and returns stdout.
pub fn ok(out: Output) -> String {
    assert!(out.status.success(), "{}", show(&out));
    stdout(&out)
}

/// Asserts success and returns (stdout, stderr).
pub fn ok_both(out: Output) -> (String, String) {
    let err = stderr(&out);
    (ok(out), err)
}

/// The longest error message the CLI may print, in characters: a message
/// that lists everything it found hides what to do (issue 33 met one of
/// 6,000). Every bad-input test checks its message against it.
pub const MAX_ERROR_CHARS: usize = 1000;

/// Asserts that an error message is at most [`MAX_ERROR_CHARS`] long.
pub fn assert_short(message: &str) {
    let n = message.trim_end().chars().count();
    assert!(
        n <= MAX_ERROR_CHARS,
        "an error of {n} characters (at most {MAX_ERROR_CHARS}): {message}"
    );
}

/// Asserts exit 1 with exactly one short `error:` line on stderr, and returns it.
pub fn fails(out: Output) -> String {
    assert_eq!(out.status.code(), Some(1), "stdout: {}", stdout(&out));
    let err = stderr(&out);
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.starts_with("error: "), "{err}");
    assert_short(&err);
    err
}

/// Runs `mtdata ARGS` in the current folder, with arguments that may be paths.
pub fn mtdata_os(args: &[&std::ffi::OsStr]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_mtdata"))
        .args(args)
        .output()
        .unwrap()
}

/// `mtdata export lerobot DATASET -o OUT EXTRA...`.
pub fn export_lerobot(dataset: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args: Vec<&std::ffi::OsStr> = vec![
        "export".as_ref(),
        "lerobot".as_ref(),
        dataset.as_os_str(),
        "-o".as_ref(),
        out.as_os_str(),
    ];
    args.extend(extra.iter().map(|a| -> &std::ffi::OsStr { a.as_ref() }));
    mtdata_os(&args)
}

/// Exit status, stdout and stderr, for assertion messages.
pub fn show(output: &Output) -> String {
    format!(
        "status: {}\n--- stdout\n{}\n--- stderr\n{}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    )
}

/// The Python interpreter named by the variable `var`, else `python3`.
pub fn python_from(var: &str) -> String {
    std::env::var(var).unwrap_or_else(|_| "python3".to_owned())
}

/// The Python the tests run their independent checkers and writers with:
/// `$PYTHON`, else `python3` (the one the README's test command installs
/// `tests/requirements.txt` into), as the path of the interpreter itself.
/// It is asked once: where `python3` is a pyenv shim, every run through it
/// would start bash and pyenv's helpers first.
pub fn python() -> String {
    static RESOLVED: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    RESOLVED
        .get_or_init(|| {
            let named = python_from("PYTHON");
            Command::new(&named)
                .args(["-c", "import sys; print(sys.executable)"])
                .output()
                .ok()
                .filter(|o| o.status.success())
                .and_then(|o| String::from_utf8(o.stdout).ok())
                .map(|s| s.trim().to_owned())
                .filter(|s| !s.is_empty())
                .unwrap_or(named)
        })
        .clone()
}

/// A command that runs [`python`]; add the script and its arguments. numpy's
/// OpenBLAS would start a spinning thread per core in every checker, none of
/// which multiplies matrices, so one thread is set, as the bridge sets it in
/// mtdata.
pub fn python_command() -> Command {
    let mut command = Command::new(python());
    command.env("OPENBLAS_NUM_THREADS", "1");
    command
}

/// Moves a file, as a user would with `mv` (copy, then remove the original).
pub fn move_file(from: &Path, to: &Path) {
    std::fs::copy(from, to).unwrap();
    std::fs::remove_file(from).unwrap();
}

/// `mtdata synth icub -o demos --verbs VERBS --nouns NOUNS --locations N
/// --repeats N` in `dir`; returns the session folders written, sorted, as
/// paths relative to `dir` (`demos/lift-ball-az+0.0-r0`, ...).
pub fn synth_demos(
    dir: &Path,
    verbs: &str,
    nouns: &str,
    locations: u32,
    repeats: u32,
) -> Vec<String> {
    let (locations, repeats) = (locations.to_string(), repeats.to_string());
    ok(mtdata(
        &[
            "synth",
            "icub",
            "-q",
            "-o",
            "demos",
            "--verbs",
            verbs,
            "--nouns",
            nouns,
            "--locations",
            &locations,
            "--repeats",
            &repeats,
        ],
        dir,
    ));
    let mut sessions: Vec<String> = std::fs::read_dir(dir.join("demos"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .map(|p| format!("demos/{}", p.file_name().unwrap().to_string_lossy()))
        .collect();
    sessions.sort();
    sessions
}

/// `mtdata ingest -q -o OUT SESSIONS...` in `dir`, which must succeed.
pub fn ingest_sessions(dir: &Path, sessions: &[String], out: &str) {
    let mut args = vec!["ingest", "-q", "-o", out];
    args.extend(sessions.iter().map(String::as_str));
    ok(mtdata(&args, dir));
}
