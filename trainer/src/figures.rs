//! The paper's figures with plotters, as SVG and PNG: Fig. 5/7 (x, y against
//! time with the switching moments; the trajectory coloured by behaviour),
//! Fig. 6 (six reservoir states), Fig. 8 (teacher vs RECNA turning output
//! over 3,000 EE steps), Fig. 4 (the teachers' recorded trajectories) and
//! the teachers' conditioning curves.

use anyhow::{anyhow, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use recna::arena::{Arena, TargetShape};
use recna::collect::Curve;
use recna::protocol::TrajectoryRow;
use recna::Behavior;
use std::ops::Range;
use std::path::Path;

const EE_COLOUR: RGBColor = RGBColor(20, 20, 20);
const TS_COLOUR: RGBColor = RGBColor(230, 120, 0);
const SWITCH_COLOUR: RGBColor = RGBColor(160, 160, 160);
const BLUE_WALL: RGBColor = RGBColor(40, 70, 200);
const YELLOW: RGBColor = RGBColor(235, 200, 0);

/// Panels a row in [`Figure::Grid`].
const GRID_COLUMNS: usize = 5;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the embedded font for bitmap text (once).
fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e:?}")
}

/// What to draw.
pub enum Figure<'a> {
    /// Fig. 5 (E1) or Fig. 7 (E2): coordinates against time, and the map.
    Trajectory { title: &'a str, arena: &'a Arena, rows: &'a [TrajectoryRow] },
    /// Fig. 6: six reservoir states with the switching moments.
    States { rows: &'a [TrajectoryRow], probes: [usize; 6] },
    /// Fig. 8: teacher vs RECNA turning output over EE steps.
    Outputs { teacher: &'a [f64], recna: &'a [f64] },
    /// The teachers' conditioning curves.
    Curves { ee: &'a Curve, ts: &'a Curve },
    /// Trajectories in a grid of arenas (five a row), one panel an arena.
    Grid { title: &'a str, panels: &'a [(&'a Arena, &'a [TrajectoryRow])] },
    /// Fig. 4: the conditioned teachers' recorded trajectories, EE stage
    /// and TS stage, side by side.
    Teachers { title: &'a str, arena: &'a Arena, ee: &'a [TrajectoryRow], ts: &'a [TrajectoryRow] },
}

impl Figure<'_> {
    fn size(&self) -> (u32, u32) {
        match self {
            Figure::Trajectory { .. } => (1400, 520),
            Figure::States { .. } => (1200, 1100),
            Figure::Outputs { .. } => (1200, 620),
            Figure::Curves { .. } => (1000, 420),
            Figure::Teachers { .. } => (1300, 520),
            Figure::Grid { panels, .. } => (1500, 40 + 250 * panels.len().div_ceil(GRID_COLUMNS).max(1) as u32),
        }
    }
}

/// Writes `stem.svg` and `stem.png` in `dir`; a grid of trajectories is
/// written as PNG only (its SVG, one element per trajectory point, runs to
/// megabytes).
pub fn save(dir: &Path, stem: &str, fig: &Figure) -> Result<()> {
    register_font();
    let size = fig.size();
    let svg = dir.join(format!("{stem}.svg"));
    if !matches!(fig, Figure::Grid { .. }) {
        let root = SVGBackend::new(&svg, size).into_drawing_area();
        render(&root, fig)?;
        root.present().map_err(err)?;
    }
    let png = dir.join(format!("{stem}.png"));
    let root = BitMapBackend::new(&png, size).into_drawing_area();
    render(&root, fig)?;
    root.present().map_err(err)?;
    Ok(())
}

