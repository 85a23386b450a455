//! Criterion micro-benchmarks of the core stages, natively: one Madgwick MARG update, one step
//! detector update, one model window, and the whole handheld pipeline per sample.
//! `cargo bench --manifest-path bench/Cargo.toml`
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use inertial_nav::attitude::madgwick::{InitialAttitude, Madgwick, MadgwickSettings};
use inertial_nav::model::learned_model::LearnedModel;
use inertial_nav::nav::{NavSettings, Navigate, Navigator};
use inertial_nav::sample::{AccelSample, GyroSample, Sample};
use inertial_nav::steps::{StepDetector, StepDetectorSettings};
use nalgebra::Vector3;

fn stages(c: &mut Criterion) {
    let settings = MadgwickSettings { beta: 0.1, initial: InitialAttitude::Identity, ..Default::default() };
    let mut f = Madgwick::new(settings);
    let (g, a, m) = (Vector3::new(0.01, -0.02, 0.3), Vector3::new(0.3, 0.2, 9.7), Vector3::new(20.0, 1.0, -40.0));
    c.bench_function("madgwick_marg_update", |b| b.iter(|| f.update(black_box(&g), black_box(&a), Some(black_box(&m)), 0.01)));

    let mut d = StepDetector::new(StepDetectorSettings::default());
    let mut t = 0.0;
    c.bench_function("step_detector_update", |b| b.iter(|| {
        t += 0.01;
        d.update(t, black_box(9.81 + 2.0 * (11.3 * t).sin()))
    }));

    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let model = LearnedModel::load(&std::fs::read(root.join("models/dl-velocity.safetensors")).unwrap(), &std::fs::read_to_string(root.join("models/dl-velocity.json")).unwrap()).unwrap();
    let window: Vec<f32> = (0..1200).map(|i| ((i * 7919 % 1000) as f32 / 500.0) - 1.0).collect();
    let mut out = vec![0f32; model.network().n_out()];
    c.bench_function("model_window_dl_velocity", |b| b.iter(|| model.network().run_into(black_box(&window), &mut out)));

    let mut nav = Navigator::new(&NavSettings::default()).unwrap();
    let mut k = 0u64;
    c.bench_function("pdr_per_sample_pair", |b| b.iter(|| {
        k += 1;
        let t = k as f64 * 0.01;
        let _ = nav.push(&Sample::Accel(AccelSample { t_s: t, accel_mps2: Vector3::new(0.1, 5.6 + 2.5 * (11.3 * t).sin(), 8.0) }));
        nav.push(&Sample::Gyro(GyroSample { t_s: t, gyro_rps: Vector3::new(0.01, 0.02, 0.03) }))
    }));
}

criterion_group!(benches, stages);
criterion_main!(benches);
