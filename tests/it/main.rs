//! The integration tests, in one binary: each test file used to be a crate of
//! its own, and each linked the library (egui and wgpu with it) again.
//! A new test file is a module here, not a file in tests/ (see
//! `every_integration_test_is_in_this_binary`).
//!
//! `cargo test --test it` runs them all, `cargo test --test it cli::` one module.

mod common;

mod bad_input;
mod cli;
#[cfg(feature = "app")]
mod colour_vision;
mod coupled_sensors;
mod fits_that_warn;
mod jacobian;
mod judging;
mod lab_fuzz;
mod lab_import;
mod lab_view;
mod moving_hand;
mod noisy_angles;
mod paper;
mod parsers_prop;
mod prose_numbers;
mod raw_sensors;
mod second_model;
mod selection;
mod settings;
mod simulate;
mod solver;
mod structure;

// The app's state and pictures: only with the app feature.
#[cfg(feature = "app")]
mod app_bad_files;
#[cfg(feature = "app")]
mod app_lab;
#[cfg(feature = "app")]
mod app_state;
#[cfg(feature = "app")]
mod class_mode;
#[cfg(feature = "app")]
mod exercises;
mod ezc3d_files;
#[cfg(feature = "app")]
mod lesson_asks;
#[cfg(feature = "app")]
mod snapshots;
#[cfg(feature = "app")]
mod snapshots_teaching;
#[cfg(feature = "app")]
mod teaching;
#[cfg(feature = "app")]
mod teaching_wing;

/// Cargo builds every tests/*.rs as a binary of its own, linking the library
/// again: a test file belongs in tests/it/ as a module of this one.
#[test]
fn every_integration_test_is_in_this_binary() {
    let tests = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests");
    let mut stray: Vec<String> = std::fs::read_dir(&tests)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "rs") || p.join("main.rs").is_file() && !p.ends_with("it"))
        .map(|p| p.display().to_string())
        .collect();
    stray.sort();
    assert!(stray.is_empty(), "test binaries besides tests/it: {stray:?}; make them modules of tests/it/main.rs");
    // And every file in tests/it is a module of this binary.
    let main = include_str!("main.rs");
    for e in std::fs::read_dir(tests.join("it")).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        if let Some(module) = name.strip_suffix(".rs").filter(|&m| m != "main") {
            assert!(main.contains(&format!("mod {module};")), "tests/it/{name} is not a module of tests/it/main.rs");
        }
    }
}
