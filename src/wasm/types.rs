//! The TypeScript types of everything the JavaScript API takes and returns, named field by field
//! (the functions carry them through `unchecked_param_type` / `unchecked_return_type`). Data
//! fields are snake_case everywhere, as in the CLI's JSON; functions are camelCase, as in
//! JavaScript. Keep in step with the Rust structs they describe (the wasm tests read each one).

use wasm_bindgen::prelude::*;

#[wasm_bindgen(typescript_custom_section)]
const TYPES: &'static str = r#"
/** Options of `Navigator.withOptions`, `withModel`, `replayLog` and `replaySynthetic`; all optional, unknown keys throw. */
export interface NavOptions {
  /** How the device is carried. Default "handheld". */
  mode?: "handheld" | "foot";
  /** Handheld method. Default "fused" (the default method `fused-dl` is "fused" given the package's dl-velocity model: `withModel({ method: "fused" }, …)` or `defaultNavigator()`), and "gyro" on a floor plan (`withPlan`: "pdr" on the gyroscope's heading, held to magnetic north as it was at the start); the learned ones need their model (`withModel`). */
  method?: "pdr" | "gyro" | "fused" | "dl-velocity" | "dl-heading";
  /** Fixed step length, m, in (0, 3]. Default 0.7. (Alias: stepLengthM.) */
  step_length_m?: number;
  /** Madgwick variant. Default "marg". */
  variant?: "marg" | "imu";
  /** Madgwick gain, rad/s, in [0, 10]. Default 0.1. */
  beta?: number;
  /** Step detector: "auto" picks the one for the recognised carrying position (thesis in the hand, windowed in a pocket, bag or on the body). Default "auto". (Alias: stepDetector.) */
  step_detector?: "thesis" | "windowed" | "auto";
  /** Sign of `accelerationIncludingGravity`: "inverted" on WebKit (iOS). Default "spec". (Alias: accelSign.) */
  accel_sign?: "spec" | "inverted";
  /** `replayLog` only: skip and count malformed lines instead of stopping at the first. Default false. */
  skip_bad_lines?: boolean;
  /** Mode "foot" only: the gyroscope's measuring range, ±rad/s, 0 (unknown) or 1 to 100; clipped rates are held and rebuilt (at most 65 samples late). Default 0. */
  gyro_range_rps?: number;
  /** Mode "foot" only: how much later the gyroscope reports a motion than the accelerometer, s, 0 to 0.05; each rate is paired with the accelerometer that much earlier. Default 0 (live; replays of LORD 3DM-GX5 logs: 0.01). */
  gyro_delay_s?: number;
  /** The most trajectory points held, 8 to 1 000 000; beyond it the older part is decimated by distance, the recent quarter kept whole. Default 100 000. */
  trajectory_capacity?: number;
  /** Method "fused" only: the building's axis (its walls' azimuth, any of the four), degrees clockwise from the navigation frame's north (magnetic north unless a declination is applied), in [-360, 360]; from a floor plan, or the consensus of earlier walks' `dominant_azimuth_deg` there (`inav building-axis`). It takes out the route's magnetic field offset. Default none. (Alias: buildingAxisDeg.) */
  building_axis_deg?: number;
  /** Method "fused" only: the building axis's 1σ, degrees, in (0, 45]. Default 3. (Alias: buildingAxisSdDeg.) */
  building_axis_sd_deg?: number;
  /** With a floor plan only (`Navigator.withPlan`, `replayLogOnPlan`): the particle filter's settings. */
  particles?: ParticleSettings;
  /** With a floor plan only: the site's magnetic declination, degrees east of true north, in [-90, 90], for a magnetic start heading. Default: the World Magnetic Model's at the plan's centre today (`FloorPlan.declinationDeg()`; 0 for a plan in metres). (Alias: declinationDeg.) */
  declination_deg?: number;
}

