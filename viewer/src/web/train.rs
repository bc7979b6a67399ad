//! Training in the page: `recna train` on a recordings CSV, whole
//! ([`train_csv`]) or in shares over two Web Workers, with `recna train`'s
//! bits either way. In shares, the two halves of the preparation run at
//! once: the first worker reads the CSV ([`train_read`]) while the second
//! draws the reservoir ([`train_draw`]); each hands the other what it made
//! (the samples as numbers, the scale factor), both harvest
//! ([`train_begin_scaled`], [`train_share_samples`]), and the first
//! finishes the fit ([`train_end`]).

use super::js_err;
use recna::model::Model;
use wasm_bindgen::prelude::*;

/// Settings of a training in the page: `recna train`'s flags of the same
/// names; every other setting is `recna train`'s default.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct TrainSettings {
    units: usize,
    seed: u64,
    ridge: f64,
    behavior_scale: f64,
    /// `--taught-behavior`: the third behaviour's name, if the data has one.
    #[serde(default)]
    taught_behavior: Option<String>,
}

/// What [`train_csv`] returns.
#[derive(serde::Serialize)]
struct Trained {
    /// The model file's JSON text.
    model: String,
    /// The fit's doubts about the data (as `recna train` prints them).
    warnings: Vec<String>,
}

thread_local! {
    /// The caller's progress function while a training runs (on wasm the
    /// harvest runs on this one thread).
    static PROGRESS: std::cell::RefCell<Option<js_sys::Function>> = const { std::cell::RefCell::new(None) };
    /// A training begun by [`train_begin_scaled`], waiting for the other shares.
    static PENDING: std::cell::RefCell<Option<Pending>> = const { std::cell::RefCell::new(None) };
    /// The data [`train_read`] read, waiting for [`train_begin_scaled`].
    static READ: std::cell::RefCell<Option<Read>> = const { std::cell::RefCell::new(None) };
    /// The reservoir [`train_draw`] drew, waiting for [`train_share_samples`].
    static DRAWN: std::cell::RefCell<Option<Drawn>> = const { std::cell::RefCell::new(None) };
}

/// A training's settings and data, checked as `recna train` checks them.
struct Read {
    name: String,
    settings: TrainSettings,
    params: recna::reservoir::ReservoirParams,
    train: recna::training::TrainParams,
    data: recna::dataset::Dataset,
    warnings: Vec<String>,
}

/// A training's settings and its reservoir, for a share of the harvest.
struct Drawn {
    train: recna::training::TrainParams,
    reservoir: recna::reservoir::Reservoir,
}

/// A training's inputs: its data and its reservoir.
struct Prepared {
    read: Read,
    reservoir: recna::reservoir::Reservoir,
}

/// Share 0 of a training, waiting in this worker for the others.
struct Pending {
    prepared: Prepared,
    share: recna::training::PartialFit,
    /// The data's hash, computed while the other shares are harvested.
    data_hash: String,
    t0: f64,
}

/// The settings' JSON, checked, as reservoir and training parameters.
fn parse_settings(
    settings: &str,
) -> Result<(TrainSettings, recna::reservoir::ReservoirParams, recna::training::TrainParams), JsValue> {
    use recna::reservoir::ReservoirParams;
    use recna::training::TrainParams;
    console_error_panic_hook::set_once();
    let s: TrainSettings = serde_json::from_str(settings).map_err(|e| js_err(format!("training settings: {e}")))?;
    let params =
        ReservoirParams { size: s.units, seed: s.seed, behavior_scale: s.behavior_scale, ..ReservoirParams::default() };
    params.validate().map_err(js_err)?;
    if s.units > 2000 {
        return Err(js_err(format!("training settings: units = {}: the page trains at most 2,000 units", s.units)));
    }
    let train = TrainParams { ridge: s.ridge, ..TrainParams::default() };
    Ok((s, params, train))
}

