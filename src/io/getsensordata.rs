//! Reader for GetSensorData logs (the IPIN competition format, `../shared/data/ipin2023`).
//!
//! Lines are `;`-separated, start with a record type, and `%` lines are comments. Used records:
//! `ACCE`, `GYRO`, `MAGN` (device frame, m/s², rad/s, µT), `AHRS` (Android rotation vector,
//! device → ENU), `POSI` (ground-truth landmarks). Every other record type is skipped and counted.
//!
//! # Time
//! Each sensor line carries `AppTimestamp` (the app's common clock, jittered by buffering) and
//! `SensorTimestamp` (the sensor's own clock, exact intervals). A sample's time is its sensor time
//! mapped onto the app clock with one offset per stream: the smallest `App − Sensor` seen on that
//! stream, i.e. the least-delayed delivery. This keeps true sampling intervals and the common clock
//! that `POSI` landmarks use.

use super::fields::Fields;
use super::{for_each_line_bytes_skipping, sort_by_time, FieldName, ParseError};
use crate::sample::{
    AccelSample, GyroSample, Landmark, LogKind, MagSample, OrientationSample, PressureSample, Recording, Sample,
};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};

/// Index of each stream that needs a clock offset.
#[derive(Clone, Copy)]
enum Stream {
    Accel = 0,
    Gyro = 1,
    Mag = 2,
    Ahrs = 3,
    Pres = 4,
}

/// The record types that are read.
#[derive(Clone, Copy)]
enum Kind {
    Accel,
    Gyro,
    Mag,
    Ahrs,
    Posi,
    Pres,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Accel => "ACCE",
            Kind::Gyro => "GYRO",
            Kind::Mag => "MAGN",
            Kind::Ahrs => "AHRS",
            Kind::Posi => "POSI",
            Kind::Pres => "PRES",
        }
    }

    /// The fields a record needs (its type included).
    fn fields(self) -> usize {
        match self {
            Kind::Ahrs => 9,
            Kind::Pres => 4,
            _ => 6,
        }
    }
}

/// A record's fields being read, for errors that name the line, the record and the field.
struct Record<'a> {
    fields: Fields<'a>,
    n: usize,
    kind: Kind,
}

impl Record<'_> {
    /// An error for a line that ends at field `index`.
    fn missing(&self, index: usize) -> ParseError {
        ParseError::new(self.n, format!("{} record has {index} fields, expected at least {}", self.kind.name(), self.kind.fields()))
    }

    /// The next field as a finite number.
    fn f64(&mut self, what: &str) -> Result<f64, ParseError> {
        let index = self.fields.index();
        let name = FieldName { kind: self.kind.name(), what, index };
        self.fields.next_f64(self.n, name).unwrap_or_else(|| Err(self.missing(index)))
    }

    /// Passes over the next field, unread.
    fn skip(&mut self) -> Result<(), ParseError> {
        let index = self.fields.index();
        self.fields.next_bytes().map(|_| ()).ok_or_else(|| self.missing(index))
    }
}

/// Reads a GetSensorData log (gzip or plain text).
pub fn read(bytes: &[u8]) -> Result<Recording, ParseError> {
    read_with(bytes, false)
}

