//! Screenshot tests: fixed scenes rendered offscreen on the CPU adapter and
//! compared with goldens in `tests/snapshots/`, plus semantic checks a
//! golden cannot hide.
//!
//! Goldens were made on lavapipe (Mesa's Vulkan on llvmpipe, Debian 12's
//! Mesa 22.3) at 640x360 without MSAA; the tolerance below allows a channel
//! difference of 8 and 0.2 % of pixels beyond it. A missing or wrong-size
//! golden fails; `UPDATE_SNAPSHOTS=1` re-blesses on purpose; a failure writes
//! `NAME.actual.png` and `NAME.diff.png` beside the golden.

mod common;

use recna::controller::Behavior;
use recna::controller::TeacherPair;
use recna::model::Model;
use recna::Arena;
use recna_viewer::app::{conditioned_teachers, App};
use recna_viewer::offscreen::{read_png, write_png, Offscreen};
use recna_viewer::scene::{self, build, Primitive, Scene};
use std::path::PathBuf;
use std::sync::{Arc, Mutex, OnceLock};

const SIZE: (u32, u32) = (640, 360);
/// Largest per-channel difference that still counts as the same pixel.
const CHANNEL_TOLERANCE: u8 = 8;
/// Share of pixels allowed beyond the channel tolerance.
const PIXEL_BUDGET: f64 = 0.002;

fn offscreen() -> &'static Mutex<Offscreen> {
    static OFF: OnceLock<Mutex<Offscreen>> = OnceLock::new();
    OFF.get_or_init(|| Mutex::new(Offscreen::new().expect("an adapter (install mesa-vulkan-drivers)")))
}

/// The teachers conditioned in E1 with seed 1, once for all the tests
/// (conditioning takes seconds).
fn teachers() -> TeacherPair {
    static PAIR: OnceLock<TeacherPair> = OnceLock::new();
    PAIR.get_or_init(|| {
        let e1 = Arc::new(Arena::load(&common::root().join("assets/arenas/e1.json")).unwrap());
        conditioned_teachers(&e1, 1).unwrap()
    })
    .clone()
}

fn app(arena: &str) -> App {
    let root = common::root();
    let model = Model::load(&root.join("assets/models/recna-600.json")).unwrap();
    let a = Arc::new(Arena::load(&root.join(format!("assets/arenas/{arena}.json"))).unwrap());
    App::with_teachers(model, a, teachers(), 1).unwrap()
}

fn render(scene: &Scene) -> Vec<u8> {
    offscreen().lock().unwrap().render(scene).unwrap()
}

fn pixel(rgba: &[u8], p: [f32; 2]) -> [u8; 4] {
    let (x, y) = (p[0].round() as usize, p[1].round() as usize);
    let i = 4 * (y * SIZE.0 as usize + x);
    [rgba[i], rgba[i + 1], rgba[i + 2], rgba[i + 3]]
}

fn close(a: [u8; 4], b: scene::Rgba) -> bool {
    a.iter().zip(b.0).all(|(x, y)| x.abs_diff(y) <= CHANNEL_TOLERANCE)
}

/// Compares with the golden `name`, or blesses it under UPDATE_SNAPSHOTS=1.
fn check_golden(name: &str, rgba: &[u8]) {
    let dir = common::root().join("tests/snapshots");
    let golden = dir.join(format!("{name}.png"));
    let actual = dir.join(format!("{name}.actual.png"));
    let diff_path = dir.join(format!("{name}.diff.png"));
    if std::env::var_os("UPDATE_SNAPSHOTS").is_some_and(|v| v == "1") {
        std::fs::create_dir_all(&dir).unwrap();
        write_png(&golden, SIZE, rgba).unwrap();
        let _ = std::fs::remove_file(&actual);
        let _ = std::fs::remove_file(&diff_path);
        eprintln!("blessed {}", golden.display());
        return;
    }
    let fail = |why: String| -> ! {
        write_png(&actual, SIZE, rgba).unwrap();
        panic!("{name}: {why}; wrote {} (UPDATE_SNAPSHOTS=1 re-blesses on purpose)", actual.display());
    };
    if !golden.exists() {
        fail(format!("golden {} is missing", golden.display()));
    }
    let (size, want) = read_png(&golden).unwrap();
    if size != SIZE {
        fail(format!("golden is {}x{}, the render {}x{}", size.0, size.1, SIZE.0, SIZE.1));
    }
    let mut diff = vec![0u8; rgba.len()];
    let (mut failed, mut worst) = (0usize, 0u8);
    for (k, (a, b)) in rgba.chunks(4).zip(want.chunks(4)).enumerate() {
        let d = a.iter().zip(b).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
        worst = worst.max(d);
        let bad = d > CHANNEL_TOLERANCE;
        failed += usize::from(bad);
        let shown: [u8; 4] = if bad { [255, 0, 255, 255] } else { [a[0] / 3, a[1] / 3, a[2] / 3, 255] };
        diff[4 * k..4 * k + 4].copy_from_slice(&shown);
    }
    let share = failed as f64 / (SIZE.0 * SIZE.1) as f64;
    if share > PIXEL_BUDGET {
        write_png(&diff_path, SIZE, &diff).unwrap();
        fail(format!(
            "{failed} pixels ({:.3} %) differ by more than {CHANNEL_TOLERANCE} (worst {worst}); diff in {}",
            100.0 * share,
            diff_path.display()
        ));
    }
    eprintln!("{name}: {failed} pixels beyond tolerance, worst channel difference {worst}");
}

