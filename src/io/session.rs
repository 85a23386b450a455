//! The project's own recording format: a live browser session as the page received it, written
//! in bounded chunks while it runs and read back by [`read_session`] (and so by `inav` and the
//! page's replay) into exactly the samples the live navigator was given.
//!
//! # Format (version 1)
//! UTF-8 text, one record per line, `\n`-terminated, optionally gzip-compressed as a whole:
//!
//! ```text
//! inertial-nav-session 1
//! {"accel_sign":"spec","device":{…},"options":{…}}
//! m,<t_ms>,<ax>,<ay>,<az>,<alpha>,<beta>,<gamma>,<interval_ms>
//! o,<t_ms>,<alpha>,<beta>,<gamma>,<absolute 0|1>,<webkitCompassHeading>
//! a,<t_ms>,<x>,<y>,<z>
//! g,<t_ms>,<x>,<y>,<z>
//! q,<t_ms>,<x>,<y>,<z>,<w>
//! v,<t_ms>,<hidden 0|1>
//! ```
//!
//! * Line 1 names the format and its version; line 2 is the header, one JSON object
//!   ([`SessionHeader`]): the platform's [`AccelSign`], and free objects for the device
//!   (user agent, screen, …) and the navigator's options, for the reader's information.
//! * `m`: one `devicemotion` event's fields as the page got them ([`DeviceMotion`]):
//!   `event.timeStamp` (ms), `accelerationIncludingGravity` x, y, z (m/s², the platform's sign as
//!   delivered), `rotationRate` alpha, beta, gamma (deg/s about device x, y, z), `interval` (ms).
//! * `o`: one `deviceorientation`/`deviceorientationabsolute` event ([`DeviceOrientation`]).
//! * `a`, `g`, `q`: Generic Sensor API readings ([`GenericReading`]): `Accelerometer` (m/s²),
//!   `Gyroscope` (rad/s), `AbsoluteOrientationSensor` quaternion (device → ENU).
//! * `v`: the page became hidden (1) or visible (0) (`visibilitychange`); informative.
//! * An empty field is `null` (a missing part or component). Numbers are written with the fewest
//!   digits that read back to the same `f64` (`NaN`, `inf` and `-inf` included, so that a value
//!   the navigator rejected is rejected again on replay).
//! * A record type the reader does not know is skipped and counted (later versions may add some).
//!
//! Read back, every event goes through the same conversion as in the live navigator
//! ([`SessionEvent::samples`]), in file order, so a replay reproduces the live path exactly.

use super::ParseError;
use crate::sample::{LogKind, Recording, Sample};
use crate::w3c::{Acceleration, AccelSign, DeviceMotion, DeviceOrientation, GenericReading, RotationRate};
use serde::{Deserialize, Serialize};
use std::io::Write;

/// First line of every session recording (then a space and the version).
pub const MAGIC: &str = "inertial-nav-session";
/// The format version written.
pub const VERSION: u32 = 1;
/// Largest header accepted (the JSON line), bytes.
pub const MAX_HEADER_BYTES: usize = 64 * 1024;
/// Longest record line written, bytes: nine numbers of at most 24 characters and their commas, twice over.
const MAX_LINE: usize = 512;

/// True when `line` is a session recording's first line.
pub fn looks_like(line: &str) -> bool {
    line.trim().starts_with(MAGIC)
}

/// The header (line 2).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct SessionHeader {
    /// Sign of `accelerationIncludingGravity` on the recording platform; applied on replay as
    /// it was live.
    #[serde(default)]
    pub accel_sign: AccelSign,
    /// Device information as the page gave it (user agent, platform, screen, …): informative.
    #[serde(default)]
    pub device: serde_json::Value,
    /// The live navigator's options as the page gave them: informative.
    #[serde(default)]
    pub options: serde_json::Value,
}

/// One recorded event.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum SessionEvent {
    /// A `devicemotion` event.
    Motion(DeviceMotion),
    /// A `deviceorientation` or `deviceorientationabsolute` event.
    Orientation(DeviceOrientation),
    /// A Generic Sensor API reading.
    Generic(GenericReading),
    /// `visibilitychange`: `hidden` true when the page went to the background.
    Visibility {
        /// `event.timeStamp`, ms.
        t_ms: f64,
        /// `document.hidden` after the change.
        hidden: bool,
    },
}

