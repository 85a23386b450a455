//! Landmark error protocols (IPIN logs, ms-indoor walks and the synthetic walk).
//!
//! Landmarks are converted to east/north metres around the first landmark ([`local_en`]: WGS-84
//! landmarks through the local tangent plane; floor-plan landmarks (ms-indoor waypoints) take the
//! plan's x, y as east, north, which is right up to the plan's unknown rotation from north, a
//! rotation that `start-pose` alignment removes), and the estimated
//! path is translated so that it is at landmark 1 at landmark 1's time. Then:
//! * `start-pose`: the path is rotated about that point so that its displacement between the
//!   times of landmarks 1 and 2 points along the true bearing from landmark 1 to landmark 2 (no
//!   scale fitting); errors are scored at every landmark from the third on;
//! * `start-position`: only landmark 1's position is given; the heading is the filter's own,
//!   referenced to magnetic north, turned to true north by the magnetic declination (map north =
//!   true north); errors are scored at landmarks 2..N.
//!
//! The error is the Euclidean distance at the landmark's time stamp.

use crate::position::Trajectory;
use crate::sample::{Landmark, LandmarkPosition};
use serde::Serialize;

/// The error at one landmark.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LandmarkError {
    /// Landmark index in the log.
    pub index: u32,
    /// Landmark time, s.
    pub t_s: f64,
    /// True position, east/north m around landmark 1.
    pub true_en_m: (f64, f64),
    /// Aligned estimate, east/north m.
    pub est_en_m: (f64, f64),
    /// Distance between the two, m.
    pub error_m: f64,
}

/// Outcome of one trial.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LandmarkResult {
    /// Errors at the scored landmarks.
    pub errors: Vec<LandmarkError>,
    /// Rotation applied to the estimate, rad.
    pub rotation_rad: f64,
    /// The aligned trajectory (t, east, north), for plots.
    pub aligned_path: Vec<(f64, f64, f64)>,
    /// All landmarks in local coordinates (t, east, north).
    pub landmarks_en: Vec<(f64, f64, f64)>,
}

/// Why a trial cannot be scored.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ProtocolError {
    /// Fewer than three landmarks.
    #[error("need at least 3 landmarks, the log has {0}")]
    TooFewLandmarks(usize),
    /// The pipeline produced no trajectory.
    #[error("empty trajectory")]
    EmptyTrajectory,
    /// `start-position` needs landmarks referenced to true north; floor-plan landmarks (ms-indoor
    /// waypoints) are not, their plan's rotation from north being unknown.
    #[error("the start-position protocol needs landmarks referenced to true north; these are floor-plan coordinates whose rotation from north is unknown (use start-pose)")]
    NoTrueNorth,
    /// Some landmarks are WGS-84 and others floor-plan coordinates: no common frame.
    #[error("landmarks mix WGS-84 and floor-plan coordinates")]
    MixedFrames,
}

/// East/north metres of every landmark around the first one ([`crate::geo::landmarks_en`]);
/// landmarks in two frames are refused.
pub fn local_en(landmarks: &[Landmark]) -> Result<Vec<(f64, f64)>, ProtocolError> {
    crate::geo::landmarks_en(landmarks).map_err(|_| ProtocolError::MixedFrames)
}

/// A landmark protocol.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Protocol {
    /// Start position and the bearing of the first segment given.
    StartPose,
    /// Start position given; heading from the magnetometer-referenced attitude.
    StartPosition {
        /// Magnetic declination at the site, rad, east of true north positive (IPIN site: +4.0°).
        declination_rad: f64,
    },
}

impl Protocol {
    /// Name in reports: `start-pose` or `start-position`.
    pub fn name(&self) -> &'static str {
        match self {
            Protocol::StartPose => "start-pose",
            Protocol::StartPosition { .. } => "start-position",
        }
    }
}

/// Scores `trajectory` against `landmarks` with the `start-pose` protocol.
pub fn evaluate_start_pose(trajectory: &Trajectory, landmarks: &[Landmark]) -> Result<LandmarkResult, ProtocolError> {
    evaluate(trajectory, landmarks, Protocol::StartPose)
}

/// Scores `trajectory` against `landmarks` with `protocol`.
pub fn evaluate(trajectory: &Trajectory, landmarks: &[Landmark], protocol: Protocol) -> Result<LandmarkResult, ProtocolError> {
    if matches!(protocol, Protocol::StartPosition { .. }) && landmarks.first().is_some_and(|l| matches!(l.position, LandmarkPosition::PlanM { .. })) {
        return Err(ProtocolError::NoTrueNorth);
    }
    evaluate_north_up(trajectory, landmarks, protocol)
}

