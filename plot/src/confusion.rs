//! Confusion matrices of a recognition (`mtdata recognize RUN DATASET
//! --json`): one per slot side by side (verbs and nouns for Table III),
//! rows the recorded word, columns the decoded one, each cell shaded by its
//! count with the count in it.
//!
//! [`Confusion::from_json`] is the pure part: it reads the report's
//! `method`, its `slots` (`["verb", "noun"]` when absent, as reports before
//! named slots), and, per entry of `sequences`, `recorded_<slot>` and
//! `decoded_<slot>` for each slot (each a string or null; other keys are
//! ignored). A word counts only where it was recorded; a null decoded word
//! goes to the column [`NONE`].

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use serde_json::Value;

use super::charts::DrawResult;
use super::{FAMILY, PlotError, Result, ensure_dir};

/// The column of sequences whose word was not decoded (null).
pub const NONE: &str = "(none)";

/// Pixel size of `confusion.png` and `confusion.svg` with two slots: room
/// for Table III's 9 words plus [`NONE`] per panel, "slide right" the
/// longest label. Each slot past two widens it by one panel.
pub const SIZE: (u32, u32) = (1600, 800);

/// Counts of (recorded, decoded) pairs of one part of the command.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Matrix {
    /// The recorded words, sorted.
    pub rows: Vec<String>,
    /// `rows` in the same order (so the diagonal is the hits), then the
    /// decoded words never recorded, sorted, then [`NONE`] when a decoded
    /// word was null.
    pub columns: Vec<String>,
    /// `counts[row][column]`.
    pub counts: Vec<Vec<usize>>,
}

impl Matrix {
    /// Counts `(recorded, decoded)` pairs; pairs without a recorded word
    /// are not counted.
    pub fn count<'a>(pairs: impl IntoIterator<Item = (Option<&'a str>, Option<&'a str>)>) -> Self {
        let pairs: Vec<(&str, Option<&str>)> = pairs
            .into_iter()
            .filter_map(|(r, d)| Some((r?, d)))
            .collect();
        let rows: Vec<String> = pairs
            .iter()
            .map(|p| p.0)
            .collect::<BTreeSet<_>>()
            .into_iter()
            .map(str::to_owned)
            .collect();
        let extra: BTreeSet<&str> = pairs
            .iter()
            .filter_map(|p| p.1)
            .filter(|d| !rows.iter().any(|r| r == d))
            .collect();
        let mut columns = rows.clone();
        columns.extend(extra.into_iter().map(str::to_owned));
        if pairs.iter().any(|p| p.1.is_none()) {
            columns.push(NONE.to_owned());
        }
        let mut counts = vec![vec![0; columns.len()]; rows.len()];
        let at = |words: &[String], w: &str| words.iter().position(|x| x == w);
        for (recorded, decoded) in pairs {
            let r = at(&rows, recorded);
            let c = at(&columns, decoded.unwrap_or(NONE));
            if let (Some(r), Some(c)) = (r, c)
                && let Some(cell) = counts.get_mut(r).and_then(|row| row.get_mut(c))
            {
                *cell += 1;
            }
        }
        Self {
            rows,
            columns,
            counts,
        }
    }

    /// Sequences decoded as recorded (the diagonal).
    pub fn correct(&self) -> usize {
        self.counts
            .iter()
            .enumerate()
            .filter_map(|(i, row)| row.get(i))
            .sum()
    }

    /// Sequences counted (those with a recorded word).
    pub fn total(&self) -> usize {
        self.counts.iter().flatten().sum()
    }

    /// `"94% (17/18)"`, or `"none recorded"`.
    pub fn share(&self) -> String {
        match self.total() {
            0 => "none recorded".into(),
            n => {
                let k = self.correct();
                format!("{:.0}% ({k}/{n})", 100.0 * k as f64 / n as f64)
            }
        }
    }

    /// `"verb 94% (17/18)"`, or `"no verb recorded"`.
    pub fn accuracy(&self, part: &str) -> String {
        match self.total() {
            0 => format!("no {part} recorded"),
            _ => format!("{part} {}", self.share()),
        }
    }
}

/// A recognition report's confusion matrices.
#[derive(Debug, Clone, PartialEq)]
pub struct Confusion {
    /// The report's `method`.
    pub method: String,
    /// Per slot, in slot order: its name and recorded against decoded words.
    pub slots: Vec<(String, Matrix)>,
    /// The fraction of each sequence observed (`observed`), when given.
    pub observed: Option<f64>,
    /// Sequences that were in the run's training data, and all
    /// (`judged.trained`, `judged.sequences`), when given.
    pub trained: Option<(usize, usize)>,
    /// Sequences left out as not judgeable (`judgeable: false`).
    pub not_judgeable: usize,
}

