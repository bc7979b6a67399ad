//! The geometric checks of arena validation that need more than one field:
//! polygons must be simple, and the walls must enclose the start; and the
//! map of where a robot body can go from the start (for random start poses).

use super::{Arena, ArenaError};
use crate::geometry::{Segment, Vec2};

/// Largest number of vertices of one polygon obstacle (the self-intersection
/// check compares every pair of edges).
pub const MAX_POLYGON_VERTICES: usize = 1024;

/// Most cells along one side of the enclosure and reachability grids.
const MAX_FLOOD_CELLS_PER_SIDE: usize = 4096;

fn orient(a: Vec2, b: Vec2, c: Vec2) -> f64 {
    b.minus(a).cross(c.minus(a))
}

/// Whether two closed segments share a point.
pub(super) fn segments_meet(p: &Segment, q: &Segment) -> bool {
    let (o1, o2) = (orient(p.a, p.b, q.a), orient(p.a, p.b, q.b));
    let (o3, o4) = (orient(q.a, q.b, p.a), orient(q.a, q.b, p.b));
    if o1 == 0.0 && o2 == 0.0 {
        // Collinear: they meet if their boxes overlap.
        let overlap = |a: f64, b: f64, c: f64, d: f64| a.min(b) <= c.max(d) && c.min(d) <= a.max(b);
        return overlap(p.a.x, p.b.x, q.a.x, q.b.x) && overlap(p.a.y, p.b.y, q.a.y, q.b.y);
    }
    o1 * o2 <= 0.0 && o3 * o4 <= 0.0
}

/// The first pair of non-adjacent edges of the closed polygon that meet.
pub(super) fn self_intersection(edges: &[Segment]) -> Option<(usize, usize)> {
    let n = edges.len();
    for i in 0..n {
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            if segments_meet(&edges[i], &edges[j]) {
                return Some((i, j));
            }
        }
    }
    None
}

/// A square grid around the arena's bounds with one cell centred on a given
/// point; cells on its border lie outside the bounds.
struct FloodGrid {
    origin: Vec2,
    cell: f64,
    nx: usize,
    ny: usize,
    seed: (usize, usize),
}

impl FloodGrid {
    fn new(arena: &Arena, center: Vec2, cell: f64) -> FloodGrid {
        let (lo, hi) = (arena.bounds_min, arena.bounds_max);
        let left = ((center.x - lo.x) / cell).ceil().max(0.0) as usize + 1;
        let right = ((hi.x - center.x) / cell).ceil().max(0.0) as usize + 1;
        let below = ((center.y - lo.y) / cell).ceil().max(0.0) as usize + 1;
        let above = ((hi.y - center.y) / cell).ceil().max(0.0) as usize + 1;
        let origin = Vec2::new(center.x - (left as f64 + 0.5) * cell, center.y - (below as f64 + 0.5) * cell);
        FloodGrid { origin, cell, nx: left + right + 1, ny: below + above + 1, seed: (left, below) }
    }

    fn cell_box(&self, ix: usize, iy: usize) -> (Vec2, Vec2) {
        let lo = Vec2::new(self.origin.x + ix as f64 * self.cell, self.origin.y + iy as f64 * self.cell);
        (lo, lo.plus(Vec2::new(self.cell, self.cell)))
    }

    fn center(&self, ix: usize, iy: usize) -> Vec2 {
        let (lo, hi) = self.cell_box(ix, iy);
        lo.plus(hi).scale(0.5)
    }

    /// Cells reachable from the seed through 4-neighbours that are not
    /// `blocked`.
    fn flood(&self, blocked: &[bool]) -> Vec<bool> {
        let mut seen = vec![false; self.nx * self.ny];
        let s = self.seed.1 * self.nx + self.seed.0;
        if blocked[s] {
            return seen;
        }
        seen[s] = true;
        let mut stack = vec![s];
        while let Some(c) = stack.pop() {
            let (ix, iy) = (c % self.nx, c / self.nx);
            let mut push = |n: usize| {
                if !blocked[n] && !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            };
            if ix > 0 {
                push(c - 1);
            }
            if ix + 1 < self.nx {
                push(c + 1);
            }
            if iy > 0 {
                push(c - self.nx);
            }
            if iy + 1 < self.ny {
                push(c + self.nx);
            }
        }
        seen
    }
}

