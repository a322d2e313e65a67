//! The browser entry point and the JS API for embedding and tests:
//! `start(canvas_id)`, `load_trial_csv(text)`, `step()`, `run()`, `reset()`,
//! `report_json()`, `frame_stats_json()`, `layout_json()`, `time_solve_json(n)`,
//! for judging a fit `set_options_json(json)`, `residuals_csv()`,
//! `select_pose(p)`, `selected_pose()`, `exclude_pose(p, on)`,
//! `compare_sample(k)` and `compare_json()`, and for experiment design
//! `selection_json()`, `load_model_json(text)`, `start_montecarlo(json)`,
//! `cancel_montecarlo()`, `montecarlo_json()` and `time_montecarlo_json(n)`,
//! and for teaching `analysis_json()`, `select_singular_value(set, k)` and
//! `explorer_json()`, and for lab recordings `add_lab_file(name, bytes)`,
//! `lab_json()`, `trial_csv()` and `simulate_json(json)`, and for class mode
//! `class_link(json)`, `join_class(name)`, `class_json()`,
//! `class_record_json()`, `teacher_json()` and `teacher_csv()`.

use std::cell::RefCell;

use wasm_bindgen::prelude::*;
use wasm_bindgen::JsCast;

use crate::app::FingercalApp;

thread_local! {
    static RUNNER: RefCell<Option<eframe::WebRunner>> = const { RefCell::new(None) };
}

fn with_app<R>(f: impl FnOnce(&mut FingercalApp) -> R) -> Result<R, JsValue> {
    RUNNER.with(|r| {
        let r = r.borrow();
        let runner = r.as_ref().ok_or_else(|| JsValue::from_str("fingercal is not started: call start(canvas_id)"))?;
        let mut app =
            runner.app_mut::<FingercalApp>().ok_or_else(|| JsValue::from_str("fingercal is busy or has stopped"))?;
        let out = f(&mut app);
        app.ctx.request_repaint();
        Ok(out)
    })
}

/// Starts the app on the canvas with this id. WebGPU is used where the browser
/// has an adapter, WebGL2 otherwise.
#[wasm_bindgen]
pub async fn start(canvas_id: String) -> Result<(), JsValue> {
    let _ = eframe::WebLogger::init(log::LevelFilter::Warn);
    let canvas = web_sys::window()
        .and_then(|w| w.document())
        .and_then(|d| d.get_element_by_id(&canvas_id))
        .ok_or_else(|| JsValue::from_str(&format!("no element with id `{canvas_id}`")))?
        .dyn_into::<web_sys::HtmlCanvasElement>()
        .map_err(|_| JsValue::from_str(&format!("`{canvas_id}` is not a canvas")))?;
    let runner = eframe::WebRunner::new();
    RUNNER.with(|r| *r.borrow_mut() = Some(runner.clone()));
    let app = |cc: &eframe::CreationContext<'_>| -> Result<Box<dyn eframe::App>, _> {
        let mut app = FingercalApp::new(cc);
        app.remember_settings();
        app.remember_exercises();
        Ok(Box::new(app))
    };
    runner.start(canvas, eframe::WebOptions::default(), Box::new(app)).await
}

/// Which graphics backend is in use ("webgpu" or "gl"), once started.
#[wasm_bindgen]
pub fn backend() -> Result<String, JsValue> {
    with_app(|a| a.backend.clone())
}

/// Loads a trial from CSV (or JSON) text. On error the loaded trial stays and
/// the message is both shown in the app and thrown.
#[wasm_bindgen]
pub fn load_trial_csv(text: String) -> Result<(), JsValue> {
    with_app(|a| a.load_trial(text.as_bytes(), "trial.csv"))?.map_err(|e| JsValue::from_str(&e))
}

/// Loads another chain from model JSON text (a trial of it is simulated if
/// the loaded one does not fit). On error the app is unchanged and it throws.
#[wasm_bindgen]
pub fn load_model_json(text: String) -> Result<(), JsValue> {
    with_app(|a| a.state.load_model(text.as_bytes(), "model.json"))?.map_err(|e| JsValue::from_str(&e))
}

/// The last pose selection (*Select poses*), as `fingercal select --json`
/// writes it, or null.
#[wasm_bindgen]
pub fn selection_json() -> Result<String, JsValue> {
    with_app(|a| a.state.selection_json())
}

/// One calibration step; false once the solver has stopped.
#[wasm_bindgen]
pub fn step() -> Result<bool, JsValue> {
    with_app(|a| a.state.step())
}

