//! Map preprocessing (paper section 2): arc obstacles gridded into polygons
//! (2.2, Figure 1), concave polygons filled convex (2.3, Figure 2), everything
//! rasterized onto the occupancy grid, and the clearance field built once.
//!
//! OWNER: preprocess helper — implement [`preprocess`].

use crate::clearance::ClearanceField;
use crate::grid::OccupancyGrid;
use crate::map::{Coord, MapError, MapLimits, MapSpec};
use serde::{Deserialize, Serialize};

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
    /// Indices (into the uploaded vertex list) of the concave vertices.
    pub concave_vertices: Vec<usize>,
    /// The processed, convex-filled polygon, counter-clockwise.
    pub vertices: Vec<Coord>,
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

/// Validates `spec` against `limits` and preprocesses it.
pub fn preprocess(spec: &MapSpec, limits: &MapLimits) -> Result<ProcessedMap, MapError> {
    let _ = (spec, limits);
    unimplemented!("preprocess helper")
}
