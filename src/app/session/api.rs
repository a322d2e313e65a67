//! The JS and test adapters: the session as JSON (and CSV) text, and the
//! options and Monte Carlo settings read from JSON. Each call reads or
//! commands the session; nothing here is drawn.

use super::{AppState, SimulatedMotion};
use crate::calibration::{Calibration, Holdout, HoldoutBy, NoiseModel};
use crate::io::{Report, SelectionFile};

impl AppState {
    pub fn report_json(&self) -> String {
        Report::new(&self.cal).to_json()
    }

    /// The SVD behind Table 2, for the singular-vector explorer and the JS API:
    /// `{"planar": {...}, "identified": {...}}`, each with `parameters`,
    /// `singular_values` (largest first) and `right_singular_vectors` (entry k
    /// is v_k in the order of `parameters`, unit norm, any sign). `planar` is
    /// the unscaled D of the planar parameters at the initial estimate;
    /// `identified` the D of the identified set at the current parameters,
    /// scaled as selected (`scaling`).
    pub fn analysis_json(&self) -> String {
        let names = |idx: &[usize]| self.model().parameter_names(idx);
        let section = |idx: &[usize], s: &crate::calibration::Spectrum| {
            serde_json::json!({
                "parameters": names(idx),
                "singular_values": s.singular_values,
                "right_singular_vectors": (0..s.v.ncols()).map(|k| s.v.column(k).iter().copied().collect::<Vec<f64>>()).collect::<Vec<_>>(),
                "rank": s.rank,
                "condition_number": s.condition_number,
            })
        };
        let derived = self.derived();
        let mut identified = section(self.cal.identified(), &derived.identified_scaled);
        identified["scaling"] = serde_json::json!(self.cal.options().scaling.name());
        serde_json::json!({ "planar": section(&derived.planar_parameters, &derived.planar), "identified": identified })
            .to_string()
    }

    pub fn calibrated_model_json(&self) -> String {
        self.model().with_nominal(self.cal.parameters()).to_json()
    }

    pub fn residuals_csv(&self) -> String {
        crate::io::residuals_csv(&self.cal)
    }

    /// The explorer for the JS API and tests: the selection, the vector, the
    /// motion it causes at the peak of the swing, and the animation's state.
    pub fn explorer_json(&self) -> String {
        let e = &self.explorer;
        let selected = self.singular_vector().map(|sv| {
            // At amplitude 1, as the explorer's sentence.
            let motion = sv.motion_at_peak(self.model(), self.trial(), 1.0);
            serde_json::json!({
                "set": sv.set.name(),
                "k": sv.k + 1,
                "sigma": sv.sigma,
                "numerically_zero": sv.is_numerically_zero(),
                "parameters": sv.names,
                "vector": sv.v,
                "dominant": sv.dominant().iter().map(|&c| sv.names[c].clone()).collect::<Vec<_>>(),
                "trace_rms_mm": motion.trace_rms_mm,
                "trace_max_mm": motion.trace_max_mm,
                "joints_max_mm": motion.joints_max_mm,
                "sentence": sv.sentence(&motion, self.trial().len()),
            })
        });
        serde_json::json!({ "selected": selected, "amplitude": e.amplitude, "paused": e.paused, "phase": e.phase })
            .to_string()
    }

    /// The selection as `fingercal select --json` writes it (`calibrate --poses-from` reads it).
    pub fn selection_json(&self) -> String {
        let Some(s) = self.pose_selection_state() else { return "null".into() };
        let scaling = self.cal.options().scaling;
        SelectionFile::new(
            self.trial().name.clone(),
            self.model(),
            self.cal.identified(),
            scaling,
            &s.selection,
            s.seed,
        )
        .to_json()
    }

