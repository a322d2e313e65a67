//! Pose-set selection (issue 10 §1): the exchange finds K poses whose scaled
//! D is better conditioned than random K-subsets, no single swap improves
//! it, and O1's choice does not depend on the column scaling.

use crate::common;

use fingercal::calibration::{
    improving_swap, scaled_jacobian, select_for_trial, select_poses, Calibration, Criterion, Options, PoseSet, Scaling,
    StopReason,
};
use fingercal::kinematics::Model;
use fingercal::sim::Noise;

fn scaled_d(scaling: Scaling) -> nalgebra::DMatrix<f64> {
    let model = Model::index_finger();
    let trial = common::curl_trial(Noise::PAPER, 1);
    scaled_jacobian(&model, &model.nominal(), &trial, &model.identified(), scaling).dh
}

#[test]
fn the_selection_beats_random_subsets_and_no_swap_improves_it() {
    let d = scaled_d(Scaling::Extremal);
    for k in [5, 12, 30] {
        let s = select_poses(&d, k, Criterion::O1, 1).unwrap();
        let (value, median) = (s.value.unwrap(), s.random_median.unwrap());
        eprintln!(
            "K = {k}: O1 {value:.4} against a random median {median:.4} (all 500 poses {:.4}), {} swaps",
            s.value_all_poses.unwrap(),
            s.swaps
        );
        // O1 is a geometric mean: 1.15x in O1 is 1.15^9 = 3.5x in det(D^T D).
        assert!(value > 1.15 * median && value > s.value_all_poses.unwrap(), "K = {k}: {value} vs {median}");
        assert_eq!(s.poses.len(), k);
        assert!(s.poses.windows(2).all(|w| w[0] < w[1]));
        assert_eq!(improving_swap(&d, &s.poses, Criterion::O1), None, "K = {k}: a swap improves O1");
    }
}

#[test]
fn other_criteria_improve_their_own_index() {
    let d = scaled_d(Scaling::Extremal);
    let o1 = select_poses(&d, 15, Criterion::O1, 1).unwrap();
    for c in [Criterion::O2, Criterion::O3, Criterion::O4, Criterion::O5] {
        let s = select_poses(&d, 15, c, 1).unwrap();
        let start = fingercal::calibration::criterion_of(&d, &o1.poses, c).unwrap();
        assert!(s.value.unwrap() >= start, "{c:?}: {} < {start}", s.value.unwrap());
        assert!(s.value.unwrap() > s.random_median.unwrap(), "{c:?}");
    }
}

#[test]
fn o1_selection_does_not_depend_on_the_column_scaling() {
    let none = select_poses(&scaled_d(Scaling::None), 20, Criterion::O1, 1).unwrap();
    for scaling in [Scaling::Column, Scaling::Extremal] {
        let s = select_poses(&scaled_d(scaling), 20, Criterion::O1, 1).unwrap();
        assert_eq!(s.poses, none.poses, "{scaling:?}");
    }
}

#[test]
fn too_few_or_too_many_poses_are_refused() {
    let model = Model::index_finger();
    let trial = common::curl_trial(Noise::PAPER, 1);
    let ident = model.identified();
    for k in [0, 2, 501] {
        let e = select_for_trial(&model, &model.nominal(), &trial, &ident, Scaling::Extremal, k, Criterion::O1, 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains(&format!("cannot select {k} poses")) && e.contains("K >= 3"), "{e}");
    }
    assert!(select_for_trial(&model, &model.nominal(), &trial, &ident, Scaling::Extremal, 3, Criterion::O1, 1).is_ok());
}

/// RMS distance over the trial's poses between the endpoints a calibration
/// predicts and the true (noise-free) endpoints.
fn error_against_truth(cal: &Calibration, trial: &fingercal::Trial) -> f64 {
    let truth = fingercal::calibration::Fit::new(cal.model(), &Model::index_finger_truth(), trial).predicted;
    let got = fingercal::calibration::Fit::new(cal.model(), cal.parameters(), trial).predicted;
    (truth.iter().zip(&got).map(|(a, b)| (a - b).norm_squared()).sum::<f64>() / truth.len() as f64).sqrt()
}

