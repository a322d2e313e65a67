//! Kinematics: the chain as data, forward kinematics and the screw Jacobian.

mod forward;
mod jacobian;
mod model;
mod sensors;
mod stacked;

pub use forward::{common_normal, Frame};
pub use model::{Convention, Input, Joint, Link, Model, ModelFile, Parameter};
pub use sensors::{check_gain, gain_name, offset_name, SensorParameters};
pub use stacked::Forward;
