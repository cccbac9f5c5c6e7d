#![allow(clippy::unwrap_used)]
//! The array readers of `mtdata-ingest` on files numpy itself wrote
//! (`tests/py/make_arrays.py`): every layout numpy stores a numeric array
//! in reads back to numpy's own values, and the refused and broken files
//! each get an error that names the file and says what is wrong.

use std::path::Path;

use mtdata_ingest::array::{self, Array, TextOptions, Values};

use crate::common::python_command;

fn write_arrays(dir: &Path) -> serde_json::Value {
    let out = python_command()
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/py/make_arrays.py"
        ))
        .arg(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&std::fs::read_to_string(dir.join("expected.json")).unwrap()).unwrap()
}

fn want(expected: &serde_json::Value, name: &str) -> (Vec<usize>, Vec<f64>) {
    let e = &expected[name];
    let shape = e["shape"]
        .as_array()
        .unwrap()
        .iter()
        .map(|d| d.as_u64().unwrap() as usize)
        .collect();
    let values = e["values"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    (shape, values)
}

fn check(array: &Array, expected: &serde_json::Value, name: &str) {
    let (shape, values) = want(expected, name);
    assert_eq!(array.shape, shape, "{name}");
    assert_eq!(array.values.to_f64(), values, "{name}");
}

#[test]
fn reads_what_numpy_writes() {
    let dir = tempfile::tempdir().unwrap();
    let expected = write_arrays(dir.path());
    for name in ["savetxt.txt", "commented.txt"] {
        let t = array::read_text(&dir.path().join(name), &TextOptions::default()).unwrap();
        let (shape, values) = want(&expected, name);
        assert_eq!(vec![t.rows, t.cols], shape, "{name}");
        // numpy.savetxt's %.18e text reads back to the very same doubles.
        assert_eq!(t.values, values, "{name}");
    }
    let options = TextOptions {
        header: true,
        ..TextOptions::default()
    };
    let t = array::read_text(&dir.path().join("comma.csv"), &options).unwrap();
    assert_eq!(t.header.as_deref().unwrap(), ["j0", "j1", "j2", "j3"]);
    assert_eq!(t.values, want(&expected, "comma.csv").1);
    for name in [
        "c.npy",
        "fortran.npy",
        "fortran3.npy",
        "big.npy",
        "int16.npy",
        "bool.npy",
        "images.npy",
    ] {
        check(
            &array::read_npy(&dir.path().join(name)).unwrap(),
            &expected,
            name,
        );
    }
    let images = array::read_npy(&dir.path().join("images.npy")).unwrap();
    assert!(
        matches!(images.values, Values::U8(_)),
        "uint8 image stacks stay bytes"
    );
    for archive in ["stored.npz", "deflated.npz"] {
        let arrays = array::read_npz(&dir.path().join(archive)).unwrap();
        let names: Vec<&str> = arrays.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["joints", "bounds"], "{archive}");
        check(&arrays[0].1, &expected, "stored.npz:joints");
        check(&arrays[1].1, &expected, "stored.npz:bounds");
    }
}

#[test]
fn refused_and_broken_arrays_say_why_and_where() {
    let dir = tempfile::tempdir().unwrap();
    write_arrays(dir.path());
    let cases: &[(&str, &str)] = &[
        ("object.npy", "never unpickles"),
        ("strings.npy", "not numeric"),
        ("complex.npy", "not numeric"),
        ("truncated.npy", "truncated"),
        ("truncated.npz", "not a readable .npz"),
        ("not_npy.npz", "member `joints.npy`: not a .npy file"),
    ];
    for (name, says) in cases {
        let path = dir.path().join(name);
        let e = if name.ends_with(".npz") {
            array::read_npz(&path).map(|_| ()).unwrap_err()
        } else {
            array::read_npy(&path).map(|_| ()).unwrap_err()
        };
        let message = e.to_string();
        assert!(message.contains(says), "{name}: {message}");
        assert!(
            message.contains(&path.display().to_string()),
            "{name} names its file: {message}"
        );
    }
    // Text: ragged rows, a word, NaN, each with its file, line and column.
    let text_cases: &[(&str, &str)] = &[
        (
            "1 2 3\n4 5\n",
            "2 values, but earlier lines have 3 at line 2, column 1",
        ),
        (
            "1 2\n3 four\n",
            "expected a number, found `four` at line 2, column 3",
        ),
        (
            "# h\n1 2\n3 nan\n",
            "non-finite value `nan` at line 3, column 3",
        ),
    ];
    for (text, says) in text_cases {
        let path = dir.path().join("bad.txt");
        std::fs::write(&path, text).unwrap();
        let message = array::read_text(&path, &TextOptions::default())
            .unwrap_err()
            .to_string();
        assert!(message.contains(says), "{text:?}: {message}");
        assert!(message.contains(&path.display().to_string()), "{message}");
    }
}