/// The selected 30 poses against random 30-subsets: the median error against
/// the truth of calibrations on each, and the selection's own.
fn selected_against_random(noise: Noise) -> (f64, f64, f64, f64) {
    let model = Model::index_finger();
    let trial = common::curl_trial(noise, 2);
    let s = select_for_trial(
        &model,
        &model.nominal(),
        &trial,
        &model.identified(),
        Scaling::Extremal,
        30,
        Criterion::O1,
        1,
    )
    .unwrap();
    let fit_on = |poses: &[usize]| {
        let mut c = Calibration::new(model.clone(), trial.clone(), Options::default()).unwrap();
        c.set_selection(Some(poses)).unwrap();
        (c.solve() == StopReason::Converged).then_some(c)
    };
    let cal = fit_on(&s.poses).expect("the selection converges");
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(9);
    let mut random: Vec<(f64, f64)> = (0..25)
        .filter_map(|_| {
            let mut pick = rand::seq::index::sample(&mut rng, 500, 30).into_vec();
            pick.sort_unstable();
            fit_on(&pick).map(|c| (error_against_truth(&c, &trial), c.residuals().test.unwrap().rms_mm.unwrap()))
        })
        .collect();
    random.sort_by(|a, b| a.0.total_cmp(&b.0));
    let median_truth = random[random.len() / 2].0;
    random.sort_by(|a, b| a.1.total_cmp(&b.1));
    let median_test = random[random.len() / 2].1;
    (error_against_truth(&cal, &trial), median_truth, cal.residuals().test.unwrap().rms_mm.unwrap(), median_test)
}

#[test]
fn calibrating_on_a_selection_fits_it_and_tests_the_rest() {
    let model = Model::index_finger();
    let trial = common::curl_trial(Noise::PAPER, 2);
    let s = select_for_trial(
        &model,
        &model.nominal(),
        &trial,
        &model.identified(),
        Scaling::Extremal,
        30,
        Criterion::O1,
        1,
    )
    .unwrap();
    let mut cal = Calibration::new(model.clone(), trial.clone(), Options::default()).unwrap();
    cal.set_selection(Some(&s.poses)).unwrap();
    assert_eq!(cal.solve(), StopReason::Converged);
    assert_eq!(cal.poses_in(PoseSet::Train), s.poses);
    assert_eq!(cal.poses_in(PoseSet::Test).len(), 470);
    assert!(cal.residuals().test.unwrap().rms_mm.unwrap() > 0.0);
    assert!(cal.set_selection(Some(&[3, 900])).is_err());
    cal.set_selection(None).unwrap();
    assert_eq!(cal.fit_poses(), 500);
}

/// The generalised standard deviation of the estimates, det(cov)^(1/2L), in
/// the extremal scaling's units, over calibrations of the same K poses
/// under `draws` tracker-noise draws: what D-optimality minimises.
fn generalised_spread(poses: &[usize], draws: u64) -> f64 {
    let model = Model::index_finger();
    let ident = model.identified();
    let inputs = fingercal::sim::curl_inputs(&model, &fingercal::sim::CurlOptions::default());
    let scale = fingercal::calibration::extremal_scaling_of(&model);
    let noise = Noise { angle_rad: 0.0, position_mm: 0.5 };
    let estimates: Vec<Vec<f64>> = (0..draws)
        .map(|seed| {
            let trial =
                fingercal::sim::simulate(&model, &Model::index_finger_truth(), &inputs, 25.0, noise, 100 + seed)
                    .subset(poses);
            let mut c =
                Calibration::with_initial(model.clone(), trial, Options::default(), Model::index_finger_truth())
                    .unwrap();
            assert_eq!(c.solve(), StopReason::Converged);
            ident.iter().map(|&j| c.parameters()[j] / scale[j]).collect()
        })
        .collect();
    let l = ident.len();
    let n = estimates.len() as f64;
    let mean: Vec<f64> = (0..l).map(|c| estimates.iter().map(|e| e[c]).sum::<f64>() / n).collect();
    let cov = nalgebra::DMatrix::from_fn(l, l, |a, b| {
        estimates.iter().map(|e| (e[a] - mean[a]) * (e[b] - mean[b])).sum::<f64>() / (n - 1.0)
    });
    cov.determinant().max(0.0).powf(1.0 / (2.0 * l as f64))
}

