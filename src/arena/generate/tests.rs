//! The generator's guarantees, checked on the loaded arenas of many seeds.

use super::*;
use crate::arena::TargetShape;

/// The first four obstacles are the walls.
const WALLS: usize = 4;

fn gen(seed: u64) -> GeneratedArena {
    generate_json(seed, &GeneratorConfig::default()).unwrap_or_else(|e| panic!("seed {seed}: {e}"))
}

/// Every guarantee of the README's "Generated arenas", checked on the
/// loaded arena with the loader's own geometry.
fn check_guarantees(seed: u64, cfg: &GeneratorConfig, g: &GeneratedArena) {
    let a = &g.arena;
    assert_eq!(a.name, format!("gen-{seed}"));
    // Load the bytes again, as a file would be.
    let again = Arena::from_json(&g.json, "again").unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    assert_eq!(again.obstacles, a.obstacles);
    let inner = a.obstacles.len() - WALLS;
    let boxes = g.spec.obstacles.iter().skip(WALLS).filter(|o| matches!(o, ObstacleSpec::Box(_))).count();
    assert!((cfg.boxes[0]..=cfg.boxes[1]).contains(&boxes), "seed {seed}: {boxes} boxes");
    assert!((cfg.polygons[0]..=cfg.polygons[1]).contains(&(inner - boxes)), "seed {seed}");
    // Corridors between obstacles, and between obstacles and walls.
    for i in WALLS..a.obstacles.len() {
        for j in 0..i {
            let gap = obstacle_gap(&a.obstacles[i], &a.obstacles[j]);
            assert!(gap >= cfg.corridor_du, "seed {seed}: obstacles {i} and {j} are {gap} d.u. apart");
        }
    }
    // A clear start.
    a.check_start_clearance(cfg.robot_radius_du).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    assert!(a.obstacle_distance(a.start.position) >= cfg.start_clearance_du(), "seed {seed}");
    assert!(!a.inside_obstacle(a.start.position), "seed {seed}");
    // Two targets, apart, each touched from a cell reachable from the start.
    assert_eq!(a.targets.len(), 2);
    let reach = a.reachable_cells(cfg.robot_radius_du, 1.0);
    for (k, t) in a.targets.iter().enumerate() {
        let TargetShape::Disc(d) = t else { panic!("seed {seed}: target {k} is not a disc") };
        assert_eq!(d.radius, cfg.target_radius_du);
        assert!(a.obstacle_distance(d.center) >= cfg.target_clearance_du() - 0.01, "seed {seed}: target {k}");
        let touch = d.radius + cfg.robot_radius_du;
        assert!(
            reach.cells.iter().any(|c| c.minus(d.center).length() < touch),
            "seed {seed}: target {k} at {:?} is not reachable from the start",
            d.center
        );
    }
    let diagonal = (a.bounds_max.x - a.bounds_min.x - 2.0 * cfg.wall_du)
        .hypot(a.bounds_max.y - a.bounds_min.y - 2.0 * cfg.wall_du);
    let sep = a.targets[0].center().minus(a.targets[1].center()).length();
    assert!(sep >= cfg.target_separation * diagonal - 0.02, "seed {seed}: targets {sep} d.u. apart");
}

#[test]
fn three_hundred_seeds_load_and_keep_every_guarantee() {
    let cfg = GeneratorConfig::default();
    let mut polygons = 0;
    for seed in 0..300 {
        let g = gen(seed);
        check_guarantees(seed, &cfg, &g);
        polygons += g.spec.obstacles.iter().filter(|o| matches!(o, ObstacleSpec::Polygon(_))).count();
    }
    // The default draws 0 to 2 polygons: some seeds must have them.
    assert!(polygons > 100, "{polygons} polygons in 300 arenas");
}

#[test]
fn a_crowded_config_with_ranges_still_keeps_the_guarantees() {
    let cfg = GeneratorConfig {
        width_du: [200.0, 320.0],
        height_du: [150.0, 240.0],
        boxes: [2, 4],
        polygons: [1, 3],
        corridor_du: 12.0,
        ..GeneratorConfig::default()
    };
    for seed in 0..40 {
        let g = generate_json(seed, &cfg).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        check_guarantees(seed, &cfg, &g);
        let w = g.arena.bounds_max.x - g.arena.bounds_min.x - 2.0 * cfg.wall_du;
        assert!((200.0..=320.0).contains(&w), "seed {seed}: width {w}");
    }
}

