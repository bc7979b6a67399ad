//! The model file (`docs/model-format.md`): what a trained RECNA is, as
//! JSON. The reservoir is stored as its parameters, seed and scale factor
//! and rebuilt on load; its checksum must match. Writes are atomic.

use crate::recna::TURN_SCALE_DEG;
use crate::reservoir::{ParamError, Reservoir, ReservoirParams, N_INPUTS};
use crate::training::{FitReport, Readout, TrainParams};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The `format` field of every model file.
pub const FORMAT: &str = "recna-model";
/// The version this build writes for the paper's two behaviours. Version 1
/// files (their checksum covers the matrices only; `training.arena`) still
/// load, by version 1's rules.
pub const VERSION: u32 = 2;
/// The version of a model with a third, taught behaviour: version 2 with a
/// third name in `behaviors` (its behaviour input is −1: see
/// [`crate::controller::Behavior`]). Two-behaviour models stay version 2, so
/// older builds read them.
pub const VERSION_TAUGHT: u32 = 3;

/// Checks the name of a taught behaviour: 1 to 40 characters, letters,
/// digits, spaces, `-` or `_`, and not a name the paper's behaviours have.
pub fn check_behavior_name(name: &str) -> Result<(), String> {
    let ok_char = |c: char| c.is_alphanumeric() || c == ' ' || c == '-' || c == '_';
    if name.trim().is_empty() || name.chars().count() > 40 || !name.chars().all(ok_char) {
        return Err(format!("`{name}` is not a behaviour name (1 to 40 letters, digits, spaces, `-` or `_`)"));
    }
    if ["ee", "ts", "taught", "3rd"].contains(&name.to_ascii_lowercase().as_str()) {
        return Err(format!("`{name}` is taken (ee and ts are the paper's behaviours)"));
    }
    Ok(())
}

/// Where the model was trained and how well.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainingInfo {
    /// Version 1 only: the data's source, an arena name or data file paths
    /// joined by `+` (version 2 splits it into `data_files` and
    /// `demo_arenas`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arena: Option<String>,
    /// Version 2: the data (CSV) files trained on, in order (empty when the
    /// data never was a file, e.g. collected in memory).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub data_files: Option<Vec<String>>,
    /// Version 2: the arenas the demonstrations were recorded in, where known
    /// (a CSV file does not say).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub demo_arenas: Option<Vec<String>>,
    /// Samples in the fit (after the washout).
    pub samples: usize,
    /// Samples left out at the start of each run of the state.
    pub washout: usize,
    /// Whether the state restarted from 0 at each recorded stage (files
    /// written before this field ran one state through all the data).
    #[serde(default)]
    pub state_reset_each_stage: bool,
    /// The relative ridge factor asked for.
    pub ridge_factor: f64,
    /// The absolute ridge λ used.
    pub ridge_used: f64,
    /// Training NMSE (eq. 7).
    pub nmse: f64,
    /// Harvest plus solve, seconds (the paper's training time).
    pub seconds: f64,
    /// FNV-1a of the training data's CSV text.
    pub data_hash: String,
    /// The `recna` crate version that wrote the file.
    pub crate_version: String,
    /// Versions 2 and 3, when the data grew by DAgger rounds after the
    /// demonstrations (`recna fit`); absent for a fit of the recorded data
    /// alone (`recna train`, the paper's one-shot fit).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dagger: Option<DaggerInfo>,
    /// Versions 2 and 3, when the teacher pair that recorded the
    /// demonstrations (and labelled any DAgger rounds) was chosen among
    /// several (`recna fit --teacher-candidates`); absent when the data seed's
    /// own pair recorded them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub teacher_choice: Option<TeacherChoiceInfo>,
    /// Versions 2 and 3, when the solved readout was multiplied by a gain
    /// other than 1 (`TrainParams::output_gain`; `recna fit` writes 1.5):
    /// `readout` holds the multiplied weights. Absent: 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub output_gain: Option<f64>,
}

/// The DAgger rounds a model's data went through (`recna fit`'s
/// `--dagger-rounds`, `--dagger-starts`, `--dagger-arenas`): each round the
/// model drove the paper's protocol, the teachers labelled every frame, and
/// the labels joined the data (`training.samples` counts them).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DaggerInfo {
    /// Rounds after the one-shot fit (at least 1).
    pub rounds: usize,
    /// Start poses of each round's rollout (1: the arena's start only).
    pub starts: usize,
    /// The generated arenas the rollouts ran in (`recna arena --seed N`);
    /// empty: the demonstrations' arena.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub arenas: Vec<u64>,
}

