//! The checks behind the exercises: each computes the right answer from
//! the live engine when the student presses Check, so an exercise stays
//! right when a teacher changes its trial or state. A check works on
//! clones of the calibration: the state the student sees is not changed
//! (the section 3.6 run is left in the Monte Carlo window, which the reveal
//! opens).

use nalgebra::{DMatrix, Vector3};

use super::exercises::{Check, SpectrumOf};
use super::found::{found, round, solved};
pub use super::found::{Found, Truth};
use super::worked;
use crate::app::session::{AppState, MonteCarloSettings};
use crate::calibration::{
    compare, criterion_of, cycle_length, jacobian_of, largest_tip_motion, min_poses, planar_spectrum, pose_count_point,
    random_criteria, scaled_jacobian, select_poses, Calibration, Criterion, Scaling, EXTREMAL_POSES,
};
use crate::sim::{curl_inputs, montecarlo, simulate, CurlOptions};

/// A column this small against the largest is zero.
const ZERO_COLUMN: f64 = 1e-12;

fn column_norms(d: &DMatrix<f64>) -> Vec<f64> {
    (0..d.ncols()).map(|c| d.column(c).norm()).collect()
}

/// The names whose norms are zero against the largest, and a sentence.
fn zero_names(state: &AppState, norms: &[f64], what: &str) -> (Vec<String>, String) {
    let max = norms.iter().copied().fold(0.0, f64::max);
    let zero: Vec<usize> = (0..norms.len()).filter(|&j| norms[j] <= ZERO_COLUMN * max).collect();
    let names = state.model().parameter_names(&zero);
    let smallest = (0..norms.len())
        .filter(|j| !zero.contains(j))
        .min_by(|&a, &b| norms[a].total_cmp(&norms[b]))
        .map_or(String::new(), |j| {
            format!("; the smallest of the rest is {}'s, {:.3}", state.model().parameter_name(j), norms[j])
        });
    (names, format!("{what}: zero for {}{smallest}.", state.model().parameter_names(&zero).join(", ")))
}

