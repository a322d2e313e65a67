//! Judging a fit (issue 9): hold-out and cross-trial validation, robust loss
//! and outliers, per-pose residuals, repeatability between trials, and
//! standard errors checked against a Monte Carlo spread.

use crate::common;

use fingercal::calibration::{
    compare, Calibration, Fit, Holdout, Loss, Options, PoseSet, StopReason, AUTO_SCALE_FACTOR,
};
use fingercal::io::{residuals_csv, Report};
use fingercal::kinematics::Model;
use fingercal::sim::{self, CurlOptions, Noise};
use fingercal::Trial;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};

fn solved(trial: Trial, options: Options) -> Calibration {
    let mut cal = Calibration::new(Model::index_finger(), trial, options).unwrap();
    assert_eq!(cal.solve(), StopReason::Converged);
    cal
}

/// RMS distance between two calibrations' predicted endpoints over a trial's poses.
fn endpoint_gap(a: &Calibration, b: &Calibration, trial: &Trial) -> f64 {
    let pa = Fit::new(a.model(), a.parameters(), trial).predicted;
    let pb = Fit::new(b.model(), b.parameters(), trial).predicted;
    (pa.iter().zip(&pb).map(|(x, y)| (x - y).norm_squared()).sum::<f64>() / pa.len() as f64).sqrt()
}

/// A clean trial (glove 0.01 rad, tracker 0.5 mm) and the same trial with 6 %
/// of its tracker points displaced by 20-60 mm in random directions.
fn contaminated(seed: u64) -> (Trial, Trial, Vec<usize>) {
    let noise = Noise { angle_rad: 0.01, position_mm: 0.5 };
    let clean = common::curl_trial(noise, seed);
    let mut dirty = clean.clone();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed ^ 0x5eed);
    let m = clean.len();
    let mut moved = rand::seq::index::sample(&mut rng, m, m * 6 / 100).into_vec();
    moved.sort_unstable();
    for &p in &moved {
        let dir = loop {
            let v = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
            if v.norm() > 0.1 && v.norm() <= 1.0 {
                break v.normalize();
            }
        };
        dirty.measured[p] += dir * rng.random_range(20.0..60.0);
    }
    (clean, dirty, moved)
}

#[test]
fn huber_fit_of_a_trial_with_outliers_lands_on_the_clean_fit() {
    for seed in [1, 2] {
        let (clean, dirty, moved) = contaminated(seed);
        let reference = solved(clean.clone(), Options::default());
        let plain = solved(dirty.clone(), Options::default());
        let huber = solved(dirty.clone(), Options { loss: Loss::Huber, ..Options::default() });
        let cauchy = solved(dirty.clone(), Options { loss: Loss::Cauchy, ..Options::default() });
        let (g_plain, g_huber, g_cauchy) = (
            endpoint_gap(&plain, &reference, &clean),
            endpoint_gap(&huber, &reference, &clean),
            endpoint_gap(&cauchy, &reference, &clean),
        );
        let lengths = ["s1", "a1", "d2", "d3", "d4"];
        let worst = |c: &Calibration| {
            lengths
                .iter()
                .map(|n| {
                    let j = c.model().parameter_index(n).unwrap();
                    (c.parameters()[j] - reference.parameters()[j]).abs()
                })
                .fold(0.0, f64::max)
        };
        eprintln!("seed {seed}: largest link-length change from the clean fit: linear {:.3} mm, huber {:.3} mm, cauchy {:.3} mm", worst(&plain), worst(&huber), worst(&cauchy));
        eprintln!("seed {seed}: endpoint gap to the clean fit: linear {g_plain:.3} mm, huber {g_huber:.3} mm, cauchy {g_cauchy:.3} mm");
        // The link lengths (mm): least squares moves one by millimetres, the
        // robust fits stay within a fraction of a millimetre.
        assert!(worst(&plain) > 1.0, "plain least squares should be pulled by millimetres: {}", worst(&plain));
        assert!(worst(&huber) < 0.5 && worst(&cauchy) < 0.5, "{} {}", worst(&huber), worst(&cauchy));
        // And the predicted fingertip: robust within 0.2 mm of the clean fit, 5x closer than least squares.
        assert!(g_huber < 0.2 && g_cauchy < 0.2 && g_huber < g_plain / 5.0, "{g_plain} {g_huber} {g_cauchy}");
        // Every displaced pose is flagged, under every loss; at most a few clean ones are.
        for cal in [&plain, &huber] {
            let outliers = cal.residuals().outliers();
            for p in &moved {
                assert!(outliers.contains(p), "pose {p} not flagged ({:?})", cal.options().loss);
            }
            assert!(outliers.len() <= moved.len() + 5, "{} flagged", outliers.len());
        }
        // Huber down-weights the displaced poses, not the clean ones.
        let w = &huber.residuals().weights;
        let moved_max = moved.iter().map(|&p| w[p]).fold(0.0, f64::max);
        let clean_median =
            fingercal::calibration::median((0..w.len()).filter(|p| !moved.contains(p)).map(|p| w[p])).unwrap();
        assert!(moved_max < 0.4 && clean_median == 1.0, "{moved_max} {clean_median}");
        // The inlier RMS leaves the outliers out; the all-pose RMS does not.
        let r = huber.residuals();
        assert!(r.inliers.rms_mm.unwrap() < 0.6 * r.train.rms_mm.unwrap());
        assert_eq!(r.inliers.poses, 500 - r.outliers().len());
    }
}