/// The samples one event gives: at most two (a `devicemotion` event's accelerometer, then its
/// gyroscope).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventSamples([Option<Sample>; 2]);

impl EventSamples {
    /// The samples, in the order to push them.
    pub fn iter(&self) -> impl Iterator<Item = Sample> + '_ {
        self.0.iter().flatten().copied()
    }

    /// No sample (an orientation event without angles, a visibility change, an empty motion event).
    pub fn is_empty(&self) -> bool {
        self.0.iter().all(Option::is_none)
    }
}

impl SessionEvent {
    /// The library's samples for this event (the one conversion, live and on replay).
    pub fn samples(&self, sign: AccelSign) -> EventSamples {
        match self {
            SessionEvent::Motion(m) => {
                let s = m.to_samples_with(sign);
                EventSamples([s.accel.map(Sample::Accel), s.gyro.map(Sample::Gyro)])
            }
            SessionEvent::Orientation(o) => EventSamples([o.to_sample().map(Sample::Orientation), None]),
            SessionEvent::Generic(g) => EventSamples([Some(g.to_sample()), None]),
            SessionEvent::Visibility { .. } => EventSamples::default(),
        }
    }

    /// The event's time stamp, ms.
    pub fn t_ms(&self) -> f64 {
        match self {
            SessionEvent::Motion(m) => m.t_ms,
            SessionEvent::Orientation(o) => o.t_ms,
            SessionEvent::Generic(GenericReading::Accelerometer { t_ms, .. })
            | SessionEvent::Generic(GenericReading::Gyroscope { t_ms, .. })
            | SessionEvent::Generic(GenericReading::AbsoluteOrientation { t_ms, .. })
            | SessionEvent::Visibility { t_ms, .. } => *t_ms,
        }
    }
}

/// Writes `v` with the fewest digits that read back to the same `f64`; nothing for `None`.
fn num(out: &mut impl Write, v: Option<f64>) -> std::io::Result<()> {
    match v {
        Some(v) => write!(out, ",{v:?}"),
        None => write!(out, ","),
    }
}

fn line(out: &mut impl Write, e: &SessionEvent) -> std::io::Result<()> {
    match e {
        SessionEvent::Motion(m) => {
            let a = m.accel_including_gravity_mps2.unwrap_or_default();
            let r = m.rotation_rate_dps.unwrap_or_default();
            write!(out, "m")?;
            for v in [Some(m.t_ms), a.x, a.y, a.z, r.alpha, r.beta, r.gamma, m.interval_ms] {
                num(out, v)?;
            }
        }
        SessionEvent::Orientation(o) => {
            write!(out, "o")?;
            for v in [Some(o.t_ms), o.alpha_deg, o.beta_deg, o.gamma_deg] {
                num(out, v)?;
            }
            write!(out, ",{}", u8::from(o.absolute))?;
            num(out, o.webkit_compass_heading_deg)?;
        }
        SessionEvent::Generic(g) => {
            let (tag, t, v): (&str, f64, &[f64]) = match g {
                GenericReading::Accelerometer { t_ms, xyz } => ("a", *t_ms, xyz),
                GenericReading::Gyroscope { t_ms, xyz } => ("g", *t_ms, xyz),
                GenericReading::AbsoluteOrientation { t_ms, xyzw } => ("q", *t_ms, xyzw),
            };
            write!(out, "{tag}")?;
            for &x in std::iter::once(&t).chain(v) {
                num(out, Some(x))?;
            }
        }
        SessionEvent::Visibility { t_ms, hidden } => {
            write!(out, "v")?;
            num(out, Some(*t_ms))?;
            write!(out, ",{}", u8::from(*hidden))?;
        }
    }
    writeln!(out)
}

/// Streaming writer of a session recording into a fixed buffer that the caller drains in chunks
/// ([`Self::take_chunk`], e.g. once per animation frame into a `Blob`), so memory stays bounded
/// however long the session. No allocation per event: a record that does not fit the buffer is
/// dropped and counted ([`Self::dropped`]).
#[derive(Debug, Clone)]
pub struct SessionWriter {
    buf: Vec<u8>,
    capacity: usize,
    written: u64,
    dropped: u64,
}

