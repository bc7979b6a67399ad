//! A uniform grid over the arena's bounds that lists, for each cell, the
//! obstacle edges and targets that come near it, so that ray casts and
//! nearest-obstacle queries look only at what is near.
//!
//! The grid only *selects* candidates; each candidate's distance is computed
//! with the same functions as the brute-force loops (`Segment::ray_hit`,
//! `TargetShape::ray_hit`, `Segment::closest_point`), and the same minimum is
//! taken, so the answers are bit-identical to looking at everything. Two
//! tolerances keep the selection conservative under rounding: every shape is
//! listed in each cell it comes within `pad` of, and a search stops only once
//! the next cell is more than `pad` beyond the best candidate found.

use super::TargetShape;
use crate::geometry::{Segment, Vec2};

/// Most cells along one side of the grid.
const MAX_CELLS_PER_SIDE: usize = 1024;

/// Cells per listed obstacle edge the grid aims for.
const CELLS_PER_EDGE: f64 = 2.0;

/// The grid: cell lists in compressed rows (`*_start[c]..*_start[c + 1]`
/// indexes `*_items` for cell `c = iy * nx + ix`), each list in ascending
/// index order.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    origin: Vec2,
    cell: f64,
    nx: usize,
    ny: usize,
    pad: f64,
    seg_start: Vec<u32>,
    seg_items: Vec<u32>,
    tgt_start: Vec<u32>,
    tgt_items: Vec<u32>,
}

/// The nearest hits along a ray, as found by
/// [`Arena::ray_hits`](super::Arena::ray_hits) (which walks the grid).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHits {
    /// Smallest `t` at which the ray meets an obstacle edge (infinite if none
    /// was found within the limit).
    pub obstacle_t: f64,
    /// Smallest `t` at which the ray meets a present target (infinite if none
    /// was found within the limit).
    pub target_t: f64,
}

/// Whether the segment comes within `pad` of the box `[lo, hi]`
/// (Liang-Barsky clip of the segment against the padded box).
pub(super) fn segment_touches_box(s: &Segment, lo: Vec2, hi: Vec2, pad: f64) -> bool {
    let d = s.b.minus(s.a);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-d.x, s.a.x - (lo.x - pad)),
        (d.x, (hi.x + pad) - s.a.x),
        (-d.y, s.a.y - (lo.y - pad)),
        (d.y, (hi.y + pad) - s.a.y),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    t0 <= t1
}

fn target_box(t: &TargetShape) -> (Vec2, Vec2) {
    match *t {
        TargetShape::Disc(d) => {
            let r = Vec2::new(d.radius, d.radius);
            (d.center.minus(r), d.center.plus(r))
        }
        TargetShape::Rect { min, max } => (min, max),
    }
}

/// Compressed rows from per-cell lists.
fn compress(lists: Vec<Vec<u32>>) -> (Vec<u32>, Vec<u32>) {
    let mut start = Vec::with_capacity(lists.len() + 1);
    let mut items = Vec::new();
    start.push(0);
    for l in lists {
        items.extend_from_slice(&l);
        start.push(items.len() as u32);
    }
    (start, items)
}

impl Grid {
    /// Builds the grid over `[lo, hi]` for these edges and targets.
    pub fn build(segments: &[Segment], targets: &[TargetShape], lo: Vec2, hi: Vec2) -> Grid {
        let extent = (hi.x - lo.x).max(hi.y - lo.y).max(1e-9);
        let magnitude = lo.x.abs().max(lo.y.abs()).max(hi.x.abs()).max(hi.y.abs());
        // Far above the rounding error of any distance in an arena of this
        // size and place (about 1e-16 of them), far below any feature.
        let pad = (extent * 1e-7).max(magnitude * 1e-11);
        let (w, h) = ((hi.x - lo.x).max(pad), (hi.y - lo.y).max(pad));
        let wanted = (CELLS_PER_EDGE * segments.len().max(1) as f64).max(1.0);
        let mut cell = (w * h / wanted).sqrt();
        let side = MAX_CELLS_PER_SIDE as f64;
        cell = cell.max(w / side).max(h / side).max(extent * 1e-6);
        let nx = ((w / cell).ceil() as usize).clamp(1, MAX_CELLS_PER_SIDE);
        let ny = ((h / cell).ceil() as usize).clamp(1, MAX_CELLS_PER_SIDE);
        let mut g = Grid {
            origin: lo,
            cell,
            nx,
            ny,
            pad,
            seg_start: Vec::new(),
            seg_items: Vec::new(),
            tgt_start: Vec::new(),
            tgt_items: Vec::new(),
        };
        let mut seg_lists = vec![Vec::new(); nx * ny];
        for (k, s) in segments.iter().enumerate() {
            let (a, b) = (s.a, s.b);
            let (blo, bhi) = (Vec2::new(a.x.min(b.x), a.y.min(b.y)), Vec2::new(a.x.max(b.x), a.y.max(b.y)));
            g.for_cells_near(blo, bhi, |ix, iy, clo, chi| {
                if segment_touches_box(s, clo, chi, pad) {
                    seg_lists[iy * nx + ix].push(k as u32);
                }
            });
        }
        let mut tgt_lists = vec![Vec::new(); nx * ny];
        for (k, t) in targets.iter().enumerate() {
            let (blo, bhi) = target_box(t);
            g.for_cells_near(blo, bhi, |ix, iy, _, _| tgt_lists[iy * nx + ix].push(k as u32));
        }
        (g.seg_start, g.seg_items) = compress(seg_lists);
        (g.tgt_start, g.tgt_items) = compress(tgt_lists);
        g
    }

