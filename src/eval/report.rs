//! The evaluation report printed by `inav eval --json` (a stable interface: extend, don't break).
use super::foot_trials::FootTrial;
use super::foot_truth::FootScoreStats;
use super::heading::{rms, segment_heading_errors_deg, HeadingStats, OffsetFreeDifference, SegmentSettings};
use super::landmarks::{evaluate, evaluate_north_up, evaluate_on_plan, local_en, LandmarkResult, Protocol};
use super::stats::ErrorStats;
use crate::attitude::madgwick::forward_heading_rad;
use crate::attitude::MadgwickVariant;
use super::step_count::OxfordReport;
use super::EvalError;
use crate::model::learned_model::LearnedModel;
use crate::nav::fused::{GyroBiasSettings, MagnetometerSettings, StillSettings, StraightSettings};
use crate::nav::{FusedSettings, HandheldSettings, HeadingSource, NavSettings, Navigate, Navigator, Replay};
use std::sync::Arc;
use crate::sample::{Recording, Sample};
use serde::Serialize;
use std::collections::BTreeMap;

/// Statistics of one method on one trial or on all of them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MethodReport {
    /// Landmark errors.
    #[serde(flatten)]
    pub landmarks: ErrorStats,
    /// Absolute error of the mean walking heading per landmark segment, after alignment.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub heading_error_deg: Option<HeadingStats>,
    /// RMS difference between this method's attitude heading and the phone's own (AHRS records),
    /// one constant offset per trial removed, from landmark 1 on.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub phone_heading_rms_deg: Option<f64>,
    /// Distance walked from the first to the last landmark against the true path length (the
    /// landmark polyline), one ratio per trial.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub distance: Option<DistanceStats>,
    /// How well the method's own position covariance describes its errors at the landmarks (only
    /// methods that have one: `fused`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub consistency: Option<ConsistencyStats>,
    /// The floor at the landmarks (every landmark has one; 0 where the log says nothing).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub floors: Option<FloorStats>,
}

/// The floor the method had at each landmark against the landmark's own, scored as the IPIN
/// competition scores: the horizontal error plus 15 m per floor wrong, its 75th percentile.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FloorStats {
    /// Share of the landmarks on the right floor, [0, 1].
    pub floor_accuracy: f64,
    /// p75 of (horizontal error + 15 m × |floor error|), m.
    pub ipin_score_p75_m: f64,
    /// Floor changes the method made, summed over the walks (on walks that stay on one floor,
    /// every one is false).
    pub floor_changes: u64,
}

/// Metres the IPIN competition adds per floor wrongly estimated.
pub const IPIN_FLOOR_PENALTY_M: f64 = 15.0;

impl FloorStats {
    /// From the horizontal errors and the |floor errors| at the same landmarks; `None` when
    /// they are empty or of different lengths.
    pub fn from_errors(horizontal_m: &[f64], floor_errors: &[u32], floor_changes: u64) -> Option<Self> {
        if horizontal_m.is_empty() || horizontal_m.len() != floor_errors.len() {
            return None;
        }
        let right = floor_errors.iter().filter(|&&e| e == 0).count();
        let mut score: Vec<f64> = horizontal_m.iter().zip(floor_errors).map(|(h, &f)| h + IPIN_FLOOR_PENALTY_M * f64::from(f)).filter(|x| x.is_finite()).collect();
        score.sort_by(f64::total_cmp);
        let p75 = if score.is_empty() { f64::NAN } else { super::stats::percentile_sorted(&score, 75.0) };
        Some(Self { floor_accuracy: right as f64 / floor_errors.len() as f64, ipin_score_p75_m: p75, floor_changes })
    }
}

/// Calibration of a position covariance against the landmark errors: for a consistent 2-D
/// estimate, 39.3 % of the truths fall inside the 1σ ellipse (NEES ≤ 1), 86.5 % inside the 2σ
/// ellipse (NEES ≤ 4), and the normalised estimation error squared averages 2.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ConsistencyStats {
    /// Landmarks.
    pub n: usize,
    /// Share inside the 1σ ellipse, percent.
    pub inside_1sigma_pct: f64,
    /// Share inside the 2σ ellipse, percent.
    pub inside_2sigma_pct: f64,
    /// Mean NEES.
    pub mean_nees: f64,
    /// Median NEES (robust to a few far-off landmarks; 1.39 when consistent).
    pub p50_nees: f64,
}

impl ConsistencyStats {
    /// Statistics of NEES values (non-finite ones ignored); `None` when there are none.
    pub fn from_nees(nees: &[f64]) -> Option<Self> {
        let mut v: Vec<f64> = nees.iter().copied().filter(|x| x.is_finite()).collect();
        if v.is_empty() {
            return None;
        }
        v.sort_by(f64::total_cmp);
        let n = v.len() as f64;
        let share = |k: f64| 100.0 * v.iter().filter(|&&x| x <= k).count() as f64 / n;
        Some(ConsistencyStats {
            n: v.len(),
            inside_1sigma_pct: share(1.0),
            inside_2sigma_pct: share(4.0),
            mean_nees: v.iter().sum::<f64>() / n,
            p50_nees: super::stats::percentile_sorted(&v, 50.0),
        })
    }
}

