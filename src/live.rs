//! A live session in a browser, without the browser: a [`Navigator`] fed W3C events
//! ([`SessionEvent`]: `devicemotion`, orientation events, Generic Sensor readings, visibility
//! changes), with what a page needs around it. The wasm `Navigator` is a thin wrapper over it, so
//! all of this is tested natively.
//!
//! * One conversion: every event becomes samples through [`SessionEvent::samples`], the function
//!   a recording is replayed with, so `inav replay` of a recording gives the live path exactly.
//! * The platform's conventions in one place: the sign of `accelerationIncludingGravity`
//!   ([`AccelSign`]; WebKit's is inverted).
//! * What the browser actually delivers ([`Capabilities`]): which sensors, each one's measured
//!   rate, absolute or relative orientation, and whether a sensor went away mid-session (a phone
//!   without a gyroscope navigates on its accelerometer alone; the step heading then stays put).
//! * Recording ([`SessionWriter`]): the events as received, in bounded chunks that the page
//!   drains into a file.
//! * [`browser_view`]: a log as a browser would have delivered it (60 Hz, rounded, no
//!   magnetometer), to replay logs as the live page runs.
//! * Gaps: a page in the background gets no events; a pause longer than [`LiveSettings::gap_s`]
//!   is marked in the trajectory ([`Navigator::gaps`]) and counted ([`Capabilities::gaps`]). The methods themselves
//!   do not integrate across it ([`crate::hygiene`]'s gyroscope gap rule; no step is detected
//!   in a stream with no samples).

use crate::io::session::{SessionEvent, SessionHeader, SessionWriter};
use crate::nav::{NavEvent, Navigate, Navigator};
use crate::sample::{Recording, Sample};
use crate::w3c::{AccelSign, GenericReading};
use serde::Serialize;

/// Settings of a live session.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LiveSettings {
    /// Sign of `accelerationIncludingGravity` on this platform. Default [`AccelSign::Spec`]; the
    /// page passes [`AccelSign::Inverted`] on WebKit.
    pub accel_sign: AccelSign,
    /// A pause between events longer than this is a gap, s. Default 1 (events come every
    /// 16-20 ms; a backgrounded tab stops them for as long as it stays hidden). Range (0, 3600].
    pub gap_s: f64,
    /// A sensor whose last reading is older than this while other events still come is reported
    /// as gone, s. Default 2. Range (0, 3600].
    pub lost_after_s: f64,
}

impl Default for LiveSettings {
    fn default() -> Self {
        Self { accel_sign: AccelSign::Spec, gap_s: 1.0, lost_after_s: 2.0 }
    }
}

/// Measured rate of one event stream: an exponentially weighted mean of its intervals.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct RateMeter {
    /// Events seen.
    pub count: u64,
    /// Time of the last one, ms (NaN before the first).
    #[serde(skip)]
    last_t_ms: Option<f64>,
    /// Mean interval, ms (`None` before the second event).
    #[serde(skip)]
    mean_interval_ms: Option<f64>,
}

impl RateMeter {
    /// Weight of a new interval (≈ the last 20 events).
    const ALPHA: f64 = 0.05;

    fn tick(&mut self, t_ms: f64, gap_ms: f64) {
        if !t_ms.is_finite() {
            return;
        }
        self.count += 1;
        if let Some(t0) = self.last_t_ms {
            let dt = t_ms - t0;
            // Pauses (a hidden page) and out-of-order stamps say nothing about the rate.
            if dt > 0.0 && dt <= gap_ms {
                self.mean_interval_ms = Some(match self.mean_interval_ms {
                    None => dt,
                    Some(m) => m + Self::ALPHA * (dt - m),
                });
            }
        }
        self.last_t_ms = Some(t_ms);
    }

    /// The measured rate, Hz (`None` before two events in a row).
    pub fn rate_hz(&self) -> Option<f64> {
        self.mean_interval_ms.map(|m| 1000.0 / m)
    }

    /// Time of the last event, ms.
    pub fn last_t_ms(&self) -> Option<f64> {
        self.last_t_ms
    }
}

/// Whether the orientation events give an absolute (north-referenced) yaw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum OrientationKind {
    /// No orientation event with angles yet.
    #[default]
    None,
    /// Angles with an arbitrary yaw reference (`deviceorientation` without `absolute`).
    Relative,
    /// North-referenced (`deviceorientationabsolute`, `webkitCompassHeading`,
    /// `AbsoluteOrientationSensor`).
    Absolute,
}

