//! The stacked identification Jacobian D over all poses. Same screw vectors as
//! `pose_jacobian`, computed for four poses at a time in SIMD lanes, so that
//! each operation runs on all four at once. This is the solver's inner loop.

use nalgebra::{DMatrix, Vector3};
use wide::f64x4;

use super::forward::Prepared;
use super::model::{Convention, JointIndex};
use crate::simd::Lanes;

const W: usize = 4;
/// One f64 for each of the W poses of a batch: a SIMD vector (two SSE2
/// registers on x86-64, two simd128 ones on wasm).
/// The compiler did not vectorise the same operations on `[f64; 4]` arrays.
type Lane = f64x4;
/// A 3-vector for each of the W poses of a batch (in lanes `L`: `Lane`, or
/// `simd::Avx` in the forward pass's AVX2 copy).
type V<L = Lane> = [L; 3];

#[inline(always)]
fn lane<L: Lanes>(f: impl Fn(usize) -> f64) -> L {
    L::from_array([f(0), f(1), f(2), f(3)])
}

/// A 3-vector of lanes as stored in `Forward`.
#[inline(always)]
fn stored<L: Lanes>(v: &V<L>) -> V {
    [v[0].to_wide(), v[1].to_wide(), v[2].to_wide()]
}

/// One value for each of the W poses of a batch, when it is not a lane (a
/// pair from `sin_cos`, say).
#[inline(always)]
fn per_pose<T>(mut f: impl FnMut(usize) -> T) -> [T; W] {
    [f(0), f(1), f(2), f(3)]
}

/// a * s + b * t, with per-pose factors.
#[inline(always)]
fn lin<L: Lanes>(a: &V<L>, s: L, b: &V<L>, t: L) -> V<L> {
    [a[0] * s + b[0] * t, a[1] * s + b[1] * t, a[2] * s + b[2] * t]
}

/// a * s + b * t, with constant factors.
#[inline(always)]
fn lin_c<L: Lanes>(a: &V<L>, s: f64, b: &V<L>, t: f64) -> V<L> {
    lin(a, L::splat(s), b, L::splat(t))
}

/// a * s, with a constant factor.
#[inline(always)]
fn scale<L: Lanes>(a: &V<L>, s: f64) -> V<L> {
    let s = L::splat(s);
    [a[0] * s, a[1] * s, a[2] * s]
}

/// a + b.
#[inline(always)]
fn add<L: Lanes>(a: &V<L>, b: &V<L>) -> V<L> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// a x (p - o).
#[inline(always)]
fn cross_to<L: Lanes>(a: &V<L>, p: &V<L>, o: &V<L>) -> V<L> {
    let b: V<L> = [p[0] - o[0], p[1] - o[1], p[2] - o[2]];
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// Lane i of a 3-vector.
#[inline(always)]
fn at(v: &V, i: usize) -> Vector3<f64> {
    Vector3::new(v[0].as_array_ref()[i], v[1].as_array_ref()[i], v[2].as_array_ref()[i])
}

/// One link of a batch, as the screw Jacobian needs it. The origin before
/// the link is the previous link's `o_after` (zero for the first), so it is
/// not stored: a pass writes 300 kB of these.
#[derive(Clone, Copy)]
struct LinkLanes {
    z_prev: V,
    x_turned: V,
    y_beta: V,
    o_after: V,
}

/// The poses `start..start + n` of a batch (n <= W); lanes past the last pose
/// repeat it and are never written out.
struct Batch<'a> {
    k: usize,
    inputs: &'a [f64],
    trig: Option<&'a [(f64, f64)]>,
    start: usize,
    n: usize,
}

impl Batch<'_> {
    #[inline(always)]
    fn pose(&self, i: usize) -> usize {
        self.start + i.min(self.n - 1)
    }
    #[inline(always)]
    fn input(&self, i: usize, which: usize) -> f64 {
        self.inputs[self.pose(i) * self.k + which]
    }
}