/// NEES of each scored landmark of `lm` under the covariance `covariance_at` gives for its time
/// (relative to the first landmark's position, which both protocols put the walk on: exact for
/// the filter by a copy of its position there, for the smoothed walk from the smoother's
/// gains), rotated like the estimate by the protocol's alignment
/// (empty when the method has no covariance; landmarks without one are left out).
fn landmark_nees(covariance_at: impl Fn(f64) -> Option<crate::nav::fused::PositionCovariance>, lm: &LandmarkResult) -> Vec<f64> {
    let (c, s) = (lm.rotation_rad.cos(), lm.rotation_rad.sin());
    lm.errors
        .iter()
        .filter_map(|e| {
            let p = covariance_at(e.t_s)?;
            let r = nalgebra::Matrix2::new(c, -s, s, c);
            let cov = r * nalgebra::Matrix2::new(p.ee_m2, p.en_m2, p.en_m2, p.nn_m2) * r.transpose();
            let d = nalgebra::Vector2::new(e.est_en_m.0 - e.true_en_m.0, e.est_en_m.1 - e.true_en_m.1);
            let inv = cov.try_inverse()?;
            Some((d.transpose() * inv * d)[(0, 0)])
        })
        .collect()
}

/// Estimated over true path length, over trials.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DistanceStats {
    /// Trials.
    pub n: usize,
    /// Median of estimated / true.
    pub p50_ratio: f64,
    /// Mean of |estimated / true − 1|, percent.
    pub mean_abs_error_pct: f64,
    /// 90th percentile of |estimated / true − 1|, percent.
    pub p90_abs_error_pct: f64,
}

impl DistanceStats {
    /// Statistics of per-trial ratios (non-finite ones ignored); `None` when there are none.
    pub fn from_ratios(ratios: &[f64]) -> Option<Self> {
        let mut r: Vec<f64> = ratios.iter().copied().filter(|r| r.is_finite()).collect();
        if r.is_empty() {
            return None;
        }
        r.sort_by(f64::total_cmp);
        let mut e: Vec<f64> = r.iter().map(|x| 100.0 * (x - 1.0).abs()).collect();
        e.sort_by(f64::total_cmp);
        Some(DistanceStats {
            n: r.len(),
            p50_ratio: super::stats::percentile_sorted(&r, 50.0),
            mean_abs_error_pct: e.iter().sum::<f64>() / e.len() as f64,
            p90_abs_error_pct: super::stats::percentile_sorted(&e, 90.0),
        })
    }
}

/// Length of `trajectory` between `t0_s` and `t1_s` (its points between them, and the
/// interpolated positions at both ends), m.
pub fn path_length_between(trajectory: &crate::position::Trajectory, t0_s: f64, t1_s: f64) -> Option<f64> {
    let mut prev = trajectory.position_at(t0_s)?;
    let mut len = 0.0;
    for p in trajectory.points().filter(|p| p.t_s > t0_s && p.t_s < t1_s) {
        len += (p.x_m - prev.0).hypot(p.y_m - prev.1);
        prev = (p.x_m, p.y_m);
    }
    let end = trajectory.position_at(t1_s)?;
    Some(len + (end.0 - prev.0).hypot(end.1 - prev.1))
}

/// Estimated / true path length from the first to the last landmark (`None` without a true
/// length).
fn distance_ratio(trajectory: &crate::position::Trajectory, landmarks_en: &[(f64, f64, f64)]) -> Option<f64> {
    let (first, last) = (landmarks_en.first()?, landmarks_en.last()?);
    let truth: f64 = landmarks_en.windows(2).map(|w| (w[1].1 - w[0].1).hypot(w[1].2 - w[0].2)).sum();
    (truth > 1.0).then_some(())?;
    Some(path_length_between(trajectory, first.0, last.0)? / truth)
}

/// Per-trial result.
#[derive(Debug, Clone, Serialize)]
pub struct TrialReport {
    /// File name as given.
    pub file: String,
    /// Statistics per method.
    pub methods: BTreeMap<String, MethodReport>,
    /// Every scored landmark's error per method, m, in landmark order (for per-walk analyses).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub errors_m: BTreeMap<String, Vec<f64>>,
    /// What the plan did, per map-aided method.
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub map: BTreeMap<String, crate::nav::map_aided::MapDiagnostics>,
    /// Why the trial could not be scored, if so.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

/// The whole report of `inav eval`: landmark logs, foot-mounted logs, step-count folders.
#[derive(Debug, Clone, Serialize)]
pub struct EvalReport {
    /// Protocol name, e.g. `start-pose`.
    pub protocol: String,
    /// The method the CLI, the page and the `Navigator` run by default
    /// ([`crate::nav::DEFAULT_METHOD`]; with a floor plan, `inav eval --map`,
    /// [`crate::nav::DEFAULT_METHOD_ON_PLAN`]).
    pub default_method: &'static str,
    /// Statistics per method over all landmarks (segments, samples) of all scored trials.
    pub methods: BTreeMap<String, MethodReport>,
    /// One entry per landmark log.
    pub trials: Vec<TrialReport>,
    /// One entry per foot-mounted log (absent when none).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub foot: Vec<FootTrial>,
    /// The foot logs' errors against their truth, pooled per truth kind (`footprints`, `mocap`)
    /// and method (absent when no foot log had truth).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub foot_scores: BTreeMap<String, BTreeMap<String, FootScoreStats>>,
    /// Step counts: one report for one folder, a list for several (absent when none).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step_counts: Option<StepCounts>,
}

/// The step-count section of the report.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum StepCounts {
    /// One Oxford folder.
    One(Box<OxfordReport>),
    /// Several folders.
    Many(Vec<OxfordReport>),
}

