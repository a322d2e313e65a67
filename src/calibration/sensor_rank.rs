//! Which sensor gains and offsets a trial can identify (DESIGN §4.12).
//! D depends on the inputs and the parameters, not on the measured
//! fingertips, so the check needs only the glove's readings. A sensor
//! parameter that D cannot tell from the others (an offset of θ2 under
//! planar motion trades with θ0, the base's rotation about a parallel
//! axis) is fixed at its initial value, and the reason is given with its
//! numbers.

use super::analysis::{null_participation, Spectrum};
use super::jacobian::jacobian_of;
use crate::kinematics::Model;
use crate::trial::Trial;

/// A scaled D whose condition number exceeds this is numerically rank
/// deficient: no tracker's noise lets a fit tell its null direction.
pub const SENSOR_RANK_KAPPA: f64 = 1e8;
/// Most poses the check uses (evenly spaced).
const CHECK_POSES: usize = 2000;

/// The model with the unidentifiable sensor parameters fixed, and why each was.
pub fn fix_unidentifiable_sensors(model: &Model, inputs: &[f64]) -> (Model, Vec<String>) {
    let sensors: Vec<usize> =
        model.sensor_parameters().iter().flat_map(crate::kinematics::SensorParameters::indexes).collect();
    let k = model.n_inputs().max(1);
    let m = inputs.len() / k;
    if sensors.iter().all(|j| !model.parameters()[*j].identify) || m < 2 {
        return (model.clone(), Vec::new());
    }
    let step = m.div_ceil(CHECK_POSES).max(1);
    let poses: Vec<f64> = (0..m).step_by(step).flat_map(|p| inputs[p * k..(p + 1) * k].iter().copied()).collect();
    let n = poses.len() / k;
    let trial = Trial {
        name: String::new(),
        input_names: model.inputs().iter().map(|i| i.name.clone()).collect(),
        inputs: poses,
        measured: vec![nalgebra::Vector3::zeros(); n],
        time: (0..n).map(|p| p as f64).collect(),
    };
    let params = model.nominal();
    let mut identified = model.identified();
    let mut notes = Vec::new();
    loop {
        let mut d = jacobian_of(model, &params, &trial, &identified);
        // Column scaling: a gain in rad per count and a length in mm differ
        // by orders of magnitude that say nothing of identifiability.
        for mut c in d.column_iter_mut() {
            let n = c.norm();
            if n > 0.0 {
                c /= n;
            }
        }
        let s = Spectrum::of(d);
        let kappa = s.condition_number.unwrap_or(f64::INFINITY);
        if kappa <= SENSOR_RANK_KAPPA && s.rank == identified.len() {
            break;
        }
        // The smallest singular direction, and the sensor parameter it involves most.
        let last = s.v.ncols() - 1;
        let weight = if s.rank < identified.len() {
            null_participation(&s)
        } else {
            (0..s.v.nrows()).map(|r| s.v[(r, last)].abs()).collect()
        };
        let Some((c, _)) = (0..identified.len())
            .filter(|&c| sensors.contains(&identified[c]))
            .map(|c| (c, weight[c]))
            .max_by(|a, b| a.1.total_cmp(&b.1))
        else {
            break;
        };
        let mut partners: Vec<(usize, f64)> =
            (0..identified.len()).filter(|&r| r != c).map(|r| (r, s.v[(r, last)])).collect();
        partners.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
        let with: Vec<String> = partners
            .iter()
            .take(2)
            .filter(|p| p.1.abs() > 0.1)
            .map(|&(r, v)| format!("{v:+.2} {}", model.parameter_name(identified[r])))
            .collect();
        let kappa = if kappa.is_finite() {
            format!("a condition number of {kappa:.2e}")
        } else {
            "a zero singular value".into()
        };
        notes.push(format!(
            "{} is not identifiable from this trial and stays at its initial value: with it the column-scaled D has \
             {kappa}, its weakest direction {:+.2} {}{}{}",
            model.parameter_name(identified[c]),
            s.v[(c, last)],
            model.parameter_name(identified[c]),
            if with.is_empty() { "" } else { ", " },
            with.join(", ")
        ));
        identified.remove(c);
    }
    let mut fixed = model.clone();
    fixed.set_identified(&identified);
    (fixed, notes)
}
