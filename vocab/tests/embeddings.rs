//! Embedding readers against files gensim writes (`tests/py/make_embeddings.py`,
//! run at test time), and against those files broken in the ways downloads
//! and hand edits break them.
#![allow(clippy::unwrap_used)]

use std::collections::HashMap;
use std::io::Cursor;
use std::process::Command;
use std::sync::OnceLock;

use mtdata_vocab::embed::{Cut, EmbeddingError, EmbeddingFormat, Embeddings};
use mtdata_vocab::{Kind, Vocab};
use proptest::prelude::*;

use EmbeddingFormat::{GloveText, Word2VecBinary, Word2VecText};

const DIM: usize = 8;

/// The script's files, read into memory, and its vectors in file order.
struct Fixtures {
    txt: Vec<u8>,
    bin: Vec<u8>,
    c_bin: Vec<u8>,
    glove: Vec<u8>,
    vectors: Vec<(String, Vec<f32>)>,
}

/// Runs the generator once; a failure fails the test with Python's stderr.
fn fixtures() -> &'static Fixtures {
    static FIXTURES: OnceLock<Fixtures> = OnceLock::new();
    FIXTURES.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let script = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../tests/py/make_embeddings.py"
        );
        let out = Command::new("python3")
            .arg(script)
            .arg(dir.path())
            .output()
            .unwrap_or_else(|e| panic!("cannot run python3 {script}: {e}"));
        assert!(
            out.status.success(),
            "{script} failed ({}):\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        let read = |name: &str| std::fs::read(dir.path().join(name)).unwrap();
        let json = String::from_utf8(read("vectors.json")).unwrap();
        Fixtures {
            txt: read("w2v.txt"),
            bin: read("w2v.bin"),
            c_bin: read("w2v_c.bin"),
            glove: read("glove.txt"),
            vectors: parse_vectors_json(&json),
        }
    })
}

/// Parses `{"word": [1.5, -2.0], ...}` as `json.dumps` writes it (the crate
/// has no JSON dependency). Values are f32 written as f64, so `as f32` is exact.
fn parse_vectors_json(json: &str) -> Vec<(String, Vec<f32>)> {
    let body = json
        .trim()
        .strip_prefix('{')
        .unwrap()
        .strip_suffix('}')
        .unwrap();
    body.split("], ")
        .map(|item| {
            let (key, values) = item.split_once(": [").unwrap();
            let key = key
                .trim()
                .strip_prefix('"')
                .unwrap()
                .strip_suffix('"')
                .unwrap();
            assert!(!key.contains('\\'), "escapes not supported: {key}");
            let values = values.trim_end_matches(']').split(", ");
            let values = values.map(|v| v.parse::<f64>().unwrap() as f32).collect();
            (key.to_owned(), values)
        })
        .collect()
}

fn all(_: &str) -> bool {
    true
}

fn read(bytes: &[u8], format: EmbeddingFormat, source: &str) -> Result<Embeddings, EmbeddingError> {
    Embeddings::from_reader(Cursor::new(bytes), format, source, &all)
}

fn err(bytes: &[u8], format: EmbeddingFormat, source: &str) -> EmbeddingError {
    read(bytes, format, source).unwrap_err()
}

/// The vector `get(word)` must return: the lowercase casing's if the file
/// has one, else the first casing's (derived from vectors.json, not the reader).
fn expected(word: &str) -> &'static [f32] {
    let vectors = &fixtures().vectors;
    let lower = word.to_lowercase();
    let exact = vectors.iter().find(|(w, _)| *w == lower);
    let first = vectors.iter().find(|(w, _)| w.to_lowercase() == lower);
    &exact.or(first).unwrap().1
}

