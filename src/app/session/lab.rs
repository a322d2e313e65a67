//! A lab's two recordings in the app (DESIGN §4.11): the files as they
//! arrive (dropped together or one at a time, or opened), the import's
//! settings, and what the import found, for the alignment view. The trial
//! the import makes is then calibrated as any other; a failed import
//! changes nothing.

use super::AppState;
use crate::app::platform::now_ms;
use crate::calibration::Calibration;
use crate::io::lab::{self, import_bytes, short_name, ImportOptions, Imported, LabFile, OffsetCost};

/// Offsets of the cost curve, over the offset found ± `COST_HALF_WIDTH`.
const COST_POINTS: usize = 41;
const COST_HALF_WIDTH: f64 = 0.25;
/// Time the cost curve may take of a frame, ms (one point is a few ms).
const COST_BUDGET_MS: f64 = 12.0;

/// One recording as it arrived.
#[derive(Debug, Clone)]
pub struct LabRecording {
    pub name: String,
    pub bytes: Vec<u8>,
}

/// The alignment view's state.
pub struct LabImport {
    pub open: bool,
    pub markers: Option<LabRecording>,
    pub glove: Option<LabRecording>,
    /// The marker file's labels, and the one imported.
    pub labels: Vec<String>,
    pub marker: String,
    /// `theta2=MCP,...` as `--map` takes it.
    pub map: String,
    pub degrees: bool,
    /// A given offset, s (`--offset`); `None`: estimated.
    pub offset: Option<f64>,
    pub max_gap_ms: f64,
    pub drift: bool,
    /// `--hand-markers`: three or more labels, or none (the tracker's frame).
    pub hand_markers: Vec<String>,
    /// The fingertip and hand markers were proposed from the labels and not
    /// yet confirmed by an import the user pressed.
    pub proposed: bool,
    pub imported: Option<Imported>,
    /// The session's trial revision the import installed (the 3D view
    /// draws the hand only while that trial is on screen).
    pub installed: Option<u64>,
    pub cost: Option<OffsetCost>,
    pub error: Option<String>,
    /// Changes with every import (the view keys its reduced traces on it).
    pub revision: u64,
    /// How long the last import took, ms.
    pub import_ms: f64,
}

impl Default for LabImport {
    fn default() -> Self {
        LabImport {
            open: false,
            markers: None,
            glove: None,
            labels: Vec::new(),
            marker: String::new(),
            map: String::new(),
            degrees: false,
            offset: None,
            max_gap_ms: lab::DEFAULT_MAX_GAP_S * 1e3,
            drift: false,
            hand_markers: Vec::new(),
            proposed: false,
            imported: None,
            installed: None,
            cost: None,
            error: None,
            revision: 0,
            import_ms: 0.0,
        }
    }
}

/// The label most likely the model's fingertip: the model's finger's tip
/// (`index_tip`, `IndexTip`, `R_index_tip` for the index finger), else a
/// label naming a fingertip, else any tip, else the first. A whole-hand
/// file has a tip per finger, so the finger's name comes first.
pub fn guess_marker(labels: &[String], finger: &str) -> String {
    let low = |l: &String| l.to_ascii_lowercase();
    let finger = finger.to_ascii_lowercase();
    let of_finger = labels.iter().find(|l| low(l).contains(&finger) && low(l).contains("tip"));
    let fingertip = labels.iter().find(|l| low(l).contains("fingertip") || low(l).contains("finger_tip"));
    let any_tip = labels.iter().find(|l| low(l).contains("tip") && !low(l).contains("thumb"));
    of_finger.or(fingertip).or(any_tip).or(labels.first()).cloned().unwrap_or_default()
}

/// Labels that name the back of the hand (`hand`, `dorsum`, `metacarpal`),
/// when three or more do; none otherwise.
pub fn guess_hand_markers(labels: &[String]) -> Vec<String> {
    let hand: Vec<String> = labels
        .iter()
        .filter(|l| {
            let l = l.to_ascii_lowercase();
            l.contains("hand") || l.contains("dorsum") || l.contains("metacarpal")
        })
        .cloned()
        .collect();
    if hand.len() >= 3 {
        hand
    } else {
        Vec::new()
    }
}

impl LabImport {
    fn options(&self) -> Result<ImportOptions, String> {
        let mut opts = ImportOptions::new(&self.marker);
        opts.glove.map = if self.map.trim().is_empty() {
            Vec::new()
        } else {
            lab::parse_map(&self.map).map_err(|e| format!("glove columns: {e}"))?
        };
        opts.glove.degrees = self.degrees;
        opts.offset = self.offset;
        opts.max_gap_s = self.max_gap_ms / 1e3;
        opts.drift = self.drift;
        opts.hand_markers = self.hand_markers.clone();
        Ok(opts)
    }
}

impl LabImport {
    /// No recording has been dropped or opened.
    pub fn is_empty(&self) -> bool {
        self.markers.is_none() && self.glove.is_none()
    }
}

