//! Reader for the PyShoe motion-capture trials (`../shared/data/foot-vicon`): one `#` comment
//! line, then the header `t_s, ax_mps2, ay_mps2, az_mps2, gx_rps, gy_rps, gz_rps, vicon_x_m,
//! vicon_y_m, vicon_z_m, zv_shoe` (columns found by name), 200 Hz. The IMU axes are kept as
//! recorded (the accelerometer reads about −9.8 m/s² on z at rest: specific force in a z-down
//! frame, as [`crate::sample::AccelSample`] expects of any frame). The Vicon position of the foot
//! at every sample is the ground truth, returned apart from the samples by [`read_with_truth`].
//!
//! **The Vicon columns form a left-handed frame** (z up) with respect to the IMU's axes, which
//! are right-handed: integrating the gyroscope between two stance phases predicts the
//! accelerometer's gravity direction at the second to a median 0.75° as recorded, and to 24-30°
//! with the angular rate negated or any one axis mirrored (trial 2017-11-22-11-22-46); and on
//! every trial checked, the foot tracker's path fits the Vicon path by a reflection (median
//! 0.06-0.75 m) and not by any rotation (0.4-2.1 m). The reader therefore negates `vicon_y_m`:
//! [`MocapTruth::position_m`] is right-handed, and a rotation aligns it with an estimate.

use super::csv_rows::{self, Row};
use super::ParseError;
use crate::sample::{AccelSample, GyroSample, LogKind, Recording, Sample};
use nalgebra::Vector3;
use serde::Serialize;

/// The motion-capture truth of a trial: one row per IMU sample.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct MocapTruth {
    /// Sample times, s (the IMU's).
    pub t_s: Vec<f64>,
    /// Vicon position of the foot, m, in the motion-capture room's frame made right-handed
    /// (`vicon_y_m` negated, see the module documentation; z up, arbitrary yaw).
    pub position_m: Vec<Vector3<f64>>,
    /// The data set's own zero-velocity label (SHOE with a per-trial threshold), when present.
    pub zero_velocity: Vec<bool>,
}

impl MocapTruth {
    /// The truth position at `t_s`, linearly interpolated (`None` outside the trial).
    pub fn position_at(&self, t_s: f64) -> Option<Vector3<f64>> {
        let n = self.t_s.len();
        if n == 0 || !t_s.is_finite() || t_s < self.t_s[0] || t_s > self.t_s[n - 1] {
            return None;
        }
        let i = self.t_s.partition_point(|&t| t <= t_s);
        if i == 0 {
            return Some(self.position_m[0]);
        }
        if i >= n {
            return Some(self.position_m[n - 1]);
        }
        let (t0, t1) = (self.t_s[i - 1], self.t_s[i]);
        let f = if t1 > t0 { (t_s - t0) / (t1 - t0) } else { 0.0 };
        Some(self.position_m[i - 1] + (self.position_m[i] - self.position_m[i - 1]) * f)
    }
}

/// True when `line` is this format's header (or its leading comment).
pub fn looks_like(line: &str) -> bool {
    let l = line.trim();
    l.starts_with("# PyShoe") || (l.contains("ax_mps2") && l.contains("gx_rps"))
}

/// Reads a trial's IMU samples (gzip or plain).
pub fn read(bytes: &[u8]) -> Result<Recording, ParseError> {
    read_with(bytes, false).map(|(r, _)| r)
}

/// Reads a trial's IMU samples and its motion-capture truth (gzip or plain). The Vicon and
/// zero-velocity columns are optional: without them the truth is empty.
pub fn read_with_truth(bytes: &[u8]) -> Result<(Recording, MocapTruth), ParseError> {
    read_with(bytes, false)
}