    /// Calls `f(ix, iy, cell_lo, cell_hi)` for each cell within `pad` of the
    /// box `[lo, hi]`.
    fn for_cells_near(&self, lo: Vec2, hi: Vec2, mut f: impl FnMut(usize, usize, Vec2, Vec2)) {
        let (x0, x1) = (self.col(lo.x - self.pad), self.col(hi.x + self.pad));
        let (y0, y1) = (self.row(lo.y - self.pad), self.row(hi.y + self.pad));
        for iy in y0..=y1 {
            for ix in x0..=x1 {
                let clo = Vec2::new(self.x_at(ix), self.y_at(iy));
                let chi = Vec2::new(self.x_at(ix + 1), self.y_at(iy + 1));
                f(ix, iy, clo, chi);
            }
        }
    }

    fn x_at(&self, ix: usize) -> f64 {
        self.origin.x + ix as f64 * self.cell
    }

    fn y_at(&self, iy: usize) -> f64 {
        self.origin.y + iy as f64 * self.cell
    }

    /// The column holding `x`, clamped to the grid.
    fn col(&self, x: f64) -> usize {
        let c = ((x - self.origin.x) / self.cell).floor();
        if c.is_nan() || c < 0.0 {
            0
        } else {
            (c as usize).min(self.nx - 1)
        }
    }

    fn row(&self, y: f64) -> usize {
        let c = ((y - self.origin.y) / self.cell).floor();
        if c.is_nan() || c < 0.0 {
            0
        } else {
            (c as usize).min(self.ny - 1)
        }
    }

    fn segs(&self, c: usize) -> &[u32] {
        &self.seg_items[self.seg_start[c] as usize..self.seg_start[c + 1] as usize]
    }

    fn tgts(&self, c: usize) -> &[u32] {
        &self.tgt_items[self.tgt_start[c] as usize..self.tgt_start[c + 1] as usize]
    }

    /// The nearest obstacle-edge hit and present-target hit along the ray
    /// `origin + t * dir`. Every hit with `t <= min(best, limit_t)` is looked
    /// at, so the smaller of the two minima, and which kind it is, are
    /// exactly what a loop over everything gives whenever that minimum is at
    /// most `limit_t`; beyond it, the minima may be larger than the true
    /// ones but stay above `limit_t`. A `limit_t` that is not a number
    /// means no limit.
    pub fn cast(
        &self,
        segments: &[Segment],
        targets: &[TargetShape],
        targets_present: &[bool],
        origin: Vec2,
        dir: Vec2,
        limit_t: f64,
    ) -> RayHits {
        let mut hits = RayHits { obstacle_t: f64::INFINITY, target_t: f64::INFINITY };
        if !(origin.is_finite() && dir.is_finite()) {
            return self.cast_all(segments, targets, targets_present, origin, dir);
        }
        // Clip the ray to the grid's box, padded: nothing lies outside it.
        let lo = Vec2::new(self.origin.x - self.pad, self.origin.y - self.pad);
        let hi = Vec2::new(self.x_at(self.nx) + self.pad, self.y_at(self.ny) + self.pad);
        let (mut t_in, mut t_out) = (0.0f64, f64::INFINITY);
        for (o, d, l, h) in [(origin.x, dir.x, lo.x, hi.x), (origin.y, dir.y, lo.y, hi.y)] {
            if d == 0.0 {
                if o < l || o > h {
                    return hits;
                }
            } else {
                let (a, b) = ((l - o) / d, (h - o) / d);
                t_in = t_in.max(a.min(b));
                t_out = t_out.min(a.max(b));
            }
        }
        if t_in > t_out {
            return hits;
        }
        let start = origin.plus(dir.scale(t_in));
        let (mut ix, mut iy) = (self.col(start.x), self.row(start.y));
        loop {
            let c = iy * self.nx + ix;
            for &k in self.segs(c) {
                if let Some(t) = segments[k as usize].ray_hit(origin, dir) {
                    if t < hits.obstacle_t {
                        hits.obstacle_t = t;
                    }
                }
            }
            for &k in self.tgts(c) {
                let k = k as usize;
                if targets_present.get(k).copied().unwrap_or(false) {
                    if let Some(t) = targets[k].ray_hit(origin, dir) {
                        if t < hits.target_t {
                            hits.target_t = t;
                        }
                    }
                }
            }
            // Where the ray leaves this cell, and through which side.
            let tx = exit_t(self.x_at(ix), self.x_at(ix + 1), origin.x, dir.x);
            let ty = exit_t(self.y_at(iy), self.y_at(iy + 1), origin.y, dir.y);
            let exit = tx.min(ty);
            let best = hits.obstacle_t.min(hits.target_t).min(limit_t);
            if exit.is_nan() || exit > best + self.pad {
                break;
            }
            let moved = if tx <= ty {
                step_cell(&mut ix, self.nx, dir.x > 0.0)
            } else {
                step_cell(&mut iy, self.ny, dir.y > 0.0)
            };
            if !moved {
                break;
            }
        }
        hits
    }