impl SessionWriter {
    /// A writer whose buffer holds `capacity` bytes (at least 4 KiB, and at least the header),
    /// starting with the format line and `header`; it never grows. Errors when the header does not serialise within [`MAX_HEADER_BYTES`].
    pub fn new(header: &SessionHeader, capacity: usize) -> Result<Self, String> {
        let json = serde_json::to_string(header).map_err(|e| format!("session header: {e}"))?;
        if json.len() > MAX_HEADER_BYTES {
            return Err(format!("session header: {} bytes, at most {MAX_HEADER_BYTES}", json.len()));
        }
        let capacity = capacity.max(4096).max(json.len() + MAX_LINE + 64);
        let mut buf = Vec::with_capacity(capacity);
        writeln!(buf, "{MAGIC} {VERSION}").and_then(|_| writeln!(buf, "{json}")).map_err(|e| e.to_string())?;
        Ok(Self { buf, capacity, written: 0, dropped: 0 })
    }

    /// Appends one event; false (and counted) when the buffer is full.
    pub fn write(&mut self, e: &SessionEvent) -> bool {
        let mut tmp = [0u8; MAX_LINE];
        let mut cur = std::io::Cursor::new(&mut tmp[..]);
        let fits = line(&mut cur, e).is_ok();
        let n = cur.position() as usize;
        if !fits || self.buf.len() + n > self.capacity {
            self.dropped += 1;
            return false;
        }
        self.buf.extend_from_slice(&tmp[..n]);
        self.written += 1;
        true
    }

    /// The bytes written since the last call (whole lines), leaving the buffer empty.
    pub fn take_chunk(&mut self) -> Vec<u8> {
        let out = self.buf.clone();
        self.buf.clear();
        out
    }

    /// Bytes waiting in the buffer.
    pub fn pending_bytes(&self) -> usize {
        self.buf.len()
    }

    /// Events written.
    pub fn written(&self) -> u64 {
        self.written
    }

    /// Events dropped because the buffer was full (not drained in time).
    pub fn dropped(&self) -> u64 {
        self.dropped
    }
}

/// A session recording read back.
#[derive(Debug, Clone)]
pub struct Session {
    /// Its header.
    pub header: SessionHeader,
    /// Its events, in file order.
    pub events: Vec<SessionEvent>,
    /// Lines of record types this reader does not know (skipped).
    pub skipped_lines: usize,
    /// Malformed event lines skipped on request ([`read_session_with`]), and the first one's
    /// error.
    pub bad_lines: usize,
    /// The first skipped line's error.
    pub first_bad_line: Option<String>,
}

impl Session {
    /// The samples the live navigator was given, in the same order.
    pub fn recording(&self) -> Recording {
        let sign = self.header.accel_sign;
        let samples = self.events.iter().flat_map(|e| e.samples(sign).0.into_iter().flatten()).collect();
        Recording { samples, kind: LogKind::Session, skipped_lines: self.skipped_lines, truncated: None, bad_lines: self.bad_lines, first_bad_line: self.first_bad_line.clone() }
    }
}

/// A field as a number (any `f64`, non-finite included: see the module docs); `None` when empty.
fn field(n: usize, f: Option<&str>, what: &str) -> Result<Option<f64>, ParseError> {
    match f.map(str::trim) {
        None => Err(ParseError::new(n, format!("{what}: missing field"))),
        Some("") => Ok(None),
        Some(s) => s.parse().map(Some).map_err(|_| ParseError::new(n, format!("{what}: '{s}' is not a number"))),
    }
}

fn required(n: usize, f: Option<&str>, what: &str) -> Result<f64, ParseError> {
    field(n, f, what)?.ok_or_else(|| ParseError::new(n, format!("{what}: empty")))
}

fn flag(n: usize, f: Option<&str>, what: &str) -> Result<bool, ParseError> {
    match f.map(str::trim) {
        Some("0") => Ok(false),
        Some("1") => Ok(true),
        other => Err(ParseError::new(n, format!("{what}: '{}' is not 0 or 1", other.unwrap_or("")))),
    }
}