/// What the browser delivers, as measured so far.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Capabilities {
    /// An accelerometer reading arrived within [`LiveSettings::lost_after_s`] of the latest event.
    pub accelerometer: bool,
    /// The same for the gyroscope (false: accelerometer-only navigation, the heading stays put).
    pub gyroscope: bool,
    /// The orientation events' kind (the latest).
    pub orientation: OrientationKind,
    /// Measured accelerometer rate, Hz.
    pub accel_hz: Option<f64>,
    /// Measured gyroscope rate, Hz.
    pub gyro_hz: Option<f64>,
    /// Measured orientation rate, Hz.
    pub orientation_hz: Option<f64>,
    /// Events received (every kind).
    pub events: u64,
    /// Pauses longer than [`LiveSettings::gap_s`] in the samples used: the navigator's gap
    /// marks ([`Navigator::gaps`]), counted.
    pub gaps: u64,
    /// The acceleration sign in use.
    pub accel_sign: AccelSign,
    /// The sign the readings at rest suggest, when they suggest one ([`AccelSign::detect`]); a
    /// disagreement with `accel_sign` means the page guessed its platform wrong.
    pub accel_sign_suggested: Option<AccelSign>,
    /// Events written to the recording, when recording.
    pub recorded: Option<u64>,
    /// Events dropped from the recording because it was not drained in time.
    pub record_dropped: u64,
}

/// What one event did.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EventOutcome {
    /// The event gave at least one sample and the navigator accepted every one.
    pub accepted: bool,
    /// A step it completed.
    pub step: Option<crate::nav::StepEvent>,
    /// A floor change it completed (the barometer's storey, or a lift ride's end).
    pub floor_change: Option<crate::floor::FloorChange>,
}

/// A navigator fed W3C events, with its capabilities, gaps and recording.
#[derive(Debug, Clone)]
pub struct LiveNavigator {
    nav: Navigator,
    settings: LiveSettings,
    accel: RateMeter,
    gyro: RateMeter,
    orientation: RateMeter,
    orientation_kind: OrientationKind,
    last_event_ms: Option<f64>,
    events: u64,
    suggested: Option<AccelSign>,
    recorder: Option<SessionWriter>,
    record_dropped: u64,
}

impl LiveNavigator {
    /// A live session around `nav`; settings outside their ranges are refused.
    pub fn new(nav: Navigator, settings: LiveSettings) -> Result<Self, crate::settings::SettingsError> {
        crate::settings::check_open_closed("gap_s", settings.gap_s, 0.0, 3600.0, "must be in (0, 3600] s")?;
        crate::settings::check_open_closed("lost_after_s", settings.lost_after_s, 0.0, 3600.0, "must be in (0, 3600] s")?;
        let mut nav = nav;
        nav.set_gap_s(settings.gap_s)?;
        Ok(Self {
            nav,
            settings,
            accel: RateMeter::default(),
            gyro: RateMeter::default(),
            orientation: RateMeter::default(),
            orientation_kind: OrientationKind::None,
            last_event_ms: None,
            events: 0,
            suggested: None,
            recorder: None,
            record_dropped: 0,
        })
    }

    /// The navigator.
    pub fn navigator(&self) -> &Navigator {
        &self.nav
    }

    /// The navigator, for what it offers beyond samples (e.g. the fused method's reference point).
    pub fn navigator_mut(&mut self) -> &mut Navigator {
        &mut self.nav
    }

    /// Settings in use.
    pub fn settings(&self) -> &LiveSettings {
        &self.settings
    }

    /// Starts recording (a recording already running is replaced, its undrained part lost):
    /// the header takes this session's acceleration sign. `capacity` bytes are buffered between
    /// two [`Self::take_recording`] calls.
    pub fn start_recording(&mut self, mut header: SessionHeader, capacity: usize) -> Result<(), String> {
        header.accel_sign = self.settings.accel_sign;
        self.recorder = Some(SessionWriter::new(&header, capacity)?);
        self.record_dropped = 0;
        Ok(())
    }

    /// The recording's bytes since the last call (the first call starts with the header);
    /// `None` when not recording. Concatenated, the chunks are the file.
    pub fn take_recording(&mut self) -> Option<Vec<u8>> {
        self.recorder.as_mut().map(SessionWriter::take_chunk)
    }

    /// Stops recording and returns the last chunk.
    pub fn stop_recording(&mut self) -> Option<Vec<u8>> {
        let chunk = self.take_recording();
        self.recorder = None;
        chunk
    }

