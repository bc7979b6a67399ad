//! The native front end: command line, the winit window and `shot`. This is
//! the one module that touches windows and surfaces.

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use recna::controller::Behavior;
use recna::model::Model;
use recna::protocol::ProtocolConfig;
use recna::Arena;
use recna_viewer::app::{App, DriverKind};
use recna_viewer::offscreen::{write_png, Offscreen};
use recna_viewer::render::Renderer;
use recna_viewer::scene::build;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

const KEYS: &str = "Keys: T switch EE/TS (15-step pause), Space pause, S step, + / - steps per frame, R reset, \
P the paper's protocol (switch every 5,000 steps), D teacher drives / RECNA drives, Y rays, L trail, \
M state map, H heatmap of all units, Esc quit";

#[derive(Parser)]
#[command(name = "recna-viewer", version, about = "RECNA visualiser: arena, robot, rays, trail and live reservoir plots", after_help = KEYS)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    run: RunArgs,
}

#[derive(clap::Args, Clone)]
struct RunArgs {
    /// Trained model (from `recna fit`, `recna train` or `recna reproduce`; the
    /// default is the default pipeline's shipped model).
    #[arg(long, default_value = "assets/models/recna-600-dagger.json")]
    model: PathBuf,
    /// Arena the robot runs in.
    #[arg(long, default_value = "assets/arenas/e1.json")]
    arena: PathBuf,
    /// Arena the teachers are conditioned in (the training arena).
    #[arg(long, default_value = "assets/arenas/e1.json")]
    teacher_arena: PathBuf,
    /// Seed of the sensor noise and the teachers' conditioning.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Show the state map (the last 600 states on their first two principal
    /// components) in place of three unit traces.
    #[arg(long)]
    state_map: bool,
    /// Show the heatmap of all units over the last 300 steps in place of
    /// three unit traces.
    #[arg(long)]
    heatmap: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Render one frame offscreen to a PNG, deterministically.
    Shot {
        #[command(flatten)]
        run: RunArgs,
        /// Steps to run before the frame.
        #[arg(long, default_value_t = 0)]
        steps: u64,
        /// Behaviour selected from the start.
        #[arg(long, default_value = "ee")]
        behavior: Behavior,
        /// Switch the behaviour once at this step (shows a switch in the plots).
        #[arg(long)]
        switch_at: Option<u64>,
        /// Let the teacher drive instead of RECNA.
        #[arg(long)]
        teacher: bool,
        /// Image size, WIDTHxHEIGHT.
        #[arg(long, default_value = "960x540", value_parser = parse_size)]
        size: (u32, u32),
        #[arg(long)]
        out: PathBuf,
    },
    /// Time an offscreen 960x540 frame (render + readback) and the viewer's
    /// own CPU work per frame (10 steps, scene, tessellation).
    Bench {
        #[command(flatten)]
        run: RunArgs,
        #[arg(long, default_value_t = 60)]
        frames: u32,
    },
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s.split_once('x').ok_or_else(|| format!("`{s}` is not WIDTHxHEIGHT"))?;
    let p = |v: &str| {
        v.parse::<u32>()
            .ok()
            .filter(|&n| (16..=8192).contains(&n))
            .ok_or_else(|| format!("`{v}` is not a size in 16..=8192"))
    };
    Ok((p(w)?, p(h)?))
}

/// Loads the model and arenas and checks they fit together.
fn open(run: &RunArgs) -> Result<App> {
    let model = Model::load(&run.model)?;
    let arena = Arc::new(Arena::load(&run.arena)?);
    let teacher_arena = Arc::new(Arena::load(&run.teacher_arena)?);
    let mut app = App::new(model, arena, &teacher_arena, run.seed)?;
    app.show_state_map = run.state_map;
    app.show_heatmap = run.heatmap;
    Ok(app)
}

/// Runs `app` as `shot` asks (steps, switch, behaviour).
fn prepare_shot(app: &mut App, steps: u64, behavior: Behavior, switch_at: Option<u64>, teacher: bool) {
    app.reset_with(behavior);
    if teacher {
        app.set_driver(DriverKind::Teacher);
    }
    for t in 0..steps {
        if Some(t) == switch_at {
            app.switch_behavior();
        }
        app.step();
    }
}

