//! Reader for the Microsoft Indoor Location Competition 2.0 walks (`../shared/data/ms-indoor`).
//!
//! Tab-separated lines `unix_time_ms<TAB>TYPE_...<TAB>values...`, after `#` header lines
//! (`startTime:`, site and floor, phone, sensors; `endTime:` at the end). Used records, all in
//! the Android sensor frame ([`crate::sample::DeviceFrame::AndroidW3c`]):
//! * `TYPE_ACCELEROMETER x y z [accuracy]` → [`Sample::Accel`], m/s² including gravity;
//! * `TYPE_GYROSCOPE x y z [accuracy]` → [`Sample::Gyro`], rad/s (Android's bias-compensated rates);
//! * `TYPE_MAGNETIC_FIELD x y z [accuracy]` → [`Sample::Mag`], µT;
//! * `TYPE_ROTATION_VECTOR x y z [accuracy]` → [`Sample::Orientation`]: x, y, z are the vector part
//!   of Android's rotation-vector quaternion, completed with w = √max(0, 1 − |v|²) ≥ 0. It rotates
//!   device coordinates into Android's world frame (x east, y north, z up), i.e. device → ENU:
//!   the same convention and the same conversion as the IPIN `AHRS` records
//!   ([`super::getsensordata`]). The world frame is Android's (magnetic north), not the plan's;
//! * `TYPE_WAYPOINT x y` → [`Sample::Landmark`] with
//!   [`LandmarkPosition::PlanM`](crate::sample::LandmarkPosition::PlanM): metres in the floor
//!   plan's own frame, whose rotation from north is not given. Landmarks are numbered 1, 2, ... in
//!   file order; their floor is the header's `FloorName` (`F<n>` → n, `B<n>` → −n; 0 otherwise).
//!
//! * `TYPE_GYROSCOPE_UNCALIBRATED x y z bx by bz [accuracy]`: with [`read_gyro`]'s `raw`, the raw
//!   rates `x y z` → [`Sample::Gyro`] instead of `TYPE_GYROSCOPE`'s; Android's bias estimate
//!   `bx by bz` (rad/s) from [`android_gyro_bias`].
//!
//! Every other `TYPE_...` record (WiFi, beacons, ...) is skipped and
//! counted in [`Recording::skipped_lines`]. Values after the used ones (accuracy, ...) are ignored.
//!
//! # Time
//! Sample times are seconds since the `#\tstartTime:<unix ms>` header; a file without that header is
//! timed from its earliest used record instead (its first sample is at 0 s). Waypoint lines are not
//! in time order with the sensor lines in the files (the last one is often written late); the
//! recording is sorted by time (stable).

use super::{for_each_line_skipping, parse_f64, sort_by_time, split_fields, FieldName, ParseError};
use crate::sample::{
    AccelSample, GyroSample, Landmark, LogKind, MagSample, OrientationSample, Recording, Sample,
};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Largest unix time in ms accepted: 2⁵³, so that every time stamp is exact in an `f64`.
const MAX_TIME_MS: i64 = 1 << 53;

/// True when `line` (one line of text, untrimmed or trimmed) looks like an ms-indoor line: the
/// `#\tstartTime` header, or a record whose second tab-separated field starts with `TYPE_`.
pub fn looks_like(line: &str) -> bool {
    let l = line.trim();
    l.starts_with("#\tstartTime") || l.split('\t').nth(1).is_some_and(|f| f.trim().starts_with("TYPE_"))
}

/// Parses a unix time in whole milliseconds.
fn parse_time_ms(line: usize, field: &str, what: impl std::fmt::Display) -> Result<i64, ParseError> {
    let f = field.trim();
    match f.parse::<i64>() {
        Ok(t) if (0..=MAX_TIME_MS).contains(&t) => Ok(t),
        Ok(_) => Err(ParseError::new(line, format!("{what}: {f} ms is out of range"))),
        Err(_) => Err(ParseError::new(line, format!("{what}: '{f}' is not a unix time in whole milliseconds"))),
    }
}

