#![allow(clippy::unwrap_used)]
//! The docs are true: the README's tour runs as written, every relative
//! link in the README and `docs/` resolves, and each crate's README opens
//! with the words its `//!` docs open with.

use std::fs;
use std::path::{Path, PathBuf};
use std::process::Command;

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The fenced block of `lang` that follows the README heading `heading`.
fn readme_block(heading: &str, lang: &str) -> String {
    block("README.md", heading, lang)
}

/// The fenced block of `lang` in the page `page` that follows `heading`.
fn block(page: &str, heading: &str, lang: &str) -> String {
    let readme = fs::read_to_string(repo().join(page)).unwrap();
    let after = &readme[readme.find(heading).unwrap()..];
    let start = after.find(&format!("```{lang}\n")).unwrap() + lang.len() + 4;
    let end = start + after[start..].find("```").unwrap();
    after[start..end].to_owned()
}

/// The README's short tour, shell and Python, run as written in an empty
/// folder (no `../shared` beside it): `mtdata` is this build, and the
/// Python block runs in the folder the shell block filled.
#[test]
fn the_readme_tour_runs_as_written() {
    let tmp = tempfile::tempdir().unwrap();
    let work = tmp.path().join("work");
    fs::create_dir(&work).unwrap();
    let bin = Path::new(env!("CARGO_BIN_EXE_mtdata")).parent().unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap());
    let run = |program: &str, flag: &str, text: &str| {
        let out = Command::new(program)
            .args([flag, text])
            .current_dir(&work)
            .env("PATH", &path)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{program} failed on\n{text}\n{}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8(out.stdout).unwrap()
    };
    let shell = readme_block("## A short tour", "sh");
    let printed = run("bash", "-ec", &shell);
    assert!(
        printed.contains("wrote demos.parquet: 36 sequences"),
        "{printed}"
    );
    assert!(printed.contains("command accuracy"), "{printed}");
    assert!(work.join("lerobot-demos/meta/info.json").is_file());
    assert!(work.join("plots").read_dir().unwrap().count() > 3);
    let python = readme_block("Every step is also a Python call", "python");
    let printed = run(&crate::common::python(), "-c", &python);
    assert!(printed.contains("(40, 40)"), "{printed}");
}

/// The first example of the Python guide runs as written in an empty
/// folder, as after `pip install`: no checkout, no `../shared` beside it
/// (issue 33: it read the shared fixtures).
#[test]
fn the_python_guide_example_runs_as_written() {
    let tmp = tempfile::tempdir().unwrap();
    let work = tmp.path().join("work");
    fs::create_dir(&work).unwrap();
    let code = block("docs/guide/python.md", "# Python and Ray", "python");
    let out = crate::common::python_command()
        .args(["-c", &code])
        .current_dir(&work)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{code}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let printed = String::from_utf8(out.stdout).unwrap();
    assert!(printed.contains("42 rows x 48 columns"), "{printed}");
    assert!(work.join("grasp.parquet").is_file());
}

/// The markdown files of the docs: the README, `docs/` and each crate's.
fn pages() -> Vec<PathBuf> {
    let mut pages = vec![repo().join("README.md")];
    for dir in ["docs", "docs/guide"] {
        for entry in fs::read_dir(repo().join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "md") {
                pages.push(path);
            }
        }
    }
    pages.extend(
        crates()
            .into_iter()
            .map(|c| repo().join(c).join("README.md")),
    );
    pages
}

fn crates() -> Vec<&'static str> {
    vec![
        "ingest", "bridge", "align", "vocab", "dataset", "output", "lerobot", "synth", "learner",
        "run", "plot", "python",
    ]
}

#[test]
fn every_relative_link_resolves() {
    let mut broken = Vec::new();
    for page in pages() {
        let text = fs::read_to_string(&page).unwrap();
        for (at, _) in text.match_indices("](") {
            let rest = &text[at + 2..];
            let Some(end) = rest.find(')') else { continue };
            let target = rest[..end].split('#').next().unwrap();
            if target.is_empty() || target.contains("://") || target.contains(' ') {
                continue;
            }
            if !page.parent().unwrap().join(target).exists() {
                broken.push(format!("{} -> {target}", page.display()));
            }
        }
    }
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

/// `a/{b,c}.rs` as `a/b.rs` and `a/c.rs`.
fn expand(path: &str) -> Vec<String> {
    let (Some(open), Some(close)) = (path.find('{'), path.find('}')) else {
        return vec![path.to_owned()];
    };
    let (head, tail) = (&path[..open], &path[close + 1..]);
    path[open + 1..close]
        .split(',')
        .flat_map(|alt| expand(&format!("{head}{alt}{tail}")))
        .collect()
}

#[test]
fn every_path_the_architecture_page_names_exists() {
    let text = fs::read_to_string(repo().join("docs/ARCHITECTURE.md")).unwrap();
    let mut named = 0;
    let mut missing = Vec::new();
    for (i, token) in text.split('`').enumerate() {
        // Odd pieces are inside backticks. Paths have a `/`; placeholders
        // (`<subcommand>`), globs and code are not paths.
        let is_path = i % 2 == 1
            && token.contains('/')
            && !token.contains(['<', '*', ' ', ':', '('])
            && !token.starts_with("..");
        if !is_path {
            continue;
        }
        for path in expand(token) {
            named += 1;
            if !repo().join(&path).exists() {
                missing.push(path);
            }
        }
    }
    assert!(
        named > 60,
        "only {named} paths found: is the page still a code map?"
    );
    assert!(
        missing.is_empty(),
        "docs/ARCHITECTURE.md names paths that do not exist: {missing:?}"
    );
}

/// The first paragraph of a crate's `//!` docs, intra-doc links as plain
/// code, in one line.
fn crate_summary(lib: &Path) -> String {
    let text = fs::read_to_string(lib).unwrap();
    let mut words = Vec::new();
    for line in text.lines() {
        let Some(doc) = line.strip_prefix("//!") else {
            break;
        };
        let doc = doc.trim();
        if doc.is_empty() {
            break;
        }
        words.push(doc.to_owned());
    }
    plain(&words.join(" "))
}

/// `[`x`](path)` and `[`x`]` as `` `x` ``.
fn plain(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(at) = rest.find("[`") {
        out.push_str(&rest[..at]);
        let after = &rest[at + 1..];
        let Some(close) = after.find("`]") else {
            out.push_str(&rest[at..]);
            return out;
        };
        out.push_str(&after[..close + 1]);
        rest = &after[close + 2..];
        if rest.starts_with('(') {
            rest = rest.find(')').map_or("", |e| &rest[e + 1..]);
        }
    }
    out.push_str(rest);
    out
}

#[test]
fn each_crate_readme_opens_with_its_crate_docs() {
    for krate in crates() {
        let readme = fs::read_to_string(repo().join(krate).join("README.md")).unwrap();
        let first: Vec<&str> = readme
            .split("\n\n")
            .nth(1)
            .unwrap_or("")
            .split_whitespace()
            .collect();
        let want = crate_summary(&repo().join(krate).join("src/lib.rs"));
        assert_eq!(
            first.join(" "),
            want.split_whitespace().collect::<Vec<_>>().join(" "),
            "{krate}/README.md: its first paragraph should say what {krate}/src/lib.rs's //! docs open with"
        );
    }
}