/** The map-aided method's particle filter (`NavOptions.particles`); every field optional, unknown keys throw. Ranges and defaults: docs/settings.md. */
export interface ParticleSettings {
  /** Particles, 10 to 20 000. Default 1000. */
  particles?: number;
  /** Start point 1σ, m, (0, 20]. Default 0.5. */
  start_sd_m?: number;
  /** Start heading-offset 1σ for a magnetic start, degrees, (0, 180]. Default 15. */
  start_heading_sd_deg?: number;
  /** Start step-scale 1σ, (0, 0.5]. Default 0.1 (0.05 on 'gyro' with a model). */
  start_scale_sd?: number;
  /** Step heading noise 1σ, degrees, [0, 45]. Default 5. */
  heading_noise_deg?: number;
  /** Step length noise 1σ, relative, [0, 0.5]. Default 0.1 (on 'gyro' with a model: 0.25). */
  length_noise?: number;
  /** Heading-offset random walk per step, degrees, [0, 10]. Default 0.5. */
  offset_walk_deg?: number;
  /** Step-scale random walk per step, [0, 0.1]. Default 0.005. */
  scale_walk?: number;
  /** Weight kept by a step that crosses a wall, [0, 1]. Default 0.02. */
  wall_weight?: number;
  /** Weight kept by a step that ends off walkable ground, [0, 1]. Default 0.1. */
  off_plan_weight?: number;
  /** Resample below this share of effective particles, (0, 1]. Default 0.5. */
  resample_below?: number;
  /** The estimate: the weighted mean of the heaviest 3 × 3 block of cells this size, m, [0, 20]; 0: the whole cloud's mean. Default 2. */
  mode_cell_m?: number;
  /** Steps of ancestry kept for the smoothed walk, 2 to 100 000. Default 512. */
  history_steps?: number;
  /** Turn the offsets back by the motion model's frame turns. Default false. */
  absorb_frame_turns?: boolean;
  /** On 'gyro' with a model: the share of particles whose steps take its speed's length (the others the inverted pendulum's, or `step_length_m` where given), [0, 1]. Default 0.3. */
  speed_share?: number;
  /** On 'gyro' with a model: the model runs on every N-th of its windows, 1 to 10. Default 1. */
  speed_window_every?: number;
  /** On 'gyro' with a model: the share of the model's walking direction off the phone's axis that turns each step, [0, 1]. Default 0.5 there (0 otherwise). */
  lateral_share?: number;
  /** Steps of a straight run (headings within 4° of their mean) after which the plan's axes weigh the particles' headings (σ 8°), 2 to 32, or 0: off. Default 6. */
  axis_run_steps?: number;
  /** The least factor a straight run's heading puts on a particle's weight, [0, 1]. Default 0.1. */
  axis_floor?: number;
  /** The axes a straight run is weighed against: 0 the floor's dominant axis, otherwise each place's own from the walls within this radius of the estimate, m, [0, 100]. Default 0. */
  axis_radius_m?: number;
  /** Random seed. Default 1. */
  seed?: number;
}

/** `FloorPlan.fromGeoJson` options. */
export interface PlanOptions {
  /** How coordinates are read. Default "auto" (longitude/latitude when every coordinate is within ±180/±90 and the plan spans under half a degree). */
  coordinates?: "auto" | "lonlat" | "metres";
  /** Names or kinds of polygons that do not block (rest areas, open rooms). Default none. */
  open_names?: string[];
}

/** What a plan read (`FloorPlan.diagnostics()`). */
export interface PlanDiagnostics {
  /** Features read as walkable outlines. */
  walkable_polygons: number;
  /** Features read as obstacles. */
  obstacles: number;
  /** Areas read as walkable rooms. */
  open_areas: number;
  /** Rings that cross themselves (filled even-odd). */
  self_intersecting_rings: number;
  /** Features skipped (not polygons, degenerate). */
  skipped_features: number;
  /** Whether the plan is used other than as drawn. */
  degraded: boolean;
  /** Whether the plan came in longitude/latitude (`toLonLat` works). */
  anchored: boolean;
  /** Extent, m. */
  min_x_m: number;
  min_y_m: number;
  max_x_m: number;
  max_y_m: number;
  /** Share of the extent that is walkable. */
  walkable_share: number;
  /** The walkable bitmap's cell, m. */
  resolution_m: number;
  /** Wall edges indexed. */
  edges: number;
  /** Bytes of the index. */
  index_bytes: number;
}

/** Where a map-aided navigator starts (`Navigator.startOnPlan`): a point in the plan's metres or in degrees, and the heading prior. */
export interface MapStartOptions {
  x_m?: number;
  y_m?: number;
  lon?: number;
  lat?: number;
  /** Default "magnetic" (the motion model's heading less the declination, ±`start_heading_sd_deg`), or "known" when `heading_deg` is given. */
  heading?: "magnetic" | "known" | "unknown";
  /** Heading "known": degrees counter-clockwise from the plan's east. */
  heading_deg?: number;
  /** Heading "known": its 1σ, degrees. Default 5. */
  heading_sd_deg?: number;
}