/// [`read_with_truth`], skipping and counting malformed rows when `skip_bad_lines` is set
/// ([`crate::io::ReaderSettings::skip_bad_lines`]; a skipped row leaves no sample and no truth).
pub fn read_with(bytes: &[u8], skip_bad_lines: bool) -> Result<(Recording, MocapTruth), ParseError> {
    let mut rdr = csv_rows::reader(bytes, true);
    let headers = rdr.headers().map_err(csv_rows::error)?.clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let cols = |names: [&str; 3]| Some([col(names[0])?, col(names[1])?, col(names[2])?]);
    let (Some(t), Some(a), Some(g)) =
        (col("t_s"), cols(["ax_mps2", "ay_mps2", "az_mps2"]), cols(["gx_rps", "gy_rps", "gz_rps"]))
    else {
        return Err(ParseError::new(2, "PyShoe CSV header must name t_s, ax_mps2..az_mps2 and gx_rps..gz_rps"));
    };
    let vicon = cols(["vicon_x_m", "vicon_y_m", "vicon_z_m"]);
    let zv = col("zv_shoe");
    let mut samples = Vec::new();
    let mut truth = MocapTruth::default();
    let mut record = csv::StringRecord::new();
    let mut last_t = f64::NEG_INFINITY;
    let mut bad: csv_rows::Skipped = (0, None);
    while rdr.read_record(&mut record).map_err(csv_rows::error)? {
        let row = Row::new(&record, 0);
        let parsed = (|| {
            let t_s = row.f64(t, "t_s")?;
            let accel_mps2 = row.vec3(a, "accelerometer")?;
            let gyro_rps = row.vec3(g, "gyroscope")?;
            let p = vicon.map(|c| row.vec3(c, "vicon position")).transpose()?;
            let z = match (vicon, zv) {
                (Some(_), Some(i)) => Some(row.f64(i, "zv_shoe")? > 0.5),
                _ => None,
            };
            row.increasing("t_s", t_s, &mut last_t)?;
            samples.push(Sample::Accel(AccelSample { t_s, accel_mps2 }));
            samples.push(Sample::Gyro(GyroSample { t_s, gyro_rps }));
            if let Some(p) = p {
                truth.t_s.push(t_s);
                truth.position_m.push(Vector3::new(p.x, -p.y, p.z));
                if let Some(z) = z {
                    truth.zero_velocity.push(z);
                }
            }
            Ok(())
        })();
        csv_rows::skip_or_fail(parsed, skip_bad_lines, &mut bad)?;
    }
    if samples.is_empty() {
        return Err(ParseError::new(2, "PyShoe CSV has no data rows"));
    }
    Ok((Recording { samples, kind: LogKind::PyShoeCsv, skipped_lines: 0, truncated: None, bad_lines: bad.0, first_bad_line: bad.1 }, truth))
}

#[cfg(test)]
mod tests {
    use super::*;
    const CSV: &str = "# PyShoe Vicon room trial x\n\
        t_s,ax_mps2,ay_mps2,az_mps2,gx_rps,gy_rps,gz_rps,vicon_x_m,vicon_y_m,vicon_z_m,zv_shoe\n\
        0.005,0,0,-9.8,0.1,0,0,1,2,0.1,1\n0.010,0,0,-9.8,0,0,0,1.5,2,0.1,0\n";

    #[test]
    fn reads_samples_and_truth() {
        let (rec, truth) = read_with_truth(CSV.as_bytes()).unwrap();
        assert_eq!(rec.samples.len(), 4);
        assert_eq!(rec.kind, LogKind::PyShoeCsv);
        assert_eq!(truth.t_s, vec![0.005, 0.010]);
        assert_eq!(truth.zero_velocity, vec![true, false]);
        let p = truth.position_at(0.0075).unwrap();
        assert!((p.x - 1.25).abs() < 1e-12);
        assert_eq!((p.y, p.z), (-2.0, 0.1), "vicon y negated: the frame made right-handed");
        assert!(truth.position_at(0.02).is_none());
    }

    #[test]
    fn bad_rows_name_their_line() {
        let e = read(format!("{CSV}0.015,0,zz,0,0,0,0,1,2,0,0\n").as_bytes()).unwrap_err();
        assert_eq!(e.line, 5, "{e}");
        let e = read(format!("{CSV}0.001,0,0,0,0,0,0,1,2,0,0\n").as_bytes()).unwrap_err();
        assert!(e.message.contains("does not increase"), "{e}");
        assert!(read(b"# PyShoe\nt_s,a,b\n1,2,3\n").is_err());
        assert!(read(b"# PyShoe\nt_s,ax_mps2,ay_mps2,az_mps2,gx_rps,gy_rps,gz_rps\n").is_err());
    }
}
