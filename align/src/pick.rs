//! Picking, not interpolating: for a stream whose samples must not be
//! blended (a camera frame), each step of a part takes one whole sample,
//! the nearest in time or the latest at or before the step, within a
//! tolerance. A step with no sample within the tolerance is a miss; a miss
//! is handled as a gap is: [`split_at_misses`] cuts the part there, or the
//! caller fails with [`Error::NoSampleNear`].

use crate::{DroppedPart, Error, Part, Result};

/// Which sample a step takes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pick {
    /// The sample nearest the step; of two equally near, the earlier.
    Nearest,
    /// The latest sample at or before the step (what was on screen).
    Previous,
}

/// How to pick one stream's samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PickSpec {
    /// Nearest or previous.
    pub pick: Pick,
    /// A sample further than this from the step does not count, ns (>= 0).
    pub tolerance_ns: i64,
}

/// One step's choice.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Chosen {
    /// The sample's index in the stream.
    pub index: usize,
    /// `step - sample stamp`, ns: positive when the sample is earlier.
    pub offset_ns: i64,
}

/// For each of `steps` (strictly increasing), the sample of `stamp_ns`
/// (strictly increasing) that `spec` picks, or `None` when no sample is
/// within the tolerance. One merge pass: O(steps + samples).
pub fn pick(stamp_ns: &[i64], steps: &[i64], spec: &PickSpec) -> Vec<Option<Chosen>> {
    let mut out = Vec::with_capacity(steps.len());
    // `next`: the first sample after the step (samples before it are <= step).
    let mut next = 0;
    for &step in steps {
        while next < stamp_ns.len() && stamp_ns[next] <= step {
            next += 1;
        }
        let before = next.checked_sub(1);
        let candidate = match spec.pick {
            Pick::Previous => before,
            Pick::Nearest => match (before, stamp_ns.get(next)) {
                (Some(b), Some(&after)) => {
                    // Ties go to the earlier sample.
                    if after - step < step - stamp_ns[b] {
                        Some(next)
                    } else {
                        Some(b)
                    }
                }
                (Some(b), None) => Some(b),
                (None, Some(_)) => Some(next),
                (None, None) => None,
            },
        };
        out.push(candidate.and_then(|index| {
            let offset_ns = step - stamp_ns[index];
            (offset_ns.unsigned_abs() <= spec.tolerance_ns.unsigned_abs())
                .then_some(Chosen { index, offset_ns })
        }));
    }
    out
}

/// The first miss of `chosen` as the error `--on-gap error` gives: which
/// stream, which step time, and how far its nearest sample was.
pub fn first_miss(
    stream: &str,
    stamp_ns: &[i64],
    steps: &[i64],
    chosen: &[Option<Chosen>],
    tolerance_ns: i64,
) -> Result<()> {
    let Some(k) = chosen.iter().position(Option::is_none) else {
        return Ok(());
    };
    let step = steps[k];
    let nearest_ns = stamp_ns.iter().map(|s| s.abs_diff(step)).min();
    Err(Error::NoSampleNear {
        stream: stream.to_owned(),
        step: k,
        start_ns: steps[0],
        step_ns: step,
        nearest_ns,
        tolerance_ns,
    })
}

