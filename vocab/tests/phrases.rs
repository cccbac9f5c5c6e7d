//! Validation rules for phrases: duplicates after normalising, stopwords,
//! and the `[aliases]` table.
#![allow(clippy::unwrap_used)]

use crate::common::{HEAD, err, vocab};
use mtdata_vocab::Error;

#[test]
fn duplicate_phrase_after_normalising() {
    let e = err(&format!(
        "{HEAD}[verbs]\nlift = 0.8\n\"Lift\" = 0.7\n[nouns]\nball = 0.2\n"
    ));
    assert!(
        matches!(
            &e,
            Error::DuplicatePhrase {
                slot,
                first_slot,
                first_line: 4,
                ..
            } if slot == "verb" && first_slot == "verb"
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        r#"v.toml:5:1: verb "lift" is already defined as a verb at line 4; each phrase may appear only once across all slots"#
    );
    let e = err(&format!(
        "{HEAD}[verbs]\n\"slide left\" = 0.0\n\"slide  LEFT\" = 0.1\n[nouns]\nball = 0.2\n"
    ));
    assert!(
        matches!(&e, Error::DuplicatePhrase { phrase, .. } if phrase == "slide left"),
        "{e:?}"
    );
}

#[test]
fn duplicate_phrase_across_tables() {
    let e = err(&vocab("lift = 0.5\n"));
    assert!(
        matches!(
            &e,
            Error::DuplicatePhrase {
                slot,
                first_slot,
                ..
            } if slot == "noun" && first_slot == "verb"
        ),
        "{e:?}"
    );
    assert_eq!(
        e.to_string().split(':').take(3).collect::<Vec<_>>(),
        ["v.toml", "8", "1"]
    );
}

#[test]
fn phrase_without_words() {
    let e = err(&vocab("\"?!\" = 0.3\n"));
    assert!(
        matches!(&e, Error::EmptyPhrase { what, raw, .. } if what == "noun" && raw == "?!"),
        "{e:?}"
    );
}

#[test]
fn stopwords_must_be_single_words_and_absent_from_phrases() {
    let e =
        err("name = \"t\"\nstopwords = [\"the end\"]\n[verbs]\nlift = 0.8\n[nouns]\nball = 0.2\n");
    assert!(
        matches!(&e, Error::MultiWordStopword { at: loc, .. } if loc.line == 2),
        "{e:?}"
    );
    let e = err("name = \"t\"\nstopwords = [\"\"]\n[verbs]\nlift = 0.8\n[nouns]\nball = 0.2\n");
    assert!(
        matches!(
            &e,
            Error::EmptyPhrase { what, .. } if what == "stopword"
        ),
        "{e:?}"
    );
    let e = err(&format!(
        "{HEAD}[verbs]\n\"go to\" = 0.8\n[nouns]\nball = 0.2\n"
    ));
    assert_eq!(
        e.to_string(),
        r#"v.toml:4:1: verb "go to" contains the stopword "to", which is removed from transcripts before matching; rephrase it or remove "to" from stopwords"#
    );
    let e = err(&vocab("[aliases]\n\"the ball\" = \"ball\"\n"));
    assert!(
        matches!(&e, Error::StopwordInPhrase { what, word, .. } if what == "alias" && word == "the"),
        "{e:?}"
    );
}

#[test]
fn alias_colliding_with_a_phrase() {
    let e = err(&vocab("[aliases]\nLift = \"grasp\"\n"));
    assert_eq!(
        e.to_string(),
        r#"v.toml:9:1: alias "lift" is already a verb; remove the alias"#
    );
    assert!(matches!(
        err(&vocab("[aliases]\nball = \"ball\"\n")),
        Error::AliasIsPhrase { slot, .. } if slot == "noun"
    ));
}

#[test]
fn duplicate_alias_after_normalising() {
    let e = err(&vocab("[aliases]\ngrab = \"grasp\"\n\"GRAB\" = \"lift\"\n"));
    assert!(
        matches!(&e, Error::DuplicateAlias { first_line: 9, at: loc, .. } if loc.line == 10),
        "{e:?}"
    );
}

#[test]
fn alias_to_unknown_entry() {
    let e = err(&vocab("[aliases]\nraise = \"lfit\"\n"));
    assert!(
        matches!(&e, Error::UnknownAliasTarget { closest, .. } if closest == &["lift"]),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        r#"v.toml:9:9: alias "raise" points at "lfit", which is not a verb or noun (closest: lift)"#
    );
    let e = err(&vocab("[aliases]\nraise = \"elevate\"\n"));
    assert!(e.to_string().ends_with("(closest: none)"), "{e}");
}

#[test]
fn alias_to_alias() {
    let e = err(&vocab("[aliases]\nhoist = \"raise\"\nraise = \"lift\"\n"));
    assert_eq!(
        e.to_string(),
        r#"v.toml:9:9: alias "hoist" points at "raise", which is itself an alias; point it at "lift" instead"#
    );
}
