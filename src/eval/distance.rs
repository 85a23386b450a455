//! Step-length evaluation: distance walked between the first and the last landmark against the
//! true path length along the landmarks, with `K` calibrated on one set of walks and reported on
//! others.
//!
//! Between two consecutive IPIN landmarks the walker moved in a straight line, so the true path
//! length is the sum of the landmark-to-landmark segment lengths. The estimate is the sum of the
//! lengths of the steps whose time lies in `(t_first, t_last]`. The ratio error
//! `estimated / true − 1` isolates step length (and step count) from heading. The landmark errors
//! of the `start-pose` protocol ([`super::evaluate_start_pose`]) are reported alongside.
//!
//! Calibration pools the training walks: `K` makes the summed estimated distance of all training
//! walks equal their summed true length ([`crate::eval::stride_calibration::k_from_distances`]).
//!
//! The results on IPIN 2023, and why the pipeline's default stays the fixed 0.7 m:
//! docs/accuracy.md ("Distance walked").
//!
//! Reproduce (from the crate root):
//! ```text
//! D=../shared/data/ipin2023
//! inav stride-eval --train $D/IPIN2023_T3_TrainingTrial{01,02,21,22,23}_* \
//!                  --held-out $D/IPIN2023_T3_TrainingTrial{03,04,24,25,26}_* [--json]
//! inav eval $D/*.txt.gz --json --stride fixed,pendulum,weinberg \
//!           --calibrate-on $D/IPIN2023_T3_TrainingTrial{01,02,21,22,23}_*
//! ```
use super::landmarks::{evaluate_start_pose, local_en};
use super::stats::ErrorStats;
use super::stride_calibration::k_from_distances;
use super::EvalError;
use crate::nav::{HandheldSettings, NavSettings, Navigate, Replay};
use crate::sample::{Landmark, Recording};
use crate::stride::{StrideModel, StrideSettings};
use serde::Serialize;
use std::collections::BTreeMap;

/// True path length along `landmarks` (sum of straight segments), m; `None` with fewer than two
/// (or landmarks in mixed frames).
pub fn path_length_m(landmarks: &[Landmark]) -> Option<f64> {
    if landmarks.len() < 2 {
        return None;
    }
    let en = local_en(landmarks).ok()?;
    Some(en.windows(2).map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1)).sum())
}

/// Distance of the steps of `replay` with time in `(t0_s, t1_s]`, m.
pub fn walked_m(replay: &Replay, t0_s: f64, t1_s: f64) -> f64 {
    replay.steps.iter().filter(|e| e.t_s > t0_s && e.t_s <= t1_s).map(|e| e.length_m).sum()
}

/// A named way to compute step lengths, and whether its `K` is calibrated on the training walks.
#[derive(Debug, Clone, Copy)]
pub struct StrideMethod {
    /// Name in reports.
    pub name: &'static str,
    /// Handheld settings (the stride model and its default `K`).
    pub settings: HandheldSettings,
    /// Calibrate `K` on the training walks.
    pub calibrate: bool,
}

/// Report name of a stride model's method: `pdr-fixed`, `pdr-pendulum`, `pdr-weinberg`.
pub fn method_name(model: StrideModel) -> &'static str {
    match model {
        StrideModel::Fixed => "pdr-fixed",
        StrideModel::Pendulum => "pdr-pendulum",
        StrideModel::Weinberg => "pdr-weinberg",
    }
}

/// The methods compared: `pdr` (default pipeline, fixed 0.7 m, not calibrated) and the three
/// models with `K` calibrated (`pdr-fixed` is the fixed length fitted on the training walks: the
/// honest baseline for the signal models), starting from `stride` defaults.
pub fn stride_methods(stride: StrideSettings) -> Vec<StrideMethod> {
    let mut out = vec![StrideMethod { name: "pdr", settings: HandheldSettings::default(), calibrate: false }];
    for model in StrideModel::ALL {
        let settings = HandheldSettings { stride: StrideSettings { model, ..stride }, ..HandheldSettings::default() };
        out.push(StrideMethod { name: method_name(model), settings, calibrate: true });
    }
    out
}

/// The scoring window of a recording: first and last landmark times and the true path length.
fn window(landmarks: &[Landmark]) -> Result<(f64, f64, f64), EvalError> {
    match (landmarks.first(), landmarks.last(), path_length_m(landmarks)) {
        (Some(a), Some(b), Some(d)) if d > 0.0 => Ok((a.t_s, b.t_s, d)),
        _ => Err(EvalError::TooFewLandmarks { need: 2, have: landmarks.len() }),
    }
}