    /// True while recording.
    pub fn is_recording(&self) -> bool {
        self.recorder.is_some()
    }

    /// Feeds one event: recorded (when recording) as received, converted, pushed. Rejected
    /// samples are counted by the navigator ([`Navigate::diagnostics`]) and change nothing.
    pub fn event(&mut self, e: &SessionEvent) -> EventOutcome {
        if let Some(w) = &mut self.recorder {
            if !w.write(e) {
                self.record_dropped += 1;
            }
        }
        let t = e.t_ms();
        let samples = e.samples(self.settings.accel_sign);
        // Only events that carry measurements time the stream (a visibility change does not).
        if t.is_finite() && !samples.is_empty() && self.last_event_ms.is_none_or(|t0| t > t0) {
            self.last_event_ms = Some(t);
        }
        self.events += 1;
        let gap_ms = self.settings.gap_s * 1000.0;
        let mut out = EventOutcome { accepted: !samples.is_empty(), step: None, floor_change: None };
        for s in samples.iter() {
            match &s {
                Sample::Accel(a) => {
                    self.accel.tick(t, gap_ms);
                    if let Some(sign) = AccelSign::detect(&(a.accel_mps2 * self.settings.accel_sign.factor())) {
                        self.suggested = Some(sign);
                    }
                }
                Sample::Gyro(_) => self.gyro.tick(t, gap_ms),
                Sample::Orientation(_) => {
                    self.orientation.tick(t, gap_ms);
                    self.orientation_kind = match e {
                        SessionEvent::Orientation(o) if !o.is_north_referenced() => OrientationKind::Relative,
                        _ => OrientationKind::Absolute,
                    };
                }
                _ => {}
            }
            match self.nav.push(&s) {
                Ok(Some(NavEvent::Step(step))) => out.step = Some(step),
                Ok(Some(NavEvent::FloorChange(c))) => out.floor_change = Some(c),
                Ok(_) => {}
                Err(_) => out.accepted = false,
            }
        }
        out
    }

    /// Feeds one sample as it is (no W3C conversion, not recorded): for callers with their own
    /// sensor source.
    pub fn push_sample(&mut self, s: &Sample) -> EventOutcome {
        match self.nav.push(s) {
            Ok(Some(NavEvent::Step(step))) => EventOutcome { accepted: true, step: Some(step), floor_change: None },
            Ok(Some(NavEvent::FloorChange(c))) => EventOutcome { accepted: true, step: None, floor_change: Some(c) },
            Ok(_) => EventOutcome { accepted: true, step: None, floor_change: None },
            Err(_) => EventOutcome::default(),
        }
    }

    /// What the browser delivers, as measured so far.
    pub fn capabilities(&self) -> Capabilities {
        let lost_ms = self.settings.lost_after_s * 1000.0;
        let fresh = |m: &RateMeter| match (m.last_t_ms(), self.last_event_ms) {
            (Some(t), Some(now)) => now - t <= lost_ms,
            _ => false,
        };
        Capabilities {
            accelerometer: fresh(&self.accel),
            gyroscope: fresh(&self.gyro),
            orientation: if fresh(&self.orientation) { self.orientation_kind } else { OrientationKind::None },
            accel_hz: self.accel.rate_hz(),
            gyro_hz: self.gyro.rate_hz(),
            orientation_hz: self.orientation.rate_hz(),
            events: self.events,
            gaps: self.nav.gap_log().len() as u64 + self.nav.gap_log().dropped(),
            accel_sign: self.settings.accel_sign,
            accel_sign_suggested: self.suggested,
            recorded: self.recorder.as_ref().map(SessionWriter::written),
            record_dropped: self.record_dropped,
        }
    }
}

/// How a browser delivers motion, for replaying a log as a web page would have seen it.
///
/// Chromium samples its sensors' latest readings on its own clock (a `devicemotion` event every
/// 16 ms) and rounds what it hands to the page: acceleration to 0.1 m/s², rotation rate to
/// 0.1 °/s (measured through the DevTools sensor emulation; the W3C's privacy mitigation).
/// There is no raw magnetometer; the device's orientation arrives as orientation events, when
/// it changes.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BrowserView {
    /// Event rate, Hz. Default 60 (Chromium every 16 ms; iOS 60 Hz). Range (0, 1000].
    pub rate_hz: f64,
    /// Time of the first event after the log's first sample, s. Default 0. Range [0, 1/rate).
    pub phase_s: f64,
    /// Rounding of the acceleration, m/s² (0: none). Default 0.1.
    pub accel_step_mps2: f64,
    /// Rounding of the rotation rate, °/s (0: none). Default 0.1.
    pub gyro_step_dps: f64,
}

