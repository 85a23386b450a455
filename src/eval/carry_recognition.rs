//! Carrying-position recognition ([`crate::steps::carry`]) scored on people it was not fitted on
//! (native only).
//!
//! Windows come from the Oxford step-counter traces (three people, seven positions, labelled by
//! their folder names) and from the walking windows of IPIN walks (the phone held in front: all
//! `hand`). The split is by person, not by repetition: for each Oxford person, a model is fitted
//! on the two other people's windows and the IPIN tuning routes (01, 02, 21, 22, 23) and scored on
//! that person's windows (leave one person out). The IPIN held-out routes (03, 04, 24, 25, 26) are
//! scored with the model fitted on everything else, the shipped one. The step counts of
//! [`StepMethod::Auto`] are scored the same way: each person's traces with the model that never
//! saw that person.

use super::step_count::{count_steps, read_stats, read_trace};
use super::EvalError;
use crate::io::{read_log_file, FileError, ReaderSettings};
use crate::nav::HandheldSettings;
use crate::sample::{Recording, Sample};
use crate::steps::carry::{CarryClassifier, CarryFeatures, CarryModel, CarryPosition, CarrySettings};
use crate::steps::StepMethod;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The IPIN routes whose windows are fitted on; the others are held out.
pub const IPIN_TUNING_ROUTES: [&str; 5] = ["01", "02", "21", "22", "23"];

/// The walking windows' features of a recording (accelerometer samples only).
pub fn walking_windows(rec: &Recording, settings: &CarrySettings) -> Result<Vec<CarryFeatures>, crate::settings::SettingsError> {
    let mut c = CarryClassifier::new(*settings)?;
    let mut out = Vec::new();
    for s in &rec.samples {
        if let Sample::Accel(a) = s {
            if let Some((f, _)) = c.update(a.t_s, &a.accel_mps2) {
                if f.spread_mps2 >= settings.min_motion_mps2 {
                    out.push(f);
                }
            }
        }
    }
    Ok(out)
}

/// One labelled source of windows.
#[derive(Debug, Clone, Serialize)]
pub struct CarrySource {
    /// Trace folder or log file name.
    pub name: String,
    /// The person (Oxford: from the folder name; IPIN: `ipin`).
    pub person: String,
    /// The true position.
    pub position: CarryPosition,
    /// The Oxford label (`inhand`, `frontpocket`, ...) or `ipin`.
    pub label: String,
    /// Oxford: the true step count.
    pub truth_steps: Option<u64>,
    /// The walking windows.
    #[serde(skip)]
    pub windows: Vec<CarryFeatures>,
    /// Oxford: the trace itself, for the step counts (read once).
    #[serde(skip)]
    pub recording: Option<Recording>,
}

/// How one group of windows was recognised.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Recognition {
    /// Traces in the group.
    pub traces: usize,
    /// Walking windows in the group.
    pub windows: usize,
    /// Share of windows recognised as the true position.
    pub accuracy: f64,
    /// Windows per recognised position.
    pub recognised_as: BTreeMap<String, usize>,
    /// Traces whose most frequent recognised position is the true one.
    pub traces_right: usize,
}

/// Step counts of [`StepMethod::Auto`] against the fixed detectors, per Oxford position.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct AutoCounts {
    /// Traces.
    pub traces: usize,
    /// Mean `|count − truth| / truth` per method (`thesis`, `windowed`, `auto`).
    pub mean_rel_error: BTreeMap<String, f64>,
}

/// The whole report (`inav steps --oxford DIR --ipin DIR`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CarryReport {
    /// Oxford, leave one person out: per position.
    pub by_position: BTreeMap<String, Recognition>,
    /// Oxford, leave one person out: per person (all their positions).
    pub by_person: BTreeMap<String, Recognition>,
    /// IPIN held-out routes (phone in the hand), with the shipped model.
    pub ipin_held_out: Recognition,
    /// Step counts on Oxford, each person's traces with the model that never saw them.
    pub auto_counts: BTreeMap<String, AutoCounts>,
    /// The model fitted on every Oxford window and the IPIN tuning routes: what
    /// [`CarryModel::default`] ships.
    pub model: CarryModel,
}

/// The Oxford traces' windows (the person is the folder name's second part).
pub fn oxford_sources(dir: &Path, settings: &CarrySettings) -> Result<Vec<CarrySource>, EvalError> {
    let stats = dir.join("stats.csv");
    let file_error = |message: String, line: usize| FileError { path: stats.display().to_string(), message, line };
    let text = std::fs::read_to_string(&stats).map_err(|e| file_error(e.to_string(), 0))?;
    let mut out = Vec::new();
    for t in read_stats(&text).map_err(|e| file_error(e.to_string(), e.line))? {
        let Some(position) = CarryPosition::of_oxford_label(&t.position) else { continue };
        let rec = read_trace(&dir.join(&t.trace))?;
        out.push(CarrySource {
            person: t.trace.split('_').nth(1).unwrap_or("").to_string(),
            windows: walking_windows(&rec, settings)?,
            recording: Some(rec),
            name: t.trace,
            position,
            label: t.position,
            truth_steps: Some(t.steps),
        });
    }
    Ok(out)
}