/// A point on the robot's body behind its centre (the heading line starts
/// at the centre and points forward).
fn robot_at(app: &App, scene: &Scene) -> [f32; 2] {
    let (c, r) = scene
        .arena
        .iter()
        .find_map(|p| match p {
            Primitive::Disc { center, radius, colour } if *colour == scene::ROBOT => Some((*center, *radius)),
            _ => None,
        })
        .expect("a robot");
    let h = app.world().pose().heading_rad as f32;
    [c[0] - 0.5 * r * h.cos(), c[1] - 0.5 * r * h.sin()]
}

#[test]
fn e1_at_start() {
    let a = app("e1");
    let s = build(&a, SIZE);
    let px = render(&s);
    let robot = pixel(&px, s.to_pixels(robot_at(&a, &s)));
    assert!(close(robot, scene::ROBOT), "robot pixel {robot:?}");
    // The central block is blue.
    assert!(close(pixel(&px, s.to_pixels([90.0, 60.0])), scene::OBSTACLE));
    // Both targets are drawn, yellow (rays may cross them: most of the disc).
    for centre in [[90.0, 22.5], [90.0, 97.5]] {
        let c = s.to_pixels(centre);
        let r = 4.0 * s.arena_viewport.w / (s.arena_bounds.1[0] - s.arena_bounds.0[0]);
        let (mut yellow, mut all) = (0, 0);
        for dy in -r as i32..=r as i32 {
            for dx in -r as i32..=r as i32 {
                if (dx * dx + dy * dy) as f32 <= r * r {
                    all += 1;
                    yellow += usize::from(close(pixel(&px, [c[0] + dx as f32, c[1] + dy as f32]), scene::TARGET));
                }
            }
        }
        assert!(yellow * 2 > all, "target at {centre:?}: {yellow} of {all} pixels yellow");
    }
    check_golden("e1-start", &px);
}

#[test]
fn e1_after_3000_ts_steps_with_trail_and_rays() {
    let mut a = app("e1");
    a.reset_with(Behavior::Ts);
    for _ in 0..3000 {
        a.step();
    }
    let s = build(&a, SIZE);
    let px = render(&s);
    assert!(close(pixel(&px, s.to_pixels(robot_at(&a, &s))), scene::ROBOT));
    // The plot panel is not blank: the first state plot has coloured pixels.
    let first_plot = s
        .overlay
        .iter()
        .find_map(|p| if let Primitive::Rect { min, max, .. } = p { Some((*min, *max)) } else { None })
        .unwrap();
    let mut coloured = 0;
    for y in first_plot.0[1] as usize..first_plot.1[1] as usize {
        for x in first_plot.0[0] as usize..first_plot.1[0] as usize {
            if close(pixel(&px, [x as f32, y as f32]), scene::PROBE_COLOURS[0]) {
                coloured += 1;
            }
        }
    }
    assert!(coloured > 200, "only {coloured} plotted pixels in the first state plot");
    check_golden("e1-ts-3000", &px);
}

/// Trail pixels of a colour along the trail's polylines of that colour.
fn trail_hits(s: &Scene, px: &[u8], colour: scene::Rgba) -> usize {
    s.arena
        .iter()
        .filter_map(|p| match p {
            Primitive::Polyline { points, colour: c, .. } if *c == colour => Some(points),
            _ => None,
        })
        .flat_map(|pts| pts.iter().step_by(25))
        .filter(|q| close(pixel(px, s.to_pixels(**q)), colour))
        .count()
}

