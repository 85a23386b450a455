//! A lift ride from the accelerometer alone (no barometer: what a web page has).
//!
//! A lift speeds up for a second or two, rides at a constant speed and slows down again; the
//! walker stands still throughout. The accelerometer's magnitude (orientation-free) shows the
//! start and the stop as two pulses of opposite sign, a few tenths of a m/s² for 1-3 s, about
//! its standing level. Each pulse's area is the ride's speed (m/s); the time between the
//! pulses' centroids times that speed is the height ridden (exact for a trapezoidal speed
//! profile). Integrating the whole ride instead lets the accelerometer's bias, which moves by
//! 0.1-0.3 m/s² as the phone turns in the hand, grow into metres (`docs/floors.md`).
//!
//! Per sample: sums into a 0.25 s bin; per bin: a median over a fixed ring. Nothing allocated.
//! Stairs are not seen: their steady climb leaves no acceleration to integrate (what was
//! measured of the steps' pattern on stairs: `docs/floors.md`).
use crate::settings::{check_range, SettingsError};
use serde::Serialize;

/// Length of an averaging bin, s.
pub const BIN_S: f64 = 0.25;
/// Bins in the ring: the last 12 s.
const RING: usize = 48;
/// Newest bins left out of the standing level (3 s), so that a pulse does not move it.
const RECENT: usize = 12;
/// Bins of the standing level's median.
const LEVEL_BINS: usize = RING - RECENT;
/// Bins over which stillness is judged (1 s).
const QUIET_BINS: usize = 4;
/// A pulse of the ride's own sign within this time of the last merges with it (a lift's
/// jerk-limited start can have two humps), s.
const MERGE_S: f64 = 3.0;
/// The stop's speed against the start's: at least this share of it (a smaller pulse of the
/// other sign is noise), at most its inverse (a larger one is not this ride's stop).
const STOP_SHARE: f64 = 0.4;

/// Settings of [`LiftDetector`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LiftSettings {
    /// Whether rides are looked for. Default true.
    pub enabled: bool,
    /// Largest spread of the accelerometer's magnitude (within 0.25 s bins and between them,
    /// over 1 s) for the walker to count as standing, m/s², (0, 5]. Default 0.35: standing
    /// with a phone in the hand 0.05-0.25, walking 0.8 and more.
    pub still_sd_mps2: f64,
    /// Deviation from the standing level that begins a pulse, m/s², (0, 2]. Default 0.06 (a
    /// pulse lasts while above half of it).
    pub pulse_mps2: f64,
    /// Slowest ride looked for: the start pulse's least area, m/s, (0, 5]. Default 0.2 (lifts
    /// ride at 0.4-2.5 m/s; the IPIN museum's at 0.4).
    pub min_speed_mps: f64,
    /// Longest pulse, s, [0.5, 10]. Default 4 (a lift's start or stop takes 1-3 s).
    pub max_pulse_s: f64,
    /// Shortest ride between the pulses' centroids, s, [1, 60]. Default 3 (lifting the phone
    /// gives two pulses a second apart).
    pub min_ride_s: f64,
    /// Longest ride, s, [min_ride_s, 600]. Default 120.
    pub max_ride_s: f64,
    /// Moving for this long cancels a ride, s, [0.25, 10]. Default 1.5.
    pub moving_cancel_s: f64,
}

impl Default for LiftSettings {
    fn default() -> Self {
        Self { enabled: true, still_sd_mps2: 0.35, pulse_mps2: 0.06, min_speed_mps: 0.2, max_pulse_s: 4.0, min_ride_s: 3.0, max_ride_s: 120.0, moving_cancel_s: 1.5 }
    }
}