fn shot(
    run: &RunArgs,
    steps: u64,
    behavior: Behavior,
    switch_at: Option<u64>,
    teacher: bool,
    size: (u32, u32),
    out: &Path,
) -> Result<()> {
    let mut app = open(run)?;
    prepare_shot(&mut app, steps, behavior, switch_at, teacher);
    let mut off = Offscreen::new()?;
    let pixels = off.render(&build(&app, size))?;
    write_png(out, size, &pixels)?;
    println!(
        "wrote {} ({}x{}, adapter {} / {:?})",
        out.display(),
        size.0,
        size.1,
        off.adapter.name,
        off.adapter.backend
    );
    Ok(())
}

fn bench(run: &RunArgs, frames: u32) -> Result<()> {
    use std::time::Instant;
    let mut app = open(run)?;
    app.steps_per_frame = 10;
    let size = (960, 540);
    for _ in 0..300 {
        app.step();
    }
    let t0 = Instant::now();
    let mut tris = 0;
    for _ in 0..frames * 4 {
        app.advance();
        let scene = build(&app, size);
        tris += recna_viewer::render::tessellate(&scene, false).len() / 3;
    }
    let cpu_ms = t0.elapsed().as_secs_f64() * 1e3 / f64::from(frames * 4);
    let mut off = Offscreen::new()?;
    let scene = build(&app, size);
    off.render(&scene)?;
    let t0 = Instant::now();
    for _ in 0..frames {
        off.render(&scene)?;
    }
    let gpu_ms = t0.elapsed().as_secs_f64() * 1e3 / f64::from(frames);
    println!("| viewer benchmark ({} units, {}) | ms a frame |", app.recna().reservoir().size(), off.adapter.name);
    println!("|---|---:|");
    println!(
        "| CPU work: 10 steps + scene + tessellation ({} triangles) | {cpu_ms:.2} |",
        tris / (frames as usize * 4)
    );
    println!("| offscreen 960x540 render + readback | {gpu_ms:.2} |");
    Ok(())
}

pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Some(Command::Shot { run, steps, behavior, switch_at, teacher, size, out }) => {
            shot(&run, steps, behavior, switch_at, teacher, size, &out)
        }
        Some(Command::Bench { run, frames }) => bench(&run, frames),
        None => window::run(&cli.run),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

mod window {
    use super::*;
    use winit::application::ApplicationHandler;
    use winit::event::{ElementState, KeyEvent, WindowEvent};
    use winit::event_loop::{ActiveEventLoop, EventLoop};
    use winit::keyboard::{Key, NamedKey};
    use winit::window::{Window, WindowId};

    struct Gpu {
        window: Arc<Window>,
        surface: wgpu::Surface<'static>,
        config: wgpu::SurfaceConfiguration,
        device: wgpu::Device,
        queue: wgpu::Queue,
        renderer: Renderer,
    }

    struct Viewer {
        app: App,
        gpu: Option<Gpu>,
        error: Option<anyhow::Error>,
    }