/** Where the walk started on the plan (`Navigator.startOnPlan`). */
export interface PlanStart {
  x_m: number;
  y_m: number;
  /** How far the start was moved onto walkable ground, m. */
  snapped_m: number;
}

/** What the plan did (`Navigator.mapDiagnostics()`, `Replay.mapDiagnostics()`). */
export interface MapDiagnostics {
  started: boolean;
  /** Steps taken on the plan. */
  steps: number;
  /** Particle steps that crossed a wall. */
  crossed: number;
  /** Particle steps that ended off walkable ground. */
  off_plan: number;
  resamples: number;
  /** Steps at which every particle was refused (the cloud went on). */
  all_refused_steps: number;
  /** Weight resets (their sum was zero or not finite). */
  weight_resets: number;
  /** Steps whose estimate lay off walkable ground. */
  estimate_off_plan_steps: number;
  effective_particles: number;
  start_snapped_m: number;
  /** The cloud's mean heading offset from the motion model's heading, degrees. */
  offset_deg: number;
  /** The cloud's mean step scale. */
  scale: number;
  /** On 'gyro' with a model: the weight of the particles on its speed, 0 to 1 (0 otherwise). */
  speed_weight: number;
  /** Straight runs at which the plan's axes weighed the particles. */
  axis_runs: number;
}

/** A method's state (`Navigator.state()`, `Replay.stateAt()`). */
export interface NavState {
  /** Time of the last accepted sample, s (NaN before any). */
  t_s: number;
  /** Steps detected (foot-mounted: stance phases). */
  steps: number;
  /** Distance walked, m. */
  distance_m: number;
  /** Position east, m. */
  x_m: number;
  /** Position north, m. */
  y_m: number;
  /** Heading, degrees counter-clockwise from east. */
  heading_deg: number;
  /** Samples rejected (by reason: `Navigator.rejections()`). */
  rejected: number;
  /** Length of the last step, m (0 before the first). */
  last_step_length_m: number;
  /** How the phone is carried, as last recognised (the default "auto" step detector; null before the first 4 s of walking, with a fixed detector, and foot-mounted). */
  carry_position: "hand" | "pocket" | "bag" | "body" | "swinging" | null;
  /** The method's motion mode. */
  motion_mode: "handheld" | "foot-mounted";
  /** The floor (`floors()`: the barometer's, or the accelerometer's lift rides; the start floor before any change). */
  floor: number;
  /** Height above the start, m: the barometer's, or the floor's level after a lift ride; null before either. */
  height_m: number | null;
  /** 1σ of the height about its floor's level, m; null without a height. */
  height_sd_m: number | null;
}

/** A pause in the samples (a hidden page, a sensor that stopped): nothing integrated from `from_t_s` to `to_t_s`. */
export interface TrajectoryGap {
  /** Time of the last sample before it, s. */
  from_t_s: number;
  /** Time of the first sample after it, s. */
  to_t_s: number;
  /** Where the walk was when the samples stopped, m east. */
  x_m: number;
  /** The same, m north. */
  y_m: number;
}

/** One detected step (`Navigator.onStep`). */
export interface StepEvent {
  /** Time, s. */
  t_s: number;
  /** Step number, from 1. */
  index: number;
  /** Step length, m. */
  length_m: number;
  /** Step heading, rad counter-clockwise from east. */
  heading_rad: number;
  /** Position east after the step, m. */
  x_m: number;
  /** Position north after the step, m. */
  y_m: number;
}

/** Rejected samples by reason (`Navigator.rejections()`). */
export interface Rejections {
  non_finite: number;
  time_backwards: number;
  duplicate_time: number;
  gap: number;
  magnitude: number;
  unpaired: number;
  overflow: number;
}

/** A floor change (`FloorReport.last_change`): one storey crossed by the barometer's height, or
 * the storeys of a lift ride the accelerometer saw (then `to` may be `from ± 2` or more). */
export interface FloorChange {
  /** When the height crossed the change threshold (a ride: when it stopped), s. */
  t_s: number;
  from: number;
  to: number;
  /** "stairs": steps were taken meanwhile; "lift": none (a lift, or an escalator stood on). */
  kind: "stairs" | "lift";
}

/** The floor stage (`Navigator.floors()`), fed by `pushPressure`, or without a barometer by the
 * accelerometer's lift rides. */
