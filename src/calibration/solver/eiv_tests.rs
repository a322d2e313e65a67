//! The errors-in-variables estimator's tests: the input Jacobian, the joint
//! residual's Jacobian and gradient against finite differences, the Schur
//! step against the dense step of all unknowns, and EIV with no input noise
//! against least squares.

use nalgebra::{DMatrix, DVector};

use super::*;
use crate::calibration::noise_model::NoiseModel;
use crate::calibration::Scaling;
use crate::sim::{curl_inputs, simulate, CurlOptions, Noise};

/// A small planar trial of the index finger with the paper's noise, and a
/// model whose base slope is not 1 (so the linear joint's input column is
/// tested too) with abduction swinging the base.
fn small_trial(poses: usize) -> (Model, Trial, Vec<f64>) {
    let model = Model::index_finger();
    let truth = Model::index_finger_truth();
    let curl = CurlOptions { poses, abduction: 0.1, ..CurlOptions::default() };
    let inputs = curl_inputs(&model, &curl);
    let trial = simulate(&model, &truth, &inputs, curl.rate_hz, Noise::PAPER, 3);
    (model, trial, truth)
}

#[test]
fn the_input_jacobian_matches_finite_differences() {
    let (model, trial, mut params) = small_trial(9);
    let m_index = model.parameter_index("m").unwrap();
    params[m_index] = 1.3;
    let k = model.n_inputs();
    let forward = model.forward_trig(&params, &trial.inputs, None);
    let jq = model.input_jacobian_from_forward(&params, &forward);
    let h = 1e-6;
    for p in 0..trial.len() {
        for i in 0..k {
            let mut plus = trial.inputs[p * k..(p + 1) * k].to_vec();
            let mut minus = plus.clone();
            plus[i] += h;
            minus[i] -= h;
            let fd = (model.endpoint(&params, &plus) - model.endpoint(&params, &minus)) / (2.0 * h);
            for c in 0..3 {
                let a = jq[(p * k + i) * 3 + c];
                assert!(
                    (a - fd[c]).abs() < 1e-5 * (1.0 + fd[c].abs()),
                    "pose {p} input {i} coord {c}: {a} vs {}",
                    fd[c]
                );
            }
        }
    }
}

/// The joint whitened residual r(phi_identified, q^) of every unknown
/// (`NoiseModel` σ > 0 inputs only), and its analytic Jacobian from D and J_q.
struct Joint<'a> {
    model: &'a Model,
    trial: &'a Trial,
    noise: NoiseModel,
    params: Vec<f64>,
    identified: Vec<usize>,
    noisy: Vec<usize>,
}

impl Joint<'_> {
    fn unknowns(&self) -> usize {
        self.identified.len() + self.noisy.len() * self.trial.len()
    }
    /// (params, q^) from the unknowns vector.
    fn split(&self, x: &DVector<f64>) -> (Vec<f64>, Vec<f64>) {
        let mut params = self.params.clone();
        for (c, &j) in self.identified.iter().enumerate() {
            params[j] = x[c];
        }
        let k = self.model.n_inputs();
        let mut q_hat = self.trial.inputs.clone();
        for p in 0..self.trial.len() {
            for (a, &i) in self.noisy.iter().enumerate() {
                q_hat[p * k + i] = x[self.identified.len() + p * self.noisy.len() + a];
            }
        }
        (params, q_hat)
    }
    fn start(&self, q_hat: &[f64]) -> DVector<f64> {
        let k = self.model.n_inputs();
        let mut x: Vec<f64> = self.identified.iter().map(|&j| self.params[j]).collect();
        for p in 0..self.trial.len() {
            x.extend(self.noisy.iter().map(|&i| q_hat[p * k + i]));
        }
        DVector::from_vec(x)
    }
    fn residual(&self, x: &DVector<f64>) -> DVector<f64> {
        let (params, q_hat) = self.split(x);
        let (k, st) = (self.model.n_inputs(), self.noise.position_mm);
        let mut r = Vec::new();
        for p in 0..self.trial.len() {
            let f = self.model.endpoint(&params, &q_hat[p * k..(p + 1) * k]);
            r.extend(((self.trial.measured[p] - f) / st).iter());
            for &i in &self.noisy {
                r.push((self.trial.inputs[p * k + i] - q_hat[p * k + i]) / self.noise.input_rad[i]);
            }
        }
        DVector::from_vec(r)
    }
    fn jacobian(&self, x: &DVector<f64>) -> DMatrix<f64> {
        let (params, q_hat) = self.split(x);
        let (k, l, st) = (self.model.n_inputs(), self.identified.len(), self.noise.position_mm);
        let (d, _) = self.model.identification_jacobian(&params, &q_hat, &self.identified);
        let forward = self.model.forward_trig(&params, &q_hat, None);
        let jq = self.model.input_jacobian_from_forward(&params, &forward);
        let rows = (3 + self.noisy.len()) * self.trial.len();
        let mut j = DMatrix::zeros(rows, self.unknowns());
        for p in 0..self.trial.len() {
            let row = p * (3 + self.noisy.len());
            for c in 0..3 {
                for col in 0..l {
                    j[(row + c, col)] = -d[(3 * p + c, col)] / st;
                }
                for (a, &i) in self.noisy.iter().enumerate() {
                    j[(row + c, l + p * self.noisy.len() + a)] = -jq[(p * k + i) * 3 + c] / st;
                }
            }
            for (a, &i) in self.noisy.iter().enumerate() {
                j[(row + 3 + a, l + p * self.noisy.len() + a)] = -1.0 / self.noise.input_rad[i];
            }
        }
        j
    }
}

