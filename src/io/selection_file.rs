//! Pose-selection files: what `fingercal select --json` writes, read back by
//! `calibrate --poses-from` (an object with `poses`, or a bare array).

use crate::error::{Error, Result};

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
