use super::*;

const SQUARE: &str = r#"{
  "name": "square",
  "start": {"x": 50, "y": 50, "heading_deg": 0},
  "obstacles": [
    {"box": {"min": [-5, -5], "max": [105, 0]}},
    {"box": {"min": [-5, 100], "max": [105, 105]}},
    {"box": {"min": [-5, 0], "max": [0, 100]}},
    {"box": {"min": [100, 0], "max": [105, 100]}}
  ],
  "targets": [{"disc": {"center": [80, 80], "radius": 5}}]
}"#;

fn with(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(SQUARE).unwrap();
    edit(&mut v);
    v.to_string()
}

#[test]
fn a_valid_arena_loads_with_its_bounds() {
    let a = Arena::from_json(SQUARE, "square.json").unwrap();
    assert_eq!(a.segments.len(), 16);
    assert_eq!(a.bounds_min, Vec2::new(-5.0, -5.0));
    assert_eq!(a.bounds_max, Vec2::new(105.0, 105.0));
    a.check_start_clearance(3.0).unwrap();
}

#[test]
fn shipped_arenas_load() {
    for name in ["e1", "e2", "e3"] {
        let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("assets/arenas/{name}.json"));
        let a = Arena::load(&path).unwrap_or_else(|e| panic!("{e}"));
        a.check_start_clearance(crate::robot::RobotConfig::default().radius_du).unwrap();
        assert_eq!(a.targets.len(), 2, "{name}");
    }
}

fn err(text: &str) -> String {
    Arena::from_json(text, "bad.json").unwrap_err().to_string()
}

#[test]
fn unknown_field_is_named() {
    let e = err(&with(|v| v["colour"] = "red".into()));
    assert!(e.contains("bad.json") && e.contains("unknown field `colour`"), "{e}");
}

#[test]
fn missing_start_is_named() {
    let e = err(&with(|v| {
        v.as_object_mut().unwrap().remove("start");
    }));
    assert!(e.contains("missing field `start`"), "{e}");
}

#[test]
fn no_targets_is_refused() {
    let e = err(&with(|v| v["targets"] = serde_json::json!([])));
    assert!(e.contains("`targets` is empty"), "{e}");
}

#[test]
fn start_inside_an_obstacle_is_refused() {
    let e = err(&with(|v| v["start"] = serde_json::json!({"x": 102, "y": 50, "heading_deg": 0})));
    assert!(e.contains("obstacles[3]"), "{e}");
}

#[test]
fn start_touching_a_wall_is_refused() {
    let text = with(|v| v["start"] = serde_json::json!({"x": 1.5, "y": 50, "heading_deg": 0}));
    let a = Arena::from_json(&text, "bad.json").unwrap();
    let e = a.check_start_clearance(3.0).unwrap_err().to_string();
    assert!(e.contains("overlaps `obstacles[2]`"), "{e}");
}

#[test]
fn degenerate_and_non_finite_geometry_is_named() {
    let e = err(&with(|v| v["obstacles"][1] = serde_json::json!({"box": {"min": [5, 5], "max": [5, 9]}})));
    assert!(e.contains("obstacles[1].box") && e.contains("degenerate"), "{e}");
    let e = err(&with(|v| v["obstacles"][0] = serde_json::json!({"segment": [[1, 1], [1, 1]]})));
    assert!(e.contains("obstacles[0].segment"), "{e}");
    let e = err(&with(|v| v["obstacles"][0] = serde_json::json!({"polygon": [[0, 0], [1, 1], [2, 2]]})));
    assert!(e.contains("no area"), "{e}");
    let e = err(&with(|v| v["targets"][0] = serde_json::json!({"disc": {"center": [10, 10], "radius": -1}})));
    assert!(e.contains("targets[0].disc.radius"), "{e}");
    // JSON has no NaN, but a huge literal overflows to infinity.
    let e = err(&SQUARE.replace("\"x\": 50", "\"x\": 1e999"));
    assert!(e.contains("start.x") || e.contains("bad.json"), "{e}");
}

#[test]
fn malformed_json_reports_line_and_column() {
    let e = err("{\n  \"name\": \"x\",\n  oops\n}");
    assert!(e.contains("line 3"), "{e}");
}

fn shipped(name: &str) -> Arena {
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("assets/arenas/{name}.json"));
    Arena::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

