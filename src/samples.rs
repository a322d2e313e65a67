//! Sample trials shipped in `assets/`, built into the binary so that the app
//! and the tests always have data.

pub struct Sample {
    pub name: &'static str,
    pub file: &'static str,
    pub text: &'static str,
}

/// Two curl/uncurl trials of the same simulated finger (Table 4's calibrated
/// values) with different noise seeds, for the repeatability comparison of
/// section 4.2, and a noise-free one.
pub const SAMPLES: &[Sample] = &[
    Sample { name: "Trial 1 (paper noise, seed 1)", file: "trial1.csv", text: include_str!("../assets/trial1.csv") },
    Sample { name: "Trial 2 (paper noise, seed 2)", file: "trial2.csv", text: include_str!("../assets/trial2.csv") },
    Sample { name: "Noise-free trial", file: "noise_free.csv", text: include_str!("../assets/noise_free.csv") },
];
