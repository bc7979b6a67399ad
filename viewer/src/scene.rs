//! The scene: what a frame shows, as a list of primitives (discs, segments,
//! polylines, rectangles) and text labels. Arena primitives are in arena
//! units and mapped into the arena viewport by the renderer; overlay
//! primitives (plots, panels) are in pixels. Building a scene needs no GPU,
//! so it is tested directly.

use crate::app::{App, DriverKind, PlotSample};
use recna::arena::TargetShape;
use recna::controller::Behavior;
use recna::robot::Hit;

/// An sRGB colour with alpha.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgba(pub [u8; 4]);

pub const BACKGROUND: Rgba = Rgba([245, 245, 240, 255]);
pub const FLOOR: Rgba = Rgba([255, 255, 255, 255]);
pub const OBSTACLE: Rgba = Rgba([40, 70, 200, 255]);
pub const TARGET: Rgba = Rgba([235, 200, 0, 255]);
pub const ROBOT: Rgba = Rgba([200, 30, 40, 255]);
pub const EE_TRAIL: Rgba = Rgba([30, 30, 30, 255]);
pub const TS_TRAIL: Rgba = Rgba([230, 120, 0, 255]);
pub const TAUGHT_TRAIL: Rgba = Rgba([140, 60, 200, 255]);
pub const RAY_NOTHING: Rgba = Rgba([170, 170, 170, 140]);
pub const RAY_OBSTACLE: Rgba = Rgba([90, 120, 230, 160]);
pub const RAY_TARGET: Rgba = Rgba([220, 170, 0, 220]);
pub const PANEL: Rgba = Rgba([255, 255, 255, 255]);
pub const SWITCH_LINE: Rgba = Rgba([150, 150, 150, 255]);
pub const TEXT: Rgba = Rgba([20, 20, 20, 255]);
pub const PROBE_COLOURS: [Rgba; 6] = [
    Rgba([31, 119, 180, 255]),
    Rgba([214, 39, 40, 255]),
    Rgba([44, 160, 44, 255]),
    Rgba([148, 103, 189, 255]),
    Rgba([140, 86, 75, 255]),
    Rgba([23, 190, 207, 255]),
];

/// A drawable shape.
#[derive(Clone, Debug, PartialEq)]
pub enum Primitive {
    Disc {
        center: [f32; 2],
        radius: f32,
        colour: Rgba,
    },
    Segment {
        a: [f32; 2],
        b: [f32; 2],
        width: f32,
        colour: Rgba,
    },
    Polyline {
        points: Vec<[f32; 2]>,
        width: f32,
        colour: Rgba,
    },
    Rect {
        min: [f32; 2],
        max: [f32; 2],
        colour: Rgba,
    },
    /// A filled convex or star-shaped polygon (fan from the first vertex).
    Polygon {
        points: Vec<[f32; 2]>,
        colour: Rgba,
    },
}

/// An RGBA image (sRGB, row-major, `width` × `height`) stretched over a
/// pixel rectangle, drawn over the overlay primitives and under the labels.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    pub min: [f32; 2],
    pub max: [f32; 2],
    pub width: u32,
    pub height: u32,
    pub rgba: Vec<u8>,
}

/// Text at a pixel position (top-left), in pixels.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    pub text: String,
    pub x: f32,
    pub y: f32,
    pub size: f32,
    pub colour: Rgba,
}

/// A pixel rectangle: x, y (top-left), width, height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelRect {
    pub x: f32,
    pub y: f32,
    pub w: f32,
    pub h: f32,
}

/// One frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub size: (u32, u32),
    /// Arena units.
    pub arena: Vec<Primitive>,
    /// The arena region shown, in arena units (min, max).
    pub arena_bounds: ([f32; 2], [f32; 2]),
    /// Where the arena is drawn, in pixels (aspect kept).
    pub arena_viewport: PixelRect,
    /// Pixels, drawn over the arena layer.
    pub overlay: Vec<Primitive>,
    /// Images in pixels, drawn over the overlay.
    pub images: Vec<Image>,
    pub labels: Vec<Label>,
}

impl Scene {
    /// Maps an arena point to pixels (y down).
    pub fn to_pixels(&self, p: [f32; 2]) -> [f32; 2] {
        let (lo, hi) = self.arena_bounds;
        let v = self.arena_viewport;
        [v.x + (p[0] - lo[0]) / (hi[0] - lo[0]) * v.w, v.y + (hi[1] - p[1]) / (hi[1] - lo[1]) * v.h]
    }
}

fn v(p: recna::geometry::Vec2) -> [f32; 2] {
    [p.x as f32, p.y as f32]
}

