//! A synthetic handheld walk with exact ground truth: the embedded default of the demo and of
//! the tests that run without recorded data.
//!
//! A walker stands still, then walks a route of straight legs joined by turns (taken while
//! walking, at a constant turn rate) and stands still again. The phone is held in the texting
//! pose: top edge forward, screen tilted up by `pitch_deg`, with a small roll/pitch sway. Walking
//! adds a vertical bounce at the step frequency, a fore-aft surge and a lateral sway at half of
//! it. Sensors (all at `rate_hz`, device frame): accelerometer = Rᵀ(a + g·up) + bias + noise,
//! gyroscope = body rate + bias + noise, magnetometer = Rᵀ·B + noise, B the Earth field of
//! `field_ut` and `dip_deg`, its north `field_offset_deg` from true north (default 0). Landmarks are logged where each leg
//! starts and ends, as latitude/longitude around `origin_lat_deg/lon_deg`.

use crate::geo::LocalTangent;
use crate::sample::{AccelSample, GyroSample, Landmark, LogKind, MagSample, PressureSample, Recording, Sample};
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI};

/// One leg of the route: walk straight, then turn.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Leg {
    /// Straight distance, m.
    pub length_m: f64,
    /// Turn at the end of the leg, degrees, counter-clockwise (left) positive.
    pub turn_deg: f64,
}

/// Settings of the synthetic walk.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SyntheticSettings {
    /// Sample rate of every sensor, Hz. Default 100.
    pub rate_hz: f64,
    /// Standing still before walking, s. Default 4.
    pub still_before_s: f64,
    /// Standing still after walking, s. Default 2.
    pub still_after_s: f64,
    /// Step frequency, Hz. Default 1.8.
    pub step_frequency_hz: f64,
    /// Step length, m. Default 0.7.
    pub step_length_m: f64,
    /// Each step's length scatter about `step_length_m`, relative (1σ), one draw per step: a
    /// walker's steps differ, and the sensors do not show by how much. Default 0.
    pub step_length_sd: f64,
    /// Each step's direction scatter about the phone's heading, degrees (1σ), one draw per step:
    /// the walk weaves about where the phone points. Default 0.
    pub step_heading_sd_deg: f64,
    /// Vertical bounce amplitude, m/s². Default 4.5: the vertical excursion (±3.5 cm at 1.8 Hz)
    /// that the inverted pendulum at its default K and leg length reads as the 0.7 m step, as
    /// the mall's walks have it (K 1.01 calibrated there; docs/map.md).
    pub bounce_mps2: f64,
    /// Fore-aft surge amplitude, m/s². Default 1.0.
    pub surge_mps2: f64,
    /// Lateral sway amplitude (at half the step frequency), m/s². Default 0.5.
    pub sway_mps2: f64,
    /// Turn rate, degrees/s. Default 60.
    pub turn_rate_dps: f64,
    /// Route.
    pub route: Vec<Leg>,
    /// Initial walking heading, degrees counter-clockwise from east. Default 90 (north).
    pub start_heading_deg: f64,
    /// Texting-pose tilt of the screen, degrees. Default 30.
    pub pitch_deg: f64,
    /// Earth field magnitude, µT. Default 48.
    pub field_ut: f64,
    /// Magnetic dip (inclination), degrees, positive down. Default 64 (central Europe).
    pub dip_deg: f64,
    /// Heading of the horizontal field, degrees clockwise from true north, constant over the
    /// walk: an indoor field bent by the building (or a declination nobody corrected). Default 0.
    pub field_offset_deg: f64,
    /// Gyroscope bias, rad/s.
    pub gyro_bias_rps: [f64; 3],
    /// Accelerometer bias, m/s².
    pub accel_bias_mps2: [f64; 3],
    /// White noise standard deviations: accelerometer m/s², gyroscope rad/s, magnetometer µT.
    pub noise: [f64; 3],
    /// Latitude of the start, degrees.
    pub origin_lat_deg: f64,
    /// Longitude of the start, degrees.
    pub origin_lon_deg: f64,
    /// Random seed.
    pub seed: u64,
    /// Height changes (stairs, a lift), in time order; none by default.
    pub climbs: Vec<Climb>,
    /// A barometer at `rate_hz` / 10 (`None`: none, the default): its noise, hPa (1σ).
    pub barometer_noise_hpa: Option<f64>,
}

