//! Readers for foot-mounted ground truth given per stride: the surveyed footprints of
//! `foot-gcp` (`walkNN_gcp.csv`: `#` comments, then `stride, x_m, y_m`; stride 0 is the start)
//! and the motion-capture stride ends of `foot-vicon` (`<trial>_strides.csv`: `strideIndex,
//! timestamp, gcpX, gcpY`, where `strideIndex` is the IMU sample row at which a stride ends and
//! the position is relative to the first listed stride). Both become [`Footprint`]s numbered
//! from 0 in file order.

use super::csv_rows::{self, Row};
use super::ParseError;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Where the instrumented foot stood after a stride.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Footprint {
    /// Stride number, from 0 (the footprint before the first stride).
    pub stride: usize,
    /// Time of the stride's end on the IMU's clock, s, when the truth gives it.
    pub t_s: Option<f64>,
    /// Position in the truth's own horizontal frame (arbitrary rotation), m.
    pub x_m: f64,
    /// Position in the truth's own horizontal frame, m.
    pub y_m: f64,
}

/// Reads a footprint file of either layout (gzip or plain).
pub fn read(bytes: &[u8]) -> Result<Vec<Footprint>, ParseError> {
    let mut rdr = csv_rows::reader(bytes, true);
    let headers = rdr.headers().map_err(csv_rows::error)?.clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let (x, y, t) = match (col("x_m"), col("y_m"), col("gcpX"), col("gcpY")) {
        (Some(x), Some(y), _, _) => (x, y, None),
        (_, _, Some(x), Some(y)) => (x, y, col("timestamp")),
        _ => return Err(ParseError::new(1, "footprint CSV header must name x_m, y_m or gcpX, gcpY")),
    };
    let mut out = Vec::new();
    let mut record = csv::StringRecord::new();
    let mut last_t = f64::NEG_INFINITY;
    while rdr.read_record(&mut record).map_err(csv_rows::error)? {
        let row = Row::new(&record, 0);
        let t_s = t.map(|i| row.f64(i, "timestamp")).transpose()?;
        if let Some(t) = t_s {
            row.increasing("timestamp", t, &mut last_t)?;
        }
        out.push(Footprint { stride: out.len(), t_s, x_m: row.f64(x, "x")?, y_m: row.f64(y, "y")? });
    }
    if out.len() < 2 {
        return Err(ParseError::new(0, format!("footprint CSV has {} rows (at least 2 needed)", out.len())));
    }
    Ok(out)
}

/// The footprint file beside a foot-mounted log, by the data sets' naming (`walk31.csv.gz` →
/// `walk31_gcp.csv`, `<trial>.csv.gz` → `<trial>_strides.csv`), when one exists.
pub fn companion_path(log: &Path) -> Option<PathBuf> {
    let name = log.file_name()?.to_str()?;
    let stem = name.strip_suffix(".gz").unwrap_or(name);
    let stem = stem.strip_suffix(".csv").unwrap_or(stem);
    ["_gcp.csv", "_strides.csv"].iter().map(|s| log.with_file_name(format!("{stem}{s}"))).find(|p| p.is_file())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_both_layouts() {
        let gcp = read(b"# surveyed\nstride,x_m,y_m\n0,0,0\n1,0.652,0.018\n").unwrap();
        assert_eq!(gcp.len(), 2);
        assert_eq!((gcp[1].stride, gcp[1].t_s, gcp[1].x_m), (1, None, 0.652));
        let vicon = read(b"strideIndex,timestamp,gcpX,gcpY\n6.29e+02,3.15e+00,0,0\n8.84e+02,4.42e+00,1.22,0.03\n").unwrap();
        assert_eq!(vicon[1].t_s, Some(4.42));
        assert_eq!(vicon[1].y_m, 0.03);
    }

    #[test]
    fn rejects_bad_files() {
        assert!(read(b"stride,x_m,y_m\n0,0,0\n").is_err());
        assert!(read(b"a,b\n1,2\n3,4\n").is_err());
        let e = read(b"stride,x_m,y_m\n0,0,0\n1,x,0\n").unwrap_err();
        assert_eq!(e.line, 3, "{e}");
        assert!(read(b"strideIndex,timestamp,gcpX,gcpY\n1,2,0,0\n2,1,0,0\n").is_err());
        assert!(read(&[0x1f, 0x8b, 0, 1, 2]).is_err());
    }
}
