//! The app's side of lab recordings: files arriving one at a time, the
//! import into a trial that then calibrates, its alignment view's data, the
//! cost curve spread over frames, and bad pairs refused with nothing lost.

use fingercal::app::AppState;
use fingercal::io::lab::{lab_file_kind, LabFile};

use crate::lab_import::{glove_text, session, trc_text, TRUE_OFFSET};

fn lab(s: &AppState) -> serde_json::Value {
    serde_json::from_str(&s.lab_json()).unwrap()
}

#[test]
fn a_marker_file_then_a_glove_log_import_into_a_trial_that_calibrates() {
    let sess = session(24.0, 7);
    let (markers, glove) = (trc_text(&sess), glove_text(&sess, false));
    let mut s = AppState::new();
    let before = s.trial().len();
    assert_eq!(lab_file_kind(markers.as_bytes()), Some(LabFile::Markers));
    s.add_lab_file(LabFile::Markers, "lab/trial.trc", markers.into_bytes());
    // One file alone: the view opens, lists the labels and waits; the trial stays.
    let v = lab(&s);
    assert_eq!((v["open"].as_bool(), v["marker"].as_str()), (Some(true), Some("FINGERTIP")));
    assert_eq!(v["labels"].as_array().unwrap().len(), 3);
    assert!(v["report"].is_null());
    assert_eq!(s.trial().len(), before);

    s.add_lab_file(LabFile::Glove, "lab/glove.csv", glove.into_bytes());
    let v = lab(&s);
    assert_eq!(v["error"], serde_json::Value::Null, "{v}");
    let r = &v["report"];
    assert!((r["offset_s"].as_f64().unwrap() - TRUE_OFFSET).abs() < 0.005, "{r}");
    assert_eq!(s.trial().len() as u64, r["frames_kept"].as_u64().unwrap());
    assert_eq!(s.loaded.label, "trial.trc + glove.csv");
    // The cost curve fills in over frames, a budget at a time.
    let mut frames = 0;
    while s.advance_lab_cost() {
        frames += 1;
        assert!(frames < 1000);
    }
    let v = lab(&s);
    assert!(v["cost_done"].as_bool().unwrap() && v["cost"].as_array().unwrap().len() == 41);
    println!("cost curve over {} frames; import {:.0} ms", frames + 1, v["import_ms"].as_f64().unwrap());
    // Then the trial calibrates as any other.
    s.run_to_end();
    assert_eq!(s.cal.stop_reason().map(|r| r.describe()), Some("converged".into()));
    assert!(s.cal.fit().rms_mm < 2.0, "{}", s.cal.fit().rms_mm);
}

#[test]
fn a_bad_pair_is_refused_with_its_message_and_the_loaded_trial_stays() {
    let sess = session(24.0, 7);
    let mut s = AppState::new();
    let label = s.loaded.label.clone();
    // A marker file that cannot be read: refused, named.
    s.add_lab_file(LabFile::Markers, "broken.trc", b"PathFileType\t4\n".to_vec());
    assert!(s.lab.markers.is_none());
    assert!(s.error.as_deref().unwrap().contains("broken.trc"), "{:?}", s.error);
    // Two recordings that do not overlap: the given offset puts them apart.
    s.add_lab_file(LabFile::Markers, "trial.trc", trc_text(&sess).into_bytes());
    s.lab.offset = Some(1000.0);
    s.add_lab_file(LabFile::Glove, "glove.csv", glove_text(&sess, false).into_bytes());
    let e = s.lab.error.clone().expect("no overlap");
    assert!(e.contains("overlap"), "{e}");
    assert_eq!(s.loaded.label, label);
    assert!(s.lab.imported.is_none());
    // A bad column map: refused before anything is read.
    s.lab.offset = None;
    s.lab.map = "theta2".into();
    assert!(s.import_lab().unwrap_err().contains("glove columns"));
    s.lab.map.clear();
    s.import_lab().unwrap();
    assert_eq!(s.loaded.label, "trial.trc + glove.csv");
    // An unknown marker lists those present.
    s.lab.marker = "NAIL".into();
    let e = s.import_lab().unwrap_err();
    assert!(e.contains("WRIST") && e.contains("FINGERTIP"), "{e}");
    assert_eq!(s.loaded.label, "trial.trc + glove.csv", "the good import stays");
}