#[test]
fn under_tracker_noise_the_selection_spreads_the_estimates_least() {
    let model = Model::index_finger();
    let trial = common::curl_trial(Noise::NONE, 2);
    let s = select_for_trial(
        &model,
        &model.nominal(),
        &trial,
        &model.identified(),
        Scaling::Extremal,
        30,
        Criterion::O1,
        1,
    )
    .unwrap();
    let selected = generalised_spread(&s.poses, 60);
    let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(9);
    let mut random: Vec<f64> = (0..7)
        .map(|_| {
            let mut pick = rand::seq::index::sample(&mut rng, 500, 30).into_vec();
            pick.sort_unstable();
            generalised_spread(&pick, 60)
        })
        .collect();
    random.sort_by(f64::total_cmp);
    let median = random[random.len() / 2];
    eprintln!("tracker noise 0.5 mm, 30 poses, 60 draws: generalised spread {selected:.4e} selected, {median:.4e} random median ({random:?})");
    // Smaller than every random subset's, by about what O1 predicts: the
    // spread goes as 1/det(D^T D)^(1/2L), i.e. as 1/O1.
    assert!(selected < random[0], "{selected} vs {random:?}");
    let k_random: Vec<f64> = {
        let mut rng = <rand_chacha::ChaCha8Rng as rand::SeedableRng>::seed_from_u64(9);
        let d = scaled_jacobian(&model, &model.nominal(), &trial, &model.identified(), Scaling::Extremal).dh;
        (0..7)
            .map(|_| {
                let pick = rand::seq::index::sample(&mut rng, 500, 30).into_vec();
                fingercal::calibration::criterion_of(&d, &pick, Criterion::O1).unwrap()
            })
            .collect()
    };
    let mut o1 = k_random.clone();
    o1.sort_by(f64::total_cmp);
    let predicted = o1[o1.len() / 2] / s.value.unwrap();
    eprintln!("spread ratio {:.3}, predicted by O1 {predicted:.3}", selected / median);
    assert!((selected / median - predicted).abs() < 0.08, "{} vs {predicted}", selected / median);
}

/// D-optimality assumes tracker noise. With the paper's glove noise the
/// selected poses (extreme, long lever arms) carry the largest angle-noise
/// errors, and a calibration on them predicts the trial worse than one on a
/// random 30-subset (README: 2.2 mm against 1.0 mm), on the truth and on the
/// held-out poses alike.
#[test]
fn with_glove_noise_the_selection_predicts_worse_than_random_subsets() {
    let (selected, random, test, random_test) = selected_against_random(Noise::PAPER);
    eprintln!(
        "paper noise, 30 poses: endpoint error against the truth {selected:.3} mm selected, {random:.3} mm random median; test RMS {test:.3} vs {random_test:.3} mm"
    );
    assert!(selected > 1.5 * random, "against the truth: selected {selected} mm, random median {random} mm");
    assert!(test > random_test, "held-out RMS: selected {test} mm, random median {random_test} mm");
    // Under tracker noise alone the selection predicts about as well as a
    // random subset (what it buys there is a smaller spread of the estimates,
    // `under_tracker_noise_the_selection_spreads_the_estimates_least`): the
    // loss above is the glove noise's.
    let glove = selected / random;
    let (selected, random, test, random_test) = selected_against_random(Noise { angle_rad: 0.0, position_mm: 0.5 });
    eprintln!(
        "tracker noise, 30 poses: endpoint error against the truth {selected:.3} mm selected, {random:.3} mm random median; test RMS {test:.3} vs {random_test:.3} mm"
    );
    assert!(selected < 1.25 * random && selected / random < glove / 1.5, "{selected} vs {random} (glove: {glove}x)");
}