/// Targets far apart (the E2-like rooms of the large-room screens:
/// 320 x 240, at least 0.8 of the diagonal apart, E2's own being 0.82) land
/// in opposite quarters of the room and keep every other guarantee.
#[test]
fn far_apart_targets_land_in_opposite_corners() {
    let cfg =
        GeneratorConfig { width_du: [320.0; 2], height_du: [240.0; 2], target_separation: 0.8, ..Default::default() };
    for seed in 0..30 {
        let g = generate_json(seed, &cfg).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        check_guarantees(seed, &cfg, &g);
        let (a, b) = (g.arena.targets[0].center(), g.arena.targets[1].center());
        // 320 d.u. apart, each at least 11 d.u. from the walls: |dx| <= 298
        // forces |dy| >= 117 and |dy| <= 218 forces |dx| >= 234, more than
        // either half of the room holds.
        let lo = g.arena.bounds_min;
        let (x0, y0) = (lo.x + cfg.wall_du, lo.y + cfg.wall_du);
        let corner = |c: crate::geometry::Vec2| ((c.x - x0) > 160.0, (c.y - y0) > 120.0);
        let (ca, cb) = (corner(a), corner(b));
        assert!(ca.0 != cb.0 && ca.1 != cb.1, "seed {seed}: targets at {a:?} and {b:?}");
    }
}

#[test]
fn same_seed_same_bytes_different_seeds_differ() {
    let a = gen(11);
    assert_eq!(a.json, gen(11).json);
    let b = gen(12);
    assert_ne!(a.json, b.json);
    assert_ne!(a.spec.obstacles, b.spec.obstacles);
    // Pinned, so that a change of the distribution (or a platform that
    // draws differently) is noticed; re-pin on purpose only.
    let mut h = crate::Fnv1a::default();
    h.write(gen(1).json.as_bytes());
    assert_eq!(format!("{:016x}", h.finish()), PINNED_SEED_1);
}

/// FNV-1a of `gen(1).json`.
const PINNED_SEED_1: &str = "cd1f43852f3a4eb3";

#[test]
fn a_config_that_cannot_fit_fails_after_bounded_attempts() {
    // Thirty large boxes cannot keep 24 d.u. corridors in a 240 x 180 room.
    let cfg = GeneratorConfig { boxes: [30, 30], box_side_du: [50.0, 60.0], ..GeneratorConfig::default() };
    let t0 = std::time::Instant::now();
    match generate(5, &cfg) {
        Err(GenerateError::Exhausted { seed: 5, attempts, last }) => {
            assert_eq!(attempts, MAX_ATTEMPTS);
            assert!(last.contains("did not fit"), "{last}");
        }
        other => panic!("expected Exhausted, got {other:?}"),
    }
    assert!(t0.elapsed().as_secs() < 30, "took {:?}", t0.elapsed());
}

#[test]
fn impossible_configs_are_refused_before_any_draw() {
    let d = GeneratorConfig::default();
    let refused = |cfg: GeneratorConfig, field: &str| match cfg.validate() {
        Err(GenerateError::Config { field: f, .. }) => assert_eq!(f, field),
        other => panic!("expected a Config error on {field}, got {other:?}"),
    };
    refused(GeneratorConfig { corridor_du: 11.9, ..d.clone() }, "corridor_du");
    refused(GeneratorConfig { width_du: [60.0, 100.0], ..d.clone() }, "width_du");
    refused(GeneratorConfig { height_du: [200.0, 100.0], ..d.clone() }, "height_du");
    refused(GeneratorConfig { boxes: [3, 1], ..d.clone() }, "boxes");
    refused(GeneratorConfig { polygon_vertices: [2, 5], ..d.clone() }, "polygon_vertices");
    refused(GeneratorConfig { box_side_du: [f64::NAN, 5.0], ..d.clone() }, "box_side_du");
    refused(GeneratorConfig { target_separation: 1.0, ..d.clone() }, "target_separation");
    // A room one corridor too narrow for the smallest box asked for.
    refused(
        GeneratorConfig { width_du: [80.0, 80.0], boxes: [1, 1], box_side_du: [40.0, 50.0], ..d.clone() },
        "width_du",
    );
    assert!(matches!(generate(1, &GeneratorConfig { corridor_du: 0.0, ..d }), Err(GenerateError::Config { .. })));
}

#[test]
fn segment_gap_is_zero_when_crossing_and_the_end_distance_otherwise() {
    let s = |a: (f64, f64), b: (f64, f64)| Segment::new(Vec2::new(a.0, a.1), Vec2::new(b.0, b.1));
    assert_eq!(segment_gap(&s((0.0, 0.0), (10.0, 0.0)), &s((5.0, -1.0), (5.0, 1.0))), 0.0);
    assert_eq!(segment_gap(&s((0.0, 0.0), (10.0, 0.0)), &s((5.0, 3.0), (5.0, 9.0))), 3.0);
    assert_eq!(segment_gap(&s((0.0, 0.0), (10.0, 0.0)), &s((13.0, 4.0), (20.0, 4.0))), 5.0);
    // A box nested in another is at distance 0.
    let sq =
        |lo: f64, hi: f64| closed(vec![Vec2::new(lo, lo), Vec2::new(hi, lo), Vec2::new(hi, hi), Vec2::new(lo, hi)]);
    assert_eq!(obstacle_gap(&sq(0.0, 10.0), &sq(4.0, 6.0)), 0.0);
    assert_eq!(obstacle_gap(&sq(0.0, 10.0), &sq(13.0, 20.0)), 3.0f64.hypot(3.0));
}
