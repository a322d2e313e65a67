//! The identification Jacobian by screw-vector analysis (section 3.1, DESIGN §2).

use nalgebra::{DMatrix, Vector3};

use super::forward::{apply_link, Frame, LinkAxes, Prepared};
use super::model::{Convention, JointIndex, Model};

/// Per-link quantities of one pose, kept between poses to avoid allocations.
/// The leading links without a joint (theta0's) are the same for every pose
/// and are computed once.
#[derive(Default)]
pub(crate) struct Scratch {
    before: Vec<Frame>,
    axes: Vec<LinkAxes>,
    origin_after: Vec<Vector3<f64>>,
    prefix: usize,
    prefix_frame: Option<Frame>,
    /// Columns wanted; `None` means all.
    needed: Option<Vec<bool>>,
}

impl Scratch {
    fn for_chain(prepared: &Prepared, needed: Option<Vec<bool>>) -> Scratch {
        let mut s = Scratch { needed, ..Scratch::default() };
        let mut f = Frame::identity();
        for link in prepared.links.iter().take_while(|l| l.is_fixed()) {
            let (next, ax) = apply_link(&f, link, &[], None);
            s.before.push(f);
            s.axes.push(ax);
            s.origin_after.push(next.origin);
            f = next;
        }
        s.prefix = s.before.len();
        s.prefix_frame = Some(f);
        s
    }
}

impl Model {
    /// `C_p`: the 3 x P derivative of the endpoint with respect to every parameter,
    /// for one pose, by screw vectors. Column j is written to `out[j]`.
    /// Returns the endpoint.
    pub fn pose_jacobian(&self, params: &[f64], inputs: &[f64], out: &mut [Vector3<f64>]) -> Vector3<f64> {
        self.pose_jacobian_with(&Prepared::new(&self.links, params), inputs, None, out, &mut Scratch::default())
    }

    /// `pose_jacobian` reusing `scratch`, so that a stacked Jacobian allocates once.
    pub(crate) fn pose_jacobian_with(
        &self,
        prepared: &Prepared,
        inputs: &[f64],
        trig: Option<&[(f64, f64)]>,
        out: &mut [Vector3<f64>],
        scratch: &mut Scratch,
    ) -> Vector3<f64> {
        debug_assert_eq!(out.len(), self.n_parameters());
        // Forward pass, keeping what each link's columns need.
        let Scratch { before, axes, origin_after, prefix, prefix_frame, needed } = scratch;
        before.truncate(*prefix);
        axes.truncate(*prefix);
        origin_after.truncate(*prefix);
        let mut f = prefix_frame.unwrap_or_else(Frame::identity);
        let start = if prefix_frame.is_some() { *prefix } else { 0 };
        for link in &prepared.links[start..] {
            let (next, ax) = apply_link(&f, link, inputs, trig);
            before.push(f);
            axes.push(ax);
            origin_after.push(next.origin);
            f = next;
        }
        let p = f.origin;
        out.iter_mut().for_each(|c| *c = Vector3::zeros());
        let want = |j: usize| needed.as_ref().is_none_or(|n| n[j]);
        for (k, link) in self.links.iter().enumerate() {
            let z_prev = before[k].z();
            let b_i = p - before[k].origin; // endpoint - o_{i-1}
            let b_next = p - origin_after[k]; // endpoint - o_i
            let ax = &axes[k];
            let theta_col = z_prev.cross(&b_i);
            match link.joint {
                JointIndex::Fixed(j) => out[j] += theta_col,
                JointIndex::Measured(_) => {}
                JointIndex::Linear { input, slope, offset } => {
                    out[offset] += theta_col;
                    out[slope] += theta_col * inputs[input];
                }
            }
            match link.convention {
                Convention::Dh => {
                    out[link.p[0]] += z_prev; // s
                    out[link.p[1]] += ax.x_turned; // a
                    if want(link.p[2]) {
                        out[link.p[2]] += ax.x_turned.cross(&b_next); // alpha
                    }
                }
                Convention::Hayati => {
                    out[link.p[0]] += ax.x_turned; // d
                    if want(link.p[1]) {
                        out[link.p[1]] += ax.x_turned.cross(&b_next); // alpha
                    }
                    if want(link.p[2]) {
                        out[link.p[2]] += ax.y_beta.cross(&b_next); // beta
                    }
                }
            }
        }
        p
    }

    /// The stacked identification Jacobian `D` (3m x columns.len()) restricted to
    /// `columns`, and the predicted endpoints. `inputs` is row-major, one row a pose.
    pub fn identification_jacobian(
        &self,
        params: &[f64],
        inputs: &[f64],
        columns: &[usize],
    ) -> (DMatrix<f64>, Vec<Vector3<f64>>) {
        self.identification_jacobian_trig(params, inputs, None, columns)
    }

    /// `identification_jacobian` with the inputs' (sin, cos) precomputed
    /// (`input_trig`), as the solver does.
    pub fn identification_jacobian_trig(
        &self,
        params: &[f64],
        inputs: &[f64],
        trig: Option<&[(f64, f64)]>,
        columns: &[usize],
    ) -> (DMatrix<f64>, Vec<Vector3<f64>>) {
        let k = self.n_inputs().max(1);
        let m = inputs.len() / k;
        let mut d = DMatrix::zeros(3 * m, columns.len());
        let mut predicted = Vec::with_capacity(m);
        let mut c = vec![Vector3::zeros(); self.n_parameters()];
        let prepared = Prepared::new(&self.links, params);
        let mut needed = vec![false; self.n_parameters()];
        columns.iter().for_each(|&j| needed[j] = true);
        let mut scratch = Scratch::for_chain(&prepared, Some(needed));
        let rows = 3 * m;
        let data = d.as_mut_slice();
        for pose in 0..m {
            let q = &inputs[pose * k..(pose + 1) * k];
            let t = trig.map(|t| &t[pose * k..(pose + 1) * k]);
            predicted.push(self.pose_jacobian_with(&prepared, q, t, &mut c, &mut scratch));
            for (col, &j) in columns.iter().enumerate() {
                data[col * rows + 3 * pose..col * rows + 3 * pose + 3].copy_from_slice(c[j].as_slice());
            }
        }
        (d, predicted)
    }
}
