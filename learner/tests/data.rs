//! Dataset checks, normalisation and the Case 1 generator.
#![allow(clippy::unwrap_used)]

use mtdata_learner::{Error, Normalization, NormalizeMode, SequenceData, TrainData, case1};
use nalgebra::DMatrix;

fn data(values: Vec<DMatrix<f64>>) -> TrainData {
    TrainData {
        channels: vec!["arm.j0".into(), "arm.j1".into()],
        sequences: values
            .into_iter()
            .enumerate()
            .map(|(i, v)| SequenceData {
                id: format!("s{i}"),
                values: v,
            })
            .collect(),
    }
}

#[test]
fn malformed_datasets_are_reported_before_training() {
    let ok = DMatrix::from_element(3, 2, 0.5);
    assert!(matches!(data(vec![]).validate(), Err(Error::NoSequences)));
    assert!(matches!(
        data(vec![DMatrix::from_element(1, 2, 0.0)]).validate(),
        Err(Error::TooShort { steps: 1, .. })
    ));
    assert!(matches!(
        data(vec![ok.clone(), DMatrix::from_element(3, 3, 0.0)]).validate(),
        Err(Error::WidthMismatch {
            expected: 2,
            found: 3,
            ..
        })
    ));
    let mut nan = ok.clone();
    nan[(2, 1)] = f64::NAN;
    let e = data(vec![ok.clone(), nan]).validate().unwrap_err();
    assert!(matches!(&e, Error::NonFinite { step: 2, .. }));
    assert!(
        e.to_string().contains("`s1`") && e.to_string().contains("arm.j1"),
        "{e}"
    );
    let mut dup = data(vec![ok.clone(), ok.clone()]);
    dup.sequences[1].id = "s0".into();
    assert!(matches!(
        dup.validate(),
        Err(Error::DuplicateSequence { .. })
    ));
    data(vec![ok]).validate().unwrap();
}

#[test]
fn normalisation_maps_min_max_onto_the_target_and_inverts() {
    // Channel 0 spans [0, 10] -> offset 5, scale 0.9 / 5; channel 1 is in
    // [-1, 1] and stays as is unless forced.
    let v = DMatrix::from_row_slice(3, 2, &[0.0, -0.5, 10.0, 0.5, 4.0, 0.25]);
    let d = data(vec![v.clone()]);
    let n = Normalization::fit(&d, NormalizeMode::Auto, 0.9, None).unwrap();
    assert_eq!(
        (n.channels[0].offset, n.channels[0].scale),
        (5.0, 0.9 / 5.0)
    );
    assert_eq!((n.channels[1].offset, n.channels[1].scale), (0.0, 1.0));
    let m = n.matrix_to_model(&v);
    assert!((m[(0, 0)] + 0.9).abs() < 1e-12 && (m[(1, 0)] - 0.9).abs() < 1e-12);
    let back = n.matrix_to_data(&m);
    assert!((back - &v).abs().max() < 1e-12);
    let forced = Normalization::fit(&d, NormalizeMode::Always, 0.9, None).unwrap();
    assert_eq!(
        (forced.channels[1].offset, forced.channels[1].scale),
        (0.0, 0.9 / 0.5)
    );
    // Given ranges win over the data.
    let r = Normalization::fit(
        &d,
        NormalizeMode::Auto,
        0.9,
        Some(&[(-20.0, 20.0), (-1.0, 1.0)]),
    )
    .unwrap();
    assert_eq!(
        (r.channels[0].offset, r.channels[0].scale),
        (0.0, 0.9 / 20.0)
    );
    assert!(
        Normalization::fit(
            &d,
            NormalizeMode::Auto,
            0.9,
            Some(&[(1.0, 0.0), (0.0, 1.0)])
        )
        .is_err()
    );
}

#[test]
fn case1_follows_eqs_14_15_with_the_singularity_limit() {
    let d = case1();
    d.validate().unwrap();
    assert_eq!(d.sequences.len(), 2);
    let (s1, s2) = (&d.sequences[0].values, &d.sequences[1].values);
    assert_eq!(s1.shape(), (100, 2));
    // k = 25: t = -pi/2. Seq 1: sin(-pi) = 0, sin(-pi/2) = -1.
    assert!(s1[(25, 0)].abs() < 1e-12 && (s1[(25, 1)] + 1.0).abs() < 1e-12);
    // Seq 2 at k = 25: sin(-pi) cos(-3pi/2) = 0;
    // x2 = (sin(-3pi/2) / -pi) (sin(-pi/2) / (-pi/2)) - 0.5 = (1 / -pi)(2 / pi) - 0.5.
    let want = (1.0 / -std::f64::consts::PI) * (2.0 / std::f64::consts::PI) - 0.5;
    assert!(
        (s2[(25, 1)] - want).abs() < 1e-12,
        "{} vs {want}",
        s2[(25, 1)]
    );
    // k = 50: t = 0, the removable singularity: limit (3/2) * 1 - 0.5 = 1.
    assert_eq!(s2[(50, 1)], 1.0);
    // Its neighbours approach the limit.
    assert!((s2[(49, 1)] - 1.0).abs() < 0.05 && (s2[(51, 1)] - 1.0).abs() < 0.05);
    assert!(s2.iter().all(|v| v.is_finite()));
}