    /// Every candidate, for rays the grid cannot walk (non-finite input).
    fn cast_all(
        &self,
        segments: &[Segment],
        targets: &[TargetShape],
        targets_present: &[bool],
        origin: Vec2,
        dir: Vec2,
    ) -> RayHits {
        let mut hits = RayHits { obstacle_t: f64::INFINITY, target_t: f64::INFINITY };
        for s in segments {
            if let Some(t) = s.ray_hit(origin, dir) {
                if t < hits.obstacle_t {
                    hits.obstacle_t = t;
                }
            }
        }
        for (t, _) in targets.iter().zip(targets_present).filter(|(_, &p)| p) {
            if let Some(d) = t.ray_hit(origin, dir) {
                if d < hits.target_t {
                    hits.target_t = d;
                }
            }
        }
        hits
    }

    /// The obstacle edge nearest to `p` as (distance, index), ties going to
    /// the lowest index, as a loop over all edges in order with a strict `<`
    /// gives; `None` when there are no edges.
    pub fn nearest_segment(&self, segments: &[Segment], p: Vec2) -> Option<(f64, usize)> {
        if !p.is_finite() {
            return nearest_segment_brute(segments, p);
        }
        let (cx, cy) = (self.col(p.x), self.row(p.y));
        // (distance, index); usize::MAX while nothing is nearer than infinity.
        let mut best = (f64::INFINITY, usize::MAX);
        let consider = |k: usize, best: &mut (f64, usize)| {
            let d = segments[k].closest_point(p).minus(p).length();
            if d < best.0 || (d == best.0 && k < best.1 && best.1 != usize::MAX) {
                *best = (d, k);
            }
        };
        let max_r = self.nx.max(self.ny);
        for r in 0..=max_r {
            // Cells not yet looked at lie outside the block of rings < r;
            // sides at the grid's edge have nothing beyond them.
            if r > 0 {
                let r1 = r - 1;
                let mut lb = f64::INFINITY;
                if cx >= r {
                    lb = lb.min(p.x - self.x_at(cx - r1));
                }
                if cx + r < self.nx {
                    lb = lb.min(self.x_at(cx + r) - p.x);
                }
                if cy >= r {
                    lb = lb.min(p.y - self.y_at(cy - r1));
                }
                if cy + r < self.ny {
                    lb = lb.min(self.y_at(cy + r) - p.y);
                }
                if lb == f64::INFINITY {
                    break;
                }
                if lb > best.0 + self.pad {
                    break;
                }
            }
            let (x0, x1) = (cx.saturating_sub(r), (cx + r).min(self.nx - 1));
            let (y0, y1) = (cy.saturating_sub(r), (cy + r).min(self.ny - 1));
            for iy in y0..=y1 {
                let on_edge_row = iy + r == cy || iy == cy + r;
                for ix in x0..=x1 {
                    if !on_edge_row && ix + r != cx && ix != cx + r {
                        continue;
                    }
                    for &k in self.segs(iy * self.nx + ix) {
                        consider(k as usize, &mut best);
                    }
                }
            }
        }
        (best.1 != usize::MAX).then_some(best)
    }
}

/// [`Grid::nearest_segment`] by looking at every edge.
pub fn nearest_segment_brute(segments: &[Segment], p: Vec2) -> Option<(f64, usize)> {
    let mut best = (f64::INFINITY, usize::MAX);
    for (k, s) in segments.iter().enumerate() {
        let d = s.closest_point(p).minus(p).length();
        if d < best.0 {
            best = (d, k);
        }
    }
    (best.1 != usize::MAX).then_some(best)
}

/// The ray parameter at which a ray from `o` with direction component `d`
/// leaves the cell span [lo, hi] along one axis (infinite when parallel).
fn exit_t(lo: f64, hi: f64, o: f64, d: f64) -> f64 {
    if d > 0.0 {
        (hi - o) / d
    } else if d < 0.0 {
        (lo - o) / d
    } else {
        f64::INFINITY
    }
}

/// Moves a cell index one step up or down an axis of `n` cells; false when
/// that would leave the grid.
fn step_cell(i: &mut usize, n: usize, up: bool) -> bool {
    if up {
        if *i + 1 == n {
            return false;
        }
        *i += 1;
    } else {
        if *i == 0 {
            return false;
        }
        *i -= 1;
    }
    true
}