impl EvalReport {
    /// The stable JSON form: pretty-printed, keys of every object in alphabetical order.
    pub fn to_json_pretty(&self) -> String {
        // Through a `Value` so that keys are sorted (serde_json's map is ordered by key).
        serde_json::to_value(self).and_then(|v| serde_json::to_string_pretty(&v)).unwrap_or_else(|e| format!("{{\"error\": \"{e}\"}}"))
    }

    /// Whether anything was scored: a landmark trial, a foot log or a step-count folder.
    pub fn scored_anything(&self) -> bool {
        self.trials.iter().any(|t| t.error.is_none()) || !self.foot.is_empty() || self.step_counts.is_some()
    }
}

/// A method: a named way to turn a recording into a trajectory.
#[derive(Debug, Clone)]
pub struct Method {
    /// Name in the report.
    pub name: &'static str,
    /// Navigation settings (the method and its configuration).
    pub settings: NavSettings,
    /// The model of a learned method.
    pub model: Option<Arc<LearnedModel>>,
}

/// The methods evaluated today: the default pipeline (`pdr`), its attitude variants, and the
/// same pipeline steered by the phone's own orientation (`pdr-phone-ahrs`, a reference).
pub fn default_methods() -> Vec<Method> {
    let base = HandheldSettings::default();
    let mut imu = base;
    imu.attitude.variant = MadgwickVariant::Imu;
    let mut marg = base;
    marg.attitude.variant = MadgwickVariant::Marg;
    marg.gating.mag_gating = false;
    let mut marg_dr = base;
    marg_dr.attitude.variant = MadgwickVariant::Marg;
    marg_dr.gating.mag_gating = true;
    let mut phone = base;
    phone.heading_source = HeadingSource::Device;
    let m = |name, s| Method { name, settings: NavSettings::Handheld(s), model: None };
    let fused = Method { name: "fused", settings: NavSettings::Fused(FusedSettings::default()), model: None };
    vec![m("pdr", base), m("pdr-phone-ahrs", phone), m("pdr-imu", imu), m("pdr-marg", marg), m("pdr-marg-dr", marg_dr), fused]
}

/// `fused` with each aid removed in turn: `fused-no-mag`, `fused-no-zaru`, `fused-no-hde`.
pub fn ablation_methods() -> Vec<Method> {
    let base = FusedSettings::default();
    let m = |name, settings| Method { name, settings: NavSettings::Fused(settings), model: None };
    vec![
        m("fused-no-mag", FusedSettings { magnetometer: MagnetometerSettings { enabled: false, ..base.magnetometer }, ..base }),
        m("fused-no-zaru", FusedSettings { still: StillSettings { enabled: false, ..base.still }, ..base }),
        m("fused-no-hde", FusedSettings { straight: StraightSettings { enabled: false, ..base.straight }, ..base }),
        m("fused-no-bias", FusedSettings { gyro_bias: GyroBiasSettings { enabled: false, ..base.gyro_bias }, ..base }),
    ]
}

/// One step per pair of consecutive trajectory points (its heading and length from the path).
fn steps_from_path(trajectory: &crate::position::Trajectory) -> Vec<crate::nav::StepEvent> {
    let pts: Vec<_> = trajectory.points().copied().collect();
    pts.windows(2)
        .enumerate()
        .map(|(i, w)| {
            let (dx, dy) = (w[1].x_m - w[0].x_m, w[1].y_m - w[0].y_m);
            crate::nav::StepEvent { t_s: w[1].t_s, index: i as u64 + 1, length_m: dx.hypot(dy), heading_rad: dy.atan2(dx), x_m: w[1].x_m, y_m: w[1].y_m }
        })
        .collect()
}

/// `p` turned about `c` by `angle_rad` (counter-clockwise).
fn turn_about(c: (f64, f64), p: (f64, f64), angle_rad: f64) -> (f64, f64) {
    let (cs, sn) = (angle_rad.cos(), angle_rad.sin());
    let (dx, dy) = (p.0 - c.0, p.1 - c.1);
    (c.0 + cs * dx - sn * dy, c.1 + sn * dx + cs * dy)
}

/// How a page keeps its start-pose placement on a walk whose past is redrawn (the fused
/// methods' trail): the first leg (the walk from landmark 1 to landmark 2) as drawn when the
/// page placed it, so that each later drawing is turned, about its first landmark, to put the
/// first leg back on the bearing it was placed with.
#[derive(Debug, Clone, Copy)]
struct FirstLeg {
    /// The first landmark's time, s.
    t1_s: f64,
    /// The time of what was shown for landmark 2 (live: the last step before it), s.
    t2_s: f64,
    /// Where the first landmark was placed (the first position shown), m.
    placed_m: (f64, f64),
    /// The first leg's bearing as drawn when it was placed, rad.
    bearing_rad: f64,
}

/// The turn that puts what is drawn now back on the placement.
#[derive(Debug, Clone, Copy)]
struct FirstLegTurn {
    /// The first landmark's point as drawn now, m.
    pivot_m: (f64, f64),
    /// Where it was placed, m.
    placed_m: (f64, f64),
    /// The placed bearing of the first leg minus its bearing as drawn now, rad.
    angle_rad: f64,
}

impl FirstLegTurn {
    /// A point of the walk as drawn now, placed.
    fn place(&self, p: (f64, f64)) -> (f64, f64) {
        let q = turn_about(self.pivot_m, p, self.angle_rad);
        (self.placed_m.0 + q.0 - self.pivot_m.0, self.placed_m.1 + q.1 - self.pivot_m.1)
    }
}