/// Floor number of a `FloorName` (`F3` → 3, `B1` → −1); `None` for any other name.
fn floor_number(name: &str) -> Option<i32> {
    let name = name.trim();
    let (sign, digits) = match name.as_bytes().first()? {
        b'F' | b'f' => (1, &name[1..]),
        b'B' | b'b' => (-1, &name[1..]),
        _ => return None,
    };
    digits.parse::<i32>().ok().map(|n| sign * n)
}

/// Reads an ms-indoor walk (gzip or plain text).
pub fn read(bytes: &[u8]) -> Result<Recording, ParseError> {
    read_with(bytes, false)
}

/// [`read`], skipping and counting malformed lines when `skip_bad_lines` is set
/// ([`Recording::bad_lines`]).
pub fn read_with(bytes: &[u8], skip_bad_lines: bool) -> Result<Recording, ParseError> {
    read_gyro(bytes, skip_bad_lines, false)
}

/// [`read_with`], the gyroscope from `TYPE_GYROSCOPE_UNCALIBRATED`'s raw rates when `raw` is set
/// (and `TYPE_GYROSCOPE` skipped), from `TYPE_GYROSCOPE` otherwise.
pub fn read_gyro(bytes: &[u8], skip_bad_lines: bool, raw: bool) -> Result<Recording, ParseError> {
    read_gyro_and_bias(bytes, skip_bad_lines, raw, None)
}

