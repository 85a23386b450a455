//! Reading inputs: every log the CLI opens goes through here, so that "read the file, parse it,
//! name the path in the error" is written once, and the library's readers are called from one place.
use inertial_nav::io::{detect_kind, read_file, read_log_file, FileError, ReaderSettings};
use inertial_nav::sample::{LogKind, Recording};
use std::path::Path;

/// Reads and parses the log at `path` (any supported kind, gzip or plain); `rate` is the sample
/// rate for logs with no time column. Errors start with the path.
/// A log that ends badly (truncated gzip, cut-off last line) is read up to where it stops, with
/// a warning on stderr that says where.
pub fn load(path: &Path, rate: Option<f64>) -> Result<Recording, FileError> {
    load_with(path, &ReaderSettings { rate_hz: rate, ..Default::default() })
}

/// [`load`] with every reader setting (`--skip-bad-lines`): skipped lines are counted in a
/// warning that names the first.
pub fn load_with(path: &Path, settings: &ReaderSettings) -> Result<Recording, FileError> {
    let rec = read_log_file(path, settings)?;
    if let Some(t) = &rec.truncated {
        eprintln!("inav: warning: {}: {t}", path.display());
    }
    if rec.bad_lines > 0 {
        let first = rec.first_bad_line.as_deref().unwrap_or("");
        eprintln!("inav: warning: {}: {} malformed lines skipped (the first: {first})", path.display(), rec.bad_lines);
    }
    Ok(rec)
}

/// [`load`] without the path in the error, for reports that give the file beside the error
/// (`inav calibrate`).
pub fn load_unprefixed(path: &Path, rate: Option<f64>) -> Result<Recording, String> {
    load(path, rate).map_err(|e| e.message)
}

/// Reads an Oxford step-counter trace folder (its accelerometer file; the traces have a time
/// column, so no rate).
pub fn load_oxford_trace(dir: &Path) -> Result<Recording, FileError> {
    inertial_nav::eval::step_count::read_trace(dir)
}

/// The kind of log at `path`, or `None` when it is not recognised; only a read error is an error.
pub fn log_kind(path: &Path) -> Result<Option<LogKind>, FileError> {
    Ok(detect_kind(&read_file(path)?).ok())
}

/// Reads and checks the split file (training/split.json); errors start with the path.
pub fn load_split(path: &Path) -> Result<inertial_nav::model::split::SplitFile, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    inertial_nav::model::split::SplitFile::parse(&text).map_err(|e| format!("{}: {e}", path.display()))
}
