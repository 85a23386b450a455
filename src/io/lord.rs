//! Reader for LORD MicroStrain SensorConnect CSV exports (`../shared/data/foot-gcp`, a
//! 3DM-GX5 on the foot): a header `Time, <device>:scaledAccelX, ..Y, ..Z, <device>:scaledGyroX..Z,
//! <device>:scaledMagX..Z, roll, pitch, yaw` (columns found by the part after the colon), then
//! one row per sample. Units: time s, acceleration g (converted with standard gravity), angular
//! rate rad/s, magnetic field gauss (converted to µT, 1 G = 100 µT). The IMU axes are kept as
//! recorded (z reads about −1 g at rest: specific force in a z-down frame). The IMU's own
//! roll/pitch/yaw columns are not read.
//!
//! **The estimation filter's channels.** When the same sensor exports its estimation filter's
//! channels instead, the header names `<device>:estCompensatedAccelX..Z` (m/s², not converted),
//! `<device>:estAngularRateX..Z` (rad/s) and `estRoll/Pitch/Yaw` (not read), each followed by a
//! `<channel>:valid` column (1 or 0). A sample (the row's acceleration, or its angular rate) with
//! a channel flagged 0 is not used: it is counted in the recording's `skipped_lines`.
//!
//! **Bunched time stamps.** An export can carry the host's receive time instead of the IMU's
//! clock: rows then arrive in bursts (`walk40`: a fifth of the intervals are under 0.1 ms or
//! about 12 ms, at a mean of 5.000 ms). Where more than 5 % of the intervals lie outside half to
//! one and a half times the mean interval and the rows fit a uniform clock within 0.1 s, the rows
//! are re-timed on that clock (a least-squares line through row number and time): the IMU samples
//! at a fixed rate, and integrating with the receive intervals would not.

use super::xio::STANDARD_GRAVITY_MPS2;
use super::csv_rows::{self, Row};
use super::ParseError;
use crate::sample::{AccelSample, GyroSample, LogKind, MagSample, Recording, Sample};

/// Microtesla per gauss.
pub const UT_PER_GAUSS: f64 = 100.0;

/// True when `line` is this format's header.
pub fn looks_like(line: &str) -> bool {
    (line.contains(":scaledAccelX") && line.contains(":scaledGyroX")) || (line.contains(":estCompensatedAccelX") && line.contains(":estAngularRateX"))
}

/// Reads a SensorConnect CSV (gzip or plain).
pub fn read(bytes: &[u8]) -> Result<Recording, ParseError> {
    read_with(bytes, false)
}

