//! What the app's alignment view reads from an import: the labels of a
//! marker file, which of the two files is which, each frame's fate, both
//! speed traces and the offset's cost curve.

use fingercal::io::lab::{import_bytes, lab_file_kind, marker_labels, FrameFate, ImportOptions, LabFile, OffsetCost};
use fingercal::kinematics::Model;

use crate::lab_import::{c3d_bytes, glove_text, qualisys_text, session, trc_text, vicon_text, TRUE_OFFSET};

#[test]
fn every_marker_format_lists_its_labels_and_is_told_from_a_glove_log() {
    let s = session(6.0, 3);
    let c3d = c3d_bytes(&s);
    let files: Vec<(&str, Vec<u8>)> = vec![
        ("c3d", c3d),
        ("trc", trc_text(&s).into_bytes()),
        ("tsv", qualisys_text(&s).into_bytes()),
        ("vicon", vicon_text(&s).into_bytes()),
        ("csv", b"Time,Wrist X,Wrist Y,Wrist Z,Tip X,Tip Y,Tip Z\n0,1,2,3,4,5,6\n0.01,1,2,3,4,5,6\n".to_vec()),
    ];
    for (what, bytes) in &files {
        let labels = marker_labels(bytes, what).unwrap();
        println!("{what}: {labels:?}");
        let tip = labels.iter().any(|l| l.eq_ignore_ascii_case("fingertip") || l == "Tip");
        assert!(labels.len() >= 2 && tip, "{what}: {labels:?}");
        assert_eq!(lab_file_kind(bytes), Some(LabFile::Markers), "{what}");
    }
    // The generic table keeps the header's spelling.
    assert_eq!(marker_labels(&files[4].1, "csv").unwrap(), ["Wrist", "Tip"]);
    assert_eq!(lab_file_kind(glove_text(&s, false).as_bytes()), Some(LabFile::Glove));
    // Our own trial CSV is neither (it has x, y and z), nor is a model.
    let trial = fingercal::samples::SAMPLES[0].text.as_bytes();
    assert_eq!(lab_file_kind(trial), None);
    assert_eq!(lab_file_kind(b"{\"links\": []}"), None);
    // A file that cannot be read names itself.
    let e = marker_labels(b"PathFileType\t4\n", "short.trc").unwrap_err().to_string();
    assert!(e.contains("short.trc") && e.contains("TRC"), "{e}");
}

#[test]
fn the_view_gets_each_frames_fate_the_speeds_and_a_cost_curve_with_its_minimum_at_the_offset() {
    let s = session(24.0, 7);
    let model = Model::index_finger();
    let glove = glove_text(&s, false);
    let markers = trc_text(&s);
    let imported = import_bytes(
        (markers.as_bytes(), "t.trc"),
        (glove.as_bytes(), "g.csv"),
        &model,
        &ImportOptions::new("FINGERTIP"),
    )
    .unwrap();
    let r = &imported.report;
    let count = |f: FrameFate| imported.fates.iter().filter(|&&x| x == f).count();
    assert_eq!(imported.fates.len(), r.marker_frames);
    assert_eq!(
        [count(FrameFate::Kept), count(FrameFate::MarkerGap), count(FrameFate::GloveGap), count(FrameFate::Outside)],
        [r.frames_kept, r.dropped_marker_gap, r.dropped_glove_gap, r.dropped_outside]
    );
    // Frames outside the glove log lie at the recording's ends, never between kept ones.
    let fates = &imported.fates;
    let at = |f: FrameFate| (0..fates.len()).filter(move |&k| fates[k] == f);
    let (first, last) = (at(FrameFate::Kept).next().unwrap(), at(FrameFate::Kept).last().unwrap());
    assert!(at(FrameFate::Outside).count() > 0);
    assert!(at(FrameFate::Outside).all(|k| k < first || k > last));

    let speeds = imported.speed_traces();
    assert!((speeds.marker.h - 0.02).abs() < 1e-12 && speeds.marker.v.len() > 500);
    assert!(speeds.glove.v.iter().any(|v| v.is_finite() && *v > 0.0));
    assert_eq!(speeds.offset_s, r.offset_s);

    let mut cost = OffsetCost::new(&imported, 21, 0.2);
    let mut steps = 0;
    while cost.step(&imported, &model) {
        steps += 1;
    }
    assert!(cost.done() && steps == 21);
    let points = cost.points();
    assert_eq!(points.len(), 21);
    let best = points.iter().min_by(|a, b| a[1].total_cmp(&b[1])).unwrap();
    println!(
        "cost curve minimum at {:.3} s, {:.3} mm; ends {:.3} / {:.3} mm",
        best[0], best[1], points[0][1], points[20][1]
    );
    assert!((best[0] - TRUE_OFFSET).abs() <= 0.02 + 1e-9, "{best:?}");
    assert!(points[0][1] > 2.0 * best[1] && points[20][1] > 2.0 * best[1]);
}
