//! From the lab (DESIGN §4.11): a simulated session written as a marker file
//! (C3D with c3dio's writer, TRC, Qualisys TSV) and a glove log on its own
//! clock imports to a trial that calibrates to the truth, with the offset
//! found; bad recordings fail whole, with a message naming the file.

use std::path::{Path, PathBuf};

use fingercal::calibration::{Calibration, Options};
use fingercal::io::lab::{import, import_bytes, ImportOptions, Imported};
use fingercal::kinematics::Model;
use fingercal::sim::{LabSession, LabSessionOptions, Noise};

/// The glove starts this much later than the tracker, s.
pub const TRUE_OFFSET: f64 = 0.37;

/// The session every round trip records (`fingercal::sim::LabSession`).
pub type Session = LabSession;

/// `seconds` of curling, the markers at 100 Hz with a few hidden frames.
pub fn session(seconds: f64, seed: u64) -> Session {
    drifting_session(seconds, seed, 0.0, GLOVE_NOISE_RAD)
}

/// The glove's noise of the round trips, rad: least squares with noisy
/// angles is biased (DESIGN §5); at the paper's 0.035 rad the largest
/// parameter error of these round trips is 4-6 standard errors with the
/// offset found to 0.4 ms, which tests the estimator, not the import.
const GLOVE_NOISE_RAD: f64 = 0.01;

/// As `session`, the glove's clock running `drift` (s/s) fast.
pub fn drifting_session(seconds: f64, seed: u64, drift: f64, glove_noise_rad: f64) -> Session {
    let hidden = (500..505).chain(1200..1203).chain([1700]).collect();
    let o = LabSessionOptions {
        seconds,
        seed,
        offset_s: TRUE_OFFSET,
        drift,
        glove_noise_rad,
        hidden,
        ..Default::default()
    };
    LabSession::simulate(&Model::index_finger(), &Model::index_finger_truth(), &o)
}

fn other(f: usize) -> [[f64; 3]; 2] {
    LabSession::other_markers(f)
}

/// The session as a C3D in metres through c3dio's writer; frame 1700 is
/// stored as zeros without the residual flag, frame 501 as NaN.
pub fn write_c3d(s: &Session, path: &Path) {
    use c3dio::prelude::*;
    let mut c3d = s.c3d();
    if s.marker_frames() > 1700 {
        c3d.points.points[(1700, 1)] = MarkerPoint::new(0.0, 0.0, 0.0);
        c3d.points.points[(501, 1)] = MarkerPoint::new(f32::NAN, f32::NAN, f32::NAN);
    }
    c3d.write_path(path.to_path_buf()).unwrap();
}

/// The session as OpenSim's TRC, mm, hidden frames as empty cells.
pub fn trc_text(s: &Session) -> String {
    let n = s.marker_frames();
    let mut out = format!("PathFileType\t4\t(X/Y/Z)\ttrial.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n100.0\t100.0\t{n}\t3\tmm\t100.0\t1\t{n}\n");
    out.push_str("Frame#\tTime\tWRIST\t\t\tFINGERTIP\t\t\tMCP\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\n\n");
    for (f, tip) in s.tip.iter().enumerate() {
        let [w, m] = other(f);
        let cell = |p: Option<[f64; 3]>| p.map_or("\t\t".to_string(), |p| format!("{}\t{}\t{}", p[0], p[1], p[2]));
        out.push_str(&format!(
            "{}\t{}\t{}\t{}\t{}\n",
            f + 1,
            f as f64 / 100.0,
            cell(Some(w)),
            cell(*tip),
            cell(Some(m))
        ));
    }
    out
}

