//! The map model: what a client uploads (POST /maps body, CLI map file).
//!
//! Coordinates are `[x, y]` pairs in the caller's units (the paper uses km).
//! Cell (i, j) covers `[min.x + i·r, min.x + (i+1)·r) × [min.y + j·r, min.y + (j+1)·r)`.

use serde::{Deserialize, Serialize};

mod validate;
pub use validate::{MAX_COORDINATE, MAX_NAME_CHARS, MAX_OBSTACLE_VERTICES};

/// An `[x, y]` coordinate pair; on the wire a JSON array of two numbers.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Coord(pub [f64; 2]);

impl Coord {
    pub const fn new(x: f64, y: f64) -> Self {
        Coord([x, y])
    }
    #[inline]
    pub fn x(&self) -> f64 {
        self.0[0]
    }
    #[inline]
    pub fn y(&self) -> f64 {
        self.0[1]
    }
    #[inline]
    pub fn to_point(self) -> crate::Point {
        crate::Point::new(self.0[0], self.0[1])
    }
    pub fn is_finite(&self) -> bool {
        self.0[0].is_finite() && self.0[1].is_finite()
    }
}

impl From<[f64; 2]> for Coord {
    fn from(a: [f64; 2]) -> Self {
        Coord(a)
    }
}

impl From<crate::Point> for Coord {
    fn from(p: crate::Point) -> Self {
        Coord([p.x, p.y])
    }
}

#[cfg(feature = "openapi")]
impl utoipa::PartialSchema for Coord {
    fn schema() -> utoipa::openapi::RefOr<utoipa::openapi::schema::Schema> {
        use utoipa::openapi::schema::{ArrayBuilder, ObjectBuilder, Type};
        ArrayBuilder::new()
            .items(ObjectBuilder::new().schema_type(Type::Number))
            .min_items(Some(2))
            .max_items(Some(2))
            .description(Some("[x, y] in map units"))
            .examples([serde_json::json!([0.5, 0.5])])
            .into()
    }
}

#[cfg(feature = "openapi")]
impl utoipa::ToSchema for Coord {}

/// Default limit on the number of grid cells of one map.
pub const DEFAULT_MAX_CELLS: u64 = 25_000_000;

/// The most cells any map may have, whatever [`MapLimits::max_cells`] says:
/// the searches index (cell, heading) states — 9 per cell — with `u32`.
pub const MAX_CELLS: u64 = u32::MAX as u64 / 9;

/// A map as uploaded: bounds, resolution and obstacles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    /// Human-readable name.
    pub name: String,
    /// The rectangle the map covers.
    pub bounds: Bounds,
    /// Cell edge length, in map units (> 0).
    pub resolution: f64,
    /// Known obstacles.
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
}

/// An axis-aligned rectangle `min`..`max`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    pub min: Coord,
    pub max: Coord,
}

/// One obstacle as uploaded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Obstacle {
    /// A simple polygon (concave allowed, either winding), at least 3 vertices.
    Polygon { vertices: Vec<Coord> },
    /// A disc.
    Circle { center: Coord, radius: f64 },
    /// A closed boundary of lines and circular arcs starting at `start`; it
    /// closes back to `start` with a straight line.
    Curve {
        start: Coord,
        segments: Vec<CurveSegment>,
    },
}

/// One piece of a [`Obstacle::Curve`] boundary.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "openapi", derive(utoipa::ToSchema))]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum CurveSegment {
    /// A straight line from the current point to this point.
    LineTo(Coord),
    /// Rotate the current point about `center` by `sweep` radians
    /// (positive = counter-clockwise).
    Arc { center: Coord, sweep: f64 },
}

impl Obstacle {
    /// Whether this obstacle has arc edges (circle or curve): section 2.2 applies.
    pub fn is_arc(&self) -> bool {
        !matches!(self, Obstacle::Polygon { .. })
    }
}

/// Limits applied while validating a map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapLimits {
    /// Largest allowed `width × height` in cells (never more than
    /// [`MAX_CELLS`]).
    pub max_cells: u64,
}

impl Default for MapLimits {
    fn default() -> Self {
        MapLimits {
            max_cells: DEFAULT_MAX_CELLS,
        }
    }
}

