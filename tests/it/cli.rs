//! The CLI end to end: simulate -> calibrate -> analyze -> montecarlo, JSON schemas.

use std::process::Command;

fn run(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal")).args(args).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// The subcommands `fingercal --help` lists (clap's own `help` left out),
/// with their one-line descriptions.
fn listed_subcommands() -> Vec<(String, String)> {
    let text = run(&["--help"]);
    let list = text.split_once("\nCommands:\n").expect("--help lists the commands").1;
    list.lines()
        .take_while(|l| l.starts_with("  "))
        .map(|l| {
            let (name, about) = l.trim_start().split_once(' ').unwrap_or((l.trim(), ""));
            (name.to_string(), about.trim().to_string())
        })
        .filter(|(name, _)| name != "help")
        .collect()
}

/// The CLI for `render`, which opens a headless GPU device: with a runtime
/// directory of its own when the test run has none (set on the child, not
/// on this process, whose other threads read the environment).
#[cfg(feature = "app")]
fn render() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_fingercal"));
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        c.env("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    c
}

#[test]
fn every_subcommand_has_help() {
    let listed = listed_subcommands();
    let names: Vec<&str> = listed.iter().map(|(n, _)| n.as_str()).collect();
    // The list is read from --help, so that a new subcommand is checked
    // without being named here; these at least must be in it (render only
    // with the app), or the list was misread.
    for cmd in ["simulate", "calibrate", "analyze", "montecarlo", "compare", "select"] {
        assert!(names.contains(&cmd), "fingercal --help lists {names:?}, not {cmd}");
    }
    assert_eq!(names.contains(&"render"), cfg!(feature = "app"), "{names:?}");
    for (cmd, about) in &listed {
        assert!(!about.is_empty(), "{cmd} has no description in --help");
        let text = run(&[cmd, "--help"]);
        assert!(text.contains(&format!("Usage: fingercal {cmd}")), "{cmd} --help: {text}");
        assert!(text.starts_with(about.trim_end_matches('.')), "{cmd} --help does not open with {about:?}: {text}");
        assert!(text.contains("Options:") && text.contains("-h, --help"), "{cmd} --help: {text}");
    }
}

#[test]
fn simulate_then_calibrate_json() {
    let d = tempfile::tempdir().unwrap();
    let trial = d.path().join("t.csv");
    run(&["simulate", "--poses", "300", "--seed", "9", "-o", trial.to_str().unwrap()]);
    let model_out = d.path().join("calibrated.json");
    let v: serde_json::Value = serde_json::from_str(&run(&[
        "calibrate",
        trial.to_str().unwrap(),
        "--json",
        "--repeat",
        "3",
        "--save-model",
        model_out.to_str().unwrap(),
    ]))
    .unwrap();
    assert_eq!(v["converged"], true);
    assert_eq!(v["poses"], 300);
    assert!(v["vaf_percent"].as_f64().unwrap() > 99.0);
    let t = &v["timing"];
    assert!(t["best_solve_s"].as_f64().unwrap() > 0.0);
    assert!(t["median_solve_s"].as_f64().unwrap() >= t["best_solve_s"].as_f64().unwrap());
    // The saved model calibrates the same trial at once.
    let again: serde_json::Value = serde_json::from_str(&run(&[
        "calibrate",
        trial.to_str().unwrap(),
        "--json",
        "--model",
        model_out.to_str().unwrap(),
    ]))
    .unwrap();
    assert!((again["initial_rms_mm"].as_f64().unwrap() - v["rms_mm"].as_f64().unwrap()).abs() < 1e-6);
}

#[test]
fn analyze_json_schema() {
    let v: serde_json::Value = serde_json::from_str(&run(&["analyze", "assets/trial1.csv", "--json"])).unwrap();
    assert_eq!(v["full"]["rank"], 9);
    assert_eq!(v["full"]["parameters"].as_array().unwrap().len(), 12);
    let removed: Vec<&str> =
        v["reduction"].as_array().unwrap().iter().map(|s| s["removed"].as_str().unwrap()).collect();
    assert_eq!(removed, ["m", "a0", "alpha0"]);
    assert!(v["reduction"][0]["condition_number"].is_null());
    let r = &v["reduced"];
    assert!(r["condition_number_scaled"].as_f64().unwrap() < 100.0);
    for o in ["O1", "O2", "O3", "O4", "O5"] {
        assert!(r["observability"][o].as_f64().unwrap() > 0.0, "{o}");
    }
    let by = v["by_pose_count"].as_array().unwrap();
    assert!(by.len() > 5);
    assert!(by.iter().all(|p| p["poses"].is_u64() && p["observability_index"].is_f64()));
}

#[test]
fn montecarlo_json_schema() {
    let v: serde_json::Value =
        serde_json::from_str(&run(&["montecarlo", "--trials", "8", "--poses", "200", "--json"])).unwrap();
    assert_eq!(v["trials"], 8);
    assert_eq!(v["converged"], 8);
    assert_eq!(v["convergence_rate"], 1.0);
    assert!(v["mean_iterations"].as_f64().unwrap() > 0.0);
    assert!(v["parameters"]["d2"]["mean_abs_error"].is_f64());
    assert!(v["parameters"]["d2"]["std_error"].is_f64());
    assert!(v["parameters"]["d2"]["mean_reported_std_error"].is_f64());
    let h = v["parameters"]["d2"]["histogram"]["counts"].as_array().unwrap();
    assert_eq!(h.iter().map(|c| c.as_u64().unwrap()).sum::<u64>(), 8);
    let iters: u64 = v["iterations_histogram"].as_object().unwrap().values().map(|c| c.as_u64().unwrap()).sum();
    assert_eq!(iters, 8);
    assert!(v.get("raw").is_none(), "raw only with --raw");
    let raw: serde_json::Value =
        serde_json::from_str(&run(&["montecarlo", "--trials", "3", "--poses", "200", "--json", "--raw"])).unwrap();
    let trials = raw["raw"].as_array().unwrap();
    assert_eq!(trials.len(), 3);
    assert_eq!(trials[0]["errors"].as_array().unwrap().len(), 9);
    assert!(trials[0]["reported_std_errors"][0].is_f64());
}

#[test]
fn human_readable_tables() {
    let text = run(&["calibrate", "assets/trial2.csv"]);
    assert!(text.contains("RMS error") && text.contains("stopped: converged") && text.contains("d2"));
    let text = run(&["analyze", "assets/trial1.csv"]);
    assert!(text.contains("rank 9 of 12") && text.contains("alpha0"));
}

#[cfg(feature = "app")]
#[test]
fn render_writes_the_app_screenshot() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("shot.png");
    let o = render()
        .args(["render", "assets/trial2.csv", "--out", out.to_str().unwrap(), "--size", "960x640", "--iterations", "2"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&out).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (960, 640));
    // Not blank: many distinct colours.
    let mut colours: Vec<[u8; 4]> = img.pixels().map(|p| p.0).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 200, "{} colours", colours.len());
}