fn behavior_colour(b: Behavior) -> Rgba {
    match b {
        Behavior::Ee => EE_TRAIL,
        Behavior::Ts => TS_TRAIL,
        Behavior::Taught => TAUGHT_TRAIL,
    }
}

/// Height of the header band, pixels.
const HEADER: f32 = 40.0;

/// The plots' width at a frame `w` pixels wide.
fn plots_width(w: f32) -> f32 {
    (w * 0.38).max(160.0)
}

/// The arena region a frame of `size` pixels shows (arena units, min and
/// max) and where it is drawn (pixels, aspect kept): what maps a pointer on
/// the canvas to the arena.
pub fn arena_layout(arena: &recna::Arena, size: (u32, u32)) -> (([f32; 2], [f32; 2]), PixelRect) {
    let (w, h) = (size.0 as f32, size.1 as f32);
    let region = PixelRect { x: 8.0, y: HEADER, w: w - plots_width(w) - 24.0, h: h - HEADER - 8.0 };
    let margin = 4.0;
    let lo = [arena.bounds_min.x as f32 - margin, arena.bounds_min.y as f32 - margin];
    let hi = [arena.bounds_max.x as f32 + margin, arena.bounds_max.y as f32 + margin];
    let aspect = (hi[0] - lo[0]) / (hi[1] - lo[1]);
    let (vw, vh) =
        if region.w / region.h > aspect { (region.h * aspect, region.h) } else { (region.w, region.w / aspect) };
    ((lo, hi), PixelRect { x: region.x + (region.w - vw) / 2.0, y: region.y + (region.h - vh) / 2.0, w: vw, h: vh })
}

/// Builds the frame for `app` at `size` pixels.
pub fn build(app: &App, size: (u32, u32)) -> Scene {
    let (w, h) = (size.0 as f32, size.1 as f32);
    let (header, plots_w) = (HEADER, plots_width(w));
    let ((lo, hi), viewport) = arena_layout(&app.arena, size);
    let mut scene = Scene {
        size,
        arena: Vec::new(),
        arena_bounds: (lo, hi),
        arena_viewport: viewport,
        overlay: Vec::new(),
        images: Vec::new(),
        labels: Vec::new(),
    };
    arena_layer(app, &mut scene);
    let plots = PixelRect { x: w - plots_w - 8.0, y: header, w: plots_w, h: h - header - 8.0 };
    plot_layer(app, plots, &mut scene);
    header_labels(app, &mut scene);
    scene
}

fn arena_layer(app: &App, scene: &mut Scene) {
    let a = &app.arena;
    let prims = &mut scene.arena;
    prims.push(Primitive::Rect {
        min: [a.bounds_min.x as f32, a.bounds_min.y as f32],
        max: [a.bounds_max.x as f32, a.bounds_max.y as f32],
        colour: FLOOR,
    });
    for o in &a.obstacles {
        if o.polygon.len() >= 3 {
            prims.push(Primitive::Polygon { points: o.polygon.iter().map(|p| v(*p)).collect(), colour: OBSTACLE });
        } else {
            for e in &o.edges {
                prims.push(Primitive::Segment { a: v(e.a), b: v(e.b), width: 1.5, colour: OBSTACLE });
            }
        }
    }
    for (t, present) in a.targets.iter().zip(app.world().targets_present()) {
        if !present {
            continue;
        }
        prims.push(match *t {
            TargetShape::Disc(d) => Primitive::Disc { center: v(d.center), radius: d.radius as f32, colour: TARGET },
            TargetShape::Rect { min, max } => Primitive::Rect { min: v(min), max: v(max), colour: TARGET },
        });
    }
    if app.show_trail {
        let mut start = 0;
        let trail = &app.trail;
        while start < trail.len() {
            let b = trail[start].behavior;
            let mut end = start;
            while end < trail.len() && trail[end].behavior == b {
                end += 1;
            }
            let pts: Vec<[f32; 2]> = trail[start..(end + 1).min(trail.len())].iter().map(|p| v(p.position)).collect();
            if pts.len() >= 2 {
                prims.push(Primitive::Polyline { points: pts, width: 0.7, colour: behavior_colour(b) });
            }
            start = end;
        }
        for m in &app.switch_marks {
            prims.push(Primitive::Disc { center: v(*m), radius: 2.2, colour: SWITCH_LINE });
        }
    }
    if app.show_rays {
        for (o, e, hit) in app.rays() {
            let colour = match hit {
                Hit::Nothing => RAY_NOTHING,
                Hit::Obstacle => RAY_OBSTACLE,
                Hit::Target => RAY_TARGET,
            };
            prims.push(Primitive::Segment { a: v(o), b: v(e), width: 0.5, colour });
        }
    }
    let pose = app.world().pose();
    let r = app.world().config().radius_du as f32;
    let c = v(pose.position);
    prims.push(Primitive::Disc { center: c, radius: r, colour: ROBOT });
    let tip = [c[0] + 1.8 * r * pose.heading_rad.cos() as f32, c[1] + 1.8 * r * pose.heading_rad.sin() as f32];
    prims.push(Primitive::Segment { a: c, b: tip, width: 0.9, colour: TEXT });
}