/// Runs to convergence; returns why the solver stopped.
#[wasm_bindgen]
pub fn run() -> Result<String, JsValue> {
    with_app(|a| {
        a.state.run_to_end();
        a.state.cal.stop_reason().map_or("not stopped", |r| r.describe()).to_string()
    })
}

/// A lab recording (a marker file or a glove log, told apart by its
/// contents) for the alignment view; once both are given they are imported.
#[wasm_bindgen]
pub fn add_lab_file(name: String, bytes: Vec<u8>) -> Result<(), JsValue> {
    with_app(|a| a.state.add_lab_bytes(&name, bytes))?.map_err(|e| JsValue::from_str(&e))
}

/// The alignment view's state: files, labels, report, cost curve, error.
#[wasm_bindgen]
pub fn lab_json() -> Result<String, JsValue> {
    with_app(|a| a.state.lab_json())
}

/// The loaded trial as our CSV (DESIGN §4.1).
#[wasm_bindgen]
pub fn trial_csv() -> Result<String, JsValue> {
    with_app(|a| a.state.trial().to_csv(""))
}

/// The lesson: `{step, steps, state, on_screen, now, identified, stop_reason,
/// questions: {ask, asking, explanation_shown, replies}}`.
#[wasm_bindgen]
pub fn lesson_json() -> Result<String, JsValue> {
    with_app(|a| a.teaching.lesson_json(&a.state))
}

/// Opens lesson step k (1-based) in its declared state on the teaching
/// session; 0 closes the lesson and brings the user's session back.
#[wasm_bindgen]
pub fn open_lesson(k: u32) -> Result<(), JsValue> {
    with_app(|a| a.teaching.open_lesson(&mut a.state, k as usize))?.map_err(|e| JsValue::from_str(&e))
}

/// Commits an answer to the open lesson step's question, in
/// `answer_exercise`'s form: `{correct, answer}`. The step's explanation
/// shows once every question of the step has a reply.
#[wasm_bindgen]
pub fn answer_lesson(answer_json: String) -> Result<String, JsValue> {
    with_app(|a| a.teaching.answer_lesson_json(&answer_json))?.map_err(|e| JsValue::from_str(&e))
}

/// Skips the open lesson step's question (recorded as a skip).
#[wasm_bindgen]
pub fn skip_lesson_question() -> Result<(), JsValue> {
    with_app(|a| a.teaching.skip_lesson_question())?.map_err(|e| JsValue::from_str(&e))
}

/// The engine's answer to the open lesson step's question on the session
/// shown, in `answer_exercise`'s form (for tests and teachers).
#[wasm_bindgen]
pub fn solve_lesson_question() -> Result<String, JsValue> {
    with_app(|a| a.teaching.solve_lesson_json())?.map_err(|e| JsValue::from_str(&e))
}

/// Which session is on screen: `{open, on_screen: "user" | "teaching", users_work}`.
#[wasm_bindgen]
pub fn teaching_json() -> Result<String, JsValue> {
    with_app(|a| a.teaching.teaching_json(&a.state))
}

/// The banner's click: the other session (the user's or the teaching one) on screen.
#[wasm_bindgen]
pub fn switch_session() -> Result<(), JsValue> {
    with_app(|a| a.teaching.switch(&mut a.state))
}

/// The state on screen as a link (the page's hash).
#[wasm_bindgen]
pub fn url_state() -> Result<String, JsValue> {
    with_app(|a| a.teaching.url_state(&a.state).to_hash())
}

/// Keeps the current run as the ghost (*Keep as ghost*).
#[wasm_bindgen]
pub fn keep_ghost() -> Result<(), JsValue> {
    with_app(|a| a.state.keep_as_ghost())
}

/// The kept run: `{label, iterations, stop, parameters, rms}` or null.
#[wasm_bindgen]
pub fn ghost_json() -> Result<String, JsValue> {
    with_app(|a| a.state.ghost_json())
}

/// The finger view's camera: `{yaw, pitch, distance, target}`.
#[wasm_bindgen]
pub fn camera_json() -> Result<String, JsValue> {
    with_app(|a| a.camera_json())
}

/// The exercises, in order: `[{id, title, kind, options?}]`.
#[wasm_bindgen]
pub fn exercises_json() -> Result<String, JsValue> {
    with_app(|_| crate::app::Teaching::exercises_json())
}

/// Opens an exercise by id in its starting state.
#[wasm_bindgen]
pub fn open_exercise(id: String) -> Result<(), JsValue> {
    with_app(|a| a.teaching.open_exercise(&mut a.state, &id))?.map_err(|e| JsValue::from_str(&e))
}

