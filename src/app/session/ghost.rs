//! *Keep as ghost*: a kept run to overlay on a run with another method or scaling.

use super::AppState;

/// A kept run (*Keep as ghost*): its convergence and result, to overlay on
/// a run with another method or scaling.
#[derive(Debug, Clone, PartialEq)]
pub struct Ghost {
    /// e.g. "Gauss-Newton, extremal scaling".
    pub label: String,
    /// (iteration, RMS mm), from iteration 0.
    pub rms: Vec<[f64; 2]>,
    pub parameters: Vec<f64>,
    pub iterations: usize,
    pub stop: Option<String>,
    /// The problem and the fitted poses it was run on: a ghost of another
    /// trial, set or pose selection is dropped.
    problem_revision: u64,
    in_fit: Vec<bool>,
}

impl AppState {
    /// Keeps the current run as the ghost.
    pub fn keep_as_ghost(&mut self) {
        let o = self.cal.options();
        self.ghost = Some(Ghost {
            label: format!("{}, {} scaling", o.method.label(), o.scaling.name()),
            rms: self.rms_by_iteration(),
            parameters: self.cal.parameters().to_vec(),
            iterations: self.cal.iterations(),
            stop: self.cal.stop_reason().map(|s| s.name().to_string()),
            problem_revision: self.cal.problem_revision(),
            in_fit: self.cal.in_fit().to_vec(),
        });
    }

    /// (iteration, RMS mm) of this run, from iteration 0: the convergence
    /// plot's curve and what a ghost keeps.
    pub fn rms_by_iteration(&self) -> Vec<[f64; 2]> {
        std::iter::once([0.0, self.cal.initial_fit().rms_mm])
            .chain(self.cal.history().iter().map(|h| [h.iteration as f64, h.rms_mm]))
            .collect()
    }

    /// The kept run as JSON: `{label, iterations, stop, parameters, rms}`,
    /// or null (the JS API and the tests).
    pub fn ghost_json(&self) -> String {
        let Some(g) = self.ghost() else { return "null".into() };
        serde_json::json!({
            "label": g.label, "iterations": g.iterations, "stop": g.stop,
            "parameters": g.parameters, "rms": g.rms,
        })
        .to_string()
    }

    pub fn clear_ghost(&mut self) {
        self.ghost = None;
    }

    /// The kept run, while it belongs to the current problem.
    pub fn ghost(&self) -> Option<&Ghost> {
        self.ghost
            .as_ref()
            .filter(|g| g.problem_revision == self.cal.problem_revision() && g.in_fit == self.cal.in_fit())
    }
}
