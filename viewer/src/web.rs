//! The web entry: one `#[wasm_bindgen]` handle the page drives. The page
//! owns the DOM and the controls; this owns the simulation, the GPU surface
//! on the canvas and the renderer.

use crate::app::{conditioned_teachers, App, DriverKind};
use crate::render::Renderer;
use crate::scene::build;
use recna::controller::TeacherPair;
use recna::geometry::Vec2;
use recna::model::Model;
use recna::Arena;
use std::sync::Arc;
use wasm_bindgen::prelude::*;

// The exports the page's Web Workers call (training and conditioning): in
// the default (WebGPU) module, which the workers load, not in the WebGL2 one.
#[cfg(feature = "workers")]
mod train;

fn js_err(e: impl std::fmt::Display) -> JsValue {
    JsValue::from_str(&e.to_string())
}

/// RECNA running on a canvas.
#[wasm_bindgen]
pub struct WebHandle {
    app: App,
    surface: wgpu::Surface<'static>,
    config: wgpu::SurfaceConfiguration,
    device: wgpu::Device,
    queue: wgpu::Queue,
    renderer: Renderer,
    backend: String,
    /// The teachers, conditioned once at the start (seconds of work) and
    /// kept across model and arena changes.
    teachers: TeacherPair,
    seed: u64,
}

/// Starts RECNA on `canvas` with the given model and arenas (JSON text).
/// `backend` is "webgpu", "webgl" or "auto" (WebGPU where offered, else WebGL2).
#[wasm_bindgen]
pub async fn start(
    canvas: web_sys::HtmlCanvasElement,
    backend: String,
    model_json: String,
    arena_json: String,
    teacher_arena_json: String,
    seed: u32,
) -> Result<WebHandle, JsValue> {
    console_error_panic_hook::set_once();
    let model = Model::from_json(&model_json, "model").map_err(js_err)?;
    let arena = Arc::new(Arena::from_json(&arena_json, "arena").map_err(js_err)?);
    let teacher_arena = Arc::new(Arena::from_json(&teacher_arena_json, "teacher arena").map_err(js_err)?);
    let teachers = conditioned_teachers(&teacher_arena, u64::from(seed)).map_err(js_err)?;
    let app = App::with_teachers(model, arena, teachers.clone(), u64::from(seed)).map_err(js_err)?;
    let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
    desc.backends = match backend.as_str() {
        "webgpu" => wgpu::Backends::BROWSER_WEBGPU,
        "webgl" => wgpu::Backends::GL,
        _ => wgpu::Backends::BROWSER_WEBGPU | wgpu::Backends::GL,
    };
    let instance = wgpu::util::new_instance_with_webgpu_detection(desc).await;
    let (w, h) = (canvas.width().max(1), canvas.height().max(1));
    let surface = instance
        .create_surface(wgpu::SurfaceTarget::Canvas(canvas))
        .map_err(|e| js_err(format!("cannot draw on the canvas: {e}")))?;
    let adapter = instance
        .request_adapter(&wgpu::RequestAdapterOptions { compatible_surface: Some(&surface), ..Default::default() })
        .await
        .map_err(|e| js_err(format!("no {backend} adapter: {e}")))?;
    let info = adapter.get_info();
    let limits = wgpu::Limits::downlevel_webgl2_defaults().using_resolution(adapter.limits());
    let (device, queue) = adapter
        .request_device(&wgpu::DeviceDescriptor { required_limits: limits, ..Default::default() })
        .await
        .map_err(|e| js_err(format!("cannot open the {:?} device: {e}", info.backend)))?;
    let config = surface
        .get_default_config(&adapter, w, h)
        .ok_or_else(|| js_err("the canvas surface is not supported by the adapter"))?;
    surface.configure(&device, &config);
    let renderer = Renderer::new(&device, &queue, config.format);
    let backend = format!("{:?}", info.backend).to_lowercase();
    Ok(WebHandle { app, surface, config, device, queue, renderer, backend, teachers, seed: u64::from(seed) })
}

