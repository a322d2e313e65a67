//! A coupled joint (DESIGN §4.12): one angle read by two sensors, θ = g₁ r₁
//! + g₂ r₂ + o. `assets/index_coupled.json` is the index finger whose base
//! (abduction) angle also reads the MCP flexion sensor, as a glove's
//! abduction sensor bent by the finger's curl does: θ1 = m · base +
//! cross_base_theta2 · theta2 + b. Its Jacobian against finite differences,
//! the cross gain identified from a planar trial while m is reduced away,
//! the fit without the term flagged as wrong, and the sensor file carrying it.

use std::process::Command;

use fingercal::calibration::{analyze, Calibration, NoiseModel, Options, ReductionRule, StopReason};
use fingercal::io::SensorFile;
use fingercal::kinematics::{Joint, Link, Model, Parameter};
use fingercal::sim::{curl_inputs, random_poses, simulate, CurlOptions, Noise};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};

const ASSET: &str = "assets/index_coupled.json";
/// The simulated glove's crosstalk: 0.25 rad of abduction per rad of MCP flexion.
const CROSS: f64 = 0.25;

/// The built-in finger with its base joint coupled to the MCP sensor.
fn built() -> Model {
    let mut file = Model::index_finger().file.clone();
    file.name = "index finger, abduction sensor coupled to MCP flexion (DESIGN §4.12)".into();
    let at = file.parameters.iter().position(|p| p.name == "m").unwrap() + 1;
    let cross = Parameter { name: "cross_base_theta2".into(), unit: "1".into(), nominal: 0.0, identify: true };
    file.parameters.insert(at, cross);
    let (Link::Dh { joint, .. } | Link::Hayati { joint, .. }) = &mut file.links[1];
    *joint = Joint::Coupled {
        inputs: ["base".into(), "theta2".into()],
        gains: ["m".into(), "cross_base_theta2".into()],
        offset: "b".into(),
    };
    file.planar.as_mut().unwrap().push("cross_base_theta2".into());
    Model::new(file).unwrap()
}

fn coupled() -> Model {
    Model::load(std::path::Path::new(ASSET)).unwrap()
}

/// Table 4's finger with the crosstalk.
fn truth(model: &Model) -> Vec<f64> {
    let plain = Model::index_finger();
    let mut v = model.nominal();
    for (j, value) in Model::index_finger_truth().into_iter().enumerate() {
        v[model.parameter_index(plain.parameter_name(j)).unwrap()] = value;
    }
    v[model.parameter_index("cross_base_theta2").unwrap()] = CROSS;
    v
}

#[test]
fn the_shipped_coupled_model_is_the_index_finger_with_a_coupled_base() {
    let want = built().to_json() + "\n";
    if std::env::var_os("UPDATE_ASSETS").is_some() {
        std::fs::write(ASSET, &want).unwrap();
    }
    let have = std::fs::read_to_string(ASSET).unwrap();
    assert_eq!(have, want, "{ASSET} is out of date: UPDATE_ASSETS=1 cargo test --test it coupled");
    let sensors = coupled().sensor_parameters();
    assert_eq!(sensors.len(), 1);
    assert_eq!(sensors[0].input, "base");
    assert_eq!(sensors[0].cross.as_ref().map(|c| c.0.as_str()), Some("theta2"));
}