/// The last angle of each linear joint in a pass, with its (sin, cos): a
/// planar trial's base reading is constant, so one `sin_cos` serves the pass.
struct LinearMemo(Vec<(f64, (f64, f64))>);

impl LinearMemo {
    fn new(links: usize) -> LinearMemo {
        LinearMemo(vec![(f64::NAN, (0.0, 1.0)); links])
    }
    #[inline(always)]
    fn sin_cos(&mut self, link: usize, theta: f64) -> (f64, f64) {
        let (last, sc) = &mut self.0[link];
        if *last != theta {
            *last = theta;
            *sc = theta.sin_cos();
        }
        *sc
    }
}

/// The forward kinematics of a batch: the endpoints, and each link's axes and
/// origins appended to `states` when given (what the screw Jacobian needs).
#[inline(always)]
fn forward_batch<L: Lanes>(
    prepared: &Prepared,
    b: &Batch<'_>,
    memo: &mut LinearMemo,
    mut states: Option<&mut Vec<LinkLanes>>,
) -> V<L> {
    let (one, zero) = (L::splat(1.0), L::splat(0.0));
    let mut c0: V<L> = [one, zero, zero];
    let mut c1: V<L> = [zero, one, zero];
    let mut c2: V<L> = [zero, zero, one];
    let mut o: V<L> = [zero; 3];
    for (l, link) in prepared.links.iter().enumerate() {
        let (st, ct): (L, L) = match link.joint {
            JointIndex::Fixed(_) => (L::splat(link.fixed.0), L::splat(link.fixed.1)),
            JointIndex::Measured(which) => {
                let sc: [(f64, f64); W] = per_pose(|i| match b.trig {
                    Some(t) => t[b.pose(i) * b.k + which],
                    None => b.input(i, which).sin_cos(),
                });
                (lane(|i| sc[i].0), lane(|i| sc[i].1))
            }
            JointIndex::Linear { input: which, .. } => {
                let theta = per_pose(|i| link.slope * b.input(i, which) + link.offset);
                let sc: [(f64, f64); W] = per_pose(|i| memo.sin_cos(l, theta[i]));
                (lane(|i| sc[i].0), lane(|i| sc[i].1))
            }
            JointIndex::Coupled { inputs: [r1, r2], .. } => {
                let theta = per_pose(|i| link.slope * b.input(i, r1) + link.cross * b.input(i, r2) + link.offset);
                let sc: [(f64, f64); W] = per_pose(|i| memo.sin_cos(l, theta[i]));
                (lane(|i| sc[i].0), lane(|i| sc[i].1))
            }
        };
        let x1 = lin(&c0, ct, &c1, st);
        let y1 = lin(&c1, ct, &c0, st.neg());
        let o_after = match link.convention {
            Convention::Dh => add(&o, &lin_c(&c2, link.lengths[0], &x1, link.lengths[1])),
            Convention::Hayati => add(&o, &scale(&x1, link.lengths[0])),
        };
        let (sa, ca) = link.alpha;
        let y2 = lin_c(&y1, ca, &c2, sa);
        let z2 = lin_c(&c2, ca, &y1, -sa);
        let (sb, cb) = link.beta;
        let x3 = lin_c(&x1, cb, &z2, -sb);
        let z3 = lin_c(&x1, sb, &z2, cb);
        if let Some(s) = states.as_deref_mut() {
            s.push(LinkLanes {
                z_prev: stored(&c2),
                x_turned: stored(&x1),
                y_beta: stored(&y2),
                o_after: stored(&o_after),
            });
        }
        c0 = x3;
        c1 = y2;
        c2 = z3;
        o = o_after;
    }
    o
}

/// The forward pass of every pose, kept: each batch's link axes and origins
/// and its endpoints. A Levenberg-Marquardt try needs only the endpoints; once
/// the try is accepted its Jacobian is assembled from these states without
/// running the forward kinematics again.
#[derive(Clone, Default)]
pub struct Forward {
    links: usize,
    poses: usize,
    /// `links` entries per batch.
    states: Vec<LinkLanes>,
    /// The endpoints of each batch.
    ends: Vec<V>,
}