    /// Options by name, for the JS API: `{"loss": "huber", "holdout": 0.3}`.
    /// Keys: method (gn|lm), scaling (none|column|extremal), loss
    /// (linear|huber|cauchy), loss_scale (mm, or null for automatic),
    /// outlier_factor, max_iterations, holdout (a fraction in (0, 0.9], or
    /// 0 / null for none), holdout_by (block|random), seed, estimator
    /// (ls|eiv), std_errors (model|sandwich), outlier_rule (median|noise_model,
    /// null = automatic), input_noise (rad: one number for every glove input,
    /// or {"theta2": 0.035, ...}) and position_noise (mm); noise_model: null
    /// drops a noise model set. Any bad key or value is an error and changes
    /// nothing.
    pub fn set_options_json(&mut self, json: &str) -> Result<(), String> {
        let value: serde_json::Value = serde_json::from_str(json).map_err(|e| format!("options JSON: {e}"))?;
        let obj = value.as_object().ok_or("options JSON: expected an object such as {\"loss\": \"huber\"}")?;
        let mut options = *self.cal.options();
        let mut holdout = self.cal.holdout();
        let mut seed = holdout.map_or(1, |h| h.seed);
        let mut fraction = holdout.map(|h| h.fraction);
        let mut by = holdout.map_or(HoldoutBy::Block, |h| h.by);
        let mut noise = NoiseEdit::default();
        let num = |k: &str, v: &serde_json::Value| v.as_f64().ok_or(format!("options JSON: `{k}` must be a number"));
        for (k, v) in obj {
            match k.as_str() {
                "method" => options.method = named(k, v)?,
                "scaling" => options.scaling = named(k, v)?,
                "loss" => options.loss = named(k, v)?,
                "loss_scale" if v.is_null() => options.loss_scale = None,
                "loss_scale" => {
                    let x = num(k, v)?;
                    if !(x > 0.0 && x.is_finite()) {
                        return Err(format!("options JSON: `loss_scale` must be a number > 0 (mm), got {x}"));
                    }
                    options.loss_scale = Some(x);
                }
                "outlier_factor" => {
                    let x = num(k, v)?;
                    if !(x > 0.0 && x.is_finite()) {
                        return Err(format!("options JSON: `outlier_factor` must be a number > 0, got {x}"));
                    }
                    options.outlier_factor = x;
                }
                "max_iterations" => {
                    let x = v.as_u64().filter(|&n| (1..=100_000).contains(&n));
                    options.max_iterations =
                        x.ok_or("options JSON: `max_iterations` must be a whole number in 1-100000")? as usize;
                }
                "holdout" if v.is_null() => fraction = None,
                "holdout" => {
                    let x = num(k, v)?;
                    fraction = (x != 0.0).then_some(x);
                }
                "seed" => seed = v.as_u64().ok_or("options JSON: `seed` must be a whole number >= 0")?,
                "holdout_by" => by = named(k, v)?,
                "estimator" => options.estimator = named(k, v)?,
                "std_errors" => options.std_errors = named(k, v)?,
                "outlier_rule" if v.is_null() => options.outlier_rule = None,
                "outlier_rule" => options.outlier_rule = Some(named(k, v)?),
                "input_noise" => noise.input = Some(v.clone()),
                "position_noise" => noise.position = Some(num(k, v)?),
                "noise_model" if v.is_null() => noise.drop = true,
                other => {
                    return Err(format!(
                        "options JSON: unknown key `{other}` (method, scaling, loss, loss_scale, outlier_factor, \
                     max_iterations, holdout, holdout_by, seed, estimator, std_errors, outlier_rule, input_noise, \
                     position_noise, noise_model)"
                    ))
                }
            }
        }
        if let Some(f) = fraction {
            holdout = Some(Holdout::new(f, seed).map_err(|e| format!("options JSON: {e}"))?.by(by));
        } else {
            holdout = None;
        }
        let noise = noise.resolve(&self.cal)?;
        // Everything else is checked: a hold-out that fails changes nothing either.
        if holdout != self.cal.holdout() {
            self.running = false;
            self.cal.set_holdout(holdout).map_err(|e| e.to_string())?;
        }
        if noise.as_ref() != self.cal.given_noise_model() {
            self.running = false;
            self.cal.set_noise_model(noise).map_err(|e| format!("options JSON: {e}"))?;
        }
        self.set_options(options);
        Ok(())
    }

    /// The lesson (the JS API): the open step (1-based; null when closed),
    /// how many there are, the state the step declares, and the app's state
    /// now as a link, with the identified parameters and why the solver
    /// stopped.
    pub fn lesson_json(&self) -> String {
        let steps = &super::Lesson::builtin().steps;
        let names = self.model().parameter_names(self.cal.identified());
        serde_json::json!({
            "step": self.lesson_step.map(|k| k + 1),
            "steps": steps.len(),
            "state": self.lesson_step.and_then(|k| steps.get(k)).map(|s| s.state.clone()),
            "now": self.url_state().to_hash(),
            "identified": names,
            "stop_reason": self.cal.stop_reason().map(|r| r.describe()),
        })
        .to_string()
    }

