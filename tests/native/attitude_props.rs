//! Property tests of the attitude filter and its stepper on arbitrary, hostile input: NaN and
//! infinite components, zero, negative and multi-second intervals, all-zero sensors, huge values.
//! Invariants: the state stays a unit quaternion, every rejection is counted under its reason,
//! and a rejected update leaves the state bit for bit as it was.
#![cfg(not(target_arch = "wasm32"))]

use inertial_nav::attitude::madgwick::{
    InitialAttitude, Madgwick, MadgwickDiagnostics, MadgwickSettings, MadgwickVariant, UpdateRejected,
};
use inertial_nav::attitude::stepper::AttitudeStepper;
use inertial_nav::hygiene::{Rejection, RejectionCounts};
use inertial_nav::sample::{AccelSample, GyroSample, MagSample, Sample};
use nalgebra::Vector3;
use proptest::prelude::*;

/// One component: mostly plausible sensor values, often a hostile special value.
fn component() -> impl Strategy<Value = f64> {
    prop_oneof![
        6 => -60.0..60.0f64,
        1 => Just(0.0),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
        1 => prop_oneof![Just(f64::MAX), Just(-f64::MAX), Just(1e300), Just(-1e200), Just(1e-300), Just(5e-324)],
        1 => any::<f64>(),
    ]
}

fn vector() -> impl Strategy<Value = Vector3<f64>> {
    prop_oneof![
        1 => Just(Vector3::zeros()),
        6 => (component(), component(), component()).prop_map(|(x, y, z)| Vector3::new(x, y, z)),
    ]
}

fn dt_s() -> impl Strategy<Value = f64> {
    prop_oneof![
        8 => 1e-4..0.05f64,
        1 => Just(0.0),
        1 => -1.0..0.0f64,
        1 => 0.5..5.0f64, // jumps of seconds, either side of max_dt_s = 1 s
        1 => prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(1e300), Just(5e-324)],
    ]
}

fn time_step_s() -> impl Strategy<Value = f64> {
    prop_oneof![6 => 0.0..0.03f64, 1 => Just(0.0), 1 => -0.02..0.0f64, 1 => 1.0..3.0f64]
}

fn settings() -> impl Strategy<Value = MadgwickSettings> {
    (0.0..2.0f64, any::<bool>(), any::<bool>()).prop_map(|(beta, marg, identity)| MadgwickSettings {
        beta,
        variant: if marg { MadgwickVariant::Marg } else { MadgwickVariant::Imu },
        initial: if identity { InitialAttitude::Identity } else { InitialAttitude::Sensors },
        ..Default::default()
    })
}

type Input = (Vector3<f64>, Vector3<f64>, Option<Vector3<f64>>, f64);

fn input() -> impl Strategy<Value = Input> {
    (vector(), vector(), proptest::option::of(vector()), dt_s())
}

fn state_bits(f: &Madgwick) -> ([u64; 4], bool) {
    let q = f.quaternion_nwu();
    ([q.w.to_bits(), q.i.to_bits(), q.j.to_bits(), q.k.to_bits()], f.is_initialised())
}

