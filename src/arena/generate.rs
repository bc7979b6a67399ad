//! Procedural arenas: a walled room with random axis-aligned boxes and convex
//! polygons, every one at least a corridor's width from every other and from
//! the walls, a start pose clear of everything and two targets the robot can
//! reach from it. The distribution is documented in `assets/arenas/README.md`
//! ("Generated arenas").
//!
//! Every draw comes from the project's [`Rng`] on the
//! [`streams::ARENA_GENERATOR`] stream and only IEEE basic operations, `libm`
//! and `round` touch the numbers, so a seed and a config give the same JSON
//! bytes on every platform. The JSON goes through [`Arena::from_json`], the
//! loader of arena files, so a generated arena is validated like any file.

use super::{Arena, ArenaError, ArenaSpec, BoxSpec, DiscSpec, Obstacle, ObstacleSpec, StartSpec, TargetSpec};
use crate::geometry::{point_in_polygon, Segment, Vec2};
use crate::rng::{streams, Rng};
use crate::robot::RobotConfig;
use serde::{Deserialize, Serialize};

/// Whole-arena attempts before [`generate`] gives up; attempt `k` draws from
/// stream `ARENA_GENERATOR + k` of the seed.
pub const MAX_ATTEMPTS: u64 = 32;

/// Rejection-sampling tries, within one attempt, for each obstacle, for the
/// start and for the first target (each with its own search for a second).
pub const PLACE_TRIES: usize = 200;

/// Largest room side a config may ask for, d.u. (the reach map's cells are
/// [`REACH_CELL_DU`] wide, so this bounds its size).
pub const MAX_ROOM_SIDE_DU: f64 = 2000.0;

/// Most boxes, and most polygons, a config may ask for.
pub const MAX_OBSTACLES: usize = 256;

/// Most vertices of one generated polygon.
pub const MAX_GENERATED_VERTICES: usize = 64;

/// Side of the reach map's cells, d.u.: targets are drawn among its cells.
pub const REACH_CELL_DU: f64 = 1.0;

/// Every generated coordinate is rounded to a multiple of 1 / this, d.u.
const ROUND_PER_DU: f64 = 100.0;

/// The distribution of generated arenas. Ranges are `[min, max]`, inclusive;
/// each arena draws one value from each, uniformly.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeneratorConfig {
    /// Inner width of the room, d.u. (default 240 to 240).
    pub width_du: [f64; 2],
    /// Inner height of the room, d.u. (default 180 to 180).
    pub height_du: [f64; 2],
    /// Thickness of the four wall boxes, d.u. (default 5, as in E1).
    pub wall_du: f64,
    /// How many axis-aligned boxes (default 1 to 3).
    pub boxes: [usize; 2],
    /// Width and height of a box, each drawn separately, d.u. (default 15 to 60).
    pub box_side_du: [f64; 2],
    /// How many convex polygons (default 0 to 2).
    pub polygons: [usize; 2],
    /// Radius of the circle a polygon's vertices lie on, d.u. (default 10 to 25).
    pub polygon_radius_du: [f64; 2],
    /// Vertices of a polygon (default 3 to 7).
    pub polygon_vertices: [usize; 2],
    /// The least distance between any two obstacles and between an obstacle
    /// and a wall, d.u.: at least twice the robot's diameter (12 d.u. for the
    /// default robot), default 24 so that two robots could pass.
    pub corridor_du: f64,
    /// The robot's body radius, d.u. (default: [`RobotConfig`]'s 3).
    pub robot_radius_du: f64,
    /// Radius of the two disc targets, d.u. (default 5).
    pub target_radius_du: f64,
    /// The targets' least distance from each other, as a fraction of the
    /// room's diagonal (default 1/3).
    pub target_separation: f64,
}

impl Default for GeneratorConfig {
    fn default() -> Self {
        let robot_radius_du = RobotConfig::default().radius_du;
        Self {
            width_du: [240.0, 240.0],
            height_du: [180.0, 180.0],
            wall_du: 5.0,
            boxes: [1, 3],
            box_side_du: [15.0, 60.0],
            polygons: [0, 2],
            polygon_radius_du: [10.0, 25.0],
            polygon_vertices: [3, 7],
            corridor_du: 24.0,
            robot_radius_du,
            target_radius_du: 5.0,
            target_separation: 1.0 / 3.0,
        }
    }
}