/// A walled `size` x `size` room with `n` random obstacles (boxes, triangles,
/// segments) and targets (discs, boxes, some flush against an obstacle), all
/// on an integer lattice so that exact ties between hits are common.
pub(crate) fn random_arena(seed: u64, n: usize, size: f64) -> Arena {
    use crate::rng::Rng;
    let mut rng = Rng::seed_from_u64(seed);
    let mut at = |lo: f64, hi: f64| (lo + rng.uniform() * (hi - lo)).floor();
    let (cx, cy) = (size / 2.0, size / 2.0);
    let mut obstacles = vec![
        ObstacleSpec::Box(BoxSpec { min: [-5.0, -5.0], max: [size + 5.0, 0.0] }),
        ObstacleSpec::Box(BoxSpec { min: [-5.0, size], max: [size + 5.0, size + 5.0] }),
        ObstacleSpec::Box(BoxSpec { min: [-5.0, 0.0], max: [0.0, size] }),
        ObstacleSpec::Box(BoxSpec { min: [size, 0.0], max: [size + 5.0, size] }),
    ];
    let mut targets = Vec::new();
    let clear_of_start =
        |lo: [f64; 2], hi: [f64; 2]| hi[0] < cx - 10.0 || lo[0] > cx + 10.0 || hi[1] < cy - 10.0 || lo[1] > cy + 10.0;
    while obstacles.len() < n + 4 {
        let (x, y) = (at(1.0, size - 20.0), at(1.0, size - 20.0));
        let (w, h) = (at(1.0, 15.0), at(1.0, 15.0));
        if !clear_of_start([x, y], [x + w, y + h]) {
            continue;
        }
        let kind = at(0.0, 10.0) as u32;
        obstacles.push(match kind {
            0..=5 => ObstacleSpec::Box(BoxSpec { min: [x, y], max: [x + w, y + h] }),
            6 | 7 => ObstacleSpec::Polygon(vec![[x, y], [x + w, y], [x, y + h]]),
            _ => ObstacleSpec::Segment([[x, y], [x + w, y + h]]),
        });
        if kind == 0 && targets.len() < 8 {
            // Flush against the box's right side: ties between an edge hit
            // and a target hit.
            targets.push(TargetSpec::Box(BoxSpec { min: [x + w, y], max: [x + w + 3.0, y + h] }));
        }
    }
    for _ in 0..4 {
        let (x, y) = (at(5.0, size - 5.0), at(5.0, size - 5.0));
        if clear_of_start([x - 3.0, y - 3.0], [x + 3.0, y + 3.0]) {
            targets.push(TargetSpec::Disc(DiscSpec { center: [x, y], radius: at(1.0, 4.0) }));
        }
    }
    targets.push(TargetSpec::Disc(DiscSpec { center: [cx + 20.0, cy], radius: 3.0 }));
    let spec = ArenaSpec {
        name: format!("random-{seed}"),
        description: String::new(),
        start: StartSpec { x: cx, y: cy, heading_deg: 0.0 },
        obstacles,
        targets,
    };
    Arena::from_spec(&spec, "random.json").unwrap_or_else(|e| panic!("{e}"))
}

/// Grid and brute force agree bit for bit on rays and nearest points drawn
/// around `a`; returns how many rays hit each kind (so callers can check the
/// draw exercised both).
fn compare_with_brute(a: &Arena, seed: u64, n: usize) -> [usize; 3] {
    use crate::robot::{cast, cast_brute, Hit, RobotConfig};
    let mut rng = crate::rng::Rng::seed_from_u64(seed);
    let (lo, hi) = (a.bounds_min, a.bounds_max);
    let (w, h) = (hi.x - lo.x, hi.y - lo.y);
    let vertices: Vec<Vec2> = a.segments.iter().map(|s| s.a).collect();
    let configs = [
        RobotConfig::default(),
        RobotConfig { sensor_range_du: 20.0, ..Default::default() },
        RobotConfig { sensor_range_du: 1e9, radius_du: 0.0, ..Default::default() },
    ];
    let mut kinds = [0usize; 3];
    for i in 0..n {
        let mut u = || rng.uniform();
        let origin = match i % 4 {
            0 => Vec2::new(lo.x + u() * w, lo.y + u() * h),
            // On the lattice: rays through vertices and along edges.
            1 => Vec2::new((lo.x + u() * w).floor(), (lo.y + u() * h).floor()),
            2 => vertices[(u() * vertices.len() as f64) as usize],
            // Outside the bounds too.
            _ => Vec2::new(lo.x - 0.2 * w + u() * 1.4 * w, lo.y - 0.2 * h + u() * 1.4 * h),
        };
        let dir = match i % 3 {
            0 => Vec2::from_angle(u() * std::f64::consts::TAU),
            1 => [Vec2::new(1.0, 0.0), Vec2::new(-1.0, 0.0), Vec2::new(0.0, 1.0), Vec2::new(0.0, -1.0)][i % 4],
            _ => Vec2::from_angle((u() * 8.0).floor() * std::f64::consts::FRAC_PI_4),
        };
        let present: Vec<bool> = a.targets.iter().map(|_| u() < 0.7).collect();
        let cfg = &configs[i % configs.len()];
        let (g, b) = (cast(a, &present, origin, dir, cfg), cast_brute(a, &present, origin, dir, cfg));
        assert_eq!((g.0.to_bits(), g.1), (b.0.to_bits(), b.1), "{}: ray {i} from {origin:?} along {dir:?}", a.name);
        kinds[match b.1 {
            Hit::Nothing => 0,
            Hit::Obstacle => 1,
            Hit::Target => 2,
        }] += 1;
        let (gd, bd) = (a.obstacle_distance(origin), a.obstacle_distance_brute(origin));
        assert_eq!(gd.to_bits(), bd.to_bits(), "{}: distance at {origin:?}", a.name);
        let (gp, bp) = (a.closest_obstacle_point(origin), a.closest_obstacle_point_brute(origin));
        assert_eq!((gp.x.to_bits(), gp.y.to_bits()), (bp.x.to_bits(), bp.y.to_bits()), "{}: point {origin:?}", a.name);
    }
    kinds
}

