//! Loading vocabulary files from disk and writing canonical TOML.
#![allow(clippy::unwrap_used)]

use crate::common::{HEAD, vocab};
use mtdata_vocab::{Error, Vocab};

#[test]
fn load_names_the_file() {
    let dir = std::env::temp_dir().join(format!("mtdata-vocab-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "name = \"t\"\n[verbs]\nlift = 2.0\n[nouns]\nball = 0.2\n",
    )
    .unwrap();
    let e = Vocab::load(&path).unwrap_err();
    assert!(
        e.to_string()
            .starts_with(&format!("{}:3:8: verb \"lift\"", path.display())),
        "{e}"
    );
    let good = dir.join("good.toml");
    std::fs::write(&good, vocab("")).unwrap();
    assert_eq!(
        Vocab::load(&good).unwrap().source(),
        good.display().to_string()
    );
    let missing = dir.join("missing.toml");
    let e = Vocab::load(&missing).unwrap_err();
    assert!(matches!(e, Error::Io { .. }));
    assert!(e.to_string().starts_with(&format!(
        "cannot read vocabulary file {}",
        missing.display()
    )));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn canonical_toml_round_trips() {
    let table3 = Vocab::table3();
    let text = table3.to_toml_string();
    let again = Vocab::from_toml_str(&text, mtdata_vocab::TABLE3_SOURCE).unwrap();
    assert_eq!(again, table3);
    assert_eq!(again.to_toml_string(), text);
    assert!(
        text.starts_with("name = \"table3\"\nrange = [0.0, 1.0]\nstopwords = [\"the\", "),
        "{text}"
    );
    assert!(
        text.contains("\n[verbs]\n\"slide left\" = 0.0\n\"slide right\" = 0.1\ntouch = 0.2\n"),
        "{text}"
    );
    assert!(
        text.contains("\n[aliases]\n\"reach for\" = \"reach\"\n"),
        "{text}"
    );

    let messy = format!(
        "{HEAD}[verbs]\n\"Slide   Left\" = 0.0\n[nouns]\n\"Écran\" = 0.5\n[aliases]\n\"a \\\"q\\\"\" = \"écran\"\n"
    );
    let v = Vocab::from_toml_str(&messy, "m.toml").unwrap();
    let text = v.to_toml_string();
    assert!(text.contains("\"slide left\" = 0.0"), "{text}");
    assert_eq!(Vocab::from_toml_str(&text, "m.toml").unwrap(), v);
}

#[test]
fn shipped_file_loads_and_matches_the_embedded_copy() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/vocab/table3.toml");
    let loaded = Vocab::load(&path).unwrap();
    let embedded = Vocab::table3();
    assert_eq!(loaded.source(), path.display().to_string());
    assert_eq!(loaded.to_toml_string(), embedded.to_toml_string());
    assert!(Vocab::from_toml_str(include_str!("../../data/vocab/table3.toml"), "x").is_ok());
}