impl std::fmt::Debug for Forward {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Forward {{ poses: {}, links: {} }}", self.poses, self.links)
    }
}

impl Forward {
    /// The predicted endpoints, one per pose.
    pub fn endpoints(&self) -> Vec<Vector3<f64>> {
        let mut out = Vec::with_capacity(self.poses);
        for (b, p) in self.ends.iter().enumerate() {
            for i in 0..W.min(self.poses - b * W) {
                out.push(at(p, i));
            }
        }
        out
    }
}

/// The forward pass of every pose by the Jacobian's lanes, into `f` (its
/// buffers are reused: a solver runs one per try, and a fresh 300 kB
/// allocation each time costs more than the pass). On a CPU with AVX2 the
/// lanes are one AVX register: the same operations, so the same bits.
pub(crate) fn stacked_forward(
    prepared: &Prepared,
    k: usize,
    inputs: &[f64],
    trig: Option<&[(f64, f64)]>,
    f: &mut Forward,
) {
    crate::simd::with_lanes!(stacked_forward_in(
        prepared: &Prepared,
        k: usize,
        inputs: &[f64],
        trig: Option<&[(f64, f64)]>,
        f: &mut Forward,
    ) -> ())
}

#[inline(always)]
fn stacked_forward_in<L: Lanes>(
    prepared: &Prepared,
    k: usize,
    inputs: &[f64],
    trig: Option<&[(f64, f64)]>,
    f: &mut Forward,
) {
    let m = inputs.len() / k;
    let links = prepared.links.len();
    f.links = links;
    f.poses = m;
    f.states.clear();
    f.ends.clear();
    f.states.reserve(m.div_ceil(W) * links);
    let mut memo = LinearMemo::new(links);
    for start in (0..m).step_by(W) {
        let b = Batch { k, inputs, trig, start, n: W.min(m - start) };
        // Appended in place: no per-batch copy.
        let p = forward_batch::<L>(prepared, &b, &mut memo, Some(&mut f.states));
        f.ends.push(stored(&p));
    }
}

/// Adds the batch's rows of one parameter's column (`c`, when identified) to D.
#[inline(always)]
fn add_column(data: &mut [f64], rows: usize, c: Option<usize>, start: usize, n: usize, v: &V) {
    if let Some(c) = c {
        let col = &mut data[c * rows + 3 * start..(c + 1) * rows];
        for i in 0..n {
            let e = at(v, i);
            col[3 * i] += e.x;
            col[3 * i + 1] += e.y;
            col[3 * i + 2] += e.z;
        }
    }
}