/// Calibrates `K` of every method with `calibrate` on the training recordings (pooled) and
/// returns the methods with their `K` set. `load(name)` reads one recording.
pub fn calibrate_methods(
    methods: &[StrideMethod],
    train: &[String],
    mut load: impl FnMut(&str) -> Result<Recording, EvalError>,
) -> Result<Vec<StrideMethod>, EvalError> {
    let mut est = vec![0.0; methods.len()];
    let mut truth = 0.0;
    for name in train {
        let rec = load(name)?;
        let (t0, t1, d) = window(&rec.landmarks()).map_err(|e| e.within(name))?;
        truth += d;
        for (m, e) in methods.iter().zip(est.iter_mut()) {
            if m.calibrate {
                *e += walked_m(&Replay::run(&rec, &NavSettings::Handheld(m.settings))?, t0, t1);
            }
        }
    }
    methods
        .iter()
        .zip(&est)
        .map(|(m, &e)| {
            if !m.calibrate {
                return Ok(*m);
            }
            let k = k_from_distances(m.settings.stride.k(), e, truth).map_err(|err| EvalError::from(err).within(m.name))?;
            Ok(StrideMethod { settings: HandheldSettings { stride: m.settings.stride.with_k(k), ..m.settings }, ..*m })
        })
        .collect()
}

/// Distance statistics over a set of trials (ratio error = estimated / true − 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DistanceStats {
    /// Trials.
    pub n: usize,
    /// Mean of |ratio error|.
    pub mean_abs_ratio_error: f64,
    /// Mean ratio error (signed: positive = too long).
    pub mean_ratio_error: f64,
    /// Largest |ratio error|.
    pub max_abs_ratio_error: f64,
    /// Σ estimated / Σ true − 1.
    pub pooled_ratio_error: f64,
}

impl DistanceStats {
    /// Statistics of `(estimated_m, true_m)` pairs; `None` when empty.
    pub fn from_pairs(pairs: &[(f64, f64)]) -> Option<Self> {
        if pairs.is_empty() {
            return None;
        }
        let r: Vec<f64> = pairs.iter().map(|(e, t)| e / t - 1.0).collect();
        let n = r.len();
        Some(Self {
            n,
            mean_abs_ratio_error: r.iter().map(|x| x.abs()).sum::<f64>() / n as f64,
            mean_ratio_error: r.iter().sum::<f64>() / n as f64,
            max_abs_ratio_error: r.iter().fold(0.0, |m, x| m.max(x.abs())),
            pooled_ratio_error: pairs.iter().map(|p| p.0).sum::<f64>() / pairs.iter().map(|p| p.1).sum::<f64>() - 1.0,
        })
    }
}

/// One method on one trial.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TrialMethod {
    /// Scale `K` used.
    pub k: f64,
    /// Distance walked between the first and the last landmark, m.
    pub est_m: f64,
    /// `est_m / true_path_m − 1`.
    pub ratio_error: f64,
    /// Landmark errors (`start-pose`).
    pub landmarks: Option<ErrorStats>,
}

/// One trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrideTrial {
    /// File name as given.
    pub file: String,
    /// `train` or `held-out`.
    pub split: String,
    /// True path length along the landmarks, m.
    pub true_path_m: f64,
    /// Per method.
    pub methods: BTreeMap<String, TrialMethod>,
}

/// Summary of one method on one split.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SplitSummary {
    /// Distance ratio errors.
    pub distance: Option<DistanceStats>,
    /// Landmark errors pooled over the split's trials.
    pub landmarks: Option<ErrorStats>,
}

/// The report of `inav stride-eval --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StrideReport {
    /// Landmark protocol.
    pub protocol: String,
    /// Files `K` was calibrated on.
    pub calibration_files: Vec<String>,
    /// `K` per method.
    pub k: BTreeMap<String, f64>,
    /// Per method, per split (`train`, `held-out`, `all`).
    pub summary: BTreeMap<String, BTreeMap<String, SplitSummary>>,
    /// Per trial.
    pub trials: Vec<StrideTrial>,
}

