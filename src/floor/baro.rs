//! Relative height from a barometer: the barometric formula against a reference pressure taken
//! from the first samples, with the samples a phone's barometer gets wrong refused.
//!
//! h = 44 330.8 m · (1 − (p / p₀)^0.190 263) (the International Standard Atmosphere's
//! troposphere: 288.15 K at the reference, 6.5 K/km lapse rate), about 8.4 m per hPa near sea
//! level. Weather moves p₀ by about 1 hPa in 3 hours, i.e. 3 m: slow next to a floor change
//! (seconds), which [`super::tracker`] follows; a door or the ventilation gives jumps of a few
//! tenths of a hPa for a sample or two, which the median of [`MEDIAN`] samples removes.
use crate::settings::{check_range, SettingsError};
use crate::signal::median::MedianFilter;
use serde::Serialize;

/// Samples in the running median that removes single-sample spikes (odd).
pub const MEDIAN: usize = 5;

/// Settings of [`Altimeter`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AltimeterSettings {
    /// Time over which the first samples are averaged into the reference pressure, s, (0, 600].
    /// Default 2.
    pub reference_s: f64,
    /// Lowest pressure taken, hPa, [100, 1100]. Default 300 (about 9 km up: no building).
    pub min_hpa: f64,
    /// Highest pressure taken, hPa, [100, 1200]. Default 1100 (below the lowest land on Earth).
    pub max_hpa: f64,
    /// Largest change between two samples taken as real, hPa per second (and at least this
    /// much per sample), (0, 100]. Default 2: a lift rides at 1-4 m/s, i.e. 0.1-0.5 hPa/s; a
    /// sensor fault jumps by whole hPa.
    pub max_rate_hpa_s: f64,
    /// Longest gap between samples before the median restarts, s, (0, 3600]. Default 5.
    pub max_gap_s: f64,
}

impl Default for AltimeterSettings {
    fn default() -> Self {
        Self { reference_s: 2.0, min_hpa: 300.0, max_hpa: 1100.0, max_rate_hpa_s: 2.0, max_gap_s: 5.0 }
    }
}

impl AltimeterSettings {
    /// Checks every rule.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check_range("reference_s", self.reference_s, f64::MIN_POSITIVE, 600.0, "must be in (0, 600] s")?;
        check_range("min_hpa", self.min_hpa, 100.0, 1100.0, "must be in [100, 1100] hPa")?;
        check_range("max_hpa", self.max_hpa, 100.0, 1200.0, "must be in [100, 1200] hPa")?;
        if self.min_hpa >= self.max_hpa {
            return Err(SettingsError::new("min_hpa", self.min_hpa, "must be below max_hpa"));
        }
        check_range("max_rate_hpa_s", self.max_rate_hpa_s, f64::MIN_POSITIVE, 100.0, "must be in (0, 100] hPa/s")?;
        check_range("max_gap_s", self.max_gap_s, f64::MIN_POSITIVE, 3600.0, "must be in (0, 3600] s")
    }
}

/// Why a pressure sample was refused (the altimeter's state unchanged).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PressureRejection {
    /// Time or pressure not finite.
    NonFinite,
    /// Earlier than or equal to the last sample's time.
    TimeBackwards,
    /// Outside `[min_hpa, max_hpa]`.
    OutOfRange,
    /// Faster than `max_rate_hpa_s` from the last sample taken.
    Jump,
}

/// Counts of the refused samples, by reason.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct PressureRejections {
    /// [`PressureRejection::NonFinite`].
    pub non_finite: u64,
    /// [`PressureRejection::TimeBackwards`].
    pub time_backwards: u64,
    /// [`PressureRejection::OutOfRange`].
    pub out_of_range: u64,
    /// [`PressureRejection::Jump`].
    pub jump: u64,
}

impl PressureRejections {
    /// Counts one refusal.
    pub fn count(&mut self, why: PressureRejection) {
        match why {
            PressureRejection::NonFinite => self.non_finite += 1,
            PressureRejection::TimeBackwards => self.time_backwards += 1,
            PressureRejection::OutOfRange => self.out_of_range += 1,
            PressureRejection::Jump => self.jump += 1,
        }
    }
}

/// Height in metres above the reference pressure `p0_hpa` at pressure `p_hpa` (barometric
/// formula, International Standard Atmosphere).
pub fn height_m(p_hpa: f64, p0_hpa: f64) -> f64 {
    44_330.8 * (1.0 - (p_hpa / p0_hpa).powf(0.190_263))
}

/// Pressure → relative height, m: the running median of the last [`MEDIAN`] samples through
/// the barometric formula, against the mean of the first `reference_s` seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct Altimeter {
    settings: AltimeterSettings,
    median: MedianFilter,
    /// The last sample taken: (time s, hPa).
    last: Option<(f64, f64)>,
    reference: Reference,
    rejections: PressureRejections,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Reference {
    Averaging { t0_s: f64, sum_hpa: f64, n: u32 },
    Fixed { p0_hpa: f64 },
}

