//! Bad input through the CLI: a non-zero exit, a one-line message that names the
//! file and (where there is one) the line, and never a panic.

use std::path::{Path, PathBuf};
use std::process::Command;

const HEADER: &str = "t,base,theta2,theta3,theta4,x,y,z";
const ROW: &str = "0,0,0.1,0.2,0.1,-160,100,-2392";

fn dir() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).unwrap();
    p
}

fn rows(n: usize) -> String {
    let mut s = format!("{HEADER}\n");
    for i in 0..n {
        s.push_str(&format!(
            "{},0,{},{},{},-160,{},-2392\n",
            i,
            0.01 * i as f64,
            0.02 * i as f64,
            0.015 * i as f64,
            100 + i
        ));
    }
    s
}

/// Runs the CLI and returns stderr, asserting failure without a panic.
fn fails(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal")).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "{args:?} should fail; stdout {}", String::from_utf8_lossy(&out.stdout));
    assert!(!stderr.contains("panicked"), "{args:?} panicked: {stderr}");
    assert!(stderr.starts_with("error:"), "{args:?}: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "one-line error expected: {stderr}");
    stderr
}

fn calibrate_fails(name: &str, bytes: &[u8]) -> String {
    let d = dir();
    let p = write(d.path(), name, bytes);
    let msg = fails(&["calibrate", p.to_str().unwrap()]);
    assert!(msg.contains(name), "message should name the file: {msg}");
    msg
}

#[test]
fn missing_column() {
    let text = "t,theta2,theta4,x,y,z\n0,0.1,0.1,1,2,3\n";
    let msg = calibrate_fails("missing.csv", text.as_bytes());
    assert!(msg.contains(":1:") && msg.contains("theta3"), "{msg}");
}

#[test]
fn text_in_a_number() {
    let mut text = rows(20);
    text.push_str("20,0,0.1,abc,0.1,-160,100,-2392\n");
    let msg = calibrate_fails("text.csv", text.as_bytes());
    assert!(msg.contains(":22:") && msg.contains("theta3") && msg.contains("abc"), "{msg}");
    assert!(msg.contains(":22:10:"), "column of the bad field: {msg}");
}

#[test]
fn nan_inf_and_overflow() {
    for (bad, what) in [("NaN", "nan"), ("inf", "inf"), ("-infinity", "inf"), ("1e999", "1e999")] {
        let mut text = rows(15);
        text.push_str(&format!("15,0,0.1,0.2,0.1,{bad},100,-2392\n"));
        let msg = calibrate_fails("nonfinite.csv", text.as_bytes());
        assert!(msg.contains(":17:") && msg.contains("not a finite number"), "{bad}: {msg}");
        assert!(msg.to_lowercase().contains(what), "{bad}: {msg}");
    }
}

#[test]
fn empty_file_header_only_and_too_few_poses() {
    let msg = calibrate_fails("empty.csv", b"");
    assert!(msg.contains("empty"), "{msg}");
    let msg = calibrate_fails("comments.csv", b"# only a comment\n\n");
    assert!(msg.contains("empty"), "{msg}");
    let msg = calibrate_fails("header.csv", format!("{HEADER}\n").as_bytes());
    assert!(msg.contains("header only") && msg.contains(":1:"), "{msg}");
    let msg = calibrate_fails("few.csv", rows(5).as_bytes());
    assert!(msg.contains("too few poses") && msg.contains("5 poses"), "{msg}");
}

#[test]
fn short_and_long_rows() {
    let mut text = rows(12);
    text.push_str("12,0,0.1,0.2\n");
    let msg = calibrate_fails("short.csv", text.as_bytes());
    assert!(msg.contains(":14:") && msg.contains("4 fields"), "{msg}");
    let mut text = rows(12);
    text.push_str(&format!("{ROW},7,8\n"));
    let msg = calibrate_fails("long.csv", text.as_bytes());
    assert!(msg.contains(":14:") && msg.contains("10 fields"), "{msg}");
}

#[test]
fn binary_garbage() {
    let garbage: Vec<u8> = (0..4096u32).map(|i| (i.wrapping_mul(2654435761) >> 13) as u8).collect();
    let msg = calibrate_fails("garbage.csv", &garbage);
    assert!(msg.contains("binary") || msg.contains("UTF-8"), "{msg}");
    let mut text = rows(3).into_bytes();
    text.extend_from_slice(b"3,0,\xff\xfe,0.2,0.1,1,2,3\n");
    let msg = calibrate_fails("latin1.csv", &text);
    assert!(msg.contains(":5:") && msg.contains("UTF-8"), "{msg}");
}

#[test]
fn duplicate_columns() {
    let text = "t,theta2,theta3,theta4,x,y,z,theta3\n0,0.1,0.2,0.1,1,2,3,4\n";
    let msg = calibrate_fails("dup.csv", text.as_bytes());
    assert!(msg.contains(":1:") && msg.contains("duplicate column `theta3`"), "{msg}");
}

#[test]
fn bad_json_trial() {
    let msg = calibrate_fails("trunc.json", br#"{"poses": [{"theta2": 0.1, "theta3": "#);
    assert!(msg.contains("trunc.json:1:"), "{msg}");
    let msg = calibrate_fails("big.json", br#"{"poses": [{"theta2": 1e999}]}"#);
    assert!(msg.contains(":1:"), "{msg}");
    let msg =
        calibrate_fails("missing.json", br#"{"poses": [{"theta2": 0.1, "theta3": 0.1, "x": 1, "y": 2, "z": 3}]}"#);
    assert!(msg.contains("pose 1") && msg.contains("theta4"), "{msg}");
}

fn model_fails(text: &str) -> String {
    let d = dir();
    let trial = write(d.path(), "ok.csv", rows(30).as_bytes());
    let model = write(d.path(), "model.json", text.as_bytes());
    let msg = fails(&["calibrate", trial.to_str().unwrap(), "--model", model.to_str().unwrap()]);
    assert!(msg.contains("model.json"), "{msg}");
    msg
}

#[test]
fn bad_model_json() {
    let good = fingercal::kinematics::Model::index_finger().to_json();
    // A link that names a parameter the model does not have.
    let unknown = good.replacen("\"s\": \"s0\"", "\"s\": \"s9\"", 1);
    let msg = model_fails(&unknown);
    assert!(msg.contains("unknown parameter `s9`"), "{msg}");
    // A field that is not part of the format.
    let extra = good.replacen("\"identify\": true", "\"identify\": true, \"colour\": 3", 1);
    let msg = model_fails(&extra);
    assert!(msg.contains("colour") && msg.contains(".json:"), "{msg}");
    // A wrong type.
    let wrong = good.replacen("\"nominal\": 1.57", "\"nominal\": \"1.57\"", 1);
    let msg = model_fails(&wrong);
    assert!(msg.contains("invalid type") && msg.contains("model.json:"), "{msg}");
    // Truncated text.
    let msg = model_fails(&good[..good.len() / 2]);
    assert!(msg.contains("EOF") || msg.contains("end of"), "{msg}");
}

#[test]
fn missing_path_and_directory() {
    let msg = fails(&["calibrate", "/no/such/trial.csv"]);
    assert!(msg.contains("/no/such/trial.csv") && msg.contains("no such file"), "{msg}");
    let d = dir();
    let msg = fails(&["analyze", d.path().to_str().unwrap()]);
    assert!(msg.contains("directory"), "{msg}");
    let msg = fails(&["calibrate", "assets/trial1.csv", "--model", "/no/model.json"]);
    assert!(msg.contains("/no/model.json"), "{msg}");
}

#[test]
fn accepted_variants_bom_crlf_comments_extra_columns_any_order() {
    let d = dir();
    let mut text = String::from("\u{feff}# exported by a tracker\r\nz,y,x,extra,theta4,theta3,theta2\r\n");
    let model = fingercal::kinematics::Model::index_finger();
    let truth = fingercal::kinematics::Model::index_finger_truth();
    for i in 0..40 {
        let q = [0.0, 0.02 * i as f64, 0.03 * i as f64, 0.02 * i as f64];
        let y = model.endpoint(&truth, &q);
        text.push_str(&format!("{},{},{},ignored,{},{},{}\r\n", y.z, y.y, y.x, q[3], q[2], q[1]));
        if i == 10 {
            text.push_str("# a comment in the middle\r\n");
        }
    }
    let p = write(d.path(), "variant.csv", text.as_bytes());
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal"))
        .args(["calibrate", p.to_str().unwrap(), "--json"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["poses"], 40);
    assert!(v["rms_mm"].as_f64().unwrap() < 1e-6);
}

#[test]
fn bad_arguments_are_clear() {
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal"))
        .args(["calibrate", "assets/trial1.csv", "--scaling", "bogus"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("bogus"));
    // A negative noise level is refused by its own check, not by clap taking
    // `-1` for an unknown flag (as `--noise-angle -1` would be), and nothing
    // is written.
    let d = dir();
    let out_file = d.path().join("x.csv");
    for flag in ["--noise-angle", "--noise-pos"] {
        let e = arg_fails(&["simulate", "--poses", "20", &format!("{flag}=-1"), "-o", out_file.to_str().unwrap()]);
        assert!(e.contains(flag) && e.contains("must be a number >= 0 (") && e.contains("not `-1`"), "{flag}: {e}");
        assert!(!out_file.exists(), "{flag}: a trial was written");
    }
}

#[test]
fn huge_but_finite_numbers_fail_cleanly() {
    let mut text = rows(12);
    text.push_str("12,0,0.1,0.2,0.1,1e300,1e300,1e300\n");
    let msg = calibrate_fails("huge.csv", text.as_bytes());
    assert!(msg.contains("not finite"), "{msg}");
    // A model without inputs is refused, not divided by zero.
    let mut m: serde_json::Value =
        serde_json::from_str(&fingercal::kinematics::Model::index_finger().to_json()).unwrap();
    m["inputs"] = serde_json::json!([]);
    let msg = model_fails(&m.to_string());
    assert!(msg.contains("no inputs"), "{msg}");
}

/// A message that names the limit and the file.
fn names_limit(msg: &str, limit: &str, file: &str) {
    assert!(msg.contains(limit), "should name {limit}: {msg}");
    assert!(msg.contains(file), "should name {file}: {msg}");
}

#[test]
fn trial_byte_limit() {
    let d = dir();
    let p = d.path().join("huge.csv");
    // A sparse file one byte over the limit: the size is refused before reading.
    let f = std::fs::File::create(&p).unwrap();
    f.set_len(fingercal::limits::MAX_TRIAL_BYTES + 1).unwrap();
    let msg = fails(&["calibrate", p.to_str().unwrap()]);
    names_limit(&msg, "MAX_TRIAL_BYTES", "huge.csv");
    // The app and the JS API hand bytes over directly: the same limit holds.
    let bytes = vec![b' '; fingercal::limits::MAX_TRIAL_BYTES as usize + 1];
    let err = fingercal::Trial::from_bytes(&bytes, "dropped.csv", &fingercal::kinematics::Model::index_finger())
        .unwrap_err()
        .to_string();
    names_limit(&err, "MAX_TRIAL_BYTES", "dropped.csv");
}

#[test]
fn pose_limit() {
    let n = fingercal::limits::MAX_POSES + 1;
    let mut text = String::with_capacity(n * 24 + 64);
    text.push_str("theta2,theta3,theta4,x,y,z\n");
    for _ in 0..n {
        text.push_str("0.1,0.2,0.1,1,2,3\n");
    }
    let msg = calibrate_fails("many.csv", text.as_bytes());
    names_limit(&msg, "MAX_POSES", "many.csv");
    // It stops at the first pose over the limit and says where.
    assert!(msg.contains(&format!(":{}:", n + 1)), "{msg}");
}

#[test]
fn column_limit() {
    let mut header: Vec<String> = ["theta2", "theta3", "theta4", "x", "y", "z"].map(String::from).to_vec();
    header.extend((0..300).map(|i| format!("extra{i}")));
    let text = header.join(",") + "\n";
    let msg = calibrate_fails("wide.csv", text.as_bytes());
    names_limit(&msg, "MAX_COLUMNS", "wide.csv");
    assert!(msg.contains(":1:"), "{msg}");
}

#[test]
fn parameter_limit() {
    let mut m: serde_json::Value =
        serde_json::from_str(&fingercal::kinematics::Model::index_finger().to_json()).unwrap();
    let params = m["parameters"].as_array_mut().unwrap();
    for i in 0..fingercal::limits::MAX_PARAMETERS {
        params.push(serde_json::json!({"name": format!("p{i}"), "unit": "mm", "nominal": 0.0, "identify": false}));
    }
    let msg = model_fails(&m.to_string());
    names_limit(&msg, "MAX_PARAMETERS", "model.json");
}

#[test]
fn montecarlo_size_limit() {
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal"))
        .args(["montecarlo", "--trials", "100000", "--poses", "500"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success());
    assert!(err.contains("MAX_MONTECARLO_POSES") && err.contains("50000000"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

#[test]
fn unreadable_file_is_reported_with_the_os_error() {
    // A path through a regular file: the OS says "not a directory", not "empty file".
    let msg = fails(&["calibrate", "assets/trial1.csv/inner.csv"]);
    assert!(msg.contains("cannot read: not a directory"), "{msg}");
    assert!(!msg.contains("empty"), "{msg}");
}

/// A bad argument: clap's error, whose first line says what is wrong.
fn arg_fails(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal")).args(args).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success() && !stderr.contains("panicked"), "{args:?}: {stderr}");
    stderr.lines().next().unwrap_or("").to_string()
}

#[test]
fn holdout_loss_scale_and_validate_arguments() {
    let d = dir();
    let t = write(d.path(), "t.csv", rows(30).as_bytes());
    let t = t.to_str().unwrap();
    for bad in ["0", "0.95", "-0.2", "1", "nan", "abc"] {
        let e = arg_fails(&["calibrate", t, &format!("--holdout={bad}")]);
        assert!(e.contains("--holdout") && e.contains("(0, 0.9]"), "{bad}: {e}");
    }
    // 30 poses, 0.9 held out: 3 left for 9 parameters (3m > L needs 4).
    let e = fails(&["calibrate", t, "--holdout", "0.9"]);
    assert!(e.contains("too few poses left to fit: 3 of 30") && e.contains("t.csv"), "{e}");
    for bad in ["0", "-1", "inf", "NaN"] {
        let e = arg_fails(&["calibrate", t, "--loss", "huber", &format!("--loss-scale={bad}")]);
        assert!(e.contains("--loss-scale") && e.contains("`loss_scale` must be a number > 0 (mm)"), "{bad}: {e}");
    }
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal")).args(["calibrate", t, "--loss", "tukey"]).output().unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("tukey") && e.contains("huber") && e.contains("cauchy"), "{e}");
    // A --validate file that fails to parse: file, line and column.
    let v = write(d.path(), "v.csv", format!("{HEADER}\n{ROW}\n0,0,0.1,oops,0.1,-160,100,-2392\n").as_bytes());
    let e = fails(&["calibrate", t, "--validate", v.to_str().unwrap()]);
    assert!(e.contains("v.csv:3:") && e.contains("oops"), "{e}");
    let e = fails(&["calibrate", t, "--validate", d.path().join("none.csv").to_str().unwrap()]);
    assert!(e.contains("none.csv"), "{e}");
}

#[test]
fn compare_needs_two_trials_of_one_model() {
    let d = dir();
    let a = write(d.path(), "a.csv", rows(30).as_bytes());
    // A trial of another model: no theta4 column.
    let b = write(d.path(), "b.csv", b"t,theta2,theta3,x,y,z\n0,0.1,0.2,-160,100,-2392\n");
    let e = fails(&["compare", a.to_str().unwrap(), b.to_str().unwrap()]);
    assert!(e.contains("b.csv:1:1") && e.contains("theta4"), "{e}");
    let e = arg_fails(&["compare", a.to_str().unwrap()]);
    assert!(e.contains("required"), "{e}");
}

#[test]
fn select_and_poses_from_bad_input() {
    let d = dir();
    let e = fails(&["select", "assets/trial1.csv", "--poses", "2"]);
    assert!(e.contains("cannot select 2 poses") && e.contains("K >= 3"), "{e}");
    let e = fails(&["select", "assets/trial1.csv", "--poses", "600"]);
    assert!(e.contains("cannot select 600 poses") && e.contains("has 500"), "{e}");
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal"))
        .args(["select", "assets/trial1.csv", "--poses", "10", "--criterion", "o9"])
        .output()
        .unwrap();
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && e.contains("o9") && e.contains("o1") && e.contains("o5"), "{e}");
    for (body, says) in [
        (r#"{"poses": [1, 2, 900]}"#, "poses[2] = 900 is out of range"),
        (r#"{"poses": [1, 2, 2]}"#, "poses[2] = 2 is a duplicate"),
        (r#"{"poses": [1, "x"]}"#, "not a whole number"),
    ] {
        let f = write(d.path(), "sel.json", body.as_bytes());
        let e = fails(&["calibrate", "assets/trial1.csv", "--poses-from", f.to_str().unwrap()]);
        assert!(e.contains("sel.json") && e.contains(says), "{e}");
    }
    // Fewer selected poses than the parameters need.
    let f = write(d.path(), "few.json", b"[1, 2, 3]");
    let e = fails(&["calibrate", "assets/trial1.csv", "--poses-from", f.to_str().unwrap()]);
    assert!(e.contains("too few poses left to fit: 3 of 500"), "{e}");
    let e = arg_fails(&["calibrate", "assets/trial1.csv", "--poses-from", f.to_str().unwrap(), "--holdout", "0.3"]);
    assert!(e.contains("cannot be used with"), "{e}");
}

#[test]
fn a_closed_stdout_ends_quietly_without_a_panic() {
    use std::io::Read;
    use std::process::Stdio;
    for args in [&["analyze", "assets/trial1.csv"][..], &["simulate", "--poses", "20000", "-o", "-"][..]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_fingercal"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        // Read one byte, then close the pipe, as `| head -c1` does.
        let mut out = child.stdout.take().unwrap();
        let mut byte = [0u8; 1];
        out.read_exact(&mut byte).unwrap();
        drop(out);
        let status = child.wait().unwrap();
        let mut err = String::new();
        child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(status.success(), "{args:?}: {status:?} {err}");
    }
}
