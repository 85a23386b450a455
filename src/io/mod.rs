//! Log readers: turn a file's bytes into one time-ordered [`Recording`]: GetSensorData (IPIN),
//! ms-indoor walks, x-io CSV, headerless accelerometer CSV, and the foot-mounted PyShoe
//! motion-capture CSV and LORD SensorConnect CSV (with their per-stride truth in [`footprints`]).
//!
//! Readers work on bytes (not paths) so that the same code runs natively and in wasm, where the
//! bytes come from a dropped file. Gzip input is recognised by its magic number and decompressed
//! on the fly. Every failure is a [`ParseError`] naming the line; no reader panics.

pub mod accel_csv;
mod csv_rows;
mod fields;
pub mod footprints;
pub mod getsensordata;
pub mod lord;
pub mod msindoor;
pub mod pyshoe;
pub mod session;
pub mod xio;

use crate::sample::Recording;
use std::io::{BufRead, BufReader, Read};

/// A reader error: what was wrong, and on which line (1-based; 0 for the file as a whole).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("line {line}: {message}")]
pub struct ParseError {
    /// 1-based line number in the (decompressed) text; 0 when no line applies.
    pub line: usize,
    /// Human-readable description.
    pub message: String,
}

impl ParseError {
    /// Builds an error for `line`.
    pub fn new(line: usize, message: impl Into<String>) -> Self {
        Self { line, message: message.into() }
    }
}

/// A file that could not be read or parsed; displays as `path: reason`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct FileError {
    /// The path as given.
    pub path: String,
    /// The operating system's message, or the [`ParseError`] (`line N: ...`).
    pub message: String,
    /// The line of a parse error (0 for the file as a whole or an I/O error).
    pub line: usize,
}

/// Reads the file at `path` with [`read_log`]: the one loader of the command line, evaluation
/// and benchmarks. Errors name the path.
pub fn read_log_file(path: &std::path::Path, settings: &ReaderSettings) -> Result<Recording, FileError> {
    let name = path.display().to_string();
    let bytes = read_file(path)?;
    read_log(&bytes, settings).map_err(|e| FileError { path: name, line: e.line, message: e.to_string() })
}

/// Reads the bytes of the file at `path`; errors name the path.
pub fn read_file(path: &std::path::Path) -> Result<Vec<u8>, FileError> {
    std::fs::read(path).map_err(|e| FileError { path: path.display().to_string(), message: e.to_string(), line: 0 })
}

/// Settings shared by the readers.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ReaderSettings {
    /// Sample rate in Hz for logs without a time column (x-io CSV without `Time (s)`); `None`
    /// makes such files an error.
    pub rate_hz: Option<f64>,
    /// Skip and count malformed lines instead of stopping at the first
    /// ([`Recording::bad_lines`]), in every format (a CSV row is skipped whole; a session
    /// recording's first two lines stay strict). Default false: a corrupt line is an error
    /// with its number.
    pub skip_bad_lines: bool,
    /// ms-indoor walks: the gyroscope from `TYPE_GYROSCOPE_UNCALIBRATED` (the raw rates, Android's
    /// bias estimate not removed) instead of `TYPE_GYROSCOPE`. Default false. Other formats
    /// ignore it.
    pub raw_gyro: bool,
}

/// True when `bytes` start with the gzip magic number.
pub fn is_gzip(bytes: &[u8]) -> bool {
    bytes.len() >= 2 && bytes[0] == 0x1f && bytes[1] == 0x8b
}

/// Calls `f(line_number, line)` for every line of `bytes` (gzip or plain text) until `f`
/// returns `Ok(false)` or the input ends; returns the number of lines read.
///
/// Decompression errors (a truncated gzip, say) and invalid UTF-8 are reported on the line where
/// they occur. Lines are read in place in the decompressor's buffer; only a line split across two
/// fills of it is gathered, in one reused buffer: no allocation per line.
pub fn for_each_line(
    bytes: &[u8],
    mut f: impl FnMut(usize, &str) -> Result<bool, ParseError>,
) -> Result<usize, ParseError> {
    for_each_line_bytes(bytes, |n, raw| f(n, utf8_line(n, raw)?))
}

/// Line `n`'s bytes as text, or the error that names the line.
fn utf8_line(n: usize, raw: &[u8]) -> Result<&str, ParseError> {
    std::str::from_utf8(raw).map_err(|_| ParseError::new(n, "line is not valid UTF-8 text"))
}