fn rejected(d: &MadgwickDiagnostics) -> u64 {
    d.rejected_non_finite + d.rejected_dt + d.rejected_overflow
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 512, ..ProptestConfig::default() })]

    #[test]
    fn madgwick_update_invariants(s in settings(), inputs in proptest::collection::vec(input(), 1..200)) {
        let mut f = Madgwick::new(s);
        for (n, (gyro, accel, mag, dt)) in inputs.iter().enumerate() {
            let before = state_bits(&f);
            let d0 = *f.diagnostics();
            let r = f.update(gyro, accel, mag.as_ref(), *dt);
            let d1 = *f.diagnostics();
            let finite = |v: &Vector3<f64>| v.iter().all(|x| x.is_finite());
            let all_finite = finite(gyro) && finite(accel) && mag.as_ref().is_none_or(finite) && dt.is_finite();
            // The reason is the one the inputs call for, in this order of precedence.
            match r {
                Err(UpdateRejected::NonFinite) => prop_assert!(!all_finite),
                Err(UpdateRejected::Dt) => prop_assert!(all_finite && (*dt <= 0.0 || *dt > s.max_dt_s)),
                // Only absurd rates overflow: with |q| = 1, β ≤ 2 and dt ≤ 1 s, q + q̇·dt leaves
                // f64's range (~1.8e308) only for rates of order 1e307 rad/s.
                Err(UpdateRejected::Overflow) => prop_assert!(all_finite && gyro.amax() > 1e300),
                Ok(()) => prop_assert!(all_finite && *dt > 0.0 && *dt <= s.max_dt_s),
            }
            // Exactly one counter moved, the right one.
            let expect = |c: u64, k: UpdateRejected| c + u64::from(r == Err(k));
            prop_assert_eq!(d1.rejected_non_finite, expect(d0.rejected_non_finite, UpdateRejected::NonFinite));
            prop_assert_eq!(d1.rejected_dt, expect(d0.rejected_dt, UpdateRejected::Dt));
            prop_assert_eq!(d1.rejected_overflow, expect(d0.rejected_overflow, UpdateRejected::Overflow));
            prop_assert_eq!(d1.updates, d0.updates + u64::from(r.is_ok()));
            if r.is_err() {
                prop_assert_eq!(state_bits(&f), before, "rejected update {} changed the state", n);
                prop_assert_eq!(d1.gyro_only, d0.gyro_only);
                prop_assert_eq!(d1.mag_unusable, d0.mag_unusable);
            } else {
                prop_assert_eq!(d1.gyro_only, d0.gyro_only + u64::from(*accel == Vector3::zeros()));
            }
            let q = f.quaternion_nwu();
            prop_assert!((q.quaternion().norm() - 1.0).abs() < 1e-9, "|q| = {} after update {}: {:?}", q.quaternion().norm(), n, r);
        }
        let d = f.diagnostics();
        prop_assert_eq!(d.updates + rejected(d), inputs.len() as u64);
    }

    #[test]
    fn stepper_invariants(s in settings(), events in proptest::collection::vec((0u8..3, time_step_s(), prop_oneof![9 => Just(false), 1 => Just(true)], vector()), 1..300)) {
        // Time: a random walk with backward steps, repeats and jumps; sometimes NaN.
        let mut stepper = AttitudeStepper::new(Madgwick::new(s));
        let mut t = 0.0;
        for (kind, step, nan_time, v) in &events {
            t += step;
            let ts = if *nan_time { f64::NAN } else { t };
            let sample = match kind {
                0 => Sample::Accel(AccelSample { t_s: ts, accel_mps2: *v }),
                1 => Sample::Gyro(GyroSample { t_s: ts, gyro_rps: *v }),
                _ => Sample::Mag(MagSample { t_s: ts, mag_ut: *v }),
            };
            let before = state_bits(stepper.filter());
            let (c0, u0) = (*stepper.counts(), stepper.updates());
            let r = stepper.push(&sample);
            let (c1, u1) = (*stepper.counts(), stepper.updates());
            match r {
                Ok(u) => {
                    prop_assert_eq!(c1.total(), c0.total());
                    prop_assert_eq!(u1, u0 + u64::from(u.is_some()));
                    if u.is_none() {
                        prop_assert_eq!(state_bits(stepper.filter()), before);
                    }
                }
                Err(e) => {
                    prop_assert_eq!(c1.total(), c0.total() + 1);
                    let counter = |c: &RejectionCounts| match e.reason {
                        Rejection::NonFinite => c.non_finite,
                        Rejection::TimeBackwards => c.time_backwards,
                        Rejection::DuplicateTime => c.duplicate_time,
                        Rejection::Gap => c.gap,
                        Rejection::Magnitude => c.magnitude,
                        Rejection::Unpaired => c.unpaired,
                        Rejection::Overflow => c.overflow,
                    };
                    prop_assert_eq!(counter(&c1), counter(&c0) + 1);
                    prop_assert_eq!(u1, u0);
                    prop_assert_eq!(state_bits(stepper.filter()), before);
                }
            }
            let q = stepper.filter().quaternion_nwu();
            prop_assert!((q.quaternion().norm() - 1.0).abs() < 1e-9);
        }
        prop_assert_eq!(stepper.updates(), stepper.filter().diagnostics().updates);
    }
}
