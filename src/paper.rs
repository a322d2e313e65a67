//! What the paper reports, for the app to show beside our own figures
//! (faint, as "paper"): Table 2's singular values, Table 3's condition
//! numbers and Table 4's calibrated values. Ours differ: our trials are
//! simulated from Table 4's finger with the paper's noise, while the paper's
//! Tables 2 and 3 come from its own simulated poses and Table 4 from a real
//! trial.

/// Table 2, left: the singular values of the unscaled D of the 12 planar
/// parameters (simulated data), largest first.
pub const TABLE_2_UNSCALED: [f64; 12] =
    [8.670e3, 4.170e3, 1.136e3, 7.645e2, 3.250e1, 2.584e1, 2.090e1, 1.284e1, 3.373, 4.929e-13, 1.732e-14, 0.0];

/// Table 2, right: the singular values of the scaled D of the 9 parameters
/// left after model reduction.
pub const TABLE_2_SCALED: [f64; 9] = [4.780, 2.494, 2.308, 2.109, 1.828, 1.754, 1.292, 1.065, 0.247];

/// Table 3: (parameters, what was done, κ; `None` for ∞). The two huge
/// values are round-off: σ_r of a rank-deficient D is a rounding error, so
/// κ means "rank deficient", which is how the app shows it.
pub const TABLE_3: [(usize, &str, Option<f64>); 6] = [
    (12, "the 12 planar parameters", None),
    (11, "eliminate m", Some(5.00e17)),
    (10, "eliminate a0", Some(2.20e16)),
    (9, "eliminate alpha0", Some(2.86e3)),
    (9, "parameter scaling", Some(19.3)),
    (9, "calibration trial (real data)", Some(61.9)),
];

/// Table 4: the calibrated values of the real trial, by parameter name.
pub const TABLE_4: [(&str, f64); 9] = [
    ("theta0", 1.3458),
    ("alpha1", -1.5418),
    ("s0", -2397.4),
    ("s1", -171.94),
    ("a1", -30.584),
    ("d2", 39.079),
    ("d3", 43.534),
    ("d4", 11.179),
    ("b", 7.7685e-2),
];

/// Table 4's measures of fit, (RMS in mm, VAF in %): before calibration
/// (the initial estimate) and after.
pub const TABLE_4_FIT_BEFORE: (f64, f64) = (9.70, 52.9);
pub const TABLE_4_FIT_AFTER: (f64, f64) = (1.42, 99.0);

/// Table 4's value of a parameter, if the paper lists it.
pub fn table_4(name: &str) -> Option<f64> {
    TABLE_4.iter().find(|(n, _)| *n == name).map(|(_, v)| *v)
}