#[test]
fn robust_steps_reestimate_the_scale_from_the_median_and_step_one_at_a_time() {
    let (_, dirty, _) = contaminated(3);
    let options = Options { loss: Loss::Huber, ..Options::default() };
    let mut stepped = Calibration::new(Model::index_finger(), dirty.clone(), options).unwrap();
    let initial_median = fingercal::calibration::median(stepped.fit().errors.iter().map(|e| e.norm())).unwrap();
    let first = stepped.step().unwrap().clone();
    assert!((first.loss_scale_mm.unwrap() - AUTO_SCALE_FACTOR * initial_median).abs() < 1e-9);
    while stepped.step().is_some() {}
    let solved = solved(dirty, options);
    assert_eq!(stepped.parameters(), solved.parameters(), "stepping is the same solve");
    let scales: Vec<f64> = stepped.history().iter().map(|h| h.loss_scale_mm.unwrap()).collect();
    assert!(scales.last().unwrap() < &(0.2 * scales[0]), "the scale shrinks as the fit improves: {scales:?}");
    // A fixed scale is used as given.
    let fixed = Options { loss_scale: Some(2.5), ..options };
    let mut c = Calibration::new(Model::index_finger(), common::curl_trial(Noise::PAPER, 1), fixed).unwrap();
    c.solve();
    assert!(c.history().iter().all(|h| h.loss_scale_mm == Some(2.5)));
    // The linear loss has no scale and weights every fitted pose 1.
    let lin = Calibration::new(Model::index_finger(), common::curl_trial(Noise::PAPER, 1), Options::default()).unwrap();
    assert!(lin.residuals().weights.iter().all(|&w| w == 1.0));
    assert_eq!(lin.residuals().loss_scale_mm, None);
}

