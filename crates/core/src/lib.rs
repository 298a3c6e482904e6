//! # skyplan-core
//!
//! The pure planner core of skyplan: no I/O, no async, no HTTP. It implements
//! Bai et al., "UAV Path Planning Based on Improved A* and DWA Algorithms"
//! (International Journal of Aerospace Engineering, 2021). Equation numbers in
//! the doc comments are the paper's.
//!
//! Pipeline: [`map::MapSpec`] → [`preprocess::preprocess`] (section 2) →
//! [`preprocess::ProcessedMap`] (occupancy [`grid::OccupancyGrid`] plus
//! [`clearance::ClearanceField`]) → [`plan::plan`] (standard / improved A*,
//! section 3) → key nodes → adaptive DWA ([`dwa`], section 4) fused with the
//! global path ([`fusion`], section 5) and flown closed-loop ([`sim`]).

pub mod astar;
pub mod clearance;
pub mod detection;
pub mod dwa;
pub mod fusion;
pub mod geometry;
pub mod grid;
pub mod map;
pub mod moves;
pub mod movingai;
pub mod params;
pub mod plan;
pub mod preprocess;
pub mod sim;
pub mod smooth;
pub mod visibility;
pub mod window;

pub use nalgebra::{Point2, Vector2};

/// A point in world (map) coordinates.
pub type Point = Point2<f64>;
