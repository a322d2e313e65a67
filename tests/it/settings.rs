//! Every setting declared once (issue 25): each front door that takes a key
//! (the command line, the JS API's JSON, an exercise's setup, the link)
//! has the table's default, and refuses the same bad values with the
//! table's own message.

use std::process::Command;

use fingercal::calibration::settings::{HOLDOUT_SETTINGS, NOISE_SETTINGS, OUTLIER_SETTINGS, SOLVER_SETTINGS};
use fingercal::calibration::{NoiseModel, Options};
use fingercal::settings::{DefaultValue, Range, Setting};
use fingercal::sim::settings::{MONTECARLO_SETTINGS, SIMULATION_SETTINGS};
use fingercal::sim::{CurlOptions, MonteCarloOptions};

/// The six tables, with the subcommand whose flags carry each.
fn tables() -> Vec<(&'static str, &'static str, &'static [&'static Setting])> {
    vec![
        ("solver", "calibrate", &SOLVER_SETTINGS[..]),
        ("noise", "calibrate", &NOISE_SETTINGS[..]),
        ("outliers", "calibrate", &OUTLIER_SETTINGS[..]),
        ("holdout", "calibrate", &HOLDOUT_SETTINGS[..]),
        ("simulation", "simulate", &SIMULATION_SETTINGS[..]),
        ("montecarlo", "montecarlo", &MONTECARLO_SETTINGS[..]),
    ]
}

/// Values outside the setting's range, as typed.
fn bad_values(s: &Setting) -> Vec<String> {
    match s.range {
        Range::Number { min, max, .. } => {
            let mut v = vec![format!("{}", if min >= 0.0 { -1.0 } else { min - 1.0 }), "abc".to_string()];
            if max.is_finite() {
                v.push(format!("{}", max + 1.0));
            }
            v
        }
        Range::Count { min, max } => {
            let mut v = vec!["2.5".to_string(), "-1".to_string()];
            if max < u64::MAX {
                v.push(format!("{}", max + 1));
            }
            if min > 0 {
                v.push(format!("{}", min - 1));
            }
            v
        }
        Range::Choice(_) => vec!["nonsense".to_string()],
    }
}

/// `fingercal CMD --help`'s text for a flag, whitespace folded.
fn help_of(help: &str, flag: &str) -> Option<String> {
    let at = help.find(&format!("--{flag} "))?;
    let rest = &help[at..];
    // Up to the next line that starts another flag.
    let mut end = rest.len();
    let mut offset = 0;
    for line in rest.split_inclusive('\n') {
        if offset > 0 && line.trim_start().starts_with('-') {
            end = offset;
            break;
        }
        offset += line.len();
    }
    Some(rest[..end].split_whitespace().collect::<Vec<_>>().join(" "))
}

fn cli(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal")).args(args).output().unwrap();
    (out.status.success(), String::from_utf8_lossy(&out.stdout).to_string() + &String::from_utf8_lossy(&out.stderr))
}

#[test]
fn the_command_line_reads_every_key_from_its_table() {
    let mut checked = 0;
    for (table, cmd, settings) in tables() {
        let (_, help) = cli(&[cmd, "--help"]);
        for s in settings {
            let Some(text) = help_of(&help, s.flag) else {
                // The CLI has no flag for the app's own simulated trial's initial error.
                assert_eq!((table, s.key), ("simulation", "init_error"), "{cmd} has no --{}", s.flag);
                continue;
            };
            assert!(text.contains(s.help.split_whitespace().next().unwrap()), "{cmd} --{}: {text}", s.flag);
            match s.default {
                DefaultValue::Unset => assert!(!text.contains("[default:"), "{cmd} --{}: {text}", s.flag),
                // Given or not: no abduction, or the noise model `NoiseModel::for_fit` picks;
                // the help says what the table's default is for.
                _ if ["abduction", "input_noise", "position_noise"].contains(&s.key) => {
                    assert!(
                        !text.contains("[default:") && text.contains(&s.default_text()),
                        "{cmd} --{}: {text}",
                        s.flag
                    )
                }
                _ => assert!(text.contains(&format!("[default: {}]", s.default_text())), "{cmd} --{}: {text}", s.flag),
            }
            for bad in bad_values(s) {
                let (ok, out) = cli(&[cmd, &format!("--{}={bad}", s.flag)]);
                let want = s.refusal(&format!("`{bad}`"));
                assert!(!ok && out.contains(&want), "{cmd} --{}={bad}: wanted `{want}` in\n{out}", s.flag);
                checked += 1;
            }
        }
    }
    assert!(checked > 60, "{checked} refusals checked");
}

