//! Validation of the slots' tables (`[verbs]`, `[nouns]`, `[slots.<name>]`)
//! and of `[aliases]`.
//!
//! Checks run in file order and stop at the first problem, so the error points
//! at the first line a person has to fix.

use std::collections::{BTreeMap, HashMap};

use toml::Spanned;

use crate::error::{Error, Result};
use crate::toml_file::{File, Seen, in_file_order};
use crate::vocab::AliasTarget;
use crate::words::{closest, normalize};
use crate::{Entry, Slot};

impl File<'_> {
    pub(crate) fn entries(
        &self,
        (slot, name, label): (usize, &str, &str),
        raw: BTreeMap<Spanned<String>, Spanned<f64>>,
        stopwords: &[String],
        (min, max): (f64, f64),
        seen: &mut HashMap<String, Seen>,
    ) -> Result<Vec<Entry>> {
        let mut entries: Vec<Entry> = Vec::new();
        for (key, value) in in_file_order(raw) {
            let phrase = self.phrase(&key, name, stopwords)?;
            let at = self.at(key.span());
            let value_at = self.at(value.span());
            let value = *value.get_ref();
            if let Some(first) = seen.get(&phrase) {
                return Err(Error::DuplicatePhrase {
                    at,
                    slot: name.to_owned(),
                    phrase,
                    first_slot: first.slot.clone(),
                    first_line: first.line,
                });
            }
            if !value.is_finite() {
                return Err(Error::NotFinite {
                    at: value_at,
                    slot: name.to_owned(),
                    phrase,
                    value,
                });
            }
            if value < min || value > max {
                return Err(Error::OutOfRange {
                    at: value_at,
                    slot: name.to_owned(),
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
                    slot: name.to_owned(),
                    phrase,
                    value,
                    other,
                });
            }
            let target = AliasTarget {
                slot,
                index: entries.len(),
            };
            seen.insert(
                phrase.clone(),
                Seen {
                    target,
                    slot: name.to_owned(),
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
                slot: name.to_owned(),
                table: label.to_owned(),
            });
        }
        Ok(entries)
    }

    pub(crate) fn aliases(
        &self,
        raw: BTreeMap<Spanned<String>, Spanned<String>>,
        stopwords: &[String],
        seen: &HashMap<String, Seen>,
        slots: &[Slot],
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
                    slot: first.slot.clone(),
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
                    what: "alias target".to_owned(),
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
                let known = slots
                    .iter()
                    .flat_map(|s| &s.entries)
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