/// Why a map was rejected. Every variant names the offending field through
/// [`MapError::field`] (a JSON-path-like string such as `obstacles[2].radius`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    #[error("{field}: must be a finite number")]
    NonFinite { field: String },
    #[error("resolution: must be > 0, got {0}")]
    NonPositiveResolution(f64),
    #[error("bounds: max must be greater than min in both axes (got min {min:?}, max {max:?})")]
    InvalidBounds { min: Coord, max: Coord },
    #[error("bounds: the map has {cells} cells, more than the limit of {limit}")]
    TooManyCells { cells: u64, limit: u64 },
    #[error("obstacles[{index}].vertices: a polygon needs at least 3 vertices, got {count}")]
    TooFewVertices { index: usize, count: usize },
    #[error(
        "obstacles[{index}].vertices: the polygon intersects itself (edges {edge_a} and {edge_b})"
    )]
    SelfIntersecting {
        index: usize,
        edge_a: usize,
        edge_b: usize,
    },
    #[error("obstacles[{index}]: the obstacle has zero area")]
    ZeroArea { index: usize },
    #[error("obstacles[{index}].radius: must be > 0, got {radius}")]
    NonPositiveRadius { index: usize, radius: f64 },
    #[error("obstacles[{index}].segments: a curve needs at least one segment")]
    EmptyCurve { index: usize },
    #[error("name: {0}")]
    InvalidName(String),
    #[error("obstacles[{index}].vertices[{second}]: repeats vertices[{first}] (a polygon closes implicitly; list each vertex once)")]
    RepeatedVertex {
        index: usize,
        first: usize,
        second: usize,
    },
    #[error("obstacles[{index}].segments[{segment}].arc.sweep: must be non-zero with |sweep| <= 2*pi, got {sweep}")]
    InvalidSweep {
        index: usize,
        segment: usize,
        sweep: f64,
    },
    #[error("obstacles[{index}].segments[{segment}]: {reason}")]
    DegenerateSegment {
        index: usize,
        segment: usize,
        reason: String,
    },
    #[error("obstacles[{index}].segments: the boundary intersects itself (segments {segment_a} and {segment_b}; segment {closing} is the closing line)")]
    CurveSelfIntersecting {
        index: usize,
        segment_a: usize,
        segment_b: usize,
        closing: usize,
    },
    #[error("obstacles[{index}].{list}: at most {limit} entries per obstacle, got {count}")]
    TooManyVertices {
        index: usize,
        /// `"vertices"` or `"segments"`.
        list: &'static str,
        count: usize,
        limit: usize,
    },
    #[error("{field}: magnitude must be at most {limit:e}, got {value:e}")]
    OutOfRange {
        field: String,
        value: f64,
        limit: f64,
    },
}

impl MapError {
    /// The offending field, as a path into the map JSON.
    pub fn field(&self) -> String {
        match self {
            MapError::NonFinite { field } => field.clone(),
            MapError::NonPositiveResolution(_) => "resolution".into(),
            MapError::InvalidBounds { .. } | MapError::TooManyCells { .. } => "bounds".into(),
            MapError::TooFewVertices { index, .. } | MapError::SelfIntersecting { index, .. } => {
                format!("obstacles[{index}].vertices")
            }
            MapError::ZeroArea { index } => format!("obstacles[{index}]"),
            MapError::NonPositiveRadius { index, .. } => format!("obstacles[{index}].radius"),
            MapError::EmptyCurve { index } => format!("obstacles[{index}].segments"),
            MapError::InvalidName(_) => "name".into(),
            MapError::RepeatedVertex { index, second, .. } => {
                format!("obstacles[{index}].vertices[{second}]")
            }
            MapError::InvalidSweep { index, segment, .. } => {
                format!("obstacles[{index}].segments[{segment}].arc.sweep")
            }
            MapError::DegenerateSegment { index, segment, .. } => {
                format!("obstacles[{index}].segments[{segment}]")
            }
            MapError::CurveSelfIntersecting { index, .. } => format!("obstacles[{index}].segments"),
            MapError::OutOfRange { field, .. } => field.clone(),
            MapError::TooManyVertices { index, list, .. } => format!("obstacles[{index}].{list}"),
        }
    }

    /// A stable machine-readable code for the error kind.
    pub fn code(&self) -> &'static str {
        match self {
            MapError::NonFinite { .. } => "non_finite",
            MapError::NonPositiveResolution(_) => "non_positive_resolution",
            MapError::InvalidBounds { .. } => "invalid_bounds",
            MapError::TooManyCells { .. } => "too_many_cells",
            MapError::TooFewVertices { .. } => "too_few_vertices",
            MapError::SelfIntersecting { .. } => "self_intersecting",
            MapError::ZeroArea { .. } => "zero_area",
            MapError::NonPositiveRadius { .. } => "non_positive_radius",
            MapError::EmptyCurve { .. } => "empty_curve",
            MapError::InvalidName(_) => "invalid_name",
            MapError::RepeatedVertex { .. } => "repeated_vertex",
            MapError::InvalidSweep { .. } => "invalid_sweep",
            MapError::DegenerateSegment { .. } => "degenerate_segment",
            MapError::CurveSelfIntersecting { .. } => "self_intersecting",
            MapError::OutOfRange { .. } => "out_of_range",
            MapError::TooManyVertices { .. } => "too_many_vertices",
        }
    }
}

impl MapSpec {
    /// Grid dimensions `(width, height)` in cells: `ceil((max − min) / r)` per axis.
    /// Only meaningful on a validated spec.
    pub fn grid_size(&self) -> (usize, usize) {
        // The small tolerance keeps 5.0 / 0.1 = 50.000000000000004 at 50 cells.
        let w = ((self.bounds.max.x() - self.bounds.min.x()) / self.resolution - 1e-9).ceil();
        let h = ((self.bounds.max.y() - self.bounds.min.y()) / self.resolution - 1e-9).ceil();
        (w.max(1.0) as usize, h.max(1.0) as usize)
    }
}