#[test]
fn holdout_fits_the_training_poses_and_tests_the_rest() {
    let trial = common::curl_trial(Noise::PAPER, 4);
    let mut cal = Calibration::new(Model::index_finger(), trial.clone(), Options::default()).unwrap();
    cal.set_holdout(Some(Holdout::new(0.3, 11).unwrap())).unwrap();
    assert_eq!(cal.solve(), StopReason::Converged);
    let (train, test) = (cal.poses_in(PoseSet::Train), cal.poses_in(PoseSet::Test));
    assert_eq!((train.len(), test.len()), (350, 150));
    assert!(train.iter().all(|p| !test.contains(p)));
    // The fit is exactly the fit of the training poses alone.
    let mut alone = Calibration::new(Model::index_finger(), trial.subset(&train), Options::default()).unwrap();
    alone.solve();
    for (a, b) in cal.parameters().iter().zip(alone.parameters()) {
        assert!((a - b).abs() < 1e-9 * (1.0 + b.abs()), "{a} vs {b}");
    }
    let r = cal.residuals();
    assert!((r.train.rms_mm.unwrap() - alone.fit().rms_mm).abs() < 1e-9);
    assert!((cal.fit().rms_mm - alone.fit().rms_mm).abs() < 1e-9, "the fit's RMS is over the training poses");
    // The test RMS is the RMS of the held-out poses at the fitted parameters.
    let on_test = Fit::new(cal.model(), cal.parameters(), &trial.subset(&test));
    assert!((r.test.unwrap().rms_mm.unwrap() - on_test.rms_mm).abs() < 1e-9);
    assert!((r.test.unwrap().vaf_percent.unwrap() - on_test.vaf_percent.unwrap()).abs() < 1e-9);
    assert!(cal.history().iter().all(|h| h.test_rms_mm.is_some()));
    // Clean data of the paper's noise: the test RMS is close to the train RMS.
    let (tr, te) = (r.train.rms_mm.unwrap(), r.test.unwrap().rms_mm.unwrap());
    assert!(te / tr > 0.85 && te / tr < 1.2, "train {tr}, test {te}");
    // The report lists both sets.
    let report: serde_json::Value = serde_json::from_str(&Report::new(&cal).to_json()).unwrap();
    let v = &report["validation"];
    assert_eq!(v["test_poses"].as_array().unwrap().len(), 150);
    assert_eq!(v["train_poses"][0].as_u64().unwrap() as usize, train[0]);
    assert_eq!(v["holdout_fraction"], 0.3);
    assert_eq!(report["fit_poses"], 350);
}

#[test]
fn a_holdout_that_leaves_too_few_poses_is_refused_and_changes_nothing() {
    let poses: Vec<usize> = (0..12).map(|k| 40 * k).collect();
    let trial = common::curl_trial(Noise::PAPER, 1).subset(&poses);
    let mut cal = Calibration::new(Model::index_finger(), trial, Options::default()).unwrap();
    let before = cal.fit().clone();
    // 9 identified parameters need 4 fitted poses; 0.75 of 12 leaves 3.
    let e = cal.set_holdout(Some(Holdout::new(0.75, 1).unwrap())).unwrap_err().to_string();
    assert!(e.contains("too few poses left to fit: 3 of 12") && e.contains("at least 4"), "{e}");
    assert_eq!(cal.holdout(), None);
    assert_eq!(cal.fit(), &before);
    assert!(cal.set_holdout(Some(Holdout::new(0.3, 1).unwrap())).is_ok());
}

#[test]
fn excluding_a_pose_removes_it_from_the_fit_and_keeps_its_residual() {
    let (_, dirty, moved) = contaminated(5);
    let mut cal = Calibration::new(Model::index_finger(), dirty.clone(), Options::default()).unwrap();
    for &p in &moved {
        cal.set_excluded(p, true).unwrap();
    }
    cal.solve();
    let keep: Vec<usize> = (0..dirty.len()).filter(|p| !moved.contains(p)).collect();
    let mut alone = Calibration::new(Model::index_finger(), dirty.subset(&keep), Options::default()).unwrap();
    alone.solve();
    assert!((cal.fit().rms_mm - alone.fit().rms_mm).abs() < 1e-9);
    let r = cal.residuals();
    for &p in &moved {
        assert_eq!(r.sets[p], PoseSet::Excluded);
        assert_eq!(r.weights[p], 0.0);
        assert!(r.outlier[p], "an excluded outlier is still flagged");
    }
    assert!(cal.set_excluded(99_999, true).is_err());
    cal.clear_excluded();
    assert_eq!(cal.fit_poses(), 500);
}

