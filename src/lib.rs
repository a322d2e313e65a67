//! fingercal: open-loop kinematic calibration of the human index finger
//! (Modeling and Parameter Estimation of the Human Index Finger), and a
//! visualiser that steps through it.
//!
//! The engine (`trial`, `kinematics`, `calibration`, `sim`, `io`, `names`,
//! `limits`) is GUI-free and builds with `--no-default-features`. The `app`
//! feature adds the egui app and our wgpu linkage renderer. ARCHITECTURE.md
//! gives the layers; a comment citing a DESIGN section means docs/DESIGN.md.

pub mod calibration;
pub mod error;
pub mod io;
pub mod kinematics;
pub mod limits;
pub mod names;
pub mod paper;
pub mod samples;
pub mod settings;
pub mod sim;
mod simd;
pub mod trial;

#[cfg(feature = "app")]
pub mod app;
#[cfg(feature = "app")]
pub mod render;
#[cfg(all(feature = "app", target_arch = "wasm32"))]
mod web;

pub use error::{Error, Result};
pub use trial::Trial;
