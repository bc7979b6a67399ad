//! Arenas: the static world a robot moves in, loaded from the JSON format
//! documented in `assets/arenas/README.md` and validated on load.
//!
//! Obstacles (blue) are boxes, polygons or segments; targets (yellow) are
//! discs or boxes; a start pose places the robot.

use crate::geometry::{point_in_polygon, polygon_area2, Disc, Segment, Vec2};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// Largest coordinate magnitude (and disc radius) an arena may use, d.u.; an
/// arena is thus at most 2e6 d.u. across.
pub const MAX_COORDINATE_DU: f64 = 1e6;

/// Largest arena file [`Arena::load`] reads, bytes (16 MiB).
pub const MAX_ARENA_FILE_BYTES: u64 = 16 << 20;

mod checks;
pub mod generate;
mod grid;
pub use checks::{ReachMap, MAX_POLYGON_VERTICES};
pub use grid::RayHits;
use grid::{nearest_segment_brute, Grid};

/// An axis-aligned rectangle given by two corners.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxSpec {
    /// The lower-left corner `[x, y]`, d.u.; must be strictly below and left
    /// of `max`.
    pub min: [f64; 2],
    /// The upper-right corner `[x, y]`, d.u.
    pub max: [f64; 2],
}

/// An obstacle as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ObstacleSpec {
    /// An axis-aligned solid box (`{"box": {"min": .., "max": ..}}`).
    Box(BoxSpec),
    /// A closed polygon: at least three vertices (at most
    /// [`MAX_POLYGON_VERTICES`]), `[x, y]` in d.u., in either winding order,
    /// with non-zero area and no self-intersection.
    Polygon(Vec<[f64; 2]>),
    /// A thin wall from one point to another (`[[x0, y0], [x1, y1]]`, d.u.,
    /// non-zero length).
    Segment([[f64; 2]; 2]),
}

/// A disc given by centre and radius.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscSpec {
    /// The centre `[x, y]`, d.u.
    pub center: [f64; 2],
    /// The radius, d.u.; positive and at most [`MAX_COORDINATE_DU`].
    pub radius: f64,
}

/// A target as written in the file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum TargetSpec {
    /// A round target (`{"disc": {"center": .., "radius": ..}}`).
    Disc(DiscSpec),
    /// A rectangular target (`{"box": {"min": .., "max": ..}}`).
    Box(BoxSpec),
}

/// The robot's start pose as written in the file.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartSpec {
    /// Start position, x in d.u.
    pub x: f64,
    /// Start position, y in d.u. (y points up).
    pub y: f64,
    /// Start heading, degrees counter-clockwise from +x (any finite value;
    /// stored in radians as [`Pose::heading_rad`]).
    pub heading_deg: f64,
}

/// The arena file, exactly as serialised.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArenaSpec {
    /// Short name shown in reports and the viewer (e.g. `"E1"`).
    pub name: String,
    /// Free text; optional in the file (empty when absent).
    #[serde(default)]
    pub description: String,
    /// Where the robot starts.
    pub start: StartSpec,
    /// The walls and blocks (blue); at least one.
    pub obstacles: Vec<ObstacleSpec>,
    /// The targets (yellow); at least one.
    pub targets: Vec<TargetSpec>,
}

