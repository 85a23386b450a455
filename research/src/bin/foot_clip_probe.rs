//! How well the gyroscope rebuilding (`signal::desaturate`) restores clipped rates, measured on
//! real swings: each log's rates are clipped at `LEVEL` rad/s (default 6) and rebuilt, and the
//! rebuilt rates are compared with the recorded ones where the recording was above the level
//! (samples the sensor itself clipped are left out). Prints per log: clipped samples, RMS
//! error of the clipped rates as measured and as rebuilt (rad/s), and the angle lost per run
//! (median, p90, degrees). `cargo run --release -p inertial-nav-research --bin foot_clip_probe -- FILE...`
use inertial_nav::eval::foot_trials::read_foot_log;
use inertial_nav::io::ReaderSettings;
use inertial_nav::sample::Sample;
use inertial_nav::signal::desaturate::{GyroDesaturator, ImuSample};
use nalgebra::Vector3;

fn main() {
    let level: f64 = std::env::var("LEVEL").ok().and_then(|v| v.parse().ok()).unwrap_or(6.0);
    for path in std::env::args().skip(1) {
        let (rec, _) = read_foot_log(std::path::Path::new(&path), &ReaderSettings::default()).expect("read");
        let sensor_range = rec.kind.gyro_range_rps().unwrap_or(f64::INFINITY) * 0.985;
        let gyro: Vec<(f64, Vector3<f64>)> = rec.samples.iter().filter_map(|s| if let Sample::Gyro(g) = s { Some((g.t_s, g.gyro_rps)) } else { None }).collect();
        let mut d = GyroDesaturator::new(level);
        let mut out = Vec::with_capacity(gyro.len());
        let mut prev_t = gyro.first().map_or(0.0, |g| g.0);
        for &(t, w) in &gyro {
            let clipped = w.map(|x| x.clamp(-level, level));
            let n = d.push(ImuSample { t_s: t, accel_mps2: Vector3::zeros(), gyro_rps: clipped, dt_s: t - prev_t });
            prev_t = t;
            for k in 0..n {
                out.push(d.ready(k));
            }
        }
        let (mut n, mut e_clip, mut e_rebuilt) = (0usize, 0.0, 0.0);
        let (mut runs_clip, mut runs_rebuilt) = (Vec::new(), Vec::new());
        let (mut lost_c, mut lost_r, mut in_run) = (0.0, 0.0, false);
        for (o, &(_, w)) in out.iter().zip(&gyro) {
            let mut any = false;
            for a in 0..3 {
                if w[a].abs() > level && w[a].abs() < sensor_range {
                    let c = w[a].clamp(-level, level);
                    e_clip += (w[a] - c).powi(2);
                    e_rebuilt += (w[a] - o.gyro_rps[a]).powi(2);
                    lost_c += (w[a] - c).abs() * o.dt_s;
                    lost_r += (w[a] - o.gyro_rps[a]) * w[a].signum() * o.dt_s;
                    n += 1;
                    any = true;
                }
            }
            if in_run && !any {
                runs_clip.push(lost_c.to_degrees());
                runs_rebuilt.push(lost_r.to_degrees());
                lost_c = 0.0;
                lost_r = 0.0;
            }
            in_run = any;
        }
        let q = |v: &mut Vec<f64>, p: f64| {
            v.sort_by(f64::total_cmp);
            if v.is_empty() { f64::NAN } else { v[((v.len() - 1) as f64 * p).round() as usize] }
        };
        let rms = |e: f64| (e / n.max(1) as f64).sqrt();
        println!(
            "{}: {n} clipped rates in {} runs; RMS clipped {:.3}, rebuilt {:.3} rad/s; angle lost per run clipped p50 {:.2}° p90 {:.2}°, rebuilt p50 {:+.2}° p90 {:+.2}°",
            path.rsplit('/').next().unwrap_or(&path),
            runs_clip.len(),
            rms(e_clip),
            rms(e_rebuilt),
            q(&mut runs_clip.clone(), 0.5),
            q(&mut runs_clip, 0.9),
            q(&mut runs_rebuilt.clone(), 0.5),
            q(&mut runs_rebuilt, 0.9)
        );
    }
}
