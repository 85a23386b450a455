//! The fused filter's covariance against its errors, with χ² bands: NEES over many synthetic
//! walks whose walker and building are drawn from the filter's own priors, where a consistent
//! filter's NEES is χ²-distributed with 2 degrees of freedom; `docs/claims.md`.
use inertial_nav::eval::landmarks::Protocol;
use inertial_nav::eval::report::{evaluate_recording_scored, Method, Scoring};
use inertial_nav::nav::{FusedSettings, NavSettings};
use inertial_nav::synthetic::{generate, SyntheticSettings};
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// Walks in the Monte Carlo run.
const RUNS: usize = 40;
/// The χ²(2·RUNS) = χ²(80) quantiles 0.5 % and 99.5 %: the sum of one landmark's NEES over the
/// runs falls between them in 99 % of Monte Carlo runs of a consistent filter.
const CHI2_80_LOW: f64 = 51.17;
const CHI2_80_HIGH: f64 = 116.32;

/// NEES at landmarks 4 (mid-walk) and 6 (the end) of `RUNS` synthetic walks (one value per walk
/// and landmark, so that the values summed are independent), on the filter's path and on its
/// smoothed walk: [path at 4, path at 6, smoothed at 4, smoothed at 6]. Protocol start-position
/// (the start given, the heading the filter's own, relative to the first landmark as the
/// evaluation scores it); start-pose turns the walk onto the true first bearing, which the
/// filter's covariance cannot know (measured there: mean NEES 0.87, about one degree of freedom
/// removed). Each walk:
/// its own seed and start heading, the walker's step length drawn from the filter's prior of the
/// step-length scale (the filter assumes 0.7 m with 1σ `scale.initial_sd`), and the building's
/// field turned by an angle drawn from the filter's prior of the indoor field's error
/// (`field_error.sd_deg`, constant over the walk as `field_error.length_m` says).
fn monte_carlo(settings: FusedSettings) -> [Vec<f64>; 4] {
    let method = Method { name: "fused", settings: NavSettings::Fused(settings), model: None };
    let mut rng = rand_pcg::Pcg64::seed_from_u64(33);
    let z = Normal::new(0.0, 1.0).unwrap();
    let mut nees = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    for run in 0..RUNS {
        let d = SyntheticSettings::default();
        let s = SyntheticSettings {
            seed: 1000 + run as u64,
            start_heading_deg: 360.0 * (run as f64 / RUNS as f64),
            step_length_m: 0.7 * (1.0 + settings.scale.initial_sd * z.sample(&mut rng)),
            field_offset_deg: settings.field_error.sd_deg * z.sample(&mut rng),
            step_length_sd: settings.scale.step_sd,
            step_heading_sd_deg: settings.heading.step_sd_deg,
            // The heading's random walk as the gyroscope's white noise: σ·√rate per sample.
            noise: [d.noise[0], settings.heading.random_walk_dps_sqrt_s.to_radians() * d.rate_hz.sqrt(), d.noise[2]],
            ..d
        };
        let w = generate(&s);
        for (k, scoring) in [Scoring::Path, Scoring::Smoothed].into_iter().enumerate() {
            let out = evaluate_recording_scored(&w.recording, std::slice::from_ref(&method), Protocol::StartPosition { declination_rad: 0.0 }, scoring).unwrap();
            let v = &out[0].nees;
            assert_eq!(v.len(), 5, "run {run}: a NEES at landmarks 2-6");
            nees[2 * k].push(v[2]);
            nees[2 * k + 1].push(v[4]);
        }
    }
    nees
}

/// The filter's covariance is consistent with its errors on walks drawn from its priors: the
/// summed NEES at each landmark within the χ²(80) 99 % band, on the path and the smoothed walk
/// (at the end they are one: the smoother's last state is the filter's). A covariance 20× too large (the old synthetic check passed with a mean NEES of 0.05)
/// or 3× too small falls outside it: the band of the mean is [1.28, 2.91].
#[test]
fn nees_over_synthetic_walks_drawn_from_the_priors_is_chi_squared() {
    let nees = monte_carlo(FusedSettings::default());
    for (name, v) in ["path, landmark 4", "path, landmark 6", "smoothed, landmark 4", "smoothed, landmark 6"].into_iter().zip(&nees) {
        let sum: f64 = v.iter().sum();
        println!("{name}: summed NEES {sum:.1} over {RUNS} walks (band {CHI2_80_LOW}-{CHI2_80_HIGH}), mean {:.2}", sum / RUNS as f64);
        assert!((CHI2_80_LOW..=CHI2_80_HIGH).contains(&sum), "{name}: summed NEES {sum:.1} outside the χ²(80) 99 % band: {v:.2?}");
    }
}