/// What is wrong with an arena; `source_name` names the file (or whatever
/// name the caller gave in-memory JSON), and `field` the JSON path of the
/// offending value (e.g. `obstacles[1].box.min`).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ArenaError {
    /// The file could not be read (missing, unreadable, or larger than
    /// [`MAX_ARENA_FILE_BYTES`]).
    #[error("{source_name}: cannot read arena file: {err}")]
    Io {
        /// The file.
        source_name: String,
        /// The underlying I/O error.
        err: std::io::Error,
    },
    /// The text is not valid JSON or does not match the format (unknown or
    /// missing field, wrong type, trailing text).
    #[error("{source_name}: invalid arena JSON at line {line}, column {column}: {msg}")]
    Parse {
        /// The file.
        source_name: String,
        /// 1-based line of the error.
        line: usize,
        /// 1-based column of the error.
        column: usize,
        /// The parser's message.
        msg: String,
    },
    /// A coordinate, radius or heading is NaN or infinite.
    #[error("{source_name}: field `{field}` is not a finite number")]
    NonFinite {
        /// The file.
        source_name: String,
        /// JSON path of the value.
        field: String,
    },
    /// A shape has no extent or is malformed: an inverted or flat box, a
    /// polygon with under 3 (or too many) vertices, no area or crossing
    /// edges, a zero-length segment, a non-positive radius.
    #[error("{source_name}: field `{field}` is degenerate: {why}")]
    Degenerate {
        /// The file.
        source_name: String,
        /// JSON path of the shape.
        field: String,
        /// What is wrong with it.
        why: String,
    },
    /// `targets` is empty.
    #[error("{source_name}: field `targets` is empty: an arena needs at least one target")]
    NoTargets {
        /// The file.
        source_name: String,
    },
    /// `obstacles` is empty.
    #[error("{source_name}: field `obstacles` is empty: an arena needs walls")]
    NoObstacles {
        /// The file.
        source_name: String,
    },
    /// The start position lies inside a closed obstacle (box or polygon).
    #[error("{source_name}: field `start` lies inside obstacle `obstacles[{index}]`")]
    StartInsideObstacle {
        /// The file.
        source_name: String,
        /// Index of that obstacle in `obstacles`.
        index: usize,
    },
    /// A robot body placed at the start (or at a pose given to
    /// [`Arena::check_clearance_at`]) would touch an obstacle or a target.
    #[error("{source_name}: field `start`: a robot of radius {radius} d.u. there overlaps `{what}`")]
    StartOverlaps {
        /// The file.
        source_name: String,
        /// The robot's body radius, d.u.
        radius: f64,
        /// The first thing touched, e.g. `obstacles[2]` or `targets[0]`.
        what: String,
    },
    /// A coordinate or radius beyond [`MAX_COORDINATE_DU`].
    #[error("{source_name}: field `{field}` is {value:e}, beyond the limit of ±{limit:e} d.u.")]
    OutOfRange {
        /// The file.
        source_name: String,
        /// JSON path of the value.
        field: String,
        /// The value found.
        value: f64,
        /// The limit it broke ([`MAX_COORDINATE_DU`]).
        limit: f64,
    },
    /// The start is not walled in: a path leads out of the arena's bounds.
    #[error("{source_name}: field `start`: the obstacles do not enclose the start: {why}")]
    StartNotEnclosed {
        /// The file.
        source_name: String,
        /// What the flood fill found: a path out of the bounds, or a start
        /// too close to an edge to tell.
        why: String,
    },
    /// No random start pose can be drawn (see `collect::random_free_pose`).
    #[error("{source_name}: cannot draw a start pose: {why}")]
    NoFreePose {
        /// The file.
        source_name: String,
        /// Why no pose could be found.
        why: String,
    },
}

/// A target shape, ready for queries.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TargetShape {
    /// A round target.
    Disc(Disc),
    /// An axis-aligned rectangular target.
    Rect {
        /// Lower-left corner, d.u.
        min: Vec2,
        /// Upper-right corner, d.u.
        max: Vec2,
    },
}

impl TargetShape {
    /// Distance from `p` to the shape (0 inside).
    pub fn distance_to(&self, p: Vec2) -> f64 {
        match *self {
            TargetShape::Disc(d) => d.distance_to(p),
            TargetShape::Rect { min, max } => {
                let dx = (min.x - p.x).max(0.0).max(p.x - max.x);
                let dy = (min.y - p.y).max(0.0).max(p.y - max.y);
                Vec2::new(dx, dy).length()
            }
        }
    }