#[wasm_bindgen]
impl WebHandle {
    /// Advances `frames` frames' worth of steps (unless paused) and draws
    /// once. The page passes 1, or, while it draws less often to leave the
    /// cores to its workers, the frames it skipped, so the run keeps its pace.
    pub fn frame(&mut self, frames: u32) -> Result<(), JsValue> {
        for _ in 0..frames {
            self.app.advance();
        }
        self.draw()
    }

    /// Draws the current state.
    pub fn draw(&mut self) -> Result<(), JsValue> {
        let frame = match self.surface.get_current_texture() {
            wgpu::CurrentSurfaceTexture::Success(f) => f,
            wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => return Ok(()),
            _ => {
                self.surface.configure(&self.device, &self.config);
                return Ok(());
            }
        };
        let view = frame.texture.create_view(&wgpu::TextureViewDescriptor::default());
        let scene = build(&self.app, (self.config.width, self.config.height));
        self.renderer.render(&self.device, &self.queue, &view, &scene).map_err(js_err)?;
        self.queue.present(frame);
        Ok(())
    }

    /// Runs `n` steps without drawing (for speed runs and hash checks).
    pub fn run_steps(&mut self, n: u32) {
        for _ in 0..n {
            self.app.step();
        }
    }

    pub fn toggle_behavior(&mut self) {
        self.app.switch_behavior();
    }

    /// Selects behaviour `index` (0 EE, 1 TS, 2 the taught one, which must
    /// exist: the model's or one added by [`WebHandle::add_behavior`]).
    pub fn set_behavior(&mut self, index: usize) -> Result<(), JsValue> {
        use recna::controller::Behavior;
        match Behavior::from_index(index) {
            Some(Behavior::Taught) if !self.app.has_taught_behavior() => {
                Err(js_err("there is no third behaviour: add one by name first"))
            }
            Some(b) => {
                self.app.set_behavior(b);
                Ok(())
            }
            None => Err(js_err(format!("behaviour {index}: there are at most three (0 EE, 1 TS, 2 taught)"))),
        }
    }

    /// Names the third behaviour, taught by demonstration (input −1), so it
    /// can be selected, demonstrated and trained; the model's own third
    /// behaviour, if it has one, is renamed. The name is checked as the
    /// model file checks it.
    pub fn add_behavior(&mut self, name: &str) -> Result<(), JsValue> {
        recna::model::check_behavior_name(name).map_err(js_err)?;
        self.app.taught_name = Some(name.to_string());
        Ok(())
    }

    /// The behaviours' names by index, as JSON: `["EE", "TS"]` or with the
    /// taught one's third.
    pub fn behaviors(&self) -> String {
        use recna::controller::Behavior;
        let mut names = vec![Behavior::Ee.label().to_string(), Behavior::Ts.label().to_string()];
        names.extend(self.app.taught_name.clone());
        serde_json::to_string(&names).unwrap_or_default()
    }

    pub fn set_paused(&mut self, paused: bool) {
        self.app.paused = paused;
    }

    pub fn step_once(&mut self) {
        self.app.step();
    }

    pub fn set_steps_per_frame(&mut self, n: u32) {
        self.app.steps_per_frame = n.clamp(1, 100_000) as usize;
    }

    pub fn reset(&mut self) {
        self.app.reset();
    }

    /// Turns the paper's protocol (a switch every 5,000 steps) on or off
    /// and restarts the run.
    pub fn set_protocol(&mut self, on: bool) {
        self.app.set_protocol(on);
        self.app.reset();
    }

    /// Lets the teachers drive (RECNA runs beside them) or RECNA.
    pub fn set_teacher_drives(&mut self, on: bool) {
        self.app.set_driver(if on { DriverKind::Teacher } else { DriverKind::Recna });
    }

    /// Lets a person drive (the page's arrow keys set the turn with
    /// [`WebHandle::set_person_turn`]) or gives the robot back.
    pub fn set_person_drives(&mut self, on: bool) {
        self.app.person = on;
        self.app.person_turn_deg = 0.0;
        self.app.person_aim = None;
    }

    /// The person points at (`x`, `y`), arena units (the mouse or a finger
    /// held down on the canvas): each step turns toward it, up to 15°.
    pub fn set_person_aim(&mut self, x: f64, y: f64) {
        self.app.person_aim = (x.is_finite() && y.is_finite()).then(|| Vec2::new(x, y));
    }

