//! Validation of the file as a whole: TOML syntax, fields, range and values.
//! Phrase and alias rules are in `phrases.rs`.
#![allow(clippy::unwrap_used)]

use crate::common::{HEAD, at, err, vocab};
use mtdata_vocab::{Error, Vocab};

#[test]
fn minimal_file_is_valid_and_keeps_order() {
    let v = Vocab::from_toml_str(&vocab(""), "v.toml").unwrap();
    let verbs: Vec<&str> = v.verbs().iter().map(|e| e.phrase.as_str()).collect();
    assert_eq!(verbs, ["lift", "grasp"]);
    assert_eq!(v.source(), "v.toml");
    assert_eq!(v.range(), 0.0..=1.0);
}

#[test]
fn malformed_toml_reports_line_and_column() {
    let e = err("name = \"t\"\n[verbs]\nlift = \n");
    let Error::Syntax { at: loc, .. } = &e else {
        panic!("{e:?}")
    };
    assert_eq!(loc, &at(3, 8));
    assert!(
        e.to_string()
            .starts_with("v.toml:3:8: invalid vocabulary file: "),
        "{e}"
    );
    assert!(e.to_string().ends_with("found `lift =`"), "{e}");
}

#[test]
fn wrong_type_reports_the_value() {
    let e = err(&vocab("cup = \"high\"\n"));
    let Error::Syntax {
        at: loc, message, ..
    } = &e
    else {
        panic!("{e:?}")
    };
    assert_eq!(loc, &at(8, 7));
    assert!(
        message.contains("f64") || message.contains("float"),
        "{message}"
    );
}

#[test]
fn unknown_table_is_rejected() {
    let e = err(&vocab("[verb]\npush = 0.4\n"));
    let Error::Syntax {
        at: loc, message, ..
    } = &e
    else {
        panic!("{e:?}")
    };
    assert_eq!(loc.line, 8);
    assert!(message.contains("verb"), "{message}");
}

#[test]
fn exact_duplicate_key_is_a_syntax_error() {
    let e = err(&vocab("ball = 0.3\n"));
    let Error::Syntax { at: loc, .. } = &e else {
        panic!("{e:?}")
    };
    assert_eq!(loc.line, 8);
}

#[test]
fn missing_name() {
    let e = err("[verbs]\nlift = 0.8\n[nouns]\nball = 0.2\n");
    assert!(
        matches!(&e, Error::Syntax { message, .. } if message.contains("name")),
        "{e}"
    );
}

#[test]
fn duplicate_value_within_a_table() {
    let e = err(&vocab("cup = 0.2\n"));
    assert_eq!(
        e.to_string(),
        r#"v.toml:8:7: noun "cup" has value 0.2, the same as noun "ball"; values must differ within the nouns"#
    );
    // Verbs and nouns are separate inputs, so they may share values.
    assert!(Vocab::from_toml_str(&vocab("cup = 0.8\n"), "v.toml").is_ok());
}

#[test]
fn value_outside_range() {
    let e = err(&vocab("cup = 1.5\n"));
    assert_eq!(
        e.to_string(),
        r#"v.toml:8:7: noun "cup" has value 1.5, outside the allowed range [0, 1]; change the value or `range`"#
    );
    assert!(matches!(
        err(&vocab("cup = -0.1\n")),
        Error::OutOfRange { .. }
    ));
    let widened = format!(
        "{}range = [-1.0, 2.0]\n{}",
        HEAD,
        &vocab("cup = 1.5\n")[HEAD.len()..]
    );
    assert!(Vocab::from_toml_str(&widened, "v.toml").is_ok());
    // Bounds are inclusive and integers are accepted as numbers.
    assert!(Vocab::from_toml_str(&vocab("cup = 1\n"), "v.toml").is_ok());
}

#[test]
fn value_not_finite() {
    for bad in ["nan", "inf", "-inf"] {
        let e = err(&vocab(&format!("cup = {bad}\n")));
        assert!(
            matches!(&e, Error::NotFinite { phrase, .. } if phrase == "cup"),
            "{e:?}"
        );
        assert!(e.to_string().contains("not a finite number"), "{e}");
    }
}

#[test]
fn bad_range() {
    for range in ["[1.0, 0.0]", "[0.5, 0.5]", "[0.0, nan]"] {
        let e = err(&format!(
            "name = \"t\"\nrange = {range}\n[verbs]\nlift = 0.8\n[nouns]\nball = 0.2\n"
        ));
        assert!(
            matches!(&e, Error::BadRange { at: loc, .. } if loc.line == 2),
            "{e:?}"
        );
    }
    let e =
        err("name = \"t\"\nrange = [0.0, 1.0, 2.0]\n[verbs]\nlift = 0.8\n[nouns]\nball = 0.2\n");
    assert_eq!(
        e.to_string(),
        "v.toml:2:9: range [0, 1, 2] must be two finite numbers, the first smaller, e.g. range = [0.0, 1.0]"
    );
    let e = err("name = \"t\"\nrange = \"wide\"\n[verbs]\nlift = 0.8\n[nouns]\nball = 0.2\n");
    assert!(
        matches!(&e, Error::Syntax { at: loc, .. } if loc.line == 2),
        "{e:?}"
    );
}

#[test]
fn empty_tables() {
    let e = err("name = \"t\"\n[nouns]\nball = 0.2\n");
    assert!(matches!(
        e,
        Error::EmptyTable { ref slot, .. } if slot == "verb"
    ));
    let e = err("name = \"t\"\n[verbs]\nlift = 0.8\n[nouns]\n");
    assert_eq!(
        e.to_string(),
        "v.toml: no nouns defined; add a [nouns] table with at least one entry, e.g. `ball = 0.2`"
    );
}
