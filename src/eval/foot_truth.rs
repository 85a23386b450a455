//! Foot-mounted runs scored against ground truth: the surveyed footprint after every stride
//! (`foot-gcp`) and the motion-capture trajectory (`foot-vicon`).
//!
//! # Protocol
//! A run's stance phases ([`stances`]) are the positions compared: one per stance, the mean of
//! its stance samples. The estimate is moved so that its first stance lies on the truth's
//! first position, and turned about that point by the rotation that best fits (least squares)
//! the stances within the first [`FootProtocol::align_m`] walked (always at least the first
//! stride, and at least [`FootProtocol::min_base_m`]): a foot tracker knows neither where it starts nor which way the truth's frame points.
//! Errors are horizontal, in metres and as a share of the distance walked so far along the
//! truth; the summary keeps those beyond [`FootProtocol::score_from_m`].
//!
//! * **Footprints** (no time stamps): stance `i` is matched with footprint `i` (footprint 0 is
//!   the start), by count; the difference in count is reported as missed or extra strides.
//! * **Motion capture**: every stance is compared with the Vicon position averaged over the same
//!   stance samples; distance walked is the truth's stance-to-stance path. Where the data set
//!   lists its stride ends, their count is the true stride count.

use super::stats::ErrorStats;
use crate::io::footprints::Footprint;
use crate::io::pyshoe::MocapTruth;
use crate::nav::foot_log::FootRun;
use crate::nav::NavEvent;
use nalgebra::{Vector2, Vector3};
use serde::Serialize;

/// Ground truth of a foot-mounted log.
#[derive(Debug, Clone)]
pub enum FootTruth {
    /// Surveyed footprints, one per stride, matched by count.
    Footprints(Vec<Footprint>),
    /// Motion-capture trajectory at every sample, and the data set's stride ends when listed.
    Mocap {
        /// The Vicon trajectory.
        truth: MocapTruth,
        /// The listed stride ends (their count is the true stride count).
        strides: Option<Vec<Footprint>>,
    },
}

/// How a foot run is aligned and which of its errors are summarised.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootProtocol {
    /// The heading is fitted on the stances within this distance walked (true), m; the first
    /// stride always counts. 0: the first stride alone.
    pub align_m: f64,
    /// Stances are added to the heading fit until at least this distance has been walked, m,
    /// whatever `align_m` says: a first "stride" of a few millimetres (a foot shuffling before
    /// the walk) gives no direction.
    pub min_base_m: f64,
    /// The summary keeps errors at stances beyond this distance walked, m.
    pub score_from_m: f64,
}

impl FootProtocol {
    /// Surveyed footprints: heading fitted on the first 5 m, scored beyond 5 m (the goal
    /// is stated beyond the first 5 m walked: the first stride alone is 0.6 m, and its few
    /// centimetres of error would turn the whole walk by degrees).
    pub const FOOTPRINTS: FootProtocol = FootProtocol { align_m: 5.0, min_base_m: 0.5, score_from_m: 5.0 };
    /// Motion capture: heading and position aligned on the first stride (the first 0.5 m),
    /// every later stance scored.
    pub const MOCAP: FootProtocol = FootProtocol { align_m: 0.0, min_base_m: 0.5, score_from_m: 0.0 };
}

/// One stance phase of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stance {
    /// First stance sample, s.
    pub t_start_s: f64,
    /// Last stance sample, s.
    pub t_end_s: f64,
    /// Mean position over the stance samples, ENU, m.
    pub position_enu_m: Vector3<f64>,
}

