//! Pose-selection files: what `fingercal select --json` and the app's *Save
//! selection* write ([`SelectionFile`]), read back by `calibrate --poses-from`
//! ([`parse_selection`]: an object with `poses`, or a bare array).

use serde::{Deserialize, Serialize};

use crate::calibration::{Criterion, Scaling, Selection, RANDOM_SUBSETS};
use crate::error::{Error, Result};
use crate::kinematics::Model;

/// A pose selection as a file: the engine's [`Selection`], what it was
/// selected for (trial, scaling, identified parameters) and its seed.
///
/// The fields serialize in this order, which is the alphabetical one the
/// first writer (a `serde_json::json!` map) produced: keep it, so that files
/// written before and after stay byte-identical.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SelectionFile {
    pub criterion: Criterion,
    /// How many poses were selected.
    pub k: usize,
    /// The identified parameters whose D the selection conditions.
    pub parameters: Vec<String>,
    /// 0-based indices into the trial, ascending.
    pub poses: Vec<usize>,
    /// The median criterion of `random_subsets` seeded random K-subsets.
    pub random_median: Option<f64>,
    pub random_subsets: usize,
    /// The scaling of D's columns.
    pub scaling: Scaling,
    /// The seed of the random K-subsets.
    pub seed: u64,
    /// Swaps the exchange made after the greedy start.
    pub swaps: usize,
    /// The trial: its path as given on the command line, or its name in the app.
    pub trial: String,
    /// The criterion of the selection.
    pub value: Option<f64>,
    /// The criterion of all the trial's poses.
    pub value_all_poses: Option<f64>,
}

impl SelectionFile {
    /// The file of `selection`, made by `select_for_trial` (or `select_poses`)
    /// with `seed` on `model`'s parameters `identified` under `scaling`.
    pub fn new(
        trial: impl Into<String>,
        model: &Model,
        identified: &[usize],
        scaling: Scaling,
        selection: &Selection,
        seed: u64,
    ) -> Self {
        SelectionFile {
            criterion: selection.criterion,
            k: selection.k,
            parameters: model.parameter_names(identified),
            poses: selection.poses.clone(),
            random_median: selection.random_median,
            random_subsets: RANDOM_SUBSETS,
            scaling,
            seed,
            swaps: selection.swaps,
            trial: trial.into(),
            value: selection.value,
            value_all_poses: selection.value_all_poses,
        }
    }

    /// Pretty-printed JSON, without a final newline (what `select --json` prints).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_else(|_| "null".into())
    }

    /// Reads a whole selection file back (`name` for messages). For the poses
    /// alone, of any selection file or a bare array, see [`parse_selection`].
    pub fn from_json(text: &str, name: &str) -> Result<SelectionFile> {
        serde_json::from_str(text).map_err(|e| Error::from_json(&e).in_file(name))
    }
}

/// The 0-based pose indices of a selection file for a trial of `m` poses:
/// whole numbers below m, no duplicates, at least one.
pub fn parse_selection(text: &str, name: &str, m: usize) -> Result<Vec<usize>> {
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| Error::from_json(&e).in_file(name))?;
    let list = match &value {
        serde_json::Value::Array(a) => a,
        serde_json::Value::Object(o) => match o.get("poses") {
            Some(serde_json::Value::Array(a)) => a,
            _ => return Err(Error::new("expected `poses`: an array of 0-based pose indices").in_file(name)),
        },
        _ => return Err(Error::new("expected a selection: {\"poses\": [0-based indices]}").in_file(name)),
    };
    if list.is_empty() {
        return Err(Error::new("the selection has no poses").in_file(name));
    }
    let mut seen = vec![false; m];
    let mut poses = Vec::with_capacity(list.len());
    for (k, v) in list.iter().enumerate() {
        let p = v
            .as_u64()
            .ok_or_else(|| Error::new(format!("poses[{k}] = {v} is not a whole number >= 0")).in_file(name))?;
        let p = usize::try_from(p).unwrap_or(usize::MAX);
        if p >= m {
            return Err(Error::new(format!(
                "poses[{k}] = {p} is out of range: the trial has {m} poses (0-{})",
                m.saturating_sub(1)
            ))
            .in_file(name));
        }
        if std::mem::replace(&mut seen[p], true) {
            return Err(Error::new(format!("poses[{k}] = {p} is a duplicate")).in_file(name));
        }
        poses.push(p);
    }
    poses.sort_unstable();
    Ok(poses)
}

