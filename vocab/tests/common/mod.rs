//! Helpers shared by the vocabulary-file tests.
#![allow(dead_code, clippy::unwrap_used)]

use mtdata_vocab::{Error, Location, Vocab};

pub const HEAD: &str = "name = \"t\"\nstopwords = [\"the\", \"to\"]\n";

/// A minimal valid file with `extra` appended from line 8 on.
pub fn vocab(extra: &str) -> String {
    format!("{HEAD}[verbs]\nlift = 0.8\ngrasp = 0.7\n[nouns]\nball = 0.2\n{extra}")
}

pub fn err(text: &str) -> Error {
    Vocab::from_toml_str(text, "v.toml").unwrap_err()
}

pub fn at(line: usize, column: usize) -> Location {
    Location {
        file: "v.toml".to_owned(),
        line,
        column,
    }
}