#[test]
fn grid_matches_brute_force_in_the_shipped_arenas() {
    for (k, name) in ["e1", "e2", "e3"].into_iter().enumerate() {
        let a = shipped(name);
        let kinds = compare_with_brute(&a, 100 + k as u64, 20_000);
        assert!(kinds.iter().all(|&n| n > 100), "{name}: hits by kind {kinds:?}");
        let m = a.mirrored_x(17.0);
        compare_with_brute(&m, 200 + k as u64, 5_000);
    }
}

#[test]
fn grid_matches_brute_force_in_random_arenas() {
    let mut total = [0usize; 3];
    for (seed, n, size) in [(1, 10, 100.0), (2, 200, 300.0), (3, 1000, 600.0), (4, 3000, 800.0), (5, 50, 2000.0)] {
        let a = random_arena(seed, n, size);
        let kinds = compare_with_brute(&a, seed, 4000);
        for (t, k) in total.iter_mut().zip(kinds) {
            *t += k;
        }
    }
    assert!(total.iter().all(|&n| n > 100), "hits by kind {total:?}");
}

/// Trajectory hashes of shipped models (and of a collection) recorded before
/// the spatial index existed: the index must not change a single bit. (The
/// hashes were recorded again when the models were retrained with the
/// Arnoldi spectral radius, with the fixed-order Gram kernel and with the
/// teachers of 2026-12-21, each time with the index unchanged; the
/// collection's is still the one recorded before the index: of its CSV
/// without the touch columns added since, by the teachers before the gate
/// and the generalization.)
#[test]
fn shipped_trajectories_are_unchanged_by_the_index() {
    use crate::protocol::{evaluate, ProtocolConfig};
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let pinned = [
        ("recna-100", "e1", "f82c7c9e9523da32"),
        ("recna-100", "e2", "d6e355354593aa65"),
        ("recna-100", "e3", "541ef2eebf92cda6"),
        ("recna-600-e1e3", "e2", "b4c348d95623db09"),
    ];
    for (m, a, hash) in pinned {
        let model = crate::model::Model::load(&root.join(format!("assets/models/{m}.json"))).unwrap();
        let world = crate::World::new(std::sync::Arc::new(shipped(a)), Default::default(), 1).unwrap();
        let r = crate::recna::Recna::new(model.reservoir.clone(), &model.readout);
        let run = evaluate(world, r, &ProtocolConfig::default(), 1);
        assert_eq!(run.summary.trajectory_hash, hash, "{m} in {a}");
    }
    let cfg = crate::collect::CollectConfig {
        steps_per_stage: 3000,
        conditioning_steps: 5000,
        seed: 7,
        teacher: crate::teacher::TeacherParams {
            attraction_gate: 0.0,
            explore_generalization: 0.0,
            ..Default::default()
        },
        ..Default::default()
    };
    let csv = crate::collect::collect(&std::sync::Arc::new(shipped("e2")), &cfg).unwrap().dataset.to_csv();
    // Recorded before the CSV had its two touch columns: hashed without them.
    let mut h = crate::Fnv1a::default();
    for line in csv.lines() {
        let (cut, _) = line.rmatch_indices(',').nth(1).expect("the touch columns");
        h.write(&line.as_bytes()[..cut]);
        h.write(b"\n");
    }
    assert_eq!(h.hex(), "75d511db27a6ab0b");
}