/// Checks that the obstacle edges enclose the start: a flood fill from the
/// start's cell over a grid of cells no edge passes through must not reach
/// the grid's border, which lies outside the arena's bounds. Gaps narrower
/// than a cell (the larger of 0.5 d.u. and a 1/1024 of the arena's extent,
/// finer near the start) count as closed.
pub(super) fn check_enclosed(arena: &Arena) -> Result<(), ArenaError> {
    let fail = |why: &str| ArenaError::StartNotEnclosed { source_name: arena.source_name.clone(), why: why.into() };
    let p = arena.start.position;
    let extent = (arena.bounds_max.x - arena.bounds_min.x).max(arena.bounds_max.y - arena.bounds_min.y);
    // The start's own cell must touch no edge, so it is at most 0.7 of the
    // start's distance to the nearest edge wide (its half-diagonal is then
    // below that distance).
    let near = arena.obstacle_distance(p);
    let cell = (extent / 1024.0).max(0.5).min(0.7 * near).max(extent / MAX_FLOOD_CELLS_PER_SIDE as f64);
    if cell.is_nan() || cell <= 0.0 || 0.7 * near < cell {
        return Err(fail("the start lies on or too close to an obstacle edge to tell"));
    }
    let g = FloodGrid::new(arena, p, cell);
    let mut blocked = vec![false; g.nx * g.ny];
    for s in &arena.segments {
        let (a, b) = (s.a, s.b);
        let col = |x: f64| (((x - g.origin.x) / g.cell).floor().max(0.0) as usize).min(g.nx - 1);
        let row = |y: f64| (((y - g.origin.y) / g.cell).floor().max(0.0) as usize).min(g.ny - 1);
        for iy in row(a.y.min(b.y))..=row(a.y.max(b.y)) {
            for ix in col(a.x.min(b.x))..=col(a.x.max(b.x)) {
                let (lo, hi) = g.cell_box(ix, iy);
                if super::grid::segment_touches_box(s, lo, hi, 0.0) {
                    blocked[iy * g.nx + ix] = true;
                }
            }
        }
    }
    let seen = g.flood(&blocked);
    let leaks = (0..g.nx).any(|ix| seen[ix] || seen[(g.ny - 1) * g.nx + ix])
        || (0..g.ny).any(|iy| seen[iy * g.nx] || seen[iy * g.nx + g.nx - 1]);
    if leaks {
        return Err(fail("a path leads from the start out of the arena's bounds"));
    }
    Ok(())
}

/// Where a robot body fits and can get to from the arena's start: the
/// centres of the cells of a square grid that lie at least `clearance` d.u.
/// from every obstacle edge, outside every closed obstacle, and connect to
/// the start's cell through such cells.
#[derive(Clone, Debug)]
pub struct ReachMap {
    /// Centres of the reachable cells, in d.u.
    pub cells: Vec<Vec2>,
    /// The cell side, d.u.
    pub cell_du: f64,
}

impl Arena {
    /// The cells a body `clearance` d.u. clear of every edge can reach from
    /// the start (see [`ReachMap`]); `cell_du` is widened if the grid would
    /// have more than 4096 cells a side. Empty when the start itself has no
    /// such clearance.
    pub fn reachable_cells(&self, clearance: f64, cell_du: f64) -> ReachMap {
        let extent = (self.bounds_max.x - self.bounds_min.x).max(self.bounds_max.y - self.bounds_min.y);
        let cell = cell_du.max(extent / MAX_FLOOD_CELLS_PER_SIDE as f64);
        if !(cell > 0.0 && cell.is_finite() && clearance.is_finite()) {
            return ReachMap { cells: Vec::new(), cell_du: cell };
        }
        let g = FloodGrid::new(self, self.start.position, cell);
        let blocked: Vec<bool> = (0..g.nx * g.ny)
            .map(|c| {
                let p = g.center(c % g.nx, c / g.nx);
                self.obstacle_distance(p) < clearance || self.inside_obstacle(p)
            })
            .collect();
        let seen = g.flood(&blocked);
        let cells = (0..g.nx * g.ny).filter(|&c| seen[c]).map(|c| g.center(c % g.nx, c / g.nx)).collect();
        ReachMap { cells, cell_du: cell }
    }
}