/// The first leg as `nav` draws it now ([`Navigator::trail`]): its start and bearing. `None` for
/// a method that never redraws its past ([`Navigator::redraws_past`]) or an empty leg.
fn first_leg_now(nav: &mut Navigator, t1_s: f64, t2_s: f64) -> Option<((f64, f64), f64)> {
    if !nav.redraws_past() {
        return None;
    }
    let trail = nav.trail();
    let (q1, q2) = (trail.position_at(t1_s)?, trail.position_at(t2_s)?);
    let d = (q2.0 - q1.0, q2.1 - q1.1);
    let bearing = d.1.atan2(d.0);
    (d.0.hypot(d.1) > 0.0 && bearing.is_finite()).then_some((q1, bearing))
}

impl FirstLeg {
    /// The first leg as drawn now, once `placed` holds exactly the first two positions shown (the
    /// second, what was shown for time `t2_s`); `None` otherwise.
    fn placed(nav: &mut Navigator, placed: &crate::position::Trajectory, t2_s: f64) -> Option<Self> {
        let p1 = placed.points().next().filter(|_| placed.len() == 2)?;
        first_leg_now(nav, p1.t_s, t2_s).map(|(_, bearing_rad)| Self { t1_s: p1.t_s, t2_s, placed_m: (p1.x_m, p1.y_m), bearing_rad })
    }

    /// The turn for what `nav` draws now.
    fn turn(&self, nav: &mut Navigator) -> Option<FirstLegTurn> {
        let (pivot_m, bearing) = first_leg_now(nav, self.t1_s, self.t2_s)?;
        Some(FirstLegTurn { pivot_m, placed_m: self.placed_m, angle_rad: crate::heading::wrap_pi(self.bearing_rad - bearing) })
    }
}

/// What one method gave on one recording.
#[derive(Debug, Clone)]
pub struct MethodOutcome {
    /// Method name.
    pub name: &'static str,
    /// Landmark errors and the aligned path.
    pub landmarks: LandmarkResult,
    /// Signed walking-heading errors per segment, degrees.
    pub heading_errors_deg: Vec<f64>,
    /// Offset-free attitude heading differences to the phone's AHRS, degrees (empty without AHRS).
    pub phone_residuals_deg: Vec<f64>,
    /// Estimated / true path length from the first to the last landmark.
    pub distance_ratio: Option<f64>,
    /// NEES per scored landmark (methods with a position covariance only).
    pub nees: Vec<f64>,
    /// What the plan did (map-aided methods only).
    pub map: Option<crate::nav::map_aided::MapDiagnostics>,
    /// (true floor, the floor the method had) at each scored landmark, in the order of
    /// `landmarks.errors`.
    pub floors: Vec<(i32, i32)>,
    /// Floor changes the floor stage made over the walk.
    pub floor_changes: u64,
}

/// Scores one recording with every method (protocol `start-pose`).
pub fn evaluate_recording(rec: &Recording, methods: &[Method]) -> Result<Vec<MethodOutcome>, EvalError> {
    evaluate_recording_with(rec, methods, Protocol::StartPose)
}

/// Which positions are scored at the landmarks.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scoring {
    /// The final trajectory at each landmark's time (a method that turns its past, as `fused`
    /// does at its first absolute heading, is scored on the turned path).
    #[default]
    Path,
    /// The position the method showed at each landmark's time, as a live page would have drawn it.
    Live,
    /// The fused methods' smoothed walk ([`crate::nav::FusedNav::smoothed`]: each step's
    /// heading and scale as the whole walk tells them) with its smoothed covariance; other
    /// methods as [`Scoring::Path`].
    Smoothed,
    /// The trail a live page drew behind the walker ([`crate::nav::Navigator::trail`]): for a
    /// landmark at `t`, the trail's position for `t` as shown `after_s` seconds later (or at the
    /// walk's end, if sooner), placed as [`Scoring::Live`] places what was shown. The walking
    /// heading and the distance are the final trail's.
    ShownAfter {
        /// Seconds after the landmark's time at which the trail is read.
        after_s: f64,
    },
}

impl Scoring {
    /// A report's name for `protocol` scored this way (`start-pose`, `start-pose, live`, …).
    pub fn report_name(self, protocol: &str) -> String {
        match self {
            Scoring::Path => protocol.to_string(),
            Scoring::Live => format!("{protocol}, live"),
            Scoring::Smoothed => format!("{protocol}, smoothed"),
            Scoring::ShownAfter { after_s } => format!("{protocol}, trail shown after {after_s} s"),
        }
    }
}

/// Scores one recording with every method under `protocol`, on the final path.
pub fn evaluate_recording_with(rec: &Recording, methods: &[Method], protocol: Protocol) -> Result<Vec<MethodOutcome>, EvalError> {
    evaluate_recording_scored(rec, methods, protocol, Scoring::Path)
}

/// Scores one recording with every method under `protocol`, on the positions `scoring` names.
pub fn evaluate_recording_scored(rec: &Recording, methods: &[Method], protocol: Protocol, scoring: Scoring) -> Result<Vec<MethodOutcome>, EvalError> {
    evaluate_recording_on_plan(rec, methods, protocol, scoring, None)
}

