//! Real C3D files of other labs (DESIGN §4.11): the nine vendor files of
//! ezc3d's test suite (github.com/pyomeca/ezc3d-testFiles, GPL-3.0; the
//! four files it lists that its snapshot lacks are left out), committed in
//! tests/data/ezc3d/ with their licence. What fingercal reads is compared
//! with what ezc3d 1.7.2 read (`reference.py` wrote `expected.json`): the
//! labels, the frame count, the rate, the frames missing, and positions.

use std::path::PathBuf;

use fingercal::io::lab::{marker_labels, read_marker_set};

fn dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/ezc3d")
}

#[test]
fn every_file_reads_as_ezc3d_reads_it() {
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir().join("expected.json")).unwrap()).unwrap();
    let files = expected.as_object().unwrap();
    assert_eq!(files.len(), 9);
    let mut read = 0;
    for (name, e) in files {
        let bytes = std::fs::read(dir().join(name)).unwrap();
        let labels: Vec<String> = e["labels"].as_array().unwrap().iter().map(|l| l.as_str().unwrap().into()).collect();
        if labels.is_empty() {
            // Force plates only, or rotations only: said so, not "truncated".
            let err = marker_labels(&bytes, name).err().map(|e| e.to_string()).unwrap_or_default();
            assert!(err.contains("has no markers (POINT:USED is 0)"), "{name}: {err}");
            continue;
        }
        assert_eq!(marker_labels(&bytes, name).unwrap(), labels, "{name}: labels");
        let markers = e["markers"].as_object().unwrap();
        let picked: Vec<&str> = markers.keys().map(String::as_str).collect();
        let tracks = read_marker_set(&bytes, name, &picked).unwrap_or_else(|err| panic!("{name}: {err}"));
        for (track, (label, m)) in tracks.iter().zip(markers) {
            assert_eq!(track.positions.len() as u64, e["frames"].as_u64().unwrap(), "{name}: frames");
            assert_eq!(track.rate_hz, e["rate_hz"].as_f64().unwrap(), "{name}: rate");
            let mut missing: Vec<[usize; 2]> = Vec::new();
            for (f, p) in track.positions.iter().enumerate() {
                if p.is_none() {
                    match missing.last_mut() {
                        Some(run) if run[1] + 1 == f => run[1] = f,
                        _ => missing.push([f, f]),
                    }
                }
            }
            let want: Vec<[usize; 2]> = serde_json::from_value(m["missing"].clone()).unwrap();
            assert_eq!(missing, want, "{name} {label}: the frames missing");
            for (frame, xyz) in m["positions"].as_object().unwrap() {
                let f: usize = frame.parse().unwrap();
                let p = track.positions[f].unwrap_or_else(|| panic!("{name} {label}: frame {f} missing"));
                for k in 0..3 {
                    let v = xyz[k].as_f64().unwrap();
                    assert!((p[k] - v).abs() <= 1e-3 * v.abs().max(1.0), "{name} {label} frame {f}: {p:?} vs {xyz}");
                }
            }
        }
        read += 1;
    }
    assert_eq!(read, 7, "seven files have markers");
}

#[test]
fn a_vicon_label_answers_without_its_subject() {
    let bytes = std::fs::read(dir().join("Vicon.c3d")).unwrap();
    let t = read_marker_set(&bytes, "Vicon.c3d", &["gauche_ext", "Daphnee:LATH"]).unwrap();
    assert_eq!(t[0].label, "boite:gauche_ext");
    assert_eq!(t[1].label, "Daphnee:LATH");
}