    /// Distance along a ray to the shape's boundary (0 inside).
    pub fn ray_hit(&self, origin: Vec2, dir: Vec2) -> Option<f64> {
        match *self {
            TargetShape::Disc(d) => d.ray_hit(origin, dir),
            TargetShape::Rect { min, max } => {
                if self.distance_to(origin) == 0.0 {
                    return Some(0.0);
                }
                rect_edges(min, max).iter().filter_map(|s| s.ray_hit(origin, dir)).reduce(f64::min)
            }
        }
    }

    /// The shape's centre.
    pub fn center(&self) -> Vec2 {
        match *self {
            TargetShape::Disc(d) => d.center,
            TargetShape::Rect { min, max } => min.plus(max).scale(0.5),
        }
    }
}

/// An obstacle, ready for queries: its outline and, for closed shapes, its
/// vertices (for inside tests).
#[derive(Clone, Debug, PartialEq)]
pub struct Obstacle {
    /// The outline: 4 edges for a box, one per side for a polygon (closing
    /// edge included), the segment itself for a wall.
    pub edges: Vec<Segment>,
    /// Vertices of a closed shape; empty for a lone segment.
    pub polygon: Vec<Vec2>,
}

/// The robot's pose: position in d.u. and heading in radians from +x.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    /// Centre of the robot's body, d.u.
    pub position: Vec2,
    /// Heading, radians counter-clockwise from +x; each step wraps it to
    /// (-pi, pi] (see [`crate::world::wrap_angle`]), a start pose may lie
    /// outside that range.
    pub heading_rad: f64,
}

/// A validated arena.
#[derive(Clone, Debug, PartialEq)]
pub struct Arena {
    /// The file's `name` (e.g. `"E1"`).
    pub name: String,
    /// The file's `description` (empty when absent).
    pub description: String,
    /// The start pose, heading converted to radians.
    pub start: Pose,
    /// The obstacles, in file order (error messages index them).
    pub obstacles: Vec<Obstacle>,
    /// The targets, in file order; the world's `targets_present` flags
    /// index this list.
    pub targets: Vec<TargetShape>,
    /// All obstacle edges, flattened for ray casting.
    pub segments: Vec<Segment>,
    /// Lower-left corner of the bounding box of all geometry (obstacles,
    /// targets and the start position), d.u.
    pub bounds_min: Vec2,
    /// Upper-right corner of that bounding box, d.u.
    pub bounds_max: Vec2,
    /// The file this arena came from, for messages.
    pub source_name: String,
    /// The spatial index over `segments` and `targets`, built on load; after
    /// changing those fields call [`Arena::reindex`]. Shared, so cloning an
    /// arena does not copy it.
    grid: Arc<Grid>,
}

fn rect_edges(min: Vec2, max: Vec2) -> [Segment; 4] {
    let a = min;
    let b = Vec2::new(max.x, min.y);
    let c = max;
    let d = Vec2::new(min.x, max.y);
    [Segment::new(a, b), Segment::new(b, c), Segment::new(c, d), Segment::new(d, a)]
}

struct Checker<'a> {
    source_name: &'a str,
}

impl Checker<'_> {
    fn point(&self, p: [f64; 2], field: impl Fn() -> String) -> Result<Vec2, ArenaError> {
        if !(p[0].is_finite() && p[1].is_finite()) {
            return Err(ArenaError::NonFinite { source_name: self.source_name.into(), field: field() });
        }
        for (k, v) in p.into_iter().enumerate() {
            self.in_range(v, || format!("{}[{k}]", field()))?;
        }
        Ok(Vec2::new(p[0], p[1]))
    }

    fn in_range(&self, v: f64, field: impl Fn() -> String) -> Result<(), ArenaError> {
        if v.abs() <= MAX_COORDINATE_DU {
            Ok(())
        } else {
            Err(ArenaError::OutOfRange {
                source_name: self.source_name.into(),
                field: field(),
                value: v,
                limit: MAX_COORDINATE_DU,
            })
        }
    }

    fn degenerate(&self, field: String, why: &str) -> ArenaError {
        ArenaError::Degenerate { source_name: self.source_name.into(), field, why: why.into() }
    }

    fn rect(&self, b: &BoxSpec, field: &str) -> Result<(Vec2, Vec2), ArenaError> {
        let min = self.point(b.min, || format!("{field}.min"))?;
        let max = self.point(b.max, || format!("{field}.max"))?;
        if !(min.x < max.x && min.y < max.y) {
            return Err(self.degenerate(field.into(), "`min` must be below and left of `max`"));
        }
        Ok((min, max))
    }
}