/// [`read_gyro`], and with `bias` Android's estimate from every `TYPE_GYROSCOPE_UNCALIBRATED`
/// record gathered into it, on the recording's clock (one parser for both, so one origin).
fn read_gyro_and_bias(
    bytes: &[u8],
    skip_bad_lines: bool,
    raw_gyro: bool,
    mut bias: Option<&mut Vec<(f64, Vector3<f64>)>>,
) -> Result<Recording, ParseError> {
    let mut bad = (0usize, None);
    // Times are kept in whole unix milliseconds (exact in f64) until the origin is known.
    let mut samples: Vec<Sample> = Vec::new();
    let mut start_ms: Option<i64> = None;
    let mut first_ms = i64::MAX;
    let mut floor = 0i32;
    let mut floor_seen = false;
    let mut skipped = 0usize;
    let mut waypoints = 0u32;

    for_each_line_skipping(bytes, skip_bad_lines, &mut bad, |n, raw| {
        let line = raw.trim();
        if line.is_empty() {
            return Ok(true);
        }
        if let Some(header) = line.strip_prefix('#') {
            for item in header.split('\t').map(str::trim) {
                if let Some(v) = item.strip_prefix("startTime:") {
                    start_ms = Some(parse_time_ms(n, v, "startTime")?);
                } else if let Some(v) = item.strip_prefix("FloorName:") {
                    if !floor_seen {
                        floor = floor_number(v).unwrap_or(0);
                        floor_seen = true;
                    }
                }
            }
            return Ok(true);
        }
        // The records used have at most 8 fields that are read (the uncalibrated gyroscope's).
        let (fields, field_count) = split_fields::<8>(line, b'\t');
        let kind = if field_count > 1 { fields[1].trim() } else { "" };
        if !kind.starts_with("TYPE_") {
            return Err(ParseError::new(
                n,
                "expected a record 'unix_time_ms<TAB>TYPE_...<TAB>values' or a '#' header line",
            ));
        }
        let need = |count: usize| -> Result<(), ParseError> {
            if field_count < count {
                Err(ParseError::new(n, format!("{kind} record has {field_count} fields, expected at least {count}")))
            } else {
                Ok(())
            }
        };
        let f = |index: usize, what: &str| parse_f64(n, fields[index], FieldName { kind, what, index });
        let vector = || -> Result<Vector3<f64>, ParseError> {
            need(5)?;
            Ok(Vector3::new(f(2, "x")?, f(3, "y")?, f(4, "z")?))
        };
        let sample = match kind {
            "TYPE_ACCELEROMETER" => Sample::Accel(AccelSample { t_s: 0.0, accel_mps2: vector()? }),
            "TYPE_GYROSCOPE" if !raw_gyro => Sample::Gyro(GyroSample { t_s: 0.0, gyro_rps: vector()? }),
            "TYPE_GYROSCOPE_UNCALIBRATED" if raw_gyro || bias.is_some() => {
                if let Some(out) = bias.as_deref_mut() {
                    need(8)?;
                    let t_ms = parse_time_ms(n, fields[0], FieldName { kind, what: "unix_time_ms", index: 0 })?;
                    out.push((t_ms as f64, Vector3::new(f(5, "bx")?, f(6, "by")?, f(7, "bz")?)));
                }
                if !raw_gyro {
                    skipped += 1;
                    return Ok(true);
                }
                Sample::Gyro(GyroSample { t_s: 0.0, gyro_rps: vector()? })
            }
            "TYPE_MAGNETIC_FIELD" => Sample::Mag(MagSample { t_s: 0.0, mag_ut: vector()? }),
            "TYPE_ROTATION_VECTOR" => {
                let v = vector()?;
                let s2 = v.norm_squared();
                if s2 > 1.0 + 1e-3 {
                    return Err(ParseError::new(n, format!("{kind} vector part has norm² {s2:.4} > 1")));
                }
                let w = (1.0 - s2).max(0.0).sqrt();
                let q = UnitQuaternion::from_quaternion(Quaternion::new(w, v.x, v.y, v.z));
                Sample::Orientation(OrientationSample { t_s: 0.0, device_to_enu: q })
            }
            "TYPE_WAYPOINT" => {
                need(4)?;
                let (x, y) = (f(2, "x")?, f(3, "y")?);
                waypoints += 1;
                Sample::Landmark(Landmark::plan(0.0, waypoints, x, y, 0))
            }
            _ => {
                skipped += 1;
                return Ok(true);
            }
        };
        let t_ms = parse_time_ms(n, fields[0], FieldName { kind, what: "unix_time_ms", index: 0 })?;
        first_ms = first_ms.min(t_ms);
        samples.push(set_time(sample, t_ms as f64));
        Ok(true)
    })?;

    if samples.is_empty() {
        return Err(ParseError::new(
            0,
            "no TYPE_ACCELEROMETER/GYROSCOPE/MAGNETIC_FIELD/ROTATION_VECTOR/WAYPOINT records found: not an ms-indoor walk",
        ));
    }
    let origin_ms = start_ms.unwrap_or(first_ms) as f64;
    for (t, _) in bias.iter_mut().flat_map(|b| b.iter_mut()) {
        *t = (*t - origin_ms) / 1000.0;
    }
    for s in &mut samples {
        let t_s = (s.t_s() - origin_ms) / 1000.0;
        *s = set_time(*s, t_s);
        if let Sample::Landmark(l) = s {
            l.floor = floor;
        }
    }
    sort_by_time(&mut samples);
    Ok(Recording { samples, kind: LogKind::MsIndoor, skipped_lines: skipped, truncated: None, bad_lines: bad.0, first_bad_line: bad.1 })
}

/// Android's estimate of the gyroscope's bias on every `TYPE_GYROSCOPE_UNCALIBRATED` record:
/// (time, s, on [`read`]'s clock; `bx by bz`, rad/s, device frame). Malformed records are errors
/// with their line, as in [`read`].
pub fn android_gyro_bias(bytes: &[u8]) -> Result<Vec<(f64, Vector3<f64>)>, ParseError> {
    let mut out = Vec::new();
    read_gyro_and_bias(bytes, false, false, Some(&mut out))?;
    Ok(out)
}