/// The session as a Qualisys TSV export with Frame/Time columns, hidden frames as zeros.
pub fn qualisys_text(s: &Session) -> String {
    let n = s.marker_frames();
    let mut out = format!("NO_OF_FRAMES\t{n}\nNO_OF_CAMERAS\t8\nNO_OF_MARKERS\t3\nFREQUENCY\t100\nNO_OF_ANALOG\t0\nANALOG_FREQUENCY\t0\nDESCRIPTION\t--\nTIME_STAMP\t2024-01-01, 10:00:00\nDATA_INCLUDED\t3D\nEVENT\tstart\t1\t0.000\nMARKER_NAMES\tWRIST\tFINGERTIP\tMCP\nTRAJECTORY_TYPES\tMeasured\tMeasured\tMeasured\n");
    out.push_str(
        "Frame\tTime\tWRIST X\tWRIST Y\tWRIST Z\tFINGERTIP X\tFINGERTIP Y\tFINGERTIP Z\tMCP X\tMCP Y\tMCP Z\n",
    );
    for (f, tip) in s.tip.iter().enumerate() {
        let [w, m] = other(f);
        let cell = |p: [f64; 3]| format!("{:.3}\t{:.3}\t{:.3}", p[0], p[1], p[2]);
        let t = tip.map_or("0.000\t0.000\t0.000".to_string(), cell);
        out.push_str(&format!("{}\t{:.3}\t{}\t{}\t{}\n", f + 1, f as f64 / 100.0, cell(w), t, cell(m)));
    }
    out
}

/// The glove log: radians named as the model's inputs, or degrees under other names.
pub fn glove_text(s: &Session, degrees: bool) -> String {
    s.glove_csv(degrees)
}

