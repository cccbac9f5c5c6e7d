//! Editing a vocabulary file in place: add, set, remove, rename, alias.
//!
//! Edits go through `toml_edit`, so comments, blank lines and the order the
//! person chose survive. Every edit is checked twice: first against the loaded
//! vocabulary, which gives a refusal phrased in terms of the edit ("value 0.7
//! is already used by the noun \"cubes\""), then by loading the edited text,
//! so no edit can produce a file that [`Vocab::load`] would reject.
//! [`edit_file`] writes atomically and only on success: a refused edit leaves
//! the file byte-identical.

use std::fmt;
use std::path::Path;

use toml_edit::{DocumentMut, Item, Key, Table, Value};

use crate::Vocab;
use crate::error::{Error, Result, list_or_none};
use crate::vocab::Form;
use crate::words::{closest, normalize};

/// One change to a vocabulary file. Phrases are normalised before use, so
/// `"Slide  Left"` names the entry `slide left`.
#[derive(Debug, Clone, PartialEq)]
pub enum Edit {
    /// Adds a new word to a slot (a verb, a noun, a colour, ...).
    Add {
        /// The slot's name: `verb`, `noun`, or a slot the file declares.
        slot: String,
        /// The new phrase.
        phrase: String,
        /// Its value.
        value: f64,
    },
    /// Changes the value of an existing verb or noun.
    Set {
        /// An existing verb or noun.
        phrase: String,
        /// The new value.
        value: f64,
    },
    /// Removes a verb or noun (with the aliases that stand for it) or an alias.
    Remove {
        /// An existing verb, noun or alias.
        phrase: String,
    },
    /// Renames a verb, noun or alias; aliases follow a renamed entry.
    Rename {
        /// The current phrase.
        from: String,
        /// The new phrase.
        to: String,
    },
    /// Adds an alias that stands for an existing verb or noun.
    Alias {
        /// The new alias.
        alias: String,
        /// The verb or noun it stands for.
        target: String,
    },
}

impl fmt::Display for Edit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Edit::Add {
                slot,
                phrase,
                value,
            } => write!(f, "add {slot} {phrase:?} = {value}"),
            Edit::Set { phrase, value } => write!(f, "set {phrase:?} to {value}"),
            Edit::Remove { phrase } => write!(f, "remove {phrase:?}"),
            Edit::Rename { from, to } => write!(f, "rename {from:?} to {to:?}"),
            Edit::Alias { alias, target } => write!(f, "add alias {alias:?} for {target:?}"),
        }
    }
}

/// The outcome of an edit that was accepted.
#[derive(Debug, Clone)]
pub struct Edited {
    /// The new file text.
    pub text: String,
    /// The new vocabulary, validated.
    pub vocab: Vocab,
    /// What changed, for the person, e.g. `added noun "box" = 0.9`.
    pub summary: String,
}