#[test]
fn cross_trial_validation_predicts_the_other_trial() {
    let model = Model::index_finger();
    let a = Trial::load(std::path::Path::new("assets/trial1.csv"), &model).unwrap();
    let b = Trial::load(std::path::Path::new("assets/trial2.csv"), &model).unwrap();
    let cal = solved(a, Options::default());
    let v = cal.validate_on(&b).unwrap();
    let direct = Fit::new(&model, cal.parameters(), &b);
    assert_eq!(v.poses, 500);
    assert!((v.rms_mm.unwrap() - direct.rms_mm).abs() < 1e-12);
    // Same finger, same noise: B at A's parameters is within 5 % of A's own RMS.
    assert!((v.rms_mm.unwrap() / cal.fit().rms_mm - 1.0).abs() < 0.05, "{} vs {}", v.rms_mm.unwrap(), cal.fit().rms_mm);
    assert!(v.vaf_percent.unwrap() > 99.0);
}

#[test]
fn residuals_file_has_one_row_per_pose_matching_the_fit() {
    let (_, dirty, moved) = contaminated(6);
    let mut cal =
        Calibration::new(Model::index_finger(), dirty, Options { loss: Loss::Huber, ..Options::default() }).unwrap();
    cal.set_holdout(Some(Holdout::new(0.2, 3).unwrap())).unwrap();
    cal.solve();
    let text = residuals_csv(&cal);
    let mut rows = csv::Reader::from_reader(text.as_bytes());
    assert_eq!(
        rows.headers().unwrap().iter().collect::<Vec<_>>(),
        ["pose", "t", "ex", "ey", "ez", "norm", "weight", "outlier", "set"]
    );
    let rows: Vec<csv::StringRecord> = rows.records().map(|r| r.unwrap()).collect();
    assert_eq!(rows.len(), 500);
    let r = cal.residuals();
    let mut tests = 0;
    for (p, row) in rows.iter().enumerate() {
        let f = |k: usize| row[k].parse::<f64>().unwrap();
        assert_eq!(row[0].parse::<usize>().unwrap(), p);
        let e = cal.fit().errors[p];
        assert_eq!((f(2), f(3), f(4)), (e.x, e.y, e.z), "full precision");
        assert!((f(5) - e.norm()).abs() < 1e-12);
        assert_eq!(f(6), r.weights[p]);
        assert_eq!(&row[7] == "1", r.outlier[p]);
        assert_eq!(&row[8], cal.pose_set(p).name());
        tests += usize::from(&row[8] == "test");
        if moved.contains(&p) {
            assert_eq!(&row[7], "1");
        }
    }
    assert_eq!(tests, 100);
}

#[test]
fn compare_the_two_sample_trials() {
    let model = Model::index_finger();
    let load = |f: &str| Trial::load(std::path::Path::new(f), &model).unwrap();
    let (a, b) =
        (solved(load("assets/trial1.csv"), Options::default()), solved(load("assets/trial2.csv"), Options::default()));
    let c = compare(&a, &b).unwrap();
    assert_eq!(c.parameters.len(), a.identified().len());
    for p in &c.parameters {
        let j = model.parameter_index(&p.name).unwrap();
        assert_eq!(p.difference, b.parameters()[j] - a.parameters()[j]);
        let se = a.statistics().std_errors[j].unwrap().hypot(b.statistics().std_errors[j].unwrap());
        assert!((p.std_error.unwrap() - se).abs() < 1e-15);
        assert_eq!(p.significant, Some(p.difference.abs() > 2.0 * se));
    }
    assert_eq!(c.significant, c.parameters.iter().filter(|p| p.significant == Some(true)).count());
    // Each trial fits itself better than the other's parameters fit it.
    assert!(c.a.rms_at_other_mm.unwrap() > c.a.rms_mm.unwrap());
    assert!(c.b.rms_at_other_mm.unwrap() > c.b.rms_mm.unwrap());
    assert!(c.a.rms_at_other_mm.unwrap() < 1.05 * c.a.rms_mm.unwrap(), "the same finger: close");
}