/// [`evaluate_recording_scored`] with the walk's floor plan: the map-aided methods run on it,
/// started at landmark 1's plan position as it goes by (with the magnetic heading under
/// `start-position`, the bearing to landmark 2 under `start-pose`) and, under `start-position`,
/// scored on the plan as drawn ([`evaluate_on_plan`]: nothing moved or turned afterwards); the
/// plan being north-up, `start-position` scores floor-plan landmarks for every method.
pub fn evaluate_recording_on_plan(rec: &Recording, methods: &[Method], protocol: Protocol, scoring: Scoring, plan: Option<&Arc<crate::map::FloorPlan>>) -> Result<Vec<MethodOutcome>, EvalError> {
    let landmarks = rec.landmarks();
    let t_first = landmarks.first().map_or(f64::NEG_INFINITY, |l| l.t_s);
    // Where landmark 1 is on the plan, and the bearing from it to landmark 2.
    let start_on_plan = plan.zip(landmarks.first()).and_then(|(p, l)| p.position_of(&l.position));
    let first_bearing = local_en(&landmarks).ok().filter(|en| en.len() >= 2).map(|en| (en[1].1 - en[0].1).atan2(en[1].0 - en[0].0));
    methods
        .iter()
        .map(|m| {
            let is_map = matches!(m.settings, NavSettings::Map(_));
            let mut phone = OffsetFreeDifference::new();
            // What was shown is scored (live, or the trail read `trail_after` s later).
            let shown = matches!(scoring, Scoring::Live | Scoring::ShownAfter { .. });
            let trail_after = match scoring {
                Scoring::ShownAfter { after_s } => Some(if after_s.is_finite() { after_s.max(0.0) } else { f64::INFINITY }),
                _ => None,
            };
            let mut live = crate::position::Trajectory::with_capacity(if shown { landmarks.len() + 1 } else { 8 });
            let navigator = match (is_map, plan) {
                (true, Some(p)) => Navigator::with_map(&m.settings, m.model.clone(), p.clone())?,
                (true, None) => return Err(EvalError::Settings(crate::settings::SettingsError::new("plan", "none", "a map-aided method is scored on a walk with its floor plan (--map)"))),
                _ => Navigator::with_model(&m.settings, m.model.clone())?,
            };
            // Live under start-pose, the page's placement (`docs/live.md`): a rotation fixed at
            // the second landmark from what was shown at the first two; from then on, for a
            // method that redraws its past (the fused ones), the walk as drawn then is turned so
            // that its first leg (its points at landmarks 1 and 2) keeps the bearing it was
            // placed with ([`FirstLeg`]). Between the two landmarks, what was shown is
            // turned back by the frame turn since it was shown. Per step: (the frame turn when
            // it was shown, the first-leg turn then, once placed).
            let keep_placed = shown && protocol == Protocol::StartPose;
            let mut step_turn: Vec<(f64, Option<f64>)> = Vec::new();
            let mut turn_at_second = 0.0;
            let mut first_leg: Option<FirstLeg> = None;
            // What was shown for time `t_s` (at `(x_m, y_m)`, the frame turned by `turned`, the
            // walk's first leg turned by `leg` as drawn then), placed.
            let mut place = |live: &mut crate::position::Trajectory, t_s: f64, (mut x_m, mut y_m): (f64, f64), turned: f64, leg: Option<FirstLegTurn>| {
                if keep_placed {
                    if live.len() == 1 {
                        turn_at_second = turned;
                    }
                    if let Some(leg) = leg {
                        (x_m, y_m) = leg.place((x_m, y_m));
                    } else if let Some(p1) = live.points().next().filter(|_| turn_at_second != turned) {
                        // About the first landmark's shown position: the walk's turns pivot
                        // on it once it is marked (below).
                        (x_m, y_m) = turn_about((p1.x_m, p1.y_m), (x_m, y_m), turn_at_second - turned);
                    }
                }
                live.push(crate::position::TrajectoryPoint { t_s, x_m, y_m });
            };
            // Landmark times whose trail is still to be read (`--shown-after`).
            let mut pending = landmarks.iter().map(|l| l.t_s).collect::<std::collections::VecDeque<f64>>();
            // (landmark time, its true floor, the floor the method had there).
            let mut floors_at: Vec<(f64, i32, i32)> = Vec::with_capacity(landmarks.len());
            let mut replay = Replay::run_navigator_mut(rec, navigator, |nav, s| {
                // The start floor is given, as the start position is; the floor at every
                // landmark is the one the floor stage had then.
                if let Sample::Landmark(l) = s {
                    if l.t_s == t_first {
                        nav.set_floor(l.floor);
                    }
                    floors_at.push((l.t_s, l.floor, nav.floors().state.floor));
                }
                // Both protocols put the walk on the first landmark: the filter's covariance
                // relative to its position there is what the landmark errors are compared with
                // (and the trail is pinned there before it is read).
                if let (Sample::Landmark(l), Some(f)) = (s, nav.fused_mut()) {
                    if l.t_s == t_first {
                        f.mark_reference();
                    }
                }
                // The map-aided methods start on the plan at the first landmark.
                if let (Sample::Landmark(l), Some(mp), Some((x_m, y_m))) = (s, nav.map_mut(), start_on_plan) {
                    if l.t_s == t_first {
                        let heading = match (protocol, first_bearing) {
                            (Protocol::StartPosition { declination_rad }, _) => crate::nav::StartHeading::Magnetic { declination_rad },
                            (Protocol::StartPose, Some(b)) => crate::nav::StartHeading::Known { heading_rad: b, sd_rad: 5f64.to_radians() },
                            (Protocol::StartPose, None) => crate::nav::StartHeading::Unknown,
                        };
                        // A start off the plan leaves the method unstarted: scored as its motion model.
                        let _ = mp.start(crate::nav::MapStart { x_m, y_m, heading });
                    }
                }
                let turned = nav.fused().map_or(0.0, |f| f.frame_turned_rad());
                if keep_placed {
                    let steps = usize::try_from(nav.state().steps).unwrap_or(usize::MAX);
                    if step_turn.len() < steps {
                        let leg = first_leg.and_then(|l| l.turn(nav)).map(|l| l.angle_rad);
                        while step_turn.len() < steps {
                            step_turn.push((turned, leg));
                        }
                    }
                }
                if let (Sample::Landmark(l), Scoring::Live) = (s, scoring) {
                    let st = nav.state();
                    let leg = first_leg.and_then(|l| l.turn(nav));
                    place(&mut live, l.t_s, (st.x_m, st.y_m), turned, leg);
                    if keep_placed && first_leg.is_none() {
                        // What was shown at landmark 2 is the last step's position.
                        let t2_s = nav.trajectory().points().last().map_or(l.t_s, |p| p.t_s);
                        first_leg = FirstLeg::placed(nav, &live, t2_s);
                    }
                }
                if let Some(after_s) = trail_after {
                    let t = s.t_s();
                    while pending.front().is_some_and(|&tl| tl + after_s <= t) {
                        let Some(tl) = pending.pop_front() else { break };
                        let leg = first_leg.and_then(|l| l.turn(nav));
                        if let Some(p) = nav.trail().position_at(tl) {
                            place(&mut live, tl, p, turned, leg);
                            if keep_placed && first_leg.is_none() {
                                first_leg = FirstLeg::placed(nav, &live, tl);
                            }
                        }
                    }
                }
                // The attitude's agreement with the phone's own (handheld methods only).
                if let (Sample::Orientation(o), Some(h)) = (s, nav.handheld()) {
                    if o.t_s >= t_first && h.attitude().is_initialised() {
                        phone.push(h.attitude().heading_rad(), forward_heading_rad(&o.device_to_enu));
                    }
                }
            });
            // The trail at the walk's end: the landmarks read after it, and the final trail.
            let (mut final_trail, mut final_turned, mut final_leg) = (None, 0.0, None);
            if trail_after.is_some() {
                let turned = replay.navigator.fused().map_or(0.0, |f| f.frame_turned_rad());
                final_turned = turned;
                for tl in pending.drain(..) {
                    let leg = first_leg.and_then(|l| l.turn(&mut replay.navigator));
                    if let Some(p) = replay.navigator.trail().position_at(tl) {
                        place(&mut live, tl, p, turned, leg);
                        if keep_placed && first_leg.is_none() {
                            first_leg = FirstLeg::placed(&mut replay.navigator, &live, tl);
                        }
                    }
                }
                final_leg = first_leg.and_then(|l| l.turn(&mut replay.navigator)).map(|l| l.angle_rad);
                let trail = replay.navigator.trail();
                let mut t = crate::position::Trajectory::with_capacity(trail.len() + 1);
                for p in trail.points() {
                    t.push(p);
                }
                final_trail = Some(t);
            }
            let smoothed = if scoring == Scoring::Smoothed { replay.navigator.fused().and_then(|f| f.smoothed()) } else { None };
            let map_smoothed = if scoring == Scoring::Smoothed { replay.navigator.map_mut().filter(|m| m.started()).map(|m| m.smoothed()) } else { None };
            let path = final_trail.as_ref().or(smoothed.as_ref().map(|s| &s.trajectory)).or(map_smoothed.as_ref()).unwrap_or(replay.navigator.trajectory());
            let scored = match scoring {
                Scoring::Path | Scoring::Smoothed => path,
                Scoring::Live | Scoring::ShownAfter { .. } => &live,
            };
            let on_plan = replay.navigator.map().is_some_and(|m| m.started()) && matches!(protocol, Protocol::StartPosition { .. });
            let lm = if let (true, Some(p)) = (on_plan, plan) {
                evaluate_on_plan(scored, &landmarks, p)?
            } else if plan.is_some() {
                evaluate_north_up(scored, &landmarks, protocol)?
            } else {
                evaluate(scored, &landmarks, protocol)?
            };
            // Live: the step events as they were emitted, each heading in the frame it was shown
            // in, turned by the live alignment. Otherwise `fused`'s steps are read off its path
            // (the final trail's for the trail): it turns the walk so far at an absolute heading
            // correction, and the events already emitted keep the old frame.
            let mut steps = if (scoring != Scoring::Live && replay.navigator.fused().is_some()) || replay.navigator.map().is_some() { steps_from_path(path) } else { replay.steps.clone() };
            if keep_placed && final_trail.is_some() {
                // The final trail, placed as the page places it at the end (its first leg on
                // the placed bearing), or turned back from the final frame to the placement's.
                let back = final_leg.unwrap_or(turn_at_second - final_turned);
                if back != 0.0 {
                    for st in &mut steps {
                        st.heading_rad = crate::heading::wrap_pi(st.heading_rad + back);
                    }
                }
            } else if keep_placed {
                for (st, &(turned, leg)) in steps.iter_mut().zip(&step_turn) {
                    // Untouched where nothing turned (every method but the fused ones).
                    let back = leg.unwrap_or(turn_at_second - turned);
                    if back != 0.0 {
                        st.heading_rad = crate::heading::wrap_pi(st.heading_rad + back);
                    }
                }
            }
            let heading_errors_deg = segment_heading_errors_deg(&steps, lm.rotation_rad, &lm.landmarks_en, &SegmentSettings::default());
            let distance_ratio = distance_ratio(path, &lm.landmarks_en);
            let nees = match &smoothed {
                // Both protocols put the walk on the first landmark: the smoothed walk's
                // uncertainty there on is the covariance relative to it.
                Some(s) => {
                    let t0 = lm.landmarks_en.first().map_or(f64::NAN, |l| l.0);
                    landmark_nees(|t| s.relative_covariance(t0, t), &lm)
                }
                // The filter's, relative to the first landmark's position (its copy in the state,
                // marked as the landmark went by).
                None => replay.navigator.fused().map_or_else(Vec::new, |f| landmark_nees(|t| f.relative_covariance_at(t), &lm)),
            };
            let map = replay.navigator.map().map(|m| m.map_diagnostics());
            // The floor at each scored landmark: (true, the method's).
            let floors = lm.errors.iter().filter_map(|e| floors_at.iter().find(|f| f.0 == e.t_s).map(|f| (f.1, f.2))).collect();
            let floor_changes = replay.navigator.floors().state.changes;
            Ok(MethodOutcome { name: m.name, landmarks: lm, heading_errors_deg, phone_residuals_deg: phone.residuals_deg(), distance_ratio, nees, map, floors, floor_changes })
        })
        .collect()
}