fn assert_all_read(e: &Embeddings, tolerance: f32) {
    let words = &fixtures().vectors;
    assert_eq!((e.dim(), e.words_in_file()), (DIM, words.len()));
    let distinct: std::collections::HashSet<String> =
        words.iter().map(|(w, _)| w.to_lowercase()).collect();
    assert_eq!(e.len(), distinct.len());
    for (word, _) in words {
        let got = e.get(word).unwrap();
        for (g, x) in got.iter().zip(expected(word)) {
            assert!((g - x).abs() <= tolerance * x.abs(), "{word}: {got:?}");
        }
        assert_eq!(got.len(), DIM);
    }
}

#[test]
fn gensim_files_read_back() {
    let f = fixtures();
    assert_all_read(&read(&f.bin, Word2VecBinary, "w2v.bin").unwrap(), 0.0);
    assert_all_read(&read(&f.c_bin, Word2VecBinary, "w2v_c.bin").unwrap(), 0.0);
    assert_all_read(&read(&f.txt, Word2VecText, "w2v.txt").unwrap(), 1e-6);
    assert_all_read(&read(&f.glove, GloveText, "glove.txt").unwrap(), 1e-6);
    // The C layout without only its final newline is still complete.
    let c = &f.c_bin[..f.c_bin.len() - 1];
    assert_all_read(&read(c, Word2VecBinary, "w2v_c.bin").unwrap(), 0.0);
}

#[test]
fn read_from_paths() {
    let f = fixtures();
    let dir = tempfile::tempdir().unwrap();
    for (name, bytes, format) in [
        ("w2v.txt", &f.txt, Word2VecText),
        ("w2v.bin", &f.bin, Word2VecBinary),
        ("glove.txt", &f.glove, GloveText),
    ] {
        let path = dir.path().join(name);
        std::fs::write(&path, bytes).unwrap();
        let e = Embeddings::read(&path, format, &all).unwrap();
        assert_eq!(
            (e.source(), e.format()),
            (path.display().to_string().as_str(), format)
        );
        std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
        let e = Embeddings::read(&path, format, &all).unwrap_err();
        assert!(
            e.to_string().starts_with(&path.display().to_string()),
            "{e}"
        );
    }
    let missing = dir.path().join("missing.bin");
    let e = Embeddings::read(&missing, Word2VecBinary, &all).unwrap_err();
    assert!(matches!(e, EmbeddingError::Io { .. }), "{e:?}");
    let shown = format!("cannot read embedding file {}: ", missing.display());
    assert!(e.to_string().starts_with(&shown), "{e}");
}

#[test]
fn detect_tells_text_from_binary() {
    let f = fixtures();
    let head = |b: &[u8]| EmbeddingFormat::detect_word2vec(&b[..b.len().min(4096)]).to_owned();
    assert_eq!(head(&f.bin), Word2VecBinary);
    assert_eq!(head(&f.c_bin), Word2VecBinary);
    assert_eq!(head(&f.txt), Word2VecText);
    // A multi-byte character cut by the end of the head is still text.
    let cafe = "2 1\ncafé 1\n".as_bytes();
    assert_eq!(head(&cafe[..9]), Word2VecText);
    assert_eq!(head(b"3 8"), Word2VecText);
}

#[test]
fn keep_filters_but_counts_every_word() {
    let vocab = Vocab::table3();
    let mut wanted: Vec<String> = Vec::new();
    for kind in [Kind::Verb, Kind::Noun] {
        for entry in vocab.entries(kind) {
            let phrases = std::iter::once(&entry.phrase).chain(&entry.aliases);
            wanted.extend(phrases.flat_map(|p| p.split(' ').map(str::to_owned)));
        }
    }
    let asked = std::sync::Mutex::new(Vec::new());
    let keep = |w: &str| {
        asked.lock().unwrap().push(w.to_owned());
        wanted.iter().any(|x| x == w)
    };
    let f = fixtures();
    let e = Embeddings::from_reader(Cursor::new(&f.bin), Word2VecBinary, "w2v.bin", &keep).unwrap();
    assert_eq!(e.words_in_file(), f.vectors.len());
    // Every vocabulary word, once; "Ball" and "ball" share one entry.
    let mut distinct = wanted.clone();
    distinct.sort();
    distinct.dedup();
    assert_eq!(e.len(), distinct.len());
    for word in ["front", "blue", "red", "the", "box", "green"] {
        assert_eq!(e.get(word), None, "{word}");
    }
    assert_eq!(e.get("Ball"), Some(expected("ball")));
    assert!(asked.lock().unwrap().iter().all(|w| *w == w.to_lowercase()));
}