#[test]
fn compare_refuses_two_models() {
    let model = Model::index_finger();
    let trial = common::curl_trial(Noise::PAPER, 1);
    let a = solved(trial.clone(), Options::default());
    let mut file: fingercal::kinematics::ModelFile = serde_json::from_str(&model.to_json()).unwrap();
    file.name = "two-link finger".into();
    file.links.pop();
    let other = Model::new(file).unwrap();
    let mut b = Calibration::new(other, trial, Options::default()).unwrap();
    b.solve();
    let e = compare(&a, &b).unwrap_err().to_string();
    assert!(e.contains("different models") && e.contains("two-link finger"), "{e}");
}

/// Standard deviation of each identified parameter over solves of many
/// simulated trials, against the mean reported standard error.
fn se_over_spread(noise: Noise, trials: u64) -> Vec<(String, f64)> {
    let model = Model::index_finger();
    let truth = Model::index_finger_truth();
    let inputs = sim::curl_inputs(&model, &CurlOptions { poses: 200, ..CurlOptions::default() });
    let ident = model.identified();
    let mut values = vec![Vec::new(); ident.len()];
    let mut ses = vec![0.0; ident.len()];
    for seed in 0..trials {
        let trial = sim::simulate(&model, &truth, &inputs, 25.0, noise, 1000 + seed);
        let mut cal = Calibration::with_initial(model.clone(), trial, Options::default(), truth.clone()).unwrap();
        assert_eq!(cal.solve(), StopReason::Converged);
        for (c, &j) in ident.iter().enumerate() {
            values[c].push(cal.parameters()[j]);
            ses[c] += cal.statistics().std_errors[j].unwrap() / trials as f64;
        }
    }
    ident
        .iter()
        .enumerate()
        .map(|(c, &j)| {
            let v = &values[c];
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (v.len() - 1) as f64).sqrt();
            (model.parameters()[j].name.clone(), ses[c] / sd)
        })
        .collect()
}

#[test]
fn standard_errors_match_the_monte_carlo_spread_under_tracker_noise() {
    let ratios = se_over_spread(Noise { angle_rad: 0.0, position_mm: 0.5 }, 200);
    eprintln!("reported SE / Monte Carlo SD, tracker noise only: {ratios:?}");
    for (name, r) in ratios {
        assert!((0.8..=1.25).contains(&r), "{name}: {r}");
    }
}

/// With the paper's glove noise the ratio leaves the tracker-noise band: the
/// standard errors assume tracker noise only, and glove noise enters through
/// D, not e. They come out too small for theta0 and a1 and several times too
/// large for alpha1, s0 and b (README, "What the standard errors assume").
#[test]
fn standard_errors_miss_the_monte_carlo_spread_under_glove_noise() {
    let ratios = se_over_spread(Noise::PAPER, 200);
    eprintln!("reported SE / Monte Carlo SD, glove 0.035 rad + tracker 0.5 mm: {ratios:?}");
    let ratio = |name: &str| ratios.iter().find(|(n, _)| n == name).unwrap().1;
    for name in ["theta0", "a1"] {
        assert!(ratio(name) < 0.8, "{name}: the reported error should be too small: {ratios:?}");
    }
    for name in ["alpha1", "s0", "b"] {
        assert!(ratio(name) > 2.0, "{name}: the reported error should be too large: {ratios:?}");
    }
    // Off, but not absurdly: the README's 0.69-3.8.
    assert!(ratios.iter().all(|(_, r)| (0.5..5.0).contains(r)), "{ratios:?}");
}