/// A plot of `values` (one per history sample) in `rect`, over [lo, hi].
fn plot(
    scene: &mut Scene,
    rect: PixelRect,
    history: &[PlotSample],
    series: &[(Vec<f64>, Rgba)],
    lo: f64,
    hi: f64,
    title: &str,
) {
    scene.overlay.push(Primitive::Rect {
        min: [rect.x, rect.y],
        max: [rect.x + rect.w, rect.y + rect.h],
        colour: PANEL,
    });
    let n = crate::app::PLOT_WINDOW as f32;
    let x_of = |k: usize| rect.x + rect.w * (k as f32 / (n - 1.0));
    let y_of = |v: f64| rect.y + rect.h * (1.0 - ((v - lo) / (hi - lo)).clamp(0.0, 1.0) as f32);
    for k in 1..history.len() {
        if history[k].behavior != history[k - 1].behavior {
            let x = x_of(k);
            scene.overlay.push(Primitive::Segment {
                a: [x, rect.y],
                b: [x, rect.y + rect.h],
                width: 1.5,
                colour: SWITCH_LINE,
            });
        }
    }
    for (values, colour) in series {
        if values.len() >= 2 {
            let points = values.iter().enumerate().map(|(k, &v)| [x_of(k), y_of(v)]).collect();
            scene.overlay.push(Primitive::Polyline { points, width: 1.2, colour: *colour });
        }
    }
    scene.labels.push(Label { text: title.into(), x: rect.x + 3.0, y: rect.y + 1.0, size: 11.0, colour: TEXT });
}

fn plot_layer(app: &App, area: PixelRect, scene: &mut Scene) {
    let history: Vec<PlotSample> = app.history.iter().copied().collect();
    let rows = 8.0;
    let gap = 4.0;
    let ph = (area.h - gap * (rows - 1.0)) / rows;
    let probes = app.recna().probes();
    // The heatmap takes the place of the first three unit traces, the state
    // map that of the last three.
    let first = if app.show_heatmap { 3 } else { 0 };
    let end = if app.show_state_map { 3 } else { 6 };
    for k in first..end.max(first) {
        let rect = PixelRect { x: area.x, y: area.y + k as f32 * (ph + gap), w: area.w, h: ph };
        let values: Vec<f64> = history.iter().map(|s| f64::from(s.probes[k])).collect();
        plot(scene, rect, &history, &[(values, PROBE_COLOURS[k])], -1.0, 1.0, &format!("x[{}]", probes[k]));
    }
    if app.show_heatmap {
        let rect = PixelRect { x: area.x, y: area.y, w: area.w, h: 3.0 * ph + 2.0 * gap };
        heatmap_panel(scene, rect, &app.heatmap);
    }
    if app.show_state_map {
        let rect = PixelRect { x: area.x, y: area.y + 3.0 * (ph + gap), w: area.w, h: 3.0 * ph + 2.0 * gap };
        state_map_panel(scene, rect, &app.state_map.points());
    }
    let rect = PixelRect { x: area.x, y: area.y + 6.0 * (ph + gap), w: area.w, h: ph };
    let recna: Vec<f64> = history.iter().map(|s| s.recna_turn).collect();
    let mut series = vec![(recna, ROBOT)];
    let title = if app.person {
        // The executed turn is the person's (kept as `recna_turn`).
        series[0].1 = EE_TRAIL;
        "turn (deg): you driving"
    } else if app.driver() == DriverKind::Teacher {
        series.push((history.iter().map(|s| s.teacher_turn).collect(), EE_TRAIL));
        "turn: RECNA (red), teacher driving (black)"
    } else {
        "turn (deg): RECNA"
    };
    let max = app.world().config().max_turn_deg;
    plot(scene, rect, &history, &series, -max, max, title);
    let rect = PixelRect { x: area.x, y: area.y + 7.0 * (ph + gap), w: area.w, h: ph };
    let input: Vec<f64> = history.iter().map(|s| s.behavior.input()).collect();
    let (lo, title) = if app.has_taught_behavior() {
        (-1.1, format!("behaviour input (0 EE, 1 TS, -1 {})", app.behavior_name(Behavior::Taught)))
    } else {
        (-0.1, "behaviour input (0 EE, 1 TS)".to_string())
    };
    plot(scene, rect, &history, &[(input, TS_TRAIL)], lo, 1.1, &title);
}

