//! The identification Jacobian by screw-vector analysis (section 3.1, DESIGN §2).

use nalgebra::{DMatrix, Vector3};

use super::forward::{apply_link, Frame, Prepared};
use super::model::{Convention, JointIndex, Model};
use super::stacked::Forward;

impl Model {
    /// `C_p`: the 3 x P derivative of the endpoint with respect to every parameter,
    /// for one pose, by screw vectors. Column j is written to `out[j]`.
    /// Returns the endpoint.
    pub fn pose_jacobian(&self, params: &[f64], inputs: &[f64], out: &mut [Vector3<f64>]) -> Vector3<f64> {
        debug_assert_eq!(out.len(), self.n_parameters());
        // Forward pass, keeping what each link's columns need.
        let prepared = Prepared::new(&self.links, params);
        let n = self.links.len();
        let mut before = Vec::with_capacity(n);
        let mut axes = Vec::with_capacity(n);
        let mut origin_after = Vec::with_capacity(n);
        let mut f = Frame::identity();
        for link in &prepared.links {
            let (next, ax) = apply_link(&f, link, inputs);
            before.push(f);
            axes.push(ax);
            origin_after.push(next.origin);
            f = next;
        }
        let p = f.origin;
        out.iter_mut().for_each(|c| *c = Vector3::zeros());
        for (k, link) in self.links.iter().enumerate() {
            let z_prev = before[k].z();
            let b_i = p - before[k].origin; // endpoint - o_{i-1}
            let b_next = p - origin_after[k]; // endpoint - o_i
            let ax = &axes[k];
            let theta_col = z_prev.cross(&b_i);
            if let (Some(j), reads) = link.joint.screw_parameters() {
                out[j] += theta_col;
                for (gain, input) in reads.into_iter().flatten() {
                    out[gain] += theta_col * inputs[input];
                }
            }
            match link.convention {
                Convention::Dh => {
                    out[link.p[0]] += z_prev; // s
                    out[link.p[1]] += ax.x_turned; // a
                    out[link.p[2]] += ax.x_turned.cross(&b_next); // alpha
                }
                Convention::Hayati => {
                    out[link.p[0]] += ax.x_turned; // d
                    out[link.p[1]] += ax.x_turned.cross(&b_next); // alpha
                    out[link.p[2]] += ax.y_beta.cross(&b_next); // beta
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

    /// (sin, cos) of each input that a measured joint reads, pose by pose: the
    /// measured angles do not change between iterations, so a solver computes
    /// their trigonometry once. Inputs that no measured joint reads (a linear
    /// joint's base reading, which is scaled first) hold (0, 1), never read.
    pub fn input_trig(&self, inputs: &[f64]) -> Vec<(f64, f64)> {
        let mut reads = vec![false; self.n_inputs()];
        for link in &self.links {
            if let JointIndex::Measured(i) = link.joint {
                reads[i] = true;
            }
        }
        let k = reads.len().max(1);
        let read = |i: usize| reads.get(i % k).copied().unwrap_or(false);
        inputs.iter().enumerate().map(|(i, x)| if read(i) { x.sin_cos() } else { (0.0, 1.0) }).collect()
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
        let prepared = Prepared::new(&self.links, params);
        super::stacked::stacked_jacobian(&prepared, self.n_parameters(), k, inputs, trig, columns, None)
    }

    /// The forward pass of many poses, kept for `jacobian_from_forward`.
    pub fn forward_trig(&self, params: &[f64], inputs: &[f64], trig: Option<&[(f64, f64)]>) -> Forward {
        let mut f = Forward::default();
        self.forward_into(params, inputs, trig, &mut f);
        f
    }

    /// `forward_trig` into an existing `Forward`, reusing its buffers.
    pub fn forward_into(&self, params: &[f64], inputs: &[f64], trig: Option<&[(f64, f64)]>, out: &mut Forward) {
        let k = self.n_inputs().max(1);
        super::stacked::stacked_forward(&Prepared::new(&self.links, params), k, inputs, trig, out);
    }

    /// `identification_jacobian_trig` from a forward pass already run at the
    /// same `params` and inputs (`forward_trig`).
    pub fn jacobian_from_forward(
        &self,
        params: &[f64],
        inputs: &[f64],
        forward: &Forward,
        columns: &[usize],
    ) -> DMatrix<f64> {
        let k = self.n_inputs().max(1);
        let prepared = Prepared::new(&self.links, params);
        super::stacked::stacked_jacobian(&prepared, self.n_parameters(), k, inputs, None, columns, Some(forward)).0
    }

    /// d endpoint / d input of every pose from a forward pass already run at
    /// `params` (`forward_trig`): m x k x 3 (pose, input, coordinate).
    pub fn input_jacobian_from_forward(&self, params: &[f64], forward: &Forward) -> Vec<f64> {
        let k = self.n_inputs().max(1);
        super::stacked::stacked_input_jacobian(&Prepared::new(&self.links, params), k, forward)
    }
}