/// Reads and checks the settings and the data.
fn read(csv: &str, name: &str, settings: &str) -> Result<Read, JsValue> {
    use recna::training::data_warnings;
    let (settings, params, train) = parse_settings(settings)?;
    let data = recna::dataset::Dataset::from_csv(csv, name).map_err(js_err)?;
    if settings.taught_behavior.is_none() && data.samples.iter().any(|x| x.behavior == 2) {
        return Err(js_err(format!("{name}: rows with behavior 2 need the taught behaviour's name")));
    }
    let warnings = data_warnings(&data, &train, settings.units).iter().map(|w| format!("{name}: {w}")).collect();
    Ok(Read { name: name.into(), settings, params, train, data, warnings })
}

/// Share `part` of `parts` of the harvest, reporting to `progress(done,
/// total)` (this share's samples).
fn share(
    reservoir: &recna::reservoir::Reservoir,
    data: &recna::dataset::Dataset,
    train: &recna::training::TrainParams,
    part: usize,
    parts: usize,
    progress: js_sys::Function,
) -> Result<recna::training::PartialFit, JsValue> {
    use recna::training::TrainProgress;
    if parts == 0 || part >= parts {
        return Err(js_err(format!("training share {part} of {parts}: no such share")));
    }
    PROGRESS.with(|f| *f.borrow_mut() = Some(progress));
    let result = recna::training::partial_fit(reservoir, data, train, part, parts, &|t| {
        if let TrainProgress::Harvest { done, total } = t {
            PROGRESS.with(|f| {
                if let Some(f) = f.borrow().as_ref() {
                    let _ = f.call2(&JsValue::NULL, &JsValue::from(done as f64), &JsValue::from(total as f64));
                }
            });
        }
    });
    PROGRESS.with(|f| *f.borrow_mut() = None);
    result.map_err(js_err)
}

/// The model file of a finished fit, with the page's result JSON.
fn finished(
    p: Prepared,
    data_hash: String,
    fit: Result<(recna::training::Readout, recna::training::FitReport), recna::training::PartialFitError>,
    seconds: f64,
) -> Result<String, JsValue> {
    let Prepared { read, reservoir } = p;
    let name = read.name;
    let (readout, report) = fit.map_err(|e| js_err(format!("training on {name}: {e}")))?;
    let source = recna::model::TrainingSource { data_files: vec![name], demo_arenas: Vec::new() };
    let model = Model::trained(reservoir, readout, &report, &read.train, source, seconds, data_hash)
        .with_taught_behavior(read.settings.taught_behavior.as_deref())
        .map_err(|e| js_err(format!("training settings: taught_behavior: {e}")))?;
    serde_json::to_string(&Trained { model: model.to_json(), warnings: read.warnings }).map_err(js_err)
}

/// Trains a model on the text of a `recna collect` CSV (`name` is the
/// file's, for messages and the model's `training.data_files`) as `recna
/// train --data NAME --reservoir UNITS --seed SEED --ridge R
/// --behavior-scale B` does: the same reservoir checksum and readout bits.
/// `settings` is `{"units", "seed", "ridge", "behavior_scale"}` as JSON;
/// `progress(done, total)` is called as the harvest goes on. Runs to the end,
/// so the page calls it from a Web Worker (`worker.js`). Returns
/// `{"model": "<model JSON>", "warnings": [...]}` as JSON.
#[wasm_bindgen]
pub fn train_csv(csv: &str, name: &str, settings: &str, progress: js_sys::Function) -> Result<String, JsValue> {
    let read = read(csv, name, settings)?;
    let reservoir = recna::reservoir::Reservoir::generate(read.params).map_err(js_err)?;
    let p = Prepared { read, reservoir };
    let t0 = js_sys::Date::now();
    let part = share(&p.reservoir, &p.read.data, &p.read.train, 0, 1, progress)?;
    let fit = recna::training::finish_fit(vec![part], &p.read.train);
    let seconds = (js_sys::Date::now() - t0) / 1000.0;
    let data_hash = p.read.data.hash_hex();
    finished(p, data_hash, fit, seconds)
}

/// [`train_csv`] over `parts` workers, in this one share 0, first half:
/// reads and checks `settings` and the CSV, keeps them for
/// [`train_begin_scaled`], and returns the samples as numbers for the other
/// workers' [`train_share_samples`] (`Dataset::to_numbers`).
#[wasm_bindgen]
pub fn train_read(csv: &str, name: &str, settings: &str) -> Result<Vec<f64>, JsValue> {
    let read = read(csv, name, settings)?;
    let numbers = read.data.to_numbers();
    READ.with(|r| *r.borrow_mut() = Some(read));
    Ok(numbers)
}