pub fn tmp() -> tempfile::TempDir {
    tempfile::tempdir().unwrap()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Calibrates an import; prints and returns (offset error ms, largest |error|/se).
fn check_round_trip(imported: &Imported, what: &str) -> (f64, f64) {
    let r = &imported.report;
    let offset_error_ms = (r.offset_s - TRUE_OFFSET).abs() * 1000.0;
    let model = Model::index_finger();
    let mut cal = Calibration::new(model.clone(), imported.trial.clone(), Options::default()).unwrap();
    cal.solve();
    let truth = Model::index_finger_truth();
    let se = &cal.statistics().std_errors;
    let mut worst: f64 = 0.0;
    for &j in cal.identified() {
        let z = (cal.parameters()[j] - truth[j]).abs() / se[j].expect("a standard error");
        worst = worst.max(z);
    }
    eprintln!(
        "{what}: offset {:.5} s (error {offset_error_ms:.3} ms), confidence {:?}, kept {} of {}, largest parameter error {worst:.2} se, rms {:.3} mm",
        r.offset_s, r.confidence, r.frames_kept, r.marker_frames, cal.fit().rms_mm
    );
    assert!(offset_error_ms < 5.0, "{what}: offset {} s", r.offset_s);
    assert!(worst < 3.0, "{what}: a parameter is {worst} standard errors off");
    (offset_error_ms, worst)
}

#[test]
fn c3d_round_trip_finds_the_offset_and_the_truth() {
    let s = session(24.0, 7);
    let dir = tmp();
    let markers = dir.path().join("trial.c3d");
    write_c3d(&s, &markers);
    let glove = write(dir.path(), "glove.csv", &glove_text(&s, false));
    let imported = import(&markers, &glove, &Model::index_finger(), &ImportOptions::new("FINGERTIP")).unwrap();
    let r = &imported.report;
    assert_eq!((r.marker_format.as_str(), r.marker_units.as_str(), r.marker_rate_hz), ("C3D", "m", 100.0));
    assert_eq!(r.dropped_marker_gap, 9, "5 + 3 hidden frames and one zero frame");
    assert_eq!(r.gap_count, 3);
    assert!((r.glove_rate_hz - 50.0).abs() < 1e-6);
    check_round_trip(&imported, "C3D");
    let csv = imported.trial.to_csv(&r.provenance());
    assert!(
        csv.starts_with("# fingercal import: markers ") && csv.contains("\n# offset: ") && csv.contains("\n# frames: ")
    );
}

#[test]
fn trc_round_trip_finds_the_offset_and_the_truth() {
    let s = session(24.0, 8);
    let dir = tmp();
    let markers = write(dir.path(), "trial.trc", &trc_text(&s));
    let glove = write(dir.path(), "glove.csv", &glove_text(&s, false));
    let imported = import(&markers, &glove, &Model::index_finger(), &ImportOptions::new("fingertip")).unwrap();
    assert_eq!(imported.report.marker_format, "TRC");
    assert_eq!(imported.report.dropped_marker_gap, 9);
    check_round_trip(&imported, "TRC");
}

#[test]
fn qualisys_round_trip_with_a_mapped_glove_in_degrees() {
    let s = session(24.0, 9);
    let dir = tmp();
    let markers = write(dir.path(), "trial.tsv", &qualisys_text(&s));
    let glove = write(dir.path(), "glove.csv", &glove_text(&s, true));
    let mut opts = ImportOptions::new("FINGERTIP");
    opts.glove.map = fingercal::io::lab::parse_map("theta2=MCP,theta3=PIP,theta4=DIP").unwrap();
    let imported = import(&markers, &glove, &Model::index_finger(), &opts).unwrap();
    assert_eq!(imported.report.marker_format, "Qualisys TSV");
    assert!(imported.report.glove_degrees, "the header says deg");
    check_round_trip(&imported, "Qualisys TSV");
}

/// The session as a generic CSV export (`Time`, `FINGERTIP_X` ...), its first
/// `skip` frames cut and its time restarted at 0: the glove then started first.
fn generic_csv_text(s: &Session, skip: usize) -> String {
    let mut out = "# units: mm\nFrame,Time,WRIST_X,WRIST_Y,WRIST_Z,FINGERTIP_X,FINGERTIP_Y,FINGERTIP_Z\n".to_string();
    for (f, tip) in s.tip.iter().enumerate().skip(skip) {
        let [w, _] = other(f);
        let t = tip.map_or(",,".to_string(), |p| format!("{},{},{}", p[0], p[1], p[2]));
        out.push_str(&format!("{},{},{},{},{},{t}\n", f - skip, (f - skip) as f64 / 100.0, w[0], w[1], w[2]));
    }
    out
}

/// The session as a Vicon Nexus CSV (Trajectories section), hidden frames empty.
pub fn vicon_text(s: &Session) -> String {
    let mut out =
        "Trajectories\n100\n,,Sub:WRIST,,,Sub:FINGERTIP,,\nFrame,Sub Frame,X,Y,Z,X,Y,Z\n,,mm,mm,mm,mm,mm,mm\n"
            .to_string();
    for (f, tip) in s.tip.iter().enumerate() {
        let [w, _] = other(f);
        let t = tip.map_or(",,".to_string(), |p| format!("{},{},{}", p[0], p[1], p[2]));
        out.push_str(&format!("{},0,{},{},{},{t}\n", f + 1, w[0], w[1], w[2]));
    }
    out + "\nModel Outputs\n100\n"
}

#[test]
fn a_vicon_csv_round_trip() {
    let s = session(24.0, 14);
    let dir = tmp();
    let markers = write(dir.path(), "trial.csv", &vicon_text(&s));
    let glove = write(dir.path(), "glove.csv", &glove_text(&s, false));
    let imported = import(&markers, &glove, &Model::index_finger(), &ImportOptions::new("FINGERTIP")).unwrap();
    assert_eq!((imported.report.marker_format.as_str(), imported.report.marker_frames), ("Vicon CSV", 2400));
    assert_eq!(imported.report.dropped_marker_gap, 9);
    check_round_trip(&imported, "Vicon CSV");
}

#[test]
fn a_generic_csv_whose_tracker_started_after_the_glove() {
    let s = session(24.0, 12);
    let dir = tmp();
    let markers = write(dir.path(), "trial.csv", &generic_csv_text(&s, 100));
    let glove = write(dir.path(), "glove.csv", &glove_text(&s, false));
    let imported = import(&markers, &glove, &Model::index_finger(), &ImportOptions::new("fingertip")).unwrap();
    let r = &imported.report;
    assert_eq!((r.marker_format.as_str(), r.marker_rate_hz), ("CSV", 100.0));
    // The markers now start 1 s later: marker time = glove time + 0.37 - 1.
    let error_ms = (r.offset_s - (TRUE_OFFSET - 1.0)).abs() * 1000.0;
    eprintln!("generic CSV: offset {:.5} s (error {error_ms:.3} ms)", r.offset_s);
    assert!(error_ms < 5.0, "offset {}", r.offset_s);
}

#[test]
fn the_offset_is_found_with_the_papers_glove_noise_in_every_format() {
    let s = drifting_session(24.0, 13, 0.0, Noise::PAPER.angle_rad);
    let dir = tmp();
    let c3d = dir.path().join("trial.c3d");
    write_c3d(&s, &c3d);
    let trc = write(dir.path(), "trial.trc", &trc_text(&s));
    let tsv = write(dir.path(), "trial.tsv", &qualisys_text(&s));
    let glove = write(dir.path(), "glove.csv", &glove_text(&s, false));
    for markers in [c3d, trc, tsv] {
        let imported = import(&markers, &glove, &Model::index_finger(), &ImportOptions::new("FINGERTIP")).unwrap();
        let error_ms = (imported.report.offset_s - TRUE_OFFSET).abs() * 1000.0;
        eprintln!("{} at 0.035 rad: offset error {error_ms:.3} ms", imported.report.marker_format);
        assert!(error_ms < 5.0, "{}: offset {}", markers.display(), imported.report.offset_s);
    }
}

#[test]
fn a_given_offset_is_used_and_the_drift_reported() {
    let s = session(24.0, 10);
    let dir = tmp();
    let markers = write(dir.path(), "trial.trc", &trc_text(&s));
    let glove = write(dir.path(), "glove.csv", &glove_text(&s, false));
    let mut opts = ImportOptions::new("FINGERTIP");
    opts.offset = Some(TRUE_OFFSET);
    let imported = import(&markers, &glove, &Model::index_finger(), &opts).unwrap();
    let r = &imported.report;
    assert!(r.offset_given && r.offset_s == TRUE_OFFSET && r.confidence.is_none());
    let drift = r.drift.as_ref().expect("a drift estimate");
    assert_eq!(drift.windows.len(), 4);
    assert!(drift.slope_s_per_s.abs() < 1e-3, "no drift was simulated: {}", drift.slope_s_per_s);
    assert!(r.dropped_outside > 0, "the glove starts later and stops earlier");
}

#[test]
fn a_drifting_glove_clock_is_seen_and_applied_with_drift() {
    let s = drifting_session(24.0, 11, 1e-3, GLOVE_NOISE_RAD);
    let dir = tmp();
    let markers = write(dir.path(), "trial.trc", &trc_text(&s));
    let glove = write(dir.path(), "glove.csv", &glove_text(&s, false));
    let model = Model::index_finger();
    let plain = import(&markers, &glove, &model, &ImportOptions::new("FINGERTIP")).unwrap();
    let slope = plain.report.drift.as_ref().expect("a drift estimate").slope_s_per_s;
    // The glove counts 1 + 1e-3 s a second: the offset falls by 1e-3 s a second.
    assert!((slope + 1e-3).abs() < 2e-4, "a 1000 ppm drift read as {slope}");
    let opts = ImportOptions { drift: true, ..ImportOptions::new("FINGERTIP") };
    let applied = import(&markers, &glove, &model, &opts).unwrap();
    assert!(applied.report.drift.as_ref().unwrap().applied);
    let rms = |i: &Imported| {
        let mut cal = Calibration::new(model.clone(), i.trial.clone(), Options::default()).unwrap();
        cal.solve();
        cal.fit().rms_mm
    };
    let (without, with) = (rms(&plain), rms(&applied));
    eprintln!(
        "glove clock 1e-3 s/s fast, slope read as {slope:.3e}; rms {without:.3} mm without, {with:.3} mm with --drift"
    );
    assert!(with < without, "{with} vs {without}");
}

/// The error of importing these bytes (marker file `m.*`, glove `g.csv`).
fn import_error(markers: &[u8], marker_name: &str, glove: &str, opts: &ImportOptions) -> String {
    let r = import_bytes((markers, marker_name), (glove.as_bytes(), "g.csv"), &Model::index_finger(), opts);
    r.expect_err("an error").to_string()
}

/// The session as C3D bytes.
pub fn c3d_bytes(s: &Session) -> Vec<u8> {
    let dir = tmp();
    let p = dir.path().join("m.c3d");
    write_c3d(s, &p);
    std::fs::read(p).unwrap()
}

#[test]
fn bad_c3d_files_are_refused_whole() {
    let s = session(6.0, 1);
    let bytes = c3d_bytes(&s);
    let glove = glove_text(&s, false);
    let opts = ImportOptions::new("FINGERTIP");
    for cut in [10, 600] {
        let e = import_error(&bytes[..cut], "m.c3d", &glove, &opts);
        assert!(e.starts_with("m.c3d: not a readable C3D file"), "cut at {cut}: {e}");
    }
    // Cut short in its data, a file is read to its last whole frame, as
    // ezc3d reads it, and the import says so.
    for cut in [bytes.len() / 2, bytes.len() - 7] {
        let imported =
            import_bytes((&bytes[..cut], "m.c3d"), (glove.as_bytes(), "g.csv"), &Model::index_finger(), &opts);
        let r = imported.unwrap_or_else(|e| panic!("cut at {cut}: {e}")).report;
        let w = r.warnings.join("\n");
        assert!(w.contains("claims 600 frames but holds"), "cut at {cut}: {w}");
        assert!(r.marker_frames < 600);
    }
    let mut corrupt = bytes.clone();
    corrupt[512 + 3] = 0x99; // the processor type
    let e = import_error(&corrupt, "m.c3d", &glove, &opts);
    assert!(e.contains("unknown processor type"), "{e}");
    let e = import_error(&bytes, "m.c3d", &glove, &ImportOptions::new("TIP"));
    assert_eq!(e, "m.c3d: no marker `TIP`; the markers present are: WRIST, FINGERTIP, MCP");
    let hidden = c3d_bytes(&Session { tip: vec![None; s.marker_frames()], ..session(6.0, 1) });
    let e = import_error(&hidden, "m.c3d", &glove, &opts);
    assert_eq!(e, "m.c3d: marker `FINGERTIP` has no position in any of its 600 frames");
}

/// The byte offset of POINT:FRAMES's value (a float, as c3dio writes it).
fn frames_value_at(bytes: &[u8]) -> usize {
    let at = bytes.windows(6).position(|w| w == b"FRAMES").expect("POINT:FRAMES");
    assert_eq!(bytes[at + 8] as i8, 4, "a float");
    at + 10 + bytes[at + 9] as usize
}

#[test]
fn a_c3d_of_ten_million_frames_is_refused_by_the_limits() {
    let s = session(6.0, 1);
    let mut bytes = c3d_bytes(&s);
    let at = frames_value_at(&bytes);
    bytes[at..at + 4].copy_from_slice(&1e7f32.to_le_bytes());
    let e = import_error(&bytes, "m.c3d", &glove_text(&s, false), &ImportOptions::new("FINGERTIP"));
    assert_eq!(e, "m.c3d: the file claims 10000000 frames; the limit is 1000000 (MAX_FRAMES)");
    // A file as long as 10^7 real frames would be is refused by its size, before it is read.
    let dir = tmp();
    let big = dir.path().join("big.c3d");
    std::fs::File::create(&big).unwrap().set_len(10_000_000 * 16 * 3).unwrap();
    let glove = write(dir.path(), "g.csv", &glove_text(&s, false));
    let e = import(&big, &glove, &Model::index_finger(), &ImportOptions::new("FINGERTIP")).unwrap_err().to_string();
    assert!(e.ends_with("bytes (MAX_LAB_BYTES)"), "{e}");
}

#[test]
fn bad_glove_logs_and_pairs_are_refused_with_the_place() {
    let s = session(6.0, 2);
    let trc = trc_text(&s);
    let opts = ImportOptions::new("FINGERTIP");
    let e = import_error(trc.as_bytes(), "m.trc", "theta2,theta3,theta4\n0.1,0.2,0.3\n", &opts);
    assert!(e.starts_with("g.csv:1:1: no time column"), "{e}");
    let e = import_error(
        trc.as_bytes(),
        "m.trc",
        "t,theta2,theta3,theta4\n0,0.1,0.2,0.3\n0.02,0.1,0.2,0.3\n0.01,0.1,0.2,0.3\n",
        &opts,
    );
    assert!(e.starts_with("g.csv:4:1: time runs backwards"), "{e}");
    let e = import_error(trc.as_bytes(), "m.trc", "t,theta2,theta3\n0,0.1,0.2\n0.02,0.1,0.2\n", &opts);
    assert!(e.starts_with("g.csv:1:1: missing glove column `theta4`"), "{e}");
    let far = ImportOptions { offset: Some(1000.0), ..opts.clone() };
    let e = import_error(trc.as_bytes(), "m.trc", &glove_text(&s, false), &far);
    assert!(e.starts_with("the recordings do not overlap"), "{e}");
    let e = import_error(trc.as_bytes(), "m.trc", "t,theta2,theta3,theta4\n0,0.1,0.2,0.3\n1e9,0.1,0.2,0.3\n", &opts);
    assert!(e.starts_with("g.csv: the recording spans 1000000000 s; the limit is 20000 s (MAX_RECORDING_S)"), "{e}");
    // The fingertip hidden in every frame.
    let hidden = Session { tip: vec![None; s.marker_frames()], ..session(6.0, 2) };
    let e = import_error(trc_text(&hidden).as_bytes(), "m.trc", &glove_text(&s, false), &opts);
    assert!(e.starts_with("m.trc: marker `FINGERTIP` has no position in any of its 600 frames"), "{e}");
}

fn fingercal(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_fingercal")).args(args).output().unwrap()
}

#[test]
fn the_cli_imports_and_calibrates_the_pair_in_one_step() {
    let s = session(12.0, 3);
    let dir = tmp();
    let markers = dir.path().join("trial.c3d");
    write_c3d(&s, &markers);
    let glove = write(dir.path(), "glove.csv", &glove_text(&s, false));
    let (m, g) = (markers.to_str().unwrap(), glove.to_str().unwrap());
    let trial = dir.path().join("trial.csv");
    let out = fingercal(&[
        "import",
        "--markers",
        m,
        "--marker",
        "FINGERTIP",
        "--glove",
        g,
        "-o",
        trial.to_str().unwrap(),
        "--json",
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for key in
        ["offset_s", "confidence", "marker_rate_hz", "glove_rate_hz", "frames_kept", "dropped_outside", "gap_count"]
    {
        assert!(report.get(key).is_some(), "no {key} in {report}");
    }
    assert!((report["offset_s"].as_f64().unwrap() - TRUE_OFFSET).abs() < 0.005);
    let text = std::fs::read_to_string(&trial).unwrap();
    assert!(text.starts_with("# fingercal import: markers"), "{}", &text[..200]);
    let out = fingercal(&["calibrate", "--markers", m, "--marker", "FINGERTIP", "--glove", g, "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out =
        fingercal(&["analyze", "--markers", m, "--marker", "FINGERTIP", "--glove", g, "--offset", "0.37", "--json"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let out = fingercal(&["import", "--markers", m, "--marker", "NOPE", "--glove", g, "-o", trial.to_str().unwrap()]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no marker `NOPE`; the markers present are: WRIST, FINGERTIP, MCP"), "{err}");
    assert_eq!(std::fs::read_to_string(&trial).unwrap(), text, "a failed import leaves the old file");
}

/// Labels as Vicon and OpenSim exports write them: a subject prefix
/// (`Subject:NAME`) and spaces inside the name. Either spelling picks the
/// marker, and an unknown one lists them as the file spells them.
#[test]
fn subject_prefixes_and_spaces_in_trc_and_vicon_labels() {
    let s = session(24.0, 8);
    let dir = tmp();
    let trc =
        trc_text(&s).replacen("WRIST\t\t\tFINGERTIP\t\t\tMCP", "Jo:Wrist Top\t\t\tJo:Index Tip\t\t\tJo:Index MCP", 1);
    let vicon = vicon_text(&s).replacen("Sub:WRIST,,,Sub:FINGERTIP", "Jo:Wrist Top,,,Jo:Index Tip", 1);
    let glove = write(dir.path(), "glove.csv", &glove_text(&s, false));
    for (name, text, format) in [("t.trc", trc, "TRC"), ("v.csv", vicon, "Vicon CSV")] {
        let markers = write(dir.path(), name, &text);
        for label in ["Index Tip", "jo:index tip", " Index Tip "] {
            let imported = import(&markers, &glove, &Model::index_finger(), &ImportOptions::new(label)).unwrap();
            assert_eq!(imported.report.marker_format, format);
            assert!(
                (imported.report.offset_s - TRUE_OFFSET).abs() < 0.005,
                "{format} {label}: {}",
                imported.report.offset_s
            );
        }
        let e =
            import(&markers, &glove, &Model::index_finger(), &ImportOptions::new("IndexTip")).unwrap_err().to_string();
        assert!(e.contains("no marker `IndexTip`") && e.contains("Index Tip") && e.contains(name), "{e}");
    }
}