#[derive(Default)]
struct Pool {
    landmark_m: Vec<f64>,
    heading_deg: Vec<f64>,
    phone_deg: Vec<f64>,
    distance_ratio: Vec<f64>,
    nees: Vec<f64>,
    /// |floor error| at each landmark, in the order of `landmark_m`.
    floor_errors: Vec<u32>,
    floor_changes: u64,
}

impl Pool {
    fn report(&self) -> Option<MethodReport> {
        Some(MethodReport {
            landmarks: ErrorStats::from_errors(&self.landmark_m)?,
            heading_error_deg: HeadingStats::from_errors_deg(&self.heading_deg),
            phone_heading_rms_deg: (!self.phone_deg.is_empty()).then(|| rms(&self.phone_deg)),
            distance: DistanceStats::from_ratios(&self.distance_ratio),
            consistency: ConsistencyStats::from_nees(&self.nees),
            floors: FloorStats::from_errors(&self.landmark_m, &self.floor_errors, self.floor_changes),
        })
    }
}

/// Builds a report from per-trial outcomes (`Err` = trial that could not be read or scored), the
/// foot-mounted trials and the step-count reports.
pub fn build_report(
    protocol: &str,
    trials: Vec<(String, Result<Vec<MethodOutcome>, EvalError>)>,
    foot: Vec<FootTrial>,
    mut step_counts: Vec<OxfordReport>,
) -> EvalReport {
    let mut pooled: BTreeMap<String, Pool> = BTreeMap::new();
    let mut out = Vec::new();
    for (file, res) in trials {
        match res {
            Ok(results) => {
                let mut methods = BTreeMap::new();
                let mut errors_m = BTreeMap::new();
                let mut map = BTreeMap::new();
                for r in results {
                    if let Some(d) = r.map {
                        map.insert(r.name.to_string(), d);
                    }
                    errors_m.insert(r.name.to_string(), r.landmarks.errors.iter().map(|e| e.error_m).collect());
                    let trial = Pool {
                        landmark_m: r.landmarks.errors.iter().map(|e| e.error_m).collect(),
                        heading_deg: r.heading_errors_deg,
                        phone_deg: r.phone_residuals_deg,
                        distance_ratio: r.distance_ratio.into_iter().collect(),
                        nees: r.nees,
                        floor_errors: r.floors.iter().map(|(t, e)| t.abs_diff(*e)).collect(),
                        floor_changes: r.floor_changes,
                    };
                    let all = pooled.entry(r.name.to_string()).or_default();
                    all.landmark_m.extend(&trial.landmark_m);
                    all.heading_deg.extend(&trial.heading_deg);
                    all.phone_deg.extend(&trial.phone_deg);
                    all.distance_ratio.extend(&trial.distance_ratio);
                    all.nees.extend(&trial.nees);
                    all.floor_errors.extend(&trial.floor_errors);
                    all.floor_changes += trial.floor_changes;
                    if let Some(s) = trial.report() {
                        methods.insert(r.name.to_string(), s);
                    }
                }
                out.push(TrialReport { file, methods, errors_m, map, error: None });
            }
            Err(e) => out.push(TrialReport { file, methods: BTreeMap::new(), errors_m: BTreeMap::new(), map: BTreeMap::new(), error: Some(e.to_string()) }),
        }
    }
    let methods = pooled.into_iter().filter_map(|(k, v)| v.report().map(|s| (k, s))).collect();
    let step_counts = match step_counts.len() {
        0 => None,
        1 => step_counts.pop().map(|r| StepCounts::One(Box::new(r))),
        _ => Some(StepCounts::Many(step_counts)),
    };
    let mut foot_scores: BTreeMap<String, BTreeMap<String, FootScoreStats>> = BTreeMap::new();
    for kind in ["footprints", "mocap"] {
        let of_kind: Vec<&FootTrial> = foot.iter().filter(|t| t.truth == Some(kind)).collect();
        let names: std::collections::BTreeSet<&String> = of_kind.iter().flat_map(|t| t.scores.keys()).collect();
        for name in names {
            let pooled = FootScoreStats::pool(of_kind.iter().filter_map(|t| t.scores.get(name)));
            foot_scores.entry(kind.to_string()).or_default().insert(name.clone(), pooled);
        }
    }
    EvalReport { protocol: protocol.to_string(), default_method: crate::nav::DEFAULT_METHOD, methods, trials: out, foot, foot_scores, step_counts }
}

