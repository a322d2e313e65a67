//! `fingercal import`: a lab's marker recording and glove log made into one
//! trial CSV (DESIGN §4.11); `LabArgs` is also how `calibrate` and `analyze`
//! take the pair directly.

use std::path::PathBuf;

use clap::Args;

use fingercal::io::lab::{import, parse_map, ImportOptions, Imported, DEFAULT_MAX_GAP_S};
use fingercal::kinematics::Model;
use fingercal::{Result, Trial};

use super::options::{load_model, positive, write_output};
use super::output::out;

fn finite(s: &str) -> std::result::Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() => Ok(v),
        _ => Err(format!("`{s}` is not a finite number of seconds")),
    }
}

/// The two recordings and how to align them.
#[derive(Args, Clone)]
pub struct LabArgs {
    /// Marker recording: C3D, TRC, Qualisys TSV, or a CSV/TSV with a time column and LABEL X/Y/Z columns.
    #[arg(long, value_name = "FILE")]
    pub markers: Option<PathBuf>,
    /// The fingertip marker's label (an unknown one lists the labels present).
    #[arg(long, value_name = "LABEL", requires = "markers")]
    pub marker: Option<String>,
    /// Glove log: a CSV with a time column (s) and one column per model input.
    #[arg(long, value_name = "GLOVE.csv", requires = "markers")]
    pub glove: Option<PathBuf>,
    /// Clock offset, s: marker time = glove time + S (default: estimated).
    #[arg(long, value_name = "S", allow_hyphen_values = true, value_parser = finite, requires = "markers")]
    pub offset: Option<f64>,
    /// Glove columns of the model's inputs: theta2=MCP,theta3=PIP,...
    #[arg(long, value_name = "INPUT=COLUMN,...", requires = "markers")]
    pub map: Option<String>,
    /// The glove's angles are degrees (also when its header says deg).
    #[arg(long, requires = "markers")]
    pub degrees: bool,
    /// Never interpolate the glove across a gap longer than this, ms.
    #[arg(long, value_name = "MS", default_value_t = DEFAULT_MAX_GAP_S * 1000.0, value_parser = positive)]
    pub max_gap_ms: f64,
    /// Apply the clock drift fitted along the recording (it is reported either way).
    #[arg(long, requires = "markers")]
    pub drift: bool,
    /// Three or more markers on the back of the hand: the fingertip is fitted
    /// in the hand's frame (a rigid fit per frame), so the hand may move.
    #[arg(long, value_name = "A,B,C", value_delimiter = ',', num_args = 1.., requires = "markers")]
    pub hand_markers: Vec<String>,
    /// Every import warning (an uncertain offset, a fit far above the noise,
    /// a sliding hand marker) is an error.
    #[arg(long, requires = "markers")]
    pub strict: bool,
    /// A glove calibration (`calibrate --write-sensors`): the log's raw
    /// readings become angles, θ = gain · reading + offset, per sensor.
    #[arg(long, value_name = "SENSORS.json", requires = "markers")]
    pub sensors: Option<PathBuf>,
}

impl LabArgs {
    /// Whether the pair was given.
    pub fn given(&self) -> bool {
        self.markers.is_some()
    }

    /// Reads and aligns the pair; `--marker` and `--glove` are required with `--markers`.
    pub fn import(&self, model: &Model) -> Result<Imported> {
        let need = |what: &str| fingercal::Error::new(format!("--markers needs --{what}"));
        let markers = self.markers.as_deref().ok_or_else(|| need("markers"))?;
        let glove = self.glove.as_deref().ok_or_else(|| need("glove"))?;
        let mut opts = ImportOptions::new(self.marker.as_deref().ok_or_else(|| need("marker"))?);
        opts.glove.map = self.map.as_deref().map(parse_map).transpose()?.unwrap_or_default();
        opts.glove.degrees = self.degrees;
        opts.offset = self.offset;
        opts.max_gap_s = self.max_gap_ms / 1000.0;
        opts.drift = self.drift;
        opts.hand_markers = self.hand_markers.iter().map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect();
        if !self.hand_markers.is_empty() && opts.hand_markers.len() < self.hand_markers.len() {
            return Err(fingercal::Error::new("--hand-markers has an empty label"));
        }
        opts.strict = self.strict;
        opts.sensors = self.sensors.as_deref().map(|p| fingercal::io::SensorFile::load(p, model)).transpose()?;
        import(markers, glove, model, &opts)
    }
}

