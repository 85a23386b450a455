//! Typed sensor samples: one time-ordered stream per log, units and frames in the names.
//!
//! # Frames
//! * **Device frame** ([`DeviceFrame`]): the frame of Android's sensor API and of the W3C
//!   DeviceMotion specification: x to the right of the screen, y to the top of the screen, z out of
//!   the screen (right-handed). A phone lying face up at rest measures `accel_mps2 ≈ (0, 0, +9.81)`.
//! * **Navigation frame** ([`NavFrame::Enu`]): local east-north-up, metres, origin at the start
//!   of the walk (or at the first landmark in evaluation). Headings are angles in the horizontal
//!   plane measured counter-clockwise from east (x axis), so that Rho-Theta reads
//!   `x += SL·cos θ` (east), `y += SL·sin θ` (north). A compass azimuth (clockwise from north)
//!   is `90° − θ`.

use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

/// The device (sensor) frame: Android / W3C DeviceMotion, x right, y up the screen, z out of the screen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum DeviceFrame {
    /// Android sensor coordinate system, identical to the W3C DeviceMotion device frame.
    AndroidW3c,
}

/// The navigation frame in which positions and headings are expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum NavFrame {
    /// Local tangent plane: x east, y north, z up (metres). Heading θ counter-clockwise from east.
    #[default]
    Enu,
}

/// Accelerometer sample: specific force including gravity, device frame, m/s².
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct AccelSample {
    /// Time stamp, seconds, on the log's common clock.
    pub t_s: f64,
    /// Acceleration including gravity in the device frame, m/s² (≈ +9.81 on z lying face up).
    pub accel_mps2: Vector3<f64>,
}

/// Gyroscope sample: angular rate in the device frame, rad/s, right-handed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GyroSample {
    /// Time stamp, seconds, on the log's common clock.
    pub t_s: f64,
    /// Angular rate about the device axes, rad/s.
    pub gyro_rps: Vector3<f64>,
}

/// Magnetometer sample: magnetic flux density in the device frame, µT.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct MagSample {
    /// Time stamp, seconds, on the log's common clock.
    pub t_s: f64,
    /// Magnetic field in the device frame, µT.
    pub mag_ut: Vector3<f64>,
}

/// Barometer sample: air pressure, hPa (= mbar).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PressureSample {
    /// Time stamp, seconds, on the log's common clock.
    pub t_s: f64,
    /// Air pressure, hPa (about 1013 at sea level; 0.12 hPa less per metre up).
    pub pressure_hpa: f64,
}

/// The phone's own orientation estimate (Android rotation vector), rotating device → ENU.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct OrientationSample {
    /// Time stamp, seconds, on the log's common clock.
    pub t_s: f64,
    /// Rotation taking device-frame vectors to [`NavFrame::Enu`].
    pub device_to_enu: UnitQuaternion<f64>,
}

/// Where a landmark is: on the globe (IPIN logs, the synthetic walk) or on a floor plan.
///
/// Serialised untagged and flattened into [`Landmark`], so that a WGS-84 landmark serialises as it
/// always has (`lat_deg`, `lon_deg` beside `t_s`, `index`, `floor`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(untagged)]
pub enum LandmarkPosition {
    /// WGS-84 latitude and longitude (true north known).
    Wgs84 {
        /// WGS-84 latitude, degrees.
        lat_deg: f64,
        /// WGS-84 longitude, degrees.
        lon_deg: f64,
    },
    /// Metres in a floor plan's own right-handed x-y frame, whose rotation from north is unknown
    /// (ms-indoor `TYPE_WAYPOINT`). Usable as a local east-north frame only up to a rotation.
    PlanM {
        /// Plan x, m.
        x_m: f64,
        /// Plan y, m.
        y_m: f64,
    },
}

/// A ground-truth landmark: the walker stood on a known point at `t_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Landmark {
    /// Time stamp, seconds, on the log's common clock.
    pub t_s: f64,
    /// Index in the log (1-based in IPIN files).
    pub index: u32,
    /// The landmark's position and the frame it is given in.
    #[serde(flatten)]
    pub position: LandmarkPosition,
    /// Floor number as given by the log.
    pub floor: i32,
}

impl Landmark {
    /// A WGS-84 landmark.
    pub fn wgs84(t_s: f64, index: u32, lat_deg: f64, lon_deg: f64, floor: i32) -> Self {
        Self { t_s, index, position: LandmarkPosition::Wgs84 { lat_deg, lon_deg }, floor }
    }

    /// A floor-plan landmark (metres in the plan's own frame).
    pub fn plan(t_s: f64, index: u32, x_m: f64, y_m: f64, floor: i32) -> Self {
        Self { t_s, index, position: LandmarkPosition::PlanM { x_m, y_m }, floor }
    }
}

/// One sample of the merged, time-ordered stream a reader produces.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Sample {
    /// Accelerometer.
    Accel(AccelSample),
    /// Gyroscope.
    Gyro(GyroSample),
    /// Magnetometer.
    Mag(MagSample),
    /// The device's own attitude estimate.
    Orientation(OrientationSample),
    /// Ground-truth landmark.
    Landmark(Landmark),
    /// Barometer.
    Pressure(PressureSample),
}

