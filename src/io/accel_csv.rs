//! Reader for headerless accelerometer CSV logs: one sample per line, comma-separated,
//! `timestamp, ax, ay, az` (m/s², device frame, gravity included); further columns are ignored.
//!
//! # Time unit
//! The unit of the time stamps (ns, µs, ms or s) is detected from the median interval between
//! consecutive lines: of the four units, the one that makes that interval closest (on a log scale)
//! to 10 ms is chosen. The units are a factor 1000 apart, so every median interval maps to exactly
//! one unit, and any rate between about 3 Hz and 3 kHz is read right. Integer time stamps are
//! converted without going through `f64` first, so nanosecond clocks keep their precision.
//!
//! # The Oxford step-counter layout
//! The Oxford traces (`accelerometer.csv.gz`) are `timestamp (ns), accuracy, ax, ay, az`: an Android
//! sensor-accuracy column sits between the time and the axes. A file is read in that layout when
//! its lines have at least five columns and, on each of the first [`LAYOUT_PROBE_LINES`] lines,
//! column 2 is a plain integer from −1 to 3 (Android's `SENSOR_STATUS_*` values). A real
//! acceleration written as an integer on every one of those lines is implausible, so the rule does
//! not misread ordinary `t, ax, ay, az, ...` logs; it is decided on the content alone (the reader
//! works on bytes, not paths) and [`AccelCsvLayout`] in the result says which layout was used.
//!
//! Samples are sorted by time (stable). Every error names its line; nothing panics.

use super::{for_each_line, parse_f64, sort_by_time, ParseError};
use crate::sample::{AccelSample, LogKind, Recording, Sample};
use nalgebra::Vector3;
use serde::Serialize;

/// Lines inspected to choose the layout.
pub const LAYOUT_PROBE_LINES: usize = 100;

/// Column layout of a headerless accelerometer CSV.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum AccelCsvLayout {
    /// `timestamp, ax, ay, az, ...`
    TimeXyz,
    /// `timestamp, accuracy, ax, ay, az, ...` (Oxford step-counter traces).
    TimeAccuracyXyz,
}

/// Unit of the time column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum TimeUnit {
    /// Nanoseconds.
    Ns,
    /// Microseconds.
    Us,
    /// Milliseconds.
    Ms,
    /// Seconds.
    S,
}

impl TimeUnit {
    /// Ticks per second.
    pub fn ticks_per_s(self) -> u64 {
        match self {
            TimeUnit::Ns => 1_000_000_000,
            TimeUnit::Us => 1_000_000,
            TimeUnit::Ms => 1_000,
            TimeUnit::S => 1,
        }
    }

    /// The unit that makes a median interval of `median_ticks` closest to 10 ms (log scale);
    /// `None` when the interval is not a positive finite number.
    pub fn from_median_interval(median_ticks: f64) -> Option<TimeUnit> {
        if !(median_ticks.is_finite() && median_ticks > 0.0) {
            return None;
        }
        let target_s: f64 = 0.01;
        [TimeUnit::Ns, TimeUnit::Us, TimeUnit::Ms, TimeUnit::S].into_iter().min_by(|a, b| {
            let d = |u: &TimeUnit| (median_ticks / u.ticks_per_s() as f64 / target_s).log10().abs();
            d(a).total_cmp(&d(b))
        })
    }
}

/// What the reader found out about a file.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AccelCsvInfo {
    /// Column layout used.
    pub layout: AccelCsvLayout,
    /// Time unit detected.
    pub time_unit: TimeUnit,
    /// Median sample interval, s.
    pub median_interval_s: f64,
}

/// True when `line` looks like a data line of a headerless accelerometer CSV: at least four
/// comma-separated fields, all of the first four numbers.
pub fn looks_like(line: &str) -> bool {
    let f: Vec<&str> = line.split(',').take(5).collect();
    f.len() >= 4 && f[..4].iter().all(|x| x.trim().parse::<f64>().is_ok())
}

/// A time stamp as written: integers are kept exact.
#[derive(Debug, Clone, Copy)]
enum Stamp {
    Int(i64),
    Float(f64),
}

