//! RECNA's visualiser: the arena, robot, sensor rays and trail, live plots
//! of reservoir states, outputs and the behaviour input. The simulation is
//! the core's; this crate turns its state into a scene of primitives
//! (`scene`, GPU-free) and draws scenes with wgpu (`render`, `text`) into a
//! window, a canvas or an offscreen texture (`offscreen`).

pub mod app;
pub mod heatmap;
pub mod images;
pub mod render;
pub mod scene;
pub mod state_map;
pub mod text;

#[cfg(not(target_arch = "wasm32"))]
pub mod offscreen;

pub use app::App;
pub use scene::{build, Scene};

#[cfg(target_arch = "wasm32")]
pub mod web;
