//! Reproduces the paper's section 6 on examples/paper/map.json: Tables 1–2
//! (improved A*, standard DWA, fusion), the U-trap case, and the map-size
//! sweep of Figures 12–13. Prints the Markdown tables of REPRODUCTION.md.
//!
//! `cargo run --release --example reproduce`

use skyplan_core::dwa::PlannerKind;
use skyplan_core::map::{Coord, MapLimits, MapSpec, Obstacle};
use skyplan_core::plan::{plan, Algorithm, Plan, PlanRequest};
use skyplan_core::preprocess::{preprocess, ProcessedMap};
use skyplan_core::sim::{simulate, SimRequest, SimResult};
use skyplan_core::Point;

fn read(name: &str) -> String {
    let path = format!("{}/examples/paper/{name}", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

/// Runs `f` `n` times and returns the last result with the median of `t(result)`.
fn median<T>(n: usize, mut f: impl FnMut() -> T, t: impl Fn(&T) -> u64) -> (T, u64) {
    let mut times = Vec::with_capacity(n);
    let mut last = None;
    for _ in 0..n {
        let r = f();
        times.push(t(&r));
        last = Some(r);
    }
    times.sort_unstable();
    (last.unwrap(), times[n / 2])
}

fn global(map: &ProcessedMap, start: Coord, goal: Coord) -> (Plan, u64) {
    median(
        7,
        || plan(map, &PlanRequest::new(start, goal, Algorithm::Improved)).expect("global plan"),
        |p| p.planning_time_us,
    )
}

fn fly(map: &ProcessedMap, req: &SimRequest) -> (SimResult, u64) {
    median(
        3,
        || simulate(map, req).expect("simulation"),
        |r| r.compute_time_us,
    )
}

/// Smallest distance from the polyline `path` to the unknown obstacles
/// (sampled every 10 m; 0 when the path crosses one).
fn path_clearance(path: &[Coord], unknown: &[Obstacle]) -> f64 {
    let mut best = f64::INFINITY;
    for w in path.windows(2) {
        let (a, b) = (w[0].to_point(), w[1].to_point());
        let n = ((b - a).norm() / 0.01).ceil().max(1.0) as usize;
        for k in 0..=n {
            let p = a + (b - a) * (k as f64 / n as f64);
            for o in unknown {
                best = best.min(obstacle_distance(o, p));
            }
        }
    }
    best
}

fn obstacle_distance(o: &Obstacle, p: Point) -> f64 {
    match o {
        Obstacle::Circle { center, radius } => ((p - center.to_point()).norm() - radius).max(0.0),
        Obstacle::Polygon { vertices } => {
            let v: Vec<Point> = vertices.iter().map(|c| c.to_point()).collect();
            let mut inside = false;
            let mut best = f64::INFINITY;
            for i in 0..v.len() {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x)
                {
                    inside = !inside;
                }
                let t = ((p - a).dot(&(b - a)) / (b - a).norm_squared()).clamp(0.0, 1.0);
                best = best.min((p - (a + (b - a) * t)).norm());
            }
            if inside {
                0.0
            } else {
                best
            }
        }
        Obstacle::Curve { .. } => f64::INFINITY,
    }
}

fn yes(b: bool) -> &'static str {
    if b {
        "yes"
    } else {
        "no"
    }
}

fn sim_row(name: &str, r: &SimResult, compute_us: u64) -> String {
    format!(
        "| {name} | {:.2} | {:.1} | {:.1} | {} ({:?}) | {:.2} | {} |",
        r.flown_length,
        compute_us as f64 / 1000.0,
        r.flight_time,
        yes(r.success),
        r.outcome,
        r.min_clearance_known
            .min(r.min_clearance_unknown.unwrap_or(f64::INFINITY)),
        r.replans,
    )
}

fn table(map: &ProcessedMap, title: &str, unknown: &[Obstacle]) {
    let (start, goal) = (Coord::new(0.5, 0.5), Coord::new(49.5, 49.5));
    let (p, plan_us) = global(map, start, goal);
    let mut req = SimRequest::new(start, goal, PlannerKind::Dwa);
    req.unknown_obstacles = unknown.to_vec();
    let (dwa, dwa_us) = fly(map, &req);
    req.planner = PlannerKind::Fusion;
    let (fused, fused_us) = fly(map, &req);
    println!("### {title}\n");
    println!("| algorithm | path length (km) | compute time (ms) | flight time (s) | reaches goal | min clearance (km) | replans |");
    println!("|---|---|---|---|---|---|---|");
    let a_star_ok = unknown.is_empty() || path_clearance(&p.path, unknown) > 0.0;
    println!(
        "| improved A* (global path only) | {:.2} | {:.3} | – | {} | {:.2} | – |",
        p.length,
        plan_us as f64 / 1000.0,
        if unknown.is_empty() {
            "yes".to_string()
        } else if a_star_ok {
            format!(
                "path misses the unknown obstacles by {:.2} km",
                path_clearance(&p.path, unknown)
            )
        } else {
            "no: the path runs through an unknown obstacle".to_string()
        },
        p.min_clearance,
    );
    println!("{}", sim_row("standard DWA", &dwa, dwa_us));
    println!(
        "{}",
        sim_row("fusion (improved A* + adaptive DWA)", &fused, fused_us)
    );
    println!();
    if dwa.success && fused.success {
        println!(
            "Fusion vs standard DWA: path {:+.1}%, flight time {:+.1}%, average speed {:+.1}%.\n",
            100.0 * (fused.flown_length / dwa.flown_length - 1.0),
            100.0 * (fused.flight_time / dwa.flight_time - 1.0),
            100.0
                * ((fused.flown_length / fused.flight_time) / (dwa.flown_length / dwa.flight_time)
                    - 1.0),
        );
    }
}