impl Stamp {
    fn ticks(self) -> f64 {
        match self {
            Stamp::Int(i) => i as f64,
            Stamp::Float(f) => f,
        }
    }
    fn seconds(self, unit: TimeUnit) -> f64 {
        let per = unit.ticks_per_s() as i64;
        match self {
            Stamp::Int(i) => i.div_euclid(per) as f64 + i.rem_euclid(per) as f64 / per as f64,
            Stamp::Float(f) => f / per as f64,
        }
    }
}

fn is_accuracy(field: &str) -> bool {
    matches!(field.trim().parse::<i64>(), Ok(v) if (-1..=3).contains(&v))
}

/// Reads a headerless accelerometer CSV (gzip or plain).
pub fn read(bytes: &[u8]) -> Result<Recording, ParseError> {
    read_with_info(bytes).map(|(r, _)| r)
}

/// [`read`], skipping and counting malformed lines when `skip_bad_lines` is set.
pub fn read_with(bytes: &[u8], skip_bad_lines: bool) -> Result<Recording, ParseError> {
    read_with_info_skipping(bytes, skip_bad_lines).map(|(r, _)| r)
}

/// Reads a headerless accelerometer CSV and says which layout and time unit it used.
pub fn read_with_info(bytes: &[u8]) -> Result<(Recording, AccelCsvInfo), ParseError> {
    read_with_info_skipping(bytes, false)
}