/// The stance phases of `run` as its tracker counted them (a step event opens one, the next
/// stance end closes it), each at the mean position of its stance samples (smoothed when the
/// run is).
pub fn stances(run: &FootRun) -> Vec<Stance> {
    let mut out = Vec::new();
    let mut k = 0usize; // index into run.points
    let mut events = run.events.iter().peekable();
    while let Some(ev) = events.next() {
        let NavEvent::Step(step) = ev else { continue };
        let end = events
            .clone()
            .find_map(|e| match e {
                NavEvent::StanceEnd { t_s } => Some(*t_s),
                NavEvent::Step(_) | NavEvent::FloorChange(_) => None,
            })
            .unwrap_or(f64::INFINITY);
        while k < run.points.len() && run.points[k].t_s < step.t_s {
            k += 1;
        }
        let (mut sum, mut n, mut first, mut last) = (Vector3::zeros(), 0usize, f64::NAN, f64::NAN);
        let mut j = k;
        while j < run.points.len() && run.points[j].t_s < end {
            let p = &run.points[j];
            if p.in_stance {
                sum += p.position_enu_m;
                n += 1;
                if first.is_nan() {
                    first = p.t_s;
                }
                last = p.t_s;
            }
            j += 1;
        }
        if n == 0 {
            match run.points.get(k.min(run.points.len().saturating_sub(1))) {
                Some(p) => out.push(Stance { t_start_s: step.t_s, t_end_s: step.t_s, position_enu_m: p.position_enu_m }),
                None => continue,
            }
        } else {
            out.push(Stance { t_start_s: first, t_end_s: last, position_enu_m: sum / n as f64 });
        }
    }
    out
}

/// The error at one scored stance.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StanceError {
    /// Stance number, from 0 (the start).
    pub stance: usize,
    /// Distance walked so far along the truth, m.
    pub walked_m: f64,
    /// Horizontal error after alignment, m.
    pub error_m: f64,
    /// `error_m` over `walked_m`, percent (NaN at the start).
    pub error_pct: f64,
}

/// A run against its truth.
#[derive(Debug, Clone, Serialize)]
pub struct FootScore {
    /// The protocol used.
    pub protocol: FootProtocol,
    /// Strides in the truth (footprints or listed stride ends, minus the start), when known.
    pub true_strides: Option<usize>,
    /// Strides the tracker counted (stance phases minus the first).
    pub strides: usize,
    /// True strides not counted (`true − counted` when positive).
    pub missed: usize,
    /// Counted strides the truth does not have.
    pub extra: usize,
    /// The rotation applied to the estimate, degrees counter-clockwise.
    pub rotation_deg: f64,
    /// Error at every matched stance after the first.
    pub errors: Vec<StanceError>,
    /// Distance walked along the truth at the last matched stance, m.
    pub walked_m: f64,
    /// Error at the last matched stance, m.
    pub final_error_m: f64,
}

impl FootScore {
    /// The errors the summary keeps (beyond the protocol's `score_from_m`).
    pub fn scored(&self) -> impl Iterator<Item = &StanceError> {
        let from = self.protocol.score_from_m;
        self.errors.iter().filter(move |e| e.walked_m > from)
    }
}

/// Why a run could not be scored.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum FootScoreError {
    /// Fewer than two stances (or truth points) to compare.
    #[error("fewer than two stance phases to compare ({0})")]
    TooFew(usize),
    /// The truth holds no positions.
    #[error("the truth is empty")]
    EmptyTruth,
}

/// A matched (estimate, truth) horizontal position.
type Pair = (Vector2<f64>, Vector2<f64>);