/// The heatmap panel: all units (rows) over the last steps (columns), the
/// image under a caption band.
fn heatmap_panel(scene: &mut Scene, rect: PixelRect, heatmap: &crate::heatmap::Heatmap) {
    scene.overlay.push(Primitive::Rect {
        min: [rect.x, rect.y],
        max: [rect.x + rect.w, rect.y + rect.h],
        colour: PANEL,
    });
    let caption = 16.0;
    if let Some((width, height, rgba)) = heatmap.image() {
        scene.images.push(Image {
            min: [rect.x, rect.y + caption],
            max: [rect.x + rect.w, rect.y + rect.h],
            width,
            height,
            rgba,
        });
    }
    scene.labels.push(Label {
        text: format!("all units (rows), {} steps: -1 blue, +1 red", crate::heatmap::STEPS),
        x: rect.x + 3.0,
        y: rect.y + 1.0,
        size: 11.0,
        colour: TEXT,
    });
}

/// The state map: each kept state as a dot at its (PC1, PC2), dark while
/// EE was selected and orange while TS was, the newest state ringed.
fn state_map_panel(scene: &mut Scene, rect: PixelRect, points: &[([f64; 2], Behavior)]) {
    scene.overlay.push(Primitive::Rect {
        min: [rect.x, rect.y],
        max: [rect.x + rect.w, rect.y + rect.h],
        colour: PANEL,
    });
    let title = "state map: last 600 states on PC1 (→), PC2 (↑)";
    scene.labels.push(Label { text: title.into(), x: rect.x + 3.0, y: rect.y + 1.0, size: 11.0, colour: TEXT });
    if points.is_empty() {
        return;
    }
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for (p, _) in points {
        for d in 0..2 {
            lo[d] = lo[d].min(p[d]);
            hi[d] = hi[d].max(p[d]);
        }
    }
    let top = 16.0;
    let inner = PixelRect { x: rect.x + 6.0, y: rect.y + top, w: rect.w - 12.0, h: rect.h - top - 6.0 };
    let at = |p: [f64; 2]| -> [f32; 2] {
        let u = |d: usize| if hi[d] > lo[d] { ((p[d] - lo[d]) / (hi[d] - lo[d])) as f32 } else { 0.5 };
        [inner.x + inner.w * u(0), inner.y + inner.h * (1.0 - u(1))]
    };
    for (p, b) in points {
        scene.overlay.push(Primitive::Disc { center: at(*p), radius: 1.6, colour: behavior_colour(*b) });
    }
    let (last, b) = points[points.len() - 1];
    scene.overlay.push(Primitive::Disc { center: at(last), radius: 4.0, colour: ROBOT });
    scene.overlay.push(Primitive::Disc { center: at(last), radius: 2.2, colour: behavior_colour(b) });
}

fn header_labels(app: &App, scene: &mut Scene) {
    let w = app.world();
    // A readout with a contact input says how long the robot has stood
    // blocked, against the K it waits for.
    let blocked = app.frame().touch.blocked_steps;
    let contact = match app.recna().contact_input() {
        Some((k, _)) if blocked > 0 => format!("   blocked {blocked} (contact input from {k})"),
        _ => String::new(),
    };
    let line1 = format!(
        "step {}   behaviour {}{}   captures {}   collisions {}{contact}",
        app.steps(),
        app.behavior_name(app.behavior()),
        if app.holding() { " (switch pause)" } else { "" },
        w.captures(),
        w.collisions(),
    );
    let line2 = format!(
        "{} steps/frame{}   driver {}   RECNA {} units{}",
        app.steps_per_frame,
        if app.paused { " (paused)" } else { "" },
        match (app.person, app.driver()) {
            (true, _) => "you (\u{2190} \u{2192})",
            (false, DriverKind::Recna) => "RECNA",
            (false, DriverKind::Teacher) => "teacher",
        },
        app.recna().reservoir().size(),
        if app.protocol() { "   paper's protocol" } else { "" }
    );
    scene.labels.push(Label { text: line1, x: 8.0, y: 3.0, size: 14.0, colour: TEXT });
    scene.labels.push(Label { text: line2, x: 8.0, y: 21.0, size: 12.0, colour: TEXT });
}

#[cfg(test)]
mod tests;