impl Arena {
    /// Reads and validates an arena file of at most [`MAX_ARENA_FILE_BYTES`].
    pub fn load(path: &Path) -> Result<Arena, ArenaError> {
        let source_name = path.display().to_string();
        let text = crate::io::read_text_capped(path, MAX_ARENA_FILE_BYTES)
            .map_err(|err| ArenaError::Io { source_name: source_name.clone(), err })?;
        Arena::from_json(&text, &source_name)
    }

    /// Parses and validates arena JSON; `source_name` names it in errors.
    pub fn from_json(text: &str, source_name: &str) -> Result<Arena, ArenaError> {
        let spec: ArenaSpec = crate::parse_json(text).map_err(|(line, column, msg)| ArenaError::Parse {
            source_name: source_name.into(),
            line,
            column,
            msg,
        })?;
        Arena::from_spec(&spec, source_name)
    }

    /// Validates a parsed arena.
    pub fn from_spec(spec: &ArenaSpec, source_name: &str) -> Result<Arena, ArenaError> {
        let ck = Checker { source_name };
        let mut obstacles = Vec::with_capacity(spec.obstacles.len());
        for (i, o) in spec.obstacles.iter().enumerate() {
            obstacles.push(match o {
                ObstacleSpec::Box(b) => {
                    let (min, max) = ck.rect(b, &format!("obstacles[{i}].box"))?;
                    let e = rect_edges(min, max);
                    Obstacle { polygon: e.iter().map(|s| s.a).collect(), edges: e.to_vec() }
                }
                ObstacleSpec::Polygon(pts) => {
                    let field = format!("obstacles[{i}].polygon");
                    let mut v = Vec::with_capacity(pts.len());
                    for (k, p) in pts.iter().enumerate() {
                        v.push(ck.point(*p, || format!("{field}[{k}]"))?);
                    }
                    if v.len() < 3 {
                        return Err(ck.degenerate(field, "a polygon needs at least 3 vertices"));
                    }
                    if v.len() > MAX_POLYGON_VERTICES {
                        return Err(ck.degenerate(field, &format!("more than {MAX_POLYGON_VERTICES} vertices")));
                    }
                    let n = v.len();
                    let edges: Vec<Segment> = (0..n).map(|k| Segment::new(v[k], v[(k + 1) % n])).collect();
                    if let Some((a, b)) = checks::self_intersection(&edges) {
                        let why = format!("edges {a} and {b} meet: the polygon intersects itself");
                        return Err(ck.degenerate(field, &why));
                    }
                    if polygon_area2(&v).abs() <= 1e-9 {
                        return Err(ck.degenerate(field, "the polygon has no area"));
                    }
                    Obstacle { edges, polygon: v }
                }
                ObstacleSpec::Segment([a, b]) => {
                    let field = format!("obstacles[{i}].segment");
                    let a = ck.point(*a, || format!("{field}[0]"))?;
                    let b = ck.point(*b, || format!("{field}[1]"))?;
                    let s = Segment::new(a, b);
                    if s.length() <= 1e-9 {
                        return Err(ck.degenerate(field, "the segment has zero length"));
                    }
                    Obstacle { edges: vec![s], polygon: Vec::new() }
                }
            });
        }
        if obstacles.is_empty() {
            return Err(ArenaError::NoObstacles { source_name: source_name.into() });
        }
        let mut targets = Vec::with_capacity(spec.targets.len());
        for (i, t) in spec.targets.iter().enumerate() {
            targets.push(match t {
                TargetSpec::Disc(d) => {
                    let field = format!("targets[{i}].disc");
                    let center = ck.point(d.center, || format!("{field}.center"))?;
                    if !d.radius.is_finite() {
                        return Err(ArenaError::NonFinite {
                            source_name: source_name.into(),
                            field: format!("{field}.radius"),
                        });
                    }
                    if d.radius <= 0.0 {
                        return Err(ck.degenerate(format!("{field}.radius"), "must be positive"));
                    }
                    ck.in_range(d.radius, || format!("{field}.radius"))?;
                    TargetShape::Disc(Disc { center, radius: d.radius })
                }
                TargetSpec::Box(b) => {
                    let (min, max) = ck.rect(b, &format!("targets[{i}].box"))?;
                    TargetShape::Rect { min, max }
                }
            });
        }
        if targets.is_empty() {
            return Err(ArenaError::NoTargets { source_name: source_name.into() });
        }
        let s = spec.start;
        for (v, f) in [(s.x, "start.x"), (s.y, "start.y"), (s.heading_deg, "start.heading_deg")] {
            if !v.is_finite() {
                return Err(ArenaError::NonFinite { source_name: source_name.into(), field: f.into() });
            }
        }
        ck.in_range(s.x, || "start.x".into())?;
        ck.in_range(s.y, || "start.y".into())?;
        let start = Pose { position: Vec2::new(s.x, s.y), heading_rad: s.heading_deg.to_radians() };
        if let Some(index) =
            obstacles.iter().position(|o| o.polygon.len() >= 3 && point_in_polygon(start.position, &o.polygon))
        {
            return Err(ArenaError::StartInsideObstacle { source_name: source_name.into(), index });
        }
        let segments: Vec<Segment> = obstacles.iter().flat_map(|o| o.edges.iter().copied()).collect();
        let mut lo = Vec2::new(f64::INFINITY, f64::INFINITY);
        let mut hi = Vec2::new(f64::NEG_INFINITY, f64::NEG_INFINITY);
        let mut grow = |p: Vec2| {
            lo = Vec2::new(lo.x.min(p.x), lo.y.min(p.y));
            hi = Vec2::new(hi.x.max(p.x), hi.y.max(p.y));
        };
        for seg in &segments {
            grow(seg.a);
            grow(seg.b);
        }
        for t in &targets {
            match *t {
                TargetShape::Disc(d) => {
                    grow(d.center.minus(Vec2::new(d.radius, d.radius)));
                    grow(d.center.plus(Vec2::new(d.radius, d.radius)));
                }
                TargetShape::Rect { min, max } => {
                    grow(min);
                    grow(max);
                }
            }
        }
        grow(start.position);
        let grid = Arc::new(Grid::build(&segments, &targets, lo, hi));
        let arena = Arena {
            grid,
            name: spec.name.clone(),
            description: spec.description.clone(),
            start,
            obstacles,
            targets,
            segments,
            bounds_min: lo,
            bounds_max: hi,
            source_name: source_name.into(),
        };
        checks::check_enclosed(&arena)?;
        Ok(arena)
    }

