//! W3C DeviceOrientation Event Specification events (`devicemotion`, `deviceorientation`,
//! `deviceorientationabsolute`) as plain Rust values, and their conversion into the library's
//! [`Sample`]s. No browser types: compiled and tested on every target, so a browser client only
//! copies the event's fields into these structs.
//!
//! # Conventions (the specification's, checked against the library's frames)
//! * **Device frame**: x to the right of the screen, y to the top of the screen, z out of the
//!   screen; the same as Android's and [`crate::sample::DeviceFrame::AndroidW3c`], so vectors
//!   pass through unchanged.
//! * **`accelerationIncludingGravity`** (`x`, `y`, `z`): m/s² in the device frame, ≈ (0, 0, +9.81)
//!   for a phone lying face up at rest → [`AccelSample::accel_mps2`] as it is.
//! * **`rotationRate`** (`alpha`, `beta`, `gamma`): deg/s about the device's **x, y, z** axes
//!   respectively, right-handed. This is what Chromium, Gecko and WebKit deliver and what the
//!   specification says since w3c/deviceorientation pull request 43 (the older text read alpha as
//!   the z rate) → [`GyroSample::gyro_rps`] = (alpha, beta, gamma) · π/180.
//! * **`timeStamp`**: milliseconds → seconds (`t_ms / 1000`). `interval` is kept for the caller
//!   but does not time the samples.
//! * **Orientation** (`alpha`, `beta`, `gamma`, degrees): intrinsic Tait-Bryan angles Z-X'-Y''
//!   taking the earth frame (east, north, up) onto the device frame: alpha about z, then beta about
//!   the new x, then gamma about the newest y, each right-handed. So
//!   `device_to_enu = Rz(alpha) · Rx(beta) · Ry(gamma)`: flat, face up, alpha = 0 has the top of
//!   the device pointing north (for an absolute event; a relative one has an arbitrary yaw
//!   reference), alpha grows counter-clockwise seen from above (alpha = 90 points the top west), and
//!   beta = 90 stands the device upright with its top up.
//!
//! # Missing values
//! The specification lets a whole part be `null` (no such sensor) and every component be `null`.
//! A missing part yields no sample of that kind, and [`MotionParts`] says which parts were there,
//! so that a caller can fall back to accelerometer-only navigation. A present part with a missing
//! component is passed on with NaN in its place, so that the navigation layer rejects and counts
//! the sample instead of it vanishing silently.

use crate::sample::forward_heading_rad;
use crate::sample::{AccelSample, GyroSample, OrientationSample, Sample};
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// `null` → NaN, values as they are.
fn or_nan(v: Option<f64>) -> f64 {
    v.unwrap_or(f64::NAN)
}

/// A `DeviceMotionEventAcceleration`: (x, y, z) in the device frame, m/s², each possibly `null`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Acceleration {
    /// Along the device's x axis (right of the screen), m/s².
    pub x: Option<f64>,
    /// Along the device's y axis (top of the screen), m/s².
    pub y: Option<f64>,
    /// Along the device's z axis (out of the screen), m/s².
    pub z: Option<f64>,
}

impl Acceleration {
    /// The part from its components as a flattened JavaScript call passes them (`a?.x`, …):
    /// `None` when all three are missing, since a caller that flattened the event cannot tell
    /// a `null` object from one whose components are all `null`.
    pub fn from_components(x: Option<f64>, y: Option<f64>, z: Option<f64>) -> Option<Self> {
        (x.is_some() || y.is_some() || z.is_some()).then_some(Self { x, y, z })
    }

    /// The vector, m/s², with NaN for a missing component.
    pub fn to_vector(&self) -> Vector3<f64> {
        Vector3::new(or_nan(self.x), or_nan(self.y), or_nan(self.z))
    }
}

/// A `DeviceMotionEventRotationRate`, deg/s: `alpha` about the device's **x** axis, `beta` about
/// **y**, `gamma` about **z** (right-handed), each possibly `null`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct RotationRate {
    /// Rate about the device's x axis (right of the screen), deg/s.
    pub alpha: Option<f64>,
    /// Rate about the device's y axis (top of the screen), deg/s.
    pub beta: Option<f64>,
    /// Rate about the device's z axis (out of the screen), deg/s.
    pub gamma: Option<f64>,
}

