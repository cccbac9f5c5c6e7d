#![allow(clippy::unwrap_used)]
//! The sources of `dataset/src` (yarp sessions, ROS recordings, array
//! datasets) share one assembly and never each other: no source module
//! names another, and the assembly names none of them. Read off the code
//! itself, so a new `use` that brings the old import circle back fails here.

use std::path::{Path, PathBuf};

/// The source modules of `dataset/src`, as `crate::` paths name them.
const SOURCES: &[&str] = &["yarp_session", "ros_bag", "arrays"];

/// The `.rs` files of module `name`: `name.rs`, or every file of `name/`.
fn module_files(src: &Path, name: &str) -> Vec<PathBuf> {
    let file = src.join(format!("{name}.rs"));
    if file.is_file() {
        return vec![file];
    }
    let mut files: Vec<PathBuf> = std::fs::read_dir(src.join(name))
        .map(|entries| {
            entries
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "rs"))
                .collect()
        })
        .unwrap_or_default();
    files.sort();
    files
}

/// Lines of `path` (comments left out) that name a module of `names` by a
/// `crate::` or `super::` path, alone or in a `crate::{...}` group.
fn naming(path: &Path, names: &[&str]) -> Vec<(usize, String)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut found = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let code = line.trim_start();
        if code.starts_with("//") {
            continue;
        }
        let hit = names.iter().any(|name| {
            code.contains(&format!("crate::{name}"))
                || code.contains(&format!("super::{name}"))
                || (code.contains("crate::{") && code.contains(name))
        });
        if hit {
            found.push((i + 1, line.trim().to_string()));
        }
    }
    found
}

fn dataset_src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("dataset/src")
}

fn offences(files: &[PathBuf], names: &[&str]) -> Vec<String> {
    files
        .iter()
        .flat_map(|file| {
            naming(file, names)
                .into_iter()
                .map(move |(line, text)| format!("{}:{line}: {text}", file.display()))
        })
        .collect()
}

#[test]
fn no_source_module_imports_another() {
    let src = dataset_src();
    let mut found = Vec::new();
    let mut files_seen = 0;
    for source in SOURCES {
        let others: Vec<&str> = SOURCES.iter().copied().filter(|s| s != source).collect();
        let files = module_files(&src, source);
        files_seen += files.len();
        found.extend(offences(&files, &others));
    }
    assert!(
        files_seen >= 7,
        "found {files_seen} source files under {}",
        src.display()
    );
    assert!(
        found.is_empty(),
        "a source imports another:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_assembly_names_no_source() {
    let src = dataset_src();
    let files = module_files(&src, "assembly");
    assert!(
        files.len() >= 2,
        "no assembly module under {}",
        src.display()
    );
    let found = offences(&files, SOURCES);
    assert!(
        found.is_empty(),
        "the assembly imports a source:\n{}",
        found.join("\n")
    );
    assert!(
        !src.join("camera.rs").exists(),
        "camera frames are a group kind of the assembly (assembly/images.rs), not a module of their own"
    );
}

#[test]
fn the_check_finds_an_import() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("probe.rs");
    let text = "//! crate::ros_bag in a doc is fine\nuse crate::ros_bag::RosOptions;\nuse crate::{dataset, yarp_session};\nuse crate::frames;\n";
    std::fs::write(&file, text).unwrap();
    let lines: Vec<usize> = naming(&file, &["ros_bag", "yarp_session"])
        .iter()
        .map(|(l, _)| *l)
        .collect();
    assert_eq!(lines, [2, 3]);
}