/// [`for_each_line`] on the lines' bytes (their `\n` and `\r` ends removed), not checked as UTF-8:
/// for readers that check only the fields they use.
pub(crate) fn for_each_line_bytes(
    bytes: &[u8],
    mut f: impl FnMut(usize, &[u8]) -> Result<bool, ParseError>,
) -> Result<usize, ParseError> {
    let gzip = is_gzip(bytes);
    let reader: Box<dyn Read + '_> = if gzip {
        Box::new(flate2::read::MultiGzDecoder::new(bytes))
    } else {
        Box::new(bytes)
    };
    let mut reader = BufReader::with_capacity(1 << 16, reader);
    let mut carry: Vec<u8> = Vec::with_capacity(256);
    let mut line_no = 0usize;
    let mut call = |n: usize, mut raw: &[u8]| -> Result<bool, ParseError> {
        while let [rest @ .., b'\n' | b'\r'] = raw {
            raw = rest;
        }
        f(n, raw)
    };
    loop {
        let buf = match reader.fill_buf() {
            Ok(b) => b,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => {
                let what = if gzip { "truncated or corrupt gzip stream" } else { "read error" };
                return Err(ParseError::new(line_no + 1, format!("{what}: {e}")));
            }
        };
        if buf.is_empty() {
            // A last line without a newline.
            if !carry.is_empty() {
                line_no += 1;
                call(line_no, &carry)?;
            }
            return Ok(line_no);
        }
        let mut start = 0;
        for end in memchr::memchr_iter(b'\n', buf) {
            line_no += 1;
            let more = if carry.is_empty() {
                call(line_no, &buf[start..=end])?
            } else {
                carry.extend_from_slice(&buf[start..=end]);
                let more = call(line_no, &carry)?;
                carry.clear();
                more
            };
            if !more {
                return Ok(line_no);
            }
            start = end + 1;
        }
        carry.extend_from_slice(&buf[start..]);
        let len = buf.len();
        reader.consume(len);
    }
}

/// [`for_each_line`] that, with `skip`, turns an error of `f` on a line into a skipped line:
/// counted in `bad.0`, the first kept in `bad.1`. Decompression errors still stop the read.
pub(crate) fn for_each_line_skipping(
    bytes: &[u8],
    skip: bool,
    bad: &mut (usize, Option<String>),
    mut f: impl FnMut(usize, &str) -> Result<bool, ParseError>,
) -> Result<usize, ParseError> {
    for_each_line_bytes_skipping(bytes, skip, bad, |n, raw| f(n, utf8_line(n, raw)?))
}

/// [`for_each_line_skipping`] on the lines' bytes ([`for_each_line_bytes`]).
pub(crate) fn for_each_line_bytes_skipping(
    bytes: &[u8],
    skip: bool,
    bad: &mut (usize, Option<String>),
    mut f: impl FnMut(usize, &[u8]) -> Result<bool, ParseError>,
) -> Result<usize, ParseError> {
    for_each_line_bytes(bytes, |n, line| match f(n, line) {
        Err(e) if skip && e.line == n => {
            bad.0 += 1;
            bad.1.get_or_insert_with(|| e.to_string());
            Ok(true)
        }
        r => r,
    })
}

/// What kind of log a file holds, guessed from its first meaningful line.
pub fn detect_kind(bytes: &[u8]) -> Result<crate::sample::LogKind, ParseError> {
    use crate::sample::LogKind;
    let mut kind = None;
    for_each_line(bytes, |n, line| {
        let l = line.trim();
        if l.is_empty() {
            return Ok(true);
        }
        kind = Some(if session::looks_like(l) {
            LogKind::Session
        } else if msindoor::looks_like(l) {
            LogKind::MsIndoor
        } else if pyshoe::looks_like(l) {
            LogKind::PyShoeCsv
        } else if lord::looks_like(l) {
            LogKind::LordCsv
        } else if l.starts_with('%') || l.contains(';') {
            LogKind::GetSensorData
        } else if l.to_ascii_lowercase().contains("gyroscope") {
            LogKind::XioCsv
        } else if accel_csv::looks_like(l) {
            LogKind::AccelCsv
        } else {
            return Err(ParseError::new(
                n,
                "unrecognised log format (expected a GetSensorData log, an ms-indoor walk, an x-io CSV, \
                 an inertial-nav session recording, a PyShoe or SensorConnect foot CSV, or a headerless timestamp,ax,ay,az CSV)",
            ));
        });
        Ok(false)
    })?;
    kind.ok_or_else(|| ParseError::new(0, "empty log"))
}