    /// Opens lesson step k, 1-based, in its declared state (the JS API); 0 closes the lesson.
    pub fn open_lesson(&mut self, k: usize) -> Result<(), String> {
        let n = super::Lesson::builtin().steps.len();
        match k {
            0 => self.lesson_step = None,
            k if k <= n => self.open_lesson_step(k - 1),
            k => return Err(format!("the lesson has steps 1 to {n}, not {k}")),
        }
        Ok(())
    }

    /// Simulates a trial as the simulate panel does (the JS API): `{"poses":
    /// 100000, "cycles": 200, "rate_hz": 25, "motion": "curl" | "abduction" |
    /// "random", "abduction": 0.15, "noise_angle": 0.035, "noise_pos": 0.5,
    /// "outliers": 0.006, "seed": 1}`, every key optional (the panel's value).
    pub fn simulate_json(&mut self, json: &str) -> Result<(), String> {
        let value: serde_json::Value = serde_json::from_str(json).map_err(|e| format!("simulate JSON: {e}"))?;
        let obj = value.as_object().ok_or("simulate JSON: expected an object such as {\"poses\": 1000}")?;
        let mut s = self.simulate.clone();
        let num = |k: &str, v: &serde_json::Value| {
            v.as_f64()
                .filter(|x| x.is_finite() && *x >= 0.0)
                .ok_or(format!("simulate JSON: `{k}` must be a number >= 0"))
        };
        for (k, v) in obj {
            match k.as_str() {
                "poses" => {
                    let n = v.as_u64().filter(|&n| (10..=crate::limits::MAX_POSES as u64).contains(&n));
                    let msg =
                        format!("simulate JSON: `poses` must be a whole number in 10-{}", crate::limits::MAX_POSES);
                    s.poses = n.ok_or(msg)? as usize;
                }
                "cycles" => s.cycles = num(k, v)?,
                "rate_hz" => s.rate_hz = num(k, v)?.max(1e-3),
                "abduction" => s.abduction = num(k, v)?,
                "noise_angle" => s.noise.angle_rad = num(k, v)?,
                "noise_pos" => s.noise.position_mm = num(k, v)?,
                "outliers" => s.outliers = num(k, v)?.min(0.5),
                "seed" => s.seed = v.as_u64().ok_or("simulate JSON: `seed` must be a whole number >= 0")?,
                "motion" => {
                    s.motion = match v.as_str() {
                        Some("curl") => SimulatedMotion::Curl,
                        Some("abduction") => SimulatedMotion::CurlWithAbduction,
                        Some("random") => SimulatedMotion::Random,
                        _ => return Err("simulate JSON: `motion` must be curl, abduction or random".into()),
                    }
                }
                other => {
                    return Err(format!(
                        "simulate JSON: unknown key `{other}` (poses, cycles, rate_hz, motion, abduction, \
                         noise_angle, noise_pos, outliers, seed)"
                    ))
                }
            }
        }
        self.simulate = s;
        self.error = None;
        self.simulate();
        self.error.clone().map_or(Ok(()), Err)
    }