#[cfg(test)]
mod scoring_tests {
    use super::*;

    #[test]
    fn live_scoring_takes_the_position_shown_at_each_landmark() {
        let walk = crate::synthetic::default_walk();
        let pdr: Vec<Method> = default_methods().into_iter().filter(|m| m.name == "pdr").collect();
        let protocol = Protocol::StartPosition { declination_rad: 0.0 };
        let score = |s| evaluate_recording_scored(&walk.recording, &pdr, protocol, s).unwrap().remove(0).landmarks;
        let (path, live) = (score(Scoring::Path), score(Scoring::Live));
        // What a page showed: the state after each landmark's sample, moved by start-position
        // onto the first landmark.
        let mut shown = Vec::new();
        let nav = Navigator::with_model(&pdr[0].settings, None).unwrap();
        Replay::run_navigator(&walk.recording, nav, |nav, s| {
            if let Sample::Landmark(_) = s {
                shown.push((nav.state().x_m, nav.state().y_m));
            }
        });
        assert_eq!(live.errors.len(), path.errors.len());
        let (x0, y0) = shown[0];
        let first_true = live.landmarks_en[0];
        for e in &live.errors {
            let (x, y) = shown[e.index as usize - 1];
            let expect = (first_true.1 + x - x0, first_true.2 + y - y0);
            assert!((e.est_en_m.0 - expect.0).abs() < 1e-9 && (e.est_en_m.1 - expect.1).abs() < 1e-9, "{e:?} {expect:?}");
        }
        // The path is interpolated between steps, the live position is the last step's.
        assert!(path.errors.iter().zip(&live.errors).any(|(a, b)| (a.error_m - b.error_m).abs() > 0.01));
    }