/// [`evaluate`] where floor-plan landmarks are known to be on a north-up plan (x east, y north:
/// a plan was given, as ms-indoor's are drawn), so that `start-position` applies to them too.
pub fn evaluate_north_up(trajectory: &Trajectory, landmarks: &[Landmark], protocol: Protocol) -> Result<LandmarkResult, ProtocolError> {
    let min = match protocol {
        Protocol::StartPose => 3,
        Protocol::StartPosition { .. } => 2,
    };
    if landmarks.len() < min {
        return Err(ProtocolError::TooFewLandmarks(landmarks.len()));
    }
    let l1 = landmarks[0];
    let en = local_en(landmarks)?;
    let p1 = trajectory.position_at(l1.t_s).ok_or(ProtocolError::EmptyTrajectory)?;
    let (rotation_rad, skip) = match protocol {
        Protocol::StartPose => {
            let p2 = trajectory.position_at(landmarks[1].t_s).ok_or(ProtocolError::EmptyTrajectory)?;
            let est_bearing = (p2.1 - p1.1).atan2(p2.0 - p1.0);
            let true_bearing = (en[1].1 - en[0].1).atan2(en[1].0 - en[0].0);
            // With no displacement between the first two landmarks there is nothing to align.
            let moved = (p2.0 - p1.0).hypot(p2.1 - p1.1) > 0.0;
            (if moved { true_bearing - est_bearing } else { 0.0 }, 2)
        }
        // True azimuth = magnetic azimuth + D; ENU angles run counter-clockwise, hence −D.
        Protocol::StartPosition { declination_rad } => (-declination_rad, 1),
    };
    let (c, s) = (rotation_rad.cos(), rotation_rad.sin());
    let align = |p: (f64, f64)| {
        let (dx, dy) = (p.0 - p1.0, p.1 - p1.1);
        (en[0].0 + c * dx - s * dy, en[0].1 + s * dx + c * dy)
    };
    let errors = landmarks
        .iter()
        .zip(&en)
        .skip(skip)
        .map(|(l, &t)| {
            let e = align(trajectory.position_at(l.t_s).unwrap_or(p1));
            LandmarkError { index: l.index, t_s: l.t_s, true_en_m: t, est_en_m: e, error_m: (e.0 - t.0).hypot(e.1 - t.1) }
        })
        .collect();
    let aligned_path = trajectory
        .points()
        .filter(|p| p.t_s >= l1.t_s)
        .map(|p| {
            let (x, y) = align((p.x_m, p.y_m));
            (p.t_s, x, y)
        })
        .collect();
    let landmarks_en = landmarks.iter().zip(&en).map(|(l, &(e, n))| (l.t_s, e, n)).collect();
    Ok(LandmarkResult { errors, rotation_rad, aligned_path, landmarks_en })
}

