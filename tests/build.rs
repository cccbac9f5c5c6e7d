#![allow(clippy::unwrap_used)]
//! The test command stays fast: `.ci/run` runs the README's test command,
//! and the Python package (built by that command in the dev profile) gives
//! every third-party crate the features `cargo test --workspace` gives it,
//! so polars and its dependencies are compiled once for both. Only pyo3,
//! which the wheel builds as abi3, and the workspace's own crates may differ.
//! pyo3 differs (an extension module against an embedded interpreter), so
//! everything above it is compiled twice: only the crates that must embed
//! or host Python may depend on it.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::process::Command;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn ci_runs_the_readme_test_command() {
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let after = &readme[readme.find("Install what the tests need").unwrap()..];
    let start = after.find("```sh\n").unwrap() + 6;
    let command = after[start..].lines().next().unwrap();
    let ci = std::fs::read_to_string(repo().join(".ci/run")).unwrap();
    assert_eq!(ci.lines().last().unwrap(), command);
}

/// `cargo tree`'s packages and their features: name version -> feature sets.
fn features(args: &[&str]) -> BTreeMap<String, BTreeSet<String>> {
    let out = Command::new(env!("CARGO"))
        .args(["tree", "--offline", "--prefix", "none", "-f", "{p}|{f}"])
        .args(args)
        .current_dir(repo())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", crate::common::show(&out));
    let mut map: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for line in String::from_utf8(out.stdout).unwrap().lines() {
        let Some((package, features)) = line.split_once('|') else {
            continue;
        };
        let mut words = package.split_whitespace();
        let (Some(name), Some(version)) = (words.next(), words.next()) else {
            continue;
        };
        let features = features.trim_end_matches(" (*)").to_owned();
        map.entry(format!("{name} {version}"))
            .or_default()
            .insert(features);
    }
    map
}

#[test]
fn the_wheel_and_the_tests_share_one_build_of_polars() {
    let wheel = features(&[
        "-p",
        "mtdata-python",
        "--features",
        "pyo3/abi3-py311",
        "-e",
        "normal,build",
    ]);
    let tests = features(&["--workspace", "-e", "normal,build,dev"]);
    let differ: Vec<String> = wheel
        .iter()
        .filter(|(package, _)| {
            !package.starts_with("mtdata")
                && !package.starts_with("pyo3")
                && !package.starts_with("numpy ")
        })
        .filter(|(package, sets)| tests.get(*package).is_some_and(|t| &t != sets))
        .map(|(package, sets)| format!("{package}: wheel {sets:?}, tests {:?}", tests[package]))
        .collect();
    assert!(
        differ.is_empty(),
        "give these the test build's features in python/Cargo.toml (its feature-alignment \
         block), or the test command compiles them and everything above them twice:\n{}",
        differ.join("\n")
    );
}

#[test]
fn only_the_bridge_and_its_users_depend_on_pyo3() {
    // The packages of pyo3's inverted tree: everything that depends on it.
    let users: BTreeSet<String> = features(&["--workspace", "-e", "normal,build", "-i", "pyo3"])
        .into_keys()
        .filter_map(|package| package.split_whitespace().next().map(str::to_owned))
        .filter(|name| name.starts_with("mtdata"))
        .collect();
    let allowed = ["mtdata", "mtdata-bridge", "mtdata-python"];
    assert_eq!(
        users,
        allowed.iter().map(|s| s.to_string()).collect(),
        "only {allowed:?} may depend on pyo3: a crate below the bridge that does is \
         compiled twice by the test command (once for the wheel, once for the tests)"
    );
}