/// Applies `edit` to the vocabulary file text `text`; `source` names the file
/// in messages. The input must itself be a valid vocabulary.
pub fn apply(text: &str, source: &str, edit: &Edit) -> Result<Edited> {
    let vocab = Vocab::from_toml_str(text, source)?;
    let refuse = |reason: String| Error::Refused {
        file: source.to_owned(),
        edit: edit.to_string(),
        reason,
    };
    let mut doc: DocumentMut = text.parse().map_err(|e: toml_edit::TomlError| {
        refuse(format!("the file could not be parsed for editing: {e}"))
    })?;
    let checks = Checks {
        vocab: &vocab,
        refuse: &refuse,
    };
    let summary = match edit {
        Edit::Add {
            slot,
            phrase,
            value,
        } => {
            let index = checks.slot(slot)?;
            let phrase = checks.new_phrase(phrase)?;
            checks.value(index, *value, None)?;
            slot_table(&mut doc, &vocab, index, &refuse)?.insert(&phrase, toml_edit::value(*value));
            format!("added {slot} \"{phrase}\" = {value}")
        }
        Edit::Set { phrase, value } => {
            let (index, phrase, old) = checks.entry(phrase)?;
            checks.value(index, *value, Some(&phrase))?;
            let kind = &vocab.slots()[index].name;
            let table = slot_table(&mut doc, &vocab, index, &refuse)?;
            let item = find_key(table, &phrase).and_then(|key| table.get_mut(&key));
            let Some(Item::Value(slot)) = item else {
                return Err(refuse(format!(
                    "\"{phrase}\" is not a plain `phrase = value` line"
                )));
            };
            replace_value(slot, Value::from(*value));
            format!("set {kind} \"{phrase}\" from {old} to {value}")
        }
        Edit::Remove { phrase } => remove(&mut doc, &checks, phrase)?,
        Edit::Rename { from, to } => rename_phrase(&mut doc, &checks, from, to)?,
        Edit::Alias { alias, target } => {
            let alias = checks.new_phrase(alias)?;
            let (index, target, _) = checks.entry(target)?;
            let kind = &vocab.slots()[index].name;
            let aliases = table_or_new(&mut doc, "aliases", &refuse)?;
            aliases.insert(&alias, toml_edit::value(target.clone()));
            format!("added alias \"{alias}\" for the {kind} \"{target}\"")
        }
    };
    let text = doc.to_string();
    let vocab = Vocab::from_toml_str(&text, source)
        .map_err(|e| refuse(format!("the result would not be a valid vocabulary: {e}")))?;
    Ok(Edited {
        text,
        vocab,
        summary,
    })
}

/// Reads the file at `path`, applies `edit` and, only if it is accepted,
/// replaces the file atomically (a temporary file in the same folder, renamed
/// over it, with the original's permissions).
pub fn edit_file(path: &Path, edit: &Edit) -> Result<Edited> {
    let io = |error: std::io::Error| Error::Io {
        path: path.to_path_buf(),
        error,
    };
    let text = std::fs::read_to_string(path).map_err(io)?;
    let edited = apply(&text, &path.display().to_string(), edit)?;
    // Atomically (temporary file beside it, fsync, permissions kept,
    // rename): a reader never sees half a file.
    mtdata_output::write_atomic(path, edited.text.as_bytes()).map_err(|e| match e {
        mtdata_output::Error::Io { error, .. } => io(error),
        other => io(std::io::Error::other(other.to_string())),
    })?;
    Ok(edited)
}

/// Semantic checks against the vocabulary as loaded.
struct Checks<'a> {
    vocab: &'a Vocab,
    refuse: &'a dyn Fn(String) -> Error,
}

