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

/// The common normal of two lines `p1 + t u1` and `p2 + t u2`: where it
/// meets the first, as `t` along the unit `u1`, and its length. `None` for
/// parallel lines, whose common normal may sit anywhere along them (DH's
/// offset is then arbitrary: the reason Hayati's convention exists).
pub fn common_normal(p1: Vector3<f64>, u1: Vector3<f64>, p2: Vector3<f64>, u2: Vector3<f64>) -> Option<(f64, f64)> {
    let (u1, u2) = (u1.try_normalize(0.0)?, u2.try_normalize(0.0)?);
    let n = u1.cross(&u2);
    let b = u1.dot(&u2);
    let sin2 = 1.0 - b * b;
    if n.norm() < 1e-12 || sin2 <= 0.0 {
        return None;
    }
    let w = p1 - p2;
    let t = (b * u2.dot(&w) - u1.dot(&w)) / sin2;
    Some((t, w.dot(&n).abs() / n.norm()))
}

/// What the screw Jacobian needs from one link, besides the frames.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinkAxes {
    /// x' = Rz(theta) x_{i-1}: the DH x_i and the Hayati d axis.
    pub x_turned: Vector3<f64>,
    /// y'' (Hayati beta axis), the y axis after Rz Tx Rx.
    pub y_beta: Vector3<f64>,
}

/// One link with everything that depends only on the parameters computed once
/// per parameter vector: the sines and cosines of alpha, beta and a fixed theta.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PreparedLink {
    pub convention: Convention,
    pub joint: JointIndex,
    /// DH: (s, a); Hayati: (d, 0).
    pub lengths: [f64; 2],
    pub alpha: (f64, f64),
    pub beta: (f64, f64),
    /// (sin, cos) of theta for a fixed joint.
    pub fixed: (f64, f64),
    pub slope: f64,
    pub offset: f64,
    /// A coupled joint's second gain (0 otherwise).
    pub cross: f64,
    /// The link's parameter indices (DH: s, a, alpha; Hayati: d, alpha, beta).
    pub p: [usize; 3],
}

/// A chain prepared for many poses at one parameter vector.
#[derive(Debug, Clone, Default)]
pub(crate) struct Prepared {
    pub links: Vec<PreparedLink>,
}

impl Prepared {
    pub fn new(links: &[LinkIndex], params: &[f64]) -> Prepared {
        let links = links
            .iter()
            .map(|l| {
                let (lengths, alpha, beta) = match l.convention {
                    Convention::Dh => ([params[l.p[0]], params[l.p[1]]], params[l.p[2]], 0.0),
                    Convention::Hayati => ([params[l.p[0]], 0.0], params[l.p[1]], params[l.p[2]]),
                };
                let (fixed, slope, offset, cross) = match l.joint {
                    JointIndex::Fixed(j) => (params[j].sin_cos(), 0.0, 0.0, 0.0),
                    JointIndex::Measured(_) => ((0.0, 1.0), 1.0, 0.0, 0.0),
                    JointIndex::Linear { slope, offset, .. } => ((0.0, 1.0), params[slope], params[offset], 0.0),
                    JointIndex::Coupled { gains, offset, .. } => {
                        ((0.0, 1.0), params[gains[0]], params[offset], params[gains[1]])
                    }
                };
                PreparedLink {
                    convention: l.convention,
                    joint: l.joint,
                    lengths,
                    alpha: alpha.sin_cos(),
                    beta: beta.sin_cos(),
                    fixed,
                    slope,
                    offset,
                    cross,
                    p: l.p,
                }
            })
            .collect();
        Prepared { links }
    }
}

/// Applies one link to `f` (right multiplication), returning the new frame.
#[inline]
pub(crate) fn apply_link(f: &Frame, link: &PreparedLink, inputs: &[f64]) -> (Frame, LinkAxes) {
    let (st, ct) = match link.joint {
        JointIndex::Fixed(_) => link.fixed,
        JointIndex::Measured(i) => inputs[i].sin_cos(),
        JointIndex::Linear { input, .. } => (link.slope * inputs[input] + link.offset).sin_cos(),
        JointIndex::Coupled { inputs: [i, j], .. } => {
            (link.slope * inputs[i] + link.cross * inputs[j] + link.offset).sin_cos()
        }
    };
    let c0 = f.rotation.column(0).into_owned();
    let c1 = f.rotation.column(1).into_owned();
    let c2 = f.rotation.column(2).into_owned();
    // R Rz(theta)
    let x1 = c0 * ct + c1 * st;
    let y1 = c1 * ct - c0 * st;
    let origin = match link.convention {
        Convention::Dh => f.origin + c2 * link.lengths[0] + x1 * link.lengths[1],
        Convention::Hayati => f.origin + x1 * link.lengths[0],
    };
    // ... Rx(alpha)
    let (sa, ca) = link.alpha;
    let y2 = y1 * ca + c2 * sa;
    let z2 = c2 * ca - y1 * sa;
    // ... Ry(beta) (identity for DH links)
    let (sb, cb) = link.beta;
    let x3 = x1 * cb - z2 * sb;
    let z3 = x1 * sb + z2 * cb;
    let rotation = Matrix3::from_columns(&[x3, y2, z3]);
    (Frame { rotation, origin }, LinkAxes { x_turned: x1, y_beta: y2 })
}

impl Model {
    /// All frames of a pose: frame -1 (identity), then frames 0..n after each link.
    /// The last origin is the endpoint (the fingertip LED).
    pub fn frames(&self, params: &[f64], inputs: &[f64]) -> Vec<Frame> {
        let prepared = Prepared::new(&self.links, params);
        let mut out = Vec::with_capacity(self.links.len() + 1);
        let mut f = Frame::identity();
        out.push(f);
        for link in &prepared.links {
            f = apply_link(&f, link, inputs).0;
            out.push(f);
        }
        out
    }

    /// The endpoint of a pose in tracker coordinates.
    pub fn endpoint(&self, params: &[f64], inputs: &[f64]) -> Vector3<f64> {
        endpoint_prepared(&Prepared::new(&self.links, params), inputs)
    }

    /// Endpoints of many poses (row-major inputs), preparing the chain once.
    pub fn endpoints(&self, params: &[f64], inputs: &[f64]) -> Vec<Vector3<f64>> {
        let prepared = Prepared::new(&self.links, params);
        let k = self.n_inputs().max(1);
        inputs.chunks_exact(k).map(|q| endpoint_prepared(&prepared, q)).collect()
    }
}

fn endpoint_prepared(prepared: &Prepared, inputs: &[f64]) -> Vector3<f64> {
    let mut f = Frame::identity();
    for link in &prepared.links {
        f = apply_link(&f, link, inputs).0;
    }
    f.origin
}