/// Answers an exercise (`answer_json`: parameter names, an option index, a
/// number, pose indices, or for a control a state or null): `{correct, reveal, answer}`.
#[wasm_bindgen]
pub fn answer_exercise(id: String, answer_json: String) -> Result<String, JsValue> {
    with_app(|a| a.teaching.answer_exercise(&mut a.state, &id, &answer_json))?.map_err(|e| JsValue::from_str(&e))
}

/// The engine's right answer to an exercise in its starting state, in
/// `answer_exercise`'s form (for tests and teachers); opens it.
#[wasm_bindgen]
pub fn solve_exercise(id: String) -> Result<String, JsValue> {
    with_app(|a| a.teaching.solve_exercise(&mut a.state, &id))?.map_err(|e| JsValue::from_str(&e))
}

/// The open exercise: `{id, number, revealed, hint_shown, correct, now, error}` or null.
#[wasm_bindgen]
pub fn exercise_json() -> Result<String, JsValue> {
    with_app(|a| a.teaching.exercise_json(&a.state))
}

/// The student's records, as the summary exports them: `{exercises, correct, records: [...]}`.
#[wasm_bindgen]
pub fn exercise_summary_json() -> Result<String, JsValue> {
    with_app(|a| a.teaching.exercise_summary_json())
}

/// Simulates a trial (`{"poses": 100000, ...}`, see `AppState::simulate_json`) and loads it.
#[wasm_bindgen]
pub fn simulate_json(json: String) -> Result<(), JsValue> {
    with_app(|a| a.state.simulate_json(&json))?.map_err(|e| JsValue::from_str(&e))
}

/// Animates the run in the app, one step per frame, as the Run button does.
#[wasm_bindgen]
pub fn run_animated() -> Result<(), JsValue> {
    with_app(|a| a.state.running = true)
}

#[wasm_bindgen]
pub fn reset() -> Result<(), JsValue> {
    with_app(|a| a.state.reset())
}

/// The report JSON of DESIGN §4.
#[wasm_bindgen]
pub fn report_json() -> Result<String, JsValue> {
    with_app(|a| a.state.report_json())
}

/// The SVD of Table 2: {"planar": {...}, "identified": {...}}, each with
/// `parameters`, `singular_values`, `right_singular_vectors` (v_k, unit norm),
/// `rank` and `condition_number` (see `AppState::analysis_json`).
#[wasm_bindgen]
pub fn analysis_json() -> Result<String, JsValue> {
    with_app(|a| a.state.analysis_json())
}

/// Opens the singular-vector explorer on sigma_k (1-based) of `set`
/// ("planar" or "identified"); k = 0 closes it. A bad set or k throws and
/// leaves the explorer as it was.
#[wasm_bindgen]
pub fn select_singular_value(set: String, k: u32) -> Result<(), JsValue> {
    with_app(|a| {
        if k == 0 {
            a.state.explorer.selected = None;
            return Ok(());
        }
        let set = crate::app::SvSet::parse(&set)?;
        a.state.select_singular_value(set, k as usize)
    })?
    .map_err(|e| JsValue::from_str(&e))
}

/// The explorer: {"selected": null | {"set", "k", "sigma", "numerically_zero",
/// "parameters", "vector", "dominant", "trace_rms_mm", "trace_max_mm",
/// "joints_max_mm", "sentence"}, "amplitude", "paused", "phase"}.
#[wasm_bindgen]
pub fn explorer_json() -> Result<String, JsValue> {
    with_app(|a| a.state.explorer_json())
}

/// The theme and UI zoom in force, remembered in localStorage: {"dark", "zoom"}.
#[wasm_bindgen]
pub fn settings_json() -> Result<String, JsValue> {
    with_app(|a| a.settings_json())
}

/// The error shown in the app, if any.
#[wasm_bindgen]
pub fn error_message() -> Result<Option<String>, JsValue> {
    with_app(|a| a.state.error.clone())
}

/// Frame timing (serde of `FrameStats`): {"last_ui_ms", "last_frame_ms",
/// "max_ui_ms", "frames", "first_frame_at_ms", "running", "step_frames_ms": [...],
/// "step_frames_cpu_ms": [...]}: the `ui` time and eframe's whole-frame CPU
/// time of each frame that took a step, and when the first frame began
/// (`performance.now()`, ms).
#[wasm_bindgen]
pub fn frame_stats_json() -> Result<String, JsValue> {
    with_app(|a| a.driver.stats.to_json())
}