/// Reads a log of any supported kind (auto-detected), gzip or plain.
///
/// A recording that ends badly still replays: when the error lies where the file stops (a
/// truncated gzip stream, or a last line with no newline that does not parse), the complete
/// lines before it are read and [`Recording::truncated`] says where the file stopped. An error
/// on a line in the middle stays an error with its line number.
pub fn read_log(bytes: &[u8], settings: &ReaderSettings) -> Result<Recording, ParseError> {
    match read_log_strict(bytes, settings) {
        Ok(r) => Ok(r),
        Err(e) => match complete_lines(bytes) {
            Some((text, kept, reason)) if e.line == 0 || e.line > kept => {
                if kept == 0 {
                    return Err(e);
                }
                let mut r = read_log_strict(&text, settings)?;
                r.truncated = Some(crate::sample::Truncation { line: kept + 1, reason });
                Ok(r)
            }
            _ => Err(e),
        },
    }
}

/// The complete lines of a file that stops early: its text up to the last newline (gzip
/// decompressed as far as it goes), how many lines that is, and why the rest was cut; `None`
/// when the file ends cleanly (an intact stream ending in a newline).
fn complete_lines(bytes: &[u8]) -> Option<(Vec<u8>, usize, String)> {
    let mut text = Vec::new();
    let mut reason = None;
    if is_gzip(bytes) {
        let mut dec = flate2::read::MultiGzDecoder::new(bytes);
        let mut buf = [0u8; 1 << 14];
        loop {
            match dec.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => text.extend_from_slice(&buf[..n]),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => {
                    reason = Some(format!("truncated or corrupt gzip stream: {e}"));
                    break;
                }
            }
        }
    } else {
        text.extend_from_slice(bytes);
    }
    if reason.is_none() {
        if text.last().is_none_or(|&b| b == b'\n') {
            return None;
        }
        reason = Some("incomplete last line (no newline)".to_string());
    }
    let cut = text.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    text.truncate(cut);
    let kept = text.iter().filter(|&&b| b == b'\n').count();
    Some((text, kept, reason.unwrap_or_default()))
}

fn read_log_strict(bytes: &[u8], settings: &ReaderSettings) -> Result<Recording, ParseError> {
    match detect_kind(bytes)? {
        crate::sample::LogKind::XioCsv => xio::read(bytes, settings),
        crate::sample::LogKind::AccelCsv => accel_csv::read_with(bytes, settings.skip_bad_lines),
        crate::sample::LogKind::MsIndoor => msindoor::read_gyro(bytes, settings.skip_bad_lines, settings.raw_gyro),
        crate::sample::LogKind::PyShoeCsv => pyshoe::read_with(bytes, settings.skip_bad_lines).map(|(r, _)| r),
        crate::sample::LogKind::LordCsv => lord::read_with(bytes, settings.skip_bad_lines),
        crate::sample::LogKind::Session => session::read_with(bytes, settings.skip_bad_lines),
        crate::sample::LogKind::GetSensorData | crate::sample::LogKind::Synthetic => getsensordata::read_with(bytes, settings.skip_bad_lines),
    }
}

/// The first `N` fields of a line split at `sep`, and how many fields the line has: no
/// allocation per line (fields past `N` are counted, not kept).
pub(crate) fn split_fields<const N: usize>(line: &str, sep: u8) -> ([&str; N], usize) {
    debug_assert!(sep.is_ascii(), "an ASCII separator: every split is on a character boundary");
    let mut fields = [""; N];
    let mut count = 0;
    let mut start = 0;
    // One pass over the bytes: short fields, for which a `memchr` per field costs more than it
    // saves.
    for (i, &c) in line.as_bytes().iter().enumerate() {
        if c == sep {
            if let Some(slot) = fields.get_mut(count) {
                *slot = &line[start..i];
            }
            count += 1;
            start = i + 1;
        }
    }
    if let Some(slot) = fields.get_mut(count) {
        *slot = &line[start..];
    }
    (fields, count + 1)
}

/// A field's name in an error, `"<record> <what> (field <index + 1>)"`: formatted only when an
/// error is reported, not for every field read.
pub(crate) struct FieldName<'a> {
    /// The record type (`ACCE`, `TYPE_GYROSCOPE`, ...).
    pub kind: &'a str,
    /// What the field holds.
    pub what: &'a str,
    /// Its index in the line, from 0.
    pub index: usize,
}

