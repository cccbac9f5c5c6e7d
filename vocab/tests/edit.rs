//! Editing vocabulary files: comments and order survive, refused edits leave
//! the file byte-identical.
#![allow(clippy::unwrap_used)]

use std::fs;
use std::path::{Path, PathBuf};

use mtdata_vocab::edit::{Edit, apply, edit_file};
use mtdata_vocab::{Error, Kind, Vocab};

const TABLE3: &str = include_str!("../../data/vocab/table3.toml");

fn copy_of_table3(dir: &Path) -> PathBuf {
    let path = dir.join("v.toml");
    fs::write(&path, TABLE3).unwrap();
    path
}

fn comments(text: &str) -> Vec<&str> {
    text.lines()
        .filter(|l| l.trim_start().starts_with('#'))
        .collect()
}

fn add(kind: Kind, phrase: &str, value: f64) -> Edit {
    Edit::Add {
        slot: kind.to_string(),
        phrase: phrase.to_owned(),
        value,
    }
}

#[test]
fn add_appends_to_its_table_and_keeps_every_comment() {
    let edited = apply(TABLE3, "v.toml", &add(Kind::Noun, "box", 0.9)).unwrap();
    assert_eq!(comments(&edited.text), comments(TABLE3));
    let lines: Vec<&str> = edited.text.lines().collect();
    let spiky = lines.iter().position(|l| *l == "spiky = 0.8").unwrap();
    assert_eq!(lines[spiky + 1], "box = 0.9");
    assert_eq!(
        edited
            .vocab
            .encode("front,blue,box,grasp")
            .unwrap()
            .values()[1],
        0.9
    );
    assert_eq!(edited.summary, "added noun \"box\" = 0.9");
    // Only the one line is new.
    assert_eq!(lines.len(), TABLE3.lines().count() + 1);
}

#[test]
fn add_quotes_multi_word_phrases() {
    let edited = apply(TABLE3, "v.toml", &add(Kind::Verb, "Pick  Up", 0.9)).unwrap();
    assert!(
        edited.text.contains("\"pick up\" = 0.9\n"),
        "{}",
        edited.text
    );
    assert_eq!(
        edited.vocab.encode("pick up the cup").unwrap().values()[0],
        0.9
    );
}

#[test]
fn set_keeps_the_comment_beside_the_value() {
    let text = "name = \"t\"\n[verbs]\nlift = 0.8 # raise it\n[nouns]\nball = 0.2\n";
    let edit = Edit::Set {
        phrase: "LIFT".to_owned(),
        value: 0.5,
    };
    let edited = apply(text, "t.toml", &edit).unwrap();
    assert_eq!(
        edited.text,
        "name = \"t\"\n[verbs]\nlift = 0.5 # raise it\n[nouns]\nball = 0.2\n"
    );
    assert_eq!(edited.summary, "set verb \"lift\" from 0.8 to 0.5");
}

#[test]
fn rename_keeps_the_place_and_moves_the_aliases() {
    let edit = Edit::Rename {
        from: "grasp".to_owned(),
        to: "grab hold".to_owned(),
    };
    let edited = apply(TABLE3, "v.toml", &edit).unwrap();
    let lines: Vec<&str> = edited.text.lines().collect();
    let point = lines.iter().position(|l| *l == "point = 0.6").unwrap();
    assert_eq!(lines[point + 1], "\"grab hold\" = 0.7");
    assert!(edited.text.contains("grab = \"grab hold\"\n"));
    assert!(edited.text.contains("take = \"grab hold\"\n"));
    assert_eq!(comments(&edited.text), comments(TABLE3));
    let enc = edited.vocab.encode("take the cup").unwrap();
    assert_eq!((enc.verb(), enc.values()[0]), ("grab hold", 0.7));
}

#[test]
fn rename_keeps_the_comment_above_a_key() {
    let text =
        "name = \"t\"\n[verbs]\n# the paper's verb\nlift = 0.8\ngrasp = 0.7\n[nouns]\nball = 0.2\n";
    let edit = Edit::Rename {
        from: "lift".to_owned(),
        to: "raise".to_owned(),
    };
    let edited = apply(text, "t.toml", &edit).unwrap();
    assert_eq!(
        edited.text,
        "name = \"t\"\n[verbs]\n# the paper's verb\nraise = 0.8\ngrasp = 0.7\n[nouns]\nball = 0.2\n"
    );
}

#[test]
fn remove_takes_the_entrys_aliases_along() {
    let edit = Edit::Remove {
        phrase: "ball".to_owned(),
    };
    let edited = apply(TABLE3, "v.toml", &edit).unwrap();
    assert_eq!(
        edited.summary,
        "removed noun \"ball\" (0.2) and its alias \"balls\""
    );
    assert!(edited.vocab.lookup("ball").is_none());
    assert!(edited.vocab.lookup("balls").is_none());
    assert!(edited.vocab.lookup("spiky ball").is_some());
}

#[test]
fn remove_an_alias_only() {
    let edit = Edit::Remove {
        phrase: "grab".to_owned(),
    };
    let edited = apply(TABLE3, "v.toml", &edit).unwrap();
    assert!(edited.vocab.lookup("grab").is_none());
    assert!(edited.vocab.lookup("grip").is_some());
    assert_eq!(TABLE3.lines().count() - 1, edited.text.lines().count());
}

#[test]
fn alias_creates_the_aliases_table_when_missing() {
    let text = "name = \"t\"\n[verbs]\nlift = 0.8\n[nouns]\nball = 0.2\n";
    let edit = Edit::Alias {
        alias: "Raise".to_owned(),
        target: "lift".to_owned(),
    };
    let edited = apply(text, "t.toml", &edit).unwrap();
    assert!(
        edited.text.ends_with("[aliases]\nraise = \"lift\"\n"),
        "{}",
        edited.text
    );
    assert_eq!(
        edited.vocab.encode("raise the ball").unwrap().values()[0],
        0.8
    );
}

