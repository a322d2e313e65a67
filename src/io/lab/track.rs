//! One marker's track, what every marker reader returns, and what the
//! readers share about labels and units.

use nalgebra::Vector3;

use crate::error::{Error, Result};

/// One marker through a recording: a frame's position is `None` in a gap.
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerTrack {
    pub label: String,
    pub rate_hz: f64,
    /// Time of each frame on the tracker's clock, s.
    pub times: Vec<f64>,
    /// mm.
    pub positions: Vec<Option<Vector3<f64>>>,
    /// Frames given as exactly (0, 0, 0), which trackers write for a marker
    /// they lost: gaps among `positions`, counted for the report.
    pub zero_frames: usize,
    /// The frames the file claims when it holds fewer (a C3D cut short,
    /// read to its last whole frame as ezc3d reads it).
    pub frames_claimed: Option<usize>,
    /// The units the file gave (or what was assumed).
    pub units: String,
    /// `C3D`, `TRC`, `Qualisys TSV`, `Vicon CSV` or `CSV`.
    pub format: &'static str,
}

/// Which markers a reader takes: those labelled so (one pass over the file
/// for all of them), or none, only noting the labels the file has
/// (`marker_labels`): the reader then stops there, by an error that
/// `marker_labels` discards.
pub enum Pick<'a> {
    Labels(&'a [&'a str]),
    List(&'a std::cell::RefCell<Option<Vec<String>>>),
}

impl Pick<'_> {
    /// The indexes of the picked labels among `labels`, in the order asked.
    pub fn indices(&self, labels: &[String]) -> Result<Vec<usize>> {
        match self {
            Pick::Labels(wanted) => wanted.iter().map(|l| pick_label(labels, l)).collect(),
            Pick::List(sink) => {
                *sink.borrow_mut() = Some(labels.to_vec());
                Err(Error::new("labels listed"))
            }
        }
    }
}

/// The index of `label` among `labels` (case-insensitive), or an error listing them.
pub fn pick_label(labels: &[String], label: &str) -> Result<usize> {
    // `Subject:NAME` (Vicon) answers to NAME, and NAME to `Subject:NAME`.
    let bare = |l: &str| l.rsplit(':').next().unwrap_or(l).trim().to_ascii_lowercase();
    let exact = labels.iter().position(|l| l.eq_ignore_ascii_case(label.trim()));
    exact.or_else(|| labels.iter().position(|l| bare(l) == bare(label))).ok_or_else(|| {
        let list = if labels.is_empty() { "none".to_string() } else { labels.join(", ") };
        Error::new(format!("no marker `{label}`; the markers present are: {list}"))
    })
}

/// mm per unit (C3D's POINT:UNITS, TRC's Units); an absent one is mm (Vicon's default).
pub fn unit_scale(units: &str) -> Result<f64> {
    match units.trim().to_ascii_lowercase().as_str() {
        "" | "mm" => Ok(1.0),
        "m" => Ok(1000.0),
        "cm" => Ok(10.0),
        other => Err(Error::new(format!("unknown length unit `{other}`; expected mm, cm or m"))),
    }
}