/// How the teacher pair was chosen (`training.teacher_choice`, written by
/// `recna fit --teacher-candidates K` with K > 1): pairs conditioned with
/// collect seeds `data_seed + 1000 k`, k < `candidates`, each run through
/// the paper's protocol in the generated arenas `select_arenas` (first and
/// last generator seed, within the training range 1000-1999); the pair of
/// `collect_seed` had the most strict-correct runs (ties: the most correct,
/// then the first).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TeacherChoiceInfo {
    /// The data seed asked for.
    pub data_seed: u64,
    /// Pairs compared (2 to 20).
    pub candidates: u64,
    /// First and last generator seed of the arenas they were compared in.
    pub select_arenas: [u64; 2],
    /// The chosen pair's collect seed (conditioning and recording).
    pub collect_seed: u64,
}

impl TeacherChoiceInfo {
    /// Why the record cannot be true, if it cannot.
    fn check(&self) -> Result<(), String> {
        let [first, last] = self.select_arenas;
        if !(2..=20).contains(&self.candidates) {
            return Err(format!("candidates = {}: a choice is among 2 to 20 pairs", self.candidates));
        }
        if first > last {
            return Err(format!("select_arenas = [{first}, {last}]: the first seed is above the last"));
        }
        if first < 1000 || last > 1999 {
            return Err(format!(
                "select_arenas = [{first}, {last}]: pairs are chosen in the training arenas 1000-1999, never the \
                 validation (2000-) or test (3000-) sets"
            ));
        }
        let k = self.collect_seed.checked_sub(self.data_seed).filter(|d| d % 1000 == 0).map(|d| d / 1000);
        match k {
            Some(k) if k < self.candidates => Ok(()),
            _ => Err(format!(
                "collect_seed = {} is not one of the candidates data_seed + 1000 k (data_seed {}, k < {})",
                self.collect_seed, self.data_seed, self.candidates
            )),
        }
    }
}

/// What a model was trained on (version 2's `training.data_files` and
/// `training.demo_arenas`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TrainingSource {
    /// The data files, in order (empty when the data was not read from files).
    pub data_files: Vec<String>,
    /// The arenas the demonstrations were recorded in, where known.
    pub demo_arenas: Vec<String>,
}

/// The reservoir as stored.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReservoirInfo {
    /// Everything needed to redraw the reservoir.
    pub params: ReservoirParams,
    /// What the raw W was multiplied by (saves the eigenvalue problem).
    pub scale_factor: f64,
    /// Version 2: [`Reservoir::settings_checksum`]; version 1:
    /// [`Reservoir::checksum`] (the matrices only).
    pub checksum: String,
}

/// The output's meaning.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputInfo {
    /// What the output is (`turn`).
    pub name: String,
    /// Degrees for a readout output of 1 (outputs are clamped to [-1, 1]).
    pub scale_deg: f64,
}

/// The file, exactly as serialised.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ModelFile {
    /// Always [`FORMAT`].
    pub format: String,
    /// The file's version (1, [`VERSION`] or [`VERSION_TAUGHT`]).
    pub version: u32,
    /// The behaviours the behaviour input selects, by index: `["ee", "ts"]`,
    /// and in version 3 a third, taught one (input −1).
    pub behaviors: Vec<String>,
    /// The reservoir's input names, in order.
    pub inputs: Vec<String>,
    /// The output's meaning.
    pub output: OutputInfo,
    /// The reservoir.
    pub reservoir: ReservoirInfo,
    /// n_o rows of n_r + 1 weights, the last the bias.
    pub readout: Vec<Vec<f64>>,
    /// Versions 2 and 3, when the readout also reads the contact input
    /// ([`crate::training::ContactWeight`]; `recna fit`'s files). Absent: it
    /// does not.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_input: Option<crate::training::ContactWeight>,
    /// How it was trained.
    pub training: TrainingInfo,
}