#[test]
fn the_coupled_jacobian_matches_central_differences_and_the_stacked_one() {
    let model = coupled();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(9);
    let k = model.n_inputs();
    let mut inputs = random_poses(&model, 21, 4);
    for p in 0..21 {
        inputs[p * k] = rng.random_range(-0.3..0.3);
    }
    let params: Vec<f64> =
        model.nominal().iter().map(|&v| v * rng.random_range(0.8..1.2) + rng.random_range(-0.2..0.2)).collect();
    let all: Vec<usize> = (0..model.n_parameters()).collect();
    let (d, _) = model.identification_jacobian(&params, &inputs, &all);
    let mut worst = 0.0f64;
    for p in 0..21 {
        let q = &inputs[p * k..(p + 1) * k];
        let mut c = vec![Vector3::zeros(); model.n_parameters()];
        model.pose_jacobian(&params, q, &mut c);
        for j in 0..model.n_parameters() {
            let h = 1e-4 * params[j].abs().max(1.0);
            let (mut plus, mut minus) = (params.clone(), params.clone());
            plus[j] += h;
            minus[j] -= h;
            let fd = (model.endpoint(&plus, q) - model.endpoint(&minus, q)) / (2.0 * h);
            let rel = (c[j] - fd).norm() / c[j].norm().max(fd.norm()).max(1e-3);
            worst = worst.max(rel);
            assert!(rel < 1e-6, "pose {p}, {}: {rel:e}", model.parameter_name(j));
            let stacked = Vector3::new(d[(3 * p, j)], d[(3 * p + 1, j)], d[(3 * p + 2, j)]);
            assert!((stacked - c[j]).norm() <= 1e-9 * c[j].norm().max(1.0), "stacked column {j}, pose {p}");
        }
    }
    eprintln!("coupled joint: worst relative difference {worst:e}");
    // The cross gain's column is the base screw times the MCP reading.
    let j = model.parameter_index("cross_base_theta2").unwrap();
    let b = model.parameter_index("b").unwrap();
    for p in 0..21 {
        let r2 = inputs[p * k + 1];
        for x in 0..3 {
            assert!((d[(3 * p + x, j)] - r2 * d[(3 * p + x, b)]).abs() < 1e-9 * (1.0 + d[(3 * p + x, b)].abs()));
        }
    }
}

/// The glove's and the tracker's noise of the simulated trials.
const NOISE: Noise = Noise { angle_rad: 0.01, position_mm: 0.5 };

fn planar_trial(model: &Model, seed: u64) -> fingercal::Trial {
    let inputs = curl_inputs(model, &CurlOptions { poses: 500, ..CurlOptions::default() });
    simulate(model, &truth(model), &inputs, 25.0, NOISE, seed)
}

fn calibrate(model: Model, trial: fingercal::Trial) -> Calibration {
    let noise = NoiseModel::uniform(&model, NOISE.angle_rad, NOISE.position_mm);
    let mut cal = Calibration::new(model, trial, Options::default()).unwrap();
    cal.set_noise_model(Some(noise)).unwrap();
    assert_eq!(cal.solve(), StopReason::Converged);
    cal
}

#[test]
fn a_planar_trial_identifies_the_cross_gain_and_reduces_m_away() {
    let model = coupled();
    let trial = planar_trial(&model, 1);
    // Table 3's walk with the cross gain in the start set: m goes (the base
    // reading is constant), the cross gain stays.
    let a = analyze(&model, &model.nominal(), &trial, ReductionRule::default());
    let removed: Vec<&str> = a.reduction.steps.iter().map(|s| s.removed.as_str()).collect();
    eprintln!("removed {removed:?}, kappa {:?}", a.reduction.steps.last().map(|s| s.condition_number));
    assert_eq!(removed.first(), Some(&"m"), "{removed:?}");
    let j = model.parameter_index("cross_base_theta2").unwrap();
    assert!(a.reduction.remaining.contains(&j), "{removed:?}");
    let cal = calibrate(model, trial);
    let se = cal.statistics().std_errors[j].unwrap();
    let got = cal.parameters()[j];
    eprintln!("cross_base_theta2 {got:.5} (truth {CROSS}, se {se:.2e}), RMS {:.3} mm", cal.fit().rms_mm);
    assert!((got - CROSS).abs() < 3.0 * se, "{got} vs {CROSS} ({se})");
    let q = cal.fit_quality().unwrap();
    assert!(!q.too_large && !q.rough, "{q:?}");
}

#[test]
fn without_the_cross_gain_the_fit_says_it_is_rougher_than_the_noise_allows() {
    let trial = planar_trial(&coupled(), 2);
    let cal = calibrate(Model::index_finger(), trial.clone());
    let q = cal.fit_quality().unwrap();
    eprintln!("without the term: RMS {:.3} mm, floor {:.3} mm, {:.1}x", cal.fit().rms_mm, q.floor_mm, q.ratio);
    // The other parameters absorb much of the crosstalk: 1.6x, not 3x.
    assert!(q.rough && !q.too_large, "RMS {} against a floor of {}", cal.fit().rms_mm, q.floor_mm);
    let w = q.warning().unwrap();
    assert!(w.contains("rougher than the noise allows") && w.contains("coupled joint"), "{w}");
    let with = calibrate(coupled(), trial);
    assert!(with.fit().rms_mm < 0.7 * cal.fit().rms_mm, "{} vs {}", with.fit().rms_mm, cal.fit().rms_mm);
}

