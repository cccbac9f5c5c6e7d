//! The paper's Case 2 claims, decided from results.json: MTGRU converges
//! more steadily than MTRNN, it takes almost twice the time per iteration,
//! and its dynamics oscillate. Each is a figure per model and a verdict, so
//! the README can say whether it holds on this data at this size.

use std::fmt::Write as _;

use serde_json::Value;

/// The paper's Table V: MTGRU's time per GD over MTRNN's (62.54 / 31.79 ms).
pub const PAPER_TIME_RATIO: f64 = 62.54 / 31.79;

/// "Almost twice": a ratio of time per iteration in this range.
const ALMOST_TWICE: std::ops::RangeInclusive<f64> = 1.5..=2.5;

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or(f64::NAN)
}

/// "holds", "does not hold", or, when the measures disagree, which agree.
fn verdict(agree: &[(&str, bool)]) -> String {
    let yes: Vec<&str> = agree.iter().filter(|a| a.1).map(|a| a.0).collect();
    if yes.len() == agree.len() {
        "holds".to_owned()
    } else if yes.is_empty() {
        "does not hold".to_owned()
    } else {
        format!(
            "does not clearly hold ({} of {} measures agree: {})",
            yes.len(),
            agree.len(),
            yes.join(", ")
        )
    }
}

/// A Markdown list of the three claims on one study's models.
pub fn render(study: &Value) -> String {
    let (r, g) = (&study["models"]["mtrnn"], &study["models"]["mtgru"]);
    let mut md = String::from("\nThe paper's Case 2 claims, on the held-out-repeat study:\n\n");
    let c = |m: &Value, k: &str| f(&m["convergence"][k]);
    let rows = |m: &Value| f(&m["convergence"]["curve_rows"]) - 1.0;
    let rises = |m: &Value| c(m, "loss_rise_fraction");
    let measures = [
        ("loss rises", rises(g) < rises(r)),
        (
            "sd of log10 loss, last half",
            c(g, "log10_loss_sd_last_half") < c(r, "log10_loss_sd_last_half"),
        ),
        (
            "spread around a fitted line",
            c(g, "log10_loss_spread_around_line_last_half")
                < c(r, "log10_loss_spread_around_line_last_half"),
        ),
    ];
    let _ = writeln!(
        md,
        "- MTGRU converges more steadily than MTRNN: {}. Loss rises between 10-step curve rows: MTGRU {} of {} ({:.0}%), MTRNN {} of {} ({:.0}%); sd of log10 loss over the last half: {:.3} against {:.3}; spread around a fitted line there: {:.4} against {:.4}.",
        verdict(&measures),
        c(g, "loss_rises"),
        rows(g),
        rises(g) * 100.0,
        c(r, "loss_rises"),
        rows(r),
        rises(r) * 100.0,
        c(g, "log10_loss_sd_last_half"),
        c(r, "log10_loss_sd_last_half"),
        c(g, "log10_loss_spread_around_line_last_half"),
        c(r, "log10_loss_spread_around_line_last_half"),
    );
    let ratio = f(&g["ms_per_step"]) / f(&r["ms_per_step"]);
    let _ = writeln!(
        md,
        "- MTGRU takes almost twice the time per iteration: {}. Per batch step of {} sequences: {:.0} ms against {:.0} ms, {ratio:.2} times (the paper: {PAPER_TIME_RATIO:.2}, per sequence). For one sequence, `mtdata bench train --case case2 --sequences 1 --model mtrnn|mtgru`.",
        if ALMOST_TWICE.contains(&ratio) {
            "holds"
        } else if ratio > *ALMOST_TWICE.end() {
            "does not hold (more than twice)"
        } else {
            "does not hold (less)"
        },
        study["sequences"]["train"],
        f(&g["ms_per_step"]),
        f(&r["ms_per_step"]),
    );
    let d = |m: &Value, k: &str| f(&m["dynamics"][k]);
    let (fast, slow) = (
        "fast_reversals_per_100_steps",
        "slow_reversals_per_100_steps",
    );
    let _ = writeln!(
        md,
        "- Oscillation in dynamics is found in MTGRU (more than in MTRNN): {}. Direction reversals per context unit per 100 steps on the {} held-out demonstrations, Cf / Cs: MTGRU {:.1} / {:.1}, MTRNN {:.1} / {:.1}.",
        verdict(&[
            ("Cf", d(g, fast) > d(r, fast)),
            ("Cs", d(g, slow) > d(r, slow))
        ]),
        g["dynamics"]["sequences"],
        d(g, fast),
        d(g, slow),
        d(r, fast),
        d(r, slow),
    );
    md
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixed_measures_say_which_agree() {
        assert_eq!(verdict(&[("a", true), ("b", true)]), "holds");
        assert_eq!(verdict(&[("a", false), ("b", false)]), "does not hold");
        assert_eq!(
            verdict(&[("a", true), ("b", false)]),
            "does not clearly hold (1 of 2 measures agree: a)"
        );
    }
}