    /// The pointer is lifted: the keyboard's turn (none while no key is held)
    /// steers again.
    pub fn clear_person_aim(&mut self) {
        self.app.person_aim = None;
    }

    /// The person's turn, degrees, left positive (clamped to ±15° by the robot).
    pub fn set_person_turn(&mut self, deg: f64) {
        self.app.person_turn_deg = if deg.is_finite() { deg } else { 0.0 };
    }

    /// Starts recording a demonstration of whoever drives (a recording in
    /// progress is finished first).
    pub fn start_recording(&mut self) {
        self.app.start_recording();
    }

    /// Finishes the recording in progress.
    pub fn stop_recording(&mut self) {
        self.app.stop_recording();
    }

    /// Replaces the teachers with a pair from [`condition_teachers`] (they
    /// label, and drive when asked, from the restarted run on).
    pub fn set_teachers(&mut self, pair_json: &str) -> Result<(), JsValue> {
        use recna::teacher::{Drive, N_FEATURES};
        let pair: ConditionedPair =
            serde_json::from_str(pair_json).map_err(|e| js_err(format!("conditioned teachers: {e}")))?;
        for (t, drive, name) in [(&pair.ee, Drive::Explore, "ee"), (&pair.ts, Drive::SeekTargets, "ts")] {
            if t.drive != drive || t.aversive.len() != N_FEATURES || t.appetitive.len() != N_FEATURES {
                return Err(js_err(format!(
                    "conditioned teachers: `{name}` is not a {drive:?} teacher with {N_FEATURES} weights of each kind"
                )));
            }
        }
        self.teachers = TeacherPair { ee: pair.ee.frozen(), ts: pair.ts.frozen() };
        self.load(String::new(), String::new())
    }

    /// Where the arena is drawn on the canvas, as JSON: `{"lo": [x, y],
    /// "hi": [x, y]}` (arena units) shown in `{"x", "y", "w", "h"}` (canvas
    /// pixels, y down), so the page maps its pointer to the arena.
    pub fn arena_view(&self) -> String {
        let ((lo, hi), v) = crate::scene::arena_layout(&self.app.arena, (self.config.width, self.config.height));
        serde_json::json!({ "lo": lo, "hi": hi, "viewport": { "x": v.x, "y": v.y, "w": v.w, "h": v.h } }).to_string()
    }

    /// The rays from the current pose, as JSON: `[[x0, y0, x1, y1, hit],
    /// ...]`, noiseless, `hit` being "Nothing", "Obstacle" or "Target".
    pub fn rays(&self) -> String {
        let rays: Vec<_> =
            self.app.rays().iter().map(|(a, b, hit)| serde_json::json!([a.x, a.y, b.x, b.y, hit])).collect();
        serde_json::Value::Array(rays).to_string()
    }

    /// The current model as a model file (the JSON `recna train` writes).
    pub fn model_json(&self) -> String {
        self.app.model().to_json()
    }

    /// Runs the paper's protocol (20,000 steps, a switch every 5,000) with
    /// the current model in the current arena, from the start pose with the
    /// page's seed, at full speed and without drawing, and returns its
    /// summary as JSON: the `summary.json` that `recna eval --model M --arena
    /// A --seed S` writes for the same run (the same trajectory hash).
    /// The run on screen is not touched.
    pub fn evaluate_protocol(&self) -> Result<String, JsValue> {
        use recna::protocol::{evaluate, ProtocolConfig};
        let world = recna::World::new(self.app.arena.clone(), Default::default(), self.seed).map_err(js_err)?;
        let model = self.app.model();
        let run = evaluate(
            world,
            recna::recna::Recna::new(model.reservoir.clone(), &model.readout),
            &ProtocolConfig::default(),
            self.seed,
        );
        serde_json::to_string(&run.summary).map_err(js_err)
    }