#[cfg(feature = "app")]
mod app_doors {
    use super::*;
    use fingercal::app::{apply_setup, AppState, UrlState};

    /// A bad value as the JS API gets it: a number where it reads as one, else a string.
    fn json_of(text: &str) -> serde_json::Value {
        text.parse::<f64>().map_or_else(|_| serde_json::json!(text), |x| serde_json::json!(x))
    }

    /// The app's value of a key at its start, as the table writes defaults.
    fn app_default(table: &str, key: &str, s: &AppState) -> Option<String> {
        let o = s.cal.options();
        let sim = &s.simulate;
        let mc = &s.montecarlo.settings;
        let v = match (table, key) {
            ("solver", "method") => o.method.to_string(),
            ("solver", "scaling") => o.scaling.to_string(),
            ("solver", "max_iterations") => o.max_iterations.to_string(),
            ("solver", "damping") => o.damping.to_string(),
            ("solver", "cost_tolerance") => o.cost_tolerance.to_string(),
            ("solver", "parameter_tolerance") => o.parameter_tolerance.to_string(),
            ("solver", "loss") => o.loss.to_string(),
            ("solver", "estimator") => o.estimator.to_string(),
            ("solver", "std_errors") => o.std_errors.to_string(),
            ("outliers", "outlier_factor") => o.outlier_factor.to_string(),
            ("simulation", "poses") => sim.poses.to_string(),
            ("simulation", "seed") => sim.seed.to_string(),
            ("simulation", "noise_angle") => sim.noise.angle_rad.to_string(),
            ("simulation", "noise_pos") => sim.noise.position_mm.to_string(),
            ("simulation", "cycles") => sim.cycles.to_string(),
            ("simulation", "abduction") => sim.abduction.to_string(),
            ("simulation", "rate_hz") => sim.rate_hz.to_string(),
            ("simulation", "outliers") => sim.outliers.to_string(),
            ("simulation", "glove_nonlinearity") => sim.glove_nonlinearity.to_string(),
            ("simulation", "joint_range") => sim.joint_range.to_string(),
            ("simulation", "init_error") => sim.init_error.to_string(),
            ("montecarlo", "trials") => mc.trials.to_string(),
            ("montecarlo", "init_error") => mc.init_error.to_string(),
            ("montecarlo", "noise_angle") => mc.noise.angle_rad.to_string(),
            ("montecarlo", "noise_pos") => mc.noise.position_mm.to_string(),
            ("montecarlo", "poses") => mc.poses.to_string(),
            ("montecarlo", "seed") => mc.seed.to_string(),
            // Unset until given (a loss scale, the outlier rule, a noise model, a hold-out).
            _ => return None,
        };
        Some(v)
    }

    /// The JS API's door for a table: the call, and its error for `{key: value}`.
    fn json_door(table: &str, s: &mut AppState, key: &str, value: serde_json::Value) -> Result<(), String> {
        let json = serde_json::json!({ key: value }).to_string();
        match table {
            "simulation" => s.simulate_json(&json),
            "montecarlo" => {
                let r = s.start_montecarlo_json(&json);
                s.montecarlo.cancel();
                r
            }
            _ => s.set_options_json(&json),
        }
    }

