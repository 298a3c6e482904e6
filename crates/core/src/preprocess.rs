//! Map preprocessing (paper section 2): arc obstacles gridded into polygons
//! (2.2, Figure 1), concave polygons filled convex (2.3, Figure 2), everything
//! rasterized onto the occupancy grid, and the clearance field built once.
//!
//! ## What each obstacle becomes
//! - **Polygon** (section 2.3, Figure 2): its concave vertices (interior
//!   angle over 180°, either winding) are reported and the polygon is replaced by its
//!   convex hull, the end result of repeatedly connecting the convex vertices.
//! - **Circle / curve** (section 2.2, Figure 1): every cell whose interior the
//!   outer edge line passes through is marked (exactly: the boundary is split
//!   into x/y-monotone lines and quarter arcs and intersected with each row
//!   band, no sampling). The marked cells' centres in boundary order are the
//!   locating points P1..Pn and the obstacle becomes polygon P1..Pn; when that
//!   polygon is concave (a staircase of cell centres usually is) it is
//!   convex-filled like any other polygon, and the concave vertices reported
//!   are indices into P1..Pn ([`ProcessedPolygon::locating_points`]).
//!
//! ## Rasterization (exact)
//! A cell is occupied when a processed polygon overlaps its interior with
//! positive area, or when it is a marked boundary cell, or when its centre
//! lies inside a curve's enclosed region (such a cell is not entered by the
//! boundary, so it lies wholly inside). Touching a cell along an edge or at a
//! corner does not occupy it. Hence the invariant: every point of every
//! uploaded obstacle lies in an occupied cell, taking cells as closed squares
//! (as [`ClearanceField`] does), up to the 1e-9-cell snapping of coordinates
//! onto grid lines.
//!
//! Cost per obstacle: O(edges + rows + cells it occupies), clipped to the grid.

mod raster;

use crate::clearance::ClearanceField;
use crate::geometry::curve::{self, Mono, Step};
use crate::geometry::{concave_vertices, convex_hull, signed_area};
use crate::grid::{Cell, OccupancyGrid};
use crate::map::{Coord, CurveSegment, MapError, MapLimits, MapSpec, Obstacle};
use crate::Point;
use raster::{Frame, Scratch};
use serde::{Deserialize, Serialize};
use std::time::Instant;

/// One obstacle after preprocessing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ProcessedPolygon {
    /// Index of the obstacle in the uploaded `obstacles` array.
    pub source_index: usize,
    /// The obstacle had arc edges and was gridded into polygon P1..Pn (section 2.2).
    pub from_arc: bool,
    /// The polygon had concave vertices and was filled convex (section 2.3).
    pub was_concave: bool,
    /// Indices of the concave vertices (interior angle over 180°): into the
    /// uploaded vertex list for polygons, into [`Self::locating_points`] for
    /// arc obstacles.
    pub concave_vertices: Vec<usize>,
    /// The processed, convex-filled polygon, counter-clockwise. For an arc
    /// obstacle: P1..Pn itself when it is convex, else its convex hull; fewer
    /// than three points when the boundary enters fewer than three cells
    /// (empty when it lies wholly outside the grid).
    pub vertices: Vec<Coord>,
    /// Arc obstacles only: the locating points P1..Pn (centres of the marked
    /// boundary cells, in boundary order, section 2.2); empty for polygons.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub locating_points: Vec<Coord>,
}

/// A preprocessed map: everything the planners need, built once per map.
#[derive(Debug, Clone)]
pub struct ProcessedMap {
    /// The map as uploaded.
    pub spec: MapSpec,
    pub polygons: Vec<ProcessedPolygon>,
    pub grid: OccupancyGrid,
    pub clearance: ClearanceField,
    /// Wall-clock preprocessing time in microseconds.
    pub preprocess_us: u64,
}

impl ProcessedMap {
    pub fn width(&self) -> usize {
        self.grid.width()
    }
    pub fn height(&self) -> usize {
        self.grid.height()
    }
    /// Occupied cells N.
    pub fn occupied(&self) -> usize {
        self.grid.occupied_count()
    }

    /// A processed map straight from an occupancy grid (MovingAI maps, tests):
    /// no obstacles, the grid is taken as is.
    pub fn from_grid(name: &str, grid: OccupancyGrid) -> Self {
        let o = grid.origin();
        let r = grid.resolution();
        let spec = MapSpec {
            name: name.to_string(),
            bounds: crate::map::Bounds {
                min: Coord::new(o.x, o.y),
                max: Coord::new(
                    o.x + grid.width() as f64 * r,
                    o.y + grid.height() as f64 * r,
                ),
            },
            resolution: r,
            obstacles: vec![],
        };
        let clearance = ClearanceField::new(&grid);
        grid.moves(); // built now, with the rest of what belongs to the map
        ProcessedMap {
            spec,
            polygons: vec![],
            grid,
            clearance,
            preprocess_us: 0,
        }
    }
}

/// The processed map as the CLI prints it and the API returns it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
pub struct ProcessedMapView {
    pub name: String,
    pub bounds: crate::map::Bounds,
    pub resolution: f64,
    /// Grid width in cells.
    pub width: usize,
    /// Grid height in cells.
    pub height: usize,
    /// Occupied cells N.
    pub occupied: usize,
    /// Fraction of cells occupied.
    pub occupied_fraction: f64,
    pub polygons: Vec<ProcessedPolygon>,
    /// Preprocessing time in microseconds.
    pub preprocess_us: u64,
    /// The occupancy grid in run-length encoding.
    pub grid: crate::grid::RleGrid,
}

