#![allow(clippy::unwrap_used)]
//! Hostile checkpoints: the loaders take the safetensors bytes of a real
//! model (written by `Model::to_bytes`) with one thing changed, and must
//! return an error, before allocating what the file declares, never panic.

use std::path::Path;

use mtdata_learner::params::ModelKind;
use mtdata_learner::{Model, NetSpec, Network, Normalization, Sizes, TrainState};

fn model(kind: ModelKind) -> Model {
    let channels: Vec<String> = vec!["arm.j0".into(), "arm.j1".into()];
    let spec = NetSpec {
        kind,
        sizes: Sizes {
            input: 2,
            fast: 3,
            slow: 2,
            sequences: 1,
        },
        tau_fast: 2.0,
        tau_slow: 30.0,
    };
    Model {
        network: Network::init(spec, 1),
        alpha: 0.0,
        normalization: Normalization::identity(&channels),
        channels,
        sequences: vec!["s1".into()],
    }
}

/// The bytes of `model` with metadata `key` set to `value`.
fn with_metadata(bytes: &[u8], key: &str, value: &str) -> Vec<u8> {
    let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
    let mut header: serde_json::Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
    header["__metadata__"][key] = value.into();
    let mut text = serde_json::to_string(&header).unwrap();
    while !text.len().is_multiple_of(8) {
        text.push(' ');
    }
    let mut out = (text.len() as u64).to_le_bytes().to_vec();
    out.extend(text.as_bytes());
    out.extend(&bytes[8 + n..]);
    out
}

const PATH: &str = "run/model.safetensors";

#[test]
fn the_model_round_trips() {
    for kind in [ModelKind::Mtrnn, ModelKind::Mtgru] {
        let m = model(kind);
        let bytes = m.to_bytes(Path::new(PATH)).unwrap();
        assert_eq!(Model::from_bytes(&bytes, Path::new(PATH)).unwrap(), m);
    }
}

#[test]
fn huge_layer_sizes_are_an_error_before_the_network_is_allocated() {
    // `fast = 10^11` made from_bytes allocate the declared network (an
    // overflow panic in TensorLayout::new in debug builds, an allocation failure
    // in release) before any tensor shape was compared with it.
    let bytes = model(ModelKind::Mtrnn).to_bytes(Path::new(PATH)).unwrap();
    for (key, value) in [
        ("fast", "100000000000"),
        ("slow", "4611686018427387904"),
        ("fast", "0"),
    ] {
        let bad = with_metadata(&bytes, key, value);
        let err = Model::from_bytes(&bad, Path::new(PATH))
            .unwrap_err()
            .to_string();
        assert!(err.contains(&format!("`{key}` = {value}")), "{err}");
        assert!(err.contains(PATH), "{err}");
    }
    // input must also equal the number of channels, which is checked first.
    let bad = with_metadata(&bytes, "input", "100000000000");
    assert!(Model::from_bytes(&bad, Path::new(PATH)).is_err());
}

#[test]
fn a_header_length_past_the_file_is_an_error() {
    let mut bytes = model(ModelKind::Mtgru).to_bytes(Path::new(PATH)).unwrap();
    bytes[..8].copy_from_slice(&(1u64 << 40).to_le_bytes());
    let err = Model::from_bytes(&bytes, Path::new(PATH))
        .unwrap_err()
        .to_string();
    assert!(err.contains(PATH), "{err}");
    let past_the_end = bytes.len() as u64 + 1;
    bytes[..8].copy_from_slice(&past_the_end.to_le_bytes());
    assert!(Model::from_bytes(&bytes, Path::new(PATH)).is_err());
    assert!(TrainState::from_bytes(&bytes, Path::new(PATH)).is_err());
}