    /// Adds the rows of a `recna collect` CSV (an uploaded file) as a
    /// recording; `name` is the file's, for the error message.
    pub fn add_recording_csv(&mut self, csv: &str, name: &str) -> Result<(), JsValue> {
        let data = recna::dataset::Dataset::from_csv(csv, name).map_err(js_err)?;
        if data.samples.is_empty() {
            return Err(JsValue::from_str(&format!("{name}: no rows")));
        }
        let captures = data.samples.iter().filter(|s| s.captured).count() as u64;
        let collisions = data.samples.iter().filter(|s| s.collided).count() as u64;
        self.app.recordings.push(crate::app::Recording { source: "file", samples: data.samples, captures, collisions });
        Ok(())
    }

    /// Removes finished recording `i` (nothing if there is none).
    pub fn remove_recording(&mut self, i: usize) {
        if i < self.app.recordings.len() {
            self.app.recordings.remove(i);
        }
    }

    /// The finished recordings as JSON: source, behaviour, steps, captures,
    /// collisions of each, and whether one is in progress.
    pub fn recordings(&self) -> String {
        let list: Vec<_> = self
            .app
            .recordings
            .iter()
            .map(|r| {
                serde_json::json!({
                    "source": r.source,
                    "behavior": r.behavior(),
                    "steps": r.samples.len(),
                    "captures": r.captures,
                    "collisions": r.collisions,
                })
            })
            .collect();
        let recording = self.app.recording.as_ref().map(|r| r.samples.len());
        serde_json::json!({ "recordings": list, "recording": recording }).to_string()
    }

    /// All finished recordings as one `recna collect` CSV (what `recna
    /// train --data` reads).
    pub fn recordings_csv(&self) -> String {
        crate::app::recordings_csv(&self.app.recordings)
    }

    /// Shows the state map (the reservoir's last 600 states on their first
    /// two principal components) in place of three unit traces.
    pub fn set_state_map(&mut self, on: bool) {
        self.app.show_state_map = on;
        if !on {
            self.app.state_map.clear();
        }
    }

    /// Shows the heatmap (all units over the last 300 steps) in place of
    /// three unit traces.
    pub fn set_heatmap(&mut self, on: bool) {
        self.app.show_heatmap = on;
        if !on {
            self.app.heatmap.clear();
        }
    }

    pub fn set_rays(&mut self, on: bool) {
        self.app.show_rays = on;
    }

    pub fn set_trail(&mut self, on: bool) {
        self.app.show_trail = on;
    }

    /// Replaces the model and/or arena (JSON text; empty keeps the current
    /// one) and restarts the run.
    pub fn load(&mut self, model_json: String, arena_json: String) -> Result<(), JsValue> {
        let model = if model_json.is_empty() {
            self.app.model().clone()
        } else {
            Model::from_json(&model_json, "model").map_err(js_err)?
        };
        let arena = if arena_json.is_empty() {
            self.app.arena.clone()
        } else {
            Arc::new(Arena::from_json(&arena_json, "arena").map_err(js_err)?)
        };
        let mut app = App::with_teachers(model, arena, self.teachers.clone(), self.seed).map_err(js_err)?;
        app.steps_per_frame = self.app.steps_per_frame;
        app.show_rays = self.app.show_rays;
        app.show_trail = self.app.show_trail;
        app.show_state_map = self.app.show_state_map;
        app.show_heatmap = self.app.show_heatmap;
        app.paused = self.app.paused;
        app.set_protocol(self.app.protocol());
        app.set_driver(self.app.driver());
        app.person = self.app.person;
        app.person_turn_deg = self.app.person_turn_deg;
        // A behaviour added by name stays, unless the new model names its own.
        if app.taught_name.is_none() {
            app.taught_name = self.app.taught_name.clone();
        }
        // Recordings outlive a change of model or arena.
        self.app.stop_recording();
        app.recordings = std::mem::take(&mut self.app.recordings);
        self.app = app;
        Ok(())
    }