/// The IPIN logs' walking windows, all `hand`; `true` in the pair for a tuning route.
pub fn ipin_sources(files: &[PathBuf], settings: &CarrySettings) -> Result<Vec<(bool, CarrySource)>, EvalError> {
    let mut out = Vec::new();
    for f in files {
        let rec = read_log_file(f, &ReaderSettings::default())?;
        let name = f.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        let tuning = IPIN_TUNING_ROUTES.iter().any(|r| name.contains(&format!("Trial{r}_")));
        let windows = walking_windows(&rec, settings)?;
        out.push((tuning, CarrySource { name, person: "ipin".into(), position: CarryPosition::Hand, label: "ipin".into(), truth_steps: None, windows, recording: None }));
    }
    Ok(out)
}

fn labelled<'a>(sources: impl Iterator<Item = &'a CarrySource>) -> Vec<(CarryPosition, CarryFeatures)> {
    sources.flat_map(|s| s.windows.iter().map(move |f| (s.position, *f))).collect()
}

fn recognise(r: &mut Recognition, model: &CarryModel, s: &CarrySource) {
    let mut counts: BTreeMap<CarryPosition, usize> = BTreeMap::new();
    for f in &s.windows {
        if let Some(p) = model.classify(f) {
            *counts.entry(p).or_default() += 1;
        }
    }
    r.traces += 1;
    r.windows += s.windows.len();
    let right = counts.get(&s.position).copied().unwrap_or(0);
    // `accuracy` holds the right windows until [`finish`] divides.
    r.accuracy += right as f64;
    for (p, n) in &counts {
        *r.recognised_as.entry(p.name().to_string()).or_default() += n;
    }
    if counts.iter().max_by_key(|(_, n)| **n).is_some_and(|(p, _)| *p == s.position) {
        r.traces_right += 1;
    }
}

fn finish(r: &mut Recognition) {
    r.accuracy = if r.windows > 0 { r.accuracy / r.windows as f64 } else { f64::NAN };
}

/// Scores the recogniser (see the module's documentation). `handheld`: the other stages of the
/// step counts.
pub fn evaluate(
    oxford: &[CarrySource],
    ipin: &[(bool, CarrySource)],
    settings: &CarrySettings,
    handheld: &HandheldSettings,
) -> Result<CarryReport, EvalError> {
    let ipin_tuning: Vec<&CarrySource> = ipin.iter().filter(|(t, _)| *t).map(|(_, s)| s).collect();
    let mut people: Vec<&str> = oxford.iter().map(|s| s.person.as_str()).collect();
    people.sort();
    people.dedup();
    let (mut by_position, mut by_person) = (BTreeMap::<String, Recognition>::new(), BTreeMap::<String, Recognition>::new());
    let mut auto: BTreeMap<String, (usize, BTreeMap<String, f64>)> = BTreeMap::new();
    for person in &people {
        let train = labelled(oxford.iter().filter(|s| s.person != *person).chain(ipin_tuning.iter().copied()));
        let model = CarryModel::fit(&train);
        for s in oxford.iter().filter(|s| s.person == *person) {
            recognise(by_position.entry(s.position.name().to_string()).or_default(), &model, s);
            recognise(by_person.entry(s.person.clone()).or_default(), &model, s);
            let (Some(truth), Some(rec)) = (s.truth_steps, &s.recording) else { continue };
            let entry = auto.entry(s.label.clone()).or_default();
            entry.0 += 1;
            for m in StepMethod::ALL {
                let h = HandheldSettings { step_method: m, carry: CarrySettings { model, ..*settings }, ..*handheld };
                let n = count_steps(rec, h)?;
                *entry.1.entry(m.name().to_string()).or_default() += (n as f64 - truth as f64).abs() / truth as f64;
            }
        }
    }
    by_position.values_mut().chain(by_person.values_mut()).for_each(finish);
    let model = CarryModel::fit(&labelled(oxford.iter().chain(ipin_tuning.iter().copied())));
    let mut ipin_held_out = Recognition::default();
    for (_, s) in ipin.iter().filter(|(t, _)| !*t) {
        recognise(&mut ipin_held_out, &model, s);
    }
    finish(&mut ipin_held_out);
    let auto_counts = auto
        .into_iter()
        .map(|(label, (traces, sums))| {
            let mean_rel_error = sums.into_iter().map(|(m, e)| (m, e / traces as f64)).collect();
            (label, AutoCounts { traces, mean_rel_error })
        })
        .collect();
    Ok(CarryReport { by_position, by_person, ipin_held_out, auto_counts, model })
}
