//! The JS and test adapters: the session as JSON (and CSV) text, and the
//! options and Monte Carlo settings read from JSON. Each call reads or
//! commands the session; nothing here is drawn.

use super::{AppState, SimulatedMotion};
use crate::calibration::settings::INPUT_NOISE;
use crate::calibration::{Calibration, Holdout, HoldoutBy, NoiseModel};
use crate::io::{Report, SelectionFile};
use crate::sim::settings as T;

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
        use crate::calibration::settings as S;
        let value: serde_json::Value = serde_json::from_str(json).map_err(|e| format!("options JSON: {e}"))?;
        let obj = value.as_object().ok_or("options JSON: expected an object such as {\"loss\": \"huber\"}")?;
        let mut options = *self.cal.options();
        let mut holdout = self.cal.holdout();
        let mut seed = holdout.map_or(S::HOLDOUT_SEED.count(), |h| h.seed);
        let mut fraction = holdout.map(|h| h.fraction);
        let mut by = holdout.map_or(HoldoutBy::Block, |h| h.by);
        let mut noise = NoiseEdit::default();
        let at = |e: String| format!("options JSON: {e}");
        for (k, v) in obj {
            match k.as_str() {
                "method" => options.method = S::METHOD.choice_from_json(v).map_err(at)?,
                "scaling" => options.scaling = S::SCALING.choice_from_json(v).map_err(at)?,
                "loss" => options.loss = S::LOSS.choice_from_json(v).map_err(at)?,
                "loss_scale" if v.is_null() => options.loss_scale = None,
                "loss_scale" => options.loss_scale = Some(S::LOSS_SCALE.from_json(v).map_err(at)?),
                "outlier_factor" => options.outlier_factor = S::OUTLIER_FACTOR.from_json(v).map_err(at)?,
                "max_iterations" => options.max_iterations = S::MAX_ITERATIONS.from_json(v).map_err(at)? as usize,
                "damping" => options.damping = S::DAMPING.from_json(v).map_err(at)?,
                "cost_tolerance" => options.cost_tolerance = S::COST_TOLERANCE.from_json(v).map_err(at)?,
                "parameter_tolerance" => {
                    options.parameter_tolerance = S::PARAMETER_TOLERANCE.from_json(v).map_err(at)?
                }
                "holdout" if v.is_null() || v.as_f64() == Some(0.0) => fraction = None,
                "holdout" => fraction = Some(S::HOLDOUT.from_json(v).map_err(at)?),
                "seed" => seed = S::HOLDOUT_SEED.count_from_json(v).map_err(at)?,
                "holdout_by" => by = S::HOLDOUT_BY.choice_from_json(v).map_err(at)?,
                "estimator" => options.estimator = S::ESTIMATOR.choice_from_json(v).map_err(at)?,
                "std_errors" => options.std_errors = S::STD_ERRORS.choice_from_json(v).map_err(at)?,
                "outlier_rule" if v.is_null() => options.outlier_rule = None,
                "outlier_rule" => options.outlier_rule = Some(S::OUTLIER_RULE.choice_from_json(v).map_err(at)?),
                "input_noise" => noise.input = Some(v.clone()),
                "position_noise" => noise.position = Some(S::POSITION_NOISE.from_json(v).map_err(at)?),
                "noise_model" if v.is_null() => noise.drop = true,
                other => {
                    let keys: Vec<&str> = S::SOLVER_SETTINGS
                        .iter()
                        .chain(&S::HOLDOUT_SETTINGS)
                        .chain(&S::OUTLIER_SETTINGS)
                        .chain(&S::NOISE_SETTINGS)
                        .map(|s| s.key)
                        .chain(["noise_model"])
                        .collect();
                    return Err(format!("options JSON: unknown key `{other}` ({})", keys.join(", ")));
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

    /// Simulates a trial as the simulate panel does (the JS API): `{"poses":
    /// 100000, "cycles": 200, "rate_hz": 25, "motion": "curl" | "curl_abduction" |
    /// "random", "abduction": 0.15, "noise_angle": 0.035, "noise_pos": 0.5,
    /// "outliers": 0.006, "seed": 1}`, every key optional (the panel's value).
    pub fn simulate_json(&mut self, json: &str) -> Result<(), String> {
        let value: serde_json::Value = serde_json::from_str(json).map_err(|e| format!("simulate JSON: {e}"))?;
        let obj = value.as_object().ok_or("simulate JSON: expected an object such as {\"poses\": 1000}")?;
        let mut s = self.simulate.clone();
        for (k, v) in obj {
            let Some(setting) = crate::settings::find(&T::SIMULATION_SETTINGS, k) else {
                if k == "motion" {
                    // `abduction` is the spelling this call took before the motions had one name.
                    let m = v.as_str().map(|m| if m == "abduction" { "curl_abduction" } else { m });
                    s.motion = m.and_then(|m| m.parse().ok()).ok_or_else(|| {
                        format!(
                            "simulate JSON: `motion` must be {}, not {v}",
                            crate::names::expected::<SimulatedMotion>()
                        )
                    })?;
                    continue;
                }
                let keys: Vec<&str> = T::SIMULATION_SETTINGS.iter().map(|s| s.key).chain(["motion"]).collect();
                return Err(format!("simulate JSON: unknown key `{k}` ({})", keys.join(", ")));
            };
            s.set(setting.key, setting.read_json(v).map_err(|e| format!("simulate JSON: {e}"))?);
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
                s.estimator = crate::calibration::settings::ESTIMATOR
                    .choice_from_json(v)
                    .map_err(|e| format!("Monte Carlo JSON: {e}"))?;
                continue;
            }
            let Some(setting) = crate::settings::find(&T::MONTECARLO_SETTINGS, k) else {
                let keys: Vec<&str> = T::MONTECARLO_SETTINGS.iter().map(|s| s.key).chain(["estimator"]).collect();
                return Err(format!("Monte Carlo JSON: unknown key `{k}` ({})", keys.join(", ")));
            };
            s.set(setting.key, setting.read_json(v).map_err(|e| format!("Monte Carlo JSON: {e}"))?);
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
            Some(v @ serde_json::Value::Number(_)) => {
                let rad = INPUT_NOISE.from_json(&v).map_err(|e| format!("options JSON: {e}"))?;
                noise = NoiseModel::uniform(model, rad, noise.position_mm);
            }
            Some(serde_json::Value::Object(map)) => {
                let mut list = Vec::new();
                for (name, v) in map {
                    let rad = INPUT_NOISE.from_json(&v).map_err(|e| format!("options JSON: `{name}`: {e}"))?;
                    list.push((name, rad));
                }
                noise = NoiseModel::named(model, &list, noise.position_mm).map_err(|e| format!("options JSON: {e}"))?;
            }
            Some(other) => {
                return Err(format!(
                    "options JSON: {} (or {{\"theta2\": 0.035, ...}})",
                    INPUT_NOISE.from_json(&other).err().unwrap_or_default()
                ))
            }
        }
        noise.check(model).map_err(|e| format!("options JSON: {e}"))?;
        Ok(Some(noise))
    }
}