/// Why no arena was generated.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum GenerateError {
    /// The config is impossible or out of bounds (checked before any draw).
    #[error("generator config: `{field}` {why}")]
    Config {
        /// The config field (`corridor_du`, `width_du`, ...).
        field: &'static str,
        /// What is wrong with it.
        why: String,
    },
    /// Every one of [`MAX_ATTEMPTS`] attempts failed (the obstacles, start
    /// or targets did not fit in [`PLACE_TRIES`] tries).
    #[error("seed {seed}: no arena fits after {attempts} attempts; the last: {last}")]
    Exhausted {
        /// The seed.
        seed: u64,
        /// Attempts made.
        attempts: u64,
        /// Why the last attempt failed.
        last: String,
    },
    /// The loader rejected a generated arena: a bug in the generator.
    #[error("a generated arena failed validation: {0}")]
    Invalid(#[from] ArenaError),
}

/// A generated arena: its file form, the exact JSON text, and the arena that
/// text loads as.
#[derive(Clone, Debug)]
pub struct GeneratedArena {
    /// The arena as serialised.
    pub spec: ArenaSpec,
    /// Pretty-printed JSON of `spec`, the bytes `recna arena` writes.
    pub json: String,
    /// `json` loaded by [`Arena::from_json`].
    pub arena: Arena,
    /// The room's inner width as drawn, d.u.
    pub width_du: f64,
    /// The room's inner height as drawn, d.u.
    pub height_du: f64,
}

fn bad(field: &'static str, why: impl Into<String>) -> GenerateError {
    GenerateError::Config { field, why: why.into() }
}

fn check_range_f(field: &'static str, r: [f64; 2], least: f64, most: f64) -> Result<(), GenerateError> {
    if !(r[0].is_finite() && r[1].is_finite()) {
        return Err(bad(field, "must be finite"));
    }
    if r[0] > r[1] {
        return Err(bad(field, format!("min {} is above max {}", r[0], r[1])));
    }
    if r[0] < least || r[1] > most {
        return Err(bad(field, format!("{}-{} is outside {least}-{most}", r[0], r[1])));
    }
    Ok(())
}

fn check_range_n(field: &'static str, r: [usize; 2], least: usize, most: usize) -> Result<(), GenerateError> {
    if r[0] > r[1] {
        return Err(bad(field, format!("min {} is above max {}", r[0], r[1])));
    }
    if r[0] < least || r[1] > most {
        return Err(bad(field, format!("{}-{} is outside {least}-{most}", r[0], r[1])));
    }
    Ok(())
}

impl GeneratorConfig {
    /// The start's least distance from every obstacle edge: the robot's
    /// diameter, so its body is a radius clear of everything.
    pub fn start_clearance_du(&self) -> f64 {
        2.0 * self.robot_radius_du
    }

    /// A target centre's least distance from every obstacle edge: its radius
    /// plus the robot's diameter, so a robot fits beside it.
    pub fn target_clearance_du(&self) -> f64 {
        self.target_radius_du + 2.0 * self.robot_radius_du
    }