/// The paper map cut to `[0, n]²`: the obstacles lying wholly inside are kept.
fn cropped(spec: &MapSpec, n: f64) -> MapSpec {
    let inside = |c: &Coord| c.x() <= n && c.y() <= n;
    let mut s = spec.clone();
    s.name = format!("{}-{n}x{n}", spec.name);
    s.bounds.max = Coord::new(n, n);
    s.obstacles.retain(|o| match o {
        Obstacle::Polygon { vertices } => vertices.iter().all(inside),
        Obstacle::Circle { center, radius } => center.x() + radius <= n && center.y() + radius <= n,
        Obstacle::Curve { start, segments } => {
            let mut cur = start.to_point();
            inside(start)
                && segments.iter().all(|s| match s {
                    skyplan_core::map::CurveSegment::LineTo(c) => {
                        cur = c.to_point();
                        inside(c)
                    }
                    skyplan_core::map::CurveSegment::Arc { center, sweep } => {
                        let c = center.to_point();
                        let d = cur - c;
                        let (sn, cs) = sweep.sin_cos();
                        cur = c + skyplan_core::Vector2::new(
                            d.x * cs - d.y * sn,
                            d.x * sn + d.y * cs,
                        );
                        c.x + d.norm() <= n && c.y + d.norm() <= n
                    }
                })
        }
    });
    s
}

fn main() {
    let spec: MapSpec = serde_json::from_str(&read("map.json")).expect("map JSON");
    let map = preprocess(&spec, &MapLimits::default()).expect("paper map");
    let unknown: Vec<Obstacle> = serde_json::from_str(&read("unknown.json")).expect("unknown.json");
    let trap: Vec<Obstacle> = serde_json::from_str(&read("trap.json")).expect("trap.json");
    println!(
        "Paper map: {}×{} cells, {} occupied, preprocessed in {:.1} ms. Start (0.5, 0.5), goal (49.5, 49.5).\n",
        map.width(),
        map.height(),
        map.occupied(),
        map.preprocess_us as f64 / 1000.0
    );
    table(&map, "Table 1 analogue: known obstacles", &[]);
    table(
        &map,
        "Table 2 analogue: unknown obstacles on the global path (examples/paper/unknown.json)",
        &unknown,
    );
    table(
        &map,
        "U trap across the straight line to the goal (examples/paper/trap.json)",
        &trap,
    );

    println!("### Figures 12–13 analogue: map size sweep (known obstacles)\n");
    println!("| map | fusion length (km) | DWA length (km) | fusion flight time (s) | DWA flight time (s) | fusion compute (ms) | DWA compute (ms) | arrived (fusion / DWA) |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut gains = Vec::new();
    for n in [10.0, 20.0, 30.0, 40.0, 50.0] {
        let s = cropped(&spec, n);
        let m = preprocess(&s, &MapLimits::default()).expect("cropped map");
        let (start, goal) = (Coord::new(0.5, 0.5), Coord::new(n - 0.5, n - 0.5));
        let (f, fus) = fly(&m, &SimRequest::new(start, goal, PlannerKind::Fusion));
        let (d, dus) = fly(&m, &SimRequest::new(start, goal, PlannerKind::Dwa));
        if f.success && d.success {
            gains.push(1.0 - f.flown_length / d.flown_length);
        }
        println!(
            "| {n}×{n} ({} obstacles) | {:.2} | {:.2} | {:.0} | {:.0} | {:.1} | {:.1} | {} / {} |",
            s.obstacles.len(),
            f.flown_length,
            d.flown_length,
            f.flight_time,
            d.flight_time,
            fus as f64 / 1000.0,
            dus as f64 / 1000.0,
            yes(f.success),
            yes(d.success),
        );
    }
    if !gains.is_empty() {
        println!(
            "\nAverage path reduction of the fusion over the standard DWA: {:.2}% (paper: 4.22%).",
            100.0 * gains.iter().sum::<f64>() / gains.len() as f64
        );
    }
}
