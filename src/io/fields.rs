//! A line's separated fields read in order where they lie: a number is parsed and its separator
//! found in one pass over the bytes, with no split of the line beforehand and no UTF-8 check of
//! the fields that are never read (a `WIFI` record's network name, say).
//!
//! Why: on a GetSensorData log, splitting, UTF-8 checks and trimming took a quarter of the parse
//! and float parsing another fifth (docs/PERFORMANCE.md). Plain decimals (`-0.01234`, `1234.567`)
//! are converted by Clinger's fast path, which is exact: a mantissa of at most 2⁵³ and a power of
//! ten of at most 10²² are both exact `f64`s, so their quotient is the correctly rounded value, the
//! one the standard parser returns. Anything else (an exponent, more than 19 digits, `inf`, a
//! malformed field) goes to the standard parser, so what is accepted and what it means is exactly
//! [`str::parse`]'s.

use super::{parse_f64, ParseError};

/// Exact powers of ten for the fast path.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16, 1e17,
    1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The whitespace that [`str::trim`] removes, in ASCII.
#[inline]
fn is_space(c: u8) -> bool {
    matches!(c, b' ' | b'\t' | b'\r' | b'\n' | 0x0b | 0x0c)
}

/// A plain decimal at the start of `s` (leading and trailing ASCII spaces allowed): its value and
/// the bytes it spans, when the fast path converts it exactly and it ends at `sep` or at the end
/// of `s`; `None` otherwise (the caller asks the standard parser).
#[inline]
fn plain_decimal(s: &[u8], sep: u8) -> Option<(f64, usize)> {
    let mut i = 0;
    while i < s.len() && is_space(s[i]) {
        i += 1;
    }
    let negative = match s.get(i) {
        Some(b'-') => {
            i += 1;
            true
        }
        Some(b'+') => {
            i += 1;
            false
        }
        _ => false,
    };
    // At most 19 digits fit a u64 without an overflow check (a checked multiply is a 128-bit
    // one on wasm32); a longer mantissa goes to the standard parser.
    let mut mantissa = 0u64;
    // Appends the digits at `i` to the mantissa; returns how many there were.
    let mut run = |i: &mut usize| {
        let start = *i;
        while let Some(d) = s.get(*i).map(|c| c.wrapping_sub(b'0')).filter(|d| *d < 10) {
            mantissa = mantissa.wrapping_mul(10).wrapping_add(d as u64);
            *i += 1;
        }
        *i - start
    };
    let mut digits = run(&mut i);
    let mut fraction = 0;
    if s.get(i) == Some(&b'.') {
        i += 1;
        fraction = run(&mut i);
        digits += fraction;
    }
    while i < s.len() && is_space(s[i]) {
        i += 1;
    }
    let ends = i == s.len() || s[i] == sep;
    if !ends || digits == 0 || digits > 19 || fraction >= POW10.len() || mantissa > 1 << 53 {
        return None;
    }
    let v = mantissa as f64 / POW10[fraction];
    Some((if negative { -v } else { v }, i))
}

/// The fields of one line, read front to back. Field `k` is the text between the `k`-th and
/// `k+1`-th separator, trimmed (as [`str::split`] and [`str::trim`] would give it).
pub(crate) struct Fields<'a> {
    line: &'a [u8],
    /// Where the next field starts; past the end once the last field was read.
    pos: usize,
    sep: u8,
    /// The index of the next field.
    index: usize,
}

impl<'a> Fields<'a> {
    /// The fields of `line` separated by the ASCII byte `sep`.
    pub fn new(line: &'a [u8], sep: u8) -> Self {
        debug_assert!(sep.is_ascii());
        Self { line, pos: 0, sep, index: 0 }
    }

    /// The index of the next field (the number read so far).
    pub fn index(&self) -> usize {
        self.index
    }