/// Scores `run` against `truth` under `protocol`.
pub fn score(run: &FootRun, truth: &FootTruth, protocol: FootProtocol) -> Result<FootScore, FootScoreError> {
    let st = stances(run);
    let strides = st.len().saturating_sub(1);
    // Matched (estimate, truth) pairs, horizontal, in order.
    let (pairs, true_strides): (Vec<Pair>, Option<usize>) = match truth {
        FootTruth::Footprints(fp) => {
            let n = st.len().min(fp.len());
            let pairs = (0..n).map(|i| (st[i].position_enu_m.xy(), Vector2::new(fp[i].x_m, fp[i].y_m))).collect();
            (pairs, Some(fp.len().saturating_sub(1)))
        }
        FootTruth::Mocap { truth, strides } => {
            if truth.t_s.is_empty() {
                return Err(FootScoreError::EmptyTruth);
            }
            let pairs = st
                .iter()
                .filter_map(|s| {
                    let mid = 0.5 * (s.t_start_s + s.t_end_s);
                    let a = truth.position_at(s.t_start_s).or_else(|| truth.position_at(mid))?;
                    let b = truth.position_at(s.t_end_s).unwrap_or(a);
                    Some((s.position_enu_m.xy(), (0.5 * (a + b)).xy()))
                })
                .collect();
            (pairs, strides.as_ref().map(|s| s.len().saturating_sub(1)))
        }
    };
    if pairs.len() < 2 {
        return Err(FootScoreError::TooFew(pairs.len()));
    }
    let (e0, t0) = pairs[0];
    let mut walked = vec![0.0; pairs.len()];
    for i in 1..pairs.len() {
        walked[i] = walked[i - 1] + (pairs[i].1 - pairs[i - 1].1).norm();
    }
    // Least-squares rotation about the start: maximises Σ (R e)·t, i.e. atan2(Σ e×t, Σ e·t).
    let (mut sx, mut sc) = (0.0, 0.0);
    for (i, (e, t)) in pairs.iter().enumerate().skip(1) {
        if i > 1 && walked[i] > protocol.align_m && walked[i - 1] >= protocol.min_base_m {
            break;
        }
        let (e, t) = (e - e0, t - t0);
        sc += e.dot(&t);
        sx += e.x * t.y - e.y * t.x;
    }
    let phi = if sx == 0.0 && sc == 0.0 { 0.0 } else { sx.atan2(sc) };
    let (s, c) = phi.sin_cos();
    let errors: Vec<StanceError> = pairs
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, (e, t))| {
            let d = e - e0;
            let r = Vector2::new(c * d.x - s * d.y, s * d.x + c * d.y);
            let error_m = (r - (t - t0)).norm();
            let error_pct = if walked[i] > 0.0 { 100.0 * error_m / walked[i] } else { f64::NAN };
            StanceError { stance: i, walked_m: walked[i], error_m, error_pct }
        })
        .collect();
    let (missed, extra) = match true_strides {
        Some(n) => (n.saturating_sub(strides), strides.saturating_sub(n)),
        None => (0, 0),
    };
    let last = errors.last().copied();
    Ok(FootScore {
        protocol,
        true_strides,
        strides,
        missed,
        extra,
        rotation_deg: phi.to_degrees(),
        walked_m: last.map_or(0.0, |e| e.walked_m),
        final_error_m: last.map_or(0.0, |e| e.error_m),
        errors,
    })
}

/// Pooled statistics of many scores (one method, one data set).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FootScoreStats {
    /// Runs pooled.
    pub runs: usize,
    /// Errors at the scored stances, m.
    pub error_m: Option<ErrorStats>,
    /// The same errors as a share of the distance walked, percent (in the `_m` fields).
    pub error_pct: Option<ErrorStats>,
    /// Final error over the distance walked, percent, per run: the median.
    pub final_pct_p50: Option<f64>,
    /// Strides missed, all runs.
    pub missed: usize,
    /// Strides counted that the truth does not have, all runs.
    pub extra: usize,
    /// True strides, all runs with a count.
    pub true_strides: usize,
}