#[test]
fn trailing_text_after_the_json_is_refused() {
    let e = err(&format!("{SQUARE}\n{{}}"));
    assert!(e.contains("bad.json") && e.contains("text after the JSON value"), "{e}");
    // Trailing whitespace is fine.
    Arena::from_json(&format!("{SQUARE}\n\n  "), "ok.json").unwrap();
}

#[test]
fn absurd_coordinates_are_refused() {
    let e = err(&with(|v| v["obstacles"][3] = serde_json::json!({"box": {"min": [100, 0], "max": [1e308, 100]}})));
    assert!(e.contains("bad.json: field `obstacles[3].box.max[0]` is 1e308") && e.contains("±1e6 d.u."), "{e}");
    let e = err(&with(|v| v["targets"][0] = serde_json::json!({"disc": {"center": [80, 80], "radius": 2e6}})));
    assert!(e.contains("`targets[0].disc.radius`"), "{e}");
    let e = err(&with(|v| v["start"]["y"] = serde_json::json!(-1.5e6)));
    assert!(e.contains("`start.y`"), "{e}");
    // At the limit is fine.
    let e = err(&with(|v| v["obstacles"][3] = serde_json::json!({"box": {"min": [100, 0], "max": [1e6, 100]}})));
    assert!(!e.contains("limit"), "{e}");
}

#[test]
fn a_start_the_walls_do_not_enclose_is_refused() {
    // Without the right wall the robot could drive out.
    let e = err(&with(|v| {
        v["obstacles"].as_array_mut().unwrap().remove(3);
    }));
    assert!(e.contains("bad.json: field `start`") && e.contains("do not enclose"), "{e}");
    // A 1 d.u. gap in the bottom wall is a way out too.
    let e = err(&with(|v| {
        v["obstacles"][0] = serde_json::json!({"box": {"min": [-5, -5], "max": [49, 0]}});
        v["obstacles"].as_array_mut().unwrap().push(serde_json::json!({"box": {"min": [50, -5], "max": [105, 0]}}));
    }));
    assert!(e.contains("do not enclose"), "{e}");
    // Walls drawn as thin segments enclose as well as boxes.
    let segs = with(|v| {
        v["obstacles"] = serde_json::json!([
            {"segment": [[0, 0], [100, 0]]}, {"segment": [[100, 0], [100, 100]]},
            {"segment": [[100, 100], [0, 100]]}, {"segment": [[0, 100], [0, 0]]}
        ]);
    });
    Arena::from_json(&segs, "segments.json").unwrap();
    // A start outside the room.
    let e = err(&with(|v| v["start"] = serde_json::json!({"x": 150, "y": 50, "heading_deg": 0})));
    assert!(e.contains("do not enclose"), "{e}");
}

#[test]
fn a_self_intersecting_polygon_is_refused() {
    let bowtie = serde_json::json!({"polygon": [[10, 10], [30, 30], [30, 10], [10, 30]]});
    let e = err(&with(|v| v["obstacles"].as_array_mut().unwrap().push(bowtie)));
    assert!(e.contains("bad.json: field `obstacles[4].polygon`") && e.contains("intersects itself"), "{e}");
    // A vertex touching a non-adjacent edge counts.
    let touch = serde_json::json!({"polygon": [[10, 10], [30, 10], [30, 30], [20, 10], [10, 30]]});
    let e = err(&with(|v| v["obstacles"].as_array_mut().unwrap().push(touch)));
    assert!(e.contains("intersects itself"), "{e}");
    // A simple concave polygon is fine.
    let ell = serde_json::json!({"polygon": [[10, 10], [30, 10], [30, 15], [15, 15], [15, 30], [10, 30]]});
    Arena::from_json(&with(|v| v["obstacles"].as_array_mut().unwrap().push(ell)), "ok.json").unwrap();
}