    fn init(event_loop: &ActiveEventLoop) -> Result<Gpu> {
        let attrs = Window::default_attributes()
            .with_title("RECNA viewer")
            .with_inner_size(winit::dpi::LogicalSize::new(1280.0, 720.0));
        let window = Arc::new(event_loop.create_window(attrs).context("creating the window")?);
        let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_with_display_handle(Box::new(
            event_loop.owned_display_handle(),
        )));
        let surface = instance.create_surface(window.clone()).context("creating the surface")?;
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            compatible_surface: Some(&surface),
            ..Default::default()
        }))
        .context("no graphics adapter for this window")?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor::default()))
            .context("opening the device")?;
        let size = window.inner_size();
        let mut config = surface
            .get_default_config(&adapter, size.width.max(1), size.height.max(1))
            .context("the surface is not supported by the adapter")?;
        config.present_mode = wgpu::PresentMode::AutoVsync;
        surface.configure(&device, &config);
        let renderer = Renderer::new(&device, &queue, config.format);
        Ok(Gpu { window, surface, config, device, queue, renderer })
    }

    impl Viewer {
        fn key(&mut self, key: &Key, event_loop: &ActiveEventLoop) {
            let app = &mut self.app;
            match key {
                Key::Named(NamedKey::Space) => app.paused = !app.paused,
                Key::Named(NamedKey::Escape) => event_loop.exit(),
                Key::Character(c) => match c.to_ascii_lowercase().as_str() {
                    "t" => app.switch_behavior(),
                    "s" => {
                        app.paused = true;
                        app.step();
                    }
                    "+" | "=" => app.steps_per_frame = (app.steps_per_frame * 2).min(4096),
                    "-" => app.steps_per_frame = (app.steps_per_frame / 2).max(1),
                    "r" => app.reset(),
                    "p" => {
                        let on = !app.protocol();
                        app.set_protocol(on);
                        if on {
                            app.reset();
                        }
                    }
                    "d" => app.set_driver(match app.driver() {
                        DriverKind::Recna => DriverKind::Teacher,
                        DriverKind::Teacher => DriverKind::Recna,
                    }),
                    "y" => app.show_rays = !app.show_rays,
                    "l" => app.show_trail = !app.show_trail,
                    "m" => {
                        app.show_state_map = !app.show_state_map;
                        app.state_map.clear();
                    }
                    "h" => {
                        app.show_heatmap = !app.show_heatmap;
                        app.heatmap.clear();
                    }
                    _ => {}
                },
                _ => {}
            }
        }

        fn draw(&mut self) -> Result<()> {
            let Some(gpu) = self.gpu.as_mut() else {
                return Ok(());
            };
            self.app.advance();
            let frame = match gpu.surface.get_current_texture() {
                wgpu::CurrentSurfaceTexture::Success(f) => f,
                wgpu::CurrentSurfaceTexture::Outdated
                | wgpu::CurrentSurfaceTexture::Suboptimal(_)
                | wgpu::CurrentSurfaceTexture::Lost => {
                    gpu.surface.configure(&gpu.device, &gpu.config);
                    gpu.window.request_redraw();
                    return Ok(());
                }
                wgpu::CurrentSurfaceTexture::Timeout | wgpu::CurrentSurfaceTexture::Occluded => {
                    gpu.window.request_redraw();
                    return Ok(());
                }
                wgpu::CurrentSurfaceTexture::Validation => {
                    anyhow::bail!("surface validation error")
                }
            };
            let view = frame.texture.create_view(&wgpu::TextureViewDescriptor::default());
            let scene = build(&self.app, (gpu.config.width, gpu.config.height));
            gpu.renderer.render(&gpu.device, &gpu.queue, &view, &scene)?;
            gpu.queue.present(frame);
            gpu.window.request_redraw();
            Ok(())
        }
    }

    impl ApplicationHandler for Viewer {
        fn resumed(&mut self, event_loop: &ActiveEventLoop) {
            if self.gpu.is_none() {
                match init(event_loop) {
                    Ok(g) => self.gpu = Some(g),
                    Err(e) => {
                        self.error = Some(e);
                        event_loop.exit();
                    }
                }
            }
        }

        fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
            match event {
                WindowEvent::CloseRequested => event_loop.exit(),
                WindowEvent::Resized(size) => {
                    if let Some(gpu) = self.gpu.as_mut() {
                        gpu.config.width = size.width.max(1);
                        gpu.config.height = size.height.max(1);
                        gpu.surface.configure(&gpu.device, &gpu.config);
                    }
                }
                WindowEvent::KeyboardInput {
                    event: KeyEvent { logical_key, state: ElementState::Pressed, .. },
                    ..
                } => self.key(&logical_key, event_loop),
                WindowEvent::RedrawRequested => {
                    if let Err(e) = self.draw() {
                        self.error = Some(e);
                        event_loop.exit();
                    }
                }
                _ => {}
            }
        }
    }

    pub fn run(args: &RunArgs) -> Result<()> {
        let app = open(args)?;
        println!("{KEYS}");
        println!("(the paper's protocol switches every {} steps)", ProtocolConfig::default().switch_every);
        let event_loop =
            EventLoop::new().context("no display to open a window on (use `recna-viewer shot` headless)")?;
        let mut viewer = Viewer { app, gpu: None, error: None };
        event_loop.run_app(&mut viewer).context("running the window")?;
        viewer.error.map_or(Ok(()), Err)
    }
}