impl RotationRate {
    /// The part from its components as a flattened JavaScript call passes them (`r?.alpha`, …):
    /// `None` when all three are missing (see [`Acceleration::from_components`]).
    pub fn from_components(alpha: Option<f64>, beta: Option<f64>, gamma: Option<f64>) -> Option<Self> {
        (alpha.is_some() || beta.is_some() || gamma.is_some()).then_some(Self { alpha, beta, gamma })
    }

    /// Angular rate about the device's (x, y, z) axes, rad/s, NaN for a missing component:
    /// `(alpha, beta, gamma) · π/180`.
    pub fn to_rps(&self) -> Vector3<f64> {
        Vector3::new(or_nan(self.alpha), or_nan(self.beta), or_nan(self.gamma)) * DEG
    }
}

/// Which parts of a `devicemotion` event were present.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub struct MotionParts {
    /// `accelerationIncludingGravity` was present (an accelerometer sample follows).
    pub accel_including_gravity: bool,
    /// `rotationRate` was present (a gyroscope sample follows).
    pub rotation_rate: bool,
}

impl MotionParts {
    /// Neither part: the event carries no measurement at all.
    pub fn is_empty(&self) -> bool {
        !self.accel_including_gravity && !self.rotation_rate
    }
}

/// One `devicemotion` event, as the specification defines it (the fields the library uses).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct DeviceMotion {
    /// `event.timeStamp`, milliseconds.
    pub t_ms: f64,
    /// `event.accelerationIncludingGravity`, device frame, m/s²; `None` for `null`.
    pub accel_including_gravity_mps2: Option<Acceleration>,
    /// `event.rotationRate`, deg/s about device (x, y, z) as (alpha, beta, gamma); `None` for `null`.
    pub rotation_rate_dps: Option<RotationRate>,
    /// `event.interval`, milliseconds: the nominal sampling period. Informative only: samples
    /// are timed by [`DeviceMotion::t_ms`].
    pub interval_ms: Option<f64>,
}

/// The samples one `devicemotion` event yields: at most one of each kind.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct MotionSamples {
    /// From `accelerationIncludingGravity`, when present.
    pub accel: Option<AccelSample>,
    /// From `rotationRate`, when present.
    pub gyro: Option<GyroSample>,
}

impl MotionSamples {
    /// Which parts were present.
    pub fn parts(&self) -> MotionParts {
        MotionParts { accel_including_gravity: self.accel.is_some(), rotation_rate: self.gyro.is_some() }
    }

    /// The samples in the order to push them: accelerometer first, so that the gyroscope sample
    /// of the same event steps the attitude filter with this event's gravity reference.
    pub fn samples(&self) -> impl Iterator<Item = Sample> {
        let (a, g) = (self.accel, self.gyro);
        a.map(Sample::Accel).into_iter().chain(g.map(Sample::Gyro))
    }
}

/// The sign of `accelerationIncludingGravity` on the platform that delivered the event.
///
/// The specification, Chromium and Gecko give the reaction to gravity: ≈ (0, 0, +9.81) m/s² for
/// a phone lying face up. WebKit (iOS and iPadOS Safari, and every iOS browser, which must use
/// WebKit) gives the opposite sign, ≈ (0, 0, −9.81) face up, for `accelerationIncludingGravity`
/// (its `rotationRate` follows the specification). The page, which knows the platform, says which;
/// [`AccelSign::detect`] guesses it from a reading.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AccelSign {
    /// As the specification defines it (Chromium, Gecko).
    #[default]
    Spec,
    /// Negated (WebKit): the conversion flips it back.
    Inverted,
}

impl AccelSign {
    /// The sign a reading at rest suggests for a phone that someone looks at (screen up or
    /// facing them, top up): the reaction to gravity then points into the screen's upper half
    /// (`y + z > 0` under the specification). `None` when the reading is not near 1 g or lies
    /// on the boundary (a phone on its side). A guess: a page that knows its platform should say.
    pub fn detect(accel_including_gravity_mps2: &Vector3<f64>) -> Option<AccelSign> {
        let a = accel_including_gravity_mps2;
        let n = a.norm();
        if !(n > 7.0 && n < 12.5) {
            return None;
        }
        let s = (a.y + a.z) / n;
        if s > 0.5 {
            Some(AccelSign::Spec)
        } else if s < -0.5 {
            Some(AccelSign::Inverted)
        } else {
            None
        }
    }

