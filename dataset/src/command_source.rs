//! Where each input's spoken command comes from: `--command`, a manifest
//! CSV (`input,command`), or a `command.txt` / `words.txt` in the session.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Files inside a session folder that hold its command, in the order tried.
pub const COMMAND_FILES: [&str; 2] = ["command.txt", "words.txt"];

/// A manifest: one command per input.
#[derive(Debug, Clone, PartialEq)]
pub struct Manifest {
    path: PathBuf,
    rows: Vec<ManifestRow>,
}

#[derive(Debug, Clone, PartialEq)]
struct ManifestRow {
    input: PathBuf,
    command: String,
}

impl Manifest {
    /// Reads a CSV with a header `input,command`; inputs are relative to
    /// the manifest's folder unless absolute.
    pub fn load(path: &Path) -> Result<Manifest> {
        let fail = |line: u64, problem: String| Error::Manifest {
            path: path.to_path_buf(),
            line,
            problem,
        };
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| fail(0, e.to_string()))?;
        let headers = reader
            .headers()
            .map_err(|e| fail(1, e.to_string()))?
            .clone();
        let find = |name: &str| headers.iter().position(|h| h == name);
        let (Some(input_col), Some(command_col)) = (find("input"), find("command")) else {
            return Err(fail(
                1,
                format!(
                    "the header must name columns `input` and `command`, found `{}`",
                    headers.iter().collect::<Vec<_>>().join(",")
                ),
            ));
        };
        let base = path.parent().unwrap_or(Path::new("."));
        let mut rows = Vec::new();
        for record in reader.records() {
            let record =
                record.map_err(|e| fail(e.position().map_or(0, |p| p.line()), e.to_string()))?;
            let line = record.position().map_or(0, |p| p.line());
            let (Some(input), Some(command)) = (record.get(input_col), record.get(command_col))
            else {
                return Err(fail(line, "missing input or command field".into()));
            };
            if input.is_empty() || command.is_empty() {
                return Err(fail(line, "empty input or command".into()));
            }
            rows.push(ManifestRow {
                input: base.join(input),
                command: command.to_string(),
            });
        }
        Ok(Manifest {
            path: path.to_path_buf(),
            rows,
        })
    }

    /// The command for `input`: the row naming the same path, else the one
    /// row with the same final name.
    pub fn lookup(&self, input: &Path) -> Option<&str> {
        let canonical = |p: &Path| std::fs::canonicalize(p).ok();
        let want = canonical(input);
        if let Some(row) = self
            .rows
            .iter()
            .find(|r| want.is_some() && canonical(&r.input) == want)
        {
            return Some(&row.command);
        }
        let name = input.file_name()?;
        let mut by_name = self
            .rows
            .iter()
            .filter(|r| r.input.file_name() == Some(name));
        match (by_name.next(), by_name.next()) {
            (Some(row), None) => Some(&row.command),
            _ => None,
        }
    }

    /// The manifest's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// The command text for one input and where it came from, if any.
pub fn command_for(
    input: &Path,
    flag: Option<&str>,
    manifest: Option<&Manifest>,
) -> Result<Option<(String, String)>> {
    if let Some(text) = flag {
        return Ok(Some((text.to_string(), "--command".into())));
    }
    if let Some(m) = manifest
        && let Some(text) = m.lookup(input)
    {
        return Ok(Some((text.to_string(), m.path().display().to_string())));
    }
    if input.is_dir() {
        for name in COMMAND_FILES {
            let path = input.join(name);
            if path.is_file() {
                let text = std::fs::read_to_string(&path).map_err(|error| Error::Io {
                    path: path.clone(),
                    error,
                })?;
                let text = text.trim();
                if !text.is_empty() {
                    return Ok(Some((text.to_string(), path.display().to_string())));
                }
            }
        }
    }
    Ok(None)
}