#[cfg(feature = "app")]
#[test]
fn render_with_a_huge_iteration_count_stops_when_the_solver_stops() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("shot.png");
    let o = render()
        .args(["render", "assets/trial1.csv", "--out", out.to_str().unwrap(), "--size", "640x400"])
        .args(["--iterations", "18446744073709551615"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.exists());
}

#[cfg(feature = "app")]
#[test]
fn render_rejects_bad_arguments() {
    let d = tempfile::tempdir().unwrap();
    let x = d.path().join("x.png");
    let x = x.to_str().unwrap();
    let bad = |args: &[&str], want: &str| {
        let o = render().args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!std::path::Path::new(x).exists(), "{args:?} wrote a PNG");
    };
    bad(&["render", "assets/trial1.csv", "--out", x, "--size", "12x"], "not a whole number");
    bad(&["render", "assets/trial1.csv", "--out", x, "--size", "100x100"], "out of range");
    bad(&["render", "/no/trial.csv", "--out", x], "no such file");
    bad(&["render", "assets/trial1.csv", "--out", x, "--iterations", "2", "--converged"], "cannot be used with");
    bad(&["render", "assets/trial1.csv"], "--out");
    bad(&["render", "assets/trial1.csv", "--out", "/no/dir/x.png"], "cannot write PNG");
}

