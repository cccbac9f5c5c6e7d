//! Replays the committed fuzz corpus (`fuzz/corpus/<target>/`) through the
//! fuzz targets' own entry functions (`fuzz/entry.rs`) on the stable
//! toolchain, so a regression on any input the fuzzers found fails
//! `cargo test` without nightly or libFuzzer. A panic fails the test; so
//! does a target without corpus files.

#[allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
#[path = "../fuzz/entry.rs"]
mod entry;

use std::path::Path;

/// Replays every file of `fuzz/corpus/<target>/`; returns how many.
fn replay(target: &str, run: entry::Entry) -> usize {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("fuzz/corpus")
        .join(target);
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.expect("corpus entry").path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    for path in &files {
        let bytes = std::fs::read(path).expect("read corpus file");
        // Name the input before running it, so a panic's output says which.
        let result = std::panic::catch_unwind(|| run(&bytes));
        assert!(result.is_ok(), "{target}: {} panicked", path.display());
    }
    files.len()
}

#[test]
fn every_target_replays_its_corpus() {
    let mut failures = Vec::new();
    for &(target, run) in entry::TARGETS {
        let n = replay(target, run);
        println!("{target}: replayed {n} corpus files");
        if n == 0 {
            failures.push(format!("{target}: fuzz/corpus/{target}/ has no files"));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn every_fuzz_target_has_an_entry() {
    // The fuzz crate's [[bin]] list and TARGETS must name the same targets.
    let manifest =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/Cargo.toml"))
            .expect("fuzz/Cargo.toml");
    let bins: Vec<&str> = manifest
        .lines()
        .filter_map(|l| l.strip_prefix("name = \""))
        .filter_map(|l| l.strip_suffix('"'))
        .filter(|n| *n != "mtdata-fuzz")
        .collect();
    let targets: Vec<&str> = entry::TARGETS.iter().map(|(n, _)| *n).collect();
    assert_eq!(bins, targets);
}

#[test]
fn the_lerobot_target_imports_a_real_export() {
    // Without its export the lerobot_import target would test nothing.
    let (_root, dir) = entry::small_export().expect("export for the lerobot_import target");
    let summary = mtdata_lerobot::import(&dir, None).expect("import of the target's export");
    assert_eq!(summary.dataset.sequences.len(), 2);
}
