//! The one set of hard limits, enforced alike by the CLI, the app and the JS
//! API. Each keeps a bad or hostile input from exhausting memory or hanging
//! the page; each gives a one-line error that names the limit and the file.

/// Largest trial file, bytes. A 25 Hz trial of an hour is about 10 MB.
pub const MAX_TRIAL_BYTES: u64 = 64 << 20;

/// Largest model file, bytes.
pub const MAX_MODEL_BYTES: u64 = 4 << 20;

/// Most poses in a trial: an hour at 25 Hz is 90,000. D then holds
/// 3 * 100,000 * L doubles (22 MB for the 9-parameter model).
pub const MAX_POSES: usize = 100_000;

/// Most parameters in a model (D has one column each, an iteration solves an L x L SVD).
pub const MAX_PARAMETERS: usize = 64;

/// Most links in a model.
pub const MAX_LINKS: usize = 64;

/// Most columns in a trial's header row.
pub const MAX_COLUMNS: usize = 256;

/// Most simulated poses in one Monte Carlo run, trials x poses
/// (200 trials of 500 poses is 100,000; the cap is about a minute natively).
pub const MAX_MONTECARLO_POSES: u64 = 20_000_000;

/// Most instances (spheres and segments) the finger view uploads in one frame;
/// the renderer also stays under the device's `max_buffer_size`.
pub const MAX_SCENE_INSTANCES: usize = 1 << 20;

/// Largest marker or glove file (C3D, TRC, TSV/CSV), bytes: 60,000 frames
/// of 40 float markers is 38 MB of C3D.
pub const MAX_LAB_BYTES: u64 = 128 << 20;

/// Most frames (rows) read from a marker file or a glove log: almost three
/// hours at 100 Hz. A file claiming more is refused before its data are read.
pub const MAX_FRAMES: usize = 1_000_000;

/// Longest span of a marker recording or glove log, s: MAX_FRAMES at 50 Hz.
/// The offset search's speed signals have a sample every 10 ms of it.
pub const MAX_RECORDING_S: f64 = 20_000.0;

/// The smallest screenshot `fingercal render --size` takes, pixels (width, height).
pub const MIN_RENDER_SIZE: [u32; 2] = [320, 240];
/// The longest side of a screenshot, pixels.
pub const MAX_RENDER_SIDE: u32 = 8192;

/// Most iterations a solve may be given (`--max-iter`, `max_iterations`).
pub const MAX_ITERATIONS: u64 = 100_000;

/// Most trials of one Monte Carlo run (trials x poses is `MAX_MONTECARLO_POSES` at most too).
pub const MAX_MONTECARLO_TRIALS: u64 = 1_000_000;

/// Most iterations a link may ask for (the solver stops earlier anyway).
pub const MAX_URL_ITERATIONS: usize = 1000;

/// The limits as (name, value, what) rows, for `--help` and the README.
pub fn table() -> Vec<(&'static str, String, &'static str)> {
    vec![
        ("MAX_TRIAL_BYTES", format!("{} MiB", MAX_TRIAL_BYTES >> 20), "size of a trial file"),
        ("MAX_MODEL_BYTES", format!("{} MiB", MAX_MODEL_BYTES >> 20), "size of a model file"),
        ("MAX_POSES", MAX_POSES.to_string(), "poses in a trial"),
        ("MAX_LAB_BYTES", format!("{} MiB", MAX_LAB_BYTES >> 20), "size of a marker file or glove log"),
        ("MAX_FRAMES", MAX_FRAMES.to_string(), "frames of a marker file or rows of a glove log"),
        ("MAX_RECORDING_S", format!("{MAX_RECORDING_S} s"), "time a marker recording or glove log spans"),
        ("MAX_PARAMETERS", MAX_PARAMETERS.to_string(), "parameters in a model"),
        ("MAX_LINKS", MAX_LINKS.to_string(), "links in a model"),
        ("MAX_COLUMNS", MAX_COLUMNS.to_string(), "columns in a trial's header"),
        ("MAX_MONTECARLO_POSES", MAX_MONTECARLO_POSES.to_string(), "trials x poses of one Monte Carlo run"),
        ("MAX_SCENE_INSTANCES", MAX_SCENE_INSTANCES.to_string(), "shapes the finger view draws in a frame"),
        ("MAX_ITERATIONS", MAX_ITERATIONS.to_string(), "iterations a solve may be given"),
        ("MAX_MONTECARLO_TRIALS", MAX_MONTECARLO_TRIALS.to_string(), "trials of one Monte Carlo run"),
        ("MAX_URL_ITERATIONS", MAX_URL_ITERATIONS.to_string(), "iterations a link's `iter=` may ask for"),
        (
            "MAX_RENDER_SIDE",
            MAX_RENDER_SIDE.to_string(),
            "pixels on a side of a `render` screenshot (at least 320 x 240)",
        ),
    ]
}
