//! Reader for x-io Technologies CSV logs (`../shared/data/xio-gait`): one header line, then
//! `Time (s), Gyroscope X/Y/Z (deg/s), Accelerometer X/Y/Z (g)` (column order taken from the header;
//! an optional `Magnetometer X/Y/Z (uT)` is read too). Units are converted to rad/s and m/s² with
//! standard gravity. Without a time column, [`ReaderSettings::rate_hz`] gives the time base.

use super::csv_rows::{self, Row};
use super::{sort_by_time, ParseError, ReaderSettings};
use crate::sample::{AccelSample, GyroSample, LogKind, MagSample, Recording, Sample};

/// Standard gravity, m/s² per g (the unit of x-io accelerometer columns).
pub const STANDARD_GRAVITY_MPS2: f64 = 9.806_65;

/// Reads an x-io CSV (gzip or plain).
pub fn read(bytes: &[u8], settings: &ReaderSettings) -> Result<Recording, ParseError> {
    let mut rdr = csv_rows::reader(bytes, false);
    let headers = rdr.headers().map_err(csv_rows::error)?.clone();
    let find = |words: &[&str]| {
        headers.iter().position(|h| {
            let h = h.to_ascii_lowercase();
            words.iter().all(|w| h.contains(w))
        })
    };
    let col = |sensor: &str, axis: &str| find(&[sensor, &format!(" {axis}")]);
    let time = find(&["time"]);
    let gyro = [col("gyroscope", "x"), col("gyroscope", "y"), col("gyroscope", "z")];
    let accel = [col("accelerometer", "x"), col("accelerometer", "y"), col("accelerometer", "z")];
    let mag = [col("magnetometer", "x"), col("magnetometer", "y"), col("magnetometer", "z")];
    let (Some(g), Some(a)) = (all(gyro), all(accel)) else {
        return Err(ParseError::new(1, "x-io CSV header must name Gyroscope X/Y/Z and Accelerometer X/Y/Z columns"));
    };
    let m = all(mag);
    let dt = match (time, settings.rate_hz) {
        (Some(_), _) => None,
        (None, Some(r)) if r.is_finite() && r > 0.0 => Some(1.0 / r),
        (None, Some(r)) => return Err(ParseError::new(0, format!("rate {r} Hz is not a positive number"))),
        (None, None) => return Err(ParseError::new(1, "no time column: give the sample rate (--rate HZ)")),
    };
    let deg = std::f64::consts::PI / 180.0;
    let mut samples = Vec::new();
    let mut record = csv::StringRecord::new();
    let mut k = 0usize;
    let mut bad: csv_rows::Skipped = (0, None);
    // Rows read, skipped ones included: without a time column a skipped row still took its
    // sample period.
    let mut rows = 0usize;
    while rdr.read_record(&mut record).map_err(csv_rows::error)? {
        let row = Row::new(&record, rows + 2);
        rows += 1;
        let parsed = (|| {
            let t_s = match (time, dt) {
                (Some(i), _) => row.f64(i, "time")?,
                (None, Some(dt)) => (rows - 1) as f64 * dt,
                _ => unreachable!("checked above"),
            };
            let gyro_rps = row.vec3(g, "gyroscope")? * deg;
            let accel_mps2 = row.vec3(a, "accelerometer")? * STANDARD_GRAVITY_MPS2;
            let mag_ut = m.map(|mc| row.vec3(mc, "magnetometer")).transpose()?;
            // Accelerometer first: the attitude filter, stepped by the gyroscope, then uses the
            // accelerometer sample of the same instant.
            samples.push(Sample::Accel(AccelSample { t_s, accel_mps2 }));
            samples.push(Sample::Gyro(GyroSample { t_s, gyro_rps }));
            if let Some(mag_ut) = mag_ut {
                samples.push(Sample::Mag(MagSample { t_s, mag_ut }));
            }
            k += 1;
            Ok(())
        })();
        csv_rows::skip_or_fail(parsed, settings.skip_bad_lines, &mut bad)?;
    }
    if k == 0 {
        return Err(ParseError::new(2, "x-io CSV has no data rows"));
    }
    sort_by_time(&mut samples);
    Ok(Recording { samples, kind: LogKind::XioCsv, skipped_lines: 0, truncated: None, bad_lines: bad.0, first_bad_line: bad.1 })
}

fn all(c: [Option<usize>; 3]) -> Option<[usize; 3]> {
    Some([c[0]?, c[1]?, c[2]?])
}

#[cfg(test)]
mod tests {
    use super::*;
    const CSV: &str = "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g)\n\
        0,0,0,180,0,0,1\n0.0025,0,0,180,0,0,1\n";

    #[test]
    fn converts_units() {
        let rec = read(CSV.as_bytes(), &ReaderSettings::default()).unwrap();
        assert_eq!(rec.samples.len(), 4);
        match rec.samples[1] {
            Sample::Gyro(g) => assert!((g.gyro_rps.z - std::f64::consts::PI).abs() < 1e-12),
            s => panic!("{s:?}"),
        }
        match rec.samples[0] {
            Sample::Accel(a) => assert!((a.accel_mps2.z - STANDARD_GRAVITY_MPS2).abs() < 1e-12),
            s => panic!("{s:?}"),
        }
    }

    #[test]
    fn bad_rows_name_their_line() {
        let bad = format!("{CSV}0.005,0,zz,0,0,0,1\n");
        let e = read(bad.as_bytes(), &ReaderSettings::default()).unwrap_err();
        assert_eq!(e.line, 4, "{e}");
        let short = format!("{CSV}0.005,0,1\n");
        let e = read(short.as_bytes(), &ReaderSettings::default()).unwrap_err();
        assert_eq!(e.line, 4, "{e}");
    }

    #[test]
    fn rate_replaces_a_missing_time_column() {
        let csv = "Gyroscope X,Gyroscope Y,Gyroscope Z,Accelerometer X,Accelerometer Y,Accelerometer Z\n0,0,0,0,0,1\n0,0,0,0,0,1\n";
        assert!(read(csv.as_bytes(), &ReaderSettings::default()).is_err());
        let rec = read(csv.as_bytes(), &ReaderSettings { rate_hz: Some(100.0), ..Default::default() }).unwrap();
        assert!((rec.samples[3].t_s() - 0.01).abs() < 1e-12);
    }
}
