//! The paper's results, reproduced on a simulated 500-pose curl trial:
//! rank 9 of 12 (Table 2), elimination order m, a0, alpha0 (Table 3), the
//! conditioning before and after scaling, and convergence (Table 4).

use crate::common;

use fingercal::calibration::{analyze, Calibration, Method, Options, ReductionRule, Scaling, StopReason};
use fingercal::kinematics::Model;
use fingercal::sim::Noise;

#[test]
fn rank_nine_of_twelve_with_three_zero_singular_values() {
    let model = Model::index_finger();
    let trial = common::curl_trial(Noise::PAPER, 1);
    let a = analyze(&model, &model.nominal(), &trial, ReductionRule::Subset);
    assert_eq!(a.full_parameters.len(), 12);
    assert_eq!(a.full.rank, 9, "singular values {:?}", a.full.singular_values);
    let s = &a.full.singular_values;
    let s1 = s[0];
    for (k, &sk) in s.iter().enumerate().skip(9) {
        assert!(sk < 1e-12 * s1, "sigma_{} = {sk} is not numerically zero", k + 1);
    }
    assert!(s[8] > 1e-6 * s1, "sigma_9 = {} should be clearly non-zero", s[8]);
    // The base reading is zero in a planar trial, so m's column is exactly zero.
    assert_eq!(s[11], 0.0);
}

#[test]
fn elimination_order_is_m_a0_alpha0() {
    let model = Model::index_finger();
    for seed in [1, 2, 3] {
        let trial = common::curl_trial(Noise::PAPER, seed);
        let a = analyze(&model, &model.nominal(), &trial, ReductionRule::Subset);
        let removed: Vec<&str> = a.reduction.steps.iter().map(|s| s.removed.as_str()).collect();
        assert_eq!(removed, ["m", "a0", "alpha0"], "seed {seed}");
        let left: Vec<usize> = a.reduction.steps.iter().map(|s| s.parameters_left).collect();
        assert_eq!(left, [11, 10, 9]);
        // Rank deficient until the last removal (the paper's huge kappas).
        assert!(a.reduction.steps[0].condition_number.is_none());
        assert!(a.reduction.steps[1].condition_number.is_none());
        assert!(a.reduction.steps[2].condition_number.is_some());
        assert_eq!(
            common::names(&model, &a.reduction.remaining),
            ["theta0", "alpha1", "s0", "s1", "a1", "d2", "d3", "d4", "b"],
            "the optimized model of Table 1"
        );
    }
}

#[test]
fn conditioning_unscaled_in_1e3_decade_and_scaled_below_100() {
    let model = Model::index_finger();
    let trial = common::curl_trial(Noise::PAPER, 1);
    let a = analyze(&model, &model.nominal(), &trial, ReductionRule::Subset);
    let unscaled = a.reduced_unscaled.condition_number.expect("full rank after reduction");
    let scaled = a.reduced_scaled.condition_number.expect("full rank after reduction");
    assert!((1e3..1e4).contains(&unscaled), "unscaled kappa {unscaled} (paper 2.86e3)");
    assert!(scaled < 100.0, "scaled kappa {scaled} (paper 19.3)");
    assert!(scaled < unscaled / 10.0, "scaling must improve conditioning a lot");
    // Fig. 7: more poses never make the identification ill-posed, and O1 settles.
    let last = a.by_pose_count.last().unwrap();
    assert_eq!(last.poses, 500);
    assert!(a.by_pose_count.iter().all(|p| p.condition_number.is_some()));
    assert!(last.observability_index.unwrap() > 0.0);
}

fn table4_start(noise: Noise, method: Method) -> Calibration {
    let model = Model::index_finger();
    let trial = common::curl_trial(noise, 1);
    let options = Options { method, ..Options::default() };
    Calibration::new(model, trial, options).unwrap()
}

#[test]
fn converges_from_table4_within_20_iterations() {
    for method in [Method::GaussNewton, Method::LevenbergMarquardt] {
        let mut cal = table4_start(Noise::PAPER, method);
        assert_eq!(cal.solve(), StopReason::Converged, "{method:?}");
        assert!(cal.iterations() <= 20, "{method:?}: {} iterations", cal.iterations());
        assert!(cal.fit().rms_mm < cal.initial_fit().rms_mm / 5.0);
    }
}

#[test]
fn noise_free_recovers_the_truth() {
    for method in [Method::GaussNewton, Method::LevenbergMarquardt] {
        let mut cal = table4_start(Noise::NONE, method);
        assert_eq!(cal.solve(), StopReason::Converged);
        let truth = Model::index_finger_truth();
        for &j in cal.identified() {
            let (got, want) = (cal.parameters()[j], truth[j]);
            assert!((got - want).abs() <= 1e-6 * want.abs().max(1.0), "{method:?} param {j}: {got} vs {want}");
        }
        assert!(cal.fit().rms_mm < 1e-6, "{method:?}: RMS {}", cal.fit().rms_mm);
    }
}