/// Reads and parses a selection file within the model byte limit.
pub fn read_selection(path: &std::path::Path, m: usize) -> Result<Vec<usize>> {
    let name = path.display().to_string();
    let bytes = crate::error::read_file(path, crate::limits::MAX_MODEL_BYTES, "MAX_MODEL_BYTES")?;
    let text = std::str::from_utf8(&bytes).map_err(|_| Error::new("not UTF-8 text").in_file(name.clone()))?;
    parse_selection(text, &name, m)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> SelectionFile {
        let model = Model::index_finger();
        let selection = Selection {
            criterion: Criterion::O3,
            k: 4,
            poses: vec![1, 5, 8, 9],
            value: Some(0.25),
            value_all_poses: Some(0.125),
            random_median: None,
            swaps: 2,
        };
        SelectionFile::new("assets/trial1.csv", &model, &model.identified(), Scaling::Column, &selection, 7)
    }

    #[test]
    fn a_selection_file_reads_back() {
        let file = sample();
        let json = file.to_json();
        assert_eq!(SelectionFile::from_json(&json, "s.json").unwrap(), file);
        assert_eq!(parse_selection(&json, "s.json", 10).unwrap(), [1, 5, 8, 9]);
        assert_eq!(file.parameters.len(), Model::index_finger().identified().len());
        let e = SelectionFile::from_json(r#"{"poses": [1]}"#, "s.json").unwrap_err().to_string();
        assert!(e.contains("s.json"), "{e}");
    }

    #[test]
    fn a_selection_file_keeps_its_layout() {
        let json = sample().to_json();
        let keys: Vec<&str> = json.lines().filter_map(|l| l.strip_prefix("  \"")?.split('"').next()).collect();
        assert_eq!(
            keys,
            [
                "criterion",
                "k",
                "parameters",
                "poses",
                "random_median",
                "random_subsets",
                "scaling",
                "seed",
                "swaps",
                "trial",
                "value",
                "value_all_poses"
            ]
        );
        assert!(json.contains("\"criterion\": \"o3\",\n  \"k\": 4,\n"), "{json}");
        assert!(json.contains(
            "\"random_median\": null,\n  \"random_subsets\": 100,\n  \"scaling\": \"column\",\n  \"seed\": 7,"
        ));
        assert!(json.ends_with("\"value_all_poses\": 0.125\n}"), "{json}");
    }

    #[test]
    fn selections_are_checked() {
        assert_eq!(parse_selection(r#"{"poses": [4, 1, 2]}"#, "s.json", 5).unwrap(), [1, 2, 4]);
        assert_eq!(parse_selection("[0, 3]", "s.json", 5).unwrap(), [0, 3]);
        for (bad, says) in [
            (r#"{"poses": [1, 7]}"#, "poses[1] = 7 is out of range"),
            (r#"{"poses": [1, 2, 1]}"#, "poses[2] = 1 is a duplicate"),
            (r#"{"poses": [1, -2]}"#, "not a whole number"),
            (r#"{"poses": [1.5]}"#, "not a whole number"),
            (r#"{"poses": []}"#, "no poses"),
            (r#"{"picks": [1]}"#, "expected `poses`"),
            ("{", "s.json:1:"),
        ] {
            let e = parse_selection(bad, "s.json", 5).unwrap_err().to_string();
            assert!(e.contains(says) && e.contains("s.json"), "{bad}: {e}");
        }
    }
}