/// Runs a check. `poses` is the student's list (the poses kind); a
/// control check judges the state as it is.
pub fn run_check(state: &mut AppState, check: &Check, poses: &[usize]) -> Result<Found, String> {
    use Check as C;
    match check {
        C::NeverMovesTip => never_moves_tip(state),
        C::ZeroColumns => {
            let all: Vec<usize> = (0..state.model().n_parameters()).collect();
            let d = jacobian_of(state.model(), state.cal.parameters(), state.trial(), &all);
            let what = format!("Column norms of D over this trial's {} poses", state.trial().len());
            let (names, detail) = zero_names(state, &column_norms(&d), &what);
            found(Truth::Parameters(names), detail)
        }
        C::ZeroSingularValues(of) => zero_singular_values(state, *of),
        C::FirstRemoved => {
            let r = state.compute_reduction();
            let first = r.steps.first().ok_or("the reduction removes nothing: D is full rank already")?;
            let detail = format!("Under the rule `{}`: {}.", r.rule.name(), first.why);
            found(Truth::Parameters(vec![first.removed.clone()]), detail)
        }
        C::SigmaMinGrowth => sigma_min_growth(state),
        C::RmsVsPaperSet => rms_vs_paper_set(state),
        C::IdentifiedFullRank => identified_full_rank(state),
        C::ScalingChangesFit => scaling_changes_fit(state),
        C::KappaBelow(k) => {
            let kappa = state.cal.statistics().condition_number;
            let now = kappa.map_or("infinite (rank deficient)".into(), |x| format!("{x:.3}"));
            let scaling = state.cal.options().scaling.name();
            found(Truth::Judged(kappa.is_some_and(|x| x < *k)), format!("With scaling {scaling}, κ is {now}."))
        }
        C::ArrowDirection(name) => arrow_direction(state, name),
        C::ConditioningTrend(n) => conditioning_trend(state, *n),
        C::McSpreadRatio(name, m1, m2) => mc_spread_ratio(state, name, *m1, *m2),
        C::O1BeatsRandom => o1_beats_random(state, poses),
        C::Section36Claims(percent) => section36_claims(state, *percent),
        C::ConvergedRms => {
            let solved = solved(&state.cal);
            let detail = format!("The fit stopped after {} iterations.", solved.iterations());
            found(Truth::Number(round(solved.fit().rms_mm, 3)), detail)
        }
        C::ConvergedIterations => {
            let solved = solved(&state.cal);
            let stop = solved.stop_reason().map_or("it did not stop".into(), |r| r.describe());
            let detail = format!("The fit stopped ({stop}) at an RMS of {:.3} mm.", solved.fit().rms_mm);
            found(Truth::Number(solved.iterations() as f64), detail)
        }
        C::VafFromTable4 => vaf_from_table_4(),
        C::CompareSignificant(name) => compare_significant(state, name),
        C::ResidualPattern => residual_pattern(state),
        C::ExtremalFactor(name) => worked::extremal_factor(state, name),
        C::SystematicGlove => worked::systematic_glove(state),
        C::KappaWithJointRange(share) => worked::kappa_with_joint_range(state, *share),
        C::DhOffsetJump(tilt) => worked::dh_offset_jump(state, *tilt),
        C::UnidentifiableSensors => {
            let model = state.model();
            if model.sensor_parameters().is_empty() {
                return Err("the model has no sensor gains or offsets: give the state sensors=identify".into());
            }
            let (fixed, notes) = crate::calibration::fix_unidentifiable_sensors(model, &state.trial().inputs);
            let names: Vec<String> = model
                .sensor_parameters()
                .iter()
                .flat_map(crate::kinematics::SensorParameters::indexes)
                .filter(|&j| model.parameters()[j].identify && !fixed.parameters()[j].identify)
                .map(|j| model.parameter_name(j).to_string())
                .collect();
            let detail = if notes.is_empty() {
                "Every sensor parameter is identifiable here.".into()
            } else {
                notes.join(". ") + "."
            };
            found(Truth::Parameters(names), detail)
        }
    }
}

fn never_moves_tip(state: &AppState) -> Result<Found, String> {
    let norms = largest_tip_motion(state.model(), state.cal.parameters());
    let what = format!("The largest tip motion per unit change over {EXTREMAL_POSES} random poses");
    let (names, detail) = zero_names(state, &norms, &what);
    found(Truth::Parameters(names), detail)
}

fn zero_singular_values(state: &AppState, of: SpectrumOf) -> Result<Found, String> {
    let (n, rank, smallest) = match of {
        SpectrumOf::Planar => {
            let d = state.derived();
            let s = &d.planar;
            (s.singular_values.len(), s.rank, s.singular_values.last().copied())
        }
        SpectrumOf::Identified => {
            let st = state.cal.statistics();
            (state.cal.identified().len(), st.rank, st.singular_values.last().copied())
        }
    };
    let which = if of == SpectrumOf::Planar { "planar" } else { "identified" };
    let detail = format!(
        "The {which} D has {n} singular values and rank {rank}; the smallest is {:.2e}.",
        smallest.unwrap_or(0.0)
    );
    found(Truth::Number((n - rank) as f64), detail)
}

/// The smallest planar singular value of a curl with abduction amplitude `a`.
fn planar_sigma_min(state: &AppState, a: f64) -> f64 {
    let s = &state.simulate;
    let model = state.model();
    let curl = CurlOptions { poses: s.poses.max(20), cycles: s.cycles, abduction: a, ..CurlOptions::default() };
    let trial = simulate(model, &s.truth, &curl_inputs(model, &curl), curl.rate_hz, s.noise, s.seed);
    let planar = planar_spectrum(model, state.cal.initial_parameters(), &trial);
    if planar.rank < planar.singular_values.len() {
        0.0
    } else {
        planar.singular_values.last().copied().unwrap_or(0.0)
    }
}