/// The reservoir of `settings`, drawn and scaled (W's spectral radius
/// found) in this worker and kept for [`train_share_samples`]; returns its
/// scale factor, for [`train_begin_scaled`] in the worker that reads the data.
#[wasm_bindgen]
pub fn train_draw(settings: &str) -> Result<f64, JsValue> {
    let (_, params, train) = parse_settings(settings)?;
    let reservoir = recna::reservoir::Reservoir::generate(params).map_err(js_err)?;
    let scale = reservoir.scale_factor;
    DRAWN.with(|d| *d.borrow_mut() = Some(Drawn { train, reservoir }));
    Ok(scale)
}

/// Share 0 of the training [`train_read`] read, second half: the reservoir
/// from its parameters and `scale` (the factor [`train_draw`] found: the
/// same W bit for bit, without searching its spectral radius again), then
/// the harvest of share 0 (the runs of the state 0, `parts`, 2 `parts`,
/// ...), reporting to `progress(done, total)`; then waits for the other
/// shares, given to [`train_end`]. The fit is [`train_csv`]'s, bit for bit.
#[wasm_bindgen]
pub fn train_begin_scaled(scale: f64, parts: usize, progress: js_sys::Function) -> Result<(), JsValue> {
    let Some(read) = READ.with(|r| r.borrow_mut().take()) else {
        return Err(js_err("no training data was read in this worker"));
    };
    let reservoir = recna::reservoir::Reservoir::with_scale(read.params, scale).map_err(js_err)?;
    let t0 = js_sys::Date::now();
    let share = share(&reservoir, &read.data, &read.train, 0, parts, progress)?;
    let data_hash = read.data.hash_hex();
    let prepared = Prepared { read, reservoir };
    PENDING.with(|p| *p.borrow_mut() = Some(Pending { prepared, share, data_hash, t0 }));
    Ok(())
}

/// Share `part` of `parts` of a training, on the reservoir [`train_draw`]
/// drew in this worker and the samples [`train_read`] returned in another,
/// as numbers for [`train_end`] (`PartialFit::to_f64s`).
#[wasm_bindgen]
pub fn train_share_samples(
    samples: &[f64],
    part: usize,
    parts: usize,
    progress: js_sys::Function,
) -> Result<Vec<f64>, JsValue> {
    let Some(drawn) = DRAWN.with(|d| d.borrow_mut().take()) else {
        return Err(js_err("no reservoir was drawn in this worker"));
    };
    let data = recna::dataset::Dataset::from_numbers(samples).map_err(|e| js_err(format!("training samples: {e}")))?;
    Ok(share(&drawn.reservoir, &data, &drawn.train, part, parts, progress)?.to_f64s())
}

/// Finishes the training [`train_begin_scaled`] began, with the other workers'
/// shares (their numbers one after another, `lengths` giving each one's
/// count); returns [`train_csv`]'s JSON.
#[wasm_bindgen]
pub fn train_end(shares: &[f64], lengths: &[usize]) -> Result<String, JsValue> {
    let Some(pending) = PENDING.with(|p| p.borrow_mut().take()) else {
        return Err(js_err("no training is waiting for its shares in this worker"));
    };
    let mut parts = vec![pending.share];
    let mut rest = shares;
    for &n in lengths {
        if n > rest.len() {
            return Err(js_err(format!("training shares: {n} numbers given as a share, {} left", rest.len())));
        }
        let (numbers, tail) = rest.split_at(n);
        parts.push(recna::training::PartialFit::from_f64s(numbers).map_err(js_err)?);
        rest = tail;
    }
    if !rest.is_empty() {
        return Err(js_err(format!("training shares: {} numbers left over", rest.len())));
    }
    let fit = recna::training::finish_fit(parts, &pending.prepared.read.train);
    let seconds = (js_sys::Date::now() - pending.t0) / 1000.0;
    finished(pending.prepared, pending.data_hash, fit, seconds)
}