fn parse_event(n: usize, l: &str) -> Result<Option<SessionEvent>, ParseError> {
    let mut it = l.split(',');
    let tag = it.next().unwrap_or("").trim();
    let mut f = |what: &str| field(n, it.next(), what);
    let e = match tag {
        "m" => {
            let t = f("t_ms")?.ok_or_else(|| ParseError::new(n, "t_ms: empty"))?;
            let (ax, ay, az) = (f("ax")?, f("ay")?, f("az")?);
            let (ra, rb, rg) = (f("alpha")?, f("beta")?, f("gamma")?);
            let interval_ms = f("interval_ms")?;
            SessionEvent::Motion(DeviceMotion {
                t_ms: t,
                accel_including_gravity_mps2: Acceleration::from_components(ax, ay, az),
                rotation_rate_dps: RotationRate::from_components(ra, rb, rg),
                interval_ms,
            })
        }
        "o" => {
            let t = required(n, it.next(), "t_ms")?;
            let alpha_deg = field(n, it.next(), "alpha")?;
            let beta_deg = field(n, it.next(), "beta")?;
            let gamma_deg = field(n, it.next(), "gamma")?;
            let absolute = flag(n, it.next(), "absolute")?;
            let webkit_compass_heading_deg = field(n, it.next(), "webkitCompassHeading")?;
            SessionEvent::Orientation(DeviceOrientation { t_ms: t, alpha_deg, beta_deg, gamma_deg, absolute, webkit_compass_heading_deg })
        }
        "a" | "g" | "q" => {
            let t = required(n, it.next(), "t_ms")?;
            let k = if tag == "q" { 4 } else { 3 };
            let mut v = [0.0; 4];
            for (i, x) in v.iter_mut().take(k).enumerate() {
                *x = required(n, it.next(), ["x", "y", "z", "w"][i])?;
            }
            SessionEvent::Generic(match tag {
                "a" => GenericReading::Accelerometer { t_ms: t, xyz: [v[0], v[1], v[2]] },
                "g" => GenericReading::Gyroscope { t_ms: t, xyz: [v[0], v[1], v[2]] },
                _ => GenericReading::AbsoluteOrientation { t_ms: t, xyzw: v },
            })
        }
        "v" => {
            let t = required(n, it.next(), "t_ms")?;
            SessionEvent::Visibility { t_ms: t, hidden: flag(n, it.next(), "hidden")? }
        }
        _ => return Ok(None),
    };
    if it.next().is_some() {
        return Err(ParseError::new(n, format!("'{tag}' record: too many fields")));
    }
    Ok(Some(e))
}

/// Reads a session recording (gzip or plain).
pub fn read_session(bytes: &[u8]) -> Result<Session, ParseError> {
    read_session_with(bytes, false)
}

/// [`read_session`]; with `skip_bad_lines`, a malformed event line is skipped and counted
/// instead of being an error (the first two lines, the format and the header, stay strict).
pub fn read_session_with(bytes: &[u8], skip_bad_lines: bool) -> Result<Session, ParseError> {
    let mut header = None;
    let mut events = Vec::new();
    let mut skipped_lines = 0;
    let mut bad = (0usize, None::<String>);
    // The format line and the header are never skipped: an error there ends the reading.
    let mut fatal = None;
    super::for_each_line_skipping(bytes, skip_bad_lines, &mut bad, |n, l| {
        let head = |n: usize, l: &str| -> Result<Option<SessionHeader>, ParseError> {
            if n == 1 {
                let v = l.trim().strip_prefix(MAGIC).map(str::trim);
                return match v.map(str::parse::<u32>) {
                    Some(Ok(VERSION)) => Ok(None),
                    Some(Ok(v)) => Err(ParseError::new(1, format!("session format version {v}: this reader knows version {VERSION}"))),
                    _ => Err(ParseError::new(1, format!("not a session recording (expected '{MAGIC} {VERSION}')"))),
                };
            }
            if l.len() > MAX_HEADER_BYTES {
                return Err(ParseError::new(2, format!("session header: {} bytes, at most {MAX_HEADER_BYTES}", l.len())));
            }
            serde_json::from_str::<SessionHeader>(l).map(Some).map_err(|e| ParseError::new(2, format!("session header: {e}")))
        };
        match n {
            1 | 2 => match head(n, l) {
                Ok(h) => header = h.or(header.take()),
                Err(e) => {
                    fatal = Some(e);
                    return Ok(false);
                }
            },
            _ if l.trim().is_empty() => {}
            _ => match parse_event(n, l)? {
                Some(e) => events.push(e),
                None => skipped_lines += 1,
            },
        }
        Ok(true)
    })?;
    if let Some(e) = fatal {
        return Err(e);
    }
    let header = header.ok_or_else(|| ParseError::new(2, "session recording without its header line"))?;
    Ok(Session { header, events, skipped_lines, bad_lines: bad.0, first_bad_line: bad.1 })
}