fn sigma_min_growth(state: &AppState) -> Result<Found, String> {
    let (small, big) = (planar_sigma_min(state, 0.02), planar_sigma_min(state, 0.15));
    let detail = format!("Smallest planar singular value: {small:.3e} at 0.02 rad, {big:.3e} at 0.15 rad.");
    if small <= 0.0 {
        return found(Truth::Option("none".into()), detail);
    }
    let ratio = (big / small).max(f64::MIN_POSITIVE);
    let key = [("flat", 1.0f64), ("linear", 7.5), ("quadratic", 56.25)]
        .into_iter()
        .min_by(|a, b| (ratio.ln() - a.1.ln()).abs().total_cmp(&(ratio.ln() - b.1.ln()).abs()))
        .map_or("flat", |(k, _)| k);
    found(Truth::Option(key.into()), format!("{detail} The ratio is {ratio:.1}."))
}

fn rms_vs_paper_set(state: &AppState) -> Result<Found, String> {
    let n = state.cal.identified().len();
    let rank = state.cal.statistics().rank;
    if rank < n {
        return found(Truth::Option("rank_deficient".into()), format!("D of these {n} has rank {rank}."));
    }
    let r = state.compute_reduction();
    let mut paper = state.cal.clone();
    paper.set_problem(state.cal.initial_parameters().to_vec(), r.remaining.clone()).map_err(|e| e.to_string())?;
    paper.solve();
    let mut ours = state.cal.clone();
    ours.reset();
    ours.solve();
    let (a, b) = (ours.fit().rms_mm, paper.fit().rms_mm);
    let key = if (a - b).abs() <= 0.001 {
        "same"
    } else if a > b {
        "higher"
    } else {
        "lower"
    };
    let names = state.model().parameter_names(&r.remaining).join(", ");
    found(Truth::Option(key.into()), format!("RMS {a:.4} mm with this set, {b:.4} mm with the reduction's ({names})."))
}

fn identified_full_rank(state: &AppState) -> Result<Found, String> {
    let planar = state.model().planar_parameters();
    let ids = state.cal.identified();
    let planar_rank = state.derived().planar.rank;
    let rank = state.cal.statistics().rank;
    let ok = ids.iter().all(|j| planar.contains(j)) && ids.len() == planar_rank && rank == ids.len();
    let names = state.model().parameter_names(ids).join(", ");
    let detail = format!(
        "You identify {} ({names}); the planar D has rank {planar_rank}, and this set's D rank {rank}.",
        ids.len()
    );
    found(Truth::Judged(ok), detail)
}

fn scaling_changes_fit(state: &AppState) -> Result<Found, String> {
    let fits: Vec<(Scaling, Calibration)> = Scaling::ALL
        .iter()
        .map(|&scaling| {
            let mut c = state.cal.clone();
            c.set_options(crate::calibration::Options { scaling, ..*state.cal.options() });
            c.solve();
            (scaling, c)
        })
        .collect();
    if let Some((s, c)) = fits.iter().find(|(_, c)| !c.converged()) {
        let why = c.stop_reason().map_or("not stopped".into(), |r| r.describe().to_string());
        return found(Truth::Option("rank_deficient".into()), format!("With scaling {}: {why}.", s.name()));
    }
    let reference = &fits.iter().find(|(s, _)| *s == Scaling::Extremal).ok_or("no extremal fit")?.1;
    let t = state.cal.extremal_factors();
    let worst = fits
        .iter()
        .flat_map(|(_, c)| state.cal.identified().iter().map(move |&j| (c.parameters()[j], j)))
        .map(|(v, j)| (v - reference.parameters()[j]).abs() / t[j].max(f64::MIN_POSITIVE))
        .fold(0.0, f64::max);
    let key = if worst <= 1e-3 { "same" } else { "different" };
    let detail = format!(
        "Fitted under none, column and extremal scaling, the parameters differ by at most {worst:.1e} of their \
         extremal factors."
    );
    found(Truth::Option(key.into()), detail)
}

