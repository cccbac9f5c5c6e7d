//! `demo --case2 --status`: each unit of the study, done, partial or to do,
//! and what it cost or will cost.

use std::fmt::Write as _;

use super::plan::{Plan, Split};
use super::study::recipe;
use super::units::{Status, Units};

/// The splits of the study that run: those chosen, the held-out location
/// only with several locations.
pub fn splits(plan: &Plan) -> Vec<&'static str> {
    plan.splits
        .iter()
        .filter(|s| **s != Split::Locations || plan.locations > 1)
        .map(|s| s.key())
        .collect()
}

/// One line per unit, and the compute time of the committed segments.
pub fn report(plan: &Plan, units: &Units) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "units in {}:", units.dir.display());
    let mut total_s = 0.0;
    for split in splits(plan) {
        for &kind in &plan.models {
            let name = kind.as_str();
            let steps = plan.params(kind).steps;
            let wanted = recipe(split, plan, kind);
            let line = match units.record(split, name) {
                None => format!("to do: at most {steps} GD steps"),
                Some(r) => match Units::stale(&r, &wanted) {
                    Some(why) => format!("committed but not reused ({why}): to do again"),
                    None => {
                        let wall: f64 = r.segments.iter().map(|s| s.wall_s).sum();
                        let analysis = r.analysis_s.unwrap_or(0.0);
                        total_s += wall + analysis;
                        let machines: Vec<&str> = {
                            let mut m: Vec<&str> =
                                r.segments.iter().map(|s| s.machine.as_str()).collect();
                            m.dedup();
                            m
                        };
                        let after = r.analysis_s.map_or(String::new(), |a| {
                            format!(
                                ", then {:.1} min of evaluation, recognition and plots",
                                a / 60.0
                            )
                        });
                        let ran = format!(
                            "{:.1} min in {} segment(s){after} on {}",
                            wall / 60.0,
                            r.segments.len(),
                            machines.join("; ")
                        );
                        match r.status {
                            Status::Done => {
                                format!("done: {} GD steps, {ran}", r.gd_steps)
                            }
                            Status::Partial => {
                                let left = (steps as u64).saturating_sub(r.gd_steps);
                                let ms = r.segments.last().map_or(0.0, |s| s.ms_per_step);
                                format!(
                                    "partial: {} of at most {steps} GD steps, {ran}; at most {left} more, about {:.0} min at {ms:.0} ms per step",
                                    r.gd_steps,
                                    left as f64 * ms / 60e3
                                )
                            }
                        }
                    }
                },
            };
            let _ = writeln!(out, "  {split}/{name}: {line}");
        }
    }
    let _ = writeln!(
        out,
        "compute so far: {:.1} min ({:.2} h)",
        total_s / 60.0,
        total_s / 3600.0
    );
    out
}
