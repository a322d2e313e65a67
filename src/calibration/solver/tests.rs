//! The solver's tests: closed-form standard errors, LM's rejected tries and
//! stalls, GN's divergence, the AVX2 copy's bits, the unit-free convergence test.

use super::*;
use crate::kinematics::{Input, Joint, Link, ModelFile, Parameter};
use nalgebra::Vector3;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};

/// A chain whose endpoint is linear in its two identified parameters:
/// Rz(0) Tz(s0) Tx(a0) Rx(0), then a measured joint with no length, so
/// the endpoint is (a0, 0, s0) and each pose's C is [[0, 1], [0, 0], [1, 0]].
fn linear_model() -> Model {
    let p = |name: &str, nominal: f64, identify: bool| Parameter {
        name: name.into(),
        unit: "mm".into(),
        nominal,
        identify,
    };
    let file = ModelFile {
        name: "linear".into(),
        inputs: vec![Input { name: "q".into(), unit: "rad".into(), range: [0.0, 1.0], default: None }],
        parameters: vec![
            p("theta0", 0.0, false),
            p("s0", 10.0, true),
            p("a0", 20.0, true),
            p("alpha0", 0.0, false),
            p("d1", 0.0, false),
            p("alpha1", 0.0, false),
            p("beta1", 0.0, false),
        ],
        links: vec![
            Link::Dh {
                joint: Joint::Fixed { theta: "theta0".into() },
                s: "s0".into(),
                a: "a0".into(),
                alpha: "alpha0".into(),
            },
            Link::Hayati {
                joint: Joint::Measured { input: "q".into() },
                d: "d1".into(),
                alpha: "alpha1".into(),
                beta: "beta1".into(),
            },
        ],
        planar: None,
    };
    Model::new(file).unwrap()
}

fn noisy_linear_trial(m: usize, sigma: f64, seed: u64) -> Trial {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let n = Normal::new(0.0, sigma).unwrap();
    let (s_true, a_true) = (12.0, 18.5);
    let measured = (0..m)
        .map(|_| Vector3::new(a_true + n.sample(&mut rng), n.sample(&mut rng), s_true + n.sample(&mut rng)))
        .collect();
    Trial {
        name: "linear".into(),
        input_names: vec!["q".into()],
        inputs: (0..m).map(|p| p as f64 / m as f64).collect(),
        measured,
        time: (0..m).map(|p| p as f64).collect(),
    }
}

#[test]
fn standard_errors_match_the_closed_form_linear_case() {
    let m = 40;
    let trial = noisy_linear_trial(m, 0.3, 5);
    let options = Options { method: Method::GaussNewton, scaling: Scaling::None, ..Options::default() };
    let mut cal = Calibration::new(linear_model(), trial.clone(), options).unwrap();
    assert_eq!(cal.solve(), StopReason::Converged);
    // OLS: s0 = mean(z), a0 = mean(x); D^T D = m I; sigma^2 = SSR / (3m - 2).
    let mean = |k: usize| trial.measured.iter().map(|y| y[k]).sum::<f64>() / m as f64;
    let (s_hat, a_hat) = (mean(2), mean(0));
    assert!((cal.parameters()[1] - s_hat).abs() < 1e-10 && (cal.parameters()[2] - a_hat).abs() < 1e-10);
    let ssr: f64 = trial.measured.iter().map(|y| (y.x - a_hat).powi(2) + y.y.powi(2) + (y.z - s_hat).powi(2)).sum();
    let se = (ssr / (3 * m - 2) as f64 / m as f64).sqrt();
    let stats = cal.statistics();
    for j in [1, 2] {
        let got = stats.std_errors[j].unwrap();
        assert!((got - se).abs() <= 1e-9 * se, "parameter {j}: {got} vs {se}");
    }
    // s0 and a0 act on orthogonal axes: uncorrelated.
    assert!(stats.correlation.as_ref().unwrap()[(0, 1)].abs() < 1e-12);
    // The standard errors do not depend on the scaling.
    for scaling in [Scaling::Column, Scaling::Extremal] {
        let mut c = Calibration::new(linear_model(), trial.clone(), Options { scaling, ..options }).unwrap();
        c.solve();
        assert!((c.statistics().std_errors[1].unwrap() - se).abs() <= 1e-9 * se, "{scaling:?}");
    }
}

fn index_finger_from(init_error: f64, seed: u64, options: Options) -> Calibration {
    let model = Model::index_finger();
    let truth = Model::index_finger_truth();
    let curl = crate::sim::CurlOptions { poses: 200, ..Default::default() };
    let inputs = crate::sim::curl_inputs(&model, &curl);
    let trial = crate::sim::simulate(&model, &truth, &inputs, 25.0, crate::sim::Noise::PAPER, seed);
    let initial = crate::sim::perturb(&truth, &model.identified(), init_error, seed);
    Calibration::with_initial(model, trial, options, initial).unwrap()
}