/// What is wrong with a model file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
#[allow(missing_docs)] // fields: `file` the model file, the rest as the message says
pub enum ModelError {
    /// The file could not be read (missing, unreadable, over the size limit).
    #[error("{file}: cannot read model: {err}")]
    Io { file: String, err: std::io::Error },
    /// The text is not valid model JSON (or has text after it).
    #[error("{file}: invalid model JSON at line {line}, column {column}: {msg}")]
    Parse { file: String, line: usize, column: usize, msg: String },
    /// A field holds a value the model cannot have.
    #[error("{file}: field `{field}`: {why}")]
    Field { file: String, field: String, why: String },
    /// A reservoir hyper-parameter is out of range.
    #[error("{file}: field `reservoir.{}`: {}", .err.field, .err)]
    Param { file: String, err: ParamError },
    /// The reservoir rebuilt from the file's settings is not the one it was
    /// trained with (an edited setting, or another generator).
    #[error("{file}: field `reservoir.checksum`: the file says {stored} but the reservoir rebuilt from its {what} gives {rebuilt}")]
    Checksum { file: String, what: &'static str, stored: String, rebuilt: String },
    /// The model could not be written.
    #[error("{file}: cannot write model: {err}")]
    Write { file: String, err: std::io::Error },
    /// The fit failed (a non-finite NMSE): such a model is not written.
    #[error("{file}: the model's training NMSE is {nmse}: the fit failed; refusing to write it")]
    NotFinite { file: String, nmse: f64 },
}

pub use crate::inputs::input_names;

/// A loaded, validated model.
#[derive(Clone, Debug)]
pub struct Model {
    /// The file as read or to be written.
    pub file: ModelFile,
    /// The rebuilt reservoir.
    pub reservoir: Reservoir,
    /// The readout.
    pub readout: Readout,
}

impl Model {
    /// Assembles the file for a freshly trained reservoir whose
    /// demonstrations were recorded in `arena` (no data file).
    pub fn new(
        reservoir: Reservoir,
        readout: Readout,
        fit: &FitReport,
        train: &TrainParams,
        arena: &str,
        seconds: f64,
        data_hash: String,
    ) -> Model {
        let source = TrainingSource { data_files: Vec::new(), demo_arenas: vec![arena.into()] };
        Model::trained(reservoir, readout, fit, train, source, seconds, data_hash)
    }

