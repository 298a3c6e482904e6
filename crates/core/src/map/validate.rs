//! Validation of an uploaded [`MapSpec`]: every rejection names the field.
//!
//! Decisions:
//! - Numbers must be finite and of magnitude at most [`MAX_COORDINATE`]
//!   (coordinates, radii, sweeps, resolution, bounds). JSON cannot carry NaN
//!   or infinity, but Rust callers can.
//! - The name must be non-blank, at most [`MAX_NAME_CHARS`] characters, and
//!   free of control characters.
//! - A polygon lists each vertex once (it closes implicitly), has at least 3
//!   vertices, not all collinear (zero area), and is simple: no two
//!   non-adjacent edges touch or cross and no two adjacent edges overlap.
//! - A curve has at least one segment; a `line_to` must move the current
//!   point; an arc needs a centre distinct from the current point and a sweep
//!   with 0 < |sweep| ≤ 2π (a full turn is allowed, e.g. a circle drawn as a
//!   curve; more than a full turn would retrace itself). The boundary must be
//!   a simple closed curve enclosing positive area. The closing line back to
//!   `start` counts as segment `segments.len()` in error messages.
//! - A polygon has at most [`MAX_OBSTACLE_VERTICES`] vertices, a curve at most
//!   as many segments.
//! - Obstacles may lie partly or wholly outside the bounds; only the part
//!   inside is rasterized.
//! - At most `limits.max_cells` cells, and never more than [`MAX_CELLS`].

use super::{Coord, MapError, MapLimits, MapSpec, Obstacle, MAX_CELLS};
use crate::geometry::curve::{self, Step};
use crate::geometry::{all_collinear, first_repeated_point, first_self_intersection};
use crate::Point;
use std::f64::consts::TAU;

/// Largest accepted magnitude of any number in a map.
pub const MAX_COORDINATE: f64 = 1e12;
/// Longest accepted map name, in characters.
pub const MAX_NAME_CHARS: usize = 200;
/// Most vertices of one polygon, or segments of one curve. The
/// self-intersection check sweeps edges in x order and is near-linear for
/// ordinary shapes, but quadratic for contrived ones (many long edges through
/// one spot); the cap bounds that to well under a second per obstacle.
pub const MAX_OBSTACLE_VERTICES: usize = 10_000;

fn number(field: impl FnOnce() -> String, v: f64) -> Result<(), MapError> {
    if !v.is_finite() {
        return Err(MapError::NonFinite { field: field() });
    }
    if v.abs() > MAX_COORDINATE {
        return Err(MapError::OutOfRange {
            field: field(),
            value: v,
            limit: MAX_COORDINATE,
        });
    }
    Ok(())
}

fn coord(field: impl Fn() -> String, c: Coord) -> Result<(), MapError> {
    number(&field, c.x())?;
    number(&field, c.y())
}

impl MapSpec {
    /// Checks the map against the rules above and `limits`; the first problem
    /// found is returned, naming its field (see [`MapError::field`]).
    pub fn validate(&self, limits: &MapLimits) -> Result<(), MapError> {
        validate_name(&self.name)?;
        number(|| "resolution".into(), self.resolution)?;
        if self.resolution <= 0.0 {
            return Err(MapError::NonPositiveResolution(self.resolution));
        }
        let (min, max) = (self.bounds.min, self.bounds.max);
        coord(|| "bounds.min".into(), min)?;
        coord(|| "bounds.max".into(), max)?;
        if !(max.x() > min.x() && max.y() > min.y()) {
            return Err(MapError::InvalidBounds { min, max });
        }
        let cells_along = |extent: f64| (extent / self.resolution - 1e-9).ceil().max(1.0);
        let cells = cells_along(max.x() - min.x()) * cells_along(max.y() - min.y());
        let limit = limits.max_cells.min(MAX_CELLS);
        if cells > limit as f64 {
            return Err(MapError::TooManyCells {
                cells: cells.min(u64::MAX as f64) as u64,
                limit,
            });
        }
        for (index, obstacle) in self.obstacles.iter().enumerate() {
            validate_obstacle(index, obstacle)?;
        }
        Ok(())
    }
}

fn validate_name(name: &str) -> Result<(), MapError> {
    if name.trim().is_empty() {
        return Err(MapError::InvalidName("must not be empty".into()));
    }
    let n = name.chars().count();
    if n > MAX_NAME_CHARS {
        return Err(MapError::InvalidName(format!(
            "must be at most {MAX_NAME_CHARS} characters, got {n}"
        )));
    }
    if name.chars().any(char::is_control) {
        return Err(MapError::InvalidName(
            "must not contain control characters".into(),
        ));
    }
    Ok(())
}