/// Android's bias about the vertical, rad/s, averaged over a walk: each of `bias`
/// ([`android_gyro_bias`]) projected on "up" in the device frame (the accelerometer's direction,
/// low-passed over 1 s, from `rec`), which is how the fused filter's bias state is defined.
/// `None` when no bias record follows an accelerometer sample.
pub fn android_vertical_bias_rps(rec: &Recording, bias: &[(f64, Vector3<f64>)]) -> Option<f64> {
    let mut up = None::<Vector3<f64>>;
    let mut t_last = f64::NAN;
    let mut j = 0;
    let (mut sum, mut n) = (0.0, 0usize);
    for s in &rec.samples {
        if let Sample::Accel(a) = s {
            let alpha = if t_last.is_finite() { (a.t_s - t_last).clamp(0.0, 1.0) } else { 1.0 };
            t_last = a.t_s;
            up = Some(up.map_or(a.accel_mps2, |u| u + (a.accel_mps2 - u) * alpha));
        }
        while j < bias.len() && bias[j].0 <= s.t_s() {
            if let Some(u) = up.and_then(|u| u.try_normalize(1e-6)) {
                sum += bias[j].1.dot(&u);
                n += 1;
            }
            j += 1;
        }
    }
    (n > 0 && sum.is_finite()).then(|| sum / n as f64)
}