impl FootScoreStats {
    /// Pools `scores`.
    pub fn pool<'a>(scores: impl IntoIterator<Item = &'a FootScore>) -> Self {
        let (mut m, mut pct, mut fin) = (Vec::new(), Vec::new(), Vec::new());
        let (mut runs, mut missed, mut extra, mut true_strides) = (0, 0, 0, 0);
        for s in scores {
            runs += 1;
            for e in s.scored() {
                m.push(e.error_m);
                pct.push(e.error_pct);
            }
            if s.walked_m > 0.0 {
                fin.push(100.0 * s.final_error_m / s.walked_m);
            }
            missed += s.missed;
            extra += s.extra;
            true_strides += s.true_strides.unwrap_or(0);
        }
        Self {
            runs,
            error_m: ErrorStats::from_errors(&m),
            error_pct: ErrorStats::from_errors(&pct),
            final_pct_p50: ErrorStats::from_errors(&fin).map(|s| s.p50_m),
            missed,
            extra,
            true_strides,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foot::synthetic_walk::{foot_walk, FootWalkSettings};
    use crate::nav::foot_log::track_log;
    use crate::nav::foot_tracker::FootSettings;

    fn footprints(points: &[(f64, f64)]) -> Vec<Footprint> {
        points.iter().enumerate().map(|(i, &(x, y))| Footprint { stride: i, t_s: None, x_m: x, y_m: y }).collect()
    }

    #[test]
    fn a_rotated_and_shifted_truth_scores_the_synthetic_walk_as_its_own_stances() {
        let walk = foot_walk(&FootWalkSettings::default());
        let run = track_log(&walk.recording, &FootSettings::default()).unwrap();
        let st = stances(&run);
        assert_eq!(st.len(), 13);
        // The truth: the tracker's own stances turned by 30° and moved; the score must undo it.
        let (s, c) = 30f64.to_radians().sin_cos();
        let pts: Vec<(f64, f64)> = st
            .iter()
            .map(|p| (c * p.position_enu_m.x - s * p.position_enu_m.y + 5.0, s * p.position_enu_m.x + c * p.position_enu_m.y - 2.0))
            .collect();
        let sc = score(&run, &FootTruth::Footprints(footprints(&pts)), FootProtocol::FOOTPRINTS).unwrap();
        assert!((sc.rotation_deg - 30.0).abs() < 1e-6, "{}", sc.rotation_deg);
        assert!(sc.errors.iter().all(|e| e.error_m < 1e-9));
        assert_eq!((sc.strides, sc.true_strides, sc.missed, sc.extra), (12, Some(12), 0, 0));
        // Two footprints fewer: two extra strides, the matched ones still exact.
        let sc = score(&run, &FootTruth::Footprints(footprints(&pts[..11])), FootProtocol::FOOTPRINTS).unwrap();
        assert_eq!((sc.missed, sc.extra, sc.errors.len()), (0, 2, 10));
    }

    #[test]
    fn errors_are_measured_against_the_truth() {
        let walk = foot_walk(&FootWalkSettings::default());
        let run = track_log(&walk.recording, &FootSettings::default()).unwrap();
        let st = stances(&run);
        // Stretch the truth by 10 %: the error is a tenth of the estimate's distance from its start.
        let pts: Vec<(f64, f64)> = st.iter().map(|p| (1.1 * p.position_enu_m.x, 1.1 * p.position_enu_m.y)).collect();
        let sc = score(&run, &FootTruth::Footprints(footprints(&pts)), FootProtocol { align_m: 0.0, min_base_m: 0.0, score_from_m: 0.0 }).unwrap();
        assert!(sc.rotation_deg.abs() < 1e-6);
        for e in &sc.errors {
            let chord = (st[e.stance].position_enu_m - st[0].position_enu_m).xy().norm();
            assert!((e.error_m - 0.1 * chord).abs() < 1e-9, "{e:?}");
            assert!(e.error_pct > 0.0 && e.error_pct <= 100.0 * 0.1 / 1.1 + 1e-9, "{e:?}");
        }
        let pooled = FootScoreStats::pool([&sc]);
        assert_eq!(pooled.error_m.unwrap().n, 12);
    }

    #[test]
    fn too_little_to_compare_is_an_error() {
        let walk = foot_walk(&FootWalkSettings::default());
        let run = track_log(&walk.recording, &FootSettings::default()).unwrap();
        assert_eq!(score(&run, &FootTruth::Footprints(footprints(&[(0.0, 0.0)])), FootProtocol::MOCAP).unwrap_err(), FootScoreError::TooFew(1));
        let empty = FootTruth::Mocap { truth: MocapTruth::default(), strides: None };
        assert_eq!(score(&run, &empty, FootProtocol::MOCAP).unwrap_err(), FootScoreError::EmptyTruth);
    }
}