fn arrow_direction(state: &AppState, name: &str) -> Result<Found, String> {
    let model = state.model();
    let j = model.parameter_index(name).ok_or(format!("no parameter `{name}` in this model"))?;
    let p = state.playback.pose.min(state.trial().len().saturating_sub(1));
    let inputs = state.trial().pose(p);
    let mut out = vec![Vector3::zeros(); model.n_parameters()];
    model.pose_jacobian(state.cal.parameters(), inputs, &mut out);
    let column = out[j];
    let frames = model.frames(state.cal.parameters(), inputs);
    if frames.len() < 3 || column.norm() == 0.0 {
        return Err(format!("{name} does not move the tip at pose {p}"));
    }
    let tip = frames[frames.len() - 1].origin;
    let directions: Vec<(&str, Vector3<f64>)> = vec![
        ("z-1", Vector3::z()),
        ("z0", frames[1].z()),
        ("z1", frames[2].z()),
        ("link2", frames.get(3).map_or(Vector3::zeros(), |f| f.origin - frames[2].origin)),
        ("tip_from_tracker", tip),
        ("around_z-1", Vector3::z().cross(&tip)),
        ("around_z1", frames[2].z().cross(&(tip - frames[2].origin))),
    ];
    let cosine =
        |v: &Vector3<f64>| if v.norm() > 0.0 { (column.dot(v) / (column.norm() * v.norm())).abs() } else { 0.0 };
    let (key, cos) =
        directions.iter().map(|(k, v)| (*k, cosine(v))).max_by(|a, b| a.1.total_cmp(&b.1)).ok_or("no direction")?;
    let words = match key {
        "z-1" => "the tracker's z axis",
        "z0" => "the base axis z_0",
        "z1" => "the MCP flexion axis z_1",
        "link2" => "the proximal phalanx",
        "tip_from_tracker" => "the line from the tracker to the tip",
        "around_z-1" => "the circle about the tracker's z axis",
        _ => "the circle about the MCP flexion axis",
    };
    let detail = format!(
        "At pose {p}, {name}'s column of C_p is {:.3} mm long per unit and lies along {words} (|cos| = {cos:.3}).",
        column.norm()
    );
    found(Truth::Option(key.into()), detail)
}

fn conditioning_trend(state: &AppState, counts: [usize; 3]) -> Result<Found, String> {
    let cal = &state.cal;
    let extremal: Vec<f64> = cal.identified().iter().map(|&j| cal.extremal_factors()[j]).collect();
    let points: Vec<_> =
        counts.iter().map(|&n| pose_count_point(cal.jacobian(), n, cal.options().scaling, &extremal)).collect();
    let both: Vec<(Option<f64>, Option<f64>)> =
        points.iter().map(|p| (p.condition_number, p.observability_index)).collect();
    let k: Vec<Option<f64>> = both.iter().map(|b| b.0).collect();
    let shown: Vec<String> = counts
        .iter()
        .zip(&both)
        .map(|(n, (x, o))| {
            let kappa = x.map_or("rank deficient".into(), |x| format!("κ {x:.3}"));
            format!("{n} poses: {kappa}, O1 {:.4}", o.unwrap_or(0.0))
        })
        .collect();
    let detail = format!("The scaled D of {}.", shown.join("; "));
    let [Some(a), Some(b), Some(c)] = [k[0], k[1], k[2]] else {
        return found(Truth::Option("rank_deficient".into()), detail);
    };
    let trend = |from: f64, to: f64| {
        if to < 0.9 * from {
            "falls"
        } else if to > 1.1 * from {
            "rises"
        } else {
            "flat"
        }
    };
    found(Truth::Option(format!("{}_{}", trend(a, b), trend(b, c))), detail)
}