/// [`read`], skipping and counting malformed lines when `skip_bad_lines` is set
/// ([`Recording::bad_lines`]).
pub fn read_with(bytes: &[u8], skip_bad_lines: bool) -> Result<Recording, ParseError> {
    let mut bad = (0usize, None);
    let mut samples: Vec<Sample> = Vec::new();
    // Sensor time stamps are kept in `t_s` until the offsets are known.
    let mut stream_of: Vec<Option<Stream>> = Vec::new();
    let mut offset = [f64::INFINITY; 5];
    let mut skipped = 0usize;
    let mut data_lines = 0usize;

    for_each_line_bytes_skipping(bytes, skip_bad_lines, &mut bad, |n, raw| {
        let line = raw.trim_ascii();
        if line.is_empty() || line[0] == b'%' {
            return Ok(true);
        }
        let mut fields = Fields::new(line, b';');
        let kind_bytes = fields.next_trimmed().unwrap_or_default();
        let kind = match kind_bytes {
            b"ACCE" => Kind::Accel,
            b"GYRO" => Kind::Gyro,
            b"MAGN" => Kind::Mag,
            b"AHRS" => Kind::Ahrs,
            b"POSI" => Kind::Posi,
            b"PRES" => Kind::Pres,
            _ => {
                skipped += 1;
                return Ok(true);
            }
        };
        let mut r = Record { fields, n, kind };
        data_lines += 1;
        match kind {
            Kind::Accel | Kind::Gyro | Kind::Mag => {
                let app = r.f64("AppTimestamp")?;
                let sensor = r.f64("SensorTimestamp")?;
                let v = Vector3::new(r.f64("x")?, r.f64("y")?, r.f64("z")?);
                let (stream, sample) = match kind {
                    Kind::Accel => (Stream::Accel, Sample::Accel(AccelSample { t_s: sensor, accel_mps2: v })),
                    Kind::Gyro => (Stream::Gyro, Sample::Gyro(GyroSample { t_s: sensor, gyro_rps: v })),
                    _ => (Stream::Mag, Sample::Mag(MagSample { t_s: sensor, mag_ut: v })),
                };
                offset[stream as usize] = offset[stream as usize].min(app - sensor);
                samples.push(sample);
                stream_of.push(Some(stream));
            }
            Kind::Ahrs => {
                let app = r.f64("AppTimestamp")?;
                let sensor = r.f64("SensorTimestamp")?;
                // The Euler angles (fields 4-6) are not used, nor read; the quaternion is.
                for _ in 0..3 {
                    r.skip()?;
                }
                let (qx, qy, qz) = (r.f64("qx")?, r.f64("qy")?, r.f64("qz")?);
                let s2 = qx * qx + qy * qy + qz * qz;
                if s2 > 1.0 + 1e-3 {
                    return Err(ParseError::new(n, format!("AHRS quaternion vector part has norm² {s2:.4} > 1")));
                }
                let qw = (1.0 - s2).max(0.0).sqrt();
                let q = UnitQuaternion::from_quaternion(Quaternion::new(qw, qx, qy, qz));
                offset[Stream::Ahrs as usize] = offset[Stream::Ahrs as usize].min(app - sensor);
                samples.push(Sample::Orientation(OrientationSample { t_s: sensor, device_to_enu: q }));
                stream_of.push(Some(Stream::Ahrs));
            }
            Kind::Pres => {
                // PRES;AppTimestamp;SensorTimestamp;pressure (mbar);accuracy
                let app = r.f64("AppTimestamp")?;
                let sensor = r.f64("SensorTimestamp")?;
                let pressure_hpa = r.f64("pressure")?;
                offset[Stream::Pres as usize] = offset[Stream::Pres as usize].min(app - sensor);
                samples.push(Sample::Pressure(PressureSample { t_s: sensor, pressure_hpa }));
                stream_of.push(Some(Stream::Pres));
            }
            Kind::Posi => {
                let t_s = r.f64("Timestamp")?;
                let index = r.f64("Counter")?;
                let lat_deg = r.f64("Latitude")?;
                let lon_deg = r.f64("Longitude")?;
                let floor = r.f64("floor")?;
                if !(-90.0..=90.0).contains(&lat_deg) || !(-180.0..=180.0).contains(&lon_deg) {
                    return Err(ParseError::new(n, format!("POSI position ({lat_deg}, {lon_deg}) is not a valid latitude/longitude")));
                }
                samples.push(Sample::Landmark(Landmark::wgs84(t_s, index.max(0.0) as u32, lat_deg, lon_deg, floor as i32)));
                stream_of.push(None);
            }
        }
        Ok(true)
    })?;

    if data_lines == 0 {
        return Err(ParseError::new(0, "no ACCE/GYRO/MAGN/AHRS/POSI records found: not a GetSensorData log"));
    }
    for (s, stream) in samples.iter_mut().zip(&stream_of) {
        if let Some(st) = stream {
            let off = offset[*st as usize];
            match s {
                Sample::Accel(a) => a.t_s += off,
                Sample::Gyro(g) => g.t_s += off,
                Sample::Mag(m) => m.t_s += off,
                Sample::Orientation(o) => o.t_s += off,
                Sample::Pressure(p) => p.t_s += off,
                Sample::Landmark(_) => {}
            }
        }
    }
    sort_by_time(&mut samples);
    Ok(Recording { samples, kind: LogKind::GetSensorData, skipped_lines: skipped, truncated: None, bad_lines: bad.0, first_bad_line: bad.1 })
}

