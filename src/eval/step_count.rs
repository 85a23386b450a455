//! Step-count evaluation on the Oxford step-counter traces (`../shared/data/oxford-steps`, native only).
//!
//! The folder holds one sub-folder per trace (`<phone>_<person>_<floor>_<position>_<n>`, with an
//! `accelerometer.csv.gz`) and a `stats.csv` whose `steps` column is the true count of each trace.
//! Each trace is run through the handheld method once per [`StepMethod`], and
//! the relative count error `|count − truth| / truth` is averaged per trace, per carrying position,
//! over the tuning split (traces ending in `_1`, the only ones the windowed defaults were tuned
//! on), over the held-out split (`_2`, `_3`, `_4`) and over all traces.
//!
//! Position names are compared case-insensitively (`stats.csv` writes both `Armband` and `ArmBand`)
//! and reported in lower case.

use super::EvalError;
use crate::io::{read_log_file, FileError, ReaderSettings};
use crate::nav::{HandheldSettings, NavSettings, Replay};
use crate::sample::Recording;
use crate::settings::SettingsError;
use crate::steps::StepMethod;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// One row of `stats.csv`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct OxfordTruth {
    /// Trace folder name.
    pub trace: String,
    /// Carrying position, lower case (`inhand`, `frontpocket`, ...).
    pub position: String,
    /// True step count.
    pub steps: u64,
}

/// Which split a trace belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Split {
    /// Name ends in `_1`: used to choose the windowed detector's defaults.
    Tuning,
    /// Any other repetition: not used for tuning.
    HeldOut,
}

impl Split {
    /// The split of trace `name`.
    pub fn of(name: &str) -> Split {
        if name.ends_with("_1") {
            Split::Tuning
        } else {
            Split::HeldOut
        }
    }
}

/// Parses `stats.csv`: a `#`-prefixed header naming the columns (`dir`, `position`, `steps` are used).
pub fn read_stats(text: &str) -> Result<Vec<OxfordTruth>, crate::io::ParseError> {
    use crate::io::ParseError;
    let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
    let (_, header) = lines.next().ok_or_else(|| ParseError::new(0, "empty stats.csv"))?;
    let names: Vec<String> = header.trim_start_matches('#').split(',').map(|h| h.trim().to_ascii_lowercase()).collect();
    let col = |n: &str| {
        names.iter().position(|h| h == n).ok_or_else(|| ParseError::new(1, format!("stats.csv header has no '{n}' column")))
    };
    let (dir, pos, steps) = (col("dir")?, col("position")?, col("steps")?);
    let mut out = Vec::new();
    for (i, line) in lines {
        let f: Vec<&str> = line.split(',').map(str::trim).collect();
        let get = |c: usize| f.get(c).copied().ok_or_else(|| ParseError::new(i + 1, format!("missing column {}", c + 1)));
        let s = get(steps)?;
        let steps = s.parse::<u64>().map_err(|_| ParseError::new(i + 1, format!("steps: '{s}' is not a count")))?;
        if steps == 0 {
            return Err(ParseError::new(i + 1, "steps: a true count of 0 cannot score a relative error"));
        }
        out.push(OxfordTruth { trace: get(dir)?.to_string(), position: get(pos)?.to_ascii_lowercase(), steps });
    }
    Ok(out)
}

/// Reads one trace folder's `accelerometer.csv.gz`.
pub fn read_trace(trace_dir: &Path) -> Result<Recording, FileError> {
    read_log_file(&trace_dir.join("accelerometer.csv.gz"), &ReaderSettings::default())
}

/// Steps the handheld method counts over `recording` with `settings`.
pub fn count_steps(recording: &Recording, settings: HandheldSettings) -> Result<u64, SettingsError> {
    Ok(Replay::run(recording, &NavSettings::Handheld(settings))?.summary().steps)
}

/// Result of one trace.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TraceResult {
    /// Trace folder name.
    pub trace: String,
    /// Carrying position (lower case).
    pub position: String,
    /// Tuning or held-out.
    pub split: Split,
    /// True step count.
    pub truth_steps: u64,
    /// Count per method (`thesis`, `windowed`).
    pub counts: BTreeMap<String, u64>,
    /// `|count − truth| / truth` per method.
    pub rel_error: BTreeMap<String, f64>,
}

/// Mean relative error of a group of traces.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct GroupError {
    /// Traces in the group.
    pub traces: usize,
    /// Mean of `|count − truth| / truth` per method.
    pub mean_rel_error: BTreeMap<String, f64>,
}