/// What a JSON value is, for messages.
fn kind(v: &Value) -> String {
    match v {
        Value::Null => "null".into(),
        Value::Bool(b) => b.to_string(),
        Value::Number(n) => n.to_string(),
        Value::String(s) => format!("{s:?}"),
        Value::Array(_) => "an array".into(),
        Value::Object(_) => "an object".into(),
    }
}

impl Confusion {
    /// The matrix of the slot called `name`.
    pub fn slot(&self, name: &str) -> Option<&Matrix> {
        self.slots.iter().find(|(s, _)| s == name).map(|(_, m)| m)
    }

    /// Counts the matrices of a `recognize --json` report. The error says
    /// what is wrong and where (`sequences[3].decoded_noun`).
    pub fn from_json(text: &str) -> std::result::Result<Self, String> {
        let v: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
        let Value::Object(top) = &v else {
            return Err(format!(
                "expected an object with `method` and `sequences`, found {}",
                kind(&v)
            ));
        };
        let method = match top.get("method") {
            Some(Value::String(s)) => s.clone(),
            Some(other) => return Err(format!("`method` is {}, expected a string", kind(other))),
            None => return Err("`method` is missing".into()),
        };
        let sequences = match top.get("sequences") {
            Some(Value::Array(a)) => a,
            Some(other) => {
                return Err(format!("`sequences` is {}, expected an array", kind(other)));
            }
            None => return Err("`sequences` is missing".into()),
        };
        let names: Vec<String> = match top.get("slots") {
            None => vec!["verb".into(), "noun".into()],
            Some(Value::Array(a)) if !a.is_empty() && a.iter().all(Value::is_string) => a
                .iter()
                .filter_map(|s| s.as_str().map(str::to_owned))
                .collect(),
            Some(other) => {
                return Err(format!(
                    "`slots` is {}, expected a non-empty array of slot names",
                    kind(other)
                ));
            }
        };
        // Per slot, the report's two fields: recorded, then decoded.
        let fields: Vec<String> = names
            .iter()
            .flat_map(|s| [format!("recorded_{s}"), format!("decoded_{s}")])
            .collect();
        let mut words: Vec<Vec<Option<&str>>> = Vec::with_capacity(sequences.len());
        let mut not_judgeable = 0;
        for (i, s) in sequences.iter().enumerate() {
            let Value::Object(s) = s else {
                return Err(format!("sequences[{i}] is {}, expected an object", kind(s)));
            };
            // A recorded command the method could not answer is neither
            // right nor wrong: it stays out of the matrices.
            if s.get("judgeable") == Some(&Value::Bool(false)) {
                not_judgeable += 1;
                continue;
            }
            let mut row = vec![None; fields.len()];
            for (slot, field) in row.iter_mut().zip(&fields) {
                *slot = match s.get(field) {
                    Some(Value::String(w)) => Some(w.as_str()),
                    Some(Value::Null) => None,
                    Some(other) => {
                        return Err(format!(
                            "sequences[{i}].{field} is {}, expected a string or null",
                            kind(other)
                        ));
                    }
                    None => {
                        return Err(format!(
                            "sequences[{i}].{field} is missing (a string, or null)"
                        ));
                    }
                };
            }
            words.push(row);
        }
        let slots: Vec<(String, Matrix)> = names
            .iter()
            .enumerate()
            .map(|(k, name)| {
                let m = Matrix::count(words.iter().map(|w| (w[2 * k], w[2 * k + 1])));
                (name.clone(), m)
            })
            .collect();
        if slots.iter().all(|(_, m)| m.total() == 0) {
            return Err(format!(
                "none of its {} sequences has a recorded {}, so there is nothing to count",
                sequences.len(),
                names.join(" or ")
            ));
        }
        let count = |v: &Value| v.as_u64().and_then(|n| usize::try_from(n).ok());
        let judged = top.get("judged");
        let trained = judged.and_then(|j| Some((count(&j["trained"])?, count(&j["sequences"])?)));
        Ok(Self {
            method,
            slots,
            observed: top.get("observed").and_then(Value::as_f64),
            trained,
            not_judgeable,
        })
    }