#[test]
fn calibrate_with_holdout_validate_robust_loss_and_residuals() {
    let d = tempfile::tempdir().unwrap();
    let res = d.path().join("res.csv");
    let v: serde_json::Value = serde_json::from_str(&run(&[
        "calibrate",
        "assets/trial1.csv",
        "--json",
        "--holdout",
        "0.3",
        "--seed",
        "4",
        "--validate",
        "assets/trial2.csv",
        "--validate",
        "assets/noise_free.csv",
        "--loss",
        "huber",
        "--outlier-rule",
        "median",
        "--residuals",
        res.to_str().unwrap(),
    ]))
    .unwrap();
    let val = &v["validation"];
    let (train, test) = (val["train_poses"].as_array().unwrap(), val["test_poses"].as_array().unwrap());
    assert_eq!((train.len(), test.len()), (350, 150));
    assert_eq!(v["fit_poses"], 350);
    let (tr, te) = (val["train_rms_mm"].as_f64().unwrap(), val["test_rms_mm"].as_f64().unwrap());
    assert!(tr > 3.0 && tr < 4.0 && te > 3.0 && te < 4.0, "{tr} {te}");
    assert!(val["test_vaf_percent"].as_f64().unwrap() > 99.0);
    let other = val["other"].as_array().unwrap();
    assert_eq!(other.len(), 2);
    assert_eq!(other[0]["file"], "assets/trial2.csv");
    assert!(other[0]["rms_mm"].as_f64().unwrap() > 3.0);
    assert_eq!(v["loss"], "huber");
    assert!(v["loss_scale_mm"].as_f64().unwrap() > 1.0);
    let threshold = v["outlier_threshold_mm"].as_f64().unwrap();
    assert_eq!(v["outlier_factor"], 4.0);
    assert!(v["inlier_rms_mm"].as_f64().unwrap() <= v["rms_mm"].as_f64().unwrap());
    // Residuals: one row per pose; outlier flags match the report.
    let text = std::fs::read_to_string(&res).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], "pose,t,ex,ey,ez,norm,weight,outlier,set");
    assert_eq!(lines.len(), 501);
    let flagged: Vec<u64> = lines[1..]
        .iter()
        .filter(|l| l.split(',').nth(7) == Some("1"))
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    let outliers: Vec<u64> = v["outliers"].as_array().unwrap().iter().map(|x| x.as_u64().unwrap()).collect();
    assert_eq!(flagged, outliers);
    for l in &lines[1..] {
        let f: Vec<&str> = l.split(',').collect();
        let norm: f64 = f[5].parse().unwrap();
        assert_eq!(f[7] == "1", norm > threshold, "{l}");
        assert!(f[8] == "train" || f[8] == "test");
        if f[8] == "test" {
            assert_eq!(f[6], "0");
        }
    }
    assert_eq!(lines[1..].iter().filter(|l| l.ends_with(",test")).count(), 150);
    // The text report shows the same figures.
    let text = run(&["calibrate", "assets/trial1.csv", "--holdout", "0.3", "--seed", "4", "--loss", "huber"]);
    assert!(text.contains("hold-out") && text.contains("(150 poses)") && text.contains("loss huber"), "{text}");
}