/// The whole evaluation (what `inav steps --oxford DIR --json` prints).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct OxfordReport {
    /// Per trace, in `stats.csv` order.
    pub traces: Vec<TraceResult>,
    /// Per carrying position.
    pub by_position: BTreeMap<String, GroupError>,
    /// Traces ending in `_1` (the windowed detector was tuned on these).
    pub tuning: GroupError,
    /// The other traces (never used for tuning).
    pub held_out: GroupError,
    /// All traces.
    pub overall: GroupError,
    /// Traces listed in `stats.csv` that could not be read, with the reason.
    pub failed: Vec<(String, String)>,
}

fn group<'a>(rs: impl Iterator<Item = &'a TraceResult>) -> GroupError {
    let mut g = GroupError::default();
    for r in rs {
        g.traces += 1;
        for (m, e) in &r.rel_error {
            *g.mean_rel_error.entry(m.clone()).or_default() += e;
        }
    }
    for v in g.mean_rel_error.values_mut() {
        *v /= g.traces as f64;
    }
    g
}

/// Scores already-counted traces: groups per position, split and overall.
pub fn build_report(traces: Vec<TraceResult>, failed: Vec<(String, String)>) -> OxfordReport {
    let mut positions: Vec<&str> = traces.iter().map(|t| t.position.as_str()).collect();
    positions.sort();
    positions.dedup();
    let by_position =
        positions.iter().map(|p| (p.to_string(), group(traces.iter().filter(|t| t.position == *p)))).collect();
    OxfordReport {
        by_position,
        tuning: group(traces.iter().filter(|t| t.split == Split::Tuning)),
        held_out: group(traces.iter().filter(|t| t.split == Split::HeldOut)),
        overall: group(traces.iter()),
        traces,
        failed,
    }
}

/// Runs every trace of the Oxford folder `dir` with both step detectors (other stages as in
/// `settings`) and scores the counts against `stats.csv`. Unreadable traces are listed in
/// [`OxfordReport::failed`]; a missing or malformed `stats.csv` is an error.
pub fn eval_oxford(dir: &Path, settings: &HandheldSettings) -> Result<OxfordReport, EvalError> {
    let stats = dir.join("stats.csv");
    let file_error = |message: String, line: usize| FileError { path: stats.display().to_string(), message, line };
    let text = std::fs::read_to_string(&stats).map_err(|e| file_error(e.to_string(), 0))?;
    let truth = read_stats(&text).map_err(|e| file_error(e.to_string(), e.line))?;
    let (mut traces, mut failed) = (Vec::new(), Vec::new());
    for t in truth {
        let rec = match read_trace(&dir.join(&t.trace)) {
            Ok(r) => r,
            Err(e) => {
                failed.push((t.trace.clone(), e.to_string()));
                continue;
            }
        };
        let (mut counts, mut rel_error) = (BTreeMap::new(), BTreeMap::new());
        for m in StepMethod::ALL {
            let n = count_steps(&rec, HandheldSettings { step_method: m, ..*settings })?;
            counts.insert(m.name().to_string(), n);
            rel_error.insert(m.name().to_string(), (n as f64 - t.steps as f64).abs() / t.steps as f64);
        }
        traces.push(TraceResult { split: Split::of(&t.trace), trace: t.trace, position: t.position, truth_steps: t.steps, counts, rel_error });
    }
    Ok(build_report(traces, failed))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_parse_and_report_groups() {
        let text = "#dir, user, phone, position, surface, duration(s), steps \nA_1, J, P, ArmBand, Hard, 10, 100\nA_2, J, P, Armband, Hard, 10, 200\n";
        let t = read_stats(text).unwrap();
        assert_eq!(t[1], OxfordTruth { trace: "A_2".into(), position: "armband".into(), steps: 200 });
        assert!(read_stats("#dir, position\nA_1, x\n").is_err());
        assert_eq!(read_stats("#dir, position, steps\nA_1, x, many\n").unwrap_err().line, 2);
        let mk = |name: &str, e: f64| TraceResult {
            trace: name.into(),
            position: "armband".into(),
            split: Split::of(name),
            truth_steps: 100,
            counts: BTreeMap::new(),
            rel_error: [("windowed".to_string(), e)].into_iter().collect(),
        };
        let r = build_report(vec![mk("A_1", 0.1), mk("A_2", 0.3), mk("A_3", 0.5)], vec![]);
        assert_eq!(r.tuning.traces, 1);
        assert!((r.held_out.mean_rel_error["windowed"] - 0.4).abs() < 1e-12);
        assert!((r.overall.mean_rel_error["windowed"] - 0.3).abs() < 1e-12);
        assert_eq!(r.by_position["armband"].traces, 3);
    }
}
