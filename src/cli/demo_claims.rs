//! The paper's Case 1 claims, measured on the runs `mtdata demo` trained:
//! MTRNN converges faster than MTGRU, MTRNN's slow context has the larger
//! dynamic range, and MTGRU's contexts oscillate. Each is stated as a
//! figure per model, so the README can say whether it holds on this data.

use std::fmt::Write as _;
use std::path::Path;

use mtdata_learner::{CurveRow, Model, SequenceActivity, TrainData, activity};
use nalgebra::DMatrix;
use serde_json::{Value, json};

/// A change smaller than this (in activation units) is not a reversal.
const STILL: f64 = 1e-3;

/// A trained run's curve.csv rows (`run_dir::read_curve`), which must exist.
pub(super) fn curve(run: &Path) -> anyhow::Result<Vec<CurveRow>> {
    let path = run.join("curve.csv");
    if !path.exists() {
        anyhow::bail!("cannot read {}: no such file", path.display());
    }
    Ok(mtdata_run::folder::read_curve(&path)?)
}

/// (GD steps so far, mean loss over sequences) at the end of each epoch.
fn epochs(rows: &[CurveRow]) -> Vec<(usize, f64)> {
    let mut out: Vec<(usize, f64)> = Vec::new();
    let (mut steps, mut epoch, mut sum, mut n) = (0usize, None, 0.0, 0usize);
    for r in rows {
        if epoch.is_some_and(|e| e != r.epoch) {
            out.push((steps, sum / n as f64));
            (sum, n) = (0.0, 0);
        }
        epoch = Some(r.epoch);
        steps += r.iterations;
        sum += r.loss;
        n += 1;
    }
    if n > 0 {
        out.push((steps, sum / n as f64));
    }
    out
}

/// Per unit, over every sequence: mean (max - min) of its activation.
fn range(m: &DMatrix<f64>) -> f64 {
    let ranges: Vec<f64> = m.column_iter().map(|c| c.max() - c.min()).collect();
    ranges.iter().sum::<f64>() / ranges.len().max(1) as f64
}

/// Direction reversals per unit per 100 steps: how often a unit's
/// activation turns from rising to falling or back (changes below
/// [`STILL`] ignored).
fn reversals(m: &DMatrix<f64>) -> f64 {
    let mut total = 0usize;
    for c in m.column_iter() {
        let mut last = 0.0f64;
        for w in c.as_slice().windows(2) {
            let d = w[1] - w[0];
            if d.abs() < STILL {
                continue;
            }
            if last != 0.0 && d.signum() != last {
                total += 1;
            }
            last = d.signum();
        }
    }
    total as f64 / m.ncols().max(1) as f64 / (m.nrows().max(2) - 1) as f64 * 100.0
}

/// The measures of the contexts' dynamics over `acts` (one per sequence),
/// each the mean over the sequences: a unit's range (max - min) and its
/// direction reversals per 100 steps (the paper's "oscillation"), for Cs
/// and Cf. Case 1's claims and Case 2's study both use them.
pub(super) fn dynamics(acts: &[SequenceActivity]) -> Value {
    let n = acts.len().max(1) as f64;
    let mean = |f: &dyn Fn(&SequenceActivity) -> f64| acts.iter().map(f).sum::<f64>() / n;
    json!({
        "sequences": acts.len(),
        "slow_range": mean(&|a| range(&a.slow)),
        "fast_range": mean(&|a| range(&a.fast)),
        "slow_reversals_per_100_steps": mean(&|a| reversals(&a.slow)),
        "fast_reversals_per_100_steps": mean(&|a| reversals(&a.fast)),
    })
}

/// The figures of both runs (`runs/mtrnn`, `runs/mtgru` under `out`) and a
/// Markdown paragraph saying whether each claim holds.
pub fn case1(out: &Path, data: &TrainData) -> anyhow::Result<(Value, String)> {
    let mut figures = serde_json::Map::new();
    let mut finals = Vec::new();
    let mut curves = Vec::new();
    for name in ["mtrnn", "mtgru"] {
        let run = out.join("runs").join(name);
        let model = Model::load(&run.join("model.safetensors"))?;
        let acts = activity(&model, data, model.alpha)?;
        let e = epochs(&curve(&run)?);
        finals.push(e.last().map_or(f64::NAN, |l| l.1));
        curves.push(e);
        figures.insert(name.to_owned(), dynamics(&acts));
    }
    // Converges faster: fewer GD steps to the loss level the worse model ends at.
    let level = finals.iter().copied().fold(f64::NAN, f64::max);
    for (name, e) in ["mtrnn", "mtgru"].iter().zip(&curves) {
        let reached = e.iter().find(|(_, l)| *l <= level).map(|(s, _)| *s);
        figures[*name]["final_epoch_loss"] = json!(e.last().map(|l| l.1));
        figures[*name]["gd_steps_to_common_level"] = json!(reached);
    }
    let f = |m: &str, k: &str| figures[m][k].as_f64().unwrap_or(f64::NAN);
    let holds = |b: bool| if b { "holds" } else { "does not hold" };
    let (rs, gs) = (
        f("mtrnn", "gd_steps_to_common_level"),
        f("mtgru", "gd_steps_to_common_level"),
    );
    let mut md = String::new();
    let _ = writeln!(
        md,
        "\nThe paper's Case 1 claims, on these runs (alpha {}, both sequences):\n",
        0.9
    );
    let _ = writeln!(
        md,
        "- MTRNN converges faster: {}. GD steps until the mean epoch loss first reaches {level:.3e} (the higher of the two final losses): MTRNN {rs}, MTGRU {gs}.",
        holds(rs < gs)
    );
    let _ = writeln!(
        md,
        "- MTRNN's slow dynamic range is larger: {}. Mean range (max - min) of a Cs unit's activation over a sequence: MTRNN {:.3}, MTGRU {:.3}.",
        holds(f("mtrnn", "slow_range") > f("mtgru", "slow_range")),
        f("mtrnn", "slow_range"),
        f("mtgru", "slow_range")
    );
    let _ = writeln!(
        md,
        "- MTGRU's contexts oscillate: {}. Direction reversals per unit per 100 steps, Cf / Cs: MTGRU {:.1} / {:.1}, MTRNN {:.1} / {:.1}.",
        holds(
            f("mtgru", "fast_reversals_per_100_steps") > f("mtrnn", "fast_reversals_per_100_steps")
                && f("mtgru", "slow_reversals_per_100_steps")
                    > f("mtrnn", "slow_reversals_per_100_steps")
        ),
        f("mtgru", "fast_reversals_per_100_steps"),
        f("mtgru", "slow_reversals_per_100_steps"),
        f("mtrnn", "fast_reversals_per_100_steps"),
        f("mtrnn", "slow_reversals_per_100_steps")
    );
    Ok((Value::Object(figures), md))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reversals_count_turns_and_ignore_stillness() {
        // 0 1 0 1 0: three turns over 4 steps = 75 per 100 steps; a flat
        // unit adds none, so the mean over two units is 37.5.
        let m =
            DMatrix::from_column_slice(5, 2, &[0.0, 1.0, 0.0, 1.0, 0.0, 0.5, 0.5, 0.5, 0.5, 0.5]);
        assert!((reversals(&m) - 37.5).abs() < 1e-12);
        assert!((range(&m) - 0.5).abs() < 1e-12);
    }
}