#[test]
fn casing_prefers_lowercase_else_first() {
    let f = fixtures();
    let by_word: HashMap<&str, &[f32]> = f
        .vectors
        .iter()
        .map(|(w, v)| (w.as_str(), v.as_slice()))
        .collect();
    // "Ball" comes first in the file, but "ball" is lowercase; "Green" beats "GREEN".
    for format in [
        (f.bin.as_slice(), Word2VecBinary),
        (&f.txt, Word2VecText),
        (&f.glove, GloveText),
    ] {
        let e = read(format.0, format.1, "f").unwrap();
        assert_eq!(e.get("BALL"), Some(by_word["ball"]));
        assert_ne!(e.get("ball"), Some(by_word["Ball"]));
        assert_eq!(e.get("green"), Some(by_word["Green"]));
        assert_eq!(e.get("GREEN"), Some(by_word["Green"]));
    }
}

/// Byte offset where vector `i` (0-based) starts in gensim's binary file.
fn record_start(i: usize) -> usize {
    let f = fixtures();
    let header = f.bin.iter().position(|&b| b == b'\n').unwrap() + 1;
    let start = header
        + f.vectors[..i]
            .iter()
            .map(|(w, _)| w.len() + 1 + 4 * DIM)
            .sum::<usize>();
    assert!(f.bin[start..].starts_with(f.vectors[i].0.as_bytes()));
    start
}

fn assert_truncated(e: &EmbeddingError, shown: &str, want: fn(&Cut) -> bool) {
    let EmbeddingError::Truncated { cut, .. } = e else {
        panic!("{e:?}")
    };
    assert!(want(cut), "{e:?}");
    let message = e.to_string();
    assert!(message.starts_with(shown), "{message}");
    assert!(message.contains("looks truncated"), "{message}");
}

#[test]
fn truncated_binary_names_offset_and_vector() {
    let f = fixtures();
    let n = f.vectors.len();
    let at = |len: usize| err(&f.bin[..len], Word2VecBinary, "w2v.bin");
    assert_truncated(&at(2), "w2v.bin:1:3: file ends inside the header", |c| {
        *c == Cut::Header
    });
    let s = record_start(0);
    assert_truncated(
        &at(s + 2),
        &format!("w2v.bin: byte offset {} (vector 1)", s + 2),
        |c| matches!(c, Cut::Word { .. }),
    );
    let mid = record_start(5) + "reach ".len() + 9;
    assert_truncated(
        &at(mid),
        &format!("w2v.bin: byte offset {mid} (vector 6)"),
        |c| {
            *c == Cut::Values {
                found: 9,
                needed: 32,
            }
        },
    );
    let between = record_start(7);
    let e = at(between);
    assert_truncated(
        &e,
        &format!("w2v.bin: byte offset {between} (vector 8)"),
        |c| *c == Cut::BetweenVectors,
    );
    assert!(e.to_string().contains(&format!(
        "; 7 of the {n} vectors the header announces are complete;"
    )));
    // gensim writes no newline after a vector: one byte less cuts the last value.
    let last = f.bin.len() - 1;
    assert_truncated(
        &at(last),
        &format!("w2v.bin: byte offset {last} (vector {n})"),
        |c| {
            *c == Cut::Values {
                found: 31,
                needed: 32,
            }
        },
    );
    let c_last = f.c_bin.len() - 2;
    let e = err(&f.c_bin[..c_last], Word2VecBinary, "w2v_c.bin");
    assert_truncated(
        &e,
        &format!("w2v_c.bin: byte offset {c_last} (vector {n})"),
        |c| matches!(c, Cut::Values { found: 31, .. }),
    );
}

