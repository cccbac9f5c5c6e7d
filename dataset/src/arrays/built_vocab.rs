//! A vocab built from a dataset's own sentences, for datasets that bring
//! descriptions but no vocab of slots: word position k of every sentence is
//! slot k (named by the layout's `slots`, else `verb`, `noun` for two-word
//! sentences and `slot1`, `slot2`, ... for other lengths); each slot's
//! words get values spread over [0, 1] in sorted order; a synonym
//! sentence's words (in the same file, at the same position) become aliases
//! of the canonical words. The TOML is written beside the output, for
//! editing and reuse with `--vocab`: `[verbs]` and `[nouns]` for the
//! paper's two slots, `[slots.<name>]` tables otherwise.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write;

use super::Record;
use super::language::Description;
use crate::error::{Error, Result};

/// The vocab TOML for the records' descriptions, named `name`, with one
/// slot per entry of `slots` (when empty, named from the first sentence's
/// length).
pub fn build(records: &[&Record], slots: &[String], name: &str) -> Result<String> {
    let described: Vec<(&Record, &Description)> = records
        .iter()
        .copied()
        .filter_map(|r| r.description.as_ref().map(|d| (r, d)))
        .collect();
    let first_width = described
        .iter()
        .find_map(|(_, d)| d.sentences.first().map(Vec::len))
        .unwrap_or(2);
    let slots: Vec<String> = match (slots.is_empty(), first_width) {
        (false, _) => slots.to_vec(),
        (true, 2) => vec!["verb".into(), "noun".into()],
        (true, n) => (1..=n).map(|k| format!("slot{k}")).collect(),
    };
    let width = slots.len();
    for (record, d) in &described {
        for sentence in &d.sentences {
            if sentence.len() != width {
                return Err(Error::Arrays {
                    path: record.files.last().cloned().unwrap_or_default(),
                    at: None,
                    problem: format!(
                        "the sentence \"{}\" has {} words, but the slots are {} ({}); a vocab is built from sentences whose word k is slot k, so give `slots = [...]` in the layout's [arrays] table, or a vocab with setting `vocab`",
                        sentence.join(" "),
                        sentence.len(),
                        width,
                        slots.join(", ")
                    ),
                });
            }
        }
    }
    // Canonical words per slot, and each synonym's canonical word.
    let mut words: Vec<BTreeSet<&str>> = vec![BTreeSet::new(); width];
    for (_, d) in &described {
        if let Some(canonical) = d.sentences.first() {
            for (k, w) in canonical.iter().enumerate() {
                words[k].insert(w);
            }
        }
    }
    let mut aliases: BTreeMap<&str, (&str, String)> = BTreeMap::new();
    for (_, d) in &described {
        let Some(canonical) = d.sentences.first() else {
            continue;
        };
        for synonym in &d.sentences[1..] {
            for (k, (w, c)) in synonym.iter().zip(canonical).enumerate() {
                if w == c || words[k].contains(w.as_str()) {
                    continue;
                }
                match aliases.get(w.as_str()) {
                    Some((other, _)) if *other != c.as_str() => {
                        return Err(Error::Arrays {
                            path: d.origin.clone().into(),
                            at: None,
                            problem: format!(
                                "`{w}` stands for `{c}` here but for `{other}` in another file; a word is a synonym of one word only"
                            ),
                        });
                    }
                    _ => {
                        aliases.insert(w, (c, d.origin.clone()));
                    }
                }
            }
        }
    }
    let quote = |s: &str| toml::Value::String(s.to_owned()).to_string();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "# Built by `mtdata ingest` from the dataset's own sentences: word k of every\n# sentence is slot k ({}), values spread over [0, 1] in sorted order, and the\n# words of synonymous sentences are aliases. Edit it and give it back with setting `vocab`.",
        slots.join(", ")
    );
    let _ = writeln!(out, "name = {}", quote(name));
    let _ = writeln!(out, "range = [0.0, 1.0]");
    let _ = writeln!(out, "stopwords = []");
    let verb_noun = slots == ["verb", "noun"];
    for (slot, slot_words) in slots.iter().zip(&words) {
        let header = match (verb_noun, slot.as_str()) {
            (true, "verb") => "[verbs]".to_owned(),
            (true, _) => "[nouns]".to_owned(),
            (false, _) => format!("[slots.{slot}]"),
        };
        let _ = writeln!(out, "\n{header}");
        let n = slot_words.len();
        for (i, w) in slot_words.iter().enumerate() {
            let value = if n > 1 {
                i as f64 / (n - 1) as f64
            } else {
                0.0
            };
            let _ = writeln!(out, "{} = {}", quote(w), toml::Value::Float(value));
        }
    }
    if !aliases.is_empty() {
        let _ = writeln!(out, "\n[aliases]");
        for (alias, (word, _)) in &aliases {
            let _ = writeln!(out, "{} = {}", quote(alias), quote(word));
        }
    }
    Ok(out)
}