    /// Checks the config before any draw: finite, ordered ranges within
    /// their bounds, a corridor of at least twice the robot's diameter, and
    /// a room at least three corridors wide and high (and wide enough for
    /// the smallest obstacle asked for with a corridor either side).
    pub fn validate(&self) -> Result<(), GenerateError> {
        let pos = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(bad(field, format!("must be positive and finite, not {v}")))
            }
        };
        pos("robot_radius_du", self.robot_radius_du)?;
        pos("target_radius_du", self.target_radius_du)?;
        pos("wall_du", self.wall_du)?;
        pos("corridor_du", self.corridor_du)?;
        let least_corridor = 4.0 * self.robot_radius_du;
        if self.corridor_du < least_corridor {
            return Err(bad(
                "corridor_du",
                format!("{} d.u. is under twice the robot's diameter ({least_corridor} d.u.)", self.corridor_du),
            ));
        }
        if self.wall_du > MAX_ROOM_SIDE_DU {
            return Err(bad("wall_du", format!("is above {MAX_ROOM_SIDE_DU} d.u.")));
        }
        if !(0.0..1.0).contains(&self.target_separation) {
            return Err(bad("target_separation", format!("{} is outside [0, 1)", self.target_separation)));
        }
        check_range_f("width_du", self.width_du, 0.0, MAX_ROOM_SIDE_DU)?;
        check_range_f("height_du", self.height_du, 0.0, MAX_ROOM_SIDE_DU)?;
        check_range_f("box_side_du", self.box_side_du, f64::MIN_POSITIVE, MAX_ROOM_SIDE_DU)?;
        check_range_f("polygon_radius_du", self.polygon_radius_du, f64::MIN_POSITIVE, MAX_ROOM_SIDE_DU)?;
        check_range_n("boxes", self.boxes, 0, MAX_OBSTACLES)?;
        check_range_n("polygons", self.polygons, 0, MAX_OBSTACLES)?;
        check_range_n("polygon_vertices", self.polygon_vertices, 3, MAX_GENERATED_VERTICES)?;
        let mut least_side = 3.0 * self.corridor_du;
        if self.boxes[0] > 0 {
            least_side = least_side.max(2.0 * self.corridor_du + self.box_side_du[0]);
        }
        if self.polygons[0] > 0 {
            least_side = least_side.max(2.0 * self.corridor_du + self.polygon_radius_du[0]);
        }
        for (field, r) in [("width_du", self.width_du), ("height_du", self.height_du)] {
            if r[0] < least_side {
                return Err(bad(
                    field,
                    format!(
                        "{} d.u. is too small for a corridor of {} d.u.: a side must be at least {least_side} d.u.",
                        r[0], self.corridor_du
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Rounds to the generator's coordinate grid.
fn snap(x: f64) -> f64 {
    (x * ROUND_PER_DU).round() / ROUND_PER_DU
}

fn draw_f(rng: &mut Rng, r: [f64; 2]) -> f64 {
    r[0] + (r[1] - r[0]) * rng.uniform()
}

fn draw_n(rng: &mut Rng, r: [usize; 2]) -> usize {
    let span = (r[1] - r[0] + 1) as f64;
    r[0] + ((rng.uniform() * span) as usize).min(r[1] - r[0])
}

/// An index below `n` (> 0).
fn draw_index(rng: &mut Rng, n: usize) -> usize {
    ((rng.uniform() * n as f64) as usize).min(n - 1)
}

/// The closed obstacle with these vertices (in order).
fn closed(verts: Vec<Vec2>) -> Obstacle {
    let n = verts.len();
    let edges = (0..n).map(|k| Segment::new(verts[k], verts[(k + 1) % n])).collect();
    Obstacle { edges, polygon: verts }
}

/// Distance between two segments: 0 when they meet, else the least distance
/// from an end of one to the other.
pub(super) fn segment_gap(p: &Segment, q: &Segment) -> f64 {
    if super::checks::segments_meet(p, q) {
        return 0.0;
    }
    p.distance_to(q.a).min(p.distance_to(q.b)).min(q.distance_to(p.a)).min(q.distance_to(p.b))
}

/// Distance between two obstacles' outlines, 0 when one holds a vertex of
/// the other (overlap or nesting).
pub(super) fn obstacle_gap(a: &Obstacle, b: &Obstacle) -> f64 {
    let inside =
        |p: &Obstacle, q: &Obstacle| q.polygon.len() >= 3 && p.edges.iter().any(|s| point_in_polygon(s.a, &q.polygon));
    if inside(a, b) || inside(b, a) {
        return 0.0;
    }
    let mut gap = f64::INFINITY;
    for p in &a.edges {
        for q in &b.edges {
            gap = gap.min(segment_gap(p, q));
        }
    }
    gap
}

fn bbox(o: &Obstacle) -> (Vec2, Vec2) {
    let mut lo = Vec2::new(f64::INFINITY, f64::INFINITY);
    let mut hi = Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
    for s in &o.edges {
        for p in [s.a, s.b] {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        }
    }
    (lo, hi)
}

/// Why an attempt failed: the next attempt may succeed, or the loader
/// rejected what was drawn (a bug).
enum Failure {
    Retry(String),
    Invalid(ArenaError),
}

impl From<ArenaError> for Failure {
    fn from(e: ArenaError) -> Self {
        Failure::Invalid(e)
    }
}

/// One placed obstacle: its file form and its outline.
struct Placed {
    spec: ObstacleSpec,
    shape: Obstacle,
}

/// The room's inner size and the interior obstacles drawn so far.
struct Room<'a> {
    cfg: &'a GeneratorConfig,
    width: f64,
    height: f64,
    placed: Vec<Placed>,
}

impl Room<'_> {
    /// Whether `shape` keeps the corridor from the walls and from every
    /// placed obstacle.
    fn fits(&self, shape: &Obstacle) -> bool {
        let c = self.cfg.corridor_du;
        let (lo, hi) = bbox(shape);
        if lo.x < c || lo.y < c || hi.x > self.width - c || hi.y > self.height - c {
            return false;
        }
        self.placed.iter().all(|p| {
            let (plo, phi) = bbox(&p.shape);
            // The boxes' gap is at most the shapes' gap: far boxes need no
            // closer look.
            let dx = (plo.x - hi.x).max(lo.x - phi.x).max(0.0);
            let dy = (plo.y - hi.y).max(lo.y - phi.y).max(0.0);
            Vec2::new(dx, dy).length() >= c || obstacle_gap(shape, &p.shape) >= c
        })
    }

    fn draw_box(&self, rng: &mut Rng) -> Option<Placed> {
        let c = self.cfg.corridor_du;
        let w = snap(draw_f(rng, self.cfg.box_side_du));
        let h = snap(draw_f(rng, self.cfg.box_side_du));
        let x = snap(c + (self.width - 2.0 * c - w) * rng.uniform());
        let y = snap(c + (self.height - 2.0 * c - h) * rng.uniform());
        if !(w > 0.0 && h > 0.0) {
            return None;
        }
        let spec = BoxSpec { min: [x, y], max: [x + w, y + h] };
        let (a, b) = (Vec2::new(x, y), Vec2::new(x + w, y + h));
        let shape = closed(vec![a, Vec2::new(b.x, a.y), b, Vec2::new(a.x, b.y)]);
        Some(Placed { spec: ObstacleSpec::Box(spec), shape })
    }

    fn draw_polygon(&self, rng: &mut Rng) -> Option<Placed> {
        let c = self.cfg.corridor_du;
        let r = draw_f(rng, self.cfg.polygon_radius_du);
        let n = draw_n(rng, self.cfg.polygon_vertices);
        let cx = c + r + (self.width - 2.0 * (c + r)) * rng.uniform();
        let cy = c + r + (self.height - 2.0 * (c + r)) * rng.uniform();
        let phase = 2.0 * std::f64::consts::PI * rng.uniform();
        let step = 2.0 * std::f64::consts::PI / n as f64;
        // Each vertex in its own sector, jittered over the middle 60%: the
        // angles rise, gaps of at least 0.4 of a sector, so the polygon is
        // convex and not thin.
        let verts: Vec<Vec2> = (0..n)
            .map(|k| {
                let t = phase + (k as f64 + 0.2 + 0.6 * rng.uniform()) * step;
                Vec2::new(snap(cx + r * libm::cos(t)), snap(cy + r * libm::sin(t)))
            })
            .collect();
        // Rounding could in principle flatten a corner: keep strictly convex
        // polygons only.
        let convex = (0..n).all(|k| {
            let (a, b, d) = (verts[k], verts[(k + 1) % n], verts[(k + 2) % n]);
            b.minus(a).cross(d.minus(b)) > 1e-6
        });
        if !convex {
            return None;
        }
        let spec = ObstacleSpec::Polygon(verts.iter().map(|p| [p.x, p.y]).collect());
        Some(Placed { spec, shape: closed(verts) })
    }

    /// Places `count` obstacles drawn by `draw`, each in at most
    /// [`PLACE_TRIES`] tries.
    fn place(
        &mut self,
        rng: &mut Rng,
        count: usize,
        what: &str,
        draw: fn(&Self, &mut Rng) -> Option<Placed>,
    ) -> Result<(), Failure> {
        for k in 0..count {
            let found = (0..PLACE_TRIES).find_map(|_| draw(self, rng).filter(|p| self.fits(&p.shape)));
            match found {
                Some(p) => self.placed.push(p),
                None => {
                    return Err(Failure::Retry(format!(
                        "{what} {} of {count} did not fit in {PLACE_TRIES} tries",
                        k + 1
                    )))
                }
            }
        }
        Ok(())
    }

    /// The four wall boxes around `[0, width] x [0, height]`, as in E1.
    fn walls(&self) -> Vec<ObstacleSpec> {
        let (w, h, t) = (self.width, self.height, self.cfg.wall_du);
        [([-t, -t], [w + t, 0.0]), ([-t, h], [w + t, h + t]), ([-t, 0.0], [0.0, h]), ([w, 0.0], [w + t, h])]
            .into_iter()
            .map(|(min, max)| ObstacleSpec::Box(BoxSpec { min, max }))
            .collect()
    }

    /// A start position at least the start clearance from every edge and
    /// outside every obstacle.
    fn draw_start(&self, rng: &mut Rng) -> Option<Vec2> {
        let s = self.cfg.start_clearance_du();
        (0..PLACE_TRIES).find_map(|_| {
            let p = Vec2::new(
                snap(s + (self.width - 2.0 * s) * rng.uniform()),
                snap(s + (self.height - 2.0 * s) * rng.uniform()),
            );
            let walls_ok = p.x >= s && p.y >= s && p.x <= self.width - s && p.y <= self.height - s;
            let clear = self
                .placed
                .iter()
                .all(|o| !point_in_polygon(p, &o.shape.polygon) && o.shape.edges.iter().all(|e| e.distance_to(p) >= s));
            (walls_ok && clear).then_some(p)
        })
    }
}

fn spec_of(
    name: &str,
    description: String,
    start: StartSpec,
    obstacles: Vec<ObstacleSpec>,
    targets: Vec<Vec2>,
    radius: f64,
) -> ArenaSpec {
    ArenaSpec {
        name: name.into(),
        description,
        start,
        obstacles,
        targets: targets.into_iter().map(|c| TargetSpec::Disc(DiscSpec { center: [c.x, c.y], radius })).collect(),
    }
}

/// One attempt: a room, its obstacles, a start, then two targets among the
/// cells the robot can reach from the start.
fn attempt(seed: u64, cfg: &GeneratorConfig, rng: &mut Rng) -> Result<(ArenaSpec, [f64; 2]), Failure> {
    let name = format!("gen-{seed}");
    let mut room = Room {
        cfg,
        width: snap(draw_f(rng, cfg.width_du)),
        height: snap(draw_f(rng, cfg.height_du)),
        placed: Vec::new(),
    };
    let n_boxes = draw_n(rng, cfg.boxes);
    let n_polygons = draw_n(rng, cfg.polygons);
    room.place(rng, n_boxes, "box", Room::draw_box)?;
    room.place(rng, n_polygons, "polygon", Room::draw_polygon)?;
    let p = room.draw_start(rng).ok_or_else(|| Failure::Retry(format!("no clear start in {PLACE_TRIES} tries")))?;
    let heading_deg = (rng.uniform() * 360.0).floor() - 180.0;
    let start = StartSpec { x: p.x, y: p.y, heading_deg };
    let mut obstacles = room.walls();
    obstacles.extend(room.placed.iter().map(|o| o.spec.clone()));

    // The reach map ignores targets, and targets inside the room do not
    // change the bounds: a stand-in target at the start lets the loader
    // build the arena the real targets are drawn in.
    let stand_in = spec_of(&name, String::new(), start, obstacles.clone(), vec![p], cfg.target_radius_du);
    let draft = Arena::from_spec(&stand_in, &name)?;
    // A margin of one cell over the body's radius: the straight move between
    // two neighbouring cell centres then stays a radius clear as well.
    let reach = draft.reachable_cells(cfg.robot_radius_du + REACH_CELL_DU, REACH_CELL_DU);
    let from_start = cfg.corridor_du;
    let candidates: Vec<Vec2> = reach
        .cells
        .iter()
        .copied()
        .filter(|&c| c.minus(p).length() >= from_start && draft.obstacle_distance(c) >= cfg.target_clearance_du())
        .collect();
    if candidates.is_empty() {
        return Err(Failure::Retry("no reachable cell clear enough for a target".into()));
    }
    let diagonal = Vec2::new(room.width, room.height).length();
    let separation = cfg.target_separation * diagonal;
    let mut pair = None;
    for _ in 0..PLACE_TRIES {
        let a = candidates[draw_index(rng, candidates.len())];
        let far: Vec<Vec2> = candidates.iter().copied().filter(|c| c.minus(a).length() >= separation).collect();
        if !far.is_empty() {
            pair = Some((a, far[draw_index(rng, far.len())]));
            break;
        }
    }
    let (a, b) = pair.ok_or_else(|| {
        Failure::Retry(format!("no two reachable targets {separation:.1} d.u. apart in {PLACE_TRIES} tries"))
    })?;
    let snapped = |c: Vec2| Vec2::new(snap(c.x), snap(c.y));
    let description = format!(
        "Generated (seed {seed}): a {w} x {h} d.u. room (walls {t} d.u.) with {n_boxes} {boxes} (sides {s0}-{s1} \
         d.u.) and {n_polygons} convex {polygons} ({v0}-{v1} vertices on circles of radius {r0}-{r1} d.u.), every obstacle at \
         least {c} d.u. from every other and from the walls; the start {sc} d.u. clear of every obstacle; two disc \
         targets of radius {tr} d.u., reachable from the start, at least {sep:.1} d.u. apart.",
        w = room.width,
        boxes = if n_boxes == 1 { "box" } else { "boxes" },
        polygons = if n_polygons == 1 { "polygon" } else { "polygons" },
        h = room.height,
        t = cfg.wall_du,
        s0 = cfg.box_side_du[0],
        s1 = cfg.box_side_du[1],
        v0 = cfg.polygon_vertices[0],
        v1 = cfg.polygon_vertices[1],
        r0 = cfg.polygon_radius_du[0],
        r1 = cfg.polygon_radius_du[1],
        c = cfg.corridor_du,
        sc = cfg.start_clearance_du(),
        tr = cfg.target_radius_du,
        sep = separation,
    );
    let spec = spec_of(&name, description, start, obstacles, vec![snapped(a), snapped(b)], cfg.target_radius_du);
    Ok((spec, [room.width, room.height]))
}

/// Generates the arena of `seed` under `cfg`, as JSON and loaded: at most
/// [`MAX_ATTEMPTS`] attempts, each of bounded tries; the first that fits is
/// serialised, loaded with [`Arena::from_json`] and checked for the robot's
/// clearance at the start. The arena is named `gen-<seed>`.
pub fn generate_json(seed: u64, cfg: &GeneratorConfig) -> Result<GeneratedArena, GenerateError> {
    cfg.validate()?;
    let mut last = String::new();
    for k in 0..MAX_ATTEMPTS {
        let mut rng = Rng::stream(seed, streams::ARENA_GENERATOR.wrapping_add(k));
        match attempt(seed, cfg, &mut rng) {
            Ok((spec, [width_du, height_du])) => {
                let json = serde_json::to_string_pretty(&spec).expect("an arena spec serialises");
                let arena = Arena::from_json(&json, &spec.name)?;
                arena.check_start_clearance(cfg.robot_radius_du)?;
                return Ok(GeneratedArena { spec, json, arena, width_du, height_du });
            }
            Err(Failure::Retry(why)) => last = why,
            Err(Failure::Invalid(e)) => return Err(e.into()),
        }
    }
    Err(GenerateError::Exhausted { seed, attempts: MAX_ATTEMPTS, last })
}

/// The arena of `seed` under `cfg` (see [`generate_json`]).
pub fn generate(seed: u64, cfg: &GeneratorConfig) -> Result<Arena, GenerateError> {
    generate_json(seed, cfg).map(|g| g.arena)
}

#[cfg(test)]
mod tests;