/// Calibrates on `train`, then scores every method on `train` and `held_out`.
pub fn stride_report(
    methods: &[StrideMethod],
    train: &[String],
    held_out: &[String],
    mut load: impl FnMut(&str) -> Result<Recording, EvalError>,
) -> Result<StrideReport, EvalError> {
    let methods = calibrate_methods(methods, train, &mut load)?;
    let mut trials = Vec::new();
    let mut landmark_errors: BTreeMap<(String, &str), Vec<f64>> = BTreeMap::new();
    for (split, names) in [("train", train), ("held-out", held_out)] {
        for name in names {
            let rec = load(name)?;
            let lms = rec.landmarks();
            let (t0, t1, true_path_m) = window(&lms).map_err(|e| e.within(name))?;
            let mut per = BTreeMap::new();
            for m in &methods {
                let replay = Replay::run(&rec, &NavSettings::Handheld(m.settings))?;
                let est_m = walked_m(&replay, t0, t1);
                let errs: Vec<f64> = evaluate_start_pose(replay.navigator.trajectory(), &lms)
                    .map(|r| r.errors.iter().map(|e| e.error_m).collect())
                    .unwrap_or_default();
                landmark_errors.entry((m.name.to_string(), split)).or_default().extend(&errs);
                let tm = TrialMethod { k: m.settings.stride.k(), est_m, ratio_error: est_m / true_path_m - 1.0, landmarks: ErrorStats::from_errors(&errs) };
                per.insert(m.name.to_string(), tm);
            }
            trials.push(StrideTrial { file: name.clone(), split: split.to_string(), true_path_m, methods: per });
        }
    }
    let mut summary = BTreeMap::new();
    for m in &methods {
        let mut by_split = BTreeMap::new();
        for split in ["train", "held-out", "all"] {
            let pairs: Vec<(f64, f64)> = trials
                .iter()
                .filter(|t| split == "all" || t.split == split)
                .map(|t| (t.methods[m.name].est_m, t.true_path_m))
                .collect();
            let errs: Vec<f64> = match split {
                "all" => ["train", "held-out"].iter().flat_map(|s| landmark_errors.get(&(m.name.to_string(), *s)).cloned().unwrap_or_default()).collect(),
                s => landmark_errors.get(&(m.name.to_string(), s)).cloned().unwrap_or_default(),
            };
            by_split.insert(split.to_string(), SplitSummary { distance: DistanceStats::from_pairs(&pairs), landmarks: ErrorStats::from_errors(&errs) });
        }
        summary.insert(m.name.to_string(), by_split);
    }
    Ok(StrideReport {
        protocol: "start-pose".into(),
        calibration_files: train.to_vec(),
        k: methods.iter().map(|m| (m.name.to_string(), m.settings.stride.k())).collect(),
        summary,
        trials,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::synthetic;

    #[test]
    fn path_length_and_distance_stats() {
        let walk = synthetic::default_walk();
        let lms = walk.recording.landmarks();
        let legs: f64 = synthetic::SyntheticSettings::default().route.iter().map(|l| l.length_m).sum();
        let d = path_length_m(&lms).unwrap();
        // Landmarks sit at the ends of the straight legs; the turns are taken on short arcs, so the
        // chords between landmarks are within a few metres of the legs' sum.
        assert!((d - legs).abs() < 5.0, "{d} vs {legs}");
        assert!(path_length_m(&lms[..1]).is_none());
        let s = DistanceStats::from_pairs(&[(11.0, 10.0), (9.0, 10.0)]).unwrap();
        assert!((s.mean_abs_ratio_error - 0.1).abs() < 1e-12 && s.mean_ratio_error.abs() < 1e-12 && s.pooled_ratio_error.abs() < 1e-12);
        assert!(DistanceStats::from_pairs(&[]).is_none());
    }

    #[test]
    fn calibration_on_a_walk_fits_its_distance() {
        let walk = synthetic::default_walk();
        let names = vec!["syn".to_string()];
        let load = |_: &str| Ok(walk.recording.clone());
        let r = stride_report(&stride_methods(StrideSettings::default()), &names, &names, load).unwrap();
        for m in ["pdr-fixed", "pdr-pendulum", "pdr-weinberg"] {
            let e = r.summary[m]["train"].distance.unwrap().pooled_ratio_error;
            assert!(e.abs() < 1e-9, "{m}: {e}");
        }
        assert_eq!(r.trials.len(), 2);
        assert_eq!(r.k["pdr"], 0.7);
    }
}