    /// `+1` or `−1`.
    pub fn factor(self) -> f64 {
        match self {
            AccelSign::Spec => 1.0,
            AccelSign::Inverted => -1.0,
        }
    }
}

impl DeviceMotion {
    /// Time of the event, seconds (`t_ms / 1000`).
    pub fn t_s(&self) -> f64 {
        self.t_ms / 1000.0
    }

    /// Which parts are present.
    pub fn parts(&self) -> MotionParts {
        self.to_samples().parts()
    }

    /// The library's samples: an [`AccelSample`] from `accelerationIncludingGravity` (unchanged:
    /// same device frame, m/s²) and a [`GyroSample`] with `gyro_rps = (alpha, beta, gamma)` in
    /// rad/s about device (x, y, z). A missing part gives no sample; a missing component is NaN.
    pub fn to_samples(&self) -> MotionSamples {
        self.to_samples_with(AccelSign::Spec)
    }

    /// [`Self::to_samples`] for a platform whose acceleration has the sign `sign`.
    pub fn to_samples_with(&self, sign: AccelSign) -> MotionSamples {
        let t_s = self.t_s();
        MotionSamples {
            accel: self.accel_including_gravity_mps2.map(|a| AccelSample { t_s, accel_mps2: a.to_vector() * sign.factor() }),
            gyro: self.rotation_rate_dps.map(|r| GyroSample { t_s, gyro_rps: r.to_rps() }),
        }
    }
}

/// A reading of the Generic Sensor API (`Accelerometer`, `Gyroscope`: `x`, `y`, `z`;
/// `AbsoluteOrientationSensor`: `quaternion` as `[x, y, z, w]`), with the sensor's `timestamp`
/// (ms, the page's time origin, as `event.timeStamp`). Chrome and Edge only.
///
/// Frames and units (the Generic Sensor specifications): the device frame of `devicemotion`;
/// `Accelerometer` in m/s² including gravity (the specification's sign on every platform),
/// `Gyroscope` in **rad/s** about device (x, y, z), and the orientation quaternion rotating
/// device coordinates into the earth frame (x east, y north, z up): device → ENU.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum GenericReading {
    /// `Accelerometer` (m/s², including gravity).
    Accelerometer {
        /// `sensor.timestamp`, ms.
        t_ms: f64,
        /// `[x, y, z]`, m/s².
        xyz: [f64; 3],
    },
    /// `Gyroscope` (rad/s).
    Gyroscope {
        /// `sensor.timestamp`, ms.
        t_ms: f64,
        /// `[x, y, z]`, rad/s.
        xyz: [f64; 3],
    },
    /// `AbsoluteOrientationSensor` (unit quaternion device → ENU, `[x, y, z, w]`).
    AbsoluteOrientation {
        /// `sensor.timestamp`, ms.
        t_ms: f64,
        /// `sensor.quaternion`: `[x, y, z, w]`.
        xyzw: [f64; 4],
    },
}

impl GenericReading {
    /// The library's sample. A quaternion far from unit length (or non-finite) becomes NaN, so
    /// that the navigator rejects and counts it.
    pub fn to_sample(&self) -> Sample {
        match *self {
            GenericReading::Accelerometer { t_ms, xyz } => {
                Sample::Accel(AccelSample { t_s: t_ms / 1000.0, accel_mps2: Vector3::from(xyz) })
            }
            GenericReading::Gyroscope { t_ms, xyz } => Sample::Gyro(GyroSample { t_s: t_ms / 1000.0, gyro_rps: Vector3::from(xyz) }),
            GenericReading::AbsoluteOrientation { t_ms, xyzw: [x, y, z, w] } => {
                let q = nalgebra::Quaternion::new(w, x, y, z);
                let n = q.norm();
                let q = if (n - 1.0).abs() < 1e-3 { q } else { nalgebra::Quaternion::new(f64::NAN, f64::NAN, f64::NAN, f64::NAN) };
                Sample::Orientation(OrientationSample { t_s: t_ms / 1000.0, device_to_enu: UnitQuaternion::new_unchecked(q / n) })
            }
        }
    }
}