/// The Monte Carlo of the window's settings with `poses` poses, on the
/// identified set of the loaded model.
fn montecarlo_at(state: &AppState, poses: usize) -> Result<crate::sim::MonteCarlo, String> {
    let mut model = state.model().clone();
    model.set_identified(state.cal.identified());
    let opts = MonteCarloSettings { poses, ..state.montecarlo.settings }.options(*state.cal.options());
    opts.check(&model).map_err(|e| e.to_string())?;
    Ok(montecarlo(&model, &state.simulate.truth, &opts, &|| {}))
}

/// The spread's ratio; the second run stays in the Monte Carlo window.
fn mc_spread_ratio(state: &mut AppState, name: &str, m1: usize, m2: usize) -> Result<Found, String> {
    let spread = |mc: &crate::sim::MonteCarlo, m: usize| -> Result<f64, String> {
        mc.parameters
            .get(name)
            .and_then(|p| p.std_error)
            .filter(|s| *s > 0.0)
            .ok_or(format!("{name} is not identified, or no trial of {m} poses converged"))
    };
    let started = crate::app::platform::now_ms();
    let a = spread(&montecarlo_at(state, m1)?, m1)?;
    let second = montecarlo_at(state, m2)?;
    let b = spread(&second, m2)?;
    state.montecarlo.result = Some((second, (crate::app::platform::now_ms() - started) / 1e3, false));
    let trials = state.montecarlo.settings.trials;
    let detail = format!("Over {trials} simulated trials, {name}'s spread is {a:.4} at {m1} poses and {b:.4} at {m2}.");
    found(Truth::Number(round(a / b, 3)), detail)
}

fn o1_beats_random(state: &AppState, poses: &[usize]) -> Result<Found, String> {
    let cal = &state.cal;
    let mut list: Vec<usize> = poses.iter().copied().filter(|&p| p < cal.trial().len()).collect();
    list.sort_unstable();
    list.dedup();
    let need = min_poses(cal.identified().len());
    if list.len() < need {
        let detail = format!("You picked {} distinct poses; {need} at least are needed for 9 parameters.", list.len());
        return found(Truth::Judged(false), detail);
    }
    let (model, initial, scaling) = (cal.model(), cal.initial_parameters(), cal.options().scaling);
    // One D for the student's poses and the random sets: select_for_trial's.
    let d = scaled_jacobian(model, initial, cal.trial(), cal.identified(), scaling).dh;
    let ours = criterion_of(&d, &list, Criterion::O1).unwrap_or(0.0);
    let seed = crate::app::session::SELECTION_SEED;
    let best = select_poses(&d, list.len(), Criterion::O1, seed).map_err(|e| e.to_string())?.value.unwrap_or(0.0);
    // The bar is chance's 90th percentile, not its median: random clicks
    // beat the median half the time.
    let mut random = random_criteria(&d, list.len(), Criterion::O1, seed);
    random.sort_by(f64::total_cmp);
    let bar = random.get(random.len() * 9 / 10).copied().unwrap_or(f64::INFINITY);
    let beaten = random.iter().filter(|&&r| r < ours).count();
    let detail = format!(
        "O1 of your {} poses is {ours:.4}: it beats {beaten} of {} random sets of as many (the bar is 90 %, \
         {bar:.4}); the selection's is {best:.4}.",
        list.len(),
        random.len()
    );
    found(Truth::Judged(ours > bar), detail)
}

