//! Validation of the `[verbs]`, `[nouns]` and `[aliases]` tables.
//!
//! Checks run in file order and stop at the first problem, so the error points
//! at the first line a person has to fix.

use std::collections::{BTreeMap, HashMap};

use toml::Spanned;

use crate::error::{Error, Result};
use crate::toml_file::{File, Seen, in_file_order};
use crate::vocab::AliasTarget;
use crate::words::{closest, normalize};
use crate::{Entry, Kind};

impl File<'_> {
    pub(crate) fn entries(
        &self,
        kind: Kind,
        raw: BTreeMap<Spanned<String>, Spanned<f64>>,
        stopwords: &[String],
        (min, max): (f64, f64),
        seen: &mut HashMap<String, Seen>,
    ) -> Result<Vec<Entry>> {
        let mut entries: Vec<Entry> = Vec::new();
        for (key, value) in in_file_order(raw) {
            let what = match kind {
                Kind::Verb => "verb",
                Kind::Noun => "noun",
            };
            let phrase = self.phrase(&key, what, stopwords)?;
            let at = self.at(key.span());
            let value_at = self.at(value.span());
            let value = *value.get_ref();
            if let Some(first) = seen.get(&phrase) {
                let (first_kind, first_line) = (first.target.kind, first.line);
                return Err(Error::DuplicatePhrase {
                    at,
                    kind,
                    phrase,
                    first_kind,
                    first_line,
                });
            }
            if !value.is_finite() {
                return Err(Error::NotFinite {
                    at: value_at,
                    kind,
                    phrase,
                    value,
                });
            }
            if value < min || value > max {
                return Err(Error::OutOfRange {
                    at: value_at,
                    kind,
                    phrase,
                    value,
                    min,
                    max,
                });
            }
            if let Some(other) = entries.iter().find(|e| e.value == value) {
                let other = other.phrase.clone();
                return Err(Error::DuplicateValue {
                    at: value_at,
                    kind,
                    phrase,
                    value,
                    other,
                });
            }
            let target = AliasTarget {
                kind,
                index: entries.len(),
            };
            seen.insert(
                phrase.clone(),
                Seen {
                    target,
                    line: at.line,
                },
            );
            entries.push(Entry {
                phrase,
                value,
                aliases: Vec::new(),
            });
        }
        if entries.is_empty() {
            return Err(Error::EmptyTable {
                file: self.source.to_owned(),
                kind,
            });
        }
        Ok(entries)
    }

    pub(crate) fn aliases(
        &self,
        raw: BTreeMap<Spanned<String>, Spanned<String>>,
        stopwords: &[String],
        seen: &HashMap<String, Seen>,
        verbs: &[Entry],
        nouns: &[Entry],
    ) -> Result<Vec<(String, AliasTarget)>> {
        // Every alias's target, normalised, so a chain can name the real entry.
        let chains: HashMap<String, String> = raw
            .iter()
            .map(|(k, v)| (normalize(k.get_ref()), normalize(v.get_ref())))
            .collect();
        let mut out: Vec<(String, AliasTarget)> = Vec::new();
        let mut lines: HashMap<String, usize> = HashMap::new();
        for (key, value) in in_file_order(raw) {
            let alias = self.phrase(&key, "alias", stopwords)?;
            let at = self.at(key.span());
            if let Some(first) = seen.get(&alias) {
                return Err(Error::AliasIsPhrase {
                    at,
                    alias,
                    kind: first.target.kind,
                });
            }
            if let Some(&first_line) = lines.get(&alias) {
                return Err(Error::DuplicateAlias {
                    at,
                    alias,
                    first_line,
                });
            }
            let target = normalize(value.get_ref());
            let target_at = self.at(value.span());
            if target.is_empty() {
                let raw = value.get_ref().clone();
                return Err(Error::EmptyPhrase {
                    at: target_at,
                    what: "alias target",
                    raw,
                });
            }
            let Some(found) = seen.get(&target) else {
                if let Some(entry) = chains.get(&target) {
                    let entry = entry.clone();
                    return Err(Error::AliasChain {
                        at: target_at,
                        alias,
                        target,
                        entry,
                    });
                }
                let known = verbs
                    .iter()
                    .chain(nouns)
                    .map(|e| (e.phrase.as_str(), e.phrase.as_str()));
                let closest = closest(&target, known)
                    .into_iter()
                    .map(|c| c.entry)
                    .collect();
                return Err(Error::UnknownAliasTarget {
                    at: target_at,
                    alias,
                    target,
                    closest,
                });
            };
            lines.insert(alias.clone(), at.line);
            out.push((alias, found.target));
        }
        Ok(out)
    }
}
