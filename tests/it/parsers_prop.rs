//! Property tests of the trial (CSV, JSON) and model parsers: arbitrary bytes
//! and mutations of valid files never panic, every error names a line and a
//! column inside the file, and a valid trial written back reads back equal.
//! `cargo test --release --test it parsers_prop -- --ignored` runs the long version.

use fingercal::kinematics::Model;
use fingercal::{Error, Trial};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};

fn sample_csv() -> &'static str {
    // The first 40 poses of trial 1 are enough to be a valid file.
    static TEXT: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    TEXT.get_or_init(|| fingercal::samples::SAMPLES[0].text.lines().take(45).collect::<Vec<_>>().join("\n") + "\n")
}

fn sample_json() -> String {
    let model = Model::index_finger();
    let trial = Trial::from_bytes(sample_csv().as_bytes(), "t.csv", &model).unwrap();
    let poses: Vec<serde_json::Value> = (0..trial.len())
        .map(|p| {
            let q = trial.pose(p);
            serde_json::json!({"t": trial.time[p], "base": q[0], "theta2": q[1], "theta3": q[2], "theta4": q[3],
                "x": trial.measured[p].x, "y": trial.measured[p].y, "z": trial.measured[p].z})
        })
        .collect();
    serde_json::to_string_pretty(&serde_json::json!({"name": "t", "poses": poses})).unwrap()
}

/// The error names a line and a column, and both lie inside `bytes`.
fn position_inside(e: &Error, bytes: &[u8]) -> Result<(), TestCaseError> {
    let (Some(line), Some(col)) = (e.line, e.column) else {
        return Err(TestCaseError::fail(format!("no line and column: {e}")));
    };
    let lines: Vec<&[u8]> = bytes.split(|&b| b == b'\n').collect();
    prop_assert!(line >= 1 && line <= lines.len(), "line {} of {}: {}", line, lines.len(), e);
    let len = lines[line - 1].len();
    prop_assert!(col >= 1 && col <= len + 1, "column {} of a {}-byte line {}: {}", col, len, line, e);
    Ok(())
}

fn check_trial_bytes(bytes: &[u8]) -> Result<(), TestCaseError> {
    let model = Model::index_finger();
    match Trial::from_bytes(bytes, "f.csv", &model) {
        Ok(t) => {
            prop_assert!(!t.is_empty());
            prop_assert!(t.inputs.iter().chain(&t.time).all(|v| v.is_finite()));
            prop_assert!(t.measured.iter().all(|y| y.iter().all(|v| v.is_finite())));
        }
        Err(e) => {
            prop_assert!(e.to_string().starts_with("f.csv:"), "{}", e);
            position_inside(&e, bytes)?;
        }
    }
    Ok(())
}

fn check_model_bytes(bytes: &[u8]) -> Result<(), TestCaseError> {
    let Ok(text) = std::str::from_utf8(bytes) else { return Ok(()) };
    if let Err(e) = Model::from_json(text) {
        position_inside(&e, bytes)?;
    }
    Ok(())
}

/// A valid file with a few bytes inserted, deleted or replaced.
fn mutated(base: Vec<u8>) -> impl Strategy<Value = Vec<u8>> {
    let n = base.len();
    prop::collection::vec((0..n, 0u8..3, any::<u8>(), prop::sample::select(b",.-e\n\"{}[]:0123456789 ".to_vec())), 1..6)
        .prop_map(move |edits| {
            let mut b = base.clone();
            for (at, kind, byte, text_byte) in edits {
                let at = at.min(b.len().saturating_sub(1));
                let v = if byte % 2 == 0 { text_byte } else { byte };
                match kind {
                    0 if !b.is_empty() => {
                        b.remove(at);
                    }
                    1 => b.insert(at, v),
                    _ if !b.is_empty() => b[at] = v,
                    _ => {}
                }
            }
            b
        })
}

fn trial_strategy() -> impl Strategy<Value = Trial> {
    let pose = (
        (-0.35f64..0.35, 0.0f64..1.6, 0.0f64..1.8, 0.0f64..1.4),
        (-3000.0f64..3000.0, -3000.0f64..3000.0, -3000.0f64..3000.0),
    );
    prop::collection::vec(pose, 1..40).prop_map(|poses| {
        let mut inputs = Vec::new();
        let mut measured = Vec::new();
        for ((b, t2, t3, t4), (x, y, z)) in &poses {
            inputs.extend_from_slice(&[*b, *t2, *t3, *t4]);
            measured.push(nalgebra::Vector3::new(*x, *y, *z));
        }
        Trial {
            name: "round.csv".into(),
            input_names: ["base", "theta2", "theta3", "theta4"].map(String::from).to_vec(),
            inputs,
            measured,
            time: (0..poses.len()).map(|p| p as f64 * 0.04).collect(),
        }
    })
}

fn run_all(cases: u32) {
    let config = Config { cases, failure_persistence: None, ..Config::default() };
    let model = Model::index_finger();
    let csv = sample_csv().as_bytes().to_vec();
    let json = sample_json().into_bytes();
    let model_json = model.to_json().into_bytes();
    let mut runner = TestRunner::new(config.clone());
    runner.run(&prop::collection::vec(any::<u8>(), 0..600), |b| check_trial_bytes(&b)).unwrap();
    // Mostly-text bytes reach deeper into the CSV reader than random bytes do.
    let texty = prop::collection::vec(prop::sample::select(b"tbasehx yz,0123456789.-e\n\r#\"".to_vec()), 0..400);
    runner.run(&texty, |b| check_trial_bytes(&b)).unwrap();
    runner.run(&mutated(csv), |b| check_trial_bytes(&b)).unwrap();
    runner.run(&mutated(json), |b| check_trial_bytes(&b)).unwrap();
    runner.run(&prop::collection::vec(any::<u8>(), 0..600), |b| check_model_bytes(&b)).unwrap();
    runner.run(&mutated(model_json), |b| check_model_bytes(&b)).unwrap();
    runner
        .run(&trial_strategy(), |t| {
            let text = t.to_csv("written by the round-trip test");
            let back = Trial::from_bytes(text.as_bytes(), "round.csv", &model)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            prop_assert_eq!(back, t);
            Ok(())
        })
        .unwrap();
}

#[test]
fn parsers_never_panic_and_name_positions_inside_the_file() {
    run_all(256);
}

/// The long run: `cargo test --release --test it parsers_long_run -- --ignored`.
#[test]
#[ignore]
fn parsers_long_run() {
    let cases = std::env::var("FINGERCAL_PROP_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(20_000);
    let start = std::time::Instant::now();
    run_all(cases);
    eprintln!("7 properties x {cases} cases in {:.1} s", start.elapsed().as_secs_f64());
}