/// One `deviceorientation` or `deviceorientationabsolute` event (with Safari's
/// `webkitCompassHeading` where it exists).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct DeviceOrientation {
    /// `event.timeStamp`, milliseconds.
    pub t_ms: f64,
    /// `event.alpha`: rotation about the earth's up axis (z), degrees, [0, 360); counter-clockwise
    /// seen from above; from north when `absolute`.
    pub alpha_deg: Option<f64>,
    /// `event.beta`: then about the device's rotated x axis, degrees, [−180, 180).
    pub beta_deg: Option<f64>,
    /// `event.gamma`: then about the device's rotated y axis, degrees, [−90, 90).
    pub gamma_deg: Option<f64>,
    /// `event.absolute`: alpha is measured from north (`deviceorientationabsolute`, or a
    /// `deviceorientation` the browser marks absolute) rather than from an arbitrary reference.
    pub absolute: bool,
    /// Safari's `event.webkitCompassHeading`: degrees clockwise from magnetic north of the
    /// device's forward direction (see [`DeviceOrientation::to_sample`]); used in place of alpha's
    /// arbitrary reference when it is a number in [0, 360].
    pub webkit_compass_heading_deg: Option<f64>,
}

/// Rotation device → ENU for W3C orientation angles in degrees: `Rz(alpha) · Rx(beta) · Ry(gamma)`
/// (intrinsic Z-X'-Y'').
pub fn device_to_enu_from_angles(alpha_deg: f64, beta_deg: f64, gamma_deg: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), alpha_deg * DEG)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), beta_deg * DEG)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), gamma_deg * DEG)
}

impl DeviceOrientation {
    /// Time of the event, seconds (`t_ms / 1000`).
    pub fn t_s(&self) -> f64 {
        self.t_ms / 1000.0
    }

    /// The compass heading, when it is usable (a number in [0, 360]).
    fn compass_heading_deg(&self) -> Option<f64> {
        self.webkit_compass_heading_deg.filter(|h| (0.0..=360.0).contains(h))
    }

    /// True when the sample's yaw is referenced to north: the event is absolute or carries a
    /// usable `webkitCompassHeading`. Otherwise the yaw reference is arbitrary (but steady).
    pub fn is_north_referenced(&self) -> bool {
        self.absolute || self.compass_heading_deg().is_some()
    }

