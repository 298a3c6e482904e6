//! SVG pictures of maps, plans and flights (the paper argues with Figures 5,
//! 9, 10 and 11; so do we).
//!
//! One pure function, [`render_svg`], used by both `GET /maps/{id}/render.svg`
//! and the CLI's `--svg FILE`. Output is deterministic: the same input gives
//! the same bytes (fixed number formatting, inputs drawn in the order given).
//!
//! World coordinates are drawn y-up: the SVG user space is the map's own
//! units with the y axis flipped by a single transform, so every shape is
//! written in map units.

use skyplan_core::dwa::PlannerKind;
use skyplan_core::map::{Coord, CurveSegment, Obstacle};
use skyplan_core::plan::{plan, Algorithm, Plan, PlanError, PlanRequest};
use skyplan_core::preprocess::ProcessedMap;
use skyplan_core::sim::{simulate_until, Outcome, SimError, SimRequest, SimResult};
use std::fmt::Write;
use std::time::{Duration, Instant};

/// Largest grid (in cells) drawn cell by cell; bigger maps draw occupied
/// cells row-run by row-run until this many runs, then refuse.
pub const MAX_RENDER_CELLS: usize = 4_000_000;
/// Largest number of occupied row runs drawn.
pub const MAX_RENDER_RUNS: usize = 200_000;

/// Colours for overlays, in order (colour-blind friendly palette).
pub const PALETTE: [&str; 6] = [
    "#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf",
];

/// A polyline overlay: a planned path or a flown trajectory.
#[derive(Debug, Clone)]
pub struct PathOverlay {
    /// Legend text, e.g. "improved A* — 72.07".
    pub label: String,
    pub points: Vec<Coord>,
    /// Key nodes drawn as dots on the path.
    pub key_nodes: Vec<Coord>,
    /// Half-width of the safety corridor to shade around the path (0: none).
    pub corridor: f64,
    /// Dashed line (used for flights).
    pub dashed: bool,
}

/// Everything drawn on top of the map.
#[derive(Debug, Clone, Default)]
pub struct Overlays {
    pub paths: Vec<PathOverlay>,
    /// Obstacles unknown to the global planner (drawn grey, as in Figure 11).
    pub unknown: Vec<Obstacle>,
    pub start: Option<Coord>,
    pub goal: Option<Coord>,
    /// Grid lines between cells (only drawn when cells are at least 4 px).
    pub grid_lines: bool,
}

/// Why a picture was not drawn.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    #[error("the map has {cells} cells; pictures are drawn up to {limit}")]
    TooLarge { cells: usize, limit: usize },
    #[error("the map has {runs} runs of occupied cells; pictures are drawn up to {limit}")]
    TooComplex { runs: usize, limit: usize },
}

/// A mission to draw on a map: what `GET /maps/{id}/render.svg` and
/// `skyplan render` take.
#[derive(Debug, Clone)]
pub struct MissionPicture {
    pub start: Coord,
    pub goal: Coord,
    /// Global plans to overlay, in legend order.
    pub algorithms: Vec<Algorithm>,
    /// Safety distance D of the plans.
    pub safety_distance: f64,
    pub key_nodes: bool,
    /// Shade the safety corridor (width 2·D) around each plan.
    pub corridor: bool,
    /// Fly this planner and draw the flight.
    pub flight: Option<PlannerKind>,
    pub unknown: Vec<Obstacle>,
    /// Search budget of each plan.
    pub max_expansions: usize,
    /// Step budget of the flight.
    pub max_steps: usize,
    /// Time budget of each plan and of the flight.
    pub plan_budget: Duration,
    pub flight_budget: Duration,
}