fn section36_claims(state: &mut AppState, percent: f64) -> Result<Found, String> {
    let started = crate::app::platform::now_ms();
    let mc = montecarlo_at(state, state.montecarlo.settings.poses)?;
    let units: Vec<(String, String)> =
        state.model().parameters().iter().map(|p| (p.name.clone(), p.unit.clone())).collect();
    let unit = |n: &str| units.iter().find(|(a, _)| a == n).map_or("", |(_, u)| u.as_str()).to_string();
    let worst = |u: &str| {
        mc.parameters.iter().filter(|(n, _)| unit(n) == u).filter_map(|(_, p)| p.mean_abs_error).fold(0.0, f64::max)
    };
    let (angle, length) = (worst("rad"), worst("mm"));
    let holds =
        [("convergence", 100.0 * mc.convergence_rate >= percent), ("angles", angle < 0.036), ("lengths", length < 0.5)];
    let named: Vec<&str> = holds.iter().filter(|(_, h)| *h).map(|(n, _)| *n).collect();
    let key = match named.len() {
        3 => "all".to_string(),
        0 => "none".to_string(),
        _ => named.join("+"),
    };
    let detail = format!(
        "Over {} trials: {:.0} % converged; the worst mean angle error is {angle:.4} rad, the worst mean length \
         error {length:.3} mm.",
        mc.trials,
        100.0 * mc.convergence_rate
    );
    let secs = (crate::app::platform::now_ms() - started) / 1e3;
    state.montecarlo.result = Some((mc, secs, false));
    found(Truth::Option(key), detail)
}

fn compare_significant(state: &AppState, name: &str) -> Result<Found, String> {
    let other = state.compare.as_ref().ok_or("no trial is compared: the exercise's state names one")?;
    let c = compare(&solved(&state.cal), &solved(&other.cal)).map_err(|e| e.to_string())?;
    let p = c.parameters.iter().find(|p| p.name == name).ok_or(format!("{name} is not identified"))?;
    let key = match p.significant {
        Some(false) => "explained",
        Some(true) => "not_explained",
        None => "no_se",
    };
    let se = p.std_error.map_or("no standard error".into(), |s| format!("2 se = {:.3} {}", 2.0 * s, p.unit));
    let detail =
        format!("{name}: {:.3} against {:.3} {}, a difference of {:.3} ({se}).", p.a, p.b, p.unit, p.difference);
    found(Truth::Option(key.into()), detail)
}

fn residual_pattern(state: &AppState) -> Result<Found, String> {
    let c = solved(&state.cal);
    let e = &c.fit().errors;
    let Some(cycle) = cycle_length(c.trial()).filter(|&n| n < e.len()) else {
        return found(Truth::Option("mixed".into()), "The motion does not repeat: no cycle to compare.".into());
    };
    let m = e.len() - cycle;
    let same: f64 = (0..m).map(|p| e[p].dot(&e[p + cycle])).sum();
    let power: f64 = (0..m).map(|p| e[p].norm_squared()).sum::<f64>().max(f64::MIN_POSITIVE);
    let r = same / power;
    let key = if r >= 0.5 {
        "repeats"
    } else if r < 0.2 {
        "white"
    } else {
        "mixed"
    };
    let detail = format!(
        "After the fit (RMS {:.3} mm), the errors one cycle ({cycle} poses) apart correlate at r = {r:.2}.",
        c.fit().rms_mm
    );
    found(Truth::Option(key.into()), detail)
}

/// Table 4's final RMS on the spread its initial column implies, as a VAF.
fn vaf_from_table_4() -> Result<Found, String> {
    use crate::paper::{TABLE_4_FIT_AFTER, TABLE_4_FIT_BEFORE};
    let spread = crate::calibration::spread_from_vaf(TABLE_4_FIT_BEFORE.0, TABLE_4_FIT_BEFORE.1)
        .ok_or("Table 4's initial VAF implies no spread")?;
    let vaf = crate::calibration::vaf_from_spread(TABLE_4_FIT_AFTER.0, spread).ok_or("no VAF")?;
    let detail = format!(
        "{:.2} mm at {:.1} % means the tip's positions spread {spread:.2} mm about their mean; {:.2} mm on \
         that spread leaves {vaf:.2} %.",
        TABLE_4_FIT_BEFORE.0, TABLE_4_FIT_BEFORE.1, TABLE_4_FIT_AFTER.0
    );
    found(Truth::Number(round(vaf, 1)), detail)
}