/// A change of height: a flight of stairs (while walking) or a lift ride (standing still: put
/// it inside `still_before_s` or `still_after_s`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Climb {
    /// Start, s from the recording's start.
    pub t_s: f64,
    /// Duration, s (> 0).
    pub duration_s: f64,
    /// Height gained, m (negative: down).
    pub dz_m: f64,
    /// A lift: the vertical acceleration of its start and stop (a second each, ±`dz` over the
    /// ride) shows in the accelerometer. Stairs: the height changes at a constant rate.
    pub lift: bool,
}

impl Default for SyntheticSettings {
    fn default() -> Self {
        Self {
            rate_hz: 100.0,
            still_before_s: 4.0,
            still_after_s: 2.0,
            step_frequency_hz: 1.8,
            step_length_m: 0.7,
            step_length_sd: 0.0,
            step_heading_sd_deg: 0.0,
            bounce_mps2: 4.5,
            surge_mps2: 1.0,
            sway_mps2: 0.5,
            turn_rate_dps: 60.0,
            route: vec![
                Leg { length_m: 14.0, turn_deg: -90.0 },
                Leg { length_m: 8.4, turn_deg: -90.0 },
                Leg { length_m: 7.0, turn_deg: 90.0 },
                Leg { length_m: 11.2, turn_deg: 135.0 },
                Leg { length_m: 9.8, turn_deg: 0.0 },
            ],
            start_heading_deg: 90.0,
            pitch_deg: 30.0,
            field_ut: 48.0,
            dip_deg: 64.0,
            field_offset_deg: 0.0,
            gyro_bias_rps: [0.004, -0.003, 0.002],
            accel_bias_mps2: [0.05, -0.04, 0.06],
            noise: [0.08, 0.006, 0.4],
            origin_lat_deg: 49.4613,
            origin_lon_deg: 11.1110,
            seed: 2023,
            climbs: Vec::new(),
            barometer_noise_hpa: None,
        }
    }
}

/// A point of the true path.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TruthPoint {
    /// Time, s.
    pub t_s: f64,
    /// East, m.
    pub x_m: f64,
    /// North, m.
    pub y_m: f64,
    /// Walking heading, rad counter-clockwise from east.
    pub heading_rad: f64,
}

/// A generated walk: the sensor log and its exact ground truth.
#[derive(Debug, Clone)]
pub struct SyntheticWalk {
    /// Sensor samples and landmarks, like a recorded log.
    pub recording: Recording,
    /// True path, one point per sample tick.
    pub truth: Vec<TruthPoint>,
    /// True number of steps.
    pub true_steps: u64,
    /// True distance walked, m.
    pub true_distance_m: f64,
}

impl SyntheticWalk {
    /// True final position `(east, north)`, m.
    pub fn final_position_m(&self) -> (f64, f64) {
        self.truth.last().map_or((0.0, 0.0), |p| (p.x_m, p.y_m))
    }
}

/// Phase of the walker at time `t` since walking began: heading and whether walking.
struct Route {
    /// (start time, end time, heading at start, turn rate rad/s) per piece.
    pieces: Vec<(f64, f64, f64, f64)>,
    walk_end_s: f64,
}

impl Route {
    fn new(s: &SyntheticSettings) -> Self {
        let speed = s.step_length_m * s.step_frequency_hz;
        let rate = s.turn_rate_dps.abs().max(1.0).to_radians();
        let mut t = 0.0;
        let mut h = s.start_heading_deg.to_radians();
        let mut pieces = Vec::new();
        for leg in &s.route {
            let d = leg.length_m.max(0.0) / speed;
            pieces.push((t, t + d, h, 0.0));
            t += d;
            let turn = leg.turn_deg.to_radians();
            if turn != 0.0 {
                let d = turn.abs() / rate;
                pieces.push((t, t + d, h, turn.signum() * rate));
                t += d;
                h += turn;
            }
        }
        Self { pieces, walk_end_s: t }
    }
    /// Heading and heading rate at walking time `t`.
    fn heading(&self, t: f64) -> (f64, f64) {
        for &(t0, t1, h0, w) in &self.pieces {
            if t < t1 {
                return (h0 + w * (t - t0).max(0.0), w);
            }
        }
        self.pieces.last().map_or((0.0, 0.0), |&(t0, t1, h0, w)| (h0 + w * (t1 - t0), 0.0))
    }
}