/// Reads a session recording into the samples the live navigator was given.
pub fn read(bytes: &[u8]) -> Result<Recording, ParseError> {
    read_with(bytes, false)
}

/// [`read`], skipping and counting malformed event lines when `skip_bad_lines` is set.
pub fn read_with(bytes: &[u8], skip_bad_lines: bool) -> Result<Recording, ParseError> {
    Ok(read_session_with(bytes, skip_bad_lines)?.recording())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nav::{Navigate, Navigator};

    fn motion(t_ms: f64, a: [Option<f64>; 3], r: [Option<f64>; 3]) -> SessionEvent {
        SessionEvent::Motion(DeviceMotion {
            t_ms,
            accel_including_gravity_mps2: Acceleration::from_components(a[0], a[1], a[2]),
            rotation_rate_dps: RotationRate::from_components(r[0], r[1], r[2]),
            interval_ms: Some(16.0),
        })
    }

    fn events() -> Vec<SessionEvent> {
        vec![
            motion(0.1, [Some(0.1), Some(0.2), Some(9.81)], [Some(1.5), Some(-2.25), Some(1e-7)]),
            motion(16.7, [Some(0.1), None, Some(9.81)], [None, None, None]),
            motion(33.3, [None, None, None], [Some(f64::NAN), Some(f64::INFINITY), Some(-0.0)]),
            SessionEvent::Orientation(DeviceOrientation { t_ms: 40.0, alpha_deg: Some(10.0), beta_deg: Some(20.0), gamma_deg: Some(-5.0), absolute: true, webkit_compass_heading_deg: None }),
            SessionEvent::Orientation(DeviceOrientation { t_ms: 41.0, alpha_deg: None, beta_deg: None, gamma_deg: None, absolute: false, webkit_compass_heading_deg: Some(271.5) }),
            SessionEvent::Generic(GenericReading::Accelerometer { t_ms: 42.0, xyz: [0.0, 1.0, 9.7] }),
            SessionEvent::Generic(GenericReading::Gyroscope { t_ms: 43.0, xyz: [0.01, 0.02, 0.03] }),
            SessionEvent::Generic(GenericReading::AbsoluteOrientation { t_ms: 44.0, xyzw: [0.0, 0.0, 0.6, 0.8] }),
            SessionEvent::Visibility { t_ms: 45.0, hidden: true },
        ]
    }

    fn bits(e: &[SessionEvent]) -> String {
        // Debug keeps NaN and the sign of zero visible, unlike `==`.
        format!("{e:?}")
    }

    #[test]
    fn events_read_back_bit_for_bit_with_the_header() {
        let header = SessionHeader { accel_sign: AccelSign::Inverted, device: serde_json::json!({"ua": "test"}), options: serde_json::json!({"method": "pdr"}) };
        let mut w = SessionWriter::new(&header, 1 << 16).unwrap();
        for e in events() {
            assert!(w.write(&e));
        }
        let bytes = w.take_chunk();
        let s = read_session(&bytes).unwrap();
        assert_eq!(s.header, header);
        assert_eq!(bits(&s.events), bits(&events()));
        assert_eq!(s.skipped_lines, 0);
        // The inverted sign is applied on the way in: +9.81 recorded reads as −9.81.
        let rec = s.recording();
        match rec.samples[0] {
            Sample::Accel(a) => assert_eq!(a.accel_mps2.z, -9.81),
            other => panic!("{other:?}"),
        }
        assert_eq!(rec.kind, LogKind::Session);
        assert_eq!(crate::io::detect_kind(&bytes).unwrap(), LogKind::Session);
    }

    #[test]
    fn chunks_concatenate_and_a_full_buffer_drops_and_counts() {
        let mut w = SessionWriter::new(&SessionHeader::default(), 4096).unwrap();
        let mut file = w.take_chunk();
        let e = motion(1.0, [Some(0.1), Some(0.2), Some(9.81)], [Some(1.0), Some(2.0), Some(3.0)]);
        let mut n = 0;
        while w.write(&e) {
            n += 1;
        }
        assert!(n > 10 && w.dropped() == 1, "{n} {}", w.dropped());
        assert!(w.pending_bytes() <= 4096);
        file.extend(w.take_chunk());
        assert!(w.write(&e));
        file.extend(w.take_chunk());
        assert_eq!(read_session(&file).unwrap().events.len(), n + 1);
    }

    #[test]
    fn bad_files_are_errors_with_their_line() {
        let head = "inertial-nav-session 1\n{}\n";
        for (text, line) in [
            ("inertial-nav-session 2\n{}\n", 1),
            ("something else\n", 1),
            ("inertial-nav-session 1\n{not json\n", 2),
            (&format!("{head}m,1,2\n") as &str, 3),
            (&format!("{head}m,1,x,0,0,,,,\n"), 3),
            (&format!("{head}o,1,0,0,0,2,\n"), 3),
            (&format!("{head}m,,0,0,9.8,,,,\n"), 3),
            (&format!("{head}q,1,0,0,0\n"), 3),
            (&format!("{head}v,1,0,extra\n"), 3),
        ] {
            let e = read_session(text.as_bytes()).unwrap_err();
            assert_eq!(e.line, line, "{text:?}: {e}");
            // Skipping on request: a bad event line is passed over and counted; the format
            // line and the header stay errors.
            let lenient = read_session_with(format!("{text}v,9,0\n").as_bytes(), true);
            match line {
                1 | 2 => assert_eq!(lenient.unwrap_err().line, line, "{text:?}"),
                _ => {
                    let s = lenient.unwrap();
                    assert_eq!((s.bad_lines, s.events.len()), (1, 1), "{text:?}");
                    assert!(s.first_bad_line.unwrap().starts_with("line 3:"));
                }
            }
        }
        assert!(read_session(b"inertial-nav-session 1\n").is_err());
        // An unknown record type is skipped and counted.
        let s = read_session(format!("{head}z,1,2,3\nv,2,0\n").as_bytes()).unwrap();
        assert_eq!((s.skipped_lines, s.events.len()), (1, 1));
    }

    #[test]
    fn replay_of_the_recording_equals_the_live_navigator() {
        // Live: events converted and pushed as they come; replay: written, read back, replayed.
        let walk = crate::synthetic::default_walk();
        let mut live = Navigator::default();
        let mut w = SessionWriter::new(&SessionHeader::default(), 1 << 20).unwrap();
        let mut file = w.take_chunk();
        let mut last_accel = None;
        for s in &walk.recording.samples {
            let e = match s {
                Sample::Accel(a) => {
                    last_accel = Some(*a);
                    continue;
                }
                Sample::Gyro(g) => {
                    let a = last_accel.take().map(|a| a.accel_mps2);
                    let r = g.gyro_rps.map(f64::to_degrees);
                    motion(g.t_s * 1000.0, [a.map(|v| v.x), a.map(|v| v.y), a.map(|v| v.z)], [Some(r.x), Some(r.y), Some(r.z)])
                }
                _ => continue,
            };
            w.write(&e);
            for s in e.samples(AccelSign::Spec).iter() {
                let _ = live.push(&s);
            }
            file.extend(w.take_chunk());
        }
        assert!(live.state().steps > 10);
        let replay = crate::nav::Replay::run(&read(&file).unwrap(), &crate::nav::NavSettings::default()).unwrap();
        let a: Vec<_> = live.trajectory().points().collect();
        let b: Vec<_> = replay.navigator.trajectory().points().collect();
        assert_eq!(format!("{a:?}"), format!("{b:?}"));
    }
}
