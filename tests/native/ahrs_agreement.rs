//! Our Madgwick filter against an independent implementation (the `ahrs` Python package) on a real
//! recording. The fixture holds ahrs's quaternions only (made by `scripts/ahrs_reference.py`);
//! the recording itself is read from `../shared/data`.
#![cfg(not(target_arch = "wasm32"))]
use crate::shared;

use inertial_nav::attitude::madgwick::{InitialAttitude, Madgwick, MadgwickSettings, MadgwickVariant};
use inertial_nav::attitude::AttitudeStepper;
use inertial_nav::io::{read_log, ReaderSettings};
use inertial_nav::nav::{HandheldPdr, HandheldSettings, Navigate};
use inertial_nav::sample::Sample;
use inertial_nav::sample::{MagSample, Recording};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use std::collections::BTreeMap;
use std::io::Read;

const FIXTURE: &str = "tests/fixtures/ahrs_madgwick_short_walk.csv.gz";

/// One reference run: β, the constant magnetometer reading of a MARG run, and the quaternion
/// (w, x, y, z, NWU) at each kept row index.
struct Run {
    beta: f64,
    mag_ut: Option<Vector3<f64>>,
    rows: Vec<(usize, [f64; 4])>,
}

/// The constant field of MARG runs, from the header line `# run NAME: updateMARG with constant mag X Y Z uT, ...`.
fn header_mag(text: &str, name: &str) -> Option<Vector3<f64>> {
    let line = text.lines().find(|l| l.starts_with(&format!("# run {name}: ")))?;
    let v: Vec<f64> = line.split("constant mag ").nth(1)?.split(" uT").next()?.split(' ').map(|x| x.parse().unwrap()).collect();
    Some(Vector3::new(v[0], v[1], v[2]))
}

fn read_fixture() -> BTreeMap<String, Run> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(FIXTURE);
    let mut text = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(path).unwrap()).read_to_string(&mut text).unwrap();
    let mut runs = BTreeMap::<String, Run>::new();
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        assert_eq!(f.len(), 7, "{line}");
        let num = |i: usize| f[i].parse::<f64>().unwrap();
        let run = runs.entry(f[0].to_string()).or_insert(Run { beta: num(1), mag_ut: header_mag(&text, f[0]), rows: Vec::new() });
        run.rows.push((f[2].parse().unwrap(), [num(3), num(4), num(5), num(6)]));
    }
    runs
}

/// Largest component difference, after choosing the sign of `b` closest to `a` (q and −q are the
/// same rotation).
fn max_component_diff(a: &UnitQuaternion<f64>, b: &[f64; 4]) -> f64 {
    let a = [a.w, a.i, a.j, a.k];
    let d = |s: f64| (0..4).map(|i| (a[i] - s * b[i]).abs()).fold(0.0, f64::max);
    d(1.0).min(d(-1.0))
}