    #[test]
    fn the_js_api_and_the_app_start_at_the_tables_defaults_and_refuse_alike() {
        let fresh = AppState::new();
        let mut checked = 0;
        for (table, _, settings) in tables() {
            for s in settings {
                match (app_default(table, s.key, &fresh), s.default) {
                    (Some(v), _) => assert_eq!(v, s.default_text(), "{table}.{}: the app starts elsewhere", s.key),
                    (None, d) => assert!(
                        d == DefaultValue::Unset || ["noise", "holdout"].contains(&table),
                        "{table}.{}: no app value read",
                        s.key
                    ),
                }
                for bad in bad_values(s) {
                    let mut state = AppState::new();
                    let before = state.cal.options().clone();
                    let e = json_door(table, &mut state, s.key, json_of(&bad))
                        .err()
                        .unwrap_or_else(|| panic!("{table}.{}={bad} was taken by the JS API", s.key));
                    let want = s.refusal(&format!("`{bad}`"));
                    assert!(e.contains(&want), "{table}.{}={bad}: wanted `{want}`, got `{e}`", s.key);
                    assert_eq!(*state.cal.options(), before, "a refused value changes nothing");
                    checked += 1;
                }
            }
        }
        assert!(checked > 60, "{checked}");
    }

    #[test]
    fn an_exercise_setup_and_a_link_refuse_alike() {
        for (prefix, settings) in [("", &SIMULATION_SETTINGS[..]), ("mc_", &MONTECARLO_SETTINGS[..])] {
            for s in settings {
                for bad in bad_values(s) {
                    let mut state = AppState::new();
                    let setup = format!("sim=curl&{prefix}{}={bad}", s.key);
                    let e =
                        apply_setup(&mut state, &setup).err().unwrap_or_else(|| panic!("the setup {setup} was taken"));
                    let want = s.refusal(&format!("`{bad}`"));
                    assert!(e.contains(&want), "setup {prefix}{}={bad}: `{e}`", s.key);
                }
            }
        }
        for key in ["method", "scaling", "estimator"] {
            let s = SOLVER_SETTINGS.iter().find(|s| s.key == key).unwrap();
            let (_, bad) = UrlState::parse(&format!("{key}=nonsense"));
            assert!(bad[0].contains(&s.refusal("`nonsense`")), "{bad:?}");
        }
    }
}

#[test]
fn the_engines_defaults_are_the_tables() {
    let o = Options::default();
    let by = |t: &[&Setting], k: &str| t.iter().find(|s| s.key == k).unwrap().default_text();
    assert_eq!(o.max_iterations.to_string(), by(&SOLVER_SETTINGS, "max_iterations"));
    assert_eq!(o.cost_tolerance.to_string(), by(&SOLVER_SETTINGS, "cost_tolerance"));
    assert_eq!(o.method.to_string(), by(&SOLVER_SETTINGS, "method"));
    assert_eq!(o.scaling.to_string(), by(&SOLVER_SETTINGS, "scaling"));
    assert_eq!(o.outlier_factor.to_string(), by(&OUTLIER_SETTINGS, "outlier_factor"));
    let curl = CurlOptions::default();
    assert_eq!(
        (curl.cycles.to_string(), curl.rate_hz.to_string()),
        (by(&SIMULATION_SETTINGS, "cycles"), by(&SIMULATION_SETTINGS, "rate_hz"))
    );
    let mc = MonteCarloOptions::default();
    assert_eq!(mc.trials.to_string(), by(&MONTECARLO_SETTINGS, "trials"));
    assert_eq!(mc.init_error.to_string(), by(&MONTECARLO_SETTINGS, "init_error"));
    // The paper's noise is one constant set: the noise model's and the simulation's defaults.
    let paper = NoiseModel::paper(&fingercal::kinematics::Model::index_finger());
    assert_eq!(paper.position_mm.to_string(), by(&NOISE_SETTINGS, "position_noise"));
    assert_eq!(by(&NOISE_SETTINGS, "input_noise"), by(&SIMULATION_SETTINGS, "noise_angle"));
    assert_eq!(by(&NOISE_SETTINGS, "position_noise"), by(&SIMULATION_SETTINGS, "noise_pos"));
    // Every key is declared once across the tables of one front door.
    for (name, _, t) in tables() {
        let mut keys: Vec<&str> = t.iter().map(|s| s.key).collect();
        keys.sort_unstable();
        keys.dedup();
        assert_eq!(keys.len(), t.len(), "{name}: a key twice");
    }
}