fn joint<'a>(model: &'a Model, trial: &'a Trial) -> Joint<'a> {
    let noise = NoiseModel::paper(model);
    let noisy = (0..model.n_inputs()).filter(|&i| noise.input_rad[i] > 0.0).collect();
    Joint { model, trial, noise, params: model.nominal(), identified: model.identified(), noisy }
}

#[test]
fn the_joint_jacobian_and_gradient_match_finite_differences() {
    let (model, trial, _) = small_trial(7);
    let j = joint(&model, &trial);
    // Away from q^ = q, so the input terms are not zero.
    let mut x = j.start(&trial.inputs);
    for (n, v) in x.iter_mut().enumerate().skip(j.identified.len()) {
        *v += 0.01 * ((n as f64) * 0.7).sin();
    }
    let analytic = j.jacobian(&x);
    let r = j.residual(&x);
    let gradient = analytic.tr_mul(&r);
    for col in 0..j.unknowns() {
        let h = 1e-6 * x[col].abs().max(1.0);
        let (mut plus, mut minus) = (x.clone(), x.clone());
        plus[col] += h;
        minus[col] -= h;
        let (rp, rm) = (j.residual(&plus), j.residual(&minus));
        let fd = (&rp - &rm) / (2.0 * h);
        let err = (&fd - analytic.column(col)).amax();
        assert!(err < 1e-5 * (1.0 + fd.amax()), "column {col}: {err}");
        let fd_cost = 0.5 * (rp.norm_squared() - rm.norm_squared()) / (2.0 * h);
        assert!((fd_cost - gradient[col]).abs() < 1e-4 * (1.0 + gradient[col].abs()), "gradient {col}");
    }
}

#[test]
fn the_schur_step_equals_the_dense_step_of_all_unknowns() {
    let (model, trial, _) = small_trial(15);
    let j = joint(&model, &trial);
    // A first EIV step moves q^ off q; the second step is compared, from
    // that general point.
    let options =
        Options { method: Method::GaussNewton, estimator: Estimator::ErrorsInVariables, ..Options::default() };
    for scaling in Scaling::ALL {
        let mut cal = Calibration::new(model.clone(), trial.clone(), Options { scaling, ..options }).unwrap();
        cal.step().expect("a first step");
        let q_hat = cal.corrected_inputs().unwrap().to_vec();
        let j = Joint { params: cal.parameters().to_vec(), ..joint(&model, &trial) };
        let x = j.start(&q_hat);
        let jac = j.jacobian(&x);
        let r = j.residual(&x);
        // Gauss-Newton on every unknown at once: min ||r + J dx||.
        let dx = jac.svd(true, true).solve(&(-&r), 1e-14).unwrap();
        let (params, expected_q) = j.split(&(&x + dx));
        cal.step().expect("a second step");
        for (&jj, name) in j.identified.iter().zip(model.parameter_names(&j.identified)) {
            let (a, b) = (cal.parameters()[jj], params[jj]);
            assert!((a - b).abs() <= 1e-10 * (1.0 + b.abs()), "{scaling:?} {name}: {a} vs {b}");
        }
        let got = cal.corrected_inputs().unwrap();
        let worst = got.iter().zip(&expected_q).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
        assert!(worst <= 1e-10, "{scaling:?}: q^ differs by {worst}");
    }
    let _ = j;
}