/// What every command that fits or analyses one trial takes: the trial
/// file or the lab's pair, and the model.
#[derive(Args)]
pub struct TrialArgs {
    /// Trial file (CSV or JSON); or give the lab's pair with --markers, --marker and --glove.
    #[arg(required_unless_present = "markers")]
    pub trial: Option<PathBuf>,
    #[command(flatten)]
    pub lab: LabArgs,
    #[command(flatten)]
    pub model: ModelArg,
}

/// `--model`: a model JSON, or the built-in index finger.
#[derive(Args)]
pub struct ModelArg {
    /// Model JSON (default: the built-in index finger, Table 4's initial estimates as its nominal values).
    #[arg(long = "model", value_name = "MODEL.json")]
    pub path: Option<PathBuf>,
    /// Read every glove input as a raw sensor, θ = gain · reading + offset,
    /// and identify the gains and offsets (gain_theta2, offset_theta2, …).
    #[arg(long)]
    pub identify_sensors: bool,
    /// Sensors' initial gain and offset, e.g. from the glove's data sheet:
    /// theta2=G:O,theta3=G:O (inputs not named start at gain 1, offset 0).
    #[arg(long, value_name = "INPUT=GAIN:OFFSET,...")]
    pub sensor_init: Option<String>,
}

impl ModelArg {
    pub fn load(&self) -> Result<Model> {
        let mut model = load_model(self.path.as_deref())?;
        if self.identify_sensors || self.sensor_init.is_some() {
            model = model.with_sensor_parameters(self.identify_sensors)?;
        }
        if let Some(spec) = &self.sensor_init {
            model = model.with_sensor_init(spec)?;
        }
        Ok(model)
    }
}

impl TrialArgs {
    /// The model, the trial (read, or imported from the lab's pair) and its name for messages.
    pub fn load(&self) -> Result<(Model, Trial, String)> {
        let mut model = self.model.load()?;
        let (trial, name) = match self.trial.as_deref() {
            Some(p) if !self.lab.given() => (Trial::load(p, &model)?, p.display().to_string()),
            Some(_) => return Err(fingercal::Error::new("give a trial file or --markers/--glove, not both")),
            None => {
                let imported = self.lab.import(&model)?;
                for w in &imported.report.warnings {
                    eprintln!("warning: import: {w}");
                }
                let name = self.lab.markers.as_deref().map_or_else(String::new, |m| m.display().to_string());
                model = imported.model;
                (imported.trial, name)
            }
        };
        Ok((model, trial, name))
    }
}

#[derive(Args)]
pub struct ImportArgs {
    #[command(flatten)]
    lab: LabArgs,
    #[command(flatten)]
    model: ModelArg,
    /// The trial CSV to write ('-' for stdout).
    #[arg(short, long, value_name = "TRIAL.csv")]
    output: PathBuf,
    /// Print the alignment report as JSON.
    #[arg(long)]
    json: bool,
}

pub fn run(a: ImportArgs) -> Result<()> {
    if !a.lab.given() {
        return Err(fingercal::Error::new("import needs --markers FILE --marker LABEL --glove GLOVE.csv"));
    }
    let model = a.model.load()?;
    let imported = a.lab.import(&model)?;
    let report = &imported.report;
    write_output(&a.output, &imported.trial.to_csv(&report.provenance()))?;
    if a.json {
        out!("{}", report.to_json());
    } else if a.output.as_os_str() != "-" {
        out!("{}", report.provenance());
        for w in &report.warnings {
            out!("warning: {w}");
        }
    } else {
        for w in &report.warnings {
            eprintln!("warning: {w}");
        }
    }
    Ok(())
}