impl Sample {
    /// Time stamp of the sample, seconds.
    pub fn t_s(&self) -> f64 {
        match self {
            Sample::Accel(s) => s.t_s,
            Sample::Gyro(s) => s.t_s,
            Sample::Mag(s) => s.t_s,
            Sample::Orientation(s) => s.t_s,
            Sample::Landmark(s) => s.t_s,
            Sample::Pressure(s) => s.t_s,
        }
    }
}

/// A whole recording: time-ordered samples plus what the reader learnt about the file.
#[derive(Debug, Clone, Default)]
pub struct Recording {
    /// Samples sorted by time (stable: equal times keep file order); a session recording
    /// ([`LogKind::Session`]) keeps the order in which the live navigator received them.
    pub samples: Vec<Sample>,
    /// Which reader produced it (for reports).
    pub kind: LogKind,
    /// Lines of record types the reader does not use (skipped, counted).
    pub skipped_lines: usize,
    /// Where the file stopped early, when it did: [`crate::io::read_log`] replays what came
    /// before a truncated gzip stream or a cut-off last line, and says so here.
    pub truncated: Option<Truncation>,
    /// Malformed lines skipped and counted (only with
    /// [`crate::io::ReaderSettings::skip_bad_lines`]; otherwise the first is an error).
    pub bad_lines: usize,
    /// The first skipped line's error (`line N: …`), when any was skipped.
    pub first_bad_line: Option<String>,
}

/// A recording that ends badly (an app killed mid-write, a download cut short): what was read.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Truncation {
    /// The first line not read (1-based, in the decompressed text): everything before it was.
    pub line: usize,
    /// What was wrong there, e.g. `truncated gzip stream` or `incomplete last line`.
    pub reason: String,
}

impl std::fmt::Display for Truncation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "the file stops at line {} ({}); the {} lines before it were read", self.line, self.reason, self.line.saturating_sub(1))
    }
}

/// Kind of log a recording came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum LogKind {
    /// GetSensorData log (IPIN competition format).
    #[default]
    GetSensorData,
    /// x-io Technologies CSV (gyroscope deg/s, accelerometer g).
    XioCsv,
    /// The project's synthetic walk.
    Synthetic,
    /// Headerless accelerometer CSV (`timestamp, ax, ay, az`, or the Oxford
    /// `timestamp, accuracy, ax, ay, az`), see [`crate::io::accel_csv`].
    AccelCsv,
    /// Microsoft Indoor Location Competition 2.0 walk (`TYPE_...` records), see
    /// [`crate::io::msindoor`].
    MsIndoor,
    /// PyShoe motion-capture trial (foot-mounted, m/s² and rad/s, Vicon truth), see
    /// [`crate::io::pyshoe`].
    PyShoeCsv,
    /// LORD MicroStrain SensorConnect CSV (foot-mounted, g, rad/s, gauss), see [`crate::io::lord`].
    LordCsv,
    /// The project's own recording of a live browser session, see [`crate::io::session`].
    Session,
}

impl LogKind {
    /// The measuring range of the gyroscope that wrote logs of this kind, ±rad/s, where the
    /// format belongs to one sensor whose range is known: the LORD 3DM-GX5 of `foot-gcp`, whose
    /// rate sits on a plateau at 8.74-8.79 rad/s in fast swings (its ±500 °/s, 8.727 rad/s).
    /// `None` for formats that many sensors write.
    pub fn gyro_range_rps(&self) -> Option<f64> {
        match self {
            LogKind::LordCsv => Some(500f64.to_radians()),
            _ => None,
        }
    }

    /// How much later the gyroscope that wrote logs of this kind reports a motion than its
    /// accelerometer, s, where the format belongs to one sensor whose delay is known: the LORD
    /// 3DM-GX5 of `foot-gcp`, 10 ms (two samples at 200 Hz; docs/foot.md). `None` for formats that many sensors write.
    pub fn gyro_delay_s(&self) -> Option<f64> {
        match self {
            LogKind::LordCsv => Some(0.010),
            _ => None,
        }
    }
}

impl Recording {
    /// Landmarks in time order.
    pub fn landmarks(&self) -> Vec<Landmark> {
        self.samples
            .iter()
            .filter_map(|s| match s {
                Sample::Landmark(l) => Some(*l),
                _ => None,
            })
            .collect()
    }

    /// Time span `(first, last)` of all samples, seconds; `None` when empty.
    pub fn time_span_s(&self) -> Option<(f64, f64)> {
        Some((self.samples.first()?.t_s(), self.samples.last()?.t_s()))
    }
}

/// Heading of the device's forward direction in ENU, rad, counter-clockwise from east.
///
/// The forward direction is the horizontal part of `y − z` (device frame): for a phone held flat
/// or in the texting pose, that is where the top of the screen points; for a phone held upright
/// facing the user, it is where the back of the phone points. Both are the walking direction,
/// and their sum stays well defined in every pose in between.
pub fn forward_heading_rad(device_to_enu: &UnitQuaternion<f64>) -> f64 {
    let f = device_to_enu * nalgebra::Vector3::new(0.0, 1.0, -1.0);
    f.y.atan2(f.x)
}