impl std::fmt::Display for FieldName<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} {} (field {})", self.kind, self.what, self.index + 1)
    }
}

/// Parses a finite `f64` field, naming the field in the error.
pub(crate) fn parse_f64(line: usize, field: &str, what: impl std::fmt::Display) -> Result<f64, ParseError> {
    let v: f64 = field.trim().parse().map_err(|_| {
        ParseError::new(line, format!("{what}: '{}' is not a number", field.trim()))
    })?;
    if !v.is_finite() {
        return Err(ParseError::new(line, format!("{what}: '{}' is not a finite number", field.trim())));
    }
    Ok(v)
}

/// Stable sort of samples by time; NaN-free by construction of the readers.
pub(crate) fn sort_by_time(samples: &mut [crate::sample::Sample]) {
    samples.sort_by(|a, b| a.t_s().total_cmp(&b.t_s()));
}

#[cfg(test)]
mod tests {
    use super::*;
    use flate2::{write::GzEncoder, Compression};
    use std::io::Write;

    fn log(n: usize) -> String {
        (0..n).map(|i| format!("ACCE;{i}.0;{i}.0;0.1;0.2;9.8;3\n")).collect()
    }

    fn gzip(text: &str) -> Vec<u8> {
        let mut enc = GzEncoder::new(Vec::new(), Compression::default());
        enc.write_all(text.as_bytes()).unwrap();
        enc.finish().unwrap()
    }

    #[test]
    fn fields_split_as_str_split_does() {
        for line in ["", ";", "a", "a;b", ";a;;b;", "ACCE;1.5;2;3;4;5;6", "é;ü;ß", "a;b;c;d;e;f;g;h;i;j;k;l"] {
            let all: Vec<&str> = line.split(';').collect();
            let (fields, count) = split_fields::<4>(line, b';');
            assert_eq!(count, all.len(), "{line:?}");
            for (i, f) in fields.iter().enumerate() {
                assert_eq!(*f, all.get(i).copied().unwrap_or(""), "{line:?} field {i}");
            }
        }
    }

    #[test]
    fn a_truncated_gzip_stream_replays_what_came_before() {
        let gz = gzip(&log(5000));
        let full = read_log(&gz, &ReaderSettings::default()).unwrap();
        assert_eq!((full.samples.len(), full.truncated.clone()), (5000, None));
        let rec = read_log(&gz[..gz.len() / 2], &ReaderSettings::default()).unwrap();
        let t = rec.truncated.clone().expect("a truncation is reported");
        assert!(t.reason.contains("gzip"), "{t:?}");
        // Every complete line before the cut is a sample; the partial one is not.
        assert_eq!(rec.samples.len(), t.line - 1);
        assert!(rec.samples.len() > 100 && rec.samples.len() < 5000, "{}", rec.samples.len());
        assert!(t.to_string().contains(&format!("line {}", t.line)));
    }

    #[test]
    fn a_cut_off_last_line_is_dropped_with_a_warning_and_a_whole_one_kept() {
        let mut text = log(10);
        text.push_str("ACCE;10.0;10.0;0.1;0.");
        let rec = read_log(text.as_bytes(), &ReaderSettings::default()).unwrap();
        assert_eq!(rec.samples.len(), 10);
        assert_eq!(rec.truncated.as_ref().map(|t| t.line), Some(11));
        // A last line without a newline that parses is simply the last sample.
        let whole = format!("{}ACCE;10.0;10.0;0.1;0.2;9.8;3", log(10));
        let rec = read_log(whole.as_bytes(), &ReaderSettings::default()).unwrap();
        assert_eq!((rec.samples.len(), rec.truncated), (11, None));
    }

    #[test]
    fn a_corrupt_line_in_the_middle_stays_an_error_with_its_line() {
        let mut text = log(10);
        text.push_str("ACCE;x;10.0;0.1;0.2;9.8;3\n");
        text.push_str(&log(10));
        let e = read_log(text.as_bytes(), &ReaderSettings::default()).unwrap_err();
        assert_eq!(e.line, 11, "{e}");
        // The same corrupt line before a truncated end: still the error.
        let gz = gzip(&format!("{text}{}", log(5000)));
        let e = read_log(&gz[..gz.len() / 2], &ReaderSettings::default()).unwrap_err();
        assert_eq!(e.line, 11, "{e}");
        // A file that is nothing but a partial line is an error, not an empty recording.
        assert!(read_log(b"ACCE;1.0;1", &ReaderSettings::default()).is_err());
    }