    /// Checks that a robot body of `radius` at the start pose touches nothing.
    pub fn check_start_clearance(&self, radius: f64) -> Result<(), ArenaError> {
        self.check_clearance_at(self.start.position, radius)
    }

    /// Checks that a body of `radius` at `p` overlaps no obstacle or target
    /// (the error names the first one it touches).
    pub fn check_clearance_at(&self, p: Vec2, radius: f64) -> Result<(), ArenaError> {
        let overlap = |what: String| ArenaError::StartOverlaps { source_name: self.source_name.clone(), radius, what };
        for (i, o) in self.obstacles.iter().enumerate() {
            if o.edges.iter().any(|s| s.distance_to(p) < radius) {
                return Err(overlap(format!("obstacles[{i}]")));
            }
        }
        for (i, t) in self.targets.iter().enumerate() {
            if t.distance_to(p) <= radius {
                return Err(overlap(format!("targets[{i}]")));
            }
        }
        Ok(())
    }

    /// Rebuilds the spatial index after `segments`, `targets` or the bounds
    /// were changed by hand.
    pub fn reindex(&mut self) {
        self.grid = Arc::new(Grid::build(&self.segments, &self.targets, self.bounds_min, self.bounds_max));
    }

    /// Smallest distance from `p` to any obstacle edge (infinite when there
    /// are none); bit-identical to [`Arena::obstacle_distance_brute`].
    pub fn obstacle_distance(&self, p: Vec2) -> f64 {
        self.grid.nearest_segment(&self.segments, p).map_or(f64::INFINITY, |(d, _)| d)
    }