fn render<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, fig: &Figure) -> Result<()> {
    root.fill(&WHITE).map_err(err)?;
    match *fig {
        Figure::Grid { title, panels } => {
            let rows = panels.len().div_ceil(GRID_COLUMNS).max(1);
            let area = root.titled(title, ("sans-serif", 22)).map_err(err)?;
            for (cell, (arena, rows_of)) in area.split_evenly((rows, GRID_COLUMNS)).iter().zip(panels) {
                arena_panel(cell, &arena.name, arena, rows_of, false)?;
            }
            Ok(())
        }
        Figure::Teachers { title, arena, ee, ts } => {
            let (a, b) = root.split_horizontally(650);
            arena_panel(&a, &format!("{title} (a) EE teacher, {} steps", ee.len()), arena, ee, false)?;
            arena_panel(&b, &format!("(b) TS teacher, {} steps", ts.len()), arena, ts, false)
        }
        Figure::Trajectory { title, arena, rows } => {
            let xs: Vec<f64> = rows.iter().map(|r| r.x).collect();
            let ys: Vec<f64> = rows.iter().map(|r| r.y).collect();
            let (a, b) = root.split_horizontally(820);
            time_series(
                &a,
                &format!("{title} (a) x (solid), y (dashed)"),
                "d.u.",
                rows,
                &[("x", xs, BLACK, false), ("y", ys, BLACK, true)],
            )?;
            arena_panel(&b, &format!("{title} (b) trajectory"), arena, rows, true)
        }
        Figure::States { rows, probes } => {
            for (k, p) in root.split_evenly((6, 1)).iter().enumerate() {
                let v: Vec<f64> = rows.iter().map(|r| r.probes.map_or(0.0, |p| f64::from(p[k]))).collect();
                let label = format!("unit {}", probes[k]);
                let title = if k == 0 { "Fig. 6: six reservoir states (600 units, E1)" } else { "" };
                time_series(p, title, &label, rows, &[(label.as_str(), v, PALETTE[k], false)])?;
            }
            Ok(())
        }
        Figure::Outputs { teacher, recna } => {
            let (a, b) = root.split_vertically(310);
            turn_panel(
                &a,
                &format!("Fig. 8 (a) INASY EE teacher: mean |step change| {:.2} deg", roughness(teacher)),
                teacher,
                EE_COLOUR,
            )?;
            turn_panel(
                &b,
                &format!("Fig. 8 (b) RECNA, EE selected: mean |step change| {:.2} deg", roughness(recna)),
                recna,
                TS_COLOUR,
            )
        }
        Figure::Curves { ee, ts } => curves_panel(root, ee, ts),
    }
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// An axis range plotters can draw: `lo..hi` when that is finite and not
/// empty, else a unit range (an empty series, e.g. no steps, has none; an
/// empty range makes plotters' tick search loop forever).
fn span(lo: f64, hi: f64) -> Range<f64> {
    if !(lo.is_finite() && hi.is_finite()) {
        0.0..1.0
    } else if hi > lo {
        lo..hi
    } else {
        lo - 0.5..lo + 0.5
    }
}

/// Steps at which the behaviour changes.
fn switches(rows: &[TrajectoryRow]) -> Vec<usize> {
    rows.windows(2).filter(|w| w[0].behavior != w[1].behavior).map(|w| w[1].step).collect()
}

fn time_series<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    ylabel: &str,
    rows: &[TrajectoryRow],
    series: &[(&str, Vec<f64>, RGBColor, bool)],
) -> Result<()> {
    let lo = series.iter().flat_map(|s| s.1.iter()).copied().fold(f64::INFINITY, f64::min);
    let hi = series.iter().flat_map(|s| s.1.iter()).copied().fold(f64::NEG_INFINITY, f64::max);
    let pad = ((hi - lo) * 0.05).max(1e-3);
    let Range { start: lo, end: hi } = span(lo - pad, hi + pad);
    let n = rows.len() as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(span(0.0, n), lo..hi)
        .map_err(err)?;
    chart.configure_mesh().disable_mesh().x_desc("timestep").y_desc(ylabel).draw().map_err(err)?;
    for s in switches(rows) {
        chart
            .draw_series(LineSeries::new(vec![(s as f64, lo), (s as f64, hi)], SWITCH_COLOUR.stroke_width(2)))
            .map_err(err)?;
    }
    for (label, values, colour, dashed) in series {
        let pts: Vec<(f64, f64)> = values.iter().enumerate().map(|(t, v)| (t as f64, *v)).collect();
        let c = *colour;
        if *dashed {
            chart.draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(1))).map_err(err)?
        } else {
            chart.draw_series(LineSeries::new(pts, c.stroke_width(1))).map_err(err)?
        }
        .label(*label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw().map_err(err)?;
    Ok(())
}

