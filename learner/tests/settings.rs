//! Settings: presets, overlays (preset < config < flags) and `check`.
#![allow(clippy::unwrap_used)]

use mtdata_learner::{
    Error, ModelKind, OptimizerKind, Preset, Schedule, TrainOverlay, TrainParams,
};

#[test]
fn presets_follow_the_papers_tables() {
    let c1 = Preset::Case1.params(ModelKind::Mtgru);
    assert_eq!((c1.fast, c1.slow, c1.max_iter), (100, 5, 2000));
    assert_eq!(
        (c1.tau_fast, c1.tau_slow, c1.alpha, c1.lr, c1.threshold),
        (1.0, 20.0, 0.9, 1e-4, 1e-3)
    );
    assert_eq!(c1.optimizer, OptimizerKind::Sgd);
    let c2 = Preset::Case2.params(ModelKind::Mtrnn);
    assert_eq!((c2.fast, c2.slow, c2.max_iter), (450, 8, 5000));
    assert_eq!(Preset::default(), Preset::Case1);
    c1.check().unwrap();
    c2.check().unwrap();
}

#[test]
fn config_then_flags_override_the_preset() {
    let mut p = Preset::Case1.params(ModelKind::Mtrnn);
    let config = TrainOverlay::from_toml(
        "optimizer = \"adam\"\nlr = 0.001\nschedule = \"batch\"\nfast = 20\n",
    )
    .unwrap();
    let flags = TrainOverlay {
        fast: Some(30),
        clip: Some(1.0),
        ..Default::default()
    };
    p.apply(&config);
    p.apply(&flags);
    assert_eq!(
        (p.optimizer, p.lr, p.schedule),
        (OptimizerKind::Adam, 1e-3, Schedule::Batch)
    );
    assert_eq!(p.fast, 30, "flags win over the config file");
    assert_eq!(p.clip, Some(1.0));
    assert_eq!(p.slow, 5, "untouched fields keep the preset");
}

#[test]
fn unknown_config_keys_are_errors() {
    let e = TrainOverlay::from_toml("learning_rate = 0.1\n").unwrap_err();
    assert!(e.to_string().contains("learning_rate"), "{e}");
}

#[test]
fn resolved_params_round_trip_through_toml() {
    let mut p = Preset::Case2.params(ModelKind::Mtgru);
    p.clip = Some(2.5);
    let back = TrainParams::from_toml(&p.to_toml()).unwrap();
    assert_eq!(back, p);
}

#[test]
fn check_names_the_field_value_and_range() {
    type Spoil = fn(&mut TrainParams);
    let cases: Vec<(Spoil, &str)> = vec![
        (|p| p.tau_slow = 0.5, "tau_slow"),
        (|p| p.tau_fast = f64::NAN, "tau_fast"),
        (|p| p.alpha = 1.5, "alpha"),
        (|p| p.lr = 0.0, "lr"),
        (|p| p.fast = 0, "fast"),
        (|p| p.slow = 0, "slow"),
        (|p| p.threads = 0, "threads"),
        (|p| p.epochs = 0, "epochs"),
        (|p| p.max_iter = 0, "max_iter"),
        (|p| p.threshold = -1.0, "threshold"),
        (|p| p.clip = Some(0.0), "clip"),
        (|p| p.adam_beta2 = 1.0, "adam_beta2"),
        (|p| p.normalize_target = 2.0, "normalize_target"),
    ];
    for (spoil, field) in cases {
        let mut p = Preset::Case1.params(ModelKind::Mtrnn);
        spoil(&mut p);
        match p.check() {
            Err(e @ Error::InvalidParam { .. }) => {
                let msg = e.to_string();
                assert!(
                    msg.contains(&format!("setting `{field}=")) && msg.contains("must be"),
                    "{msg}"
                );
            }
            other => panic!("{field}: expected InvalidParam, got {other:?}"),
        }
    }
}
