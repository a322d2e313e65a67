//! Forward kinematics (section 2.2): every frame of a pose, not only the endpoint.

use nalgebra::{Matrix3, Vector3};

use super::model::{Convention, JointIndex, LinkIndex, Model};

/// A coordinate frame in tracker coordinates (frame -1): rotation and origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    pub rotation: Matrix3<f64>,
    pub origin: Vector3<f64>,
}

impl Frame {
    pub fn identity() -> Self {
        Frame { rotation: Matrix3::identity(), origin: Vector3::zeros() }
    }
    pub fn x(&self) -> Vector3<f64> {
        self.rotation.column(0).into()
    }
    pub fn y(&self) -> Vector3<f64> {
        self.rotation.column(1).into()
    }
    pub fn z(&self) -> Vector3<f64> {
        self.rotation.column(2).into()
    }
}

/// What the screw Jacobian needs from one link, besides the frames.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinkAxes {
    /// x' = Rz(theta) x_{i-1}: the DH x_i and the Hayati d axis.
    pub x_turned: Vector3<f64>,
    /// y'' (Hayati beta axis), the y axis after Rz Tx Rx.
    pub y_beta: Vector3<f64>,
}

#[inline]
pub(crate) fn joint_angle(joint: JointIndex, params: &[f64], inputs: &[f64]) -> f64 {
    match joint {
        JointIndex::Fixed(j) => params[j],
        JointIndex::Measured(i) => inputs[i],
        JointIndex::Linear { input, slope, offset } => params[slope] * inputs[input] + params[offset],
    }
}

/// Applies one link to `f` (right multiplication), returning the new frame.
#[inline]
pub(crate) fn apply_link(f: &Frame, link: &LinkIndex, params: &[f64], inputs: &[f64]) -> (Frame, LinkAxes) {
    let theta = joint_angle(link.joint, params, inputs);
    let (st, ct) = theta.sin_cos();
    let c0 = f.rotation.column(0).into_owned();
    let c1 = f.rotation.column(1).into_owned();
    let c2 = f.rotation.column(2).into_owned();
    // R Rz(theta)
    let x1 = c0 * ct + c1 * st;
    let y1 = c1 * ct - c0 * st;
    let (origin, alpha, beta) = match link.convention {
        Convention::Dh => {
            let (s, a, alpha) = (params[link.p[0]], params[link.p[1]], params[link.p[2]]);
            (f.origin + c2 * s + x1 * a, alpha, 0.0)
        }
        Convention::Hayati => {
            let (d, alpha, beta) = (params[link.p[0]], params[link.p[1]], params[link.p[2]]);
            (f.origin + x1 * d, alpha, beta)
        }
    };
    // ... Rx(alpha)
    let (sa, ca) = alpha.sin_cos();
    let y2 = y1 * ca + c2 * sa;
    let z2 = c2 * ca - y1 * sa;
    // ... Ry(beta) (identity for DH links)
    let (sb, cb) = beta.sin_cos();
    let x3 = x1 * cb - z2 * sb;
    let z3 = x1 * sb + z2 * cb;
    let rotation = Matrix3::from_columns(&[x3, y2, z3]);
    (Frame { rotation, origin }, LinkAxes { x_turned: x1, y_beta: y2 })
}

impl Model {
    /// All frames of a pose: frame -1 (identity), then frames 0..n after each link.
    /// The last origin is the endpoint (the fingertip LED).
    pub fn frames(&self, params: &[f64], inputs: &[f64]) -> Vec<Frame> {
        let mut out = Vec::with_capacity(self.links.len() + 1);
        let mut f = Frame::identity();
        out.push(f);
        for link in &self.links {
            f = apply_link(&f, link, params, inputs).0;
            out.push(f);
        }
        out
    }

    /// The endpoint of a pose in tracker coordinates.
    pub fn endpoint(&self, params: &[f64], inputs: &[f64]) -> Vector3<f64> {
        let mut f = Frame::identity();
        for link in &self.links {
            f = apply_link(&f, link, params, inputs).0;
        }
        f.origin
    }
}