#[test]
fn with_no_input_noise_errors_in_variables_is_least_squares() {
    let (model, trial, _) = small_trial(200);
    let mut ls = Calibration::new(model.clone(), trial.clone(), Options::default()).unwrap();
    ls.solve();
    let options = Options { estimator: Estimator::ErrorsInVariables, ..Options::default() };
    let mut eiv = Calibration::new(model.clone(), trial, options).unwrap();
    eiv.set_noise_model(Some(NoiseModel::named(&model, &[], 0.5).unwrap())).unwrap();
    assert_eq!(eiv.solve(), StopReason::Converged);
    assert_eq!(eiv.iterations(), ls.iterations());
    for &j in ls.identified() {
        let (a, b) = (eiv.parameters()[j], ls.parameters()[j]);
        assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{}: {a} vs {b}", model.parameter_name(j));
    }
    assert!(eiv.corrected_inputs().unwrap().iter().zip(&eiv.trial().inputs).all(|(a, b)| a == b));
    // Known noise: its standard errors are least squares' over s / σ_t.
    let chi = eiv.chi2_per_dof().unwrap().sqrt();
    for &j in ls.identified() {
        let (a, b) = (eiv.statistics().std_errors[j].unwrap(), ls.statistics().std_errors[j].unwrap());
        assert!((a * chi / b - 1.0).abs() < 1e-6, "{}: {a} x {chi} vs {b}", model.parameter_name(j));
    }
}

#[test]
fn errors_in_variables_lowers_its_cost_and_corrects_toward_the_truth() {
    let model = Model::index_finger();
    let truth = Model::index_finger_truth();
    let curl = CurlOptions { poses: 300, ..CurlOptions::default() };
    let exact = curl_inputs(&model, &curl);
    let trial = simulate(&model, &truth, &exact, curl.rate_hz, Noise::PAPER, 11);
    let options = Options { estimator: Estimator::ErrorsInVariables, ..Options::default() };
    let mut cal = Calibration::new(model.clone(), trial.clone(), options).unwrap();
    let mut cost = cal.fit().cost();
    while cal.step().is_some() {
        assert!(cal.fit().cost() <= cost, "an accepted step never raises the EIV cost");
        cost = cal.fit().cost();
    }
    assert_eq!(cal.stop_reason(), Some(StopReason::Converged));
    let chi2 = cal.chi2_per_dof().unwrap();
    assert!((0.85..1.15).contains(&chi2), "χ²/dof {chi2} with the right noise model");
    // The corrected angles are closer to the true ones than the glove's.
    let q_hat = cal.corrected_inputs().unwrap();
    let rms = |a: &[f64]| (a.iter().zip(&exact).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64).sqrt();
    assert!(rms(q_hat) < 0.8 * rms(&trial.inputs), "{} vs {}", rms(q_hat), rms(&trial.inputs));
}

#[test]
fn the_shifted_trigonometry_is_sin_cos_to_rounding() {
    let (model, trial, _) = small_trial(50);
    let cal = Calibration::new(model, trial.clone(), Options::default()).unwrap();
    let k = trial.input_names.len();
    for scale in [0.0, 1e-9, 0.01, 0.05, 0.099, 0.3] {
        let q_hat: Vec<f64> =
            trial.inputs.iter().enumerate().map(|(n, q)| q + scale * ((n as f64) * 1.7).sin()).collect();
        let got = cal.shifted_trig(&q_hat);
        // Only the inputs a measured joint reads (not the base, column 0).
        for (n, (&(s, c), q)) in got.iter().zip(&q_hat).enumerate().filter(|(n, _)| n % k != 0) {
            let (es, ec) = q.sin_cos();
            assert!((s - es).abs() < 4e-16 && (c - ec).abs() < 4e-16, "d {scale} at {n}: {s} {c} vs {es} {ec}");
        }
    }
}