impl LiftSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_range("still_sd_mps2", self.still_sd_mps2, f64::MIN_POSITIVE, 5.0, "must be in (0, 5] m/s²")?;
        check_range("pulse_mps2", self.pulse_mps2, f64::MIN_POSITIVE, 2.0, "must be in (0, 2] m/s²")?;
        check_range("min_speed_mps", self.min_speed_mps, f64::MIN_POSITIVE, 5.0, "must be in (0, 5] m/s")?;
        check_range("max_pulse_s", self.max_pulse_s, 0.5, 10.0, "must be in [0.5, 10] s")?;
        check_range("min_ride_s", self.min_ride_s, 1.0, 60.0, "must be in [1, 60] s")?;
        check_range("max_ride_s", self.max_ride_s, self.min_ride_s, 600.0, "must be in [min_ride_s, 600] s")?;
        check_range("moving_cancel_s", self.moving_cancel_s, 0.25, 10.0, "must be in [0.25, 10] s")
    }
}

/// A lift ride that ended.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct LiftRide {
    /// The start pulse's centroid, s.
    pub start_s: f64,
    /// The stop pulse's centroid, s.
    pub end_s: f64,
    /// The ride's speed, m/s (the mean of the two pulses' areas; positive up).
    pub speed_mps: f64,
    /// Height ridden, m (positive up).
    pub dz_m: f64,
}

/// What the detector saw.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct LiftDiagnostics {
    /// Pulses seen while standing.
    pub pulses: u64,
    /// Rides begun (a start pulse).
    pub started: u64,
    /// Rides ended by their stop pulse.
    pub rides: u64,
    /// Rides given up: the walker moved, the ride outlasted `max_ride_s`, or a stop pulse did
    /// not match.
    pub cancelled: u64,
}

/// A pulse being summed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Pulse {
    sign: f64,
    area_mps: f64,
    moment: f64,
    bins: u32,
}

/// A ride begun: the start pulse's area and centroid, and the last merged pulse's.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Ride {
    speed_mps: f64,
    start_s: f64,
    last_s: f64,
}

/// Accelerometer → lift rides.
#[derive(Debug, Clone, PartialEq)]
pub struct LiftDetector {
    settings: LiftSettings,
    /// The bin being filled: start time, sum, sum of squares, count.
    bin: Option<(f64, f64, f64, u32)>,
    /// Bin means and within-bin variances, oldest first from `head`.
    means: [f64; RING],
    vars: [f64; RING],
    head: usize,
    filled: usize,
    pulse: Option<Pulse>,
    ride: Option<Ride>,
    moving_bins: u32,
    last_t: f64,
    diag: LiftDiagnostics,
}