    /// Assembles the file for a freshly trained reservoir.
    pub fn trained(
        reservoir: Reservoir,
        readout: Readout,
        fit: &FitReport,
        train: &TrainParams,
        source: TrainingSource,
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
                checksum: reservoir.settings_checksum(),
            },
            readout: vec![readout.weights.clone()],
            contact_input: readout.contact,
            training: TrainingInfo {
                arena: None,
                data_files: Some(source.data_files),
                demo_arenas: Some(source.demo_arenas),
                samples: fit.samples,
                washout: train.washout,
                state_reset_each_stage: train.reset_each_stage,
                ridge_factor: train.ridge,
                ridge_used: fit.ridge_used,
                nmse: fit.nmse,
                seconds,
                data_hash,
                crate_version: env!("CARGO_PKG_VERSION").into(),
                dagger: None,
                teacher_choice: None,
                output_gain: (!crate::training::is_paper_output_gain(train.output_gain)).then_some(train.output_gain),
            },
        };
        Model { file, reservoir, readout }
    }

    /// Names a third, taught behaviour (index 2, input −1), making the file
    /// version 3; `None` leaves the paper's two.
    pub fn with_taught_behavior(mut self, name: Option<&str>) -> Result<Model, String> {
        match name {
            None => {
                self.file.behaviors = vec!["ee".into(), "ts".into()];
                self.file.version = VERSION;
            }
            Some(name) => {
                check_behavior_name(name)?;
                self.file.behaviors = vec!["ee".into(), "ts".into(), name.into()];
                self.file.version = VERSION_TAUGHT;
            }
        }
        Ok(self)
    }

    /// The name of the behaviour of `index` (0 `ee`, 1 `ts`, 2 the taught
    /// one's), if the model has it.
    pub fn behavior_name(&self, index: usize) -> Option<&str> {
        self.file.behaviors.get(index).map(String::as_str)
    }

    /// The file's JSON text.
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
        if !(1..=VERSION_TAUGHT).contains(&mf.version) {
            return Err(field(
                "version",
                format!("this build reads versions 1 to {VERSION_TAUGHT}, the file is version {}", mf.version),
            ));
        }
        // Each version has its own fields for the training data.
        let t = &mf.training;
        match mf.version {
            1 if t.arena.is_none() => return Err(field("training.arena", "is missing (a version 1 file)".into())),
            1 if t.data_files.is_some() || t.demo_arenas.is_some() => {
                return Err(field(
                    "training.data_files",
                    "belongs to version 2 (the file says version 1, which has `training.arena`)".into(),
                ))
            }
            1 => {}
            _ if t.arena.is_some() => {
                return Err(field(
                    "training.arena",
                    format!("belongs to version 1 (version {} has `data_files` and `demo_arenas`)", mf.version),
                ))
            }
            _ if t.data_files.is_none() => {
                return Err(field("training.data_files", "is missing".into()));
            }
            _ if t.demo_arenas.is_none() => {
                return Err(field("training.demo_arenas", "is missing".into()));
            }
            _ => {}
        }
        if mf.version == 1 {
            // Fields that came after version 1 (whose checksum covers the
            // matrices only, so it could not vouch for the two reservoir
            // settings either).
            let p = &mf.reservoir.params;
            let later = [
                ("training.dagger", t.dagger.is_some()),
                ("reservoir.params.target_input", !crate::reservoir::is_paper_target_input(&p.target_input)),
                ("reservoir.params.distance_cap", !crate::reservoir::is_paper_distance_cap(&p.distance_cap)),
                ("reservoir.params.proximity", !crate::reservoir::is_paper_proximity(&p.proximity)),
                ("training.teacher_choice", t.teacher_choice.is_some()),
                ("training.output_gain", t.output_gain.is_some()),
                ("contact_input", mf.contact_input.is_some()),
            ];
            if let Some((name, _)) = later.iter().find(|(_, present)| *present) {
                return Err(field(name, "belongs to versions 2 and 3 (the file says version 1)".into()));
            }
        }
        if let Some(d) = &t.dagger {
            if d.rounds == 0 || d.starts == 0 {
                return Err(field(
                    "training.dagger",
                    format!("rounds = {} and starts = {} must both be at least 1", d.rounds, d.starts),
                ));
            }
        }
        if let Some(c) = &t.teacher_choice {
            c.check().map_err(|why| field("training.teacher_choice", why))?;
        }
        if let Some(g) = t.output_gain {
            crate::training::check_output_gain(g).map_err(|why| field("training.output_gain", why))?;
        }
        if mf.version < VERSION_TAUGHT && mf.behaviors != ["ee", "ts"] {
            return Err(field("behaviors", format!("expected [\"ee\", \"ts\"], found {:?}", mf.behaviors)));
        }
        if mf.version == VERSION_TAUGHT {
            if mf.behaviors.len() != 3 || mf.behaviors[..2] != ["ee", "ts"] {
                return Err(field(
                    "behaviors",
                    format!("version 3 expects [\"ee\", \"ts\", NAME], found {:?}", mf.behaviors),
                ));
            }
            check_behavior_name(&mf.behaviors[2]).map_err(|why| field("behaviors[2]", why))?;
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
        if let Some(c) = mf.contact_input {
            if c.after_steps == 0 {
                return Err(field("contact_input.after_steps", "must be at least 1 (blocked steps in a row)".into()));
            }
            if !c.weight.is_finite() {
                return Err(field("contact_input.weight", "is not a finite number".into()));
            }
        }
        if !mf.training.nmse.is_finite() {
            return Err(field("training.nmse", "is not a finite number".into()));
        }
        let reservoir = Reservoir::with_scale(p, mf.reservoir.scale_factor)
            .map_err(|err| ModelError::Param { file: file.into(), err })?;
        // Version 2's checksum also covers the settings that the matrices do
        // not show (leak rate, target spectral radius), so a file cannot
        // misstate them; version 1's covers the matrices only.
        let (rebuilt, what) = if mf.version == 1 {
            (reservoir.checksum(), "seed (matrices)")
        } else {
            (reservoir.settings_checksum(), "parameters (matrices and settings)")
        };
        if rebuilt != mf.reservoir.checksum {
            return Err(ModelError::Checksum {
                file: file.into(),
                what,
                stored: mf.reservoir.checksum.clone(),
                rebuilt,
            });
        }
        let readout = Readout { weights: row.clone(), contact: mf.contact_input };
        Ok(Model { file: mf, reservoir, readout })
    }

    /// Reads and validates a model file of at most
    /// [`crate::io::MODEL_LIMIT_BYTES`].
    pub fn load(path: &Path) -> Result<Model, ModelError> {
        let file = path.display().to_string();
        let text = crate::io::read_text_capped(path, crate::io::MODEL_LIMIT_BYTES)
            .map_err(|err| ModelError::Io { file: file.clone(), err })?;
        Model::from_json(&text, &file)
    }

    /// Writes the model atomically; a model whose fit failed (a non-finite
    /// NMSE, which every reader refuses) is not written.
    pub fn save(&self, path: &Path) -> Result<(), ModelError> {
        let nmse = self.file.training.nmse;
        if !nmse.is_finite() {
            return Err(ModelError::NotFinite { file: path.display().to_string(), nmse });
        }
        write_atomic(path, self.to_json().as_bytes())
            .map_err(|err| ModelError::Write { file: path.display().to_string(), err })
    }
}

pub use crate::io::write_atomic;

#[cfg(test)]
mod tests;
