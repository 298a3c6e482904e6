//! TEMPORARY stand-in for `skyplan_core::fusion::FusedPlanner` until the core's
//! fused planner lands; built only on the core's public DWA step and obstacle
//! memory. To be deleted when the session switches to the core type.

use skyplan_core::detection::{Detection, ObstacleMemory, Pose, Velocity};
use skyplan_core::dwa::{DwaPlanner, PlannerKind, StepInput, StepStatus};
use skyplan_core::map::Coord;
use skyplan_core::params::{DwaParams, VehicleParams};
use skyplan_core::preprocess::ProcessedMap;
use skyplan_core::Point;

pub struct FusedPlanner {
    dwa: DwaPlanner,
    memory: ObstacleMemory,
    keys: Vec<Point>,
    sub: usize,
    time: f64,
}

pub struct FusedStep {
    pub command: Velocity,
    pub status: StepStatus,
    pub beta_r: f64,
    pub d_min: f64,
    pub subgoal_index: usize,
}

impl FusedPlanner {
    pub fn new(vehicle: VehicleParams, params: DwaParams, _path: &[Coord], keys: &[Coord]) -> Self {
        FusedPlanner {
            dwa: DwaPlanner::new(vehicle, params),
            memory: ObstacleMemory::new(params.expansion_distance, params.memory_decay),
            keys: keys.iter().map(|c| c.to_point()).collect(),
            sub: 1.min(keys.len().saturating_sub(1)),
            time: 0.0,
        }
    }
    pub fn params(&self) -> &DwaParams {
        self.dwa.params()
    }
    pub fn memory(&self) -> &ObstacleMemory {
        &self.memory
    }
    pub fn trajectory(&self) -> &[Pose] {
        self.dwa.trajectory()
    }
    pub fn set_global_path(&mut self, _path: &[Coord], keys: &[Coord]) {
        self.keys = keys.iter().map(|c| c.to_point()).collect();
        self.sub = 1.min(self.keys.len().saturating_sub(1));
    }
    pub fn step(&mut self, map: &ProcessedMap, pose: Pose, velocity: Velocity, detections: &[Detection]) -> FusedStep {
        let p = *self.dwa.params();
        self.memory.expire(self.time);
        for (k, d) in detections.iter().enumerate() {
            if let Ok(disc) = d.to_world(&pose, k) {
                self.memory.insert(disc, self.time);
            }
        }
        while self.sub + 1 < self.keys.len() && (self.keys[self.sub] - pose.position()).norm() <= p.subgoal_radius {
            self.sub += 1;
        }
        let target = self.keys[self.sub];
        let out = self.dwa.step(
            map,
            &StepInput {
                pose,
                velocity,
                target,
                target_is_goal: self.sub + 1 == self.keys.len(),
                obstacles: self.memory.capsules(),
                kind: PlannerKind::Fusion,
            },
        );
        self.time += p.dt;
        FusedStep {
            command: out.command,
            status: out.status,
            beta_r: out.beta_r,
            d_min: out.d_min,
            subgoal_index: self.sub,
        }
    }
}