/// [`read`], skipping and counting malformed rows when `skip_bad_lines` is set.
pub fn read_with(bytes: &[u8], skip_bad_lines: bool) -> Result<Recording, ParseError> {
    let mut rdr = csv_rows::reader(bytes, false);
    let headers = rdr.headers().map_err(csv_rows::error)?.clone();
    let col = |name: &str| {
        headers.iter().position(|h| h.rsplit(':').next().is_some_and(|c| c.eq_ignore_ascii_case(name)))
    };
    let cols = |p: &str| Some([col(&format!("{p}X"))?, col(&format!("{p}Y"))?, col(&format!("{p}Z"))?]);
    // A channel's validity flag: the column `<device>:<channel>:valid`.
    let valid = |name: &str| headers.iter().position(|h| h.to_ascii_lowercase().ends_with(&format!(":{}:valid", name.to_ascii_lowercase())));
    let valids = |p: &str| Some([valid(&format!("{p}X"))?, valid(&format!("{p}Y"))?, valid(&format!("{p}Z"))?]);
    // The scaled channels (g), or the estimation filter's (m/s², with validity flags).
    let (t, a, g, accel_scale, flags) = match (col("Time"), cols("scaledAccel"), cols("scaledGyro"), cols("estCompensatedAccel"), cols("estAngularRate")) {
        (Some(t), Some(a), Some(g), _, _) => (t, a, g, STANDARD_GRAVITY_MPS2, None),
        (Some(t), _, _, Some(a), Some(g)) => (t, a, g, 1.0, Some((valids("estCompensatedAccel"), valids("estAngularRate")))),
        _ => return Err(ParseError::new(1, "SensorConnect CSV header must name Time and scaledAccelX..Z and scaledGyroX..Z, or estCompensatedAccelX..Z and estAngularRateX..Z")),
    };
    let m = if flags.is_none() { cols("scaledMag") } else { None };
    let mut invalid = 0usize;
    let mut samples = Vec::new();
    let mut record = csv::StringRecord::new();
    let mut last_t = f64::NEG_INFINITY;
    let mut rows = 0usize;
    let mut bad: csv_rows::Skipped = (0, None);
    while rdr.read_record(&mut record).map_err(csv_rows::error)? {
        let row = Row::new(&record, 0);
        let parsed = (|| {
            let t_s = row.f64(t, "Time")?;
            let accel_mps2 = row.vec3(a, "acceleration")? * accel_scale;
            let gyro_rps = row.vec3(g, "angular rate")?;
            let mag = m.map(|c| row.vec3(c, "magnetic field")).transpose()?;
            // Each flag 1 (or absent: a channel without a flag column is taken as valid).
            let ok = |c: Option<[usize; 3]>| -> Result<bool, ParseError> {
                let Some(c) = c else { return Ok(true) };
                Ok(row.vec3(c, "validity flag")?.iter().all(|&f| f != 0.0))
            };
            let (accel_ok, gyro_ok) = match flags {
                Some((fa, fg)) => (ok(fa)?, ok(fg)?),
                None => (true, true),
            };
            row.increasing("Time", t_s, &mut last_t)?;
            if accel_ok {
                samples.push(Sample::Accel(AccelSample { t_s, accel_mps2 }));
            } else {
                invalid += 1;
            }
            if gyro_ok {
                samples.push(Sample::Gyro(GyroSample { t_s, gyro_rps }));
            } else {
                invalid += 1;
            }
            if let Some(mag) = mag {
                samples.push(Sample::Mag(MagSample { t_s, mag_ut: mag * UT_PER_GAUSS }));
            }
            rows += 1;
            Ok(())
        })();
        csv_rows::skip_or_fail(parsed, skip_bad_lines, &mut bad)?;
    }
    if rows == 0 {
        return Err(ParseError::new(2, "SensorConnect CSV has no data rows"));
    }
    let per_row = 2 + usize::from(m.is_some());
    if samples.len() == rows * per_row {
        retime_if_bunched(&mut samples, per_row);
    }
    Ok(Recording { samples, kind: LogKind::LordCsv, skipped_lines: invalid, truncated: None, bad_lines: bad.0, first_bad_line: bad.1 })
}

/// Largest distance of a row from the fitted uniform clock for re-timing, s.
const MAX_RETIME_RESIDUAL_S: f64 = 0.1;

