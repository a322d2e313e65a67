//! Teaching mode: the singular-vector explorer, the shareable URL state and
//! the lesson, through the app state the UI and the JS API share.

use fingercal::app::{AppState, SvSet, Teaching};

fn explorer(s: &AppState) -> serde_json::Value {
    serde_json::from_str(&s.explorer_json()).unwrap()
}

#[test]
fn a_null_vector_moves_the_links_but_not_the_trace() {
    let mut s = AppState::new();
    let n = s.derived().planar.singular_values.len();
    assert_eq!(n, 12);
    let mut trace_rms = Vec::new();
    let mut null_joints = Vec::new();
    for k in 1..=n {
        s.select_singular_value(SvSet::Planar, k).unwrap();
        let e = explorer(&s);
        let sel = &e["selected"];
        assert_eq!(sel["k"], k);
        let v: Vec<f64> = sel["vector"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
        assert!((v.iter().map(|x| x * x).sum::<f64>().sqrt() - 1.0).abs() < 1e-12);
        trace_rms.push(sel["trace_rms_mm"].as_f64().unwrap());
        let joints = sel["joints_max_mm"].as_f64().unwrap();
        if k >= 10 {
            // The three null vectors (Table 2): the linkage visibly moves and the
            // tracker sees nothing.
            println!("v{k}: {}", sel["sentence"]);
            assert_eq!(sel["numerically_zero"], true, "sigma_{k}");
            // To first order nothing reaches the tracker; the 10 mm swing leaves
            // a second-order trace motion of a few percent of the links'.
            assert!(
                trace_rms[k - 1] <= 0.05 * joints + 1e-9,
                "v{k}: trace {} mm, joints {joints} mm",
                trace_rms[k - 1]
            );
            assert!(sel["sentence"].as_str().unwrap().starts_with(&format!("σ{k} = 0: v{k} is")));
            null_joints.push(joints);
        } else {
            assert_eq!(sel["numerically_zero"], false);
            assert!(trace_rms[k - 1] > 0.05, "v{k}: the trace moves ({} mm)", trace_rms[k - 1]);
        }
    }
    // m multiplies the base reading, zero in a planar trial: along e_m nothing
    // moves at all. The other null directions move the links by millimetres.
    assert!(null_joints.iter().filter(|&&j| j > 1.0).count() >= 1, "{null_joints:?}");
    assert!(null_joints.iter().any(|&j| j < 1e-9), "m: {null_joints:?}");
    assert_eq!(s.derived().planar.singular_values.len(), 12);
    // To first order the trace moves by |D delta| = A sigma_k (|v_k| = 1,
    // unscaled): its RMS over m poses is A sigma_k / sqrt(m).
    let m = s.trial().len() as f64;
    for k in 1..=9 {
        s.select_singular_value(SvSet::Planar, k).unwrap();
        let sv = s.singular_vector().unwrap();
        let a: f64 = sv.displacement(1.0, std::f64::consts::FRAC_PI_2).iter().map(|x| x * x).sum::<f64>().sqrt();
        let linear = a * sv.sigma / m.sqrt();
        let ratio = trace_rms[k - 1] / linear;
        assert!((0.8..1.25).contains(&ratio), "v{k}: trace {} mm, first order {linear} mm", trace_rms[k - 1]);
    }
    // The identified set's vectors, scaled as selected.
    s.select_singular_value(SvSet::Identified, 1).unwrap();
    let e = explorer(&s);
    assert_eq!(e["selected"]["set"], "identified");
    assert_eq!(e["selected"]["parameters"].as_array().unwrap().len(), 9);
    assert!(s.select_singular_value(SvSet::Identified, 10).unwrap_err().contains("1 to 9"));
    assert!(s.select_singular_value(SvSet::Planar, 0).is_err());
    assert_eq!(explorer(&s)["selected"]["k"], 1, "a bad k leaves the selection");
}

#[test]
fn the_animation_follows_its_phase_and_pause() {
    let mut s = AppState::new();
    s.select_singular_value(SvSet::Planar, 1).unwrap();
    let sv = s.singular_vector().unwrap();
    // p(t) = p + A sin(phase) T v_k: no change at phase 0, opposite at ±pi/2.
    assert_eq!(sv.displaced(1.0, 0.0), sv.base);
    let up = sv.displacement(1.0, std::f64::consts::FRAC_PI_2);
    let down = sv.displacement(1.0, -std::f64::consts::FRAC_PI_2);
    assert!(up.iter().zip(&down).all(|(a, b)| (a + b).abs() < 1e-12));
    let biggest = sv.dominant()[0];
    let swing = up[biggest].abs();
    let expected = if sv.units[biggest] == "rad" { 0.35 } else { 10.0 };
    assert!((swing - expected).abs() < 1e-9, "{swing}");
    let before = s.explorer.phase;
    s.explorer.advance(0.25);
    s.explorer.advance(0.25);
    assert!((s.explorer.phase - before - std::f64::consts::PI / 2.0).abs() < 1e-12);
    s.explorer.paused = true;
    s.explorer.advance(0.25);
    assert!((s.explorer.phase - before - std::f64::consts::PI / 2.0).abs() < 1e-12, "paused");
}

#[test]
fn a_link_state_sets_trial_method_scaling_iterations_lesson_and_sigma() {
    let (mut s, mut t) = (AppState::new(), Teaching::default());
    let bad = t.apply_url_state(&mut s, "#trial=trial2&method=gn&scaling=column&iter=3&lesson=4&sv=12&unknown=1");
    assert!(bad.is_empty(), "{bad:?}");
    assert!(s.error.is_none());
    let report: serde_json::Value = serde_json::from_str(&s.report_json()).unwrap();
    assert_eq!(report["method"], "gn");
    assert_eq!(report["scaling"], "column");
    assert_eq!(report["iterations"], 3);
    assert_eq!(s.sample_stem(), Some("trial2"));
    assert_eq!(t.step, Some(3));
    assert_eq!(s.explorer.selected, Some((SvSet::Planar, 11)));
    assert_eq!(t.url_state(&s).to_hash(), "trial=trial2&method=gn&scaling=column&iter=3&lesson=4&sv=12");
    // A step is in the state the link gives back.
    s.step();
    assert!(t.url_state(&s).to_hash().contains("iter=4"));
    // Bad values: a message each, the defaults kept, the rest applied.
    let (mut s, mut t) = (AppState::new(), Teaching::default());
    let bad = t.apply_url_state(&mut s, "method=newton&scaling=none&iter=many&lesson=99&sv=identified:40");
    assert_eq!(bad.len(), 4, "{bad:?}");
    assert!(s.error.as_deref().unwrap().contains("method=newton"));
    assert_eq!(s.cal.options().scaling.name(), "none");
    assert_eq!(s.cal.options().method.name(), "lm");
    assert_eq!((t.step, s.explorer.selected, s.cal.iterations()), (None, None, 0));
    // A file loaded by the user is no sample: the link leaves the trial out.
    let text = fingercal::samples::SAMPLES[1].text;
    s.load_trial(text.as_bytes(), "mine.csv").unwrap();
    assert_eq!(s.sample_stem(), None);
    // The link cannot load this trial: no trial, iterations or singular value in it.
    s.step();
    s.select_singular_value(SvSet::Planar, 10).unwrap();
    let hash = s.url_state().to_hash();
    assert!(!hash.contains("trial=") && !hash.contains("iter=") && !hash.contains("sv="), "{hash}");
    // A whole link (the page's hash, edited) without the lesson closes it
    // and brings the user's session back as it was, link or not.
    let mine = t.url_state(&s).to_hash();
    t.apply_url_state(&mut s, "lesson=2&sv=3");
    assert!(t.step.is_some() && s.explorer.selected == Some((SvSet::Planar, 2)));
    assert_eq!(s.sample_stem(), Some("trial1"), "the lesson runs on its own session");
    t.apply_url_state_complete(&mut s, "trial=trial1&iter=1");
    assert_eq!(t.step, None);
    assert_eq!((t.url_state(&s).to_hash(), s.sample_stem()), (mine, None), "the user's trial is back");
    // On the user's own session, a whole link closes the singular value it leaves out.
    s.load_sample(0);
    s.select_singular_value(SvSet::Planar, 3).unwrap();
    t.apply_url_state_complete(&mut s, "trial=trial1&iter=1");
    assert_eq!((s.explorer.selected, s.cal.iterations()), (None, 1));
    // The estimator: written only for errors in variables, and a whole link
    // without it goes back to least squares.
    t.apply_url_state(&mut s, "estimator=eiv&iter=2");
    assert_eq!(s.cal.options().estimator.name(), "eiv");
    assert_eq!(s.cal.iterations(), 2);
    assert!(s.url_state().to_hash().contains("estimator=eiv&iter=2"), "{}", s.url_state().to_hash());
    t.apply_url_state_complete(&mut s, "trial=trial1&iter=1");
    assert_eq!(s.cal.options().estimator.name(), "ls");
    assert!(!s.url_state().to_hash().contains("estimator"));
}

#[test]
fn reduction_walkthrough_one_row_per_click_then_scaling_and_back() {
    use fingercal::calibration::Scaling;
    let mut s = AppState::new();
    s.set_options(fingercal::calibration::Options { scaling: Scaling::None, ..*s.cal.options() });
    let names = |s: &AppState| -> Vec<String> { s.model().parameter_names(s.cal.identified()) };
    s.reduction_forward();
    let (r, shown) = s.reduction_walk().unwrap();
    assert_eq!((r.start.len(), r.steps.len(), shown), (12, 3, 1));
    // The paper's order: m, then a0 and alpha0 (Table 3); each with its reason.
    let removed: Vec<String> = r.steps.iter().map(|x| x.removed.clone()).collect();
    assert_eq!(removed, ["m", "a0", "alpha0"]);
    assert!(r.steps[0].why.contains("m (1.00)"), "{}", r.steps[0].why);
    assert_eq!(s.cal.identified().len(), 11);
    assert!(!names(&s).contains(&"m".to_string()));
    s.reduction_forward();
    s.reduction_forward();
    assert_eq!(s.cal.identified().len(), 9);
    assert_eq!(s.cal.options().scaling, Scaling::None, "the scaling row is not applied yet");
    s.reduction_forward();
    let (r, shown) = s.reduction_walk().unwrap();
    assert_eq!(shown, 4);
    assert_eq!(s.cal.options().scaling, Scaling::Extremal, "the last row applies the scaling");
    let scaled = r.scaled_condition_number.unwrap();
    assert!(scaled < 100.0 && scaled < r.steps[2].condition_number.unwrap(), "{scaled}");
    // A click past the end changes nothing; Back undoes one row at a time.
    s.reduction_forward();
    assert_eq!(s.reduction_walk().unwrap().1, 4);
    s.reduction_back();
    assert_eq!(s.cal.options().scaling, Scaling::None, "Back from the scaling row restores the scaling");
    s.reduction_back();
    assert_eq!(s.reduction_walk().unwrap().1, 2);
    assert_eq!(s.cal.identified().len(), 10);
    assert!(names(&s).contains(&"alpha0".to_string()) && !names(&s).contains(&"a0".to_string()));
    // The log never goes stale: changing the flags or the trial drops it.
    let mut flags = s.cal.identified().to_vec();
    flags.pop();
    s.set_problem(s.cal.initial_parameters().to_vec(), flags);
    assert!(s.reduction_walk().is_none());
    s.reduce_model();
    assert_eq!(s.reduction_walk().unwrap().1, 4);
    s.load_sample(1);
    assert!(s.reduction_walk().is_none());
}

#[test]
fn ghost_run_scrubber_truth_and_scalings() {
    use fingercal::calibration::{Method, Options, Scaling};
    let mut s = AppState::new();
    // The sample's `# truth:` comment: Table 4's calibrated values.
    let truth = s.truth().expect("the sample records its truth").to_vec();
    let d2 = s.model().parameters().iter().position(|p| p.name == "d2").unwrap();
    assert_eq!(truth[d2], 39.079);
    s.run_to_end();
    let lm = s.cal.iterations();
    let lm_params = s.cal.parameters().to_vec();
    s.keep_as_ghost();
    s.set_options(Options { method: Method::GaussNewton, scaling: Scaling::None, ..*s.cal.options() });
    s.run_to_end();
    let g = s.ghost().expect("the ghost stays across a change of method and scaling");
    assert_eq!(g.parameters, lm_params);
    assert_eq!(g.rms.len(), lm + 1);
    assert!(g.label.contains("Levenberg") && g.label.contains("extremal"), "{}", g.label);
    // The scrubber: back to iteration 2 is the run as it was then, and forward again.
    let n = s.cal.iterations();
    let history = s.cal.history().to_vec();
    assert!(n >= 3, "{n}");
    s.scrub_to(2);
    assert_eq!(s.cal.iterations(), 2);
    assert_eq!(s.cal.parameters(), &history[1].parameters[..]);
    assert_eq!(s.scrub_max(), n);
    s.scrub_to(n);
    assert_eq!(s.cal.parameters(), &history[n - 1].parameters[..]);
    // The identified set's spectrum under each scaling.
    let by = s.spectra_by_scaling();
    assert_eq!(by.iter().map(|(sc, _)| *sc).collect::<Vec<_>>(), Scaling::ALL);
    let kappa = |sc: Scaling| by.iter().find(|(x, _)| *x == sc).unwrap().1.condition_number.unwrap();
    println!(
        "kappa none {:.3e}, column {:.3e}, extremal {:.3e}",
        kappa(Scaling::None),
        kappa(Scaling::Column),
        kappa(Scaling::Extremal)
    );
    assert!(kappa(Scaling::Extremal) < 100.0 && kappa(Scaling::None) > 10.0 * kappa(Scaling::Extremal));
    // Other fitted poses or another problem drop the ghost and the scrubber's reach.
    s.set_excluded(5, true);
    assert!(s.ghost().is_none());
    assert_eq!(s.scrub_max(), s.cal.iterations());
    s.set_excluded(5, false);
    s.keep_as_ghost();
    s.reduce_model();
    assert!(s.ghost().is_none());
    // A model loaded over the trial: the old truth does not carry over.
    let json = s.calibrated_model_json();
    s.load_model(json.as_bytes(), "edited.json").unwrap();
    assert!(s.truth().is_none());
    // A trial without truth has none.
    let text: String =
        fingercal::samples::SAMPLES[1].text.lines().filter(|l| !l.starts_with('#')).collect::<Vec<_>>().join("\n");
    s.load_trial(text.as_bytes(), "mine.csv").unwrap();
    assert!(s.truth().is_none());
    s.simulate();
    assert_eq!(s.truth(), Some(&s.simulate.truth[..]));
}

#[test]
fn jacobian_arrows_are_the_columns_of_c_by_finite_differences() {
    use fingercal::app::FingerView;
    let mut s = AppState::new();
    s.step();
    s.playback.pose = 123;
    let mut view = FingerView::new(false);
    assert!(view.jacobian_arrows(&s).0.is_empty(), "nothing asked for");
    view.show_jacobian = true;
    let (arrows, gain) = view.jacobian_arrows(&s);
    assert_eq!(arrows.len(), 9);
    let longest = arrows.iter().map(|a| a.motion_mm.norm()).fold(0.0, f64::max);
    assert!((longest * gain - 30.0).abs() < 1e-9);
    let fd = |j: usize, unit: f64| {
        let h = 1e-6;
        let mut p = s.cal.parameters().to_vec();
        p[j] += h;
        let up = fingercal::calibration::Fit::new(s.model(), &p, s.trial()).predicted[123];
        p[j] -= 2.0 * h;
        let down = fingercal::calibration::Fit::new(s.model(), &p, s.trial()).predicted[123];
        (up - down) / (2.0 * h) * unit
    };
    for a in &arrows {
        let unit = if a.per == "0.01 rad" { 0.01 } else { 1.0 };
        let want = fd(a.parameter, unit);
        assert!(
            (a.motion_mm - want).norm() <= 1e-5 * want.norm().max(1.0),
            "{}: {:?} vs {want:?}",
            a.name,
            a.motion_mm
        );
        assert_eq!(a.from, s.cal.fit().predicted[123]);
    }
    // One parameter picked in the table: just its column.
    let d3 = s.model().parameters().iter().position(|p| p.name == "d3").unwrap();
    s.jacobian.parameter = Some(d3);
    let (one, _) = view.jacobian_arrows(&s);
    assert_eq!(one.len(), 1);
    assert_eq!(one[0].name, "d3");
}

#[test]
fn the_explorers_spectrum_is_the_scaled_d_of_every_pose() {
    use fingercal::calibration::{scale_columns, Spectrum};
    let mut s = AppState::new();
    for holdout in [None, Some(r#"{"holdout": 0.3}"#), Some(r#"{"holdout": 0, "loss": "huber"}"#)] {
        if let Some(json) = holdout {
            s.set_options_json(json).unwrap();
        }
        s.step();
        let want = Spectrum::of(scale_columns(s.cal.jacobian().clone(), &s.cal.scale_factors()));
        let got = s.derived().identified_scaled.clone();
        for (a, b) in got.singular_values.iter().zip(&want.singular_values) {
            assert!((a - b).abs() <= 1e-10 * want.singular_values[0], "{holdout:?}: {a} vs {b}");
        }
        assert_eq!(got.rank, want.rank);
    }
}

/// Issue 17: a step opens in the state its `state:` line declares, whatever
/// the page held before and however it is reached; a half-done reduction
/// from step 5 does not follow the student into step 6 and after.
#[test]
fn a_lesson_step_opens_in_its_own_state_whatever_came_before() {
    let fresh = |k: usize| {
        let (mut s, mut t) = (AppState::new(), Teaching::default());
        t.open_lesson_step(&mut s, k);
        (t.url_state(&s).to_hash(), s.cal.identified().to_vec(), s.cal.iterations())
    };
    let steps = fingercal::app::Lesson::builtin().steps.len();
    for k in 0..steps {
        let (mut s, mut t) = (AppState::new(), Teaching::default());
        // A page that held another trial, a half-reduced model, another
        // method and an open explorer.
        s.apply_url_state("trial=trial2&method=gn&scaling=column&iter=3&sv=10");
        t.open_lesson_step(&mut s, 4);
        s.reduction_forward();
        assert_eq!(s.cal.identified().len(), 11);
        t.open_lesson_step(&mut s, k);
        let declared = &fingercal::app::Lesson::builtin().steps[k].state;
        let hash = t.url_state(&s).to_hash();
        // A state of the link's keys alone is the hash; one that sets a scene
        // (a simulation, raw sensors, a pose) comes back by `lesson=` alone.
        let link_keys = ["trial", "method", "scaling", "estimator", "iter", "sv"];
        if fingercal::app::UrlState::pairs(declared).all(|(key, _)| link_keys.contains(&key)) {
            assert_eq!(hash, format!("{declared}&lesson={}", k + 1), "step {}", k + 1);
        } else {
            assert!(hash.ends_with(&format!("lesson={}", k + 1)), "step {}: {hash}", k + 1);
        }
        assert_eq!((hash.clone(), s.cal.identified().to_vec(), s.cal.iterations()), fresh(k), "step {}", k + 1);
        if !declared.contains("sensors=") {
            assert_eq!(s.cal.identified().len(), 9, "step {}: the reduction does not leak", k + 1);
        }
        assert!(s.reduction_walk().is_none() && s.explorer.selected.is_none() && s.compare.is_none());
        // By link: the same.
        let (mut by_link, mut t2) = (AppState::new(), Teaching::default());
        by_link.apply_url_state("trial=trial2&iter=2");
        t2.apply_url_state_complete(&mut by_link, &format!("lesson={}", k + 1));
        assert_eq!(t2.url_state(&by_link).to_hash(), hash, "step {} by link", k + 1);
        // And the page's own state comes back when the lesson closes.
        t.close(&mut s);
        assert_eq!(s.url_state().to_hash(), "trial=trial2&method=gn&scaling=column&iter=3&sv=10", "step {}", k + 1);
    }
}
