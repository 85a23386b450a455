//! Reader for LORD MicroStrain SensorConnect CSV exports (`../shared/data/foot-gcp`, a
//! 3DM-GX5 on the foot): a header `Time, <device>:scaledAccelX, ..Y, ..Z, <device>:scaledGyroX..Z,
//! <device>:scaledMagX..Z, roll, pitch, yaw` (columns found by the part after the colon), then
//! one row per sample. Units: time s, acceleration g (converted with standard gravity), angular
//! rate rad/s, magnetic field gauss (converted to µT, 1 G = 100 µT). The IMU axes are kept as
//! recorded (z reads about −1 g at rest: specific force in a z-down frame). The IMU's own
//! roll/pitch/yaw columns are not read.

use super::xio::STANDARD_GRAVITY_MPS2;
use super::csv_rows::{self, Row};
use super::ParseError;
use crate::sample::{AccelSample, GyroSample, LogKind, MagSample, Recording, Sample};

/// Microtesla per gauss.
pub const UT_PER_GAUSS: f64 = 100.0;

/// True when `line` is this format's header.
pub fn looks_like(line: &str) -> bool {
    line.contains(":scaledAccelX") && line.contains(":scaledGyroX")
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
    let (Some(t), Some(a), Some(g)) = (col("Time"), cols("scaledAccel"), cols("scaledGyro")) else {
        return Err(ParseError::new(1, "SensorConnect CSV header must name Time, scaledAccelX..Z and scaledGyroX..Z"));
    };
    let m = cols("scaledMag");
    let mut samples = Vec::new();
    let mut record = csv::StringRecord::new();
    let mut last_t = f64::NEG_INFINITY;
    let mut rows = 0usize;
    let mut bad: csv_rows::Skipped = (0, None);
    while rdr.read_record(&mut record).map_err(csv_rows::error)? {
        let row = Row::new(&record, 0);
        let parsed = (|| {
            let t_s = row.f64(t, "Time")?;
            let accel_mps2 = row.vec3(a, "acceleration")? * STANDARD_GRAVITY_MPS2;
            let gyro_rps = row.vec3(g, "angular rate")?;
            let mag = m.map(|c| row.vec3(c, "magnetic field")).transpose()?;
            row.increasing("Time", t_s, &mut last_t)?;
            samples.push(Sample::Accel(AccelSample { t_s, accel_mps2 }));
            samples.push(Sample::Gyro(GyroSample { t_s, gyro_rps }));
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
    Ok(Recording { samples, kind: LogKind::LordCsv, skipped_lines: 0, truncated: None, bad_lines: bad.0, first_bad_line: bad.1 })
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
    fn bad_rows_name_their_line() {
        let e = read(format!("{CSV}0.01,0,x,0,0,0,0,0,0,0,0,0,0\n").as_bytes()).unwrap_err();
        assert_eq!(e.line, 4, "{e}");
        let e = read(format!("{CSV}0.001,0,0,0,0,0,0,0,0,0,0,0,0\n").as_bytes()).unwrap_err();
        assert!(e.message.contains("does not increase"), "{e}");
        assert!(read(b"Time,d:scaledAccelX\n0,1\n").is_err());
    }
}