fn validate_obstacle(index: usize, obstacle: &Obstacle) -> Result<(), MapError> {
    match obstacle {
        Obstacle::Polygon { vertices } => validate_polygon(index, vertices),
        Obstacle::Circle { center, radius } => {
            coord(|| format!("obstacles[{index}].center"), *center)?;
            number(|| format!("obstacles[{index}].radius"), *radius)?;
            if *radius <= 0.0 {
                return Err(MapError::NonPositiveRadius {
                    index,
                    radius: *radius,
                });
            }
            Ok(())
        }
        Obstacle::Curve { start, segments } => validate_curve(index, *start, segments),
    }
}

fn validate_polygon(index: usize, vertices: &[Coord]) -> Result<(), MapError> {
    for (k, v) in vertices.iter().enumerate() {
        coord(|| format!("obstacles[{index}].vertices[{k}]"), *v)?;
    }
    if vertices.len() > MAX_OBSTACLE_VERTICES {
        return Err(MapError::TooManyVertices {
            index,
            list: "vertices",
            count: vertices.len(),
            limit: MAX_OBSTACLE_VERTICES,
        });
    }
    if vertices.len() < 3 {
        return Err(MapError::TooFewVertices {
            index,
            count: vertices.len(),
        });
    }
    let pts: Vec<Point> = vertices.iter().map(|v| v.to_point()).collect();
    if let Some((first, second)) = first_repeated_point(&pts) {
        return Err(MapError::RepeatedVertex {
            index,
            first,
            second,
        });
    }
    if all_collinear(&pts) {
        return Err(MapError::ZeroArea { index });
    }
    if let Some((edge_a, edge_b)) = first_self_intersection(&pts) {
        return Err(MapError::SelfIntersecting {
            index,
            edge_a,
            edge_b,
        });
    }
    Ok(())
}

fn validate_curve(
    index: usize,
    start: Coord,
    segments: &[super::CurveSegment],
) -> Result<(), MapError> {
    use super::CurveSegment;
    coord(|| format!("obstacles[{index}].start"), start)?;
    if segments.is_empty() {
        return Err(MapError::EmptyCurve { index });
    }
    if segments.len() > MAX_OBSTACLE_VERTICES {
        return Err(MapError::TooManyVertices {
            index,
            list: "segments",
            count: segments.len(),
            limit: MAX_OBSTACLE_VERTICES,
        });
    }
    let mut steps = Vec::with_capacity(segments.len());
    let mut cur = start.to_point();
    let mut all_lines = true;
    let mut points = vec![cur];
    for (k, seg) in segments.iter().enumerate() {
        let degenerate = |reason: &str| MapError::DegenerateSegment {
            index,
            segment: k,
            reason: reason.into(),
        };
        match *seg {
            CurveSegment::LineTo(p) => {
                coord(|| format!("obstacles[{index}].segments[{k}].line_to"), p)?;
                let p = p.to_point();
                if p == cur {
                    return Err(degenerate("line_to repeats the current point"));
                }
                steps.push(Step::LineTo(p));
                cur = p;
                points.push(p);
            }
            CurveSegment::Arc { center, sweep } => {
                coord(
                    || format!("obstacles[{index}].segments[{k}].arc.center"),
                    center,
                )?;
                number(
                    || format!("obstacles[{index}].segments[{k}].arc.sweep"),
                    sweep,
                )?;
                if sweep == 0.0 || sweep.abs() > TAU * (1.0 + 1e-12) {
                    return Err(MapError::InvalidSweep {
                        index,
                        segment: k,
                        sweep,
                    });
                }
                let center = center.to_point();
                if center == cur {
                    return Err(degenerate(
                        "arc centre coincides with the current point (zero radius)",
                    ));
                }
                let sweep = sweep.clamp(-TAU, TAU);
                steps.push(Step::Arc { center, sweep });
                cur = curve::Arc::new(cur, center, sweep).to;
                all_lines = false;
            }
        }
    }
    if all_lines && all_collinear(&points) {
        return Err(MapError::ZeroArea { index });
    }
    let pieces = curve::closed_boundary(start.to_point(), &steps);
    if let Some((segment_a, segment_b)) = curve::first_intersection(&pieces) {
        return Err(MapError::CurveSelfIntersecting {
            index,
            segment_a,
            segment_b,
            closing: segments.len(),
        });
    }
    let scale = curve::extent(&pieces);
    if curve::enclosed_area(&pieces).abs() <= 1e-12 * scale * scale {
        return Err(MapError::ZeroArea { index });
    }
    Ok(())
}