#[test]
fn reading_is_capped() {
    let dir = std::env::temp_dir().join(format!("recna-arena-cap-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("big.json");
    std::fs::write(&path, format!("{SQUARE}{}", " ".repeat(100))).unwrap();
    let e = crate::io::read_text_capped(&path, 64).unwrap_err();
    assert!(e.to_string().contains("limit of 64 bytes"), "{e}");
    assert!(e.to_string().contains("64 bytes"), "{e}");
    assert_eq!(crate::io::read_text_capped(&path, 10_000).unwrap().len(), SQUARE.len() + 100);
    std::fs::remove_dir_all(&dir).unwrap();
    #[cfg(unix)]
    {
        let e = Arena::load(Path::new("/dev/zero")).unwrap_err().to_string();
        assert!(e.contains("/dev/zero") && e.contains(&crate::io::human_bytes(MAX_ARENA_FILE_BYTES)), "{e}");
    }
}

#[test]
fn random_poses_are_reachable_or_refused() {
    use crate::collect::random_free_pose;
    use crate::rng::Rng;
    let robot = crate::robot::RobotConfig::default();
    // A room too narrow for a body 8 d.u. clear of the walls.
    let narrow = with(|v| {
        v["obstacles"] = serde_json::json!([
            {"box": {"min": [-5, -5], "max": [105, 0]}}, {"box": {"min": [-5, 12], "max": [105, 17]}},
            {"box": {"min": [-5, 0], "max": [0, 12]}}, {"box": {"min": [100, 0], "max": [105, 12]}}
        ]);
        v["start"] = serde_json::json!({"x": 50, "y": 6, "heading_deg": 0});
        v["targets"] = serde_json::json!([{"disc": {"center": [80, 6], "radius": 1}}]);
    });
    let a = Arena::from_json(&narrow, "narrow.json").unwrap();
    let t = std::time::Instant::now();
    let e = random_free_pose(&a, &robot, &mut Rng::seed_from_u64(1)).unwrap_err().to_string();
    assert!(e.contains("narrow.json") && e.contains("reachable"), "{e}");
    assert!(t.elapsed().as_secs_f64() < 1.0);
    // E1: every pose inside the outer walls, clear, and on the start's side
    // of them (the flood from the start reaches its cell).
    let e1 = shipped("e1");
    let reach = e1.reachable_cells(robot.radius_du + 5.0, (robot.radius_du + 5.0) / 2.0);
    let mut rng = Rng::seed_from_u64(3);
    for _ in 0..500 {
        let p = random_free_pose(&e1, &robot, &mut rng).unwrap().position;
        assert!(p.x > e1.bounds_min.x && p.x < e1.bounds_max.x && p.y > e1.bounds_min.y && p.y < e1.bounds_max.y);
        assert!(!e1.inside_obstacle(p) && e1.obstacle_distance(p) >= robot.radius_du + 5.0, "{p:?}");
        let h = reach.cell_du / 2.0;
        assert!(reach.cells.iter().any(|c| (p.x - c.x).abs() <= h && (p.y - c.y).abs() <= h), "{p:?}");
    }
    // Generated arena 1003 starts the robot less than 8 d.u. from a wall:
    // the poses are the places 8 d.u. clear that the body can get to.
    let g = crate::arena::generate::generate(1003, &Default::default()).unwrap();
    assert!(g.reachable_cells(robot.radius_du + 5.0, 4.0).cells.is_empty(), "the start is 8 d.u. clear");
    let body = g.reachable_cells(robot.radius_du + 1.0, (robot.radius_du + 5.0) / 2.0);
    for _ in 0..200 {
        let p = random_free_pose(&g, &robot, &mut rng).unwrap().position;
        assert!(!g.inside_obstacle(p) && g.obstacle_distance(p) >= robot.radius_du + 5.0, "{p:?}");
        let h = body.cell_du / 2.0;
        assert!(body.cells.iter().any(|c| (p.x - c.x).abs() <= h && (p.y - c.y).abs() <= h), "{p:?}");
    }
}

#[test]
fn random_poses_never_leave_a_room_with_a_sealed_annex() {
    // A sealed box room beside the main one: big and free, but unreachable.
    use crate::collect::random_free_pose;
    let text = with(|v| {
        let o = v["obstacles"].as_array_mut().unwrap();
        o.push(serde_json::json!({"segment": [[200, 0], [400, 0]]}));
        o.push(serde_json::json!({"segment": [[400, 0], [400, 200]]}));
        o.push(serde_json::json!({"segment": [[400, 200], [200, 200]]}));
        o.push(serde_json::json!({"segment": [[200, 200], [200, 0]]}));
    });
    let a = Arena::from_json(&text, "annex.json").unwrap();
    let mut rng = crate::rng::Rng::seed_from_u64(5);
    for _ in 0..300 {
        let p = random_free_pose(&a, &Default::default(), &mut rng).unwrap().position;
        assert!(p.x > 0.0 && p.x < 100.0 && p.y > 0.0 && p.y < 100.0, "{p:?} left the start's room");
    }
}