#[test]
fn paper_noise_gives_vaf_above_99_percent() {
    let mut cal = table4_start(Noise::PAPER, Method::default());
    cal.solve();
    assert!(cal.converged());
    let vaf = cal.fit().vaf_percent.unwrap();
    assert!(vaf > 99.0, "VAF {vaf}");
    assert!(cal.initial_fit().vaf_percent.unwrap() < vaf);
    // Section 3.6: noise at the expected level gives errors < 0.036 rad and about 0.5 mm.
    let truth = Model::index_finger_truth();
    let model = cal.model().clone();
    for &j in cal.identified() {
        let err = (cal.parameters()[j] - truth[j]).abs();
        let limit = if model.parameters()[j].unit == "rad" { 0.036 } else { 3.0 };
        assert!(err < limit, "{}: error {err}", model.parameters()[j].name);
    }
}

#[test]
fn scaling_choices_all_converge_to_the_same_fit() {
    let mut rms = vec![];
    for scaling in Scaling::ALL {
        let model = Model::index_finger();
        let trial = common::curl_trial(Noise::PAPER, 4);
        let mut cal = Calibration::new(model, trial, Options { scaling, ..Options::default() }).unwrap();
        assert_eq!(cal.solve(), StopReason::Converged, "{scaling:?}");
        rms.push(cal.fit().rms_mm);
    }
    assert!((rms[0] - rms[2]).abs() < 1e-6 && (rms[1] - rms[2]).abs() < 1e-6, "{rms:?}");
}

/// The scale-free convergence test never takes more iterations on the
/// samples than the old test (a step norm in mixed units and an RMS change)
/// did. The counts are those of `fingercal calibrate` before the change.
#[test]
fn iteration_counts_on_the_samples_do_not_get_worse() {
    use fingercal::samples::SAMPLES;
    #[rustfmt::skip]
    let before: [(&str, Method, Scaling, usize); 18] = [
        ("trial1.csv", Method::LevenbergMarquardt, Scaling::None, 9),
        ("trial1.csv", Method::LevenbergMarquardt, Scaling::Column, 6),
        ("trial1.csv", Method::LevenbergMarquardt, Scaling::Extremal, 5),
        ("trial1.csv", Method::GaussNewton, Scaling::None, 5),
        ("trial1.csv", Method::GaussNewton, Scaling::Column, 5),
        ("trial1.csv", Method::GaussNewton, Scaling::Extremal, 5),
        ("trial2.csv", Method::LevenbergMarquardt, Scaling::None, 9),
        ("trial2.csv", Method::LevenbergMarquardt, Scaling::Column, 5),
        ("trial2.csv", Method::LevenbergMarquardt, Scaling::Extremal, 5),
        ("trial2.csv", Method::GaussNewton, Scaling::None, 4),
        ("trial2.csv", Method::GaussNewton, Scaling::Column, 4),
        ("trial2.csv", Method::GaussNewton, Scaling::Extremal, 4),
        ("noise_free.csv", Method::LevenbergMarquardt, Scaling::None, 10),
        ("noise_free.csv", Method::LevenbergMarquardt, Scaling::Column, 6),
        ("noise_free.csv", Method::LevenbergMarquardt, Scaling::Extremal, 6),
        ("noise_free.csv", Method::GaussNewton, Scaling::None, 5),
        ("noise_free.csv", Method::GaussNewton, Scaling::Column, 5),
        ("noise_free.csv", Method::GaussNewton, Scaling::Extremal, 5),
    ];
    let model = Model::index_finger();
    let mut rms_by_file = std::collections::BTreeMap::new();
    for (file, method, scaling, old) in before {
        let sample = SAMPLES.iter().find(|s| s.file == file).unwrap();
        let trial = fingercal::Trial::from_bytes(sample.text.as_bytes(), file, &model).unwrap();
        let mut cal =
            Calibration::new(model.clone(), trial, Options { method, scaling, ..Options::default() }).unwrap();
        assert_eq!(cal.solve(), StopReason::Converged, "{file} {method:?} {scaling:?}");
        eprintln!("{file} {} {}: {} iterations (before: {old})", method.name(), scaling.name(), cal.iterations());
        assert!(cal.iterations() <= old, "{file} {method:?} {scaling:?}: {} > {old}", cal.iterations());
        // Every method and scaling reaches the same minimum.
        let rms = *rms_by_file.entry(file).or_insert(cal.fit().rms_mm);
        assert!((cal.fit().rms_mm - rms).abs() <= 1e-6 * rms.max(1e-3), "{file}: {} vs {rms}", cal.fit().rms_mm);
    }
}
