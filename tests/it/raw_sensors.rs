//! Raw glove sensors (DESIGN §4.12): the moving hand's recording with a
//! glove log in counts, a gain and a zero of its own per sensor, calibrated
//! with `--identify-sensors` from gains 20 % off and offsets 0.1 rad off;
//! the sensor file written, and applied to a second recording.

use std::path::Path;
use std::process::Command;

use fingercal::io::SensorFile;
use fingercal::kinematics::Model;

/// The glove's true sensors: (gain rad/count, offset rad) of theta2, theta3, theta4.
const SENSORS: [(f64, f64); 3] = [(0.0012, -0.30), (0.0009, 0.10), (0.0011, -0.05)];
/// Gains 20 % off, offsets 0.1 rad off.
const INIT: &str = "theta2=0.00144:-0.2,theta3=0.00072:0.2,theta4=0.00132:0.05";
const HAND: &str = "HAND_TOP,HAND_LEFT,HAND_RIGHT";

fn calibrate(dir: &Path, seed: u64, extra: &[&str]) -> serde_json::Value {
    let s = crate::moving_hand::session(24.0, seed);
    let (tsv, glove) = (dir.join(format!("hand{seed}.tsv")), dir.join(format!("raw{seed}.csv")));
    std::fs::write(&tsv, s.qualisys_tsv()).unwrap();
    std::fs::write(&glove, s.glove_csv_raw(SENSORS)).unwrap();
    let mut args = vec!["calibrate", "--markers", tsv.to_str().unwrap(), "--marker", "FINGERTIP", "--glove"];
    args.extend([glove.to_str().unwrap(), "--hand-markers", HAND, "--json"]);
    args.extend(extra);
    let out = Command::new(env!("CARGO_BIN_EXE_fingercal")).args(&args).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn value(r: &serde_json::Value, name: &str) -> (f64, Option<f64>) {
    let p = &r["parameters"][name];
    (p["value"].as_f64().unwrap(), p["std_error"].as_f64())
}

/// The offset is given: estimated, with the gains free, the RMS search lands
/// 12 ms early at a confidence of 0.94 (and the fit there is 2 % better than
/// at the true offset), so a raw glove's first calibration needs the clocks'
/// offset from a recording in angles or from the lab's sync.
#[test]
fn raw_counts_calibrate_to_the_true_gains_and_a_sensor_file_carries_them() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("sensors.json");
    let first = calibrate(
        dir.path(),
        1,
        &["--offset", "0.43", "--identify-sensors", "--sensor-init", INIT, "--write-sensors", path.to_str().unwrap()],
    );
    let warnings = first["warnings"].to_string();
    // offset_theta2 trades with theta0 (the base's rotation about a parallel axis): reduced away, with why.
    assert!(warnings.contains("offset_theta2 is not identifiable") && warnings.contains("theta0"), "{warnings}");
    assert_eq!(first["parameters"]["offset_theta2"]["identified"], false);
    assert!(first["parameters"]["offset_theta2"]["std_error"].is_null());
    let mut checked = 0;
    for (i, input) in ["theta2", "theta3", "theta4"].iter().enumerate() {
        for (name, truth) in [(format!("gain_{input}"), SENSORS[i].0), (format!("offset_{input}"), SENSORS[i].1)] {
            if first["parameters"][&name]["identified"] != true {
                continue;
            }
            let (v, se) = value(&first, &name);
            let z = (v - truth) / se.expect("an identified sensor has a standard error");
            eprintln!("{name}: {v:.6} (truth {truth}, se {:.2e}): {z:.2} se", se.unwrap());
            assert!(z.abs() < 3.0, "{name} is {z} se off");
            checked += 1;
        }
    }
    assert_eq!(checked, 5, "three gains and two offsets are identifiable");
    let file = SensorFile::load(&path, &Model::index_finger()).unwrap();
    assert_eq!(file.sensors.len(), 3);
    assert!(file.sensors["theta2"].offset_se.is_none() && file.sensors["theta3"].gain_se.is_some());
    // A second recording of the same glove, the sensors fixed from the file.
    let second = calibrate(dir.path(), 2, &["--offset", "0.43", "--sensors", path.to_str().unwrap()]);
    assert!(second["parameters"].get("gain_theta2").is_none(), "the sensor file made the readings angles");
    for name in ["d2", "d3", "d4"] {
        let ((a, sa), (b, sb)) = (value(&first, name), value(&second, name));
        let se = (sa.unwrap().powi(2) + sb.unwrap().powi(2)).sqrt();
        eprintln!("{name}: {a:.3} then {b:.3} (combined se {se:.3})");
        assert!((a - b).abs() < 2.0 * se, "{name}: {a} and {b} differ by more than 2 se ({se})");
    }
}

#[test]
fn bad_sensor_files_and_gains_are_refused() {
    let model = Model::index_finger();
    let parse = |t: &str| SensorFile::parse(t, "s.json", &model).unwrap_err().to_string();
    let other = parse(r#"{"sensors": {"wrist_flex": {"gain": 1, "offset": 0}}}"#);
    assert!(other.contains("input `wrist_flex`") && other.contains("theta2") && other.contains("s.json"), "{other}");
    assert!(parse(r#"{"sensors": {"theta2": {"gain": 0, "offset": 0}}}"#).contains("not 0"));
    assert!(parse(r#"{"sensors": {"theta2": {"gain": 1e999, "offset": 0}}}"#).contains("s.json"));
    assert!(parse(r#"{"sensors": {"theta2": {"gain": "NaN", "offset": 0}}}"#).contains("s.json"));
    assert!(parse(r#"{"sensors": {}}"#).contains("no sensors"));
    let m = Model::index_finger().with_sensor_parameters(true).unwrap();
    assert!(m.with_sensor_init("theta2=0:0").unwrap_err().to_string().contains("not 0"));
    assert!(m.with_sensor_init("theta9=1:0").unwrap_err().to_string().contains("no sensor `theta9`"));
    assert!(m.with_sensor_init("theta2=1").unwrap_err().to_string().contains("INPUT=GAIN:OFFSET"));
    // Sensors added leave the built-in model's own parameters as they were.
    assert_eq!(&m.all_parameter_names()[..18], &Model::index_finger().all_parameter_names()[..]);
    assert_eq!(m.sensor_parameters().len(), 3);
}