#[cfg(test)]
mod tests {
    use super::*;

    const LOG: &str = "% comment\n\
        ACCE;0.10;100.00;0.1;0.2;9.8;3\n\
        GYRO;0.12;100.01;0.01;0.02;0.03;3\n\
        WIFI;0.13;1;a;b;2412;-60\n\
        MAGN;0.14;100.02;10;20;-40;0\n\
        AHRS;0.15;100.03;1;2;3;0.0;0.0;0.7071068;3\n\
        POSI;0.50;1;49.46;11.11;0;100\n\
        ACCE;0.11;100.02;0.1;0.2;9.8;3\n";

    #[test]
    fn reads_all_streams_in_time_order_and_skips_unknown() {
        let rec = read(LOG.as_bytes()).unwrap();
        assert_eq!(rec.samples.len(), 6);
        assert_eq!(rec.skipped_lines, 1);
        let ts: Vec<f64> = rec.samples.iter().map(|s| s.t_s()).collect();
        assert!(ts.windows(2).all(|w| w[0] <= w[1]), "{ts:?}");
        // ACCE offset = min(0.10-100.00, 0.11-100.02) = -99.91: first sample at 0.09.
        let Sample::Accel(a) = rec.samples[0] else { panic!("{:?}", rec.samples[0]) };
        assert!((a.t_s - 0.09).abs() < 1e-9);
        assert_eq!(rec.landmarks().len(), 1);
    }

    #[test]
    fn ahrs_quaternion_is_completed_to_unit() {
        let rec = read(LOG.as_bytes()).unwrap();
        let q = rec.samples.iter().find_map(|s| match s {
            Sample::Orientation(o) => Some(o.device_to_enu),
            _ => None,
        });
        let q = q.unwrap();
        assert!((q.angle().to_degrees() - 90.0).abs() < 1e-3);
    }

    #[test]
    fn errors_name_the_line() {
        let e = read(b"ACCE;0.1;1.0;abc;0;9.8;3\n").unwrap_err();
        assert_eq!(e.line, 1);
        assert!(e.to_string().contains("'abc' is not a number"), "{e}");
        let e = read(b"% x\nGYRO;0.1;1.0;0.2\n").unwrap_err();
        assert_eq!(e.line, 2);
        assert!(e.message.contains("expected at least 6"), "{e}");
        let e = read(b"ACCE;0.1;1.0;NaN;0;9.8;3\n").unwrap_err();
        assert!(e.message.contains("finite"), "{e}");
    }

    #[test]
    fn truncated_gzip_is_an_error_with_a_line() {
        use flate2::{write::GzEncoder, Compression};
        use std::io::Write;
        let mut text = String::new();
        for i in 0..5000 {
            text.push_str(&format!("ACCE;{i}.0;{i}.0;0.1;0.2;9.8;3\n"));
        }
        let mut enc = GzEncoder::new(Vec::new(), Compression::default());
        enc.write_all(text.as_bytes()).unwrap();
        let gz = enc.finish().unwrap();
        assert_eq!(read(&gz).unwrap().samples.len(), 5000);
        let e = read(&gz[..gz.len() / 2]).unwrap_err();
        assert!(e.line > 0 && e.message.contains("gzip"), "{e}");
    }

    #[test]
    fn not_a_log() {
        assert!(read(b"").is_err());
        assert!(read(b"hello world\n").is_err());
    }
}
