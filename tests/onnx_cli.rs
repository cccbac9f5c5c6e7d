#![allow(clippy::unwrap_used)]
//! `mtdata export onnx` as the real binary: both models export, the file
//! decodes as an ONNX model with the run's graph and metadata, and bad input
//! (no run, a dataset given as RUN, an existing output) fails with one line
//! and writes nothing. onnxruntime's check of the numbers is
//! `python/tests/test_onnx.py`.

use std::path::Path;

use mtdata_onnx::proto::ModelProto;
use prost::Message;

use crate::common::{fails, mtdata, ok};

fn run(dir: &Path, model: &str) {
    ok(mtdata(
        &[
            "train",
            "c1.parquet",
            "-o",
            model,
            "--model",
            model,
            "--fast",
            "6",
            "--slow",
            "2",
            "--schedule",
            "batch",
            "--steps",
            "3",
            "-q",
        ],
        dir,
    ));
}

#[test]
fn both_models_export_and_bad_input_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    ok(mtdata(&["synth", "case1", "-o", "c1.parquet"], d));
    for model in ["mtrnn", "mtgru"] {
        run(d, model);
        let file = format!("{model}.onnx");
        let said = ok(mtdata(&["export", "onnx", model, "-o", &file], d));
        assert!(said.is_empty() || said.contains("wrote"), "{said}");
        let bytes = std::fs::read(d.join(&file)).unwrap();
        let onnx = ModelProto::decode(bytes.as_slice()).unwrap();
        assert_eq!(onnx.ir_version, mtdata_onnx::IR_VERSION);
        assert_eq!(onnx.opset_import[0].version, 17);
        let graph = onnx.graph.unwrap();
        let names = |v: &[mtdata_onnx::proto::ValueInfoProto]| -> Vec<String> {
            v.iter().map(|i| i.name.clone()).collect()
        };
        assert_eq!(
            names(&graph.input),
            ["x", "y_prev", "fast", "slow", "alpha"]
        );
        assert_eq!(names(&graph.output), ["y", "fast_next", "slow_next"]);
        let meta = |key: &str| {
            onnx.metadata_props
                .iter()
                .find(|p| p.key == key)
                .map(|p| p.value.clone())
        };
        assert_eq!(meta("mtdata.model").as_deref(), Some(model));
        assert_eq!(
            meta("mtdata.channels").as_deref(),
            Some(r#"["case1.x1","case1.x2"]"#)
        );
        assert_eq!(meta("mtdata.rate_hz").as_deref(), Some("10"));
        let slow_init = graph
            .initializer
            .iter()
            .find(|t| t.name == "slow_init")
            .unwrap();
        assert_eq!(slow_init.dims, [2, 2], "2 training sequences x S 2");
        // An existing output is refused, unchanged.
        let err = fails(mtdata(&["export", "onnx", model, "-o", &file], d));
        assert!(err.contains("--force"), "{err}");
        assert_eq!(std::fs::read(d.join(&file)).unwrap(), bytes);
    }
    // --sequence: the step inside a Scan over batch x steps x D.
    ok(mtdata(
        &["export", "onnx", "mtgru", "-o", "seq.onnx", "--sequence"],
        d,
    ));
    let seq = ModelProto::decode(std::fs::read(d.join("seq.onnx")).unwrap().as_slice()).unwrap();
    let graph = seq.graph.unwrap();
    let ops: Vec<&str> = graph.node.iter().map(|n| n.op_type.as_str()).collect();
    assert_eq!(ops, ["Gather", "Scan"]);
    let x = &graph.input[0];
    assert_eq!(x.name, "x");
    let err = fails(mtdata(&["export", "onnx", "c1.parquet", "-o", "x.onnx"], d));
    assert!(err.contains("RUN wants a run folder"), "{err}");
    let err = fails(mtdata(&["export", "onnx", "nowhere", "-o", "x.onnx"], d));
    assert!(err.contains("nowhere"), "{err}");
    assert!(!d.join("x.onnx").exists());
}