#[test]
fn compare_the_samples_json_and_text() {
    let v: serde_json::Value =
        serde_json::from_str(&run(&["compare", "assets/trial1.csv", "assets/trial2.csv", "--json"])).unwrap();
    let params = v["parameters"].as_array().unwrap();
    assert_eq!(params.len(), 9);
    for p in params {
        let (a, b, diff, se) = (
            p["a"].as_f64().unwrap(),
            p["b"].as_f64().unwrap(),
            p["difference"].as_f64().unwrap(),
            p["std_error"].as_f64().unwrap(),
        );
        assert!((b - a - diff).abs() < 1e-12);
        assert_eq!(p["significant"].as_bool().unwrap(), diff.abs() > 2.0 * se);
    }
    for side in ["a", "b"] {
        let s = &v[side];
        assert!(s["rms_at_other_mm"].as_f64().unwrap() > s["rms_mm"].as_f64().unwrap());
    }
    let text = run(&["compare", "assets/trial1.csv", "assets/trial2.csv"]);
    assert!(text.contains("|B - A| > 2 se") && text.contains("at the other's"), "{text}");
}

#[test]
fn select_then_calibrate_on_the_selection() {
    let d = tempfile::tempdir().unwrap();
    let sel = d.path().join("sel.json");
    let v: serde_json::Value = serde_json::from_str(&run(&[
        "select",
        "assets/trial1.csv",
        "--poses",
        "30",
        "--json",
        "-o",
        sel.to_str().unwrap(),
    ]))
    .unwrap();
    assert_eq!(v["criterion"], "o1");
    let poses: Vec<u64> = v["poses"].as_array().unwrap().iter().map(|p| p.as_u64().unwrap()).collect();
    assert_eq!(poses.len(), 30);
    assert!(poses.windows(2).all(|w| w[0] < w[1]));
    assert!(v["value"].as_f64().unwrap() > v["random_median"].as_f64().unwrap());
    assert!(v["value_all_poses"].as_f64().unwrap() > 0.0);
    let r: serde_json::Value = serde_json::from_str(&run(&[
        "calibrate",
        "assets/trial1.csv",
        "--poses-from",
        sel.to_str().unwrap(),
        "--json",
    ]))
    .unwrap();
    assert_eq!(r["fit_poses"], 30);
    let val = &r["validation"];
    assert_eq!(val["train_poses"].as_array().unwrap().len(), 30);
    assert_eq!(val["test_poses"].as_array().unwrap().len(), 470);
    assert!(val["test_rms_mm"].as_f64().unwrap() > 0.0);
    let text = run(&["select", "assets/trial1.csv", "--poses", "12", "--criterion", "o3"]);
    assert!(text.contains("selected 12 of 500") && text.contains("random median"), "{text}");
}

#[cfg(feature = "app")]
#[test]
fn render_a_link_state_headlessly_and_refuse_bad_states() {
    let d = tempfile::tempdir().unwrap();
    let out = d.path().join("state.png");
    let run = |args: &[&str]| render().args(args).output().unwrap();
    let o = run(&["render", "--state", "trial=trial2&method=gn&iter=3&sv=12", "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&out).unwrap().to_rgba8();
    assert_eq!(img.dimensions(), (1280, 800));
    let x = d.path().join("x.png");
    let x = x.to_str().unwrap();
    let bad = |args: &[&str], want: &str| {
        let o = run(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(!std::path::Path::new(x).exists(), "{args:?} wrote a PNG");
    };
    bad(&["render", "--state", "trial=trial2&method=newton", "--out", x], "`method` must be gn or lm, not `newton`");
    bad(&["render", "--state", "sv=13", "--out", x], "1 to 12");
    bad(&["render", "--state", "trial=nope", "--out", x], "no built-in trial");
    bad(&["render", "assets/trial1.csv", "--state", "trial=trial2", "--out", x], "not both");
    bad(&["render", "assets/trial1.csv", "--state", "#iter=2&trial=trial2", "--out", x], "not both");
    bad(&["render", "--out", x], "<TRIAL>");
}