/// D (3m x columns.len(), column-major) and the predicted endpoints; from the
/// kept forward pass `forward` when given (it must be of these parameters and
/// inputs), else running it.
///
/// One function on purpose (80 lines): the solver's hot loop, whose per-link
/// column writes share the batch's lanes, its `put` and the previous origin.
pub(crate) fn stacked_jacobian(
    prepared: &Prepared,
    n_params: usize,
    k: usize,
    inputs: &[f64],
    trig: Option<&[(f64, f64)]>,
    columns: &[usize],
    forward: Option<&Forward>,
) -> (DMatrix<f64>, Vec<Vector3<f64>>) {
    let m = inputs.len() / k;
    let rows = 3 * m;
    let mut d = DMatrix::zeros(rows, columns.len());
    let mut predicted = Vec::with_capacity(m);
    let data = d.as_mut_slice();
    let mut col_of = vec![None; n_params];
    for (c, &j) in columns.iter().enumerate() {
        col_of[j] = Some(c);
    }
    let links = prepared.links.len();
    let mut own: Vec<LinkLanes> = Vec::with_capacity(links);
    let mut memo = LinearMemo::new(links);
    for (b, start) in (0..m).step_by(W).enumerate() {
        let batch = Batch { k, inputs, trig, start, n: W.min(m - start) };
        let n = batch.n;
        let (p, states): (V, &[LinkLanes]) = match forward {
            Some(f) => (f.ends[b], &f.states[b * links..(b + 1) * links]),
            None => {
                own.clear();
                let p = forward_batch::<Lane>(prepared, &batch, &mut memo, Some(&mut own));
                (p, &own[..])
            }
        };
        let input = |i: usize, which: usize| batch.input(i, which);
        let mut put = |j: usize, v: &V| add_column(data, rows, col_of[j], start, n, v);
        let mut o_prev: V = [Lane::ZERO; 3];
        for (link, s) in prepared.links.iter().zip(states) {
            let wanted = |j: usize| col_of[j].is_some();
            if let (Some(j), reads) = link.joint.screw_parameters() {
                let reads = reads.into_iter().flatten();
                if wanted(j) || reads.clone().any(|(g, _)| wanted(g)) {
                    let screw = cross_to(&s.z_prev, &p, &o_prev);
                    put(j, &screw);
                    for (gain, which) in reads {
                        let r: Lane = lane(|i| input(i, which));
                        put(gain, &[screw[0] * r, screw[1] * r, screw[2] * r]);
                    }
                }
            }
            let [j0, j1, j2] = link.p;
            match link.convention {
                Convention::Dh => {
                    put(j0, &s.z_prev);
                    put(j1, &s.x_turned);
                    if wanted(j2) {
                        put(j2, &cross_to(&s.x_turned, &p, &s.o_after));
                    }
                }
                Convention::Hayati => {
                    put(j0, &s.x_turned);
                    if wanted(j1) {
                        put(j1, &cross_to(&s.x_turned, &p, &s.o_after));
                    }
                    if wanted(j2) {
                        put(j2, &cross_to(&s.y_beta, &p, &s.o_after));
                    }
                }
            }
            o_prev = s.o_after;
        }
        for i in 0..n {
            predicted.push(at(&p, i));
        }
    }
    (d, predicted)
}

/// The derivative of each pose's endpoint with respect to each input, from a
/// kept forward pass (of these parameters): m x k x 3, pose-major, then input,
/// then x, y, z. A measured joint's column is z_{i-1} x (p - o_{i-1}), the
/// screw of its theta; a linear joint's is that times its slope, a coupled
/// joint's that times each input's gain. An input no
/// joint reads has a zero column. The errors-in-variables fit needs it.
pub(crate) fn stacked_input_jacobian(prepared: &Prepared, k: usize, forward: &Forward) -> Vec<f64> {
    let m = forward.poses;
    let links = forward.links;
    let mut out = vec![0.0; m * k * 3];
    for (b, p) in forward.ends.iter().enumerate() {
        let start = b * W;
        let n = W.min(m - start);
        let mut o_prev: V = [Lane::ZERO; 3];
        for (link, s) in prepared.links.iter().zip(&forward.states[b * links..(b + 1) * links]) {
            let reads: [(Option<usize>, f64); 2] = match link.joint {
                JointIndex::Fixed(_) => [(None, 0.0); 2],
                JointIndex::Measured(which) => [(Some(which), 1.0), (None, 0.0)],
                JointIndex::Linear { input, .. } => [(Some(input), link.slope), (None, 0.0)],
                JointIndex::Coupled { inputs: [r1, r2], .. } => [(Some(r1), link.slope), (Some(r2), link.cross)],
            };
            for (which, factor) in reads {
                let Some(which) = which else { continue };
                let col = cross_to(&s.z_prev, p, &o_prev);
                for i in 0..n {
                    let v = at(&col, i) * factor;
                    let at_out = ((start + i) * k + which) * 3;
                    out[at_out] += v.x;
                    out[at_out + 1] += v.y;
                    out[at_out + 2] += v.z;
                }
            }
            o_prev = s.o_after;
        }
    }
    out
}