    /// The counters as JSON (see [`Stats`]).
    pub fn stats(&self) -> String {
        let w = self.app.world();
        let stats = Stats {
            step: self.app.steps(),
            behavior: self.app.behavior().label(),
            behavior_index: self.app.behavior().index(),
            behavior_name: self.app.behavior_name(self.app.behavior()),
            captures: w.captures(),
            collisions: w.collisions(),
            paused: self.app.paused,
            units: self.app.recna().reservoir().size(),
            arena: &self.app.arena.name,
            backend: &self.backend,
            trajectory_hash: self.app.trajectory_hash(),
            holding: self.app.holding(),
            driver: match (self.app.person, self.app.driver()) {
                (true, _) => "person",
                (false, DriverKind::Recna) => "recna",
                (false, DriverKind::Teacher) => "teacher",
            },
            steps_per_frame: self.app.steps_per_frame,
        };
        serde_json::to_string(&stats).unwrap_or_default()
    }
}

/// A procedural arena (`recna arena --seed SEED` with the default size) as
/// the JSON text that command writes, without its final newline.
#[wasm_bindgen]
pub fn random_arena_json(seed: u64) -> Result<String, JsValue> {
    let g = recna::arena::generate::generate_json(seed, &Default::default()).map_err(js_err)?;
    Ok(g.json)
}

/// The conditioned pair as [`condition_teachers`] returns it and
/// [`WebHandle::set_teachers`] takes it.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct ConditionedPair {
    ee: recna::teacher::Teacher,
    ts: recna::teacher::Teacher,
    /// Collisions and captures (target touches, for EE) per 1,000
    /// conditioning steps: `recna collect --curves`' file.
    curves: Curves,
}

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Curves {
    ee: recna::collect::Curve,
    ts: recna::collect::Curve,
}

/// `recna train`'s defaults of the settings the page offers, as JSON
/// (`{"units", "seed", "ridge", "behavior_scale"}`).
#[wasm_bindgen]
pub fn train_defaults() -> String {
    let (r, t) = (recna::reservoir::ReservoirParams::default(), recna::training::TrainParams::default());
    serde_json::json!({ "units": r.size, "seed": r.seed, "ridge": t.ridge, "behavior_scale": r.behavior_scale })
        .to_string()
}

/// Conditions both teachers from naive in the arena (JSON text) as `recna
/// collect --arena A --seed SEED` does (the same learning curves, bit for
/// bit), calling `progress(done, total)` every 1,000 of the two teachers'
/// conditioning steps; returns the pair and its curves as JSON for
/// [`WebHandle::set_teachers`]. Runs to the end, so the page calls it from a
/// Web Worker.
#[cfg(feature = "workers")]
#[wasm_bindgen]
pub fn condition_teachers(arena_json: &str, seed: u32, progress: js_sys::Function) -> Result<String, JsValue> {
    use recna::collect::{condition_with_progress, CollectConfig};
    use recna::teacher::Drive;
    console_error_panic_hook::set_once();
    let arena = Arc::new(Arena::from_json(arena_json, "arena").map_err(js_err)?);
    let cfg = CollectConfig { seed: u64::from(seed), ..Default::default() };
    let total = (2 * cfg.conditioning_steps) as f64;
    let tell = |offset: usize| {
        let progress = &progress;
        move |done: usize| {
            let _ = progress.call2(&JsValue::NULL, &JsValue::from((offset + done) as f64), &JsValue::from(total));
        }
    };
    let (ee, ee_curve) = condition_with_progress(&arena, Drive::Explore, &cfg, &mut tell(0)).map_err(js_err)?;
    let (ts, ts_curve) =
        condition_with_progress(&arena, Drive::SeekTargets, &cfg, &mut tell(cfg.conditioning_steps)).map_err(js_err)?;
    let pair = ConditionedPair { ee, ts, curves: Curves { ee: ee_curve, ts: ts_curve } };
    serde_json::to_string(&pair).map_err(js_err)
}

/// What the page reads of a run (`WebHandle::stats`).
#[derive(serde::Serialize)]
struct Stats<'a> {
    step: u64,
    behavior: &'static str,
    behavior_index: usize,
    behavior_name: String,
    captures: u64,
    collisions: u64,
    paused: bool,
    units: usize,
    arena: &'a str,
    backend: &'a str,
    trajectory_hash: String,
    holding: bool,
    driver: &'static str,
    steps_per_frame: usize,
}