/// Generates the walk described by `settings`.
pub fn generate(settings: &SyntheticSettings) -> SyntheticWalk {
    let s = settings;
    let dt = 1.0 / s.rate_hz.clamp(1.0, 10_000.0);
    let route = Route::new(s);
    let speed = s.step_length_m * s.step_frequency_hz;
    let w_step = 2.0 * PI * s.step_frequency_hz;
    let total = s.still_before_s + route.walk_end_s + s.still_after_s;
    let n = (total / dt).ceil() as usize + 1;
    let g = 9.806_65;
    let dip = s.dip_deg.to_radians();
    // Magnetic north `field_offset_deg` clockwise (east) of true north.
    let off = s.field_offset_deg.to_radians();
    let field_enu = Vector3::new(s.field_ut * dip.cos() * off.sin(), s.field_ut * dip.cos() * off.cos(), -s.field_ut * dip.sin());
    let pitch0 = s.pitch_deg.to_radians();
    let mut rng = rand_pcg::Pcg64::seed_from_u64(s.seed);
    let normal = |sd: f64| Normal::new(0.0, sd.abs()).unwrap_or(Normal::new(0.0, 0.0).expect("zero sd is valid"));
    let (na, ng, nm) = (normal(s.noise[0]), normal(s.noise[1]), normal(s.noise[2]));
    let gyro_bias = Vector3::from(s.gyro_bias_rps);
    let accel_bias = Vector3::from(s.accel_bias_mps2);
    let tangent = LocalTangent::new(s.origin_lat_deg, s.origin_lon_deg);
    // The steps' scatter from a stream of its own, so that the sensors' noise does not depend on it.
    let mut step_rng = rand_pcg::Pcg64::seed_from_u64(s.seed ^ 0x5354_4550);
    let (step_len_sd, step_dir_sd) = (s.step_length_sd.max(0.0), s.step_heading_sd_deg.to_radians().abs());
    let scattered = step_len_sd > 0.0 || step_dir_sd > 0.0;
    let unit = Normal::new(0.0, 1.0).expect("unit normal");
    // (step index, length factor, direction offset rad) of the step being walked.
    let mut step = (u64::MAX, 1.0, 0.0);
    let mut walked_m = 0.0;

    let mut samples = Vec::with_capacity(n * 3 + 2 * s.route.len() + 2);
    let mut truth = Vec::with_capacity(n);
    let (mut x, mut y) = (0.0, 0.0);
    let mut landmark_times: Vec<f64> = Vec::new();
    {
        let mut t_leg = s.still_before_s;
        landmark_times.push(t_leg);
        for &(t0, t1, _, w) in &route.pieces {
            if w == 0.0 {
                let _ = t0;
                t_leg = s.still_before_s + t1;
                landmark_times.push(t_leg);
            }
        }
    }
    let mut next_landmark = 0usize;
    let baro_noise = s.barometer_noise_hpa.map(normal);
    let baro_every = ((s.rate_hz / 10.0).round() as usize).max(1);
    for k in 0..n {
        let t = k as f64 * dt;
        let tw = t - s.still_before_s;
        let walking = tw >= 0.0 && tw < route.walk_end_s;
        let (heading, heading_rate) = if tw < 0.0 { route.heading(0.0) } else { route.heading(tw) };
        let heading_rate = if walking { heading_rate } else { 0.0 };
        // Gait: phase 0 at walk start; amplitudes fade in/out over half a step to stay smooth.
        let ramp = if walking { ((tw * s.step_frequency_hz * 2.0).min((route.walk_end_s - tw) * s.step_frequency_hz * 2.0)).clamp(0.0, 1.0) } else { 0.0 };
        let ph = w_step * tw.max(0.0);
        let a_up = ramp * s.bounce_mps2 * ph.sin();
        let a_fwd = ramp * s.surge_mps2 * (ph + 0.5 * PI).sin();
        let a_lat = ramp * s.sway_mps2 * (0.5 * ph).sin() + if walking { speed * heading_rate } else { 0.0 };
        let (fwd, left) = (Vector3::new(heading.cos(), heading.sin(), 0.0), Vector3::new(-heading.sin(), heading.cos(), 0.0));
        let (z_m, z_acc) = height_at(&s.climbs, t);
        let a_enu = fwd * a_fwd + left * a_lat + Vector3::new(0.0, 0.0, a_up + z_acc);
        // Attitude: yaw so that device y points along the heading, then pitch (about x), then roll (about y).
        let sway_r = ramp * 2f64.to_radians() * (0.5 * ph).sin();
        let sway_p = ramp * 1.5f64.to_radians() * ph.cos();
        let sway_r_dot = ramp * 2f64.to_radians() * 0.5 * w_step * (0.5 * ph).cos();
        let sway_p_dot = -ramp * 1.5f64.to_radians() * w_step * ph.sin();
        let qz = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), heading - FRAC_PI_2);
        let qx = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), pitch0 + sway_p);
        let qy = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), sway_r);
        let r = qz * qx * qy;
        // Body rate of R = Rz(ψ)·Rx(p)·Ry(r): ω_b = Ryᵀ Rxᵀ (0,0,ψ̇) + Ryᵀ (ṗ,0,0) + (0,ṙ,0).
        let w_body = qy.inverse() * (qx.inverse() * Vector3::new(0.0, 0.0, heading_rate))
            + qy.inverse() * Vector3::new(if walking { sway_p_dot } else { 0.0 }, 0.0, 0.0)
            + Vector3::new(0.0, if walking { sway_r_dot } else { 0.0 }, 0.0);
        let noise3 = |d: &Normal<f64>, rng: &mut rand_pcg::Pcg64| Vector3::new(d.sample(rng), d.sample(rng), d.sample(rng));
        let accel = r.inverse() * (a_enu + Vector3::new(0.0, 0.0, g)) + accel_bias + noise3(&na, &mut rng);
        let gyro = w_body + gyro_bias + noise3(&ng, &mut rng);
        let mag = r.inverse() * field_enu + noise3(&nm, &mut rng);
        while next_landmark < landmark_times.len() && landmark_times[next_landmark] <= t + 1e-9 {
            let (lat_deg, lon_deg) = tangent.to_geodetic(x, y);
            samples.push(Sample::Landmark(Landmark::wgs84(t, next_landmark as u32 + 1, lat_deg, lon_deg, 0)));
            next_landmark += 1;
        }
        samples.push(Sample::Accel(AccelSample { t_s: t, accel_mps2: accel }));
        samples.push(Sample::Gyro(GyroSample { t_s: t, gyro_rps: gyro }));
        samples.push(Sample::Mag(MagSample { t_s: t, mag_ut: mag }));
        if let (Some(d), 0) = (&baro_noise, k % baro_every) {
            // The International Standard Atmosphere from 1013.25 hPa at the start's height.
            let p = 1013.25 * (1.0 - z_m / 44_330.8).powf(1.0 / 0.190_263) + d.sample(&mut rng);
            samples.push(Sample::Pressure(PressureSample { t_s: t, pressure_hpa: p }));
        }
        truth.push(TruthPoint { t_s: t, x_m: x, y_m: y, heading_rad: heading });
        if walking {
            // Advance to the next tick along the (possibly turning) path, midpoint heading.
            let (h_mid, _) = route.heading((tw + 0.5 * dt).min(route.walk_end_s));
            let i = (tw * s.step_frequency_hz).max(0.0) as u64;
            if scattered && i != step.0 {
                step = (i, 1.0 + step_len_sd * unit.sample(&mut step_rng), step_dir_sd * unit.sample(&mut step_rng));
            }
            let d = speed * step.1 * dt.min(route.walk_end_s - tw);
            x += d * (h_mid + step.2).cos();
            y += d * (h_mid + step.2).sin();
            walked_m += d;
        }
    }
    let true_steps = (route.walk_end_s * s.step_frequency_hz).round() as u64;
    let true_distance_m = if scattered { walked_m } else { speed * route.walk_end_s };
    SyntheticWalk { recording: Recording { samples, kind: LogKind::Synthetic, skipped_lines: 0, truncated: None, bad_lines: 0, first_bad_line: None }, truth, true_steps, true_distance_m }
}