impl AppState {
    /// A marker file or a glove log arrives: it is kept, and once both are
    /// here they are imported. A marker file that cannot be read is refused
    /// and the one before stays.
    pub fn add_lab_file(&mut self, kind: LabFile, name: &str, bytes: Vec<u8>) {
        let lab = &mut self.lab;
        lab.open = true;
        match kind {
            LabFile::Markers => match lab::marker_labels(&bytes, name) {
                Ok(labels) => {
                    if !labels.iter().any(|l| l.eq_ignore_ascii_case(&lab.marker)) {
                        lab.marker = guess_marker(&labels, "index");
                        lab.proposed = true;
                    }
                    if !lab.hand_markers.iter().all(|h| labels.iter().any(|l| l.eq_ignore_ascii_case(h))) {
                        lab.hand_markers = Vec::new();
                    }
                    if lab.hand_markers.is_empty() {
                        lab.hand_markers = guess_hand_markers(&labels);
                        lab.proposed |= !lab.hand_markers.is_empty();
                    }
                    lab.labels = labels;
                    lab.markers = Some(LabRecording { name: name.into(), bytes });
                    lab.error = None;
                }
                Err(e) => {
                    lab.error = Some(e.to_string());
                    self.error = Some(e.to_string());
                    return;
                }
            },
            LabFile::Glove => lab.glove = Some(LabRecording { name: name.into(), bytes }),
        }
        if self.lab.markers.is_some() && self.lab.glove.is_some() {
            let _ = self.import_lab();
        }
    }

    /// A file for the alignment view, told apart by its contents; one that
    /// is neither a marker file nor a glove log is refused by name.
    pub fn add_lab_bytes(&mut self, name: &str, bytes: Vec<u8>) -> Result<(), String> {
        let Some(kind) = lab::lab_file_kind(&bytes) else {
            let e = format!(
                "{name}: neither a marker file (C3D, TRC, TSV or CSV with X/Y/Z columns) nor a glove log (a time column and one column per input)"
            );
            self.error = Some(e.clone());
            return Err(e);
        };
        self.add_lab_file(kind, name, bytes);
        self.lab.error.clone().map_or(Ok(()), Err)
    }

    /// Imports the two recordings with the view's settings and loads the
    /// trial; on error nothing changes and the message is kept.
    pub fn import_lab(&mut self) -> Result<(), String> {
        let start = now_ms();
        let (Some(m), Some(g)) = (&self.lab.markers, &self.lab.glove) else {
            return Err("the import needs a marker file and a glove log".into());
        };
        let label = format!("{} + {}", short_name(&m.name), short_name(&g.name));
        let result = self.lab.options().and_then(|opts| {
            import_bytes((&m.bytes, &m.name), (&g.bytes, &g.name), self.model(), &opts).map_err(|e| e.to_string())
        });
        let imported = result.and_then(|imported| {
            let mut model = self.model().clone();
            model.set_identified(self.cal.identified());
            let initial = self.cal.initial_parameters().to_vec();
            let cal = Calibration::with_initial(model, imported.trial.clone(), *self.cal.options(), initial)
                .map_err(|e| e.to_string())?;
            Ok((imported, cal))
        });
        let (imported, cal) = match imported {
            Ok(x) => x,
            Err(e) => {
                self.lab.error = Some(e.clone());
                self.error = Some(e.clone());
                return Err(e);
            }
        };
        self.install(cal, label, None);
        let revision = self.loaded.revision;
        let lab = &mut self.lab;
        lab.installed = Some(revision);
        lab.cost = Some(OffsetCost::new(&imported, COST_POINTS, COST_HALF_WIDTH));
        lab.imported = Some(imported);
        lab.error = None;
        lab.revision += 1;
        lab.import_ms = now_ms() - start;
        Ok(())
    }

    /// Computes cost-curve points within a frame's budget; true while some are left.
    pub fn advance_lab_cost(&mut self) -> bool {
        let (Some(cost), Some(imported)) = (self.lab.cost.as_mut(), self.lab.imported.as_ref()) else {
            return false;
        };
        let start = now_ms();
        while !cost.done() && now_ms() - start < COST_BUDGET_MS {
            cost.step(imported, self.cal.model());
        }
        !cost.done()
    }

    /// The alignment view's state as JSON (the JS API): the files, the
    /// labels, the report, the cost curve so far, and any error.
    pub fn lab_json(&self) -> String {
        let lab = &self.lab;
        let name = |r: &Option<LabRecording>| r.as_ref().map(|r| r.name.clone());
        let cost = lab.cost.as_ref();
        serde_json::json!({
            "open": lab.open,
            "trial": self.loaded.label,
            "markers": name(&lab.markers),
            "glove": name(&lab.glove),
            "labels": lab.labels,
            "marker": lab.marker,
            "hand_markers": lab.hand_markers,
            "proposed": lab.proposed,
            "report": lab.imported.as_ref().map(|i| &i.report),
            "cost": cost.map(|c| c.points()),
            "cost_done": cost.is_some_and(|c| c.done()),
            "import_ms": lab.import_ms,
            "error": lab.error,
        })
        .to_string()
    }
}