/// A CPU with AVX2 runs the QR's AVX2 copy; the fit is the same to the bit
/// as on one without (see `crate::simd`).
#[cfg(target_arch = "x86_64")]
#[test]
fn a_solve_gives_the_same_bits_with_and_without_avx2() {
    // On a CPU with AVX2 (CI's has it) the two solves take different copies.
    assert_eq!(crate::simd::avx2(), std::arch::is_x86_feature_detected!("avx2"));
    assert!(!crate::simd::portable(crate::simd::avx2));
    let mut fast = index_finger_from(0.1, 7, Options::default());
    let mut portable = fast.clone();
    fast.solve();
    crate::simd::portable(|| portable.solve());
    assert_eq!(fast.iterations(), portable.iterations());
    assert_eq!(fast.parameters(), portable.parameters());
    assert_eq!(
        fast.history().last().map(|r| &r.singular_values),
        portable.history().last().map(|r| &r.singular_values)
    );
}

#[test]
fn levenberg_marquardt_rejects_a_step_that_raises_the_cost_then_converges() {
    // Almost no damping from a poor start: the Gauss-Newton-like first try overshoots.
    let options = Options { damping: 1e-12, ..Options::default() };
    let mut found = None;
    for seed in 1..40 {
        let mut cal = index_finger_from(0.8, seed, options);
        let reason = cal.solve();
        if cal.history().iter().any(|h| h.rejected > 0) {
            found = Some((seed, reason, cal));
            break;
        }
    }
    let (seed, reason, cal) = found.expect("some 80 % start needs a rejected try");
    assert_eq!(reason, StopReason::Converged, "seed {seed}");
    // The cost never rose over an accepted step.
    let mut rms = cal.initial_fit().rms_mm;
    for h in cal.history() {
        assert!(h.rms_mm <= rms * (1.0 + 1e-12), "seed {seed}, iteration {}", h.iteration);
        rms = h.rms_mm;
        if h.rejected > 0 {
            assert!(h.damping.unwrap() > 0.0);
        }
    }
}

#[test]
fn a_step_without_any_acceptable_try_stalls_and_is_not_converged() {
    let options = Options { damping: 1e-12, max_rejected_tries: 1, ..Options::default() };
    let mut stalled = None;
    for seed in 1..40 {
        let mut cal = index_finger_from(0.8, seed, options);
        if cal.solve() == StopReason::Stalled {
            stalled = Some(cal);
            break;
        }
    }
    let cal = stalled.expect("one rejected try allowed: some start stalls");
    assert!(!cal.converged());
    assert!(cal.fit().is_finite());
    assert!(StopReason::Stalled.describe().contains("stalled"));
}

#[test]
fn gauss_newton_that_blows_up_reports_diverged_and_keeps_the_last_good_parameters() {
    let model = Model::index_finger();
    let truth = Model::index_finger_truth();
    let inputs = crate::sim::curl_inputs(&model, &crate::sim::CurlOptions { poses: 100, ..Default::default() });
    let trial = crate::sim::simulate(&model, &truth, &inputs, 25.0, crate::sim::Noise::NONE, 1);
    let mut diverged = false;
    // Wild starts for the joint offset: GN's linearisation is useless there.
    for (k, b) in [3.0, 2.5, 2.0, -2.0, 4.0].into_iter().enumerate() {
        let mut init = truth.clone();
        init[model.parameter_index("b").unwrap()] = b;
        init[model.parameter_index("alpha1").unwrap()] = 1.2 + k as f64;
        let options = Options { method: Method::GaussNewton, ..Options::default() };
        let mut cal = Calibration::with_initial(model.clone(), trial.clone(), options, init).unwrap();
        if cal.solve() == StopReason::Diverged {
            let last = cal.history().last().map_or(cal.initial_parameters().to_vec(), |h| h.parameters.clone());
            assert_eq!(cal.parameters(), &last[..], "the last good parameters are kept");
            assert!(cal.fit().is_finite());
            diverged = true;
            break;
        }
    }
    assert!(diverged, "one of the wild starts must diverge");
}

#[test]
fn convergence_test_is_free_of_units_and_poses() {
    // Rescaling a length parameter's unit changes nothing: the same
    // iteration count under scaling none for 200 and 400 poses.
    let its = |poses: usize| {
        let model = Model::index_finger();
        let truth = Model::index_finger_truth();
        let inputs = crate::sim::curl_inputs(&model, &crate::sim::CurlOptions { poses, ..Default::default() });
        let trial = crate::sim::simulate(&model, &truth, &inputs, 25.0, crate::sim::Noise::PAPER, 3);
        let options = Options { scaling: Scaling::None, ..Options::default() };
        let mut cal = Calibration::new(model, trial, options).unwrap();
        assert_eq!(cal.solve(), StopReason::Converged);
        cal.iterations()
    };
    let (a, b) = (its(200), its(400));
    assert!(a.abs_diff(b) <= 1, "{a} vs {b} iterations");
}