#[test]
fn the_sensor_file_carries_the_cross_gain_and_applies_it() {
    let dir = tempfile::tempdir().unwrap();
    let (trial, sensors) = (dir.path().join("t.csv"), dir.path().join("s.json"));
    let model = coupled();
    std::fs::write(&trial, planar_trial(&model, 3).to_csv("")).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal"))
        .args(["calibrate", trial.to_str().unwrap(), "--model", ASSET, "--write-sensors", sensors.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("cross_base_theta2"), "{text}");
    let file = SensorFile::load(&sensors, &model).unwrap();
    let base = &file.sensors["base"];
    let cross = base.cross.as_ref().expect("the coupled joint's second sensor");
    assert_eq!(cross.input, "theta2");
    assert!((cross.gain - CROSS).abs() < 3.0 * cross.gain_se.unwrap(), "{cross:?}");
    // Applied: the base column becomes the angle, from the row's readings.
    let mut row = vec![0.1, 0.5, 0.7, 0.3];
    file.apply(&model, &mut row);
    assert!((row[0] - (base.gain * 0.1 + cross.gain * 0.5 + base.offset)).abs() < 1e-12);
    assert_eq!(&row[1..], &[0.5, 0.7, 0.3]);
    // The model that reads it as an angle has no coupling left.
    let angles = file.model_for(&model).unwrap();
    assert!(angles.sensor_parameters().is_empty());
    assert!(angles.parameter_index("cross_base_theta2").is_none() && angles.parameter_index("m").is_none());
    let q = [0.2, 0.4, 0.6, 0.2];
    let mut raw = q.to_vec();
    file.apply(&model, &mut raw);
    let mut nominal = model.nominal();
    nominal[model.parameter_index("m").unwrap()] = base.gain;
    nominal[model.parameter_index("b").unwrap()] = base.offset;
    nominal[model.parameter_index("cross_base_theta2").unwrap()] = cross.gain;
    // One glove row: the coupled model reads its readings, the angle model the angles made of them.
    let through_angles = angles.endpoint(&angles_params(&angles, &nominal, &model), &raw);
    let through_readings = model.endpoint(&nominal, &q);
    assert!((through_angles - through_readings).norm() < 1e-9, "{through_angles} vs {through_readings}");
}

/// `values` (of `model`'s parameters) for the angle model's parameters, by name.
fn angles_params(angles: &Model, values: &[f64], model: &Model) -> Vec<f64> {
    angles.all_parameter_names().iter().map(|n| values[model.parameter_index(n).unwrap()]).collect()
}

#[test]
fn bad_coupled_joints_and_cross_gains_are_refused() {
    let mut file = built().file.clone();
    let (Link::Dh { joint, .. } | Link::Hayati { joint, .. }) = &mut file.links[1];
    if let Joint::Coupled { inputs, .. } = joint {
        inputs[1] = "base".into();
    }
    let e = Model::new(file).unwrap_err().to_string();
    assert!(e.contains("reads `base` twice"), "{e}");
    let model = coupled();
    let parse = |t: &str| SensorFile::parse(t, "s.json", &model).unwrap_err().to_string();
    let e = parse(r#"{"sensors": {"base": {"gain": 1, "offset": 0, "cross": {"input": "wrist", "gain": 0.1}}}}"#);
    assert!(e.contains("coupled to `wrist`") && e.contains("s.json"), "{e}");
    let e = parse(r#"{"sensors": {"base": {"gain": 1, "offset": 0, "cross": {"input": "base", "gain": 0.1}}}}"#);
    assert!(e.contains("coupled to itself"), "{e}");
    let e = model.with_sensor_init("base=1:0:nan").unwrap_err().to_string();
    assert!(e.contains("cross gain"), "{e}");
    let plain = Model::index_finger().with_sensor_parameters(true).unwrap();
    let e = plain.with_sensor_init("theta2=1:0:0.1").unwrap_err().to_string();
    assert!(e.contains("read by one sensor"), "{e}");
    let m = model.with_sensor_init("base=1.1:0.05:0.02").unwrap();
    assert_eq!(m.nominal()[m.parameter_index("cross_base_theta2").unwrap()], 0.02);
}