impl Checks<'_> {
    /// A phrase that is free to be added as an entry or alias.
    fn new_phrase(&self, raw: &str) -> Result<String> {
        let phrase = normalize(raw);
        if phrase.is_empty() {
            return Err((self.refuse)(format!(
                "{raw:?} has no words once lowercased and stripped of punctuation"
            )));
        }
        if let Some((kind, entry)) = self.vocab.lookup(&phrase) {
            return Err((self.refuse)(if entry.phrase == phrase {
                format!(
                    "\"{phrase}\" is already a {kind} (value {}); use `set` to change its value",
                    entry.value
                )
            } else {
                format!(
                    "\"{phrase}\" is already an alias of the {kind} \"{}\"; each phrase may appear once",
                    entry.phrase
                )
            }));
        }
        let stopwords = self.vocab.stopwords();
        if let Some(word) = phrase.split(' ').find(|w| stopwords.iter().any(|s| s == w)) {
            return Err((self.refuse)(format!(
                "\"{phrase}\" contains the stopword \"{word}\", which is removed from transcripts before matching, so it could never be heard"
            )));
        }
        Ok(phrase)
    }

    /// The position of the slot named `name`.
    fn slot(&self, name: &str) -> Result<usize> {
        self.vocab.slot_index(name).ok_or_else(|| {
            (self.refuse)(format!(
                "this vocabulary has no slot {name:?}; its slots are {}",
                self.vocab.slot_names().join(", ")
            ))
        })
    }

    /// The phrase or alias `phrase` (normalised) as (slot index, slot
    /// name, the entry it is or stands for).
    fn found(&self, phrase: &str) -> Option<(usize, &str, &crate::Entry)> {
        let target = self.vocab.find(phrase)?;
        let slot = &self.vocab.slots()[target.slot];
        Some((target.slot, slot.name.as_str(), self.vocab.entry(target)))
    }

    /// An existing entry (not an alias): (slot index, phrase, value).
    fn entry(&self, raw: &str) -> Result<(usize, String, f64)> {
        let phrase = normalize(raw);
        match self.found(&phrase) {
            Some((index, _, entry)) if entry.phrase == phrase => Ok((index, phrase, entry.value)),
            Some((_, kind, entry)) => Err((self.refuse)(format!(
                "\"{phrase}\" is an alias of the {kind} \"{}\"; use \"{}\" instead",
                entry.phrase, entry.phrase
            ))),
            None => Err(self.unknown(&phrase)),
        }
    }

    fn unknown(&self, phrase: &str) -> Error {
        let entries = self.vocab.all_entries();
        let known = entries
            .map(|e| (e.phrase.as_str(), e.phrase.as_str()))
            .chain(
                self.vocab
                    .aliases()
                    .map(|(alias, _, e)| (alias, e.phrase.as_str())),
            );
        let suggestions = closest(phrase, known);
        (self.refuse)(format!(
            "\"{phrase}\" is not a {} or alias of this vocabulary (closest: {}); `mtdata vocab list` shows them",
            self.vocab.slot_names().join(", "),
            list_or_none(&suggestions)
        ))
    }

    /// A value slot `slot` can take; `except` is the entry being changed.
    fn value(&self, slot: usize, value: f64, except: Option<&str>) -> Result<()> {
        let table = &self.vocab.slots()[slot];
        let kind = &table.name;
        if !value.is_finite() {
            return Err((self.refuse)(format!("{value} is not a finite number")));
        }
        let range = self.vocab.range();
        if !range.contains(&value) {
            return Err((self.refuse)(format!(
                "{value} is outside this vocabulary's range [{}, {}]; pick a value inside it or widen `range` in the file",
                range.start(),
                range.end()
            )));
        }
        let clash = table
            .entries
            .iter()
            .find(|e| e.value == value && Some(e.phrase.as_str()) != except);
        if let Some(other) = clash {
            return Err((self.refuse)(format!(
                "value {value} is already used by the {kind} \"{}\"; values must differ within the {kind}s so the network can tell them apart",
                other.phrase
            )));
        }
        Ok(())
    }
}

fn remove(doc: &mut DocumentMut, checks: &Checks<'_>, raw: &str) -> Result<String> {
    let refuse = checks.refuse;
    let phrase = normalize(raw);
    let Some((index, kind, entry)) = checks.found(&phrase) else {
        return Err(checks.unknown(&phrase));
    };
    if entry.phrase != phrase {
        let aliases = table(doc, "aliases", refuse)?;
        if let Some(key) = find_key(aliases, &phrase) {
            aliases.remove(&key);
        }
        return Ok(format!(
            "removed alias \"{phrase}\" (of the {kind} \"{}\")",
            entry.phrase
        ));
    }
    if checks.vocab.slots()[index].entries.len() == 1 {
        return Err(refuse(format!(
            "\"{phrase}\" is the only {kind}, and a vocabulary needs at least one; add another {kind} first"
        )));
    }
    let entries = slot_table(doc, checks.vocab, index, refuse)?;
    if let Some(key) = find_key(entries, &phrase) {
        entries.remove(&key);
    }
    let mut summary = format!("removed {kind} \"{phrase}\" ({})", entry.value);
    if !entry.aliases.is_empty() {
        let aliases = table(doc, "aliases", refuse)?;
        aliases.retain(|_, item| item.as_str().map(normalize).as_deref() != Some(&phrase));
        let quoted: Vec<String> = entry.aliases.iter().map(|a| format!("\"{a}\"")).collect();
        let label = if quoted.len() == 1 {
            "alias"
        } else {
            "aliases"
        };
        summary.push_str(&format!(" and its {label} {}", quoted.join(", ")));
    }
    Ok(summary)
}

