//! Reading and writing the TOML vocabulary format (the validation rules for
//! the tables are in `validate`).
//!
//! The format is plain tables (`[verbs]`, `[nouns]`, `[aliases]`) so people can
//! edit it by hand and tools can edit it with `toml_edit` without losing comments.
//! A vocab of named slots writes `[slots.<name>]` tables in place of
//! `[verbs]` and `[nouns]`; their order in the file is the slots' order.

use std::collections::{BTreeMap, HashMap};
use std::ops::Range;

use serde::Deserialize;
use toml::Spanned;

use crate::error::{Error, Location, Result};
use crate::vocab::{AliasTarget, Form};
use crate::words::{normalize, words};
use crate::{Slot, Vocab};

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
    verbs: Option<Spanned<Table>>,
    nouns: Option<Spanned<Table>>,
    slots: Option<Spanned<BTreeMap<Spanned<String>, Table>>>,
    #[serde(default)]
    aliases: BTreeMap<Spanned<String>, Spanned<String>>,
}

/// One slot's `phrase = value` lines.
type Table = BTreeMap<Spanned<String>, Spanned<f64>>;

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
        let (tables, form) = file.slot_tables(raw.verbs, raw.nouns, raw.slots)?;
        let mut slots = Vec::new();
        for (index, (name, label, table)) in tables.into_iter().enumerate() {
            let entries =
                file.entries((index, &name, &label), table, &stopwords, range, &mut seen)?;
            slots.push(Slot { name, entries });
        }
        let aliases = file.aliases(raw.aliases, &stopwords, &seen, &slots)?;
        Ok(Vocab::from_parts(
            raw.name,
            source.to_owned(),
            range,
            stopwords,
            (slots, form),
            aliases,
        ))
    }
}

/// Where a validated phrase was defined, for duplicate checks and alias targets.
pub(crate) struct Seen {
    pub(crate) target: AliasTarget,
    /// The slot's name, for messages.
    pub(crate) slot: String,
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
        what: &str,
        stopwords: &[String],
    ) -> Result<String> {
        let at = || self.at(raw.span());
        let phrase = normalize(raw.get_ref());
        if phrase.is_empty() {
            return Err(Error::EmptyPhrase {
                at: at(),
                what: what.to_owned(),
                raw: raw.get_ref().clone(),
            });
        }
        if let Some(word) = phrase.split(' ').find(|w| stopwords.iter().any(|s| s == w)) {
            return Err(Error::StopwordInPhrase {
                at: at(),
                what: what.to_owned(),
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
                        what: "stopword".to_owned(),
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

/// (slot name, table label for messages, entries) per slot, in order.
type SlotTables = Vec<(String, String, Table)>;

impl File<'_> {
    /// The slots' tables: `[verbs]` and `[nouns]`, or the `[slots.<name>]`
    /// tables in file order; never both.
    fn slot_tables(
        &self,
        verbs: Option<Spanned<Table>>,
        nouns: Option<Spanned<Table>>,
        slots: Option<Spanned<BTreeMap<Spanned<String>, Table>>>,
    ) -> Result<(SlotTables, Form)> {
        let Some(slots) = slots else {
            let table = |t: Option<Spanned<Table>>| t.map(Spanned::into_inner).unwrap_or_default();
            let tables = vec![
                ("verb".to_owned(), "verbs".to_owned(), table(verbs)),
                ("noun".to_owned(), "nouns".to_owned(), table(nouns)),
            ];
            return Ok((tables, Form::VerbsNouns));
        };
        if let Some(mixed) = verbs.as_ref().or(nouns.as_ref()) {
            return Err(Error::BadSlots {
                at: self.at(mixed.span()),
                problem: "this file has both [slots.*] tables and [verbs]/[nouns]; write every slot as [slots.<name>] (for example [slots.verb] and [slots.noun]), or only [verbs] and [nouns]".to_owned(),
            });
        }
        let at = self.at(slots.span());
        let named = in_file_order(slots.into_inner());
        if named.is_empty() {
            return Err(Error::BadSlots {
                at,
                problem: "`slots` names no slot; add a table per slot, e.g. [slots.verb] with `lift = 0.8`".to_owned(),
            });
        }
        let mut tables = Vec::new();
        for (key, table) in named {
            let name = key.get_ref();
            let ok = name
                .chars()
                .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
                && name.starts_with(|c: char| c.is_ascii_lowercase());
            if !ok {
                return Err(Error::BadSlots {
                    at: self.at(key.span()),
                    problem: format!(
                        "the slot name {name:?} cannot name a column (`command.<slot>`); use lowercase letters, digits and `_`, starting with a letter, e.g. [slots.colour]"
                    ),
                });
            }
            tables.push((name.clone(), format!("slots.{name}"), table));
        }
        Ok((tables, Form::Named))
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
        for (k, slot) in self.slots.iter().enumerate() {
            let header = match self.form {
                Form::VerbsNouns => ["[verbs]", "[nouns]"][k].to_owned(),
                Form::Named => format!("[slots.{}]", slot.name),
            };
            lines.push(String::new());
            lines.push(header);
            for entry in &slot.entries {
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