export interface FloorReport {
  /** The floor (the start floor until the barometer or a lift ride says otherwise). */
  floor: number;
  /** Smoothed height above the start, m; null until a barometer sample or a lift ride. */
  height_m: number | null;
  /** The current floor's level, m above the start (it follows the weather's drift). */
  level_m: number;
  /** 1σ of the height about its floor's level, m. */
  height_sd_m: number;
  changes: number;
  last_change: FloorChange | null;
  pressure_samples: number;
  rejections: { non_finite: number; time_backwards: number; out_of_range: number; jump: number };
  /** The accelerometer's lift rides (looked for until a pressure sample is taken): pulses seen
   * standing, rides begun, ended (each a floor change when it crossed a storey) and given up. */
  lift: { pulses: number; started: number; rides: number; cancelled: number };
}

/** What the browser delivers, as measured (`Navigator.capabilities()`); rates null until measured. */
export interface Capabilities {
  accelerometer: boolean;
  gyroscope: boolean;
  orientation: "none" | "relative" | "absolute";
  accel_hz: number | null;
  gyro_hz: number | null;
  orientation_hz: number | null;
  /** Events received. */
  events: number;
  /** Pauses longer than 1 s between events. */
  gaps: number;
  accel_sign: "spec" | "inverted";
  /** The sign the readings at rest suggest, when they suggest one. */
  accel_sign_suggested: "spec" | "inverted" | null;
  /** Events recorded, while recording. */
  recorded: number | null;
  /** Events dropped from the recording (not drained in time). */
  record_dropped: number;
}

/** Rotation device → east-north-up (`Navigator.attitude()`). */
export interface Attitude {
  w: number;
  x: number;
  y: number;
  z: number;
}

/** Position covariance of the fused filter, m² (`Navigator.covariance()`). */
export interface PositionCovariance {
  t_s: number;
  ee_m2: number;
  en_m2: number;
  nn_m2: number;
}

/** What the fused filter did and how sure it is (`Navigator.fusedDiagnostics()`). */
export interface FusedDiagnostics {
  /** Whether the absolute heading has been fixed (agreeing magnetometer blocks or the device's absolute orientation). */
  heading_fixed: boolean;
  /** The angle the walk so far has been turned by since the start, degrees counter-clockwise. */
  frame_turned_deg: number;
  /** Walking-heading uncertainty (1σ), degrees. */
  heading_sd_deg: number;
  /** Step-length scale estimate (1 = the stride model's length). */
  scale: number;
  /** Vertical gyroscope bias estimate and its 1σ, deg/s. */
  bias_dps: number;
  bias_sd_dps: number;
  /** The learned model's relative speed bias on this walk and its 1σ (0 without a model). */
  speed_bias: number;
  speed_bias_sd: number;
  /** Learnt dominant direction (modulo 90°), degrees counter-clockwise from east, and its 1σ, or null. */
  dominant_deg: number | null;
  dominant_sd_deg: number | null;
  /** Whether the building's axis option was fused. */
  building_axis_fused: boolean;
  /** Magnetometer blocks fused, refused as disturbed, refused by the gate. */
  mag_updates: number;
  mag_disturbed_blocks: number;
  mag_gated: number;
  /** Learned-speed updates applied and windows skipped. */
  speed_updates: number;
  speed_skipped: number;
  /** Zero-angular-rate and drift-elimination updates, and straight-stretch steps seen. */
  zaru_updates: number;
  hde_updates: number;
  straight_steps: number;
}

/** A whole replay (`Replay.summary()`). */
export interface ReplaySummary {
  duration_s: number;
  start_t_s: number;
  end_t_s: number;
  steps: number;
  distance_m: number;
  final_x_m: number;
  final_y_m: number;
  final_heading_deg: number;
  rejected: number;
  /** Pauses in the samples longer than 1 s, not integrated across (positions in the method's frame; `Replay.gaps()` gives them on the drawn path). */
  gaps: TrajectoryGap[];
  /** Landmarks in the log. */
  landmarks: number;
  /** Where a log that ends badly stopped, or null. */
  truncated: string | null;
  /** Malformed lines skipped (option `skip_bad_lines`). */
  bad_lines: number;
  /** The first skipped line's error, or null. */
  first_bad_line: string | null;
}

/** Free device information stored in a recording's header (`Navigator.startRecording`). */
export type DeviceInfo = Record<string, unknown>;
"#;
