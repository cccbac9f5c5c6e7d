//! Vocabs of named slots (`[slots.<name>]`): slot order is file order,
//! every slot is encoded, decoded and edited, encoders make one part per
//! slot, and a broken slot table is refused with its line.
#![allow(clippy::unwrap_used)]

use mtdata_vocab::edit::{Edit, apply};
use mtdata_vocab::encoder::{EmbeddingEncoder, Encoder, EncoderChoice, from_record};
use mtdata_vocab::{CommandProblem, Error, Vocab};

/// Slots on purpose not in alphabetical order: the file's order must win.
const PRAE: &str = r#"# three slots
name = "prae"
stopwords = ["the"]

[slots.verb]
lift = 0.0
push = 0.5
"turn over" = 1.0

# the colour is seen, not felt
[slots.colour]
red = 0.0
blue = 1.0

[slots.manner]
slowly = 0.0
fast = 1.0

[aliases]
scarlet = "red"
quickly = "fast"
"#;

fn prae() -> Vocab {
    Vocab::from_toml_str(PRAE, "prae.toml").unwrap()
}

fn err(text: &str) -> Error {
    Vocab::from_toml_str(text, "v.toml").unwrap_err()
}

#[test]
fn slots_come_in_file_order_and_encode_one_value_each() {
    let vocab = prae();
    assert_eq!(vocab.slot_names(), ["verb", "colour", "manner"]);
    assert!(!vocab.is_verb_noun());
    let enc = vocab.encode("Quickly turn over the scarlet").unwrap();
    assert_eq!(enc.phrases(), ["turn over", "red", "fast"]);
    assert_eq!(enc.values(), [1.0, 0.0, 1.0]);
    let (slot, entry) = vocab.lookup("scarlet").unwrap();
    assert_eq!((slot, entry.phrase.as_str()), ("colour", "red"));
}

#[test]
fn a_missing_or_doubled_slot_is_named() {
    let vocab = prae();
    let e = vocab.encode("lift the red").unwrap_err();
    assert!(
        matches!(&e, Error::Command { problems, .. } if problems == &[CommandProblem::Missing("manner".into())]),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        r#"no manner in "lift the red": found verb "lift", colour "red""#
    );
    let e = vocab.encode("lift red blue fast").unwrap_err();
    assert_eq!(
        e.to_string(),
        r#"more than one colour in "lift red blue fast": found verb "lift", colours "red", "blue", manner "fast""#
    );
    let e = vocab.encode("hello").unwrap_err();
    assert!(
        e.to_string()
            .contains("found no verb, colour or manner; unknown word"),
        "{e}"
    );
}

#[test]
fn the_canonical_text_round_trips_in_the_same_form() {
    let vocab = prae();
    let text = vocab.to_toml_string();
    assert!(
        text.contains("[slots.verb]\n") && !text.contains("[verbs]"),
        "{text}"
    );
    let back = Vocab::from_toml_str(&text, "prae.toml").unwrap();
    assert_eq!(back, vocab);
    // Table III keeps its own form.
    let table3 = Vocab::table3().to_toml_string();
    assert!(table3.contains("[verbs]\n") && !table3.contains("[slots."));
}

#[test]
fn decoding_takes_one_value_per_slot() {
    let vocab = prae();
    let d = vocab.decode_values(&[0.45, 0.9, 0.2]).unwrap();
    assert_eq!(d.phrases(), ["push", "blue", "slowly"]);
    assert_eq!(d.command(), "push blue slowly");
    assert!(matches!(
        vocab.decode_values(&[0.4, 0.9]),
        Err(Error::DecodeWidth {
            expected: 3,
            found: 2
        })
    ));
    assert!(matches!(
        vocab.decode_values(&[0.4, f64::NAN, 0.0]),
        Err(Error::NotFiniteOutput { ref slot, .. }) if slot == "colour"
    ));
}

