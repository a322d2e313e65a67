//! The screw-vector Jacobian (section 3.1) against central finite differences.

use fingercal::kinematics::Model;
use fingercal::sim::random_poses;
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};

#[test]
fn screw_jacobian_matches_central_differences() {
    let model = Model::index_finger();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let poses = random_poses(&model, 40, 11);
    let k = model.n_inputs();
    let mut worst = 0.0f64;
    for p in 0..40 {
        // Random parameters around the nominal ones, every one non-zero.
        let params: Vec<f64> =
            model.nominal().iter().map(|&v| v * rng.random_range(0.7..1.3) + rng.random_range(-0.3..0.3)).collect();
        let mut q = poses[p * k..(p + 1) * k].to_vec();
        q[0] = rng.random_range(-0.3..0.3); // exercise the m column too
        let mut c = vec![Vector3::zeros(); model.n_parameters()];
        model.pose_jacobian(&params, &q, &mut c);
        for j in 0..model.n_parameters() {
            // Large enough that round-off on a 2.4 m endpoint stays far below 1e-6.
            let h = 1e-4 * params[j].abs().max(1.0);
            let mut plus = params.clone();
            let mut minus = params.clone();
            plus[j] += h;
            minus[j] -= h;
            let fd = (model.endpoint(&plus, &q) - model.endpoint(&minus, &q)) / (2.0 * h);
            let scale = c[j].norm().max(fd.norm()).max(1e-3);
            let rel = (c[j] - fd).norm() / scale;
            worst = worst.max(rel);
            assert!(
                rel < 1e-6,
                "pose {p}, {}: screw {:?} vs fd {:?} (rel {rel:e})",
                model.parameters()[j].name,
                c[j],
                fd
            );
        }
    }
    eprintln!("worst relative difference {worst:e}");
}

#[test]
fn stacked_jacobian_equals_the_per_pose_screw_jacobian() {
    let model = Model::index_finger();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    // 23 poses: not a multiple of the four-pose batches.
    let mut inputs = random_poses(&model, 23, 5);
    for p in 0..23 {
        inputs[p * model.n_inputs()] = rng.random_range(-0.3..0.3);
    }
    let params: Vec<f64> = model.nominal().iter().map(|&v| v * 1.1 + rng.random_range(-0.2..0.2)).collect();
    let all: Vec<usize> = (0..model.n_parameters()).collect();
    let subset = [0, 3, 6, 9, 16, 17];
    for cols in [&all[..], &subset[..]] {
        let trig = model.input_trig(&inputs);
        for t in [None, Some(&trig[..])] {
            let (d, predicted) = model.identification_jacobian_trig(&params, &inputs, t, cols);
            assert_eq!(d.shape(), (69, cols.len()));
            // Assembled from a kept forward pass (an accepted LM try): the same D and endpoints.
            let forward = model.forward_trig(&params, &inputs, t);
            assert_eq!(model.jacobian_from_forward(&params, &inputs, &forward, cols), d);
            assert_eq!(forward.endpoints(), predicted);
            let mut c = vec![Vector3::zeros(); model.n_parameters()];
            for p in 0..23 {
                let q = &inputs[p * 4..p * 4 + 4];
                let y = model.pose_jacobian(&params, q, &mut c);
                assert!((y - predicted[p]).norm() < 1e-9);
                for (k, &j) in cols.iter().enumerate() {
                    for r in 0..3 {
                        assert!((d[(3 * p + r, k)] - c[j][r]).abs() < 1e-9, "pose {p} param {j}");
                    }
                }
            }
        }
    }
}

#[test]
fn endpoint_of_frames_is_the_fingertip() {
    let model = Model::index_finger();
    let params = Model::index_finger_truth();
    let q = [0.0, 0.3, 0.5, 0.2];
    let frames = model.frames(&params, &q);
    assert_eq!(frames.len(), 6, "frames -1, 0, 1, 2, 3, 4");
    assert_eq!(frames.last().unwrap().origin, model.endpoint(&params, &q));
    // Link lengths: consecutive Hayati origins are d_i apart.
    for (i, name) in [(3, "d2"), (4, "d3"), (5, "d4")] {
        let d = params[model.parameter_index(name).unwrap()];
        let len = (frames[i].origin - frames[i - 1].origin).norm();
        assert!((len - d.abs()).abs() < 1e-9, "{name}: {len} vs {d}");
    }
    // The finger sits about 2.4 m from the tracker.
    let r = frames.last().unwrap().origin.norm();
    assert!((2000.0..2800.0).contains(&r), "{r}");
}

#[test]
fn model_json_round_trips() {
    let model = Model::index_finger();
    let text = model.to_json();
    let back = Model::from_json(&text).unwrap();
    assert_eq!(back, model);
    assert_eq!(back.n_parameters(), 18);
}
