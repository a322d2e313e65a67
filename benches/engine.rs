//! Engine speed: a full solve (500 poses, 9 parameters) with the linear and
//! the Huber loss and by errors in variables, one step plus its analysis,
//! analyze, compare on the two samples, selecting 30 of 500 poses, one
//! 16-trial Monte Carlo chunk, a 1000-trial Monte Carlo run, and one
//! iteration of each estimator at 1k, 10k and 100k poses (linear in m), and
//! importing a 60,000-frame C3D with a glove log (DESIGN §4.11).

use criterion::{black_box, criterion_group, criterion_main, BatchSize, Criterion};
use fingercal::calibration::{
    analyze, compare, scaled_jacobian, select_poses, Calibration, Criterion as SelectBy, Estimator, Loss, Options,
    ReductionRule, Scaling,
};
use fingercal::kinematics::Model;
use fingercal::sim::{curl_inputs, montecarlo, simulate, CurlOptions, MonteCarloOptions, MonteCarloRun, Noise};
use fingercal::Trial;

fn trial(model: &Model) -> Trial {
    sample(model, 0)
}

fn sample(model: &Model, k: usize) -> Trial {
    let s = &fingercal::samples::SAMPLES[k];
    Trial::from_bytes(s.text.as_bytes(), s.file, model).unwrap()
}

fn benches(c: &mut Criterion) {
    let model = Model::index_finger();
    let trial = trial(&model);
    c.bench_function("full_solve_500_poses_9_params", |b| {
        b.iter(|| {
            let mut cal = Calibration::new(model.clone(), trial.clone(), Options::default()).unwrap();
            black_box(cal.solve());
        })
    });
    c.bench_function("huber_solve_500_poses_9_params", |b| {
        let options = Options { loss: Loss::Huber, ..Options::default() };
        b.iter(|| {
            let mut cal = Calibration::new(model.clone(), trial.clone(), options).unwrap();
            black_box(cal.solve());
        })
    });
    c.bench_function("eiv_solve_500_poses_9_params", |b| {
        let options = Options { estimator: Estimator::ErrorsInVariables, ..Options::default() };
        b.iter(|| {
            let mut cal = Calibration::new(model.clone(), trial.clone(), options).unwrap();
            black_box(cal.solve());
        })
    });
    per_iteration(c, &model);
    lab_import(c, &model);
    c.bench_function("compare_trial1_trial2", |b| {
        let second = fingercal::samples::SAMPLES.iter().position(|s| s.file == "trial2.csv").unwrap();
        let other = sample(&model, second);
        b.iter(|| {
            let mut a = Calibration::new(model.clone(), trial.clone(), Options::default()).unwrap();
            let mut c = Calibration::new(model.clone(), other.clone(), Options::default()).unwrap();
            a.solve();
            c.solve();
            black_box(compare(&a, &c).unwrap())
        })
    });
    c.bench_function("select_30_of_500_poses_o1", |b| {
        let d = scaled_jacobian(&model, &model.nominal(), &trial, &model.identified(), Scaling::Extremal).dh;
        b.iter(|| black_box(select_poses(&d, 30, SelectBy::O1, 1).unwrap()))
    });
    c.bench_function("one_step_plus_analysis", |b| {
        let base = Calibration::new(model.clone(), trial.clone(), Options::default()).unwrap();
        b.iter(|| {
            let mut cal = base.clone();
            black_box(cal.step());
            black_box(cal.statistics());
        })
    });
    c.bench_function("analyze_500_poses", |b| {
        b.iter(|| black_box(analyze(&model, &model.nominal(), &trial, ReductionRule::Subset)))
    });
    let mut group = c.benchmark_group("montecarlo");
    group.sample_size(20);
    group.bench_function("montecarlo_chunk_16_trials_500_poses", |b| {
        let opts = MonteCarloOptions { trials: 16, ..MonteCarloOptions::default() };
        b.iter(|| {
            let mut run = MonteCarloRun::new(&model, &Model::index_finger_truth(), opts).unwrap();
            black_box(run.run_chunk(16))
        })
    });
    group.sample_size(10);
    group.bench_function("montecarlo_1000_trials", |b| {
        let opts = MonteCarloOptions { trials: 1000, ..MonteCarloOptions::default() };
        b.iter(|| black_box(montecarlo(&model, &Model::index_finger_truth(), &opts, &|| {})))
    });
    group.finish();
}

