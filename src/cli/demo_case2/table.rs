//! The Table V-style summary of `demo --case2`, from results.json.

use std::fmt::Write as _;

use serde_json::Value;

fn pct(acc: &Value) -> String {
    let f = |k: &str| {
        acc[k]
            .as_f64()
            .map_or("-".to_owned(), |v| format!("{:.0}%", v * 100.0))
    };
    format!("{} / {} / {}", f("command"), f("verb"), f("noun"))
}

fn num(v: &Value, digits: usize) -> String {
    v.as_f64()
        .map_or("-".to_owned(), |x| format!("{x:.digits$}"))
}

/// One study's table: every model's fit and every recognition method,
/// with the raw-motion baseline.
fn study(out: &mut String, title: &str, r: &Value) {
    let _ = writeln!(
        out,
        "\n{title}: {} training and {} held-out demonstrations. Recognition is command / verb / noun accuracy.\n",
        r["sequences"]["train"], r["sequences"]["heldout"]
    );
    let _ = writeln!(
        out,
        "| model | train RMSE | train RMSE, data units | held-out RMSE (p = 0) | candidates | nearest | output | ms per batch step | GD steps (stopped by) | wall, min | loss rises | sd log10 loss, last half |"
    );
    let _ = writeln!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for model in ["mtrnn", "mtgru"] {
        let m = &r["models"][model];
        let rec = &m["recognition"];
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} ({}) | {} | {} | {} |",
            model.to_uppercase(),
            num(&m["train_rmse"], 4),
            num(&m["train_rmse_data"], 3),
            num(&m["heldout_rmse"], 4),
            pct(&rec["candidates"]),
            pct(&rec["nearest"]),
            pct(&rec["output"]),
            num(&m["ms_per_step"], 1),
            m["gd_steps"],
            m["stopped"]["reason"].as_str().unwrap_or("-"),
            num(&(m["wall_s"].as_f64().map(|s| s / 60.0).into()), 1),
            m["convergence"]["loss_rises"],
            num(&m["convergence"]["log10_loss_sd_last_half"], 3),
        );
    }
    let _ = writeln!(
        out,
        "| raw-motion nearest neighbour (no model) | | | | {} | | | | | | | |",
        pct(&r["baseline"]["raw_nearest"])
    );
}

pub fn render(results: &Value) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "Case 2 (Table V style) on SYNTHETIC iCub demonstrations, budget {}: verbs {}, objects {}, {} locations, {} repeats (the last held out), seed {}; {}% of each demonstration observed.",
        results["budget"].as_str().unwrap_or("?"),
        results["set"]["verbs"].as_str().unwrap_or("?"),
        results["set"]["objects"].as_str().unwrap_or("?"),
        results["set"]["locations"],
        results["set"]["repeats"],
        results["set"]["seed"],
        results["observed"].as_f64().unwrap_or(0.0) * 100.0,
    );
    study(&mut out, "Held-out repeat", results);
    for model in ["mtrnn", "mtgru"] {
        if let Some(t) =
            results["models"][model]["recognition_train_observed_fully"].get("candidates")
        {
            let _ = writeln!(
                out,
                "\n{} on training demonstrations, fully observed (candidates): {}",
                model.to_uppercase(),
                pct(t)
            );
        }
    }
    if !results["heldout_location"].is_null() {
        let loc = &results["heldout_location"];
        study(
            &mut out,
            &format!(
                "Held-out location {} (trained on the others)",
                loc["location"]
            ),
            loc,
        );
    }
    if results["budget"] == "paper" {
        let _ = writeln!(
            out,
            "\nThe paper's Table V (its recordings, a GRID K520 GPU): RMS 1.5212 (MTRNN) and 1.3677 (MTGRU); time per GD 31.79 and 62.54 ms."
        );
        out.push_str(&super::claims::render(results));
    }
    let _ = writeln!(
        out,
        "\nRMSE is per element in model units (the normalised scale the model trains on), and in data\n\
         units (degrees for the joints). The data are synthetic (`mtdata synth icub`), not the paper's recordings, and the paper does not define its error measure, so the paper's\n\
         errors are not comparable. A batch step runs every training sequence once. Total time {} s.",
        num(&results["wall_s"], 0)
    );
    out
}
