//! Sample trials shipped in `assets/`, built into the binary so that the app
//! and the tests always have data.

pub struct Sample {
    pub name: &'static str,
    pub file: &'static str,
    pub text: &'static str,
    /// The model JSON of the trial; `None`: the built-in index finger.
    pub model: Option<&'static str>,
}

/// Two curl/uncurl trials of the same simulated finger (Table 4's calibrated
/// values) with different noise seeds, for the repeatability comparison of
/// section 4.2, a noise-free one, and a trial of another chain with its own
/// model (a 3-link planar robot arm).
pub const SAMPLES: &[Sample] = &[
    Sample {
        name: "Simulated trial A (paper noise, seed 1)",
        file: "trial1.csv",
        text: include_str!("../assets/trial1.csv"),
        model: None,
    },
    Sample {
        name: "Simulated trial B (paper noise, seed 2)",
        file: "trial2.csv",
        text: include_str!("../assets/trial2.csv"),
        model: None,
    },
    Sample {
        name: "Noise-free trial",
        file: "noise_free.csv",
        text: include_str!("../assets/noise_free.csv"),
        model: None,
    },
    Sample {
        name: "3-link planar robot arm (its own model)",
        file: "planar_arm_trial.csv",
        text: include_str!("../assets/planar_arm_trial.csv"),
        model: Some(include_str!("../assets/planar_arm.json")),
    },
];

/// The model JSON of the planar arm sample.
pub const PLANAR_ARM_MODEL: &str = include_str!("../assets/planar_arm.json");