impl Default for BrowserView {
    fn default() -> Self {
        Self { rate_hz: 60.0, phase_s: 0.0, accel_step_mps2: 0.1, gyro_step_dps: 0.1 }
    }
}

fn round_to(v: f64, step: f64) -> f64 {
    if step > 0.0 {
        (v / step).round() * step
    } else {
        v
    }
}

/// The recording as a browser would deliver it ([`BrowserView`]): accelerometer and gyroscope
/// samples of the latest readings at every event time, rounded; the orientation (a log's `AHRS`
/// records) at the event times when it changed; no magnetometer; landmarks as they are.
/// Settings out of range give an empty recording of the same kind.
pub fn browser_view(rec: &Recording, view: &BrowserView) -> Recording {
    let mut out = Recording { samples: Vec::new(), kind: rec.kind, skipped_lines: rec.skipped_lines, truncated: rec.truncated.clone(), bad_lines: rec.bad_lines, first_bad_line: rec.first_bad_line.clone() };
    let ok = view.rate_hz > 0.0 && view.rate_hz <= 1000.0 && view.phase_s >= 0.0 && view.phase_s * view.rate_hz < 1.0
        && view.accel_step_mps2 >= 0.0 && view.gyro_step_dps >= 0.0;
    let Some((t0, t1)) = rec.time_span_s() else { return out };
    if !(ok && t0.is_finite() && t1.is_finite()) {
        return out;
    }
    let dt = 1.0 / view.rate_hz;
    let (mut accel, mut gyro, mut orientation) = (None, None, None);
    let mut orientation_new = false;
    let mut i = 0;
    let samples = &rec.samples;
    for k in 0.. {
        let t = t0 + view.phase_s + k as f64 * dt;
        if t > t1 {
            break;
        }
        while i < samples.len() && samples[i].t_s() <= t {
            match &samples[i] {
                Sample::Accel(a) => accel = Some(a.accel_mps2),
                Sample::Gyro(g) => gyro = Some(g.gyro_rps),
                Sample::Orientation(o) => {
                    orientation = Some(o.device_to_enu);
                    orientation_new = true;
                }
                Sample::Landmark(l) => out.samples.push(Sample::Landmark(*l)),
                // A page has neither (no browser exposes a barometer).
                Sample::Mag(_) | Sample::Pressure(_) => {}
            }
            i += 1;
        }
        if let (Some(a), Some(g)) = (accel, gyro) {
            let a = a.map(|v| round_to(v, view.accel_step_mps2));
            let g = g.map(|v| round_to(v.to_degrees(), view.gyro_step_dps).to_radians());
            out.samples.push(Sample::Accel(crate::sample::AccelSample { t_s: t, accel_mps2: a }));
            out.samples.push(Sample::Gyro(crate::sample::GyroSample { t_s: t, gyro_rps: g }));
        }
        if let (Some(q), true) = (orientation, orientation_new) {
            out.samples.push(Sample::Orientation(crate::sample::OrientationSample { t_s: t, device_to_enu: q }));
            orientation_new = false;
        }
    }
    out
}

