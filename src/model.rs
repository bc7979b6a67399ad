//! The model file (`docs/model-format.md`): what a trained RECNA is, as
//! JSON. The reservoir is stored as its parameters, seed and scale factor
//! and rebuilt on load; its checksum must match. Writes are atomic.

use crate::recna::TURN_SCALE_DEG;
use crate::reservoir::{ParamError, Reservoir, ReservoirParams, N_INPUTS};
use crate::training::{FitReport, Readout, TrainParams};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub const FORMAT: &str = "recna-model";
pub const VERSION: u32 = 1;

/// Where the model was trained and how well.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingInfo {
    pub arena: String,
    pub samples: usize,
    pub washout: usize,
    /// Whether the state restarted from 0 at each recorded stage (files
    /// written before this field ran one state through all the data).
    #[serde(default)]
    pub state_reset_each_stage: bool,
    pub ridge_factor: f64,
    pub ridge_used: f64,
    pub nmse: f64,
    /// Harvest plus solve, seconds (the paper's training time).
    pub seconds: f64,
    /// FNV-1a of the training data's CSV text.
    pub data_hash: String,
    pub crate_version: String,
}

/// The reservoir as stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReservoirInfo {
    pub params: ReservoirParams,
    pub scale_factor: f64,
    pub checksum: String,
}

/// The output's meaning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputInfo {
    pub name: String,
    /// Degrees for a readout output of 1 (outputs are clamped to [-1, 1]).
    pub scale_deg: f64,
}

/// The file, exactly as serialised.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    pub format: String,
    pub version: u32,
    pub behaviors: Vec<String>,
    pub inputs: Vec<String>,
    pub output: OutputInfo,
    pub reservoir: ReservoirInfo,
    /// n_o rows of n_r + 1 weights, the last the bias.
    pub readout: Vec<Vec<f64>>,
    pub training: TrainingInfo,
}

/// What is wrong with a model file.
#[derive(Debug, thiserror::Error)]
pub enum ModelError {
    #[error("{file}: cannot read model: {err}")]
    Io { file: String, err: std::io::Error },
    #[error("{file}: invalid model JSON at line {line}, column {column}: {msg}")]
    Parse { file: String, line: usize, column: usize, msg: String },
    #[error("{file}: field `{field}`: {why}")]
    Field { file: String, field: String, why: String },
    #[error("{file}: field `reservoir.{}`: {}", .err.field, .err)]
    Param { file: String, err: ParamError },
    #[error("{file}: field `reservoir.checksum`: the file says {stored} but the reservoir rebuilt from its seed is {rebuilt}")]
    Checksum { file: String, stored: String, rebuilt: String },
    #[error("{file}: cannot write model: {err}")]
    Write { file: String, err: std::io::Error },
}

pub use crate::inputs::input_names;

/// A loaded, validated model.
#[derive(Clone, Debug)]
pub struct Model {
    pub file: ModelFile,
    pub reservoir: Reservoir,
    pub readout: Readout,
}

impl Model {
    /// Assembles the file for a freshly trained reservoir.
    pub fn new(
        reservoir: Reservoir,
        readout: Readout,
        fit: &FitReport,
        train: &TrainParams,
        arena: &str,
        seconds: f64,
        data_hash: String,
    ) -> Model {
        let file = ModelFile {
            format: FORMAT.into(),
            version: VERSION,
            behaviors: vec!["ee".into(), "ts".into()],
            inputs: input_names(),
            output: OutputInfo { name: "turn".into(), scale_deg: TURN_SCALE_DEG },
            reservoir: ReservoirInfo {
                params: reservoir.params,
                scale_factor: reservoir.scale_factor,
                checksum: reservoir.checksum(),
            },
            readout: vec![readout.weights.clone()],
            training: TrainingInfo {
                arena: arena.into(),
                samples: fit.samples,
                washout: train.washout,
                state_reset_each_stage: train.reset_each_stage,
                ridge_factor: train.ridge,
                ridge_used: fit.ridge_used,
                nmse: fit.nmse,
                seconds,
                data_hash,
                crate_version: env!("CARGO_PKG_VERSION").into(),
            },
        };
        Model { file, reservoir, readout }
    }

    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.file).expect("a model serialises")
    }

    /// Parses and validates model JSON; `file` names it in errors.
    pub fn from_json(text: &str, file: &str) -> Result<Model, ModelError> {
        let mf: ModelFile = crate::parse_json(text).map_err(|(line, column, msg)| ModelError::Parse {
            file: file.into(),
            line,
            column,
            msg,
        })?;
        let field = |field: &str, why: String| ModelError::Field { file: file.into(), field: field.into(), why };
        if mf.format != FORMAT {
            return Err(field("format", format!("expected \"{FORMAT}\", found \"{}\"", mf.format)));
        }
        if mf.version != VERSION {
            return Err(field(
                "version",
                format!("this build reads version {VERSION}, the file is version {}", mf.version),
            ));
        }
        if mf.behaviors != ["ee", "ts"] {
            return Err(field("behaviors", format!("expected [\"ee\", \"ts\"], found {:?}", mf.behaviors)));
        }
        if mf.inputs != input_names() {
            return Err(field("inputs", format!("expected the {N_INPUTS} inputs d0..d16, c0..c16, behavior")));
        }
        if mf.output.name != "turn" || mf.output.scale_deg != TURN_SCALE_DEG {
            return Err(field("output", format!("expected turn scaled by {TURN_SCALE_DEG} degrees")));
        }
        let p = mf.reservoir.params;
        p.validate().map_err(|err| ModelError::Param { file: file.into(), err })?;
        if mf.readout.len() != 1 {
            return Err(field("readout", format!("expected 1 output row, found {}", mf.readout.len())));
        }
        let row = &mf.readout[0];
        if row.len() != p.size + 1 {
            return Err(field(
                "readout[0]",
                format!("expected {} weights (n_r + 1 bias), found {}", p.size + 1, row.len()),
            ));
        }
        if let Some(k) = row.iter().position(|v| !v.is_finite()) {
            return Err(field(&format!("readout[0][{k}]"), "is not a finite number".into()));
        }
        if !mf.training.nmse.is_finite() {
            return Err(field("training.nmse", "is not a finite number".into()));
        }
        let reservoir = Reservoir::with_scale(p, mf.reservoir.scale_factor)
            .map_err(|err| ModelError::Param { file: file.into(), err })?;
        let rebuilt = reservoir.checksum();
        if rebuilt != mf.reservoir.checksum {
            return Err(ModelError::Checksum { file: file.into(), stored: mf.reservoir.checksum.clone(), rebuilt });
        }
        let readout = Readout { weights: row.clone() };
        Ok(Model { file: mf, reservoir, readout })
    }

    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|err| ModelError::Io { file: file.clone(), err })?;
        Model::from_json(&text, &file)
    }

    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        write_atomic(path, self.to_json().as_bytes())
            .map_err(|err| ModelError::Write { file: path.display().to_string(), err })
    }
}

/// Writes `bytes` to a temporary file beside `path`, then renames it over
/// `path`, so a reader never sees half a file and a failed write loses
/// nothing that was there.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write as _;
    let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp{}", std::process::id()));
    let result = (|| {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