    /// Reads and counts the report at `path`.
    pub fn read(path: &Path) -> Result<Self> {
        let bad = |message: String| PlotError::Recognition {
            message,
            path: path.to_path_buf(),
        };
        let text =
            std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read it: {e}")))?;
        Self::from_json(&text).map_err(bad)
    }

    /// `"PREFIX, METHOD: verb 94% (17/18), noun 89% (16/18)"`.
    pub fn title(&self, prefix: &str) -> String {
        let parts: Vec<String> = self.slots.iter().map(|(s, m)| m.accuracy(s)).collect();
        format!("{prefix}, {}: {}", self.method, parts.join(", "))
    }

    /// The figure's pixel size: [`SIZE`], one panel wider per slot past two.
    pub fn size(&self) -> (u32, u32) {
        let panels = u32::try_from(self.slots.len().max(2)).unwrap_or(2);
        (SIZE.0 / 2 * panels, SIZE.1)
    }

    /// What was judged, for a line under the title: `"first 50% of each
    /// sequence observed; held out (none in the training data)"`.
    pub fn judged(&self) -> String {
        let mut parts = Vec::new();
        if let Some(o) = self.observed {
            parts.push(format!("first {:.0}% of each sequence observed", o * 100.0));
        }
        match self.trained {
            Some((0, _)) => parts.push("held out (none in the training data)".to_owned()),
            Some((t, n)) if t == n => {
                parts.push("the TRAINING data, not held out".to_owned());
            }
            Some((t, n)) => parts.push(format!("{t} of {n} in the training data")),
            None => {}
        }
        if self.not_judgeable > 0 {
            parts.push(format!(
                "{} not judgeable (no candidate)",
                self.not_judgeable
            ));
        }
        parts.join("; ")
    }
}

/// White to the palette's blue as `count / max` goes from 0 to 1.
fn shade(count: usize, max: usize) -> RGBColor {
    let t = if max == 0 {
        0.0
    } else {
        count as f64 / max as f64
    };
    let mix = |blue: u8| (255.0 + t * (f64::from(blue) - 255.0)).round() as u8;
    RGBColor(mix(31), mix(119), mix(180))
}

/// An axis of `n` cells, `[i, i + 1]` for cell i, with a tick at each
/// cell's centre: where the labels go. (plotters' segmented axes are
/// inclusive and cannot hold one cell; its own key points cannot be used
/// with a label formatter.)
struct Cells(usize);

impl Ranged for Cells {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let share = v / self.0.max(1) as f64;
        limit.0 + (f64::from(limit.1 - limit.0) * share).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, _hint: Hint) -> Vec<f64> {
        (0..self.0).map(|i| i as f64 + 0.5).collect()
    }

    fn range(&self) -> std::ops::Range<f64> {
        0.0..self.0 as f64
    }
}

/// One matrix on `area`: `part` is the slot's name ("verb", "noun", ...).
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    part: &str,
    m: &Matrix,
) -> DrawResult<DB> {
    let caption = format!("{part}s: {}", m.share());
    let (n_rows, n_cols) = (m.rows.len(), m.columns.len());
    if n_rows == 0 {
        let area = area.titled(&caption, (FAMILY, 16))?;
        let (w, h) = area.dim_in_pixel();
        area.draw(&Text::new(
            format!("no sequence has a recorded {part}"),
            (w as i32 / 2, h as i32 / 2),
            (FAMILY, 14)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Center, VPos::Center)),
        ))?;
        return Ok(());
    }
    // Cell (row, column) spans [c, c + 1] x [y, y + 1] with row 0 at the
    // top; the tick of each label is at its cell's centre.
    let y_of = |row: usize| (n_rows - 1 - row) as f64;
    let word = |words: &[String], v: f64| match v.floor() {
        i if i >= 0.0 => words.get(i as usize).cloned().unwrap_or_default(),
        _ => String::new(),
    };
    let label_size = if n_cols > 7 { 12 } else { 14 };
    let mut chart = ChartBuilder::on(area)
        .caption(&caption, (FAMILY, 16))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(95)
        .build_cartesian_2d(Cells(n_cols), Cells(n_rows))?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_label_formatter(&|v| word(&m.columns, *v))
        .y_label_formatter(&|v| word(&m.rows, n_rows as f64 - 1.0 - v.floor()))
        .x_desc(format!("decoded {part}"))
        .y_desc(format!("recorded {part}"))
        .label_style((FAMILY, label_size))
        .axis_desc_style((FAMILY, 14))
        .draw()?;
    let max = m.counts.iter().flatten().copied().max().unwrap_or(0);
    let cells = || {
        m.counts
            .iter()
            .enumerate()
            .flat_map(|(r, row)| row.iter().enumerate().map(move |(c, &n)| (r, c, n)))
    };
    let corners = |r: usize, c: usize| {
        let (x, y) = (c as f64, y_of(r));
        [(x, y), (x + 1.0, y + 1.0)]
    };
    chart.draw_series(
        cells().map(|(r, c, n)| Rectangle::new(corners(r, c), shade(n, max).filled())),
    )?;
    // A thin grid, and a dark frame on the diagonal (the hits).
    chart.draw_series(cells().map(|(r, c, _)| {
        let style = if r == c {
            BLACK.mix(0.8).stroke_width(2)
        } else {
            BLACK.mix(0.15).stroke_width(1)
        };
        Rectangle::new(corners(r, c), style)
    }))?;
    let centred = Pos::new(HPos::Center, VPos::Center);
    chart.draw_series(cells().map(|(r, c, n)| {
        let colour = match n {
            0 => BLACK.mix(0.3),
            _ if 2 * n > max => WHITE.mix(1.0),
            _ => BLACK.mix(0.9),
        };
        Text::new(
            n.to_string(),
            (c as f64 + 0.5, y_of(r) + 0.5),
            (FAMILY, 16).into_font().color(&colour).pos(centred),
        )
    }))?;
    Ok(())
}

