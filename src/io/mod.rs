//! Log readers: turn a file's bytes into one time-ordered [`Recording`]: GetSensorData (IPIN),
//! ms-indoor walks, x-io CSV, headerless accelerometer CSV, and the foot-mounted PyShoe
//! motion-capture CSV and LORD SensorConnect CSV (with their per-stride truth in [`footprints`]).
//!
//! Readers work on bytes (not paths) so that the same code runs natively and in wasm, where the
//! bytes come from a dropped file. Gzip input is recognised by its magic number and decompressed
//! on the fly. Every failure is a [`ParseError`] naming the line; no reader panics.

pub mod accel_csv;
pub mod footprints;
pub mod getsensordata;
pub mod lord;
pub mod msindoor;
pub mod pyshoe;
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
}

/// True when `bytes` start with the gzip magic number.
pub fn is_gzip(bytes: &[u8]) -> bool {
    bytes.len() >= 2 && bytes[0] == 0x1f && bytes[1] == 0x8b
}

/// Calls `f(line_number, line)` for every line of `bytes` (gzip or plain text) until `f`
/// returns `Ok(false)` or the input ends; returns the number of lines read.
///
/// Decompression errors (a truncated gzip, say) and invalid UTF-8 are reported on the line where
/// they occur. Lines are borrowed from one reused buffer: no allocation per line.
pub fn for_each_line(
    bytes: &[u8],
    mut f: impl FnMut(usize, &str) -> Result<bool, ParseError>,
) -> Result<usize, ParseError> {
    let reader: Box<dyn Read + '_> = if is_gzip(bytes) {
        Box::new(flate2::read::MultiGzDecoder::new(bytes))
    } else {
        Box::new(bytes)
    };
    let mut reader = BufReader::with_capacity(1 << 16, reader);
    let mut buf = Vec::with_capacity(256);
    let mut line_no = 0usize;
    loop {
        buf.clear();
        let n = reader.read_until(b'\n', &mut buf).map_err(|e| {
            let what = if is_gzip(bytes) { "truncated or corrupt gzip stream" } else { "read error" };
            ParseError::new(line_no + 1, format!("{what}: {e}"))
        })?;
        if n == 0 {
            return Ok(line_no);
        }
        line_no += 1;
        let text = std::str::from_utf8(&buf)
            .map_err(|_| ParseError::new(line_no, "line is not valid UTF-8 text"))?;
        if !f(line_no, text.trim_end_matches(['\n', '\r']))? {
            return Ok(line_no);
        }
    }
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
        kind = Some(if msindoor::looks_like(l) {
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
                 a PyShoe or SensorConnect foot CSV, or a headerless timestamp,ax,ay,az CSV)",
            ));
        });
        Ok(false)
    })?;
    kind.ok_or_else(|| ParseError::new(0, "empty log"))
}

/// Reads a log of any supported kind (auto-detected), gzip or plain.
pub fn read_log(bytes: &[u8], settings: &ReaderSettings) -> Result<Recording, ParseError> {
    match detect_kind(bytes)? {
        crate::sample::LogKind::XioCsv => xio::read(bytes, settings),
        crate::sample::LogKind::AccelCsv => accel_csv::read(bytes),
        crate::sample::LogKind::MsIndoor => msindoor::read(bytes),
        crate::sample::LogKind::PyShoeCsv => pyshoe::read(bytes),
        crate::sample::LogKind::LordCsv => lord::read(bytes),
        crate::sample::LogKind::GetSensorData | crate::sample::LogKind::Synthetic => getsensordata::read(bytes),
    }
}

/// Parses a finite `f64` field, naming the field in the error.
pub(crate) fn parse_f64(line: usize, field: &str, what: &str) -> Result<f64, ParseError> {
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