    /// The library's orientation sample: `device_to_enu = Rz(alpha) · Rx(beta) · Ry(gamma)`.
    ///
    /// With a usable `webkitCompassHeading` `h`, the rotation is turned about the up axis so that
    /// the device's forward direction (the horizontal part of `y − z`, as in
    /// [`forward_heading_rad`]: the top of a phone held flat, the back of one held upright) points
    /// `h` clockwise from north. `None` when alpha, beta and gamma are all missing (the event
    /// browsers send without an orientation sensor); a missing angle among present ones is NaN,
    /// which makes the quaternion NaN.
    pub fn to_sample(&self) -> Option<OrientationSample> {
        if self.alpha_deg.is_none() && self.beta_deg.is_none() && self.gamma_deg.is_none() {
            return None;
        }
        let mut q = device_to_enu_from_angles(or_nan(self.alpha_deg), or_nan(self.beta_deg), or_nan(self.gamma_deg));
        if let Some(h) = self.compass_heading_deg() {
            // Compass azimuth (clockwise from north) → heading counter-clockwise from east.
            let target = (90.0 - h) * DEG;
            let turn = target - forward_heading_rad(&q);
            q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), turn) * q;
        }
        Some(OrientationSample { t_s: self.t_s(), device_to_enu: q })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nav::{Navigate, Navigator};

    fn close(a: &Vector3<f64>, b: &Vector3<f64>) -> bool {
        (a - b).norm() < 1e-9
    }

    fn motion(t_ms: f64, a: [Option<f64>; 3], r: [Option<f64>; 3]) -> DeviceMotion {
        DeviceMotion {
            t_ms,
            accel_including_gravity_mps2: Acceleration::from_components(a[0], a[1], a[2]),
            rotation_rate_dps: RotationRate::from_components(r[0], r[1], r[2]),
            interval_ms: Some(10.0),
        }
    }

    #[test]
    fn rotation_rate_alpha_beta_gamma_are_the_x_y_z_rates_in_rad_per_s() {
        let m = motion(1500.0, [Some(0.1), Some(0.2), Some(9.8)], [Some(10.0), Some(20.0), Some(30.0)]);
        let s = m.to_samples();
        let g = s.gyro.unwrap();
        assert!(close(&g.gyro_rps, &Vector3::new(10.0 * DEG, 20.0 * DEG, 30.0 * DEG)), "{:?}", g.gyro_rps);
        assert_eq!(g.t_s, 1.5);
        let a = s.accel.unwrap();
        assert!(close(&a.accel_mps2, &Vector3::new(0.1, 0.2, 9.8)));
        assert_eq!(a.t_s, 1.5);
        assert_eq!(s.parts(), MotionParts { accel_including_gravity: true, rotation_rate: true });
    }

    #[test]
    fn rotation_rate_as_chromium_sensor_emulation_delivers_it() {
        // Measured in Chromium's sensor emulation (issue 8): 0.5 and 0.25 rad/s about x and y
        // arrived as alpha 28.6 and beta 14.3 deg/s, and a z rate as gamma.
        let r = RotationRate { alpha: Some(0.5f64.to_degrees()), beta: Some(0.25f64.to_degrees()), gamma: Some(0.0) };
        assert!((r.alpha.unwrap() - 28.6).abs() < 0.05 && (r.beta.unwrap() - 14.3).abs() < 0.05);
        assert!(close(&r.to_rps(), &Vector3::new(0.5, 0.25, 0.0)));
        let z = RotationRate { alpha: Some(0.0), beta: Some(0.0), gamma: Some(0.3f64.to_degrees()) };
        assert!(close(&z.to_rps(), &Vector3::new(0.0, 0.0, 0.3)));
    }

    #[test]
    fn samples_come_accel_first_then_gyro() {
        let m = motion(0.0, [Some(0.0), Some(0.0), Some(9.81)], [Some(0.0), Some(0.0), Some(0.0)]);
        let kinds: Vec<_> = m.to_samples().samples().map(|s| matches!(s, Sample::Accel(_))).collect();
        assert_eq!(kinds, [true, false]);
    }

    #[test]
    fn a_null_part_yields_no_sample_and_is_reported() {
        let acc_only = motion(0.0, [Some(0.0), Some(0.0), Some(9.81)], [None, None, None]);
        let s = acc_only.to_samples();
        assert!(s.accel.is_some() && s.gyro.is_none());
        assert_eq!(acc_only.parts(), MotionParts { accel_including_gravity: true, rotation_rate: false });
        assert_eq!(s.samples().count(), 1);

        let gyro_only = DeviceMotion { accel_including_gravity_mps2: None, ..motion(0.0, [None; 3], [Some(1.0); 3]) };
        assert_eq!(gyro_only.parts(), MotionParts { accel_including_gravity: false, rotation_rate: true });

        let nothing = motion(0.0, [None; 3], [None; 3]);
        assert!(nothing.parts().is_empty());
        assert_eq!(nothing.to_samples().samples().count(), 0);
    }

    #[test]
    fn a_null_component_is_passed_on_as_nan_and_the_navigator_rejects_it() {
        let m = motion(0.0, [Some(0.0), None, Some(9.81)], [None, Some(1.0), Some(2.0)]);
        let s = m.to_samples();
        let a = s.accel.unwrap().accel_mps2;
        assert!(a.x == 0.0 && a.y.is_nan() && a.z == 9.81);
        let g = s.gyro.unwrap().gyro_rps;
        assert!(g.x.is_nan() && g.y == DEG && g.z == 2.0 * DEG);
        // An object whose components are all null is still a present part (with NaN).
        let empty_obj = DeviceMotion { rotation_rate_dps: Some(RotationRate::default()), ..m };
        assert!(empty_obj.to_samples().gyro.unwrap().gyro_rps.iter().all(|v| v.is_nan()));

        let mut p = Navigator::default();
        for smp in s.samples() {
            assert!(p.push(&smp).is_err());
        }
        assert_eq!(p.state().rejected, 2);
    }

    #[test]
    fn non_finite_values_and_times_are_passed_on_and_rejected() {
        let inf = motion(0.0, [Some(f64::INFINITY), Some(0.0), Some(9.81)], [Some(f64::NAN), Some(0.0), Some(0.0)]);
        let s = inf.to_samples();
        assert!(s.accel.unwrap().accel_mps2.x.is_infinite() && s.gyro.unwrap().gyro_rps.x.is_nan());
        let no_time = DeviceMotion { t_ms: f64::NAN, ..motion(0.0, [Some(0.0), Some(0.0), Some(9.81)], [Some(0.0); 3]) };
        let mut p = Navigator::default();
        for smp in s.samples().chain(no_time.to_samples().samples()) {
            assert!(p.push(&smp).is_err());
        }
        assert_eq!(p.state().rejected, 4);
    }

    #[test]
    fn a_steady_turn_about_z_turns_the_navigator_heading_counter_clockwise() {
        // Phone flat, face up; gamma = +90 deg/s about z (out of the screen, so up) for 1 s at
        // 100 Hz: counter-clockwise seen from above, so the heading (CCW from east) grows by 90°.
        let mut p = Navigator::default();
        let mut first = None;
        for i in 0..=100 {
            let m = motion(1000.0 + 10.0 * i as f64, [Some(0.0), Some(0.0), Some(9.81)], [Some(0.0), Some(0.0), Some(90.0)]);
            for s in m.to_samples().samples() {
                p.push(&s).unwrap();
            }
            if i == 0 {
                first = Some(p.state().heading_deg);
            }
        }
        let turn = (p.state().heading_deg - first.unwrap() + 540.0).rem_euclid(360.0) - 180.0;
        assert!((turn - 90.0).abs() < 2.0, "heading turned by {turn}°");
        assert_eq!(p.state().rejected, 0);
    }

    #[test]
    fn an_alpha_rate_tilts_about_x_and_does_not_turn_the_heading() {
        // The old reading (alpha as the z rate) turned the path by 90° here: pitching the phone
        // up about its x axis, the forward direction (top, then back) stays north.
        let mut p = Navigator::default();
        let mut first = None;
        for i in 0..=100 {
            let m = motion(10.0 * i as f64, [Some(0.0), Some(0.0), Some(9.81)], [Some(90.0), Some(0.0), Some(0.0)]);
            let g = m.to_samples().gyro.unwrap().gyro_rps;
            assert!(g.y == 0.0 && g.z == 0.0);
            for s in m.to_samples().samples() {
                p.push(&s).unwrap();
            }
            first = first.or(Some(p.state().heading_deg));
        }
        let turn = (p.state().heading_deg - first.unwrap() + 540.0).rem_euclid(360.0) - 180.0;
        assert!(turn.abs() < 2.0, "heading turned by {turn}°");
    }

    fn orientation(alpha: f64, beta: f64, gamma: f64) -> UnitQuaternion<f64> {
        let o = DeviceOrientation {
            t_ms: 2000.0,
            alpha_deg: Some(alpha),
            beta_deg: Some(beta),
            gamma_deg: Some(gamma),
            absolute: true,
            webkit_compass_heading_deg: None,
        };
        let s = o.to_sample().unwrap();
        assert_eq!(s.t_s, 2.0);
        s.device_to_enu
    }

    const X: Vector3<f64> = Vector3::new(1.0, 0.0, 0.0);
    const Y: Vector3<f64> = Vector3::new(0.0, 1.0, 0.0);
    const Z: Vector3<f64> = Vector3::new(0.0, 0.0, 1.0);

    #[test]
    fn orientation_flat_top_north_is_the_identity_onto_enu() {
        let q = orientation(0.0, 0.0, 0.0);
        assert!(close(&(q * Y), &Y), "top → north");
        assert!(close(&(q * Z), &Z), "screen → up");
        assert!(close(&(q * X), &X), "right edge → east");
        assert!((forward_heading_rad(&q).to_degrees() - 90.0).abs() < 1e-9);
    }

    #[test]
    fn orientation_alpha_turns_counter_clockwise_seen_from_above() {
        let q = orientation(90.0, 0.0, 0.0);
        assert!(close(&(q * Y), &-X), "alpha 90: top → west, got {:?}", q * Y);
        assert!(close(&(q * Z), &Z));
        let q = orientation(270.0, 0.0, 0.0);
        assert!(close(&(q * Y), &X), "alpha 270: top → east");
    }

    #[test]
    fn orientation_beta_stands_the_phone_upright() {
        let q = orientation(0.0, 90.0, 0.0);
        assert!(close(&(q * Y), &Z), "beta 90: top → up, got {:?}", q * Y);
        assert!(close(&(q * Z), &-Y), "beta 90: screen faces south (to a user looking north at it)");
        // The forward direction of an upright phone is where its back points: north.
        assert!((forward_heading_rad(&q).to_degrees() - 90.0).abs() < 1e-9);
    }

    #[test]
    fn orientation_gamma_tilts_about_the_long_axis() {
        // gamma 90 after a flat pose: right-handed about y, so the right edge (x) goes down.
        let q = orientation(0.0, 0.0, 90.0);
        assert!(close(&(q * X), &-Z), "got {:?}", q * X);
        assert!(close(&(q * Z), &X), "screen → east");
    }

    #[test]
    fn orientation_angles_compose_intrinsically_z_then_x_then_y() {
        // alpha 90 (top west) then beta 90 about the turned x axis: top up, and the screen faces
        // east (that of an upright phone with alpha 0 faces south, turned a quarter counter-clockwise).
        let q = orientation(90.0, 90.0, 0.0);
        assert!(close(&(q * Y), &Z));
        assert!(close(&(q * Z), &X), "got {:?}", q * Z);
    }

    #[test]
    fn orientation_missing_angles() {
        let none = DeviceOrientation { t_ms: 0.0, ..Default::default() };
        assert!(none.to_sample().is_none(), "all-null event: no sample");
        let partial = DeviceOrientation { alpha_deg: Some(10.0), beta_deg: None, gamma_deg: Some(0.0), ..none };
        let q = partial.to_sample().unwrap().device_to_enu;
        assert!(q.coords.iter().all(|c| c.is_nan()), "partial: NaN, got {q:?}");
    }

    #[test]
    fn orientation_webkit_compass_heading_sets_the_yaw() {
        // Relative alpha (arbitrary reference) with a compass heading of 30° east of north.
        let ios = |alpha, beta, h| DeviceOrientation {
            t_ms: 0.0,
            alpha_deg: Some(alpha),
            beta_deg: Some(beta),
            gamma_deg: Some(0.0),
            absolute: false,
            webkit_compass_heading_deg: Some(h),
        };
        let north30 = Vector3::new(30f64.to_radians().sin(), 30f64.to_radians().cos(), 0.0);
        let flat = ios(123.0, 0.0, 30.0);
        assert!(flat.is_north_referenced());
        let q = flat.to_sample().unwrap().device_to_enu;
        assert!(close(&(q * Y), &north30), "flat: top → N30E, got {:?}", q * Y);
        assert!(close(&(q * Z), &Z));
        // Flat, this is alpha = 360 − heading.
        assert!((q.angle_to(&orientation(330.0, 0.0, 0.0))).abs() < 1e-9);
        let upright = ios(200.0, 90.0, 30.0).to_sample().unwrap().device_to_enu;
        assert!(close(&(upright * -Z), &north30), "upright: back → N30E, got {:?}", upright * -Z);
        assert!(close(&(upright * Y), &Z));
        // Out of range (unavailable): the relative alpha stays.
        let bad = ios(123.0, 0.0, -1.0);
        assert!(!bad.is_north_referenced());
        assert!(bad.to_sample().unwrap().device_to_enu.angle_to(&orientation(123.0, 0.0, 0.0)) < 1e-9);
    }
}