fn arena_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    arena: &Arena,
    rows: &[TrajectoryRow],
    legend: bool,
) -> Result<()> {
    let (lo, hi) = (arena.bounds_min, arena.bounds_max);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(lo.x..hi.x, lo.y..hi.y)
        .map_err(err)?;
    chart.configure_mesh().disable_mesh().x_desc("x (d.u.)").y_desc("y (d.u.)").draw().map_err(err)?;
    for o in &arena.obstacles {
        if o.polygon.len() >= 3 {
            chart
                .draw_series(std::iter::once(Polygon::new(
                    o.polygon.iter().map(|p| (p.x, p.y)).collect::<Vec<_>>(),
                    BLUE_WALL.filled(),
                )))
                .map_err(err)?;
        } else {
            for e in &o.edges {
                chart
                    .draw_series(LineSeries::new(vec![(e.a.x, e.a.y), (e.b.x, e.b.y)], BLUE_WALL.stroke_width(3)))
                    .map_err(err)?;
            }
        }
    }
    for t in &arena.targets {
        let pts: Vec<(f64, f64)> = match *t {
            TargetShape::Disc(d) => (0..32)
                .map(|k| {
                    let a = k as f64 / 32.0 * std::f64::consts::TAU;
                    (d.center.x + d.radius * a.cos(), d.center.y + d.radius * a.sin())
                })
                .collect(),
            TargetShape::Rect { min, max } => vec![(min.x, min.y), (max.x, min.y), (max.x, max.y), (min.x, max.y)],
        };
        chart.draw_series(std::iter::once(Polygon::new(pts, YELLOW.filled()))).map_err(err)?;
    }
    let mut start = 0;
    while start < rows.len() {
        let b = rows[start].behavior;
        let mut end = start;
        while end < rows.len() && rows[end].behavior == b {
            end += 1;
        }
        let pts: Vec<(f64, f64)> = rows[start..(end + 1).min(rows.len())].iter().map(|r| (r.x, r.y)).collect();
        let colour = if b == Behavior::Ee { EE_COLOUR } else { TS_COLOUR };
        chart.draw_series(LineSeries::new(pts, colour.stroke_width(1))).map_err(err)?;
        start = end;
    }
    if !legend {
        return Ok(());
    }
    for (label, c) in [("EE selected", EE_COLOUR), ("TS selected", TS_COLOUR)] {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())
            .map_err(err)?
            .label(label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw().map_err(err)?;
    Ok(())
}

/// Mean absolute change of a signal from one step to the next.
pub fn roughness(v: &[f64]) -> f64 {
    if v.len() < 2 {
        return 0.0;
    }
    v.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() / (v.len() - 1) as f64
}

fn turn_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, title: &str, v: &[f64], c: RGBColor) -> Result<()> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(50)
        .build_cartesian_2d(span(0.0, v.len() as f64), -16f64..16f64)
        .map_err(err)?;
    chart.configure_mesh().disable_mesh().x_desc("timestep").y_desc("turn (deg)").draw().map_err(err)?;
    chart
        .draw_series(LineSeries::new(v.iter().enumerate().map(|(t, y)| (t as f64, *y)), c.stroke_width(1)))
        .map_err(err)?;
    Ok(())
}

fn curves_panel<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, ee: &Curve, ts: &Curve) -> Result<()> {
    let blocks = ee.collisions.len().max(ts.collisions.len());
    let top = ee
        .collisions
        .iter()
        .chain(&ts.collisions)
        .chain(&ts.captures)
        .chain(&ee.captures)
        .copied()
        .max()
        .unwrap_or(1)
        .max(1) as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(format!("Teacher conditioning in E1: events per {} steps", ee.block_steps), ("sans-serif", 18))
        .margin(8)
        .x_label_area_size(30)
        .y_label_area_size(40)
        .build_cartesian_2d(span(0.0, blocks as f64), 0f64..top * 1.1)
        .map_err(err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("conditioning block ({} steps)", ee.block_steps))
        .y_desc("count")
        .draw()
        .map_err(err)?;
    let lines: [(&str, &Vec<u64>, RGBColor, bool); 4] = [
        ("EE collisions", &ee.collisions, EE_COLOUR, false),
        ("EE captures (aversive)", &ee.captures, EE_COLOUR, true),
        ("TS collisions", &ts.collisions, TS_COLOUR, false),
        ("TS captures", &ts.captures, TS_COLOUR, true),
    ];
    for (label, v, c, dashed) in lines {
        let pts: Vec<(f64, f64)> = v.iter().enumerate().map(|(k, &n)| (k as f64 + 0.5, n as f64)).collect();
        if dashed {
            chart.draw_series(DashedLineSeries::new(pts, 6, 4, c.stroke_width(2))).map_err(err)?
        } else {
            chart.draw_series(LineSeries::new(pts, c.stroke_width(2))).map_err(err)?
        }
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart.configure_series_labels().background_style(WHITE.mix(0.85)).border_style(BLACK).draw().map_err(err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::span;

    #[test]
    fn axis_ranges_are_never_empty() {
        assert_eq!(span(0.0, 5.0), 0.0..5.0);
        assert_eq!(span(0.0, 0.0), -0.5..0.5);
        assert_eq!(span(3.0, 1.0), 2.5..3.5);
        assert_eq!(span(f64::INFINITY, f64::NEG_INFINITY), 0.0..1.0);
        assert_eq!(span(f64::NAN, 1.0), 0.0..1.0);
    }
}