impl MissionPicture {
    /// A mission with the paper's defaults and no overlays yet.
    pub fn new(start: Coord, goal: Coord) -> Self {
        MissionPicture {
            start,
            goal,
            algorithms: vec![],
            safety_distance: skyplan_core::plan::DEFAULT_SAFETY_DISTANCE,
            key_nodes: true,
            corridor: false,
            flight: None,
            unknown: vec![],
            max_expansions: skyplan_core::plan::DEFAULT_MAX_EXPANSIONS,
            max_steps: 100_000,
            plan_budget: Duration::from_secs(10),
            flight_budget: Duration::from_secs(30),
        }
    }
}

/// Why the overlays of a mission could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MissionError {
    #[error(transparent)]
    Plan(#[from] PlanError),
    #[error(transparent)]
    Flight(#[from] SimError),
}

fn algorithm_label(a: Algorithm) -> &'static str {
    match a {
        Algorithm::Standard => "standard A*",
        Algorithm::Improved => "improved A*",
    }
}

/// The overlay of a global plan: its path, labelled with algorithm, length
/// and turns, with its key nodes when `key_nodes`, and a safety corridor of
/// half-width `corridor` (0: none).
pub fn plan_overlay(p: &Plan, key_nodes: bool, corridor: f64) -> PathOverlay {
    PathOverlay {
        label: format!(
            "{} — length {:.2}, {} turns",
            algorithm_label(p.algorithm),
            p.length,
            p.turns
        ),
        points: p.path.clone(),
        key_nodes: if key_nodes {
            p.key_nodes.clone()
        } else {
            vec![]
        },
        corridor,
        dashed: false,
    }
}

/// The overlay of a flown mission: the trajectory, dashed, labelled with the
/// planner, the outcome and the flown length.
pub fn flight_overlay(r: &SimResult) -> PathOverlay {
    let name = match r.planner {
        PlannerKind::Fusion => "fused flight",
        PlannerKind::Dwa => "standard DWA flight",
    };
    let outcome = match r.outcome {
        Outcome::Arrived => "arrived",
        Outcome::Blocked => "blocked",
        Outcome::Collision => "collision",
        Outcome::StepLimit => "step limit",
    };
    PathOverlay {
        label: format!("{name} — {outcome}, flown {:.2}", r.flown_length),
        points: r.trajectory.iter().map(|p| Coord::new(p.x, p.y)).collect(),
        key_nodes: vec![],
        corridor: 0.0,
        dashed: true,
    }
}

/// Plans and flies `mission` on `map` and returns the overlays to draw:
/// one path per algorithm, then the flight (dashed), with the unknown
/// obstacles. Labels carry no timings, so pictures stay deterministic.
pub fn mission_overlays(
    map: &ProcessedMap,
    mission: &MissionPicture,
) -> Result<Overlays, MissionError> {
    let mut ov = Overlays {
        start: Some(mission.start),
        goal: Some(mission.goal),
        unknown: mission.unknown.clone(),
        ..Default::default()
    };
    for a in &mission.algorithms {
        let mut req = PlanRequest::new(mission.start, mission.goal, *a);
        req.safety_distance = mission.safety_distance;
        req.max_expansions = mission.max_expansions;
        req.deadline = Some(Instant::now() + mission.plan_budget);
        let p = plan(map, &req)?;
        let corridor = if mission.corridor {
            mission.safety_distance
        } else {
            0.0
        };
        ov.paths.push(plan_overlay(&p, mission.key_nodes, corridor));
    }
    if let Some(kind) = mission.flight {
        let mut req = SimRequest::new(mission.start, mission.goal, kind);
        req.unknown_obstacles = mission.unknown.clone();
        req.max_steps = Some(mission.max_steps);
        let r = simulate_until(map, &req, Some(Instant::now() + mission.flight_budget))?;
        ov.paths.push(flight_overlay(&r));
    }
    Ok(ov)
}

/// Target size of the longer side of the drawing area, in pixels.
const CANVAS: f64 = 800.0;
const MARGIN_LEFT: f64 = 56.0;
const MARGIN_BOTTOM: f64 = 44.0;
const MARGIN_TOP: f64 = 16.0;
const LEGEND_WIDTH: f64 = 240.0;