/// Scores a trajectory drawn on `plan` itself (a method started at landmark 1's plan position,
/// [`crate::nav::MapNav::start`]): nothing is moved or turned; errors at landmarks 2..N. Needs
/// floor-plan landmarks, or WGS-84 ones on a plan read in longitude/latitude.
pub fn evaluate_on_plan(trajectory: &Trajectory, landmarks: &[Landmark], plan: &crate::map::FloorPlan) -> Result<LandmarkResult, ProtocolError> {
    if landmarks.len() < 2 {
        return Err(ProtocolError::TooFewLandmarks(landmarks.len()));
    }
    if trajectory.is_empty() {
        return Err(ProtocolError::EmptyTrajectory);
    }
    let plan: Vec<(f64, f64)> = landmarks.iter().map(|l| plan.position_of(&l.position)).collect::<Option<_>>().ok_or(ProtocolError::NoTrueNorth)?;
    let o = plan[0];
    let rel = |p: (f64, f64)| (p.0 - o.0, p.1 - o.1);
    let errors = landmarks
        .iter()
        .zip(&plan)
        .skip(1)
        .map(|(l, &t)| {
            let e = rel(trajectory.position_at(l.t_s).unwrap_or(o));
            let t = rel(t);
            LandmarkError { index: l.index, t_s: l.t_s, true_en_m: t, est_en_m: e, error_m: (e.0 - t.0).hypot(e.1 - t.1) }
        })
        .collect();
    let aligned_path = trajectory.points().filter(|p| p.t_s >= landmarks[0].t_s).map(|p| (p.t_s, p.x_m - o.0, p.y_m - o.1)).collect();
    let landmarks_en = landmarks.iter().zip(&plan).map(|(l, &p)| (l.t_s, p.0 - o.0, p.1 - o.1)).collect();
    Ok(LandmarkResult { errors, rotation_rad: 0.0, aligned_path, landmarks_en })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geo::LocalTangent;
    use crate::position::TrajectoryPoint;

    #[test]
    fn start_position_turns_magnetic_to_true_north() {
        let tangent = LocalTangent::new(49.0, 11.0);
        let (lat_deg, lon_deg) = tangent.to_geodetic(0.0, 0.0);
        let l1 = Landmark::wgs84(0.0, 1, lat_deg, lon_deg, 0);
        // Walking to true north with declination +4° (magnetic north 4° east of true north).
        let d = 4f64.to_radians();
        let (lat_deg, lon_deg) = tangent.to_geodetic(0.0, 10.0);
        let l2 = Landmark::wgs84(10.0, 2, lat_deg, lon_deg, 0);
        let mut traj = Trajectory::with_capacity(4);
        // Magnetic azimuth of true north = −D: in ENU angles, 90° + D.
        let th = std::f64::consts::FRAC_PI_2 + d;
        traj.push(TrajectoryPoint { t_s: 0.0, x_m: 0.0, y_m: 0.0 });
        traj.push(TrajectoryPoint { t_s: 10.0, x_m: 10.0 * th.cos(), y_m: 10.0 * th.sin() });
        let r = evaluate(&traj, &[l1, l2], Protocol::StartPosition { declination_rad: d }).unwrap();
        assert_eq!(r.errors.len(), 1);
        assert!(r.errors[0].error_m < 1e-6, "{:?}", r.errors);
    }

    #[test]
    fn rotated_but_exact_path_scores_zero() {
        let tangent = LocalTangent::new(49.0, 11.0);
        // Truth: east 10 m, then north 10 m. Estimate: same shape rotated by 30°, offset.
        let truth = [(0.0, 0.0, 0.0), (10.0, 10.0, 0.0), (20.0, 10.0, 10.0)];
        let lms: Vec<Landmark> = truth
            .iter()
            .enumerate()
            .map(|(i, &(t, e, n))| {
                let (lat_deg, lon_deg) = tangent.to_geodetic(e, n);
                Landmark::wgs84(t, i as u32 + 1, lat_deg, lon_deg, 0)
            })
            .collect();
        let mut traj = Trajectory::with_capacity(10);
        let r = 30f64.to_radians();
        for &(t, e, n) in &truth {
            traj.push(TrajectoryPoint { t_s: t, x_m: 5.0 + e * r.cos() - n * r.sin(), y_m: -3.0 + e * r.sin() + n * r.cos() });
        }
        let res = evaluate_start_pose(&traj, &lms).unwrap();
        assert_eq!(res.errors.len(), 1);
        assert!(res.errors[0].error_m < 1e-6, "{:?}", res.errors);
        assert!((res.rotation_rad + r).abs() < 1e-9);
    }

    /// Truth east 10 m then north 10 m as floor-plan waypoints in a plan rotated by an unknown
    /// 25° from east-north (and offset), and the estimate: the walk in its own ENU frame.
    fn plan_walk() -> (Vec<Landmark>, Trajectory) {
        let truth = [(0.0, 0.0, 0.0), (10.0, 10.0, 0.0), (20.0, 10.0, 10.0)];
        let r = 25f64.to_radians();
        let lms = truth
            .iter()
            .enumerate()
            .map(|(i, &(t, e, n))| Landmark::plan(t, i as u32 + 1, 80.0 + e * r.cos() - n * r.sin(), 90.0 + e * r.sin() + n * r.cos(), 1))
            .collect();
        let mut traj = Trajectory::with_capacity(10);
        for &(t, e, n) in &truth {
            traj.push(TrajectoryPoint { t_s: t, x_m: e, y_m: n });
        }
        (lms, traj)
    }

    #[test]
    fn plan_landmarks_score_under_start_pose() {
        let (lms, traj) = plan_walk();
        let res = evaluate_start_pose(&traj, &lms).unwrap();
        assert_eq!(res.errors.len(), 1);
        assert!(res.errors[0].error_m < 1e-9, "{:?}", res.errors);
        assert!((res.rotation_rad - 25f64.to_radians()).abs() < 1e-9);
        // Plan x, y around landmark 1.
        assert_eq!(res.landmarks_en[0], (0.0, 0.0, 0.0));
    }

    #[test]
    fn start_position_refuses_plan_landmarks() {
        let (lms, traj) = plan_walk();
        let e = evaluate(&traj, &lms, Protocol::StartPosition { declination_rad: 0.0 }).unwrap_err();
        assert_eq!(e, ProtocolError::NoTrueNorth);
        let mut mixed = lms.clone();
        mixed[1] = Landmark::wgs84(10.0, 2, 49.0, 11.0, 0);
        assert_eq!(evaluate_start_pose(&traj, &mixed).unwrap_err(), ProtocolError::MixedFrames);
    }

    #[test]
    fn wgs84_landmarks_serialise_as_before() {
        let l = Landmark::wgs84(1.5, 2, 49.25, 11.5, -2);
        let json = serde_json::to_string(&l).unwrap();
        assert_eq!(json, r#"{"t_s":1.5,"index":2,"lat_deg":49.25,"lon_deg":11.5,"floor":-2}"#);
        let p = serde_json::to_string(&Landmark::plan(1.5, 2, 3.0, 4.0, 1)).unwrap();
        assert_eq!(p, r#"{"t_s":1.5,"index":2,"x_m":3.0,"y_m":4.0,"floor":1}"#);
    }
}