/// What one accepted sample gave.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HeightSample {
    /// Time, s.
    pub t_s: f64,
    /// The median pressure, hPa.
    pub pressure_hpa: f64,
    /// Height above the reference, m (up positive); `None` while the reference is averaged.
    pub height_m: Option<f64>,
}

impl Altimeter {
    /// An altimeter with `settings` (checked: invalid ones are an error).
    pub fn new(settings: AltimeterSettings) -> Result<Self, SettingsError> {
        settings.validate()?;
        Ok(Self {
            settings,
            median: MedianFilter::new(MEDIAN),
            last: None,
            reference: Reference::Averaging { t0_s: f64::NAN, sum_hpa: 0.0, n: 0 },
            rejections: PressureRejections::default(),
        })
    }

    /// Takes one pressure sample (time s, hPa): the height it gives, or why it was refused
    /// (counted; nothing else changes).
    pub fn update(&mut self, t_s: f64, pressure_hpa: f64) -> Result<HeightSample, PressureRejection> {
        if let Err(why) = self.check(t_s, pressure_hpa) {
            self.rejections.count(why);
            return Err(why);
        }
        if self.last.is_some_and(|(t_last, _)| t_s - t_last > self.settings.max_gap_s) {
            self.median.clear();
        }
        self.last = Some((t_s, pressure_hpa));
        // Finite (checked above), so the filter takes it.
        let median = self.median.update(pressure_hpa).unwrap_or(pressure_hpa);
        let height = match &mut self.reference {
            Reference::Averaging { t0_s, sum_hpa, n } => {
                if t0_s.is_nan() {
                    *t0_s = t_s;
                }
                *sum_hpa += median;
                *n += 1;
                if t_s - *t0_s >= self.settings.reference_s {
                    let p0 = *sum_hpa / f64::from(*n);
                    self.reference = Reference::Fixed { p0_hpa: p0 };
                    Some(height_m(median, p0))
                } else {
                    None
                }
            }
            Reference::Fixed { p0_hpa } => Some(height_m(median, *p0_hpa)),
        };
        Ok(HeightSample { t_s, pressure_hpa: median, height_m: height })
    }

    /// Why the sample would be refused, if it would.
    fn check(&self, t_s: f64, pressure_hpa: f64) -> Result<(), PressureRejection> {
        let s = &self.settings;
        if !t_s.is_finite() || !pressure_hpa.is_finite() {
            return Err(PressureRejection::NonFinite);
        }
        if !(s.min_hpa..=s.max_hpa).contains(&pressure_hpa) {
            return Err(PressureRejection::OutOfRange);
        }
        if let Some((t_last, p_last)) = self.last {
            if t_s <= t_last {
                return Err(PressureRejection::TimeBackwards);
            }
            let dt = t_s - t_last;
            if dt <= s.max_gap_s && (pressure_hpa - p_last).abs() > s.max_rate_hpa_s * dt.max(1.0) {
                return Err(PressureRejection::Jump);
            }
        }
        Ok(())
    }

    /// The reference pressure, hPa, once the first `reference_s` seconds are averaged.
    pub fn reference_hpa(&self) -> Option<f64> {
        match self.reference {
            Reference::Fixed { p0_hpa } => Some(p0_hpa),
            Reference::Averaging { .. } => None,
        }
    }

    /// The refused samples so far.
    pub fn rejections(&self) -> PressureRejections {
        self.rejections
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_formula_gives_about_eight_metres_per_hpa() {
        assert!((height_m(1013.25, 1013.25)).abs() < 1e-12);
        let h = height_m(1012.25, 1013.25);
        assert!((h - 8.32).abs() < 0.05, "{h}");
        // Lower pressure is higher up.
        assert!(height_m(976.0, 977.0) > 0.0);
    }

    #[test]
    fn spikes_jumps_and_bad_samples_are_refused_or_removed() {
        let mut a = Altimeter::new(AltimeterSettings::default()).unwrap();
        for k in 0..30 {
            let t = k as f64 * 0.1;
            a.update(t, 1000.0).unwrap();
        }
        assert_eq!(a.reference_hpa(), Some(1000.0));
        let before = a.clone();
        assert_eq!(a.update(f64::NAN, 1000.0), Err(PressureRejection::NonFinite));
        assert_eq!(a.update(3.1, 50.0), Err(PressureRejection::OutOfRange));
        assert_eq!(a.update(2.0, 1000.0), Err(PressureRejection::TimeBackwards));
        assert_eq!(a.update(3.1, 1010.0), Err(PressureRejection::Jump));
        let r = a.rejections();
        assert_eq!((r.non_finite, r.out_of_range, r.time_backwards, r.jump), (1, 1, 1, 1));
        // Apart from the counts, nothing changed.
        let mut b = before.clone();
        b.rejections = r;
        assert_eq!(a, b);
        // One sample 0.5 hPa off (a door): the median keeps the height at 0.
        let h = a.update(3.1, 1000.5).unwrap().height_m.unwrap();
        assert!(h.abs() < 1e-9, "{h}");
    }
}