fn read_with_info_skipping(bytes: &[u8], skip_bad_lines: bool) -> Result<(Recording, AccelCsvInfo), ParseError> {
    // Pass 1: layout, from the first data lines.
    let (mut probed, mut oxford) = (0usize, true);
    for_each_line(bytes, |_, line| {
        if line.trim().is_empty() {
            return Ok(true);
        }
        let f: Vec<&str> = line.split(',').take(5).collect();
        oxford &= f.len() >= 5 && is_accuracy(f[1]);
        probed += 1;
        Ok(oxford && probed < LAYOUT_PROBE_LINES)
    })?;
    if probed == 0 {
        return Err(ParseError::new(0, "empty accelerometer CSV"));
    }
    let layout = if oxford { AccelCsvLayout::TimeAccuracyXyz } else { AccelCsvLayout::TimeXyz };
    let axes = match layout {
        AccelCsvLayout::TimeXyz => [1, 2, 3],
        AccelCsvLayout::TimeAccuracyXyz => [2, 3, 4],
    };
    // Pass 2: values.
    let mut rows: Vec<(Stamp, Vector3<f64>)> = Vec::new();
    let mut bad = (0usize, None::<String>);
    super::for_each_line_skipping(bytes, skip_bad_lines, &mut bad, |n, line| {
        if line.trim().is_empty() {
            return Ok(true);
        }
        let mut f = [""; 5];
        let mut k = 0;
        for (i, field) in line.split(',').take(5).enumerate() {
            f[i] = field;
            k = i + 1;
        }
        if k <= axes[2] {
            return Err(ParseError::new(
                n,
                format!("expected at least {} comma-separated columns ({layout:?}), found {k}", axes[2] + 1),
            ));
        }
        let t = f[0].trim();
        let stamp = match t.parse::<i64>() {
            Ok(i) => Stamp::Int(i),
            Err(_) => Stamp::Float(parse_f64(n, t, "timestamp (column 1)")?),
        };
        const NAMES: [&str; 5] = ["column 1", "acceleration (column 2)", "acceleration (column 3)", "acceleration (column 4)", "acceleration (column 5)"];
        let v = |c: usize| parse_f64(n, f[c], NAMES[c]);
        rows.push((stamp, Vector3::new(v(axes[0])?, v(axes[1])?, v(axes[2])?)));
        Ok(true)
    })?;
    let mut dts: Vec<f64> = rows.windows(2).map(|w| w[1].0.ticks() - w[0].0.ticks()).collect();
    if dts.is_empty() {
        return Err(ParseError::new(0, "accelerometer CSV needs at least two samples to find its time unit"));
    }
    let mid = dts.len() / 2;
    let median = *dts.select_nth_unstable_by(mid, |a, b| a.total_cmp(b)).1;
    let time_unit = TimeUnit::from_median_interval(median).ok_or_else(|| {
        ParseError::new(0, format!("time stamps do not increase (median interval {median})"))
    })?;
    let mut samples: Vec<Sample> = rows
        .iter()
        .map(|(s, a)| Sample::Accel(AccelSample { t_s: s.seconds(time_unit), accel_mps2: *a }))
        .collect();
    sort_by_time(&mut samples);
    let info = AccelCsvInfo { layout, time_unit, median_interval_s: median / time_unit.ticks_per_s() as f64 };
    Ok((Recording { samples, kind: LogKind::AccelCsv, skipped_lines: 0, truncated: None, bad_lines: bad.0, first_bad_line: bad.1 }, info))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn times(rec: &Recording) -> Vec<f64> {
        rec.samples.iter().map(|s| s.t_s()).collect()
    }

    #[test]
    fn detects_each_time_unit() {
        for (scale, unit) in [(1e9, TimeUnit::Ns), (1e6, TimeUnit::Us), (1e3, TimeUnit::Ms), (1.0, TimeUnit::S)] {
            for rate in [20.0, 50.0, 400.0, 1000.0] {
                let text: String = (0..10)
                    .map(|k| {
                        let t = 5.0 + k as f64 / rate;
                        if scale > 1.0 { format!("{},0,0,9.8\n", (t * scale).round() as i64) } else { format!("{t},0,0,9.8\n") }
                    })
                    .collect();
                let (rec, info) = read_with_info(text.as_bytes()).unwrap();
                assert_eq!(info.time_unit, unit, "{scale} {rate}");
                assert_eq!(info.layout, AccelCsvLayout::TimeXyz);
                // Within one tick of the written (rounded) time stamps.
                assert!((times(&rec)[1] - times(&rec)[0] - 1.0 / rate).abs() <= 1.0 / scale + 1e-9);
                assert!((times(&rec)[0] - 5.0).abs() < 1e-6);
            }
        }
    }

    #[test]
    fn nanoseconds_keep_precision_and_extra_columns_are_ignored() {
        let text = "1700000000000000001,1.5,-2.0,9.75,77,xx\n1700000000010000001,1.0,2.0,3.0,0\n";
        let rec = read(text.as_bytes()).unwrap();
        assert_eq!(rec.kind, LogKind::AccelCsv);
        match rec.samples[0] {
            Sample::Accel(a) => {
                assert_eq!(a.accel_mps2, Vector3::new(1.5, -2.0, 9.75));
                assert_eq!(a.t_s, 1_700_000_000.0);
            }
            s => panic!("{s:?}"),
        }
        assert!((times(&rec)[1] - times(&rec)[0] - 0.01).abs() < 1e-6);
    }

    #[test]
    fn oxford_layout_skips_the_accuracy_column() {
        let text = "833841569044223,3,-1.3076807,6.5072684,8.389753\n833841588799616,3,0.3903882,6.5096636,7.685618\n";
        let (rec, info) = read_with_info(text.as_bytes()).unwrap();
        assert_eq!(info.layout, AccelCsvLayout::TimeAccuracyXyz);
        assert_eq!(info.time_unit, TimeUnit::Ns);
        match rec.samples[1] {
            Sample::Accel(a) => assert_eq!(a.accel_mps2, Vector3::new(0.3903882, 6.5096636, 7.685618)),
            s => panic!("{s:?}"),
        }
        // A non-integer second column means it is an axis.
        let plain = "0.00,3.5,1,9.8,4\n0.01,3,1,9.8,4\n";
        assert_eq!(read_with_info(plain.as_bytes()).unwrap().1.layout, AccelCsvLayout::TimeXyz);
    }

    #[test]
    fn sorts_and_errors_name_lines() {
        let rec = read(b"0.02,0,0,1\n0.00,0,0,2\n0.01,0,0,3\n").unwrap();
        assert_eq!(times(&rec), vec![0.0, 0.01, 0.02]);
        let e = read(b"0.00,0,0,1\n0.01,0,abc,2\n").unwrap_err();
        assert_eq!(e.line, 2, "{e}");
        let e = read(b"0.00,0,0,1\n\n0.01,0,0\n").unwrap_err();
        assert_eq!(e.line, 3, "{e}");
        let e = read(b"0.00,0,0,1\n0.01,nan,0,1\n").unwrap_err();
        assert_eq!(e.line, 2, "{e}");
        assert!(read(b"0.00,0,0,1\n").is_err());
        assert!(read(b"1,0,0,1\n1,0,0,1\n1,0,0,1\n").is_err());
        assert!(read(b"").is_err());
        assert!(read(b"\x1f\x8b\x08garbage").is_err());
    }
}