/// One iteration (linearise, solve, one forward pass per try) of each
/// estimator at 1k, 10k and 100k poses: both must grow linearly with m.
fn per_iteration(c: &mut Criterion, model: &Model) {
    let mut group = c.benchmark_group("iteration");
    group.sample_size(10);
    for poses in [1_000, 10_000, 100_000] {
        let curl = CurlOptions { poses, cycles: poses as f64 / 100.0, ..CurlOptions::default() };
        let trial = simulate(model, &Model::index_finger_truth(), &curl_inputs(model, &curl), 25.0, Noise::PAPER, 1);
        for estimator in Estimator::ALL {
            let options = Options { estimator, ..Options::default() };
            let base = Calibration::new(model.clone(), trial.clone(), options).unwrap();
            group.bench_function(format!("{}_one_iteration_{poses}_poses", estimator.name()), |b| {
                b.iter_batched(|| base.clone(), |mut cal| black_box(cal.step().is_some()), BatchSize::LargeInput)
            });
        }
    }
    group.finish();
}

/// Ten minutes of curling at 100 Hz as a C3D (metres, three markers) and a
/// 50 Hz glove log that starts 0.37 s later (`sim::LabSession`, the round
/// trips' session): the offset search, the resampling and the drift
/// estimate of one import.
fn lab_import(c: &mut Criterion, model: &Model) {
    let o = fingercal::sim::LabSessionOptions { seconds: 600.0, seed: 2, glove_noise_rad: 0.035, ..Default::default() };
    let session = fingercal::sim::LabSession::simulate(model, &Model::index_finger_truth(), &o);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("lab.c3d");
    session.c3d().write_path(path.clone()).unwrap();
    let markers = std::fs::read(&path).unwrap();
    let glove = session.glove_csv(false);
    let opts = fingercal::io::lab::ImportOptions::new("FINGERTIP");
    let mut group = c.benchmark_group("lab");
    group.sample_size(10);
    group.bench_function("import_c3d_60000_frames_and_glove_log", |b| {
        b.iter(|| {
            let r =
                fingercal::io::lab::import_bytes((&markers, "lab.c3d"), (glove.as_bytes(), "glove.csv"), model, &opts);
            black_box(r.unwrap().report.offset_s)
        })
    });
    group.finish();
    hand_frame_import(c, model);
}

/// Ten minutes of a moving hand at 100 Hz, 21 markers (the wrist, the
/// fingertip, the MCP, three hand markers and 15 more) as a C3D, with the
/// glove log: the import without a hand frame and with one, the offset
/// estimated in both (the bound: within 2x).
fn hand_frame_import(c: &mut Criterion, model: &Model) {
    let o = fingercal::sim::LabSessionOptions {
        seconds: 600.0,
        seed: 2,
        moving_hand: true,
        extra_markers: 15,
        ..Default::default()
    };
    let session = fingercal::sim::LabSession::simulate(model, &Model::index_finger_truth(), &o);
    assert_eq!(session.labels().len(), 21);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hand.c3d");
    session.c3d().write_path(path.clone()).unwrap();
    let markers = std::fs::read(&path).unwrap();
    let glove = session.glove_csv(false);
    let plain = fingercal::io::lab::ImportOptions::new("FINGERTIP");
    let hand = fingercal::io::lab::ImportOptions {
        hand_markers: fingercal::sim::HAND_LABELS.iter().map(|s| s.to_string()).collect(),
        ..plain.clone()
    };
    let mut group = c.benchmark_group("lab_21_markers");
    group.sample_size(10);
    for (name, opts) in [("import_600s_tracker_frame", &plain), ("import_600s_hand_frame", &hand)] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let r = fingercal::io::lab::import_bytes(
                    (&markers, "hand.c3d"),
                    (glove.as_bytes(), "glove.csv"),
                    model,
                    opts,
                );
                black_box(r.unwrap().report.offset_s)
            })
        });
    }
    group.finish();
}

criterion_group!(engine, benches);
criterion_main!(engine);