impl ProcessedMap {
    /// The view the CLI prints and the API returns (grid run-length encoded).
    pub fn view(&self) -> ProcessedMapView {
        let cells = self.grid.len();
        ProcessedMapView {
            name: self.spec.name.clone(),
            bounds: self.spec.bounds,
            resolution: self.spec.resolution,
            width: self.width(),
            height: self.height(),
            occupied: self.occupied(),
            occupied_fraction: if cells == 0 {
                0.0
            } else {
                self.occupied() as f64 / cells as f64
            },
            polygons: self.polygons.clone(),
            preprocess_us: self.preprocess_us,
            grid: self.grid.to_rle(),
        }
    }
}

/// Validates `spec` against `limits` and preprocesses it (section 2): arc
/// obstacles gridded, concave polygons convex-filled, everything rasterized
/// exactly, and the clearance field built once.
pub fn preprocess(spec: &MapSpec, limits: &MapLimits) -> Result<ProcessedMap, MapError> {
    let started = Instant::now();
    spec.validate(limits)?;
    let (w, h) = spec.grid_size();
    let mut grid = OccupancyGrid::new(w, h, spec.bounds.min.to_point(), spec.resolution);
    let frame = Frame::of(&grid);
    let mut work = Work::default();
    let polygons = spec
        .obstacles
        .iter()
        .enumerate()
        .map(|(k, o)| process_obstacle(k, o, &frame, &mut grid, &mut work))
        .collect();
    let clearance = ClearanceField::new(&grid);
    // The move masks belong to the map too: built here, not by the first plan.
    grid.moves();
    Ok(ProcessedMap {
        spec: spec.clone(),
        polygons,
        grid,
        clearance,
        preprocess_us: started.elapsed().as_micros().min(u64::MAX as u128) as u64,
    })
}

/// Buffers reused across obstacles.
#[derive(Default)]
struct Work {
    scratch: Scratch,
    monos: Vec<Mono>,
    marked: Vec<Cell>,
}

fn process_obstacle(
    index: usize,
    obstacle: &Obstacle,
    frame: &Frame,
    grid: &mut OccupancyGrid,
    work: &mut Work,
) -> ProcessedPolygon {
    match obstacle {
        Obstacle::Polygon { vertices } => {
            let pts: Vec<Point> = vertices.iter().map(|v| v.to_point()).collect();
            let concave = concave_vertices(&pts);
            let hull = convex_hull(&pts);
            let in_grid: Vec<Point> = hull.iter().map(|p| frame.to_grid(*p)).collect();
            raster::fill_convex(grid, &in_grid, &mut work.scratch);
            ProcessedPolygon {
                source_index: index,
                from_arc: false,
                was_concave: !concave.is_empty(),
                concave_vertices: concave,
                vertices: hull.into_iter().map(Coord::from).collect(),
                locating_points: Vec::new(),
            }
        }
        Obstacle::Circle { .. } | Obstacle::Curve { .. } => {
            process_arc_obstacle(index, obstacle, frame, grid, work)
        }
    }
}

/// The boundary of an arc obstacle, in grid coordinates.
fn grid_boundary(obstacle: &Obstacle, frame: &Frame) -> Vec<curve::Piece> {
    match obstacle {
        Obstacle::Circle { center, radius } => vec![curve::Piece::Arc(curve::Arc::circle(
            frame.to_grid(center.to_point()),
            frame.scale_to_grid(*radius),
        ))],
        Obstacle::Curve { start, segments } => {
            let steps: Vec<Step> = segments
                .iter()
                .map(|s| match *s {
                    CurveSegment::LineTo(p) => Step::LineTo(frame.to_grid(p.to_point())),
                    CurveSegment::Arc { center, sweep } => Step::Arc {
                        center: frame.to_grid(center.to_point()),
                        sweep: sweep.clamp(-std::f64::consts::TAU, std::f64::consts::TAU),
                    },
                })
                .collect();
            curve::closed_boundary(frame.to_grid(start.to_point()), &steps)
        }
        Obstacle::Polygon { .. } => unreachable!("polygons have no arc boundary"),
    }
}

/// Section 2.2 for one circle or curve (see the module docs).
fn process_arc_obstacle(
    index: usize,
    obstacle: &Obstacle,
    frame: &Frame,
    grid: &mut OccupancyGrid,
    work: &mut Work,
) -> ProcessedPolygon {
    let pieces = grid_boundary(obstacle, frame);
    work.monos.clear();
    curve::monotone_pieces(&pieces, &mut work.monos);
    work.marked.clear();
    raster::mark_boundary(&work.monos, frame.width, frame.height, &mut work.marked);
    // The boundary is closed: its last cell may be its first.
    if work.marked.len() > 1 && work.marked.first() == work.marked.last() {
        work.marked.pop();
    }
    for c in &work.marked {
        grid.set(c.i as usize, c.j as usize, true);
    }
    raster::fill_enclosed(grid, &work.monos, &mut work.scratch);
    // Locating points P1..Pn in grid coordinates (exact half-integers).
    let p: Vec<Point> = work
        .marked
        .iter()
        .map(|c| Point::new(c.i as f64 + 0.5, c.j as f64 + 0.5))
        .collect();
    let concave = concave_vertices(&p);
    let hull = convex_hull(&p);
    raster::fill_convex(grid, &hull, &mut work.scratch);
    let to_world = |q: &Point| Coord::from(grid.center(Cell::new(q.x as u32, q.y as u32)));
    let vertices: Vec<Coord> = if !concave.is_empty() || p.len() < 3 {
        hull.iter().map(to_world).collect()
    } else if signed_area(&p) < 0.0 {
        p.iter().rev().map(to_world).collect()
    } else {
        p.iter().map(to_world).collect()
    };
    ProcessedPolygon {
        source_index: index,
        from_arc: true,
        was_concave: !concave.is_empty(),
        concave_vertices: concave,
        vertices,
        locating_points: p.iter().map(to_world).collect(),
    }
}