impl LiftDetector {
    /// A detector with `settings` (checked).
    pub fn new(settings: LiftSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self {
            settings,
            bin: None,
            means: [0.0; RING],
            vars: [0.0; RING],
            head: 0,
            filled: 0,
            pulse: None,
            ride: None,
            moving_bins: 0,
            last_t: f64::NEG_INFINITY,
            diag: LiftDiagnostics::default(),
        })
    }

    /// Takes one accelerometer sample (device frame, gravity included, m/s²) at `t_s`; the ride
    /// that ended, if one did. Samples not finite or not after the last are ignored.
    pub fn update(&mut self, t_s: f64, accel_mps2: [f64; 3]) -> Option<LiftRide> {
        let m = (accel_mps2[0] * accel_mps2[0] + accel_mps2[1] * accel_mps2[1] + accel_mps2[2] * accel_mps2[2]).sqrt();
        if !self.settings.enabled || !t_s.is_finite() || !m.is_finite() || t_s <= self.last_t {
            return None;
        }
        self.last_t = t_s;
        let Some((t0, sum, sq, n)) = self.bin else {
            self.bin = Some((t_s, m, m * m, 1));
            return None;
        };
        if t_s - t0 < BIN_S {
            self.bin = Some((t0, sum + m, sq + m * m, n + 1));
            return None;
        }
        self.bin = Some((t_s, m, m * m, 1));
        if t_s - t0 > RING as f64 * BIN_S {
            // A gap longer than the ring: the standing level is stale, start over.
            self.restart();
            return None;
        }
        let nf = f64::from(n);
        let mean = sum / nf;
        self.bin_done(t0 + 0.5 * BIN_S, mean, (sq / nf - mean * mean).max(0.0))
    }

    /// Forgets the ring, the pulse and the ride (the counts stay).
    fn restart(&mut self) {
        self.filled = 0;
        self.head = 0;
        self.pulse = None;
        if self.ride.take().is_some() {
            self.diag.cancelled += 1;
        }
        self.moving_bins = 0;
    }

    /// One bin closed at `centre` (s) with its mean and variance.
    fn bin_done(&mut self, centre: f64, mean: f64, var: f64) -> Option<LiftRide> {
        let slot = (self.head + self.filled) % RING;
        self.means[slot] = mean;
        self.vars[slot] = var;
        if self.filled < RING {
            self.filled += 1;
        } else {
            self.head = (self.head + 1) % RING;
        }
        if self.filled < RING {
            return None;
        }
        let s = self.settings;
        // Standing: little spread within the last second's bins and between them.
        let recent = |k: usize| (self.head + RING - QUIET_BINS + k) % RING;
        let within = ((0..QUIET_BINS).map(|k| self.vars[recent(k)]).sum::<f64>() / QUIET_BINS as f64).sqrt();
        let between = {
            let mu = (0..QUIET_BINS).map(|k| self.means[recent(k)]).sum::<f64>() / QUIET_BINS as f64;
            ((0..QUIET_BINS).map(|k| (self.means[recent(k)] - mu).powi(2)).sum::<f64>() / QUIET_BINS as f64).sqrt()
        };
        let still = within < s.still_sd_mps2 && between < s.still_sd_mps2;
        // The standing level leaves out the last 3 s, so that a pulse in them does not move
        // it; during a ride it follows the phone's slow turns in the hand (frozen at the
        // ride's start instead, the IPIN floor walks' rides came out worse: `docs/floors.md`).
        let r = mean - self.standing_level();
        let mut out = None;
        match &mut self.pulse {
            None if still && r.abs() > s.pulse_mps2 => self.pulse = Some(Pulse { sign: r.signum(), area_mps: r * BIN_S, moment: r * BIN_S * centre, bins: 1 }),
            None => {}
            Some(p) if r.signum() == p.sign && r.abs() > 0.5 * s.pulse_mps2 => {
                p.area_mps += r * BIN_S;
                p.moment += r * BIN_S * centre;
                p.bins += 1;
            }
            Some(p) => {
                let p = *p;
                self.pulse = None;
                // A pulse under 0.05 m/s is the hand's tremor, not a lift.
                if f64::from(p.bins) * BIN_S <= s.max_pulse_s && p.area_mps.abs() >= 0.05 {
                    self.diag.pulses += 1;
                    out = self.pulse_done(p.area_mps, p.moment / p.area_mps);
                }
            }
        }
        self.moving_bins = if still { 0 } else { self.moving_bins + 1 };
        if let Some(ride) = self.ride {
            if f64::from(self.moving_bins) * BIN_S >= s.moving_cancel_s || centre - ride.start_s > s.max_ride_s {
                self.ride = None;
                self.diag.cancelled += 1;
            }
        }
        out
    }

    /// A pulse of `area` (m/s, signed) ended, centred at `centre` (s).
    fn pulse_done(&mut self, area: f64, centre: f64) -> Option<LiftRide> {
        let s = self.settings;
        let Some(ride) = self.ride.as_mut() else {
            if area.abs() >= s.min_speed_mps {
                self.ride = Some(Ride { speed_mps: area, start_s: centre, last_s: centre });
                self.diag.started += 1;
            }
            return None;
        };
        if area.signum() == ride.speed_mps.signum() {
            if centre - ride.last_s < MERGE_S {
                ride.speed_mps += area;
                ride.start_s = 0.5 * (ride.start_s + centre);
                ride.last_s = centre;
            } else if area.abs() >= s.min_speed_mps {
                // An earlier pulse was not this ride's start.
                *ride = Ride { speed_mps: area, start_s: centre, last_s: centre };
                self.diag.cancelled += 1;
                self.diag.started += 1;
            }
            return None;
        }
        let share = area.abs() / ride.speed_mps.abs();
        if share < STOP_SHARE {
            return None;
        }
        let ride = *ride;
        self.ride = None;
        let duration = centre - ride.start_s;
        if share > 1.0 / STOP_SHARE || duration < s.min_ride_s || duration > s.max_ride_s {
            self.diag.cancelled += 1;
            return None;
        }
        self.diag.rides += 1;
        let speed = 0.5 * (ride.speed_mps.abs() + area.abs()) * ride.speed_mps.signum();
        Some(LiftRide { start_s: ride.start_s, end_s: centre, speed_mps: speed, dz_m: speed * duration })
    }

    /// The median of the ring's older bins: the magnitude standing (gravity and the
    /// accelerometer's bias along it).
    fn standing_level(&self) -> f64 {
        let mut v = [0.0; LEVEL_BINS];
        for (k, x) in v.iter_mut().enumerate() {
            *x = self.means[(self.head + k) % RING];
        }
        let mid = LEVEL_BINS / 2;
        v.select_nth_unstable_by(mid, f64::total_cmp);
        let hi = v[mid];
        let lo = v[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lo + hi)
    }

    /// What the detector saw so far.
    pub fn diagnostics(&self) -> LiftDiagnostics {
        self.diag
    }

    /// Whether a ride has begun and not ended.
    pub fn riding(&self) -> bool {
        self.ride.is_some()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Magnitude samples at 50 Hz for `segments` of (duration s, vertical acceleration m/s²,
    /// walking): standing at 9.81 plus the acceleration, walking with a 2 Hz bounce of ±2 m/s².
    fn feed(d: &mut LiftDetector, segments: &[(f64, f64, bool)]) -> Vec<LiftRide> {
        let (mut t, mut out) = (0.0, Vec::new());
        for &(dur, a, walking) in segments {
            for _ in 0..(dur * 50.0) as usize {
                t += 0.02;
                let bounce = if walking { 2.0 * (2.0 * std::f64::consts::TAU * t).sin() } else { 0.02 * (37.0 * t).sin() };
                out.extend(d.update(t, [0.3, 0.2, 9.81 + a + bounce]));
            }
        }
        out
    }

    #[test]
    fn a_ride_down_two_storeys_is_its_height() {
        let mut d = LiftDetector::new(LiftSettings::default()).unwrap();
        // Stand 15 s, 1.5 s at −0.4 m/s² (0.6 m/s down), ride 9 s, 1.5 s at +0.4, stand.
        let rides = feed(&mut d, &[(15.0, 0.0, false), (1.5, -0.4, false), (9.0, 0.0, false), (1.5, 0.4, false), (5.0, 0.0, false)]);
        assert_eq!(rides.len(), 1, "{rides:?}");
        // 0.6 m/s over 10.5 s between the centroids: 6.3 m.
        assert!((rides[0].dz_m + 6.3).abs() < 0.4, "{rides:?}");
        assert!((rides[0].speed_mps + 0.6).abs() < 0.05, "{rides:?}");
    }

    #[test]
    fn walking_lifting_the_phone_and_a_ride_cut_short_give_no_ride() {
        let mut d = LiftDetector::new(LiftSettings::default()).unwrap();
        // Walk, stand, lift the phone (up then down a second apart), walk after a start pulse.
        let rides = feed(
            &mut d,
            &[(20.0, 0.0, true), (15.0, 0.0, false), (0.5, 1.0, false), (0.5, -1.0, false), (10.0, 0.0, false), (1.5, 0.4, false), (4.0, 0.0, false), (10.0, 0.0, true), (1.5, -0.4, false), (5.0, 0.0, false)],
        );
        assert!(rides.is_empty(), "{rides:?}");
        assert!(d.diagnostics().cancelled >= 1, "{:?}", d.diagnostics());
    }

    #[test]
    fn anything_is_taken_without_panicking() {
        let mut d = LiftDetector::new(LiftSettings::default()).unwrap();
        for (t, a) in [(f64::NAN, [0.0; 3]), (1.0, [f64::INFINITY, 0.0, 0.0]), (1.0, [0.0, 0.0, 9.8]), (0.5, [0.0, 0.0, 9.8]), (1e9, [1e300, 1e300, 0.0]), (2e9, [0.0; 3])] {
            assert!(d.update(t, a).is_none());
        }
        assert!(LiftSettings { max_ride_s: 1.0, ..LiftSettings::default() }.validate().is_err());
    }
}