/// Cuts `part` at the steps where `missed[k]` is true: each run of kept
/// steps becomes a part; runs shorter than 2 steps are dropped (and
/// listed), as pieces between gaps are.
pub fn split_at_misses(part: &Part, missed: &[bool]) -> (Vec<Part>, Vec<DroppedPart>) {
    let mut parts = Vec::new();
    let mut dropped = Vec::new();
    let mut start = 0;
    let n = part.len();
    for k in 0..=n {
        let cut = k == n || missed.get(k).copied().unwrap_or(false);
        if !cut {
            continue;
        }
        if k > start {
            let run = start..k;
            if run.len() >= 2 {
                parts.push(Part {
                    stamp_ns: part.stamp_ns[run.clone()].to_vec(),
                    width: part.width,
                    values: part.values[run.start * part.width..run.end * part.width].to_vec(),
                });
            } else {
                dropped.push(DroppedPart {
                    start_ns: part.stamp_ns[run.start],
                    end_ns: part.stamp_ns[run.end - 1],
                    steps: run.len(),
                });
            }
        }
        start = k + 1;
    }
    (parts, dropped)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    fn spec(pick: Pick, tolerance_ns: i64) -> PickSpec {
        PickSpec { pick, tolerance_ns }
    }

    #[test]
    fn nearest_previous_ties_and_tolerance() {
        let frames = [0, 33, 66, 100];
        let steps = [0, 16, 17, 50, 99, 140];
        let index = |c: Vec<Option<Chosen>>| -> Vec<Option<usize>> {
            c.into_iter().map(|c| c.map(|c| c.index)).collect()
        };
        // 16 is nearer 0, 17 nearer 33; 50 is 17 from 33 and 16 from 66.
        assert_eq!(
            index(pick(&frames, &steps, &spec(Pick::Nearest, 100))),
            [Some(0), Some(0), Some(1), Some(2), Some(3), Some(3)]
        );
        assert_eq!(
            index(pick(&frames, &steps, &spec(Pick::Previous, 100))),
            [Some(0), Some(0), Some(0), Some(1), Some(2), Some(3)]
        );
        // A tie goes to the earlier frame.
        assert_eq!(
            index(pick(&[0, 10], &[5], &spec(Pick::Nearest, 5))),
            [Some(0)]
        );
        // 140 is 40 from its frame: a miss at tolerance 39.
        let chosen = pick(&frames, &steps, &spec(Pick::Nearest, 39));
        assert_eq!(chosen[5], None);
        assert_eq!(chosen[3].unwrap().offset_ns, -16);
        let err = first_miss("/cam", &frames, &steps, &chosen, 39).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("/cam") && text.contains("0.000000140"),
            "{text}"
        );
        assert!(text.contains("0.000000040 s away"), "{text}");
        assert!(
            text.contains("of step 5 at 0.000 s into the aligned recording"),
            "{text}"
        );
        assert!(text.contains("setting `on_gap=split`"), "{text}");
        // Before the first frame there is nothing previous.
        assert_eq!(index(pick(&[10], &[5], &spec(Pick::Previous, 100))), [None]);
    }

    #[test]
    fn misses_split_a_part_and_short_runs_are_dropped() {
        let part = Part {
            stamp_ns: (0..7).collect(),
            width: 1,
            values: (0..7).map(f64::from).collect(),
        };
        let missed = [false, false, true, false, true, false, false];
        let (parts, dropped) = split_at_misses(&part, &missed);
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0].stamp_ns, [0, 1]);
        assert_eq!(parts[1].values, [5.0, 6.0]);
        assert_eq!(dropped.len(), 1);
        assert_eq!((dropped[0].start_ns, dropped[0].steps), (3, 1));
    }

    proptest! {
        /// The merge pass picks what a search over every sample picks.
        #[test]
        fn pick_matches_a_brute_force_search(
            gaps in prop::collection::vec(1i64..50, 1..30),
            step_gaps in prop::collection::vec(1i64..40, 1..30),
            start in -100i64..100,
            tolerance in 0i64..60,
            previous in any::<bool>(),
        ) {
            let mut frames = vec![0i64];
            for g in gaps { frames.push(frames[frames.len() - 1] + g); }
            let mut steps = vec![start];
            for g in step_gaps { steps.push(steps[steps.len() - 1] + g); }
            let policy = if previous { Pick::Previous } else { Pick::Nearest };
            let got = pick(&frames, &steps, &spec(policy, tolerance));
            for (k, &step) in steps.iter().enumerate() {
                let want = match policy {
                    Pick::Previous => frames.iter().rposition(|&f| f <= step),
                    // min_by_key keeps the first of equal keys: the earlier frame.
                    Pick::Nearest => (0..frames.len()).min_by_key(|&i| frames[i].abs_diff(step)),
                }
                .filter(|&i| frames[i].abs_diff(step) <= tolerance as u64);
                prop_assert_eq!(got[k].map(|c| c.index), want, "step {}", step);
                if let Some(c) = got[k] {
                    prop_assert_eq!(c.offset_ns, step - frames[c.index]);
                }
            }
        }
    }
}