/// Every slot's matrix side by side under `title`.
pub fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    c: &Confusion,
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let root = root.titled(title, (FAMILY, 22))?;
    let judged = c.judged();
    let root = if judged.is_empty() {
        root
    } else {
        root.titled(&judged, (FAMILY, 14))?
    };
    let areas = root.split_evenly((1, c.slots.len().max(1)));
    for (area, (part, m)) in areas.iter().zip(&c.slots) {
        panel(area, part, m)?;
    }
    Ok(())
}

/// Draws `DIR/confusion.png` and `DIR/confusion.svg`; `prefix` starts the
/// title (the model kind). Returns both paths.
pub fn plot(c: &Confusion, prefix: &str, dir: &Path) -> Result<Vec<PathBuf>> {
    ensure_dir(dir)?;
    let title = c.title(prefix);
    Ok(crate::plot_both!(
        dir,
        "confusion",
        "the confusion matrices",
        c.size(),
        |root: &DrawingArea<_, Shift>| draw(root, &title, c)
    ))
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn seq(rv: Option<&str>, dv: Option<&str>, rn: Option<&str>, dn: Option<&str>) -> Value {
        serde_json::json!({
            "sequence": "s",
            "recorded_verb": rv, "decoded_verb": dv,
            "recorded_noun": rn, "decoded_noun": dn,
        })
    }

    /// Five sequences, counted by hand:
    /// - verbs: (push, push), (push, lift), (lift, lift), (lift, null);
    ///   the fifth has no recorded verb and is not counted. Rows lift,
    ///   push; columns lift, push, (none); hits 2 of 4.
    /// - nouns: (ball, ball) x 2, (cup, ball), (cup, car), (ball, null);
    ///   car was decoded but never recorded, so it is a column after the
    ///   rows. Hits 2 of 5.
    #[test]
    fn counts_only_recorded_words() {
        let report = serde_json::json!({
            "method": "candidates",
            "accuracy": {"verb": 0.5},
            "sequences": [
                seq(Some("push"), Some("push"), Some("ball"), Some("ball")),
                seq(Some("push"), Some("lift"), Some("ball"), Some("ball")),
                seq(Some("lift"), Some("lift"), Some("cup"), Some("ball")),
                seq(Some("lift"), None, Some("cup"), Some("car")),
                seq(None, Some("push"), Some("ball"), None),
            ],
        });
        let c = Confusion::from_json(&report.to_string()).unwrap();
        assert_eq!(c.method, "candidates");
        let (verbs, nouns) = (c.slot("verb").unwrap(), c.slot("noun").unwrap());
        assert_eq!(verbs.rows, ["lift", "push"]);
        assert_eq!(verbs.columns, ["lift", "push", NONE]);
        assert_eq!(verbs.counts, [[1, 0, 1], [1, 1, 0]]);
        assert_eq!((verbs.correct(), verbs.total()), (2, 4));
        assert_eq!(nouns.rows, ["ball", "cup"]);
        assert_eq!(nouns.columns, ["ball", "cup", "car", NONE]);
        assert_eq!(nouns.counts, [[2, 0, 0, 1], [1, 0, 1, 0]]);
        assert_eq!((nouns.correct(), nouns.total()), (2, 5));
        assert_eq!(
            c.title("MTRNN"),
            "MTRNN, candidates: verb 50% (2/4), noun 40% (2/5)"
        );
    }

    #[test]
    fn a_part_never_recorded_is_said_so() {
        let report = serde_json::json!({
            "method": "output",
            "sequences": [seq(Some("push"), Some("push"), None, Some("ball"))],
        });
        let c = Confusion::from_json(&report.to_string()).unwrap();
        let (verbs, nouns) = (c.slot("verb").unwrap(), c.slot("noun").unwrap());
        assert_eq!(nouns.total(), 0);
        assert_eq!(nouns.accuracy("noun"), "no noun recorded");
        assert_eq!(nouns.share(), "none recorded");
        assert_eq!(verbs.accuracy("verb"), "verb 100% (1/1)");
    }

    /// A report of named slots: one matrix per slot, in the report's order.
    #[test]
    fn a_report_of_named_slots_has_a_matrix_per_slot() {
        let s = |v: &str, c: &str, dc: &str, m: &str| {
            serde_json::json!({
                "recorded_verb": v, "decoded_verb": v,
                "recorded_colour": c, "decoded_colour": dc,
                "recorded_manner": m, "decoded_manner": m,
            })
        };
        let report = serde_json::json!({
            "method": "candidates",
            "slots": ["verb", "colour", "manner"],
            "sequences": [s("lift", "red", "red", "fast"), s("push", "blue", "red", "slowly")],
        });
        let c = Confusion::from_json(&report.to_string()).unwrap();
        let names: Vec<&str> = c.slots.iter().map(|(s, _)| s.as_str()).collect();
        assert_eq!(names, ["verb", "colour", "manner"]);
        assert_eq!(
            c.title("MTGRU"),
            "MTGRU, candidates: verb 100% (2/2), colour 50% (1/2), manner 100% (2/2)"
        );
        assert_eq!(c.size(), (2400, 800));
        let mut missing = report.clone();
        missing["sequences"][1]
            .as_object_mut()
            .unwrap()
            .remove("decoded_manner");
        let e = Confusion::from_json(&missing.to_string()).unwrap_err();
        assert!(e.contains("sequences[1].decoded_manner is missing"), "{e}");
        let mut bad = report;
        bad["slots"] = serde_json::json!("verb");
        let e = Confusion::from_json(&bad.to_string()).unwrap_err();
        assert!(e.contains("`slots` is \"verb\", expected"), "{e}");
    }

    #[test]
    fn malformed_reports_say_what_and_where() {
        let ok = seq(Some("push"), Some("push"), None, None);
        let mut missing = ok.clone();
        missing.as_object_mut().unwrap().remove("decoded_noun");
        let mut number = ok.clone();
        number["decoded_verb"] = serde_json::json!(5);
        let cases = [
            ("{\"method\": ".to_owned(), "not JSON"),
            ("[]".to_owned(), "expected an object"),
            (
                serde_json::json!({"sequences": [ok.clone()]}).to_string(),
                "`method` is missing",
            ),
            (
                serde_json::json!({"method": 3, "sequences": []}).to_string(),
                "`method` is 3, expected a string",
            ),
            (
                serde_json::json!({"method": "m", "sequences": {}}).to_string(),
                "`sequences` is an object, expected an array",
            ),
            (
                serde_json::json!({"method": "m", "sequences": [ok.clone(), "x"]}).to_string(),
                "sequences[1] is \"x\", expected an object",
            ),
            (
                serde_json::json!({"method": "m", "sequences": [ok.clone(), missing]}).to_string(),
                "sequences[1].decoded_noun is missing",
            ),
            (
                serde_json::json!({"method": "m", "sequences": [number]}).to_string(),
                "sequences[0].decoded_verb is 5, expected a string or null",
            ),
            (
                serde_json::json!({"method": "m", "sequences": []}).to_string(),
                "none of its 0 sequences has a recorded verb or noun",
            ),
        ];
        for (text, want) in cases {
            let e = Confusion::from_json(&text).unwrap_err();
            assert!(e.contains(want), "{text}: {e}");
        }
    }

    #[test]
    fn shades_run_from_white_to_the_palette_blue() {
        assert_eq!(shade(0, 4), RGBColor(255, 255, 255));
        assert_eq!(shade(4, 4), RGBColor(31, 119, 180));
        assert_eq!(shade(0, 0), RGBColor(255, 255, 255));
    }
}