#[test]
fn madgwick_matches_ahrs_on_the_short_walk() {
    let Some(d) = shared::shared_data() else { return };
    let rec = read_log(&std::fs::read(d.join("xio-gait/short_walk.csv")).unwrap(), &ReaderSettings::default()).unwrap();
    let gyro: Vec<_> = rec.samples.iter().filter_map(|s| if let Sample::Gyro(g) = s { Some(*g) } else { None }).collect();
    // Preconditions that make "gyro sample k" = "CSV row k" and keep ahrs's special cases out:
    // time never goes backwards (the reader's sort keeps row order), no all-zero gyroscope row
    // (ahrs skips the accelerometer correction there; we do not), no gap above max_dt_s (we
    // would not integrate it; ahrs would).
    assert!(gyro.windows(2).all(|w| w[1].t_s >= w[0].t_s));
    assert!(gyro.iter().all(|g| g.gyro_rps != nalgebra::Vector3::zeros()));
    let duplicates = gyro.windows(2).filter(|w| w[1].t_s == w[0].t_s).count() as u64;

    let runs = read_fixture();
    assert_eq!(runs.len(), 4, "runs in {FIXTURE}");
    assert_eq!(runs.values().filter(|r| r.mag_ut.is_some()).count(), 1, "one MARG run");
    for (name, run) in &runs {
        // MARG: the constant field is read just before each gyroscope sample, at its time.
        let rec = match run.mag_ut {
            None => rec.clone(),
            Some(mag_ut) => Recording {
                samples: rec
                    .samples
                    .iter()
                    .flat_map(|s| match s {
                        Sample::Gyro(g) => vec![Sample::Mag(MagSample { t_s: g.t_s, mag_ut }), *s],
                        _ => vec![*s],
                    })
                    .collect(),
                ..rec.clone()
            },
        };
        let settings = MadgwickSettings {
            beta: run.beta,
            variant: if run.mag_ut.is_some() { MadgwickVariant::Marg } else { MadgwickVariant::Imu },
            initial: InitialAttitude::Identity,
            ..Default::default()
        };
        assert_eq!(run.rows[0].0, 0, "{name}: the first row is the initial quaternion");
        let q0 = run.rows[0].1;
        let mut filter = Madgwick::new(settings);
        filter.set_quaternion_nwu(UnitQuaternion::new_normalize(Quaternion::new(q0[0], q0[1], q0[2], q0[3]))).unwrap();
        let mut stepper = AttitudeStepper::new(filter);
        // State after each gyroscope sample; the first one only starts the clock, so states[0] = q0.
        let mut states = Vec::with_capacity(gyro.len());
        for s in &rec.samples {
            let _ = stepper.push(s);
            if matches!(s, Sample::Gyro(_)) {
                states.push(stepper.filter().quaternion_nwu());
            }
        }
        assert_eq!(states.len(), gyro.len(), "{name}: one state per row");
        let c = stepper.counts();
        // A duplicated row repeats the time stamp of every stream: each of its samples is rejected
        // as a duplicate (inertial_nav::hygiene), the first reading of each kept.
        // The MARG runs' constant field, read at every gyroscope time, repeats them too.
        let streams = 2 + u64::from(run.mag_ut.is_some());
        assert_eq!((c.duplicate_time, c.gap, c.total()), (streams * duplicates, 0, streams * duplicates), "{name}: {c:?}");
        assert_eq!(stepper.updates() + duplicates, gyro.len() as u64 - 1, "{name}");
        assert_eq!(stepper.filter().diagnostics().mag_unusable, 0, "{name}");

        let (mut worst, mut at) = (0.0f64, 0usize);
        for (k, q_ref) in &run.rows {
            let e = max_component_diff(&states[*k], q_ref);
            if e > worst {
                (worst, at) = (e, *k);
            }
        }
        assert_eq!(run.rows.last().unwrap().0, gyro.len() - 1, "{name}: the last row is compared");
        println!("{name}: beta {} rad/s, {} rows compared, max |Δ component| = {worst:.3e} (row {at})", run.beta, run.rows.len());
        // The brief's requirement; both sides run the same equations in f64, so anything above
        // rounding noise means a different operation order, normalisation or dt handling.
        assert!(worst <= 1e-6, "{name}: max |Δ component| {worst:e} at row {at}");
    }
}

#[test]
fn pipeline_attitude_is_the_replayed_attitude_on_the_short_walk() {
    let Some(d) = shared::shared_data() else { return };
    let rec = read_log(&std::fs::read(d.join("xio-gait/short_walk.csv")).unwrap(), &ReaderSettings::default()).unwrap();
    let attitude = MadgwickSettings { variant: MadgwickVariant::Imu, ..Default::default() };
    // The pipeline's gate is off here: the stepper is plain Madgwick.
    let gating = inertial_nav::attitude::GatingSettings::disabled();
    let mut p = HandheldPdr::new(HandheldSettings { attitude, gating, ..Default::default() }).unwrap();
    let mut stepper = AttitudeStepper::new(Madgwick::new(attitude));
    for s in &rec.samples {
        let _ = p.push(s);
        let _ = stepper.push(s);
    }
    assert_eq!(stepper.filter().quaternion_nwu(), p.attitude().quaternion_nwu());
    assert_eq!(stepper.counts().total(), p.state().rejected);
}