    /// The next field's raw bytes, untrimmed; `None` when no field is left.
    pub fn next_bytes(&mut self) -> Option<&'a [u8]> {
        let rest = self.line.get(self.pos..)?;
        let end = rest.iter().position(|&c| c == self.sep).unwrap_or(rest.len());
        self.pos += end + 1;
        self.index += 1;
        Some(&rest[..end])
    }

    /// The next field trimmed of ASCII whitespace; `None` when no field is left.
    pub fn next_trimmed(&mut self) -> Option<&'a [u8]> {
        self.next_bytes().map(<[u8]>::trim_ascii)
    }

    /// The next field as a finite number. `None` when no field is left; an error (naming `what`
    /// and line `n`) when the field is not a finite number as [`str::parse`] reads it.
    #[inline]
    pub fn next_f64(&mut self, n: usize, what: impl std::fmt::Display) -> Option<Result<f64, ParseError>> {
        let rest = self.line.get(self.pos..)?;
        if let Some((v, used)) = plain_decimal(rest, self.sep) {
            self.pos += used + 1;
            self.index += 1;
            return Some(Ok(v));
        }
        let field = self.next_bytes()?;
        Some(match std::str::from_utf8(field) {
            Ok(text) => parse_f64(n, text, what),
            Err(_) => Err(ParseError::new(n, format!("{what}: '{}' is not a number", String::from_utf8_lossy(field).trim()))),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn fast_or_std(s: &str) -> Option<f64> {
        let mut f = Fields::new(s.as_bytes(), b';');
        f.next_f64(1, "x").and_then(Result::ok)
    }

    fn std_parse(s: &str) -> Option<f64> {
        s.trim().parse::<f64>().ok().filter(|v| v.is_finite())
    }

    #[test]
    fn numbers_read_as_the_standard_parser_reads_them() {
        for s in [
            "0", "-0", "-0.0", "+1", "1.", ".5", "-.5", " 12.5 ", "1e3", "1E-3", "inf", "NaN", "", ".", "-",
            "1.2.3", "12a", "0.1", "0.30000000000000004", "9007199254740993", "9007199254740992.5",
            "1234567890123456789", "12345678901234567890", "0.0000000000000000000001", "123456.789012",
            "99999999999999999999e-5", "1_0", "٣",
        ] {
            let got = fast_or_std(s);
            let want = std_parse(s);
            assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits), "{s:?}: {got:?} vs {want:?}");
        }
    }

    #[test]
    fn fields_are_read_in_order_and_counted() {
        let mut f = Fields::new(b"ACCE ; 1.5;-2;x;;e", b';');
        assert_eq!(f.next_trimmed(), Some(&b"ACCE"[..]));
        assert_eq!(f.next_f64(3, "a").unwrap().unwrap(), 1.5);
        assert_eq!(f.next_f64(3, "b").unwrap().unwrap(), -2.0);
        let e = f.next_f64(3, "c").unwrap().unwrap_err();
        assert_eq!((e.line, e.message.as_str()), (3, "c: 'x' is not a number"));
        assert!(f.next_f64(3, "d").unwrap().is_err());
        assert_eq!(f.index(), 5);
        assert_eq!(f.next_bytes(), Some(&b"e"[..]));
        assert_eq!(f.next_bytes(), None);
        assert!(f.next_f64(3, "f").is_none());
        // A separator at the end leaves one empty field after it, as `str::split` does.
        let mut f = Fields::new(b"1;", b';');
        assert_eq!(f.next_f64(1, "a").unwrap().unwrap(), 1.0);
        assert_eq!(f.next_bytes(), Some(&b""[..]));
        assert_eq!(f.next_bytes(), None);
        // Bytes that are not UTF-8 are an error only in a field that is read.
        let mut f = Fields::new(b"\xff;2", b';');
        assert!(f.next_f64(1, "a").unwrap().is_err());
        assert_eq!(f.next_f64(1, "b").unwrap().unwrap(), 2.0);
    }

    proptest! {
        #[test]
        fn any_decimal_text_reads_as_the_standard_parser_reads_it(
            sign in "[-+]?", int in "[0-9]{0,12}", point in prop::bool::ANY, frac in "[0-9]{0,12}", pad in " {0,2}",
        ) {
            let s = format!("{pad}{sign}{int}{}{frac}{pad}", if point { "." } else { "" });
            prop_assert_eq!(fast_or_std(&s).map(f64::to_bits), std_parse(&s).map(f64::to_bits), "{:?}", s);
        }

        #[test]
        fn any_f64_printed_reads_back_exactly(v in prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO) {
            for s in [format!("{v}"), format!("{v:.6}"), format!("{v:e}")] {
                prop_assert_eq!(fast_or_std(&s).map(f64::to_bits), std_parse(&s).map(f64::to_bits), "{}", s);
            }
        }

        #[test]
        fn any_bytes_read_as_the_standard_parser_reads_them(bytes in prop::collection::vec(any::<u8>(), 0..24)) {
            let mut f = Fields::new(&bytes, b';');
            let first = bytes.split(|&c| c == b';').next().unwrap();
            let want = std::str::from_utf8(first).ok().and_then(std_parse);
            let got = f.next_f64(1, "x").and_then(Result::ok);
            prop_assert_eq!(got.map(f64::to_bits), want.map(f64::to_bits));
        }
    }
}
