//! Headless screenshots of the whole app (egui_kittest + wgpu on lavapipe),
//! compared with the references in tests/snapshots/. `UPDATE_SNAPSHOTS=1`
//! rewrites them; a failure writes a .diff.png next to the reference.
#![cfg(feature = "app")]

use egui_kittest::kittest::Queryable;
use fingercal::app::{harness, FingercalApp};

const SIZE: (u32, u32) = (1280, 800);

fn app() -> egui_kittest::Harness<'static, FingercalApp> {
    std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    let mut h = harness(SIZE, true).unwrap_or_else(|e| panic!("{e}"));
    h.run_steps(3);
    h
}

fn plots_region(img: &image::RgbaImage) -> Vec<u8> {
    // The plot grid sits below y = 500 to the right of the side panel.
    let mut out = Vec::new();
    for y in 520..img.height() {
        for x in 440..img.width() {
            out.extend_from_slice(&img.get_pixel(x, y).0);
        }
    }
    out
}

#[test]
fn snapshot_before_any_step() {
    let mut h = app();
    assert_eq!(h.state().state.cal.iterations(), 0);
    h.snapshot("01_initial");
}

#[test]
fn snapshot_after_one_step_and_plots_change() {
    let mut h = app();
    let before = h.render().expect("render");
    h.key_press(egui::Key::Space);
    h.run_steps(3);
    assert_eq!(h.state().state.cal.iterations(), 1, "Space takes one step");
    let after = h.render().expect("render");
    assert_ne!(plots_region(&before), plots_region(&after), "the plots must change with a step");
    h.snapshot("02_one_step");
}

#[test]
fn snapshot_converged_after_run() {
    let mut h = app();
    h.get_by_label("Run").click();
    // Run animates one step per frame.
    for _ in 0..60 {
        h.step();
        if !h.state().state.running {
            break;
        }
    }
    let cal = &h.state().state.cal;
    assert!(cal.converged(), "{:?}", cal.stop_reason());
    assert!(cal.fit().vaf_percent.unwrap() > 99.0);
    h.run_steps(3);
    h.snapshot("03_converged");
}

#[test]
fn snapshot_reduced_model_with_singular_values() {
    let mut h = app();
    h.get_by_label("Reduce model").click();
    h.run_steps(3);
    let s = &h.state().state;
    let r = s.reduction().expect("reduction log");
    let removed: Vec<&str> = r.steps.iter().map(|s| s.removed.as_str()).collect();
    assert_eq!(removed, ["m", "a0", "alpha0"]);
    assert_eq!(s.cal.identified().len(), 9);
    h.snapshot("04_reduced_singular_values");
}

#[test]
fn snapshot_error_after_bad_file() {
    let mut h = app();
    h.state_mut().state.step();
    let before = h.state().state.cal.parameters().to_vec();
    let err = h.state_mut().load_trial(b"t,theta2,theta3,theta4,x,y,z\n0,0.1,abc,0.1,1,2,3\n", "bad.csv");
    assert!(err.unwrap_err().contains("bad.csv:2:"));
    h.run_steps(3);
    assert_eq!(h.state().state.cal.parameters(), &before[..], "the calibration is kept");
    assert_eq!(h.state().state.cal.iterations(), 1);
    h.snapshot("05_bad_file_error");
}