    /// Starts a Monte Carlo run (the JS API): `{"trials": 200, "poses": 500,
    /// "init_error": 0.8, "noise_angle": 0.035, "noise_pos": 0.5, "seed": 1,
    /// "estimator": "eiv"}`,
    /// every key optional. The model, identified set and options are the app's;
    /// the truth is the simulate panel's.
    pub fn start_montecarlo_json(&mut self, json: &str) -> Result<(), String> {
        let value: serde_json::Value = serde_json::from_str(json).map_err(|e| format!("Monte Carlo JSON: {e}"))?;
        let obj = value.as_object().ok_or("Monte Carlo JSON: expected an object")?;
        let mut s = self.montecarlo.settings;
        for (k, v) in obj {
            if k == "estimator" {
                let e = v.as_str().ok_or("Monte Carlo JSON: `estimator` must be a string (ls|eiv)")?;
                s.estimator = e.parse().map_err(|e| format!("Monte Carlo JSON: {e}"))?;
                continue;
            }
            let n = v.as_f64().ok_or(format!("Monte Carlo JSON: `{k}` must be a number"))?;
            let whole = v.as_u64().map(|x| x as usize);
            match k.as_str() {
                "trials" => s.trials = whole.ok_or("Monte Carlo JSON: `trials` must be a whole number")?,
                "poses" => s.poses = whole.ok_or("Monte Carlo JSON: `poses` must be a whole number")?,
                "seed" => s.seed = v.as_u64().ok_or("Monte Carlo JSON: `seed` must be a whole number")?,
                "init_error" if (0.0..1.0).contains(&n) => s.init_error = n,
                "noise_angle" if n >= 0.0 && n.is_finite() => s.noise.angle_rad = n,
                "noise_pos" if n >= 0.0 && n.is_finite() => s.noise.position_mm = n,
                "init_error" | "noise_angle" | "noise_pos" => return Err(format!("Monte Carlo JSON: bad `{k}`: {n}")),
                other => return Err(format!("Monte Carlo JSON: unknown key `{other}`")),
            }
        }
        let before = std::mem::replace(&mut self.montecarlo.settings, s);
        self.start_montecarlo();
        match self.montecarlo.error.clone() {
            // Refused settings change nothing.
            Some(e) => {
                self.montecarlo.settings = before;
                Err(e)
            }
            None => Ok(()),
        }
    }

    /// `{"running", "done", "total", "seconds", "cancelled", "result",
    /// "by_estimator"}` of the Monte Carlo window.
    pub fn montecarlo_json(&self) -> String {
        let mc = &self.montecarlo;
        let (done, total) = mc.progress().unwrap_or((0, 0));
        serde_json::json!({
            "running": mc.running(),
            "done": done,
            "total": total,
            "seconds": mc.result.as_ref().map(|r| r.1),
            "cancelled": mc.result.as_ref().map(|r| r.2),
            "result": mc.result.as_ref().map(|r| &r.0),
            // The last complete run of each estimator (the window's side-by-side table).
            "by_estimator": mc.by_estimator.iter().map(|(s, r)| (s.estimator.name(), r)).collect::<std::collections::BTreeMap<_, _>>(),
        })
        .to_string()
    }
}

/// A named choice (`Method`, `Scaling`, ...) of `set_options_json`.
fn named<T: std::str::FromStr<Err = String>>(k: &str, v: &serde_json::Value) -> Result<T, String> {
    let s = v.as_str().ok_or(format!("options JSON: `{k}` must be a string"))?;
    s.parse().map_err(|e| format!("options JSON: {e}"))
}

/// The noise-model keys of `set_options_json`, applied together.
#[derive(Default)]
struct NoiseEdit {
    input: Option<serde_json::Value>,
    position: Option<f64>,
    drop: bool,
}

impl NoiseEdit {
    /// The noise model to set: the one given edited by these keys (from the
    /// paper's when none is given and a key names one), or none.
    fn resolve(self, cal: &Calibration) -> Result<Option<NoiseModel>, String> {
        let model = cal.model();
        if self.drop {
            return Ok(None);
        }
        if self.input.is_none() && self.position.is_none() {
            return Ok(cal.given_noise_model().cloned());
        }
        let mut noise = cal.given_noise_model().cloned().unwrap_or_else(|| NoiseModel::paper(model));
        if let Some(p) = self.position {
            noise.position_mm = p;
        }
        match self.input {
            None => {}
            Some(serde_json::Value::Number(n)) => {
                let rad = n.as_f64().unwrap_or(f64::NAN);
                noise = NoiseModel::uniform(model, rad, noise.position_mm);
            }
            Some(serde_json::Value::Object(map)) => {
                let mut list = Vec::new();
                for (name, v) in map {
                    let rad = v.as_f64().ok_or(format!("options JSON: `input_noise.{name}` must be a number (rad)"))?;
                    list.push((name, rad));
                }
                noise = NoiseModel::named(model, &list, noise.position_mm).map_err(|e| format!("options JSON: {e}"))?;
            }
            Some(_) => return Err("options JSON: `input_noise` must be a number or {\"theta2\": 0.035, ...}".into()),
        }
        noise.check(model).map_err(|e| format!("options JSON: {e}"))?;
        Ok(Some(noise))
    }
}