fn rename_phrase(
    doc: &mut DocumentMut,
    checks: &Checks<'_>,
    from: &str,
    to: &str,
) -> Result<String> {
    let refuse = checks.refuse;
    let from = normalize(from);
    let Some((index, kind, entry)) = checks.found(&from) else {
        return Err(checks.unknown(&from));
    };
    let to = checks.new_phrase(to)?;
    if entry.phrase != from {
        rename_key(table(doc, "aliases", refuse)?, &from, &to);
        return Ok(format!(
            "renamed alias \"{from}\" to \"{to}\" (of the {kind} \"{}\")",
            entry.phrase
        ));
    }
    rename_key(slot_table(doc, checks.vocab, index, refuse)?, &from, &to);
    if !entry.aliases.is_empty() {
        for (_, item) in table(doc, "aliases", refuse)?.iter_mut() {
            if let Item::Value(value) = item
                && value.as_str().map(normalize).as_deref() == Some(&from)
            {
                replace_value(value, Value::from(to.clone()));
            }
        }
    }
    Ok(format!("renamed {kind} \"{from}\" to \"{to}\""))
}

/// The table that holds slot `index`: `[verbs]`, `[nouns]` or `[slots.<name>]`.
fn slot_table<'d>(
    doc: &'d mut DocumentMut,
    vocab: &Vocab,
    index: usize,
    refuse: &dyn Fn(String) -> Error,
) -> Result<&'d mut Table> {
    match vocab.form {
        Form::VerbsNouns => table(doc, ["verbs", "nouns"][index], refuse),
        Form::Named => {
            let name = &vocab.slots()[index].name;
            table(doc, "slots", refuse)?
                .get_mut(name)
                .and_then(Item::as_table_mut)
                .ok_or_else(|| {
                    refuse(format!(
                        "[slots.{name}] is not written as a plain table; tools can only edit `[slots.{name}]` sections"
                    ))
                })
        }
    }
}

fn table<'d>(
    doc: &'d mut DocumentMut,
    name: &str,
    refuse: &dyn Fn(String) -> Error,
) -> Result<&'d mut Table> {
    doc.get_mut(name)
        .and_then(Item::as_table_mut)
        .ok_or_else(|| {
            refuse(format!(
                "[{name}] is not written as a plain table; tools can only edit `[{name}]` sections"
            ))
        })
}

fn table_or_new<'d>(
    doc: &'d mut DocumentMut,
    name: &str,
    refuse: &dyn Fn(String) -> Error,
) -> Result<&'d mut Table> {
    if !doc.contains_key(name) {
        doc.insert(name, Item::Table(Table::new()));
    }
    table(doc, name, refuse)
}

/// The key as written in the file whose normalised form is `phrase`.
fn find_key(table: &Table, phrase: &str) -> Option<String> {
    table
        .iter()
        .map(|(key, _)| key)
        .find(|key| normalize(key) == phrase)
        .map(str::to_owned)
}

/// Puts `new` in place of `slot`, keeping the comment and spacing around it.
fn replace_value(slot: &mut Value, mut new: Value) {
    *new.decor_mut() = slot.decor().clone();
    *slot = new;
}

/// Renames a key in place. toml_edit has no rename, and removing and
/// re-inserting would move the line to the end, so every entry is taken out
/// in order and put back, the renamed one under a new key that keeps the old
/// key's comments.
fn rename_key(table: &mut Table, from: &str, to: &str) {
    let Some(old_key) = find_key(table, from) else {
        return;
    };
    let keys: Vec<String> = table.iter().map(|(key, _)| key.to_owned()).collect();
    let entries: Vec<(Key, Item)> = keys.iter().filter_map(|k| table.remove_entry(k)).collect();
    for (key, item) in entries {
        if key.get() == old_key {
            let renamed = Key::new(to).with_leaf_decor(key.leaf_decor().clone());
            table.insert_formatted(&renamed, item);
        } else {
            table.insert_formatted(&key, item);
        }
    }
}
