//! Reading and writing the TOML vocabulary format (the validation rules for
//! the tables are in `validate`).
//!
//! The format is plain tables (`[verbs]`, `[nouns]`, `[aliases]`) so people can
//! edit it by hand and tools can edit it with `toml_edit` without losing comments.

use std::collections::{BTreeMap, HashMap};
use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use crate::error::{Error, Location, Result};
use crate::vocab::AliasTarget;
use crate::words::{normalize, words};
use crate::{Kind, Vocab};

/// The file as written. Spans are kept on every key and value so validation
/// errors can point at a line, and so file order can be recovered: the
/// deserialiser hands tables over sorted by key.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawVocab {
    name: String,
    range: Option<Spanned<Vec<f64>>>,
    #[serde(default)]
    stopwords: Vec<Spanned<String>>,
    #[serde(default)]
    verbs: BTreeMap<Spanned<String>, Spanned<f64>>,
    #[serde(default)]
    nouns: BTreeMap<Spanned<String>, Spanned<f64>>,
    #[serde(default)]
    aliases: BTreeMap<Spanned<String>, Spanned<String>>,
}

const DEFAULT_RANGE: (f64, f64) = (0.0, 1.0);

impl Vocab {
    /// Parses and validates a vocabulary; `source` (usually the file path)
    /// names the input in error messages.
    pub fn from_toml_str(text: &str, source: &str) -> Result<Vocab> {
        let file = File { text, source };
        let raw: RawVocab = toml::from_str(text).map_err(|e| file.syntax(&e))?;
        let range = match &raw.range {
            None => DEFAULT_RANGE,
            Some(spanned) => {
                // A Vec rather than [f64; 2]: the deserialiser ignores extra
                // array elements, and a third number is a mistake to report.
                match spanned.get_ref().as_slice() {
                    &[min, max] if min.is_finite() && max.is_finite() && min < max => (min, max),
                    found => {
                        let at = file.at(spanned.span());
                        return Err(Error::BadRange {
                            at,
                            found: found.to_vec(),
                        });
                    }
                }
            }
        };
        let stopwords = file.stopwords(&raw.stopwords)?;
        let mut seen = HashMap::new();
        let verbs = file.entries(Kind::Verb, raw.verbs, &stopwords, range, &mut seen)?;
        let nouns = file.entries(Kind::Noun, raw.nouns, &stopwords, range, &mut seen)?;
        let aliases = file.aliases(raw.aliases, &stopwords, &seen, &verbs, &nouns)?;
        Ok(Vocab::from_parts(
            raw.name,
            source.to_owned(),
            range,
            stopwords,
            verbs,
            nouns,
            aliases,
        ))
    }
}

/// Where a validated phrase was defined, for duplicate checks and alias targets.
pub(crate) struct Seen {
    pub(crate) target: AliasTarget,
    pub(crate) line: usize,
}

/// The input being validated, to turn byte spans into [`Location`]s.
pub(crate) struct File<'a> {
    pub(crate) text: &'a str,
    pub(crate) source: &'a str,
}

impl File<'_> {
    pub(crate) fn at(&self, span: Range<usize>) -> Location {
        let mut offset = span.start.min(self.text.len());
        while !self.text.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &self.text[..offset];
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        Location {
            file: self.source.to_owned(),
            line: before.matches('\n').count() + 1,
            column: before[line_start..].chars().count() + 1,
        }
    }

    fn syntax(&self, error: &toml::de::Error) -> Error {
        let at = self.at(error.span().unwrap_or(0..0));
        let line = self.text.lines().nth(at.line - 1).unwrap_or("").trim();
        let found = if line.chars().count() > 80 {
            format!("{}...", line.chars().take(77).collect::<String>())
        } else {
            line.to_owned()
        };
        Error::Syntax {
            at,
            message: error.message().to_owned(),
            found,
        }
    }

    /// Normalises a phrase and checks it can be matched in a transcript.
    pub(crate) fn phrase(
        &self,
        raw: &Spanned<String>,
        what: &'static str,
        stopwords: &[String],
    ) -> Result<String> {
        let at = || self.at(raw.span());
        let phrase = normalize(raw.get_ref());
        if phrase.is_empty() {
            return Err(Error::EmptyPhrase {
                at: at(),
                what,
                raw: raw.get_ref().clone(),
            });
        }
        if let Some(word) = phrase.split(' ').find(|w| stopwords.iter().any(|s| s == w)) {
            return Err(Error::StopwordInPhrase {
                at: at(),
                what,
                word: word.to_owned(),
                phrase,
            });
        }
        Ok(phrase)
    }

    fn stopwords(&self, raw: &[Spanned<String>]) -> Result<Vec<String>> {
        let mut out: Vec<String> = Vec::new();
        for spanned in raw {
            let found = words(spanned.get_ref());
            let stopword = match found.as_slice() {
                [] => {
                    let raw = spanned.get_ref().clone();
                    return Err(Error::EmptyPhrase {
                        at: self.at(spanned.span()),
                        what: "stopword",
                        raw,
                    });
                }
                [word] => word.clone(),
                _ => {
                    let stopword = found.join(" ");
                    return Err(Error::MultiWordStopword {
                        at: self.at(spanned.span()),
                        stopword,
                    });
                }
            };
            // A repeated stopword is harmless, so it is dropped rather than rejected.
            if !out.contains(&stopword) {
                out.push(stopword);
            }
        }
        Ok(out)
    }
}

pub(crate) fn in_file_order<V>(table: BTreeMap<Spanned<String>, V>) -> Vec<(Spanned<String>, V)> {
    let mut pairs: Vec<_> = table.into_iter().collect();
    pairs.sort_by_key(|(key, _)| key.span().start);
    pairs
}

impl Vocab {
    /// Canonical TOML for this vocabulary: normalised phrases, file order, no
    /// comments. Parsing it gives back an equal vocabulary, so it can be stored
    /// in dataset metadata to record exactly which encoding was used.
    pub fn to_toml_string(&self) -> String {
        let list = |items: &[String]| -> String {
            let quoted: Vec<String> = items.iter().map(|s| toml_string(s)).collect();
            format!("[{}]", quoted.join(", "))
        };
        let mut lines = vec![
            format!("name = {}", toml_string(&self.name)),
            format!(
                "range = [{}, {}]",
                toml_float(self.range.0),
                toml_float(self.range.1)
            ),
            format!("stopwords = {}", list(&self.stopwords)),
        ];
        for (header, entries) in [("[verbs]", &self.verbs), ("[nouns]", &self.nouns)] {
            lines.push(String::new());
            lines.push(header.to_owned());
            for entry in entries {
                lines.push(format!(
                    "{} = {}",
                    toml_key(&entry.phrase),
                    toml_float(entry.value)
                ));
            }
        }
        if !self.aliases.is_empty() {
            lines.push(String::new());
            lines.push("[aliases]".to_owned());
            for (alias, target) in &self.aliases {
                let entry = &self.entry(*target).phrase;
                lines.push(format!("{} = {}", toml_key(alias), toml_string(entry)));
            }
        }
        lines.push(String::new());
        lines.join("\n")
    }
}

fn toml_string(s: &str) -> String {
    toml::Value::String(s.to_owned()).to_string()
}

fn toml_float(v: f64) -> String {
    toml::Value::Float(v).to_string()
}

fn toml_key(key: &str) -> String {
    let bare = !key.is_empty()
        && key
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if bare {
        key.to_owned()
    } else {
        toml_string(key)
    }
}