    #[test]
    fn malformed_lines_are_skipped_and_counted_only_when_asked() {
        let mut text = log(10);
        text.push_str("ACCE;x;10.0;0.1;0.2;9.8;3\nGYRO;1.0;2\n");
        text.push_str(&log(3));
        assert_eq!(read_log(text.as_bytes(), &ReaderSettings::default()).unwrap_err().line, 11);
        let rec = read_log(text.as_bytes(), &ReaderSettings { skip_bad_lines: true, ..Default::default() }).unwrap();
        assert_eq!((rec.samples.len(), rec.bad_lines), (13, 2));
        assert!(rec.first_bad_line.as_deref().unwrap().starts_with("line 11:"), "{:?}", rec.first_bad_line);
        // A clean log reports none.
        let rec = read_log(log(5).as_bytes(), &ReaderSettings { skip_bad_lines: true, ..Default::default() }).unwrap();
        assert_eq!((rec.bad_lines, rec.first_bad_line), (0, None));
    }

    /// The same rule in the CSV readers (x-io, PyShoe, SensorConnect, headerless accelerometer):
    /// strict by default (the bad row's line), and with the option the bad row is skipped whole
    /// (none of its samples kept, the time order checked against the rows kept) and counted.
    #[test]
    fn csv_readers_skip_and_count_malformed_rows_only_when_asked() {
        let xio = "Time (s),Gyroscope X (deg/s),Gyroscope Y (deg/s),Gyroscope Z (deg/s),Accelerometer X (g),Accelerometer Y (g),Accelerometer Z (g),Magnetometer X (uT),Magnetometer Y (uT),Magnetometer Z (uT)\n\
            0.00,0,0,0,0,0,1,20,0,40\n0.01,0,0,0,0,0,1,20,0,oops\n0.02,0,0,0,0,0,1,20,0,40\n0.03,0,0,0,0,0,1\n0.04,0,0,0,0,0,1,20,0,40\n";
        let pyshoe = "# PyShoe trial\nt_s,ax_mps2,ay_mps2,az_mps2,gx_rps,gy_rps,gz_rps,vicon_x_m,vicon_y_m,vicon_z_m,zv_shoe\n\
            0.0,0,0,9.8,0,0,0,0,0,0,1\n0.1,0,0,9.8,0,0,0,0,0,x,1\n0.2,0,0,9.8,0,0,0,0,0,0,1\n0.1,0,0,9.8,0,0,0,0,0,0,1\n0.3,0,0,9.8,0,0,0,0,0,0,1\n";
        let lord = "Time,X:scaledAccelX,X:scaledAccelY,X:scaledAccelZ,X:scaledGyroX,X:scaledGyroY,X:scaledGyroZ\n\
            0.0,0,0,1,0,0,0\n0.01,0,0,1,0,0\n0.02,0,0,1,0,0,0\nnan,0,0,1,0,0,0\n0.04,0,0,1,0,0,0\n";
        let accel = "0,0.1,0.2,9.8\n10,0.1,0.2,9.8\n20,0.1,zz,9.8\n30,0.1,0.2,9.8\n40,0.1\n50,0.1,0.2,9.8\n";
        // (text, first bad line, samples kept when skipping, rows skipped)
        let cases = [(xio, 3, 3 * 3, 2), (pyshoe, 4, 2 * 3, 2), (lord, 3, 2 * 3, 2), (accel, 3, 4, 2)];
        for (text, line, kept, skipped) in cases {
            let strict = read_log(text.as_bytes(), &ReaderSettings::default()).unwrap_err();
            assert_eq!(strict.line, line, "{strict}");
            let rec = read_log(text.as_bytes(), &ReaderSettings { skip_bad_lines: true, ..Default::default() }).unwrap();
            assert_eq!((rec.samples.len(), rec.bad_lines), (kept, skipped), "{text}");
            assert!(rec.first_bad_line.as_deref().unwrap().starts_with(&format!("line {line}:")), "{:?}", rec.first_bad_line);
            assert!(rec.samples.windows(2).all(|w| w[1].t_s() >= w[0].t_s()));
        }
    }
}
