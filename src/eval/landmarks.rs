//! Landmark error protocol `start-pose` (IPIN logs and the synthetic walk).
//!
//! Landmarks are converted to east/north metres around the first landmark. The estimated path
//! is translated so that it is at landmark 1 at landmark 1's time, then rotated about that point
//! so that its displacement between the times of landmarks 1 and 2 points along the true bearing
//! from landmark 1 to landmark 2 (no scale fitting). The error is the Euclidean distance at
//! every landmark from the third on, at the landmark's time stamp.

use super::geo::LocalTangent;
use crate::position::Trajectory;
use crate::sample::Landmark;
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
pub enum EvalError {
    /// Fewer than three landmarks.
    #[error("need at least 3 landmarks, the log has {0}")]
    TooFewLandmarks(usize),
    /// The pipeline produced no trajectory.
    #[error("empty trajectory")]
    EmptyTrajectory,
}

/// Scores `trajectory` against `landmarks` with the `start-pose` protocol.
pub fn evaluate_start_pose(trajectory: &Trajectory, landmarks: &[Landmark]) -> Result<LandmarkResult, EvalError> {
    if landmarks.len() < 3 {
        return Err(EvalError::TooFewLandmarks(landmarks.len()));
    }
    let (l1, l2) = (landmarks[0], landmarks[1]);
    let tangent = LocalTangent::new(l1.lat_deg, l1.lon_deg);
    let en: Vec<(f64, f64)> = landmarks.iter().map(|l| tangent.to_en(l.lat_deg, l.lon_deg)).collect();
    let p1 = trajectory.position_at(l1.t_s).ok_or(EvalError::EmptyTrajectory)?;
    let p2 = trajectory.position_at(l2.t_s).ok_or(EvalError::EmptyTrajectory)?;
    let est_bearing = (p2.1 - p1.1).atan2(p2.0 - p1.0);
    let true_bearing = (en[1].1 - en[0].1).atan2(en[1].0 - en[0].0);
    // With no displacement between the first two landmarks there is nothing to align: no rotation.
    let moved = (p2.0 - p1.0).hypot(p2.1 - p1.1) > 0.0;
    let rotation_rad = if moved { true_bearing - est_bearing } else { 0.0 };
    let (c, s) = (rotation_rad.cos(), rotation_rad.sin());
    let align = |p: (f64, f64)| {
        let (dx, dy) = (p.0 - p1.0, p.1 - p1.1);
        (en[0].0 + c * dx - s * dy, en[0].1 + s * dx + c * dy)
    };
    let errors = landmarks
        .iter()
        .zip(&en)
        .skip(2)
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::position::TrajectoryPoint;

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
                Landmark { t_s: t, index: i as u32 + 1, lat_deg, lon_deg, floor: 0 }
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
}