/// A Generic Sensor API reading as an event (for callers that build them one by one).
impl From<GenericReading> for SessionEvent {
    fn from(g: GenericReading) -> Self {
        SessionEvent::Generic(g)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::session::read;
    use crate::nav::{NavSettings, Replay};
    use crate::w3c::{Acceleration, DeviceMotion, DeviceOrientation, RotationRate};

    fn motion(t_ms: f64, a: [f64; 3], r: Option<[f64; 3]>) -> SessionEvent {
        SessionEvent::Motion(DeviceMotion {
            t_ms,
            accel_including_gravity_mps2: Acceleration::from_components(Some(a[0]), Some(a[1]), Some(a[2])),
            rotation_rate_dps: r.and_then(|r| RotationRate::from_components(Some(r[0]), Some(r[1]), Some(r[2]))),
            interval_ms: Some(16.0),
        })
    }

    /// The synthetic walk as `devicemotion` events at its own rate, rates in deg/s, with the
    /// accelerometer negated when `sign` is inverted (as WebKit would deliver it).
    fn walk_events(sign: AccelSign, with_gyro: bool) -> Vec<SessionEvent> {
        let walk = crate::synthetic::default_walk();
        let mut out = Vec::new();
        let mut acc = None;
        for s in &walk.recording.samples {
            match s {
                Sample::Accel(a) => acc = Some(a.accel_mps2 * sign.factor()),
                Sample::Gyro(g) => {
                    if let Some(a) = acc.take() {
                        let r = g.gyro_rps.map(f64::to_degrees);
                        out.push(motion(g.t_s * 1000.0, [a.x, a.y, a.z], with_gyro.then_some([r.x, r.y, r.z])));
                    }
                }
                _ => {}
            }
        }
        out
    }

    fn live(sign: AccelSign) -> LiveNavigator {
        LiveNavigator::new(Navigator::default(), LiveSettings { accel_sign: sign, ..Default::default() }).unwrap()
    }

    #[test]
    fn the_inverted_sign_navigates_like_the_specification_and_is_suggested() {
        let mut spec = live(AccelSign::Spec);
        let mut webkit = live(AccelSign::Inverted);
        let mut wrong = live(AccelSign::Spec);
        for e in walk_events(AccelSign::Spec, true) {
            spec.event(&e);
        }
        for e in walk_events(AccelSign::Inverted, true) {
            webkit.event(&e);
            wrong.event(&e);
        }
        let (a, b) = (spec.navigator().state(), webkit.navigator().state());
        assert!(a.steps > 20);
        assert_eq!((a.steps, a.x_m, a.y_m), (b.steps, b.x_m, b.y_m));
        assert_eq!(spec.capabilities().accel_sign_suggested, Some(AccelSign::Spec));
        // The suggestion is about the platform's readings as delivered: it agrees with the sign
        // in use when the page guessed right, and says so when it did not.
        assert_eq!(webkit.capabilities().accel_sign_suggested, Some(AccelSign::Inverted));
        assert_eq!(wrong.capabilities().accel_sign_suggested, Some(AccelSign::Inverted));
    }

    #[test]
    fn without_rotation_rate_steps_are_still_counted_and_the_gyroscope_is_reported_missing() {
        let mut with = live(AccelSign::Spec);
        let mut without = live(AccelSign::Spec);
        for e in walk_events(AccelSign::Spec, true) {
            with.event(&e);
        }
        for e in walk_events(AccelSign::Spec, false) {
            without.event(&e);
        }
        let c = without.capabilities();
        assert!(c.accelerometer && !c.gyroscope, "{c:?}");
        assert_eq!(without.navigator().diagnostics().rejections.total(), 0);
        let (a, b) = (with.navigator().state(), without.navigator().state());
        // The steps come from the accelerometer alone: within one of the full pipeline's.
        assert!(b.steps + 1 >= a.steps && b.steps <= a.steps + 1, "{} vs {}", b.steps, a.steps);
        let rate = with.capabilities().gyro_hz.unwrap();
        let hz = crate::synthetic::SyntheticSettings::default().rate_hz;
        assert!((rate - hz).abs() < 0.01 * hz, "{rate}");
    }

    #[test]
    fn a_pause_is_a_gap_and_leaves_the_position_where_it_was() {
        let events = walk_events(AccelSign::Spec, true);
        let mut nav = live(AccelSign::Spec);
        let half = events.len() / 2;
        for e in &events[..half] {
            nav.event(e);
        }
        let before = nav.navigator().state();
        let t_hide = events[half - 1].t_ms() + 5.0;
        nav.event(&SessionEvent::Visibility { t_ms: t_hide, hidden: true });
        nav.event(&SessionEvent::Visibility { t_ms: t_hide + 30_000.0, hidden: false });
        // 30 s without events (a hidden page), then the walk goes on, shifted in time.
        for e in &events[half..] {
            let mut e = *e;
            if let SessionEvent::Motion(m) = &mut e {
                m.t_ms += 30_000.0;
            }
            nav.event(&e);
            if nav.navigator().state().t_s > before.t_s + 30.0 {
                break;
            }
        }
        let after = nav.navigator().state();
        assert_eq!(nav.capabilities().gaps, 1);
        // Across the pause at most the step in progress completes: no jump.
        let moved = (after.x_m - before.x_m).hypot(after.y_m - before.y_m);
        assert!(after.steps <= before.steps + 1 && moved <= 1.0, "{} steps, {moved} m", after.steps - before.steps);
        // The pause is marked in the trajectory: from the last sample before it to the first
        // after, at the position where the walk stopped being integrated.
        let gaps: Vec<_> = nav.navigator().gaps().collect();
        assert_eq!(gaps.len(), 1, "{gaps:?}");
        let g = gaps[0];
        assert!((g.from_t_s - before.t_s).abs() < 1e-9 && (g.to_t_s - g.from_t_s - 30.0).abs() < 0.1, "{g:?}");
        assert!((g.x_m - before.x_m).hypot(g.y_m - before.y_m) <= 1.0, "{g:?} vs {before:?}");
    }

    #[test]
    fn the_browser_view_resamples_rounds_and_drops_the_magnetometer() {
        let walk = crate::synthetic::default_walk();
        let v = browser_view(&walk.recording, &BrowserView::default());
        let (t0, t1) = walk.recording.time_span_s().unwrap();
        let accel: Vec<_> = v.samples.iter().filter_map(|s| if let Sample::Accel(a) = s { Some(*a) } else { None }).collect();
        let n = ((t1 - t0) * 60.0) as usize;
        assert!(accel.len() + 1 >= n && accel.len() <= n + 1, "{} events for {n}", accel.len());
        assert!(accel.windows(2).all(|w| (w[1].t_s - w[0].t_s - 1.0 / 60.0).abs() < 1e-9));
        assert!(accel.iter().all(|a| a.accel_mps2.iter().all(|x| ((x * 10.0).round() - x * 10.0).abs() < 1e-9)));
        assert!(!v.samples.iter().any(|s| matches!(s, Sample::Mag(_))));
        assert_eq!(v.landmarks().len(), walk.recording.landmarks().len());
        // The walk still navigates: steps within 5 % of the full-rate replay's.
        let a = Replay::run(&walk.recording, &NavSettings::default()).unwrap().summary().steps as f64;
        let b = Replay::run(&v, &NavSettings::default()).unwrap().summary().steps as f64;
        assert!((a - b).abs() <= 0.05 * a, "{a} vs {b}");
        let bad = BrowserView { rate_hz: 0.0, ..Default::default() };
        assert!(browser_view(&walk.recording, &bad).samples.is_empty());
    }

    #[test]
    fn orientation_events_set_the_kind_and_their_rate() {
        let mut nav = live(AccelSign::Spec);
        for i in 0..100 {
            let t = i as f64 * 16.0;
            nav.event(&SessionEvent::Orientation(DeviceOrientation { t_ms: t, alpha_deg: Some(30.0), beta_deg: Some(0.0), gamma_deg: Some(0.0), absolute: i >= 50, webkit_compass_heading_deg: None }));
        }
        let c = nav.capabilities();
        assert_eq!(c.orientation, OrientationKind::Absolute);
        assert!((c.orientation_hz.unwrap() - 62.5).abs() < 0.01);
        assert!(!c.accelerometer && !c.gyroscope);
    }

    #[test]
    fn the_recording_replays_to_the_live_trajectory_bit_for_bit() {
        for settings in [NavSettings::default(), NavSettings::Fused(Default::default())] {
            let mut nav = LiveNavigator::new(Navigator::new(&settings).unwrap(), LiveSettings { accel_sign: AccelSign::Inverted, ..Default::default() }).unwrap();
            nav.start_recording(SessionHeader::default(), 8192).unwrap();
            let mut file = Vec::new();
            for (i, e) in walk_events(AccelSign::Inverted, true).iter().enumerate() {
                nav.event(e);
                if i % 10 == 0 {
                    file.extend(nav.take_recording().unwrap());
                }
                if i % 7 == 0 {
                    // An absolute orientation now and then (the heading reference without a magnetometer).
                    let t = e.t_ms() + 0.5;
                    nav.event(&SessionEvent::Orientation(DeviceOrientation { t_ms: t, alpha_deg: Some(12.0), beta_deg: Some(1.0), gamma_deg: Some(-2.0), absolute: true, webkit_compass_heading_deg: None }));
                }
            }
            file.extend(nav.stop_recording().unwrap());
            assert_eq!(nav.capabilities().record_dropped, 0);
            let replay = Replay::run(&read(&file).unwrap(), &settings).unwrap();
            let a: Vec<_> = nav.navigator().trajectory().points().collect();
            let b: Vec<_> = replay.navigator.trajectory().points().collect();
            assert!(a.len() > 20);
            assert_eq!(format!("{a:?}"), format!("{b:?}"));
        }
    }
}