    /// [`Arena::obstacle_distance`] by looking at every edge: the reference
    /// the index is tested against.
    pub fn obstacle_distance_brute(&self, p: Vec2) -> f64 {
        self.segments.iter().map(|s| s.distance_to(p)).fold(f64::INFINITY, f64::min)
    }

    /// The point of the obstacle edges nearest to `p` (of the first such edge
    /// on a tie), or `p` itself when there is none; bit-identical to
    /// [`Arena::closest_obstacle_point_brute`].
    pub fn closest_obstacle_point(&self, p: Vec2) -> Vec2 {
        match self.grid.nearest_segment(&self.segments, p) {
            Some((_, k)) => self.segments[k].closest_point(p),
            None => p,
        }
    }

    /// [`Arena::closest_obstacle_point`] by looking at every edge.
    pub fn closest_obstacle_point_brute(&self, p: Vec2) -> Vec2 {
        match nearest_segment_brute(&self.segments, p) {
            Some((_, k)) => self.segments[k].closest_point(p),
            None => p,
        }
    }

    /// The nearest obstacle-edge and present-target hits along the ray
    /// `origin + t * dir` (`dir` a unit vector), looking only at the grid
    /// cells the ray crosses. Exact whenever the nearer of the two is at most
    /// `limit_t` (a NaN `limit_t` means no limit); beyond it both stay above
    /// `limit_t`. See [`RayHits`].
    pub fn ray_hits(&self, targets_present: &[bool], origin: Vec2, dir: Vec2, limit_t: f64) -> RayHits {
        self.grid.cast(&self.segments, &self.targets, targets_present, origin, dir, limit_t)
    }

    /// Whether `p` lies inside a closed obstacle.
    pub fn inside_obstacle(&self, p: Vec2) -> bool {
        self.obstacles.iter().any(|o| o.polygon.len() >= 3 && point_in_polygon(p, &o.polygon))
    }

    /// The mirror image of this arena in the vertical line `x = axis_x`
    /// (used by the symmetry tests).
    pub fn mirrored_x(&self, axis_x: f64) -> Arena {
        let m = |p: Vec2| Vec2::new(2.0 * axis_x - p.x, p.y);
        let mut a = self.clone();
        for o in &mut a.obstacles {
            for e in &mut o.edges {
                *e = Segment::new(m(e.b), m(e.a));
            }
            for v in &mut o.polygon {
                *v = m(*v);
            }
            o.polygon.reverse();
        }
        a.segments = a.obstacles.iter().flat_map(|o| o.edges.iter().copied()).collect();
        for t in &mut a.targets {
            *t = match *t {
                TargetShape::Disc(d) => TargetShape::Disc(Disc { center: m(d.center), radius: d.radius }),
                TargetShape::Rect { min, max } => TargetShape::Rect {
                    min: Vec2::new(2.0 * axis_x - max.x, min.y),
                    max: Vec2::new(2.0 * axis_x - min.x, max.y),
                },
            };
        }
        a.start = Pose { position: m(self.start.position), heading_rad: std::f64::consts::PI - self.start.heading_rad };
        a.bounds_min = Vec2::new(2.0 * axis_x - self.bounds_max.x, self.bounds_min.y);
        a.bounds_max = Vec2::new(2.0 * axis_x - self.bounds_min.x, self.bounds_max.y);
        a.reindex();
        a
    }
}

#[cfg(test)]
mod tests;