/// `sample` with its time set to `t_s`.
fn set_time(mut sample: Sample, t_s: f64) -> Sample {
    match &mut sample {
        Sample::Accel(a) => a.t_s = t_s,
        Sample::Gyro(g) => g.t_s = t_s,
        Sample::Mag(m) => m.t_s = t_s,
        Sample::Orientation(o) => o.t_s = t_s,
        Sample::Landmark(l) => l.t_s = t_s,
        Sample::Pressure(p) => p.t_s = t_s,
    }
    sample
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sample::LandmarkPosition;

    const WALK: &str = "#\tstartTime:1574559495255\n\
        #\tSiteID:5dd3\tSiteName:x\tFloorId:5dd4\tFloorName:F2\n\
        #\ttype:1\tname:BMI160 Accelerometer\tversion:2062600\n\
        1574559495263\tTYPE_WAYPOINT\t81.317215\t93.31349\n\
        1574559495401\tTYPE_ACCELEROMETER\t-0.85562134\t1.8243561\t9.826508\t2\n\
        1574559495401\tTYPE_MAGNETIC_FIELD\t29.78363\t6.427002\t-30.062866\t3\n\
        1574559495401\tTYPE_GYROSCOPE\t-0.3919525\t-0.07966614\t0.09211731\t3\n\
        1574559495401\tTYPE_ROTATION_VECTOR\t0.0\t0.0\t0.70710678\t3\n\
        1574559495401\tTYPE_GYROSCOPE_UNCALIBRATED\t-0.35\t0.0017\t0.057\t-0.0015\t-6.2561035E-4\t-1.373291E-4\t3\n\
        1574559495421\tTYPE_ACCELEROMETER\t-0.67066956\t1.879425\t9.925873\t2\n\
        1574559496000\tTYPE_GYROSCOPE\t0.1\t0.2\t0.3\t3\n\
        1574559495978\tTYPE_WAYPOINT\t75.371765\t94.800575\n\
        #\tendTime:1574559526762\n";

    #[test]
    fn reads_every_used_record_in_time_order_and_skips_the_rest() {
        let rec = read(WALK.as_bytes()).unwrap();
        assert_eq!(rec.kind, LogKind::MsIndoor);
        assert_eq!(rec.skipped_lines, 1);
        let count = |f: fn(&Sample) -> bool| rec.samples.iter().filter(|s| f(s)).count();
        assert_eq!(count(|s| matches!(s, Sample::Accel(_))), 2);
        assert_eq!(count(|s| matches!(s, Sample::Gyro(_))), 2);
        assert_eq!(count(|s| matches!(s, Sample::Mag(_))), 1);
        assert_eq!(count(|s| matches!(s, Sample::Orientation(_))), 1);
        let ts: Vec<f64> = rec.samples.iter().map(|s| s.t_s()).collect();
        assert!(ts.windows(2).all(|w| w[0] <= w[1]), "{ts:?}");
        // Seconds since startTime; the late-written waypoint is sorted before the last gyro.
        assert!((ts[0] - 0.008).abs() < 1e-12, "{ts:?}");
        assert!((ts[ts.len() - 1] - 0.745).abs() < 1e-12, "{ts:?}");
        let lms = rec.landmarks();
        assert_eq!(lms.len(), 2);
        assert_eq!((lms[0].index, lms[1].index), (1, 2));
        assert_eq!(lms[1].position, LandmarkPosition::PlanM { x_m: 75.371765, y_m: 94.800575 });
        assert!((lms[1].t_s - 0.723).abs() < 1e-12);
        assert_eq!(lms[0].floor, 2);
        let Sample::Accel(a) = rec.samples[1] else { panic!("{:?}", rec.samples[1]) };
        assert_eq!(a.accel_mps2, Vector3::new(-0.85562134, 1.8243561, 9.826508));
    }

    #[test]
    fn the_raw_gyroscope_and_androids_bias_come_from_the_uncalibrated_records() {
        let gyro = |rec: &Recording| -> Vec<(f64, Vector3<f64>)> {
            rec.samples.iter().filter_map(|s| if let Sample::Gyro(g) = s { Some((g.t_s, g.gyro_rps)) } else { None }).collect()
        };
        let raw = read_gyro(WALK.as_bytes(), false, true).unwrap();
        let g = gyro(&raw);
        assert_eq!(g.len(), 1, "only the uncalibrated record");
        assert!((g[0].0 - 0.146).abs() < 1e-12);
        assert_eq!(g[0].1, Vector3::new(-0.35, 0.0017, 0.057));
        assert_eq!(raw.skipped_lines, 2, "the two calibrated records");
        assert_eq!(gyro(&read(WALK.as_bytes()).unwrap()).len(), 2);
        let b = android_gyro_bias(WALK.as_bytes()).unwrap();
        assert_eq!(b.len(), 1);
        assert!((b[0].0 - 0.146).abs() < 1e-12);
        assert_eq!(b[0].1, Vector3::new(-0.0015, -6.2561035E-4, -1.373291E-4));
        // A short uncalibrated record: an error with its line, not a panic.
        let bad = WALK.replace("-0.0015\t-6.2561035E-4\t-1.373291E-4\t3", "-0.0015");
        assert_eq!(android_gyro_bias(bad.as_bytes()).unwrap_err().line, 9);
        // Through the reader settings.
        let settings = crate::io::ReaderSettings { raw_gyro: true, ..Default::default() };
        assert_eq!(gyro(&crate::io::read_log(WALK.as_bytes(), &settings).unwrap()).len(), 1);
    }

    #[test]
    fn rotation_vector_is_completed_to_a_unit_device_to_enu_quaternion() {
        let rec = read(WALK.as_bytes()).unwrap();
        let q = rec.samples.iter().find_map(|s| match s {
            Sample::Orientation(o) => Some(o.device_to_enu),
            _ => None,
        });
        let q = q.unwrap();
        // 90° about z: the device's y axis (top of the screen) points west in ENU.
        assert!((q.angle().to_degrees() - 90.0).abs() < 1e-3);
        let y = q * Vector3::y();
        assert!((y - Vector3::new(-1.0, 0.0, 0.0)).norm() < 1e-6, "{y}");
    }

    #[test]
    fn without_start_time_the_earliest_record_is_time_zero() {
        let text = "1000\tTYPE_GYROSCOPE\t0\t0\t0\t3\n900\tTYPE_WAYPOINT\t1\t2\n2500\tTYPE_ACCELEROMETER\t0\t0\t9.8\n";
        let rec = read(text.as_bytes()).unwrap();
        let ts: Vec<f64> = rec.samples.iter().map(|s| s.t_s()).collect();
        assert_eq!(ts, vec![0.0, 0.1, 1.6]);
        assert_eq!(rec.landmarks()[0].floor, 0);
    }

    #[test]
    fn malformed_lines_are_errors_with_their_line_number() {
        let bad = |body: &str| read(format!("#\tstartTime:1000\n#\tFloorName:B1\n{body}\n").as_bytes()).unwrap_err();
        let e = bad("1001\tTYPE_ACCELEROMETER\t0.1\tabc\t9.8\t3");
        assert_eq!(e.line, 3);
        assert!(e.message.contains("TYPE_ACCELEROMETER y (field 4): 'abc' is not a number"), "{e}");
        let e = bad("1001\tTYPE_GYROSCOPE\t0.1\t0.2");
        assert_eq!(e.line, 3);
        assert!(e.message.contains("expected at least 5"), "{e}");
        let e = bad("1001\tTYPE_WAYPOINT\t3.0");
        assert!(e.line == 3 && e.message.contains("expected at least 4"), "{e}");
        let e = bad("12.5\tTYPE_MAGNETIC_FIELD\t1\t2\t3");
        assert!(e.line == 3 && e.message.contains("whole milliseconds"), "{e}");
        let e = bad("1001\tTYPE_ROTATION_VECTOR\t0.9\t0.9\t0.0\t3");
        assert!(e.line == 3 && e.message.contains("norm²"), "{e}");
        let e = bad("1001\tTYPE_ACCELEROMETER\tNaN\t0\t9.8");
        assert!(e.line == 3 && e.message.contains("finite"), "{e}");
        let e = bad("1001 TYPE_ACCELEROMETER 0 0 9.8");
        assert!(e.line == 3 && e.message.contains("TYPE_"), "{e}");
        let e = read(b"#\tstartTime:soon\n").unwrap_err();
        assert!(e.line == 1 && e.message.contains("startTime"), "{e}");
        // A malformed line after good ones names its own line.
        let e = read(format!("{WALK}1574559497000\tTYPE_GYROSCOPE\t1\t2\t-\n").as_bytes()).unwrap_err();
        assert_eq!(e.line, WALK.lines().count() + 1);
    }

    #[test]
    fn floor_names() {
        assert_eq!(floor_number("F4"), Some(4));
        assert_eq!(floor_number("B1"), Some(-1));
        assert_eq!(floor_number("L2"), None);
        assert_eq!(floor_number(""), None);
    }

    #[test]
    fn gzip_is_read_and_empty_input_refused() {
        use flate2::{write::GzEncoder, Compression};
        use std::io::Write;
        let mut enc = GzEncoder::new(Vec::new(), Compression::default());
        enc.write_all(WALK.as_bytes()).unwrap();
        let gz = enc.finish().unwrap();
        assert_eq!(read(&gz).unwrap().samples.len(), read(WALK.as_bytes()).unwrap().samples.len());
        assert!(read(b"").is_err());
        assert!(read(b"#\tstartTime:1\n1\tTYPE_WIFI\ta\tb\n").is_err());
    }

    #[test]
    fn detected_and_dispatched_by_read_log() {
        use crate::io::{detect_kind, read_log, ReaderSettings};
        assert_eq!(detect_kind(WALK.as_bytes()).unwrap(), LogKind::MsIndoor);
        let headerless = "1000\tTYPE_GYROSCOPE\t0\t0\t0\t3\n";
        assert_eq!(detect_kind(headerless.as_bytes()).unwrap(), LogKind::MsIndoor);
        assert_eq!(read_log(WALK.as_bytes(), &ReaderSettings::default()).unwrap().kind, LogKind::MsIndoor);
        assert!(looks_like("#\tstartTime:1"));
        assert!(!looks_like("ACCE;0.1;1.0;0.1;0.2;9.8;3"));
        assert!(!looks_like("Time (s),Gyroscope X (deg/s)"));
    }
}