/// Resets the frame statistics (before a measurement).
#[wasm_bindgen]
pub fn reset_frame_stats() -> Result<(), JsValue> {
    with_app(|a| a.driver.reset_stats())
}

/// Where the named widgets were drawn last frame, in CSS pixels:
/// {"step": {"x", "y", "w", "h"}, "finger_view": {...}, "export_report": {...}, ...}.
#[wasm_bindgen]
pub fn layout_json() -> Result<String, JsValue> {
    with_app(|a| a.state.layout.to_json())
}

/// Times `n` solves of the loaded trial from its initial estimate (a copy of
/// the calibration, reset each time; the app's own state is untouched):
/// {"best_solve_s", "median_solve_s", "mean_solve_s", "runs", "iterations",
/// "stop_reason"}. The browser's clock is coarse (0.1 ms in Chromium), so
/// `mean_solve_s` (all runs timed together) is the figure to quote.
#[wasm_bindgen]
pub fn time_solve_json(n: u32) -> Result<String, JsValue> {
    with_app(|a| {
        let mut cal = a.state.cal.clone();
        let n = n.max(1);
        let mut times = Vec::with_capacity(n as usize);
        let all = crate::app::now_ms();
        for _ in 0..n {
            cal.reset();
            let start = crate::app::now_ms();
            cal.solve();
            times.push((crate::app::now_ms() - start) / 1e3);
        }
        let mean = (crate::app::now_ms() - all) / 1e3 / n as f64;
        let timing = crate::io::Timing::of(times);
        serde_json::json!({
            "best_solve_s": timing.map(|t| t.best_solve_s),
            "median_solve_s": timing.map(|t| t.median_solve_s),
            "mean_solve_s": mean,
            "runs": timing.map_or(0, |t| t.runs),
            "iterations": cal.iterations(),
            "stop_reason": cal.stop_reason().map(|r| r.name()),
        })
        .to_string()
    })
}

/// Sets solver, loss and hold-out options by name and starts over, e.g.
/// `set_options_json('{"loss":"huber","holdout":0.3}')`. Keys: method (gn|lm),
/// scaling (none|column|extremal), loss (linear|huber|cauchy), loss_scale
/// (mm; null = automatic), outlier_factor, max_iterations, holdout (a fraction
/// in (0, 0.9]; 0 or null = none), holdout_by (block|random), seed, estimator
/// (ls|eiv), std_errors (model|sandwich), outlier_rule (median|noise_model;
/// null = automatic), input_noise (rad: a number, or {"theta2": 0.035, ...}),
/// position_noise (mm) and noise_model (null drops the one set). A bad key or
/// value throws and changes nothing.
#[wasm_bindgen]
pub fn set_options_json(json: String) -> Result<(), JsValue> {
    with_app(|a| a.state.set_options_json(&json))?.map_err(|e| JsValue::from_str(&e))
}

/// The per-pose residuals CSV: `pose,t,ex,ey,ez,norm,weight,outlier,set`.
#[wasm_bindgen]
pub fn residuals_csv() -> Result<String, JsValue> {
    with_app(|a| a.state.residuals_csv())
}

/// Selects pose p (the timeline moves to it), as a click on a trace does.
#[wasm_bindgen]
pub fn select_pose(p: u32) -> Result<(), JsValue> {
    with_app(|a| a.state.playback.pose = (p as usize).min(a.state.trial().len().saturating_sub(1)))
}

/// The selected pose (0-based).
#[wasm_bindgen]
pub fn selected_pose() -> Result<u32, JsValue> {
    with_app(|a| a.state.playback.pose as u32)
}

/// Excludes pose p from the fit (or brings it back) and refits at once.
#[wasm_bindgen]
pub fn exclude_pose(p: u32, excluded: bool) -> Result<(), JsValue> {
    with_app(|a| {
        a.state.set_excluded(p as usize, excluded);
        a.state.error.clone()
    })?
    .map_or(Ok(()), |e| Err(JsValue::from_str(&e)))
}

/// Compares the loaded trial with built-in sample k (0: simulated trial A, 1: simulated trial B, 2: noise-free).
#[wasm_bindgen]
pub fn compare_sample(k: u32) -> Result<(), JsValue> {
    with_app(|a| a.state.compare_with_sample(k as usize))?.map_err(|e| JsValue::from_str(&e))
}

/// The comparison (serde of `Comparison`), or null without one.
#[wasm_bindgen]
pub fn compare_json() -> Result<String, JsValue> {
    with_app(|a| serde_json::to_string(&a.state.comparison()).unwrap_or_else(|_| "null".into()))
}

