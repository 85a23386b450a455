//! What the CSV readers (x-io, PyShoe, SensorConnect, footprints) share: a `csv` reader over
//! gzip or plain bytes, its errors as [`ParseError`]s with their line, and numeric fields of a
//! record read with the field and line named in the error.

use super::{is_gzip, parse_f64, ParseError};
use nalgebra::Vector3;
use std::io::Read;

/// A reader with a header row and trimmed, flexible records; `comments`: lines starting with
/// `#` are skipped (anywhere, the header's comment line included).
pub(crate) fn reader(bytes: &[u8], comments: bool) -> csv::Reader<Box<dyn Read + '_>> {
    let input: Box<dyn Read + '_> =
        if is_gzip(bytes) { Box::new(flate2::read::MultiGzDecoder::new(bytes)) } else { Box::new(bytes) };
    csv::ReaderBuilder::new()
        .has_headers(true)
        .comment(comments.then_some(b'#'))
        .flexible(true)
        .trim(csv::Trim::All)
        .from_reader(input)
}

/// A `csv` error on the line it names (0 when it names none).
pub(crate) fn error(e: csv::Error) -> ParseError {
    let line = e.position().map(|p| p.line() as usize).unwrap_or(0);
    ParseError::new(line, format!("CSV: {e}"))
}

/// Malformed rows skipped on purpose: how many, and the first one's error.
pub(crate) type Skipped = (usize, Option<String>);

/// A row's error: returned as it is, or (when `skip`) counted in `bad` and passed over. The
/// row was parsed whole before anything was kept, so a skipped row leaves nothing behind.
pub(crate) fn skip_or_fail(r: Result<(), ParseError>, skip: bool, bad: &mut Skipped) -> Result<(), ParseError> {
    match r {
        Err(e) if skip => {
            bad.0 += 1;
            bad.1.get_or_insert_with(|| e.to_string());
            Ok(())
        }
        r => r,
    }
}

/// One record and its line number.
pub(crate) struct Row<'a> {
    record: &'a csv::StringRecord,
    /// 1-based line of the record.
    pub line: usize,
}

impl<'a> Row<'a> {
    /// The record, on its own line or `fallback_line` when the reader gives none.
    pub fn new(record: &'a csv::StringRecord, fallback_line: usize) -> Self {
        Self { record, line: record.position().map_or(fallback_line, |p| p.line() as usize) }
    }

    /// Field `i` as a finite number; a missing or bad field is an error naming `what`.
    pub fn f64(&self, i: usize, what: &str) -> Result<f64, ParseError> {
        match self.record.get(i) {
            Some(s) => parse_f64(self.line, s, what),
            None => Err(ParseError::new(self.line, format!("{what}: missing (row has {} fields)", self.record.len()))),
        }
    }

    /// Fields `c` as a vector.
    pub fn vec3(&self, c: [usize; 3], what: &str) -> Result<Vector3<f64>, ParseError> {
        Ok(Vector3::new(self.f64(c[0], what)?, self.f64(c[1], what)?, self.f64(c[2], what)?))
    }

    /// Checks that time `t` (column `what`) is later than `last`, and makes it the last (only
    /// when it is: a refused row changes nothing).
    pub fn increasing(&self, what: &str, t: f64, last: &mut f64) -> Result<(), ParseError> {
        if t <= *last {
            return Err(ParseError::new(self.line, format!("{what} {t} does not increase (previous {last})")));
        }
        *last = t;
        Ok(())
    }
}
