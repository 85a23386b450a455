//! `inav attitude`: the Madgwick filter alone over a log, as CSV quaternions or a summary.
use crate::args::RateArg;
use clap::{Args, ValueEnum};
use inertial_nav::attitude::madgwick::{forward_heading_rad, InitialAttitude, MadgwickSettings, MadgwickVariant};
use inertial_nav::attitude::AttitudeReplay;
use crate::load::load;
use nalgebra::UnitQuaternion;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `inav attitude`.
#[derive(Args)]
pub struct AttitudeArgs {
    /// Log file (GetSensorData .txt/.txt.gz, or x-io CSV).
    file: PathBuf,
    /// Filter gain β, rad/s (default: the library's, 0.1).
    #[arg(long, value_name = "B")]
    beta: Option<f64>,
    /// Initial attitude: identity, or from the first accelerometer (and magnetometer) sample.
    #[arg(long, value_enum, default_value_t = Init::Sensors)]
    init: Init,
    /// Sensors used: imu (accelerometer + gyroscope) or marg (+ magnetometer).
    #[arg(long, value_enum, default_value_t = Variant::Marg)]
    variant: Variant,
    /// `--rate`.
    #[command(flatten)]
    rate: RateArg,
    /// Frame of the printed attitude: enu (device → east-north-up) or nwu (Madgwick's raw frame).
    #[arg(long, value_enum, default_value_t = Frame::Enu)]
    frame: Frame,
    /// Print `t,qw,qx,qy,qz` for every filter update instead of a summary.
    #[arg(long)]
    csv: bool,
    /// Print the summary as one JSON object (as `replay`, `foot`, `steps` do).
    #[arg(long, conflicts_with = "csv")]
    json: bool,
}

// The value enums' variants have no doc comments: clap would print them as per-value help and
// change the `--help` layout.

/// `--init`: `identity` or `sensors` (from the first accelerometer and magnetometer samples).
#[derive(Clone, Copy, ValueEnum)]
enum Init {
    Identity,
    Sensors,
}

/// `--variant`: `imu` (accelerometer + gyroscope) or `marg` (+ magnetometer).
#[derive(Clone, Copy, ValueEnum)]
enum Variant {
    Imu,
    Marg,
}

/// `--frame`: `enu` (device → east-north-up) or `nwu` (Madgwick's raw frame).
#[derive(Clone, Copy, ValueEnum)]
enum Frame {
    Enu,
    Nwu,
}

/// Runs the command.
pub fn run(args: AttitudeArgs) -> Result<(), String> {
    let rec = load(&args.file, args.rate.hz).map_err(|e| e.to_string())?;
    let mut settings = MadgwickSettings {
        variant: match args.variant {
            Variant::Imu => MadgwickVariant::Imu,
            Variant::Marg => MadgwickVariant::Marg,
        },
        initial: match args.init {
            Init::Identity => InitialAttitude::Identity,
            Init::Sensors => InitialAttitude::Sensors,
        },
        ..Default::default()
    };
    if let Some(b) = args.beta {
        if !(b.is_finite() && b >= 0.0) {
            return Err(format!("--beta {b}: must be a finite number ≥ 0"));
        }
        settings.beta = b;
    }
    let pick = |enu: UnitQuaternion<f64>, nwu: UnitQuaternion<f64>| match args.frame {
        Frame::Enu => enu,
        Frame::Nwu => nwu,
    };
    let mut replay = AttitudeReplay::new(&rec, settings);
    if args.csv {
        let out = std::io::stdout();
        let mut out = std::io::BufWriter::new(out.lock());
        let mut write = || -> std::io::Result<()> {
            writeln!(out, "t,qw,qx,qy,qz")?;
            for u in replay.by_ref().flatten() {
                let q = pick(u.device_to_enu, u.device_to_nwu);
                writeln!(out, "{},{},{},{},{}", u.t_s, q.w, q.i, q.j, q.k)?;
            }
            out.flush()
        };
        return match write() {
            // `inav attitude --csv | head` is fine.
            Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
            r => r.map_err(|e| format!("stdout: {e}")),
        };
    }
    replay.by_ref().for_each(drop);
    let stepper = replay.stepper();
    let c = stepper.counts();
    let f = stepper.filter();
    let d = f.diagnostics();
    let (t0, t1) = rec.time_span_s().unwrap_or((0.0, 0.0));
    let q = pick(f.device_to_enu(), f.quaternion_nwu());
    let (roll, pitch, yaw) = q.euler_angles();
    let frame = match args.frame {
        Frame::Enu => "ENU",
        Frame::Nwu => "NWU",
    };
    if args.json {
        #[derive(serde::Serialize)]
        struct Summary<'a> {
            duration_s: f64,
            updates: u64,
            rejected: u64,
            rejections: inertial_nav::hygiene::RejectionCounts,
            gyro_only: u64,
            mag_unusable: Option<u64>,
            frame: &'a str,
            quaternion: [f64; 4],
            roll_deg: f64,
            pitch_deg: f64,
            yaw_deg: f64,
            heading_deg: f64,
        }
        let s = Summary {
            duration_s: t1 - t0,
            updates: stepper.updates(),
            rejected: c.total(),
            rejections: *c,
            gyro_only: d.gyro_only,
            mag_unusable: (settings.variant == MadgwickVariant::Marg).then_some(d.mag_unusable),
            frame: if frame == "ENU" { "enu" } else { "nwu" },
            quaternion: [q.w, q.i, q.j, q.k],
            roll_deg: roll.to_degrees(),
            pitch_deg: pitch.to_degrees(),
            yaw_deg: yaw.to_degrees(),
            heading_deg: forward_heading_rad(&f.device_to_enu()).to_degrees(),
        };
        println!("{}", crate::output::json(&s)?);
        return Ok(());
    }
    println!("duration   {:.3} s", t1 - t0);
    println!("updates    {}", stepper.updates());
    // Magnitude rejections are listed only when there are some (the line's format is older).
    let magnitude = if c.magnitude > 0 { format!(", magnitude {}", c.magnitude) } else { String::new() };
    println!(
        "rejected   {} (non-finite {}, time backwards {}, duplicate time {}, gap {}, overflow {}{magnitude})",
        c.total(),
        c.non_finite,
        c.time_backwards,
        c.duplicate_time,
        c.gap,
        c.overflow
    );
    println!("gyro only  {} updates without a usable accelerometer", d.gyro_only);
    if settings.variant == MadgwickVariant::Marg {
        println!("no mag     {} MARG updates without a usable magnetometer (IMU update instead)", d.mag_unusable);
    }
    println!(
        "final      roll {:.2}°, pitch {:.2}°, yaw {:.2}° (device → {frame}, x-y-z Euler angles)",
        roll.to_degrees(),
        pitch.to_degrees(),
        yaw.to_degrees()
    );
    println!("quaternion w {:.9} x {:.9} y {:.9} z {:.9} ({frame})", q.w, q.i, q.j, q.k);
    println!(
        "heading    {:.2}° (forward direction y − z, counter-clockwise from east)",
        forward_heading_rad(&f.device_to_enu()).to_degrees()
    );
    Ok(())
}
