//! Kinematics: the chain as data, forward kinematics and the screw Jacobian.

mod forward;
mod jacobian;
mod model;
mod stacked;

pub use forward::Frame;
pub use model::{Convention, Input, Joint, Link, Model, ModelFile, Parameter};
pub use stacked::Forward;