/// Re-times rows of `per_row` samples each on a uniform clock where their time stamps come in
/// bursts (see the module's documentation); otherwise leaves them.
fn retime_if_bunched(samples: &mut [Sample], per_row: usize) {
    let times: Vec<f64> = samples.iter().step_by(per_row).map(Sample::t_s).collect();
    let n = times.len();
    if n < 20 {
        return;
    }
    let mean_dt = (times[n - 1] - times[0]) / (n - 1) as f64;
    let off = times.windows(2).filter(|w| !(0.5 * mean_dt..=1.5 * mean_dt).contains(&(w[1] - w[0]))).count();
    if off * 20 < n {
        return;
    }
    // Least squares t = a + b·k.
    let kbar = (n - 1) as f64 / 2.0;
    let tbar = times.iter().sum::<f64>() / n as f64;
    let (sxy, sxx) = times.iter().enumerate().fold((0.0, 0.0), |(sxy, sxx), (k, t)| {
        let dk = k as f64 - kbar;
        (sxy + dk * (t - tbar), sxx + dk * dk)
    });
    let b = sxy / sxx;
    let a = tbar - b * kbar;
    if b.is_nan() || b <= 0.0 || times.iter().enumerate().any(|(k, t)| (t - (a + b * k as f64)).abs() > MAX_RETIME_RESIDUAL_S) {
        return;
    }
    for (k, row) in samples.chunks_mut(per_row).enumerate() {
        let t = a + b * k as f64;
        for s in row {
            match s {
                Sample::Accel(x) => x.t_s = t,
                Sample::Gyro(x) => x.t_s = t,
                Sample::Mag(x) => x.t_s = t,
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    const CSV: &str = "Time,d:scaledAccelX,d:scaledAccelY,d:scaledAccelZ,d:scaledGyroX,d:scaledGyroY,d:scaledGyroZ,d:scaledMagX,d:scaledMagY,d:scaledMagZ,d:roll,d:pitch,d:yaw\n\
        0,0,0,-1,0.5,0,0,0.2,0,0.4,0,0,0\n0.005,0,0,-1,0,0,0,0.2,0,0.4,0,0,0\n";

    #[test]
    fn converts_units() {
        let rec = read(CSV.as_bytes()).unwrap();
        assert_eq!(rec.samples.len(), 6);
        assert_eq!(rec.kind, LogKind::LordCsv);
        match (rec.samples[0], rec.samples[1], rec.samples[2]) {
            (Sample::Accel(a), Sample::Gyro(g), Sample::Mag(m)) => {
                assert!((a.accel_mps2.z + STANDARD_GRAVITY_MPS2).abs() < 1e-12);
                assert_eq!(g.gyro_rps.x, 0.5);
                assert!((m.mag_ut.x - 20.0).abs() < 1e-12);
            }
            s => panic!("{s:?}"),
        }
    }

    #[test]
    fn bunched_time_stamps_are_retimed_and_even_ones_kept() {
        let row = |t: f64| format!("{t},0,0,-1,0,0,0,0.2,0,0.4,0,0,0\n");
        let head = CSV.lines().next().unwrap();
        // 200 rows at 5 ms, received in pairs: 0.01 ms, then 9.99 ms.
        let bunched: String = (0..200).map(|k| row((k / 2) as f64 * 0.01 + (k % 2) as f64 * 1e-5)).collect();
        let rec = read(format!("{head}\n{bunched}").as_bytes()).unwrap();
        let t: Vec<f64> = rec.samples.iter().step_by(3).map(Sample::t_s).collect();
        assert!(t.windows(2).all(|w| ((w[1] - w[0]) - 0.005).abs() < 1e-5), "{:?}", &t[..4]);
        assert!(rec.samples.chunks(3).all(|r| r.iter().all(|s| s.t_s() == r[0].t_s())));
        let even: String = (0..200).map(|k| row(k as f64 * 0.005)).collect();
        let rec = read(format!("{head}\n{even}").as_bytes()).unwrap();
        assert_eq!(rec.samples[3 * 7].t_s(), 7.0 * 0.005);
        // Bunched, but with a 2 s gap: no uniform clock fits, the stamps are kept.
        let gap: String = (0..200).map(|k| row((k / 2) as f64 * 0.01 + (k % 2) as f64 * 1e-5 + if k >= 100 { 2.0 } else { 0.0 })).collect();
        let rec = read(format!("{head}\n{gap}").as_bytes()).unwrap();
        assert_eq!(rec.samples[3].t_s(), 1e-5);
    }

    /// The estimation filter's export, as the sensor writes it (`Time,` then each channel and
    /// its `:valid` column, the serial in the prefix; 250 rows a second from 0): a fixture made
    /// here, at rest (z ≈ −9.8 m/s²) turning at 0.5 rad/s about z, one row's acceleration
    /// flagged invalid and one row's angular rate.
    fn est_csv(rows: usize) -> String {
        let d = "inertial-6253.76535";
        let chans = ["estCompensatedAccelX", "estCompensatedAccelY", "estCompensatedAccelZ", "estAngularRateX", "estAngularRateY", "estAngularRateZ", "estRoll", "estPitch", "estYaw"];
        let mut out = String::from("Time");
        for c in chans {
            out += &format!(",{d}:{c},{d}:{c}:valid");
        }
        out += "\n";
        for k in 0..rows {
            let t = k as f64 / 250.0;
            let (va, vg) = (if k == 3 { 0 } else { 1 }, if k == 5 { 0 } else { 1 });
            let v = [0.01, -0.02, -9.79, 0.0, 0.0, 0.5, 0.0, 0.0, 0.5 * t];
            let flags = [va, va, va, vg, vg, vg, 1, 1, 1];
            out += &format!("{t:.3}");
            for (x, f) in v.iter().zip(flags) {
                out += &format!(",{x},{f}");
            }
            out += "\n";
        }
        out
    }

    #[test]
    fn the_estimation_filters_export_reads_with_its_validity_flags() {
        let text = est_csv(500);
        assert!(looks_like(text.lines().next().unwrap()));
        assert_eq!(crate::io::detect_kind(text.as_bytes()).unwrap(), LogKind::LordCsv);
        let rec = read(text.as_bytes()).unwrap();
        // 500 rows, two samples each, less one acceleration and one angular rate flagged 0.
        assert_eq!(rec.samples.len(), 998);
        assert_eq!(rec.skipped_lines, 2);
        let accel: Vec<&AccelSample> = rec.samples.iter().filter_map(|s| if let Sample::Accel(a) = s { Some(a) } else { None }).collect();
        let gyro: Vec<&GyroSample> = rec.samples.iter().filter_map(|s| if let Sample::Gyro(g) = s { Some(g) } else { None }).collect();
        assert_eq!((accel.len(), gyro.len()), (499, 499));
        assert!(accel.iter().all(|a| (a.accel_mps2.norm() - 9.79).abs() < 1e-3), "m/s², not g");
        assert!(!accel.iter().any(|a| (a.t_s - 3.0 / 250.0).abs() < 1e-9) && !gyro.iter().any(|g| (g.t_s - 5.0 / 250.0).abs() < 1e-9));
        assert!(gyro.iter().all(|g| g.gyro_rps.z == 0.5));
        assert!((rec.samples.last().unwrap().t_s() - 499.0 / 250.0).abs() < 1e-9);
        // Through the foot tracker: the whole 2 s replayed; the two rows that lost a sample leave
        // their other one unpaired (rejected and counted by the tracker), nothing else.
        let r = crate::nav::Replay::run(&rec, &crate::nav::NavSettings::Foot(crate::nav::FootSettings::default())).unwrap();
        let s = r.summary();
        assert!((s.duration_s - 499.0 / 250.0).abs() < 1e-9 && s.rejected == 2, "{s:?}");
        // A flag that is not a number is a bad line, named.
        let broken = text.replacen(",0.01,1,", ",0.01,x,", 1);
        let e = read(broken.as_bytes()).unwrap_err();
        assert_eq!(e.line, 2, "{e}");
        // Neither channel set: the header error says what it needs.
        let e = read(b"Time,d:estCompensatedAccelX\n0,1\n").unwrap_err();
        assert!(e.message.contains("estCompensatedAccelX"), "{e}");
    }

    #[test]
    fn bad_rows_name_their_line() {
        let e = read(format!("{CSV}0.01,0,x,0,0,0,0,0,0,0,0,0,0\n").as_bytes()).unwrap_err();
        assert_eq!(e.line, 4, "{e}");
        let e = read(format!("{CSV}0.001,0,0,0,0,0,0,0,0,0,0,0,0\n").as_bytes()).unwrap_err();
        assert!(e.message.contains("does not increase"), "{e}");
        assert!(read(b"Time,d:scaledAccelX\n0,1\n").is_err());
    }
}