/// Formats a number with 3 decimals, trimming trailing zeros (deterministic).
fn num(v: f64) -> String {
    let s = format!("{:.3}", v);
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" {
        "0".into()
    } else {
        s.to_string()
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// "Nice" tick spacing for an axis of length `extent`.
fn tick_step(extent: f64) -> f64 {
    let raw = extent / 10.0;
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    let nice = if m < 1.5 {
        1.0
    } else if m < 3.5 {
        2.0
    } else if m < 7.5 {
        5.0
    } else {
        10.0
    };
    nice * p
}

/// Draws `map` with `overlays` as a standalone SVG document.
pub fn render_svg(map: &ProcessedMap, overlays: &Overlays) -> Result<String, RenderError> {
    let grid = &map.grid;
    let cells = grid.len();
    if cells > MAX_RENDER_CELLS {
        return Err(RenderError::TooLarge {
            cells,
            limit: MAX_RENDER_CELLS,
        });
    }
    let (w, h) = (grid.width(), grid.height());
    let r = grid.resolution();
    let o = grid.origin();
    let (ww, wh) = (w as f64 * r, h as f64 * r);
    let scale = CANVAS / ww.max(wh);
    let (pw, ph) = (ww * scale, wh * scale);
    let total_w = MARGIN_LEFT + pw + 16.0 + LEGEND_WIDTH;
    let total_h = MARGIN_TOP + ph + MARGIN_BOTTOM;
    // World → SVG: x' = ML + (x - o.x)·s, y' = MT + ph - (y - o.y)·s.
    let transform = format!(
        "matrix({} 0 0 {} {} {})",
        num(scale),
        num(-scale),
        num(MARGIN_LEFT - o.x * scale),
        num(MARGIN_TOP + ph + o.y * scale)
    );
    // Stroke widths in map units that come out as `px` pixels.
    let px = |p: f64| num(p / scale);

    let mut s = String::with_capacity(64 * 1024);
    let _ = write!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{}" height="{}" viewBox="0 0 {} {}" font-family="sans-serif" font-size="12">"#,
        num(total_w),
        num(total_h),
        num(total_w),
        num(total_h)
    );
    let _ = write!(s, "<title>{}</title>", escape(&map.spec.name));
    s.push_str(r##"<rect width="100%" height="100%" fill="#ffffff"/>"##);
    let _ = write!(s, r#"<g transform="{transform}">"#);
    let _ = write!(
        s,
        r##"<rect x="{}" y="{}" width="{}" height="{}" fill="#fbfbf8" stroke="#444" stroke-width="{}"/>"##,
        num(o.x),
        num(o.y),
        num(ww),
        num(wh),
        px(1.0)
    );

    // Occupied cells, merged into horizontal runs per row.
    let occ = grid.cells();
    let mut runs = 0usize;
    s.push_str(r##"<g id="occupied" fill="#9aa3ad">"##);
    for j in 0..h {
        let row = &occ[j * w..(j + 1) * w];
        let mut i = 0;
        while i < w {
            if !row[i] {
                i += 1;
                continue;
            }
            let start = i;
            while i < w && row[i] {
                i += 1;
            }
            runs += 1;
            if runs > MAX_RENDER_RUNS {
                return Err(RenderError::TooComplex {
                    runs,
                    limit: MAX_RENDER_RUNS,
                });
            }
            let _ = write!(
                s,
                r#"<rect x="{}" y="{}" width="{}" height="{}"/>"#,
                num(o.x + start as f64 * r),
                num(o.y + j as f64 * r),
                num((i - start) as f64 * r),
                num(r)
            );
        }
    }
    s.push_str("</g>");

    if overlays.grid_lines && r * scale >= 4.0 {
        let _ = write!(
            s,
            r##"<g id="grid" stroke="#e2e2dc" stroke-width="{}">"##,
            px(0.5)
        );
        for i in 1..w {
            let x = o.x + i as f64 * r;
            let _ = write!(
                s,
                r#"<line x1="{0}" y1="{1}" x2="{0}" y2="{2}"/>"#,
                num(x),
                num(o.y),
                num(o.y + wh)
            );
        }
        for j in 1..h {
            let y = o.y + j as f64 * r;
            let _ = write!(
                s,
                r#"<line x1="{1}" y1="{0}" x2="{2}" y2="{0}"/>"#,
                num(y),
                num(o.x),
                num(o.x + ww)
            );
        }
        s.push_str("</g>");
    }

    // Processed polygons (filled) and obstacles as uploaded (outlined).
    let _ = write!(
        s,
        r##"<g id="processed" fill="#4c6a8a" fill-opacity="0.35" stroke="#4c6a8a" stroke-width="{}">"##,
        px(1.0)
    );
    for p in &map.polygons {
        let _ = write!(s, r#"<polygon points="{}"/>"#, points(&p.vertices));
    }
    s.push_str("</g>");
    let _ = write!(
        s,
        r##"<g id="uploaded" fill="none" stroke="#111" stroke-width="{}">"##,
        px(1.5)
    );
    for ob in &map.spec.obstacles {
        obstacle_shape(&mut s, ob);
    }
    s.push_str("</g>");
    if !overlays.unknown.is_empty() {
        let _ = write!(
            s,
            r##"<g id="unknown" fill="#7f7f7f" fill-opacity="0.8" stroke="#333" stroke-width="{}">"##,
            px(1.0)
        );
        for ob in &overlays.unknown {
            obstacle_shape(&mut s, ob);
        }
        s.push_str("</g>");
    }

    // Paths: corridors first, then lines, then key nodes.
    for (k, p) in overlays.paths.iter().enumerate() {
        if p.corridor > 0.0 && p.points.len() >= 2 {
            let _ = write!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{}" stroke-opacity="0.15" stroke-width="{}" stroke-linejoin="round" stroke-linecap="round"/>"#,
                points(&p.points),
                PALETTE[k % PALETTE.len()],
                num(2.0 * p.corridor)
            );
        }
    }
    for (k, p) in overlays.paths.iter().enumerate() {
        let color = PALETTE[k % PALETTE.len()];
        let dash = if p.dashed {
            format!(r#" stroke-dasharray="{} {}""#, px(6.0), px(4.0))
        } else {
            String::new()
        };
        let _ = write!(
            s,
            r#"<polyline class="path" points="{}" fill="none" stroke="{}" stroke-width="{}" stroke-linejoin="round"{}/>"#,
            points(&p.points),
            color,
            px(2.0),
            dash
        );
        for n in &p.key_nodes {
            let _ = write!(
                s,
                r#"<circle cx="{}" cy="{}" r="{}" fill="{}"/>"#,
                num(n.x()),
                num(n.y()),
                px(3.5),
                color
            );
        }
    }
    for (c, fill) in [(overlays.start, "#2ca02c"), (overlays.goal, "#d62728")] {
        if let Some(c) = c {
            let _ = write!(
                s,
                r##"<circle cx="{}" cy="{}" r="{}" fill="{}" stroke="#000" stroke-width="{}"/>"##,
                num(c.x()),
                num(c.y()),
                px(6.0),
                fill,
                px(1.0)
            );
        }
    }
    s.push_str("</g>");

    // Axes in map units.
    let _ = write!(
        s,
        r##"<g id="axes" fill="#222" stroke="#222" stroke-width="1">"##
    );
    let sx = |x: f64| MARGIN_LEFT + (x - o.x) * scale;
    let sy = |y: f64| MARGIN_TOP + ph - (y - o.y) * scale;
    for (axis, lo, extent) in [(0, o.x, ww), (1, o.y, wh)] {
        let step = tick_step(extent);
        let mut t = (lo / step).ceil() * step;
        while t <= lo + extent + 1e-9 * extent.max(1.0) {
            let label = num(t);
            if axis == 0 {
                let x = sx(t);
                let y0 = MARGIN_TOP + ph;
                let _ = write!(
                    s,
                    r#"<line x1="{0}" y1="{1}" x2="{0}" y2="{2}"/>"#,
                    num(x),
                    num(y0),
                    num(y0 + 5.0)
                );
                let _ = write!(
                    s,
                    r#"<text x="{}" y="{}" text-anchor="middle" stroke="none">{}</text>"#,
                    num(x),
                    num(y0 + 18.0),
                    label
                );
            } else {
                let y = sy(t);
                let _ = write!(
                    s,
                    r#"<line x1="{0}" y1="{1}" x2="{2}" y2="{1}"/>"#,
                    num(MARGIN_LEFT - 5.0),
                    num(y),
                    num(MARGIN_LEFT)
                );
                let _ = write!(
                    s,
                    r#"<text x="{}" y="{}" text-anchor="end" stroke="none">{}</text>"#,
                    num(MARGIN_LEFT - 8.0),
                    num(y + 4.0),
                    label
                );
            }
            t += step;
        }
    }
    let _ = write!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle" stroke="none">x (map units, resolution {})</text>"#,
        num(MARGIN_LEFT + pw / 2.0),
        num(total_h - 6.0),
        num(r)
    );
    s.push_str("</g>");

    // Legend.
    let lx = MARGIN_LEFT + pw + 16.0;
    let mut ly = MARGIN_TOP + 12.0;
    let _ = write!(
        s,
        r#"<g id="legend"><text x="{}" y="{}" font-weight="bold">{}</text>"#,
        num(lx),
        num(ly),
        escape(&map.spec.name)
    );
    ly += 18.0;
    let _ = write!(
        s,
        r#"<text x="{}" y="{}">{} × {} cells, {} occupied</text>"#,
        num(lx),
        num(ly),
        w,
        h,
        map.grid.occupied_count()
    );
    for (k, p) in overlays.paths.iter().enumerate() {
        ly += 20.0;
        let color = PALETTE[k % PALETTE.len()];
        let dash = if p.dashed {
            r#" stroke-dasharray="6 4""#
        } else {
            ""
        };
        let _ = write!(
            s,
            r#"<line x1="{}" y1="{}" x2="{}" y2="{}" stroke="{}" stroke-width="3"{}/><text class="legend-entry" x="{}" y="{}">{}</text>"#,
            num(lx),
            num(ly - 4.0),
            num(lx + 24.0),
            num(ly - 4.0),
            color,
            dash,
            num(lx + 30.0),
            num(ly),
            escape(&p.label)
        );
    }
    if !overlays.unknown.is_empty() {
        ly += 20.0;
        let _ = write!(
            s,
            r##"<rect x="{}" y="{}" width="24" height="10" fill="#7f7f7f"/><text x="{}" y="{}">unknown obstacles</text>"##,
            num(lx),
            num(ly - 9.0),
            num(lx + 30.0),
            num(ly)
        );
    }
    s.push_str("</g></svg>\n");
    Ok(s)
}

fn points(pts: &[Coord]) -> String {
    let mut out = String::with_capacity(pts.len() * 14);
    for (k, p) in pts.iter().enumerate() {
        if k > 0 {
            out.push(' ');
        }
        let _ = write!(out, "{},{}", num(p.x()), num(p.y()));
    }
    out
}

/// Writes one uploaded obstacle as an SVG shape in world units.
fn obstacle_shape(s: &mut String, ob: &Obstacle) {
    match ob {
        Obstacle::Polygon { vertices } => {
            let _ = write!(s, r#"<polygon points="{}"/>"#, points(vertices));
        }
        Obstacle::Circle { center, radius } => {
            let _ = write!(
                s,
                r#"<circle cx="{}" cy="{}" r="{}"/>"#,
                num(center.x()),
                num(center.y()),
                num(*radius)
            );
        }
        Obstacle::Curve { start, segments } => {
            let mut d = format!("M{},{}", num(start.x()), num(start.y()));
            let mut cur = *start;
            for seg in segments {
                match *seg {
                    CurveSegment::LineTo(p) => {
                        let _ = write!(d, " L{},{}", num(p.x()), num(p.y()));
                        cur = p;
                    }
                    CurveSegment::Arc { center, sweep } => {
                        let rad = ((cur.x() - center.x()).powi(2) + (cur.y() - center.y()).powi(2))
                            .sqrt();
                        // Split into pieces below π so each SVG arc is unambiguous.
                        let pieces =
                            ((sweep.abs() / std::f64::consts::PI).ceil() as usize).max(1) * 2;
                        let step = sweep / pieces as f64;
                        for _ in 0..pieces {
                            let (sn, cs) = step.sin_cos();
                            let (dx, dy) = (cur.x() - center.x(), cur.y() - center.y());
                            let next = Coord::new(
                                center.x() + dx * cs - dy * sn,
                                center.y() + dx * sn + dy * cs,
                            );
                            // In user space y is still up (the group flips it),
                            // so positive (counter-clockwise) sweep is SVG sweep-flag 1.
                            let flag = if step > 0.0 { 1 } else { 0 };
                            let _ = write!(
                                d,
                                " A{},{} 0 0 {} {},{}",
                                num(rad),
                                num(rad),
                                flag,
                                num(next.x()),
                                num(next.y())
                            );
                            cur = next;
                        }
                    }
                }
            }
            d.push_str(" Z");
            let _ = write!(s, r#"<path d="{d}"/>"#);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skyplan_core::grid::OccupancyGrid;

    fn small_map() -> ProcessedMap {
        ProcessedMap::from_grid("t", OccupancyGrid::from_fn(10, 8, |i, j| i == 4 && j < 6))
    }

    #[test]
    fn same_input_gives_same_bytes() {
        let m = small_map();
        let ov = Overlays {
            paths: vec![PathOverlay {
                label: "a".into(),
                points: vec![Coord::new(0.5, 0.5), Coord::new(9.5, 7.5)],
                key_nodes: vec![],
                corridor: 0.8,
                dashed: false,
            }],
            start: Some(Coord::new(0.5, 0.5)),
            goal: Some(Coord::new(9.5, 7.5)),
            ..Default::default()
        };
        let a = render_svg(&m, &ov).unwrap();
        let b = render_svg(&m, &ov).unwrap();
        assert_eq!(a, b);
        assert!(a.starts_with("<svg "));
        assert!(a.contains(r#"class="path""#));
    }

    #[test]
    fn occupied_cells_are_merged_into_row_runs() {
        let m = ProcessedMap::from_grid(
            "t",
            OccupancyGrid::from_fn(10, 2, |i, _| (2..7).contains(&i)),
        );
        let svg = render_svg(&m, &Overlays::default()).unwrap();
        let occ = svg
            .split(r#"<g id="occupied""#)
            .nth(1)
            .unwrap()
            .split("</g>")
            .next()
            .unwrap();
        assert_eq!(occ.matches("<rect").count(), 2);
        assert!(occ.contains(r#"width="5""#));
    }

    #[test]
    fn refuses_maps_beyond_the_size_limit() {
        let m = ProcessedMap::from_grid(
            "big",
            OccupancyGrid::new(2001, 2000, skyplan_core::Point::new(0.0, 0.0), 1.0),
        );
        assert!(matches!(
            render_svg(&m, &Overlays::default()),
            Err(RenderError::TooLarge { .. })
        ));
    }

    #[test]
    fn numbers_are_formatted_deterministically() {
        assert_eq!(num(1.0), "1");
        assert_eq!(num(-0.0001), "0");
        assert_eq!(num(2.5), "2.5");
        assert_eq!(num(1.23456), "1.235");
    }
}
