//! Data derived from the calibration for the panels, kept in one place and
//! recomputed by one function when its inputs change (keyed on the
//! calibration's revisions), so no panel can show a stale spectrum.

use crate::calibration::{
    conditioning_by_pose_count, planar_spectrum, Calibration, Loss, PoseCountPoint, Scaling, Spectrum,
};

pub struct Derived {
    /// (problem revision, revision, scaling) this was computed for.
    key: (u64, u64, Scaling),
    /// The 12 planar parameters (section 3.4).
    pub planar_parameters: Vec<usize>,
    /// Unscaled D of the planar parameters at the initial estimate (Table 2, left).
    pub planar: Spectrum,
    /// Unscaled D of the identified set at the current parameters.
    pub current_unscaled: Spectrum,
    /// D of the identified set at the current parameters, scaled as selected
    /// (the singular-vector explorer, `analysis_json`).
    pub identified_scaled: Spectrum,
    /// The selected scaling's column factors T of that D.
    pub scale_factors: Vec<f64>,
    /// The identified set's D under each scaling (none, column, extremal),
    /// for the side-by-side comparison: three SVDs, so only once asked for
    /// (`AppState::spectra_by_scaling`).
    pub by_scaling: Option<Vec<(Scaling, Spectrum)>>,
    /// Fig. 7 at the current parameters, under the selected scaling.
    pub by_pose_count: Vec<PoseCountPoint>,
    /// The scaling `by_pose_count` used.
    pub scaling: Scaling,
}

impl Derived {
    pub fn of(cal: &Calibration) -> Derived {
        let planar_parameters = cal.model().planar_parameters();
        let planar = planar_spectrum(cal.model(), cal.initial_parameters(), cal.trial());
        let AtParameters { current_unscaled, identified_scaled, scale_factors, by_pose_count } =
            Self::at_parameters(cal);
        Derived {
            key: Self::key_of(cal),
            planar_parameters,
            planar,
            current_unscaled,
            identified_scaled,
            scale_factors,
            by_scaling: None,
            by_pose_count,
            scaling: cal.options().scaling,
        }
    }

    fn key_of(cal: &Calibration) -> (u64, u64, Scaling) {
        (cal.problem_revision(), cal.revision(), cal.options().scaling)
    }

    fn at_parameters(cal: &Calibration) -> AtParameters {
        let d = cal.jacobian();
        let extremal: Vec<f64> = cal.identified().iter().map(|&j| cal.extremal_factors()[j]).collect();
        let by_pose_count = conditioning_by_pose_count(d, cal.options().scaling, &extremal);
        let scale_factors = cal.scale_factors();
        // With every pose fitted at weight 1 the statistics' D is this one:
        // reuse its SVD rather than take another each step.
        let identified_scaled = if cal.fit_poses() == cal.trial().len() && cal.options().loss == Loss::Linear {
            let st = cal.statistics();
            Spectrum {
                singular_values: st.singular_values.clone(),
                v: st.v.clone(),
                rank: st.rank,
                condition_number: st.condition_number,
            }
        } else {
            Spectrum::of(cal.scaled_jacobian(cal.options().scaling).dh)
        };
        AtParameters { current_unscaled: Spectrum::of(d.clone()), identified_scaled, scale_factors, by_pose_count }
    }

    /// The identified set's spectrum under each scaling at the current parameters.
    pub fn spectra_by_scaling(cal: &Calibration) -> Vec<(Scaling, Spectrum)> {
        Scaling::ALL.iter().map(|&sc| (sc, Spectrum::of(cal.scaled_jacobian(sc).dh))).collect()
    }

    /// Recomputes what the calibration's changes made stale.
    pub fn update(&mut self, cal: &Calibration) {
        let key = Self::key_of(cal);
        if key == self.key {
            return;
        }
        if key.0 != self.key.0 {
            *self = Derived::of(cal);
            return;
        }
        let AtParameters { current_unscaled, identified_scaled, scale_factors, by_pose_count } =
            Self::at_parameters(cal);
        self.current_unscaled = current_unscaled;
        self.identified_scaled = identified_scaled;
        self.scale_factors = scale_factors;
        self.by_scaling = None;
        self.by_pose_count = by_pose_count;
        self.scaling = cal.options().scaling;
        self.key = key;
    }
}

struct AtParameters {
    current_unscaled: Spectrum,
    identified_scaled: Spectrum,
    scale_factors: Vec<f64>,
    by_pose_count: Vec<PoseCountPoint>,
}
