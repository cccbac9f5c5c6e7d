//! Property tests: transcript noise a recorder or speech recogniser adds must
//! not change the encoding, and the canonical TOML must round-trip.
#![allow(clippy::unwrap_used)]

use mtdata_vocab::{Kind, Vocab};
use proptest::prelude::*;
use proptest::sample::{Index, select};

/// Every way to say an entry of `kind` in Table III: its phrase and its aliases.
fn spellings(kind: Kind) -> Vec<String> {
    let vocab = Vocab::table3();
    vocab
        .entries(kind)
        .iter()
        .flat_map(|e| std::iter::once(e.phrase.clone()).chain(e.aliases.iter().cloned()))
        .collect()
}

/// A clean command, as words: one verb and one noun spelling, in either order.
fn clean_command() -> impl Strategy<Value = Vec<String>> {
    (
        select(spellings(Kind::Verb)),
        select(spellings(Kind::Noun)),
        any::<bool>(),
    )
        .prop_map(|(verb, noun, noun_first)| {
            let (first, second) = if noun_first {
                (noun, verb)
            } else {
                (verb, noun)
            };
            first
                .split(' ')
                .chain(second.split(' '))
                .map(str::to_owned)
                .collect()
        })
}

const SEPARATORS: &[&str] = &[
    " ", "  ", ",", ", ", ".", "!", "?", ";", "\t", " - ", "...", "\n", "/", ":",
];
const EDGES: &[&str] = &["", "", " ", "  ", ".", "!", "\"", "(", "...", "- ", "?!"];

fn mixed_case(word: &str, case: &[bool], salt: usize) -> String {
    word.chars()
        .enumerate()
        .map(|(i, c)| {
            if case[(salt * 7 + i) % case.len()] {
                c.to_ascii_uppercase()
            } else {
                c
            }
        })
        .collect()
}

proptest! {
    #[test]
    fn noise_leaves_encoding_unchanged(
        words in clean_command(),
        inserts in prop::collection::vec((any::<Index>(), any::<Index>()), 0..6),
        seps in prop::collection::vec(select(SEPARATORS), 1..16),
        case in prop::collection::vec(any::<bool>(), 1..32),
        prefix in select(EDGES),
        suffix in select(EDGES),
    ) {
        let vocab = Vocab::table3();
        let expected = vocab.encode(&words.join(" ")).unwrap();
        prop_assert!(expected.ignored.is_empty());

        let mut noisy: Vec<String> = words;
        for (position, stopword) in &inserts {
            let stopword = stopword.get(vocab.stopwords()).clone();
            noisy.insert(position.index(noisy.len() + 1), stopword);
        }
        let mut text = prefix.to_owned();
        for (k, word) in noisy.iter().enumerate() {
            if k > 0 {
                text.push_str(seps[k % seps.len()]);
            }
            text.push_str(&mixed_case(word, &case, k));
        }
        text.push_str(suffix);

        prop_assert_eq!(vocab.encode(&text).unwrap(), expected.clone());
        prop_assert_eq!(vocab.encode_strict(&text).unwrap(), expected);
    }

    #[test]
    fn unknown_words_between_phrases_are_ignored_in_order(
        verb in select(spellings(Kind::Verb)),
        noun in select(spellings(Kind::Noun)),
        extra in prop::collection::vec(
            (0usize..3, select(&["red", "blue", "front", "box", "now", "slowly"][..])), 0..6),
    ) {
        let vocab = Vocab::table3();
        let expected = vocab.encode(&format!("{verb} {noun}")).unwrap();
        // Slot 0 is before the verb, 1 between, 2 after the noun.
        let mut slots: [Vec<&str>; 3] = Default::default();
        for (slot, word) in &extra {
            slots[*slot].push(word);
        }
        let text = format!("{} {verb} {} {noun} {}", slots[0].join(" "), slots[1].join(","), slots[2].join(" "));
        let enc = vocab.encode(&text).unwrap();
        prop_assert_eq!((&enc.verb(), &enc.noun()), (&expected.verb(), &expected.noun()));
        let ignored: Vec<&str> = slots.iter().flatten().copied().collect();
        prop_assert_eq!(enc.ignored, ignored);
        prop_assert_eq!(vocab.encode_strict(&text).is_err(), !extra.is_empty());
    }

    #[test]
    fn canonical_toml_round_trips(
        verbs in prop::collection::btree_map("[a-z]{1,6}( [a-z]{1,6})?", 0u32..=1000, 1..8),
        nouns in prop::collection::btree_map("[a-z]{1,6}", 0u32..=1000, 1..8),
    ) {
        // Distinct values and phrases are validation rules; keep inputs valid.
        let mut used_values = std::collections::HashSet::new();
        let verbs: Vec<_> = verbs.into_iter().filter(|(_, v)| used_values.insert(*v)).collect();
        used_values.clear();
        let nouns: Vec<_> = nouns
            .into_iter()
            .filter(|(p, v)| !verbs.iter().any(|(q, _)| q == p) && used_values.insert(*v))
            .collect();
        prop_assume!(!nouns.is_empty());
        let table = |entries: &[(String, u32)]| -> String {
            entries.iter().map(|(p, v)| format!("\"{p}\" = {}\n", f64::from(*v) / 1000.0)).collect()
        };
        let text = format!("name = \"p\"\n[verbs]\n{}[nouns]\n{}", table(&verbs), table(&nouns));
        let vocab = Vocab::from_toml_str(&text, "p.toml").unwrap();
        let canonical = vocab.to_toml_string();
        prop_assert_eq!(Vocab::from_toml_str(&canonical, "p.toml").unwrap(), vocab);
    }
}