    /// The consistency figures of NEES values drawn from a calibrated 2-D Gaussian error (χ² with
    /// two degrees of freedom, at its own quantiles): 39.3 % inside the 1σ ellipse, 86.5 % inside
    /// 2σ, mean 2, median 2 ln 2; what is not finite is left out, nothing gives none.
    #[test]
    fn consistency_stats_of_a_calibrated_error_are_chi_squared() {
        let n = 20_000;
        let mut nees: Vec<f64> = (0..n).map(|i| -2.0 * (1.0 - (i as f64 + 0.5) / n as f64).ln()).collect();
        nees.extend([f64::NAN, f64::INFINITY]);
        let c = ConsistencyStats::from_nees(&nees).unwrap();
        assert_eq!(c.n, n);
        let expect_1 = 100.0 * (1.0 - (-0.5f64).exp());
        let expect_2 = 100.0 * (1.0 - (-2.0f64).exp());
        assert!((c.inside_1sigma_pct - expect_1).abs() < 0.05 && (c.inside_2sigma_pct - expect_2).abs() < 0.05, "{c:?}");
        assert!((c.mean_nees - 2.0).abs() < 0.01 && (c.p50_nees - 2.0 * 2f64.ln()).abs() < 0.01, "{c:?}");
        // A covariance 20 times too large: NEES a twentieth, nearly all inside 1σ.
        let loose: Vec<f64> = nees.iter().map(|x| x / 20.0).collect();
        assert!(ConsistencyStats::from_nees(&loose).unwrap().inside_1sigma_pct > 99.0);
        assert!(ConsistencyStats::from_nees(&[]).is_none() && ConsistencyStats::from_nees(&[f64::NAN]).is_none());
    }

    /// A landmark's NEES is its error under the covariance turned as the protocol turned the
    /// estimate: the covariance diag(4, 1) m² in the method's frame, an error of (2, 0) m after a
    /// quarter turn sees the variance 1 m² along east (NEES 4), without the turn 4 m² (NEES 1);
    /// a landmark without a covariance, or with a singular one, is left out.
    #[test]
    fn landmark_nees_turns_the_covariance_with_the_estimate() {
        let err = |t_s: f64, est: (f64, f64)| crate::eval::landmarks::LandmarkError { index: 2, t_s, true_en_m: (0.0, 0.0), est_en_m: est, error_m: est.0.hypot(est.1) };
        let result = |rotation_rad: f64| LandmarkResult { errors: vec![err(1.0, (2.0, 0.0)), err(2.0, (2.0, 0.0)), err(3.0, (2.0, 0.0))], rotation_rad, aligned_path: Vec::new(), landmarks_en: Vec::new() };
        let cov = |t_s: f64| match t_s {
            t if t < 1.5 => Some(crate::nav::fused::PositionCovariance { t_s, ee_m2: 4.0, en_m2: 0.0, nn_m2: 1.0 }),
            t if t < 2.5 => Some(crate::nav::fused::PositionCovariance { t_s, ee_m2: 0.0, en_m2: 0.0, nn_m2: 0.0 }),
            _ => None,
        };
        let straight = landmark_nees(cov, &result(0.0));
        let turned = landmark_nees(cov, &result(std::f64::consts::FRAC_PI_2));
        assert_eq!((straight.len(), turned.len()), (1, 1));
        assert!((straight[0] - 1.0).abs() < 1e-12 && (turned[0] - 4.0).abs() < 1e-12, "{straight:?} {turned:?}");
    }
}