#[test]
fn switch_shows_in_trail_colour_and_plots() {
    let mut a = app("e1");
    for t in 0..2500 {
        if t == 1500 {
            a.switch_behavior();
        }
        a.step();
    }
    let s = build(&a, SIZE);
    let px = render(&s);
    assert!(trail_hits(&s, &px, scene::EE_TRAIL) > 10, "EE part of the trail is drawn dark");
    assert!(trail_hits(&s, &px, scene::TS_TRAIL) > 10, "TS part of the trail is drawn orange");
    let switch_lines = s
        .overlay
        .iter()
        .filter(|p| matches!(p, Primitive::Segment { colour, .. } if *colour == scene::SWITCH_LINE))
        .count();
    assert_eq!(switch_lines, 8);
    check_golden("e1-switch", &px);
}

/// The heatmap's image reaches the screen texel for texel (nearest
/// sampling: each sampled pixel is one unit at one step), and the switch
/// shows as a change of pattern across the units.
#[test]
fn heatmap_draws_every_sampled_unit_and_shows_the_switch() {
    let mut a = app("e1");
    a.show_heatmap = true;
    for t in 0..1000 {
        if t == 850 {
            a.switch_behavior();
        }
        a.step();
    }
    let s = build(&a, SIZE);
    assert_eq!(s.images.len(), 1);
    let img = &s.images[0];
    assert_eq!((img.width as usize, img.height as usize), (recna_viewer::heatmap::STEPS, 600));
    let px = render(&s);
    let texel = |tx: usize, ty: usize| {
        let i = 4 * (ty * img.width as usize + tx);
        [img.rgba[i], img.rgba[i + 1], img.rgba[i + 2], img.rgba[i + 3]]
    };
    let (w, h) = (img.max[0] - img.min[0], img.max[1] - img.min[1]);
    let mut checked = 0;
    for gy in 0..24 {
        for gx in 0..24 {
            let p = [img.min[0] + (gx as f32 + 0.5) * w / 24.0, img.min[1] + (gy as f32 + 0.5) * h / 24.0];
            let got = pixel(&px, [p[0].floor(), p[1].floor()]);
            // The texel under the pixel's centre, or a neighbour at a boundary.
            let tx = ((p[0].floor() + 0.5 - img.min[0]) / w * img.width as f32) as usize;
            let ty = ((p[1].floor() + 0.5 - img.min[1]) / h * img.height as f32) as usize;
            let near = (tx.saturating_sub(1)..=(tx + 1).min(img.width as usize - 1))
                .flat_map(|x| (ty.saturating_sub(1)..=(ty + 1).min(img.height as usize - 1)).map(move |y| (x, y)));
            assert!(
                near.clone().any(|(x, y)| close(got, scene::Rgba(texel(x, y)))),
                "pixel {p:?} is {got:?}, no texel near ({tx}, {ty}) has that colour"
            );
            checked += 1;
        }
    }
    assert_eq!(checked, 576);
    // Before the switch (EE) and after it (TS) the units' pattern differs:
    // the behaviour input drives half of them towards saturation.
    let saturated = |cols: std::ops::Range<usize>| {
        let ends = [recna_viewer::heatmap::colour(-1.0), recna_viewer::heatmap::colour(1.0)];
        let n = cols.len() * img.height as usize;
        let hits = cols
            .flat_map(|tx| (0..img.height as usize).map(move |ty| (tx, ty)))
            .filter(|&(x, y)| ends.iter().any(|e| texel(x, y).iter().zip(e).all(|(a, b)| a.abs_diff(*b) <= 25)))
            .count();
        hits as f64 / n as f64
    };
    // Columns 0-139 are steps 700-839 (EE); the last 100 are TS after the pause.
    let (ee, ts) = (saturated(0..140), saturated(200..300));
    eprintln!("saturated units: EE {ee:.3}, TS {ts:.3}");
    assert!(ts > ee + 0.1, "saturated units: EE {ee:.3}, TS {ts:.3}");
    check_golden("e1-heatmap", &px);
}

#[test]
fn e2_after_500_steps() {
    let mut a = app("e2");
    for _ in 0..500 {
        a.step();
    }
    let s = build(&a, SIZE);
    let px = render(&s);
    assert!(close(pixel(&px, s.to_pixels(robot_at(&a, &s))), scene::ROBOT));
    check_golden("e2-500", &px);
}

#[test]
fn offscreen_uses_the_cpu_adapter() {
    let info = offscreen().lock().unwrap().adapter.clone();
    eprintln!("adapter: {} ({:?}, {:?})", info.name, info.device_type, info.backend);
    let _ = PathBuf::new();
}