#[test]
fn encoders_make_one_part_per_slot_and_survive_their_record() {
    let vocab = prae();
    let table = EncoderChoice::Table.build(vocab.clone()).unwrap();
    assert_eq!(table.channel_names(), ["verb", "colour", "manner"]);
    assert_eq!(table.dims(), 3);

    let one_hot = EmbeddingEncoder::one_hot(vocab.clone()).unwrap();
    // The widest slot (three verbs) sets every part's width.
    assert_eq!(one_hot.dims(), 9);
    assert_eq!(one_hot.channel_names()[3], "colour.0");
    for text in [
        "lift red slowly",
        "turn over blue fast",
        "push scarlet quickly",
    ] {
        let (enc, values) = one_hot.encode(text, true).unwrap();
        let decoded = one_hot.decode(&values).unwrap();
        assert_eq!(decoded.phrases(), enc.phrases(), "{text}");
    }
    let record = one_hot.record();
    assert_eq!(record.more_slots.len(), 1, "the manner is slot 2");
    let json = serde_json::to_string(&record).unwrap();
    let rebuilt = from_record(vocab, &serde_json::from_str(&json).unwrap()).unwrap();
    let (_, values) = rebuilt.encode("push blue fast", true).unwrap();
    assert_eq!(
        rebuilt.decode(&values).unwrap().phrases(),
        ["push", "blue", "fast"]
    );
}

#[test]
fn edits_reach_every_slot_and_keep_the_comments() {
    let add = Edit::Add {
        slot: "manner".into(),
        phrase: "gently".into(),
        value: 0.5,
    };
    let edited = apply(PRAE, "prae.toml", &add).unwrap();
    assert_eq!(edited.summary, "added manner \"gently\" = 0.5");
    assert!(edited.text.contains("# the colour is seen, not felt"));
    assert_eq!(
        edited.vocab.encode("push red gently").unwrap().values(),
        [0.5, 0.0, 0.5]
    );
    let set = Edit::Set {
        phrase: "blue".into(),
        value: 0.0,
    };
    let e = apply(PRAE, "prae.toml", &set).unwrap_err();
    assert!(
        e.to_string()
            .contains("value 0 is already used by the colour \"red\""),
        "{e}"
    );
    let rename = Edit::Rename {
        from: "red".into(),
        to: "crimson".into(),
    };
    let edited = apply(PRAE, "prae.toml", &rename).unwrap();
    assert_eq!(edited.vocab.lookup("scarlet").unwrap().1.phrase, "crimson");
    let wrong = Edit::Add {
        slot: "noun".into(),
        phrase: "box".into(),
        value: 0.5,
    };
    let e = apply(PRAE, "prae.toml", &wrong).unwrap_err();
    assert!(
        e.to_string()
            .contains("has no slot \"noun\"; its slots are verb, colour, manner"),
        "{e}"
    );
}

#[test]
fn broken_slot_tables_are_refused_with_their_line() {
    let e = err("name = \"t\"\n[verbs]\nlift = 0.8\n[slots.colour]\nred = 0.1\n");
    assert!(matches!(e, Error::BadSlots { .. }), "{e:?}");
    assert!(
        e.to_string().starts_with("v.toml:2:") && e.to_string().contains("both [slots.*]"),
        "{e}"
    );
    let e = err("name = \"t\"\n[slots.Colour]\nred = 0.1\n");
    assert!(
        e.to_string().starts_with("v.toml:2:") && e.to_string().contains("cannot name a column"),
        "{e}"
    );
    let e = err("name = \"t\"\n[slots.verb]\nlift = 0.8\n[slots.colour]\n");
    assert_eq!(
        e.to_string(),
        "v.toml: no colours defined; add a [slots.colour] table with at least one entry, e.g. `word = 0.5`"
    );
    let e = err("name = \"t\"\n[slots.verb]\nred = 0.8\n[slots.colour]\nred = 0.1\n");
    assert_eq!(
        e.to_string(),
        r#"v.toml:5:1: colour "red" is already defined as a verb at line 3; each phrase may appear only once across all slots"#
    );
    let e = err("name = \"t\"\n[slots.verb]\nlift = 0.8\npush = 0.8\n");
    assert!(
        e.to_string()
            .contains("values must differ within the verbs"),
        "{e}"
    );
}