/// Starts a Monte Carlo run in the app (in chunks across frames):
/// `start_montecarlo('{"trials":200,"poses":500}')`; keys trials, poses,
/// init_error, noise_angle, noise_pos, seed.
#[wasm_bindgen]
pub fn start_montecarlo(json: String) -> Result<(), JsValue> {
    with_app(|a| {
        a.state.montecarlo.open = true;
        a.state.start_montecarlo_json(&json)
    })?
    .map_err(|e| JsValue::from_str(&e))
}

/// Cancels the Monte Carlo run; the trials done so far are summarised.
#[wasm_bindgen]
pub fn cancel_montecarlo() -> Result<(), JsValue> {
    with_app(|a| a.state.montecarlo.cancel())
}

/// The Monte Carlo run: {"running", "done", "total", "seconds", "cancelled", "result"}.
#[wasm_bindgen]
pub fn montecarlo_json() -> Result<String, JsValue> {
    with_app(|a| a.state.montecarlo_json())
}

/// Times a Monte Carlo run of `trials` trials of the window's settings,
/// blocking, outside the app's frames (a measurement, like `time_solve_json`):
/// {"trials", "seconds", "per_trial_ms", "converged"}.
#[wasm_bindgen]
pub fn time_montecarlo_json(trials: u32) -> Result<String, JsValue> {
    with_app(|a| {
        let s = a.state.montecarlo.settings;
        let mut model = a.state.model().clone();
        model.set_identified(a.state.cal.identified());
        let opts = crate::sim::MonteCarloOptions {
            trials: trials.max(1) as usize,
            init_error: s.init_error,
            noise: s.noise,
            poses: s.poses,
            seed: s.seed,
            solver: crate::calibration::Options { estimator: s.estimator, ..*a.state.cal.options() },
            fit_noise: None,
        };
        let start = crate::app::now_ms();
        let run = crate::sim::MonteCarloRun::new(&model, &a.state.simulate.truth, opts).map(|mut run| {
            run.run_chunk(opts.trials);
            run.summary()
        });
        let seconds = (crate::app::now_ms() - start) / 1e3;
        match run {
            Ok(mc) => serde_json::json!({
                "trials": mc.trials,
                "seconds": seconds,
                "per_trial_ms": 1e3 * seconds / mc.trials.max(1) as f64,
                "converged": mc.converged,
            })
            .to_string(),
            Err(e) => serde_json::json!({ "error": e.to_string() }).to_string(),
        }
    })
}

/// A class link's hash from `{"code", "set": [ids], "due"?, "first_counts"?}`
/// (what *Write a class link…* makes); a bad part throws, named.
#[wasm_bindgen]
pub fn class_link(json: String) -> Result<String, JsValue> {
    let v: serde_json::Value =
        serde_json::from_str(&json).map_err(|e| JsValue::from_str(&format!("class link JSON: {e}")))?;
    let set: Vec<String> =
        v["set"].as_array().map_or(Vec::new(), |a| a.iter().filter_map(|x| x.as_str().map(String::from)).collect());
    crate::app::class::ClassLink::new(
        v["code"].as_str().unwrap_or(""),
        &set,
        v["due"].as_str(),
        v["first_counts"].as_bool().unwrap_or(false),
    )
    .map(|l| l.to_hash())
    .map_err(|e| JsValue::from_str(&e))
}

/// Joins the class of the open class link as `name` (the join window's Join).
#[wasm_bindgen]
pub fn join_class(name: String) -> Result<(), JsValue> {
    with_app(|a| a.join_class(&name))?.map_err(|e| JsValue::from_str(&e))
}

/// The class joined: `{class, set, due, first_counts, student, seed, score, out_of, invite}`.
#[wasm_bindgen]
pub fn class_json() -> Result<String, JsValue> {
    with_app(|a| a.teaching.class_json())
}

/// The student's class record as *Export my record…* writes it (null outside a class).
#[wasm_bindgen]
pub fn class_record_json() -> Result<Option<String>, JsValue> {
    with_app(|a| a.teaching.class_record_json(&crate::app::now_utc()))
}

/// The teacher view's tables: `{class, exercises: [...], students: [...], errors}`.
#[wasm_bindgen]
pub fn teacher_json() -> Result<String, JsValue> {
    with_app(|a| a.teaching.teacher.to_json())
}

/// The teacher view's CSV (*Export CSV…*).
#[wasm_bindgen]
pub fn teacher_csv() -> Result<String, JsValue> {
    with_app(|a| a.teaching.teacher.to_csv())
}