fn refusal(edit: Edit) -> String {
    let dir = tempfile::tempdir().unwrap();
    let path = copy_of_table3(dir.path());
    let err = edit_file(&path, &edit).unwrap_err();
    assert!(matches!(err, Error::Refused { .. }), "{err:?}");
    // Byte-identical, and no temporary file left behind.
    assert_eq!(fs::read(&path).unwrap(), TABLE3.as_bytes());
    assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
    err.to_string()
}

#[test]
fn refused_edits_leave_the_file_byte_identical() {
    let cases = [
        (
            add(Kind::Noun, "cup", 0.95),
            "cannot add noun \"cup\" = 0.95: \"cup\" is already a noun (value 0.6); use `set` to change its value",
        ),
        (
            add(Kind::Noun, "cups", 0.95),
            "\"cups\" is already an alias of the noun \"cup\"",
        ),
        (
            add(Kind::Noun, "box", 0.7),
            "value 0.7 is already used by the noun \"cubes\"; values must differ within the nouns",
        ),
        (
            add(Kind::Noun, "box", 1.5),
            "1.5 is outside this vocabulary's range [0, 1]",
        ),
        (
            add(Kind::Noun, "the box", 0.9),
            "\"the box\" contains the stopword \"the\"",
        ),
        (add(Kind::Verb, "...", 0.9), "has no words"),
        (
            Edit::Set {
                phrase: "grab".to_owned(),
                value: 0.9,
            },
            "\"grab\" is an alias of the verb \"grasp\"; use \"grasp\" instead",
        ),
        (
            Edit::Set {
                phrase: "lfit".to_owned(),
                value: 0.9,
            },
            "\"lfit\" is not a verb, noun or alias of this vocabulary (closest: slide left, lift)",
        ),
        (
            Edit::Set {
                phrase: "lift".to_owned(),
                value: 0.7,
            },
            "value 0.7 is already used by the verb \"grasp\"",
        ),
        (
            Edit::Alias {
                alias: "grip".to_owned(),
                target: "grasp".to_owned(),
            },
            "\"grip\" is already an alias of the verb \"grasp\"",
        ),
        (
            Edit::Alias {
                alias: "seize".to_owned(),
                target: "grab".to_owned(),
            },
            "\"grab\" is an alias of the verb \"grasp\"; use \"grasp\" instead",
        ),
        (
            Edit::Rename {
                from: "lift".to_owned(),
                to: "push".to_owned(),
            },
            "\"push\" is already a verb",
        ),
        (
            Edit::Remove {
                phrase: "fly".to_owned(),
            },
            "\"fly\" is not a verb, noun or alias",
        ),
    ];
    for (edit, expected) in cases {
        let message = refusal(edit);
        assert!(message.contains(expected), "{message}");
        assert!(message.contains("v.toml"), "{message}");
    }
}

#[test]
fn the_last_verb_cannot_be_removed() {
    let text = "name = \"t\"\n[verbs]\nlift = 0.8\n[nouns]\nball = 0.2\n";
    let edit = Edit::Remove {
        phrase: "lift".to_owned(),
    };
    let err = apply(text, "t.toml", &edit).unwrap_err();
    assert!(err.to_string().contains("the only verb"), "{err}");
}

#[test]
fn an_invalid_file_is_reported_before_editing() {
    let text = "name = \"t\"\n[verbs]\nlift = 0.8\n[nouns]\nball = 0.2\ncup = 0.2\n";
    let err = apply(text, "t.toml", &add(Kind::Noun, "box", 0.9)).unwrap_err();
    assert!(matches!(err, Error::DuplicateValue { .. }), "{err}");
    assert!(err.to_string().starts_with("t.toml:6:"), "{err}");
}

#[test]
fn accepted_edit_is_written_and_loads() {
    let dir = tempfile::tempdir().unwrap();
    let path = copy_of_table3(dir.path());
    edit_file(&path, &add(Kind::Noun, "box", 0.9)).unwrap();
    let vocab = Vocab::load(&path).unwrap();
    assert_eq!(vocab.lookup("box").unwrap().1.value, 0.9);
    assert_eq!(fs::read_dir(dir.path()).unwrap().count(), 1);
}

#[cfg(unix)]
#[test]
fn permissions_survive_an_edit() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    let path = copy_of_table3(dir.path());
    fs::set_permissions(&path, fs::Permissions::from_mode(0o644)).unwrap();
    edit_file(&path, &add(Kind::Noun, "box", 0.9)).unwrap();
    let mode = fs::metadata(&path).unwrap().permissions().mode() & 0o777;
    assert_eq!(mode, 0o644);
}

#[test]
fn decode_finds_the_nearest_entries() {
    let vocab = Vocab::table3();
    let decoded = vocab.decode(0.71, 0.19).unwrap();
    assert_eq!(decoded.words(), "grasp ball");
    assert_eq!(decoded.slots[0].candidates[1].phrase, "lift");
    assert!((decoded.slots[1].candidates[0].distance - 0.01).abs() < 1e-12);
    assert!(vocab.decode(f64::NAN, 0.2).is_err());
    // Every entry decodes to itself.
    for verb in vocab.verbs() {
        for noun in vocab.nouns() {
            let d = vocab.decode(verb.value, noun.value).unwrap();
            assert_eq!(d.words(), format!("{} {}", verb.phrase, noun.phrase));
            assert_eq!((d.verb().distance, d.noun().distance), (0.0, 0.0));
        }
    }
}