/// `bytes` with its header line replaced.
fn with_header(bytes: &[u8], header: &str) -> Vec<u8> {
    let rest = &bytes[bytes.iter().position(|&b| b == b'\n').unwrap()..];
    [header.as_bytes(), rest].concat()
}

#[test]
fn header_count_and_dim_must_match_the_data() {
    let f = fixtures();
    let n = f.vectors.len();
    for (bytes, format, name) in [
        (&f.bin, Word2VecBinary, "w2v.bin"),
        (&f.txt, Word2VecText, "w2v.txt"),
    ] {
        let e = err(&with_header(bytes, &format!("{} 8", n + 1)), format, name);
        assert_truncated(&e, name, |c| *c == Cut::BetweenVectors);
        assert!(
            e.to_string()
                .contains(&format!("; {n} of the {} vectors the header", n + 1)),
            "{e}"
        );
        let e = err(&with_header(bytes, &format!("{} 8", n - 1)), format, name);
        let EmbeddingError::TooManyVectors { extra_bytes, .. } = e else {
            panic!("{e:?}")
        };
        assert!(extra_bytes > 0);
    }
    let e = err(
        &with_header(&f.bin, &format!("{} 8", n - 1)),
        Word2VecBinary,
        "w2v.bin",
    );
    let last = record_start(n - 1);
    let shown = format!(
        "w2v.bin: byte offset {last} (vector {n}): the header announces {} vectors",
        n - 1
    );
    assert!(e.to_string().starts_with(&shown), "{e}");
    assert!(
        e.to_string()
            .contains(&format!("{} more bytes", f.bin.len() - last)),
        "{e}"
    );
    let e = err(
        &with_header(&f.txt, &format!("{} 8", n - 1)),
        Word2VecText,
        "w2v.txt",
    );
    assert!(
        e.to_string().starts_with(&format!("w2v.txt:{}:1: ", n + 1)),
        "{e}"
    );
    // Wrong dim: text finds it on line 2; binary reads out of step until a word is garbage.
    let e = err(
        &with_header(&f.txt, &format!("{n} 7")),
        Word2VecText,
        "w2v.txt",
    );
    assert!(
        matches!(
            e,
            EmbeddingError::WrongWidth {
                expected: 7,
                found: 8,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("w2v.txt:2:1: \"Ball\" has 8 values"),
        "{e}"
    );
    for dim in [7, 9] {
        let e = err(
            &with_header(&f.bin, &format!("{n} {dim}")),
            Word2VecBinary,
            "w2v.bin",
        );
        assert!(e.to_string().starts_with("w2v.bin: byte offset "), "{e}");
    }
}

#[test]
fn bad_headers() {
    for (header, shown) in [
        ("forty 8", "forty 8"),
        ("40", "40"),
        ("40 8 3", "40 8 3"),
        ("0 8", "0 8"),
        ("-1 8", "-1 8"),
    ] {
        let e = err(
            format!("{header}\nball 1\n").as_bytes(),
            Word2VecText,
            "h.txt",
        );
        assert!(matches!(e, EmbeddingError::BadHeader { .. }), "{e:?}");
        let message = e.to_string();
        assert!(message.starts_with(&format!("h.txt:1:1: the word2vec header must be two positive integers `count dim` (e.g. `3000000 300`), found `{shown}`")), "{message}");
    }
    let e = err(b"40 0\n", Word2VecBinary, "h.bin");
    assert!(matches!(e, EmbeddingError::ZeroDim { .. }), "{e:?}");
    let e = err(b"40 1000000\n", Word2VecBinary, "h.bin");
    assert!(
        matches!(e, EmbeddingError::DimTooLarge { dim: 1_000_000, .. }),
        "{e:?}"
    );
    let e = err(&[b'7'; 300], Word2VecBinary, "h.bin");
    assert!(e.to_string().contains("no newline near the start"), "{e}");
    // GloVe read as word2vec, and the other way round.
    let f = fixtures();
    let e = err(&f.glove, Word2VecText, "glove.txt");
    assert!(e.to_string().contains("read it as glove"), "{e}");
    let e = err(&f.bin, Word2VecText, "w2v.bin");
    assert!(matches!(e, EmbeddingError::BinaryInText { .. }), "{e:?}");
    assert!(
        e.to_string()
            .starts_with("w2v.bin:2:6: the values of \"Ball\" contain binary data"),
        "{e}"
    );
    let e = err(&f.txt, GloveText, "w2v.txt");
    assert!(matches!(e, EmbeddingError::HeaderInGlove { .. }), "{e:?}");
    assert!(
        e.to_string()
            .starts_with("w2v.txt:1:1: line `40 8` looks like a word2vec header"),
        "{e}"
    );
}

#[test]
fn empty_files() {
    for format in [Word2VecText, Word2VecBinary, GloveText] {
        for bytes in [&b""[..], b"\n \n"] {
            let e = err(bytes, format, "e.vec");
            assert!(matches!(e, EmbeddingError::Empty { .. }), "{e:?}");
            assert!(
                e.to_string().starts_with("e.vec: embedding file is empty"),
                "{e}"
            );
        }
    }
}

/// `bytes` with line `line` (1-based) changed by `edit`, which gets its fields.
fn edit_line(bytes: &[u8], line: usize, edit: impl FnOnce(&mut Vec<String>)) -> Vec<u8> {
    let text = String::from_utf8(bytes.to_vec()).unwrap();
    let mut lines: Vec<String> = text.split('\n').map(str::to_owned).collect();
    let mut fields: Vec<String> = lines[line - 1].split(' ').map(str::to_owned).collect();
    edit(&mut fields);
    lines[line - 1] = fields.join(" ");
    lines.join("\n").into_bytes()
}

#[test]
fn bad_text_lines_name_line_and_column() {
    let f = fixtures();
    let e = err(
        &edit_line(&f.txt, 5, |v| drop(v.pop())),
        Word2VecText,
        "w2v.txt",
    );
    assert!(
        matches!(
            e,
            EmbeddingError::WrongWidth {
                expected: 8,
                found: 7,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("w2v.txt:5:1: \"right\" has 7 values, but the header says vectors have 8"),
        "{e}"
    );
    let e = err(
        &edit_line(&f.txt, 3, |v| v[2] = "0.1x".into()),
        Word2VecText,
        "w2v.txt",
    );
    assert!(
        matches!(e, EmbeddingError::BadValue { index: 2, .. }),
        "{e:?}"
    );
    let column = "slide ".len()
        + f.txt
            .split(|&b| b == b'\n')
            .nth(2)
            .unwrap()
            .split(|&b| b == b' ')
            .nth(1)
            .unwrap()
            .len()
        + 2;
    let shown =
        format!("w2v.txt:3:{column}: value 2 of \"slide\" is `0.1x`, which is not a number");
    assert!(e.to_string().starts_with(&shown), "{e}");
    for bad in ["nan", "-inf", "1e39"] {
        let e = err(
            &edit_line(&f.glove, 4, |v| v[8] = bad.into()),
            GloveText,
            "glove.txt",
        );
        assert!(
            matches!(e, EmbeddingError::NonFinite { index: 8, .. }),
            "{e:?}"
        );
        assert!(e.to_string().starts_with("glove.txt:4:"), "{e}");
        assert!(
            e.to_string().contains(&format!(
                "value 8 of \"right\" is {bad}, which is not a finite number"
            )),
            "{e}"
        );
    }
    let e = err(
        &edit_line(&f.glove, 7, |v| drop(v.pop())),
        GloveText,
        "glove.txt",
    );
    assert!(
        matches!(
            e,
            EmbeddingError::Ragged {
                expected: 8,
                found: 7,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .starts_with("glove.txt:7:1: \"push\" has 7 values, but line 1 has 8"),
        "{e}"
    );
    let e = err(
        &edit_line(&f.glove, 7, |v| v.push("0.5".into())),
        GloveText,
        "glove.txt",
    );
    assert!(
        matches!(e, EmbeddingError::Ragged { found: 9, .. }),
        "{e:?}"
    );
    // A blank line between vectors is an error; blank lines at the end are not.
    let e = err(
        &edit_line(&f.glove, 9, |v| v.clear()),
        GloveText,
        "glove.txt",
    );
    assert!(
        e.to_string().starts_with("glove.txt:9:1: empty line"),
        "{e}"
    );
    let mut trailing = f.txt.clone();
    trailing.extend_from_slice(b"\n  \n");
    assert_all_read(&read(&trailing, Word2VecText, "w2v.txt").unwrap(), 1e-6);
}

#[test]
fn truncated_text() {
    let f = fixtures();
    let n = f.vectors.len();
    let cut = |bytes: &[u8], drop: usize| bytes[..bytes.len() - drop].to_vec();
    let e = err(&cut(&f.txt, 1), Word2VecText, "w2v.txt");
    assert_truncated(&e, &format!("w2v.txt:{}:", n + 1), |c| {
        *c == Cut::NoFinalNewline
    });
    let e = err(&cut(&f.txt, 12), Word2VecText, "w2v.txt");
    assert_truncated(&e, &format!("w2v.txt:{}:", n + 1), |c| {
        matches!(c, Cut::Line { dim: 8, .. })
    });
    let last_line = f.txt[..f.txt.len() - 1]
        .iter()
        .rposition(|&b| b == b'\n')
        .unwrap()
        + 1;
    let e = err(&f.txt[..last_line], Word2VecText, "w2v.txt");
    assert_truncated(
        &e,
        &format!(
            "w2v.txt:{}:1: file ends between two vectors; {} of the {n} vectors",
            n + 1,
            n - 1
        ),
        |c| *c == Cut::BetweenVectors,
    );
    let e = err(&cut(&f.glove, 1), GloveText, "glove.txt");
    assert_truncated(&e, &format!("glove.txt:{n}:"), |c| {
        *c == Cut::NoFinalNewline
    });
    let e = err(&cut(&f.glove, 12), GloveText, "glove.txt");
    assert_truncated(&e, &format!("glove.txt:{n}:"), |c| {
        matches!(c, Cut::Line { .. })
    });
}

/// Replaces the word `from` of a vector with `to`, in any of the fixtures.
fn replace_word(bytes: &[u8], from: &str, to: &[u8]) -> Vec<u8> {
    let at = if bytes == fixtures().bin {
        record_start(
            fixtures()
                .vectors
                .iter()
                .position(|(w, _)| w == from)
                .unwrap(),
        )
    } else {
        let needle = format!("\n{from} ");
        bytes
            .windows(needle.len())
            .position(|w| w == needle.as_bytes())
            .unwrap()
            + 1
    };
    assert!(bytes[at..].starts_with(format!("{from} ").as_bytes()));
    [&bytes[..at], to, &bytes[at + from.len()..]].concat()
}

#[test]
fn bad_and_duplicate_words() {
    let f = fixtures();
    let red = f.vectors.iter().position(|(w, _)| w == "red").unwrap();
    let bx = f.vectors.iter().position(|(w, _)| w == "box").unwrap();
    // "red" renamed "box": the same word twice.
    let e = err(
        &replace_word(&f.txt, "red", b"box"),
        Word2VecText,
        "w2v.txt",
    );
    let shown = format!(
        "w2v.txt:{}:1: word \"box\" already has a vector at w2v.txt:{}:1",
        red + 2,
        bx + 2
    );
    assert!(
        matches!(e, EmbeddingError::DuplicateWord { .. }) && e.to_string().starts_with(&shown),
        "{e}"
    );
    let e = err(
        &replace_word(&f.glove, "red", b"box"),
        GloveText,
        "glove.txt",
    );
    assert!(
        e.to_string()
            .starts_with(&format!("glove.txt:{}:1: word \"box\" already", red + 1)),
        "{e}"
    );
    let e = err(
        &replace_word(&f.bin, "red", b"box"),
        Word2VecBinary,
        "w2v.bin",
    );
    let shown = format!(
        "w2v.bin: byte offset {} (vector {}): word \"box\" already has a vector at w2v.bin: byte offset {} (vector {})",
        record_start(red),
        red + 1,
        record_start(bx),
        bx + 1
    );
    assert!(e.to_string().starts_with(&shown), "{e}");
    // A duplicate that `keep` drops is not ambiguous.
    let no_box = |w: &str| w != "box";
    let bytes = replace_word(&f.bin, "red", b"box");
    assert!(
        Embeddings::from_reader(Cursor::new(&bytes), Word2VecBinary, "w2v.bin", &no_box).is_ok()
    );
    // Not UTF-8.
    let front = f.vectors.iter().position(|(w, _)| w == "front").unwrap();
    let e = err(
        &replace_word(&f.txt, "front", b"fr\xffnt"),
        Word2VecText,
        "w2v.txt",
    );
    assert!(matches!(e, EmbeddingError::InvalidUtf8Word { .. }), "{e:?}");
    assert!(
        e.to_string().starts_with(&format!(
            "w2v.txt:{}:1: word \"fr\\xffnt\" is not valid UTF-8",
            front + 2
        )),
        "{e}"
    );
    let e = err(
        &replace_word(&f.bin, "front", b"fr\xffnt"),
        Word2VecBinary,
        "w2v.bin",
    );
    assert!(matches!(e, EmbeddingError::InvalidUtf8Word { .. }), "{e:?}");
    assert!(
        e.to_string().starts_with(&format!(
            "w2v.bin: byte offset {} (vector {})",
            record_start(front),
            front + 1
        )),
        "{e}"
    );
    // Longer than the limit: the reader is not looking at a word.
    let long = vec![b'x'; 2000];
    let e = err(
        &replace_word(&f.bin, "front", &long),
        Word2VecBinary,
        "w2v.bin",
    );
    assert!(
        matches!(e, EmbeddingError::WordTooLong { max: 1000, .. }),
        "{e:?}"
    );
    let e = err(
        &replace_word(&f.glove, "front", &long),
        GloveText,
        "glove.txt",
    );
    assert!(matches!(e, EmbeddingError::WordTooLong { .. }), "{e:?}");
}

#[test]
fn non_finite_binary_value() {
    let f = fixtures();
    let mut bytes = f.bin.clone();
    let value = record_start(3) + "right ".len() + 4 * 5;
    bytes[value..value + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    let e = err(&bytes, Word2VecBinary, "w2v.bin");
    let shown = format!("w2v.bin: byte offset {value} (vector 4): value 6 of \"right\" is NaN");
    assert!(
        matches!(e, EmbeddingError::NonFinite { index: 6, .. })
            && e.to_string().starts_with(&shown),
        "{e}"
    );
}

proptest! {
    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        for format in [Word2VecText, Word2VecBinary, GloveText] {
            let _ = read(&bytes, format, "fuzz");
        }
        let _ = EmbeddingFormat::detect_word2vec(&bytes);
    }

    #[test]
    fn bytes_after_a_header_never_panic(count in 1usize..5, dim in 1usize..4, body in prop::collection::vec(any::<u8>(), 0..200)) {
        let bytes = [format!("{count} {dim}\n").into_bytes(), body].concat();
        for format in [Word2VecText, Word2VecBinary] {
            if let Ok(e) = read(&bytes, format, "fuzz") {
                prop_assert_eq!((e.words_in_file(), e.dim()), (count, dim));
            }
        }
    }
}