/// Height above the start at `t_s`, m, and its vertical acceleration, m/s², from `climbs`.
fn height_at(climbs: &[Climb], t_s: f64) -> (f64, f64) {
    let (mut z, mut acc) = (0.0, 0.0);
    for c in climbs {
        let d = c.duration_s.max(1e-3);
        let u = t_s - c.t_s;
        if u <= 0.0 {
            continue;
        }
        if u >= d {
            z += c.dz_m;
            continue;
        }
        if !c.lift {
            z += c.dz_m * u / d;
            continue;
        }
        // A lift: speeds up for `tau`, rides, slows down for `tau`.
        let tau = (d / 3.0).min(1.0);
        let v = c.dz_m / (d - tau);
        let a = v / tau;
        if u < tau {
            z += 0.5 * a * u * u;
            acc += a;
        } else if u < d - tau {
            z += 0.5 * a * tau * tau + v * (u - tau);
        } else {
            let r = d - u;
            z += c.dz_m - 0.5 * a * r * r;
            acc -= a;
        }
    }
    (z, acc)
}

/// The default synthetic walk.
pub fn default_walk() -> SyntheticWalk {
    generate(&SyntheticSettings::default())
}

/// The floor plan the default walk ([`default_walk`]) is walked on: corridors about 3 m wide (1 m
/// cells within 1.5 m of its true path), rooms elsewhere, as GeoJSON in longitude/latitude about the walk's origin, so its
/// landmarks (logged in latitude/longitude) fall on it as a real walk's do on its building's
/// plan. Read it with [`crate::map::FloorPlan::from_geojson`].
pub fn default_walk_plan_geojson() -> String {
    let settings = SyntheticSettings::default();
    let walk = generate(&settings);
    // A point every half second of the truth (0.7 m) and cells of 1 m: a plan of few edges, so
    // that the page's demo replays on it quickly (0.5 m cells made a particle's wall test three
    // times as dear as in the mall).
    let path: Vec<(f64, f64)> = walk.truth.iter().step_by(50).map(|p| (p.x_m, p.y_m)).collect();
    let tangent = LocalTangent::new(settings.origin_lat_deg, settings.origin_lon_deg);
    crate::map::synthetic::corridor_plan(&path, 1.5, 1.0, 6.0, |x, y| {
        let (lat, lon) = tangent.to_geodetic(x, y);
        (lon, lat)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn ground_truth_follows_the_route() {
        let w = default_walk();
        let s = SyntheticSettings::default();
        let legs: f64 = s.route.iter().map(|l| l.length_m).sum();
        // Arcs of the turns add distance on top of the straight legs.
        assert!(w.true_distance_m > legs && w.true_distance_m < legs + 10.0, "{}", w.true_distance_m);
        let lms = w.recording.landmarks();
        assert_eq!(lms.len(), s.route.len() + 1);
        let t = LocalTangent::new(s.origin_lat_deg, s.origin_lon_deg);
        let crate::sample::LandmarkPosition::Wgs84 { lat_deg, lon_deg } = lms[1].position else { panic!("{:?}", lms[1]) };
        let (e, n) = t.to_en(lat_deg, lon_deg);
        // First leg: 14 m north.
        assert!(e.abs() < 0.05 && (n - 14.0).abs() < 0.05, "{e} {n}");
    }
    #[test]
    fn still_phone_measures_gravity_and_earth_field() {
        let w = default_walk();
        let Sample::Accel(a) = w.recording.samples[0] else { panic!() };
        assert!((a.accel_mps2.norm() - 9.81).abs() < 0.4);
        let Sample::Mag(m) = w.recording.samples[2] else { panic!() };
        assert!((m.mag_ut.norm() - 48.0).abs() < 2.0);
    }

    #[test]
    fn the_synthetic_walks_landmarks_lie_in_its_plans_corridors() {
        let plan = crate::map::FloorPlan::from_geojson(&default_walk_plan_geojson(), &Default::default()).unwrap();
        assert!(plan.anchor().is_some());
        let walk = default_walk();
        let lms = walk.recording.landmarks();
        assert!(lms.len() >= 3);
        for l in &lms {
            let (x, y) = plan.position_of(&l.position).unwrap();
            assert!(plan.is_walkable(x, y), "landmark {} at ({x:.2}, {y:.2})", l.index);
        }
        // The plan's frame is the walk's, shifted: legs keep their lengths.
        let p: Vec<(f64, f64)> = lms.iter().map(|l| plan.position_of(&l.position).unwrap()).collect();
        let (d_plan, d_true) = ((p[1].0 - p[0].0).hypot(p[1].1 - p[0].1), SyntheticSettings::default().route[0].length_m);
        assert!((d_plan - d_true).abs() < 0.05, "{d_plan} vs {d_true}");
    }
}
