//! Training in the page: `recna train` on a recordings CSV, whole
//! ([`train_csv`]) or in shares over two Web Workers ([`train_begin`],
//! [`train_share`], [`train_end`]), with `recna train`'s bits either way.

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
    /// A training begun by [`train_begin`], waiting for the other shares.
    static PENDING: std::cell::RefCell<Option<Pending>> = const { std::cell::RefCell::new(None) };
}

/// A training's inputs, checked as `recna train` checks them.
struct Prepared {
    settings: TrainSettings,
    train: recna::training::TrainParams,
    data: recna::dataset::Dataset,
    warnings: Vec<String>,
    reservoir: recna::reservoir::Reservoir,
}

/// Share 0 of a training, waiting in this worker for the others.
struct Pending {
    name: String,
    prepared: Prepared,
    share: recna::training::PartialFit,
    /// The data's hash, computed while the other shares are harvested.
    data_hash: String,
    t0: f64,
}

fn prepare(csv: &str, name: &str, settings: &str) -> Result<Prepared, JsValue> {
    use recna::reservoir::{Reservoir, ReservoirParams};
    use recna::training::{data_warnings, TrainParams};
    console_error_panic_hook::set_once();
    let s: TrainSettings = serde_json::from_str(settings).map_err(|e| js_err(format!("training settings: {e}")))?;
    let params =
        ReservoirParams { size: s.units, seed: s.seed, behavior_scale: s.behavior_scale, ..ReservoirParams::default() };
    params.validate().map_err(js_err)?;
    if s.units > 2000 {
        return Err(js_err(format!("training settings: units = {}: the page trains at most 2,000 units", s.units)));
    }
    let train = TrainParams { ridge: s.ridge, ..TrainParams::default() };
    let data = recna::dataset::Dataset::from_csv(csv, name).map_err(js_err)?;
    if s.taught_behavior.is_none() && data.samples.iter().any(|x| x.behavior == 2) {
        return Err(js_err(format!("{name}: rows with behavior 2 need the taught behaviour's name")));
    }
    let warnings = data_warnings(&data, &train, s.units).iter().map(|w| format!("{name}: {w}")).collect();
    let reservoir = Reservoir::generate(params).map_err(js_err)?;
    Ok(Prepared { settings: s, train, data, warnings, reservoir })
}

/// Share `part` of `parts` of the harvest, reporting to `progress(done,
/// total)` (this share's samples).
fn share(
    p: &Prepared,
    part: usize,
    parts: usize,
    progress: js_sys::Function,
) -> Result<recna::training::PartialFit, JsValue> {
    use recna::training::TrainProgress;
    if parts == 0 || part >= parts {
        return Err(js_err(format!("training share {part} of {parts}: no such share")));
    }
    PROGRESS.with(|f| *f.borrow_mut() = Some(progress));
    let result = recna::training::partial_fit(&p.reservoir, &p.data, &p.train, part, parts, &|t| {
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
    name: &str,
    p: Prepared,
    data_hash: String,
    fit: Result<(recna::training::Readout, recna::training::FitReport), recna::training::PartialFitError>,
    seconds: f64,
) -> Result<String, JsValue> {
    let (readout, report) = fit.map_err(|e| js_err(format!("training on {name}: {e}")))?;
    let source = recna::model::TrainingSource { data_files: vec![name.into()], demo_arenas: Vec::new() };
    let model = Model::trained(p.reservoir, readout, &report, &p.train, source, seconds, data_hash)
        .with_taught_behavior(p.settings.taught_behavior.as_deref())
        .map_err(|e| js_err(format!("training settings: taught_behavior: {e}")))?;
    serde_json::to_string(&Trained { model: model.to_json(), warnings: p.warnings }).map_err(js_err)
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
    let p = prepare(csv, name, settings)?;
    let t0 = js_sys::Date::now();
    let part = share(&p, 0, 1, progress)?;
    let fit = recna::training::finish_fit(vec![part], &p.train);
    let seconds = (js_sys::Date::now() - t0) / 1000.0;
    let data_hash = p.data.hash_hex();
    finished(name, p, data_hash, fit, seconds)
}

/// [`train_csv`] over `parts` workers, in this one the first share: reads
/// and checks the data, draws the reservoir and harvests share 0 (the runs
/// of the state 0, `parts`, 2 `parts`, ...), then waits for the others'
/// [`train_share`] numbers, given to [`train_end`]. The fit is
/// [`train_csv`]'s, bit for bit.
#[wasm_bindgen]
pub fn train_begin(
    csv: &str,
    name: &str,
    settings: &str,
    parts: usize,
    progress: js_sys::Function,
) -> Result<(), JsValue> {
    let prepared = prepare(csv, name, settings)?;
    let t0 = js_sys::Date::now();
    let share = share(&prepared, 0, parts, progress)?;
    let data_hash = prepared.data.hash_hex();
    PENDING.with(|p| *p.borrow_mut() = Some(Pending { name: name.into(), prepared, share, data_hash, t0 }));
    Ok(())
}

/// Share `part` of `parts` of a training begun by [`train_begin`] in
/// another worker, as numbers for [`train_end`] (`PartialFit::to_f64s`).
#[wasm_bindgen]
pub fn train_share(
    csv: &str,
    name: &str,
    settings: &str,
    part: usize,
    parts: usize,
    progress: js_sys::Function,
) -> Result<Vec<f64>, JsValue> {
    let prepared = prepare(csv, name, settings)?;
    Ok(share(&prepared, part, parts, progress)?.to_f64s())
}

/// Finishes the training [`train_begin`] began, with the other workers'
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
    let fit = recna::training::finish_fit(parts, &pending.prepared.train);
    let seconds = (js_sys::Date::now() - pending.t0) / 1000.0;
    finished(&pending.name, pending.prepared, pending.data_hash, fit, seconds)
}
