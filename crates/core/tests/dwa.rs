//! The adaptive DWA step (paper section 4) on synthetic grids.

use proptest::prelude::*;
use skyplan_core::clearance::point_square_distance_cells;
use skyplan_core::detection::{Capsule, Detection, Disc, ObstacleMemory, Pose, Velocity};
use skyplan_core::dwa::{adaptive_beta, unicycle, DwaPlanner, PlannerKind, StepInput, StepStatus};
use skyplan_core::grid::{Cell, OccupancyGrid};
use skyplan_core::params::{DwaParams, VehicleParams};
use skyplan_core::preprocess::ProcessedMap;
use skyplan_core::window::{in_va, in_vd, in_vs, Window};
use skyplan_core::Point;

fn open_map(n: usize) -> ProcessedMap {
    ProcessedMap::from_grid("open", OccupancyGrid::from_fn(n, n, |_, _| false))
}

/// Exact clearance of `p` to the occupied squares of `map` and to the map edge (brute force).
fn brute_known(map: &ProcessedMap, p: Point) -> f64 {
    let g = &map.grid;
    let mut best =
        p.x.min(g.width() as f64 - p.x)
            .min(p.y)
            .min(g.height() as f64 - p.y);
    for j in 0..g.height() {
        for i in 0..g.width() {
            if g.cells()[g.index(i, j)] {
                best = best.min(point_square_distance_cells(
                    p.x,
                    p.y,
                    Cell::new(i as u32, j as u32),
                ));
            }
        }
    }
    best
}

fn fly(
    map: &ProcessedMap,
    kind: PlannerKind,
    start: Pose,
    goal: Point,
    obstacles: &[Capsule],
    max_steps: usize,
) -> (bool, f64, Vec<Pose>) {
    let mut dwa = DwaPlanner::new(VehicleParams::default(), DwaParams::default());
    let dt = dwa.params().dt;
    let (mut pose, mut vel) = (start, Velocity::default());
    let mut min_clear = f64::INFINITY;
    let mut flown = vec![pose];
    for _ in 0..max_steps {
        let out = dwa.step(
            map,
            &StepInput {
                pose,
                velocity: vel,
                target: goal,
                target_is_goal: true,
                obstacles,
                kind,
            },
        );
        if out.status == StepStatus::Arrived {
            return (true, min_clear, flown);
        }
        vel = out.command;
        pose = unicycle(pose, vel, dt);
        flown.push(pose);
        let unk = obstacles
            .iter()
            .map(|c| c.distance(pose.x, pose.y))
            .fold(f64::INFINITY, f64::min);
        min_clear = min_clear.min(brute_known(map, pose.position())).min(unk);
    }
    (false, min_clear, flown)
}

#[test]
fn dwa_on_an_open_map_arrives() {
    let map = open_map(20);
    for kind in [PlannerKind::Dwa, PlannerKind::Fusion] {
        let (ok, clear, flown) = fly(
            &map,
            kind,
            Pose::new(2.0, 2.0, 0.0),
            Point::new(17.0, 15.0),
            &[],
            2000,
        );
        assert!(ok, "{kind:?} did not arrive");
        assert!(clear > VehicleParams::default().radius);
        let end = flown.last().unwrap().position();
        assert!((end - Point::new(17.0, 15.0)).norm() <= DwaParams::default().goal_tolerance);
    }
}

#[test]
fn dwa_goes_around_a_wall_between_start_and_goal() {
    // a wall x = 9..11, y = 4..16 across the straight line
    let map = ProcessedMap::from_grid(
        "wall",
        OccupancyGrid::from_fn(20, 20, |i, j| (9..11).contains(&i) && (8..12).contains(&j)),
    );
    let (ok, clear, _) = fly(
        &map,
        PlannerKind::Dwa,
        Pose::new(3.0, 10.0, 0.0),
        Point::new(17.0, 10.0),
        &[],
        3000,
    );
    assert!(ok);
    assert!(clear > VehicleParams::default().radius, "clearance {clear}");
}

#[test]
fn unknown_disc_ahead_is_avoided_with_clearance_above_the_radius() {
    let map = open_map(20);
    let obstacle = [Capsule::disc(Disc {
        center: Point::new(10.0, 10.0),
        radius: 1.0,
    })];
    for kind in [PlannerKind::Dwa, PlannerKind::Fusion] {
        let (ok, clear, _) = fly(
            &map,
            kind,
            Pose::new(3.0, 10.0, 0.0),
            Point::new(17.0, 10.0),
            &obstacle,
            3000,
        );
        assert!(ok, "{kind:?}");
        assert!(
            clear > VehicleParams::default().radius,
            "{kind:?} clearance {clear}"
        );
    }
}

#[test]
fn gap_narrower_than_twice_the_expansion_distance_is_not_flown_through() {
    let map = open_map(20);
    let params = DwaParams::default();
    let mut memory = ObstacleMemory::new(params.expansion_distance, None);
    // two discs with a 0.5 gap (≤ 2·0.3) straddling the straight line to the goal
    for (y, t) in [(9.35, 0.0), (10.65, 0.0)] {
        memory.insert(
            Detection::circle(10.0, y, 0.4)
                .to_world(&Pose::default(), 0)
                .unwrap(),
            t,
        );
    }
    let (ok, _, flown) = fly(
        &map,
        PlannerKind::Fusion,
        Pose::new(3.0, 10.0, 0.0),
        Point::new(17.0, 10.0),
        memory.capsules(),
        3000,
    );
    assert!(ok);
    for w in flown.windows(2) {
        let crosses = (w[0].x - 10.0) * (w[1].x - 10.0) <= 0.0;
        if crosses {
            let y = w[0].y;
            assert!(
                !(9.35..=10.65).contains(&y),
                "flew between the obstacles at y = {y}"
            );
        }
    }
}

#[test]
fn boxed_in_vehicle_is_blocked_and_brakes_as_hard_as_allowed() {
    let map = open_map(20);
    let vehicle = VehicleParams::default();
    // a ring of discs around the vehicle, closer than the radius margin for any motion
    let ring: Vec<Capsule> = (0..16)
        .map(|k| {
            let a = k as f64 * std::f64::consts::TAU / 16.0;
            Capsule::disc(Disc {
                center: Point::new(10.0 + 0.3 * a.cos(), 10.0 + 0.3 * a.sin()),
                radius: 0.05,
            })
        })
        .collect();
    let mut dwa = DwaPlanner::new(vehicle, DwaParams::default());
    let vel = Velocity::new(0.03, 0.1);
    let out = dwa.step(
        &map,
        &StepInput {
            pose: Pose::new(10.0, 10.0, 0.0),
            velocity: vel,
            target: Point::new(18.0, 18.0),
            target_is_goal: true,
            obstacles: &ring,
            kind: PlannerKind::Fusion,
        },
    );
    assert_eq!(out.status, StepStatus::Blocked);
    let dt = DwaParams::default().dt;
    assert!((out.command.v - (vel.v - vehicle.linear_decel * dt).max(vehicle.v_min)).abs() < 1e-12);
    assert!(out.command.omega.abs() < 1e-12);
}

#[test]
fn adaptive_beta_is_continuous_monotone_and_beta0_outside_the_threshold() {
    let (b0, eta, ds) = (0.3, 0.7, 0.8);
    assert_eq!(adaptive_beta(b0, eta, 2.0, ds), b0);
    assert!((adaptive_beta(b0, eta, ds, ds) - b0).abs() < 1e-12);
    assert!((adaptive_beta(b0, eta, 0.0, ds) - b0 * (1.0 - eta)).abs() < 1e-12);
    let mut last = 0.0;
    for k in 0..=100 {
        let b = adaptive_beta(b0, eta, k as f64 * 0.01, ds);
        assert!(b >= last);
        last = b;
    }
}

#[test]
fn out_of_bounds_counts_as_an_obstacle() {
    let map = open_map(10);
    let mut dwa = DwaPlanner::new(VehicleParams::default(), DwaParams::default());
    // flying fast at the edge, goal beyond it: no predicted point may leave the map
    let out = dwa.step(
        &map,
        &StepInput {
            pose: Pose::new(9.0, 5.0, 0.0),
            velocity: Velocity::new(0.04, 0.0),
            target: Point::new(30.0, 5.0),
            target_is_goal: false,
            obstacles: &[],
            kind: PlannerKind::Dwa,
        },
    );
    assert_eq!(out.status, StepStatus::Tracking);
    for p in dwa.trajectory() {
        assert!(p.x < 10.0 - VehicleParams::default().radius, "{p:?}");
    }
}

fn arb_state() -> impl Strategy<Value = (f64, f64, f64, f64, f64, u64)> {
    let v = VehicleParams::default();
    (
        v.v_min..=v.v_max,
        v.omega_min..=v.omega_max,
        -3.2f64..3.2,
        2.0f64..18.0,
        2.0f64..18.0,
        any::<u64>(),
    )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn window_is_exactly_the_intersection_of_vs_and_vd(
        cv in -0.01f64..0.06, cw in -0.5f64..0.5, v in -0.01f64..0.06, w in -0.5f64..0.5
    ) {
        let veh = VehicleParams::default();
        let dt = DwaParams::default().dt;
        let c = Velocity::new(cv, cw);
        let both = in_vs(&veh, v, w) && in_vd(&veh, c, dt, v, w);
        match Window::new(&veh, c, dt) {
            Some(win) => {
                let inside = (win.v_lo..=win.v_hi).contains(&v) && (win.omega_lo..=win.omega_hi).contains(&w);
                prop_assert_eq!(inside, both);
                for k in 0..7 {
                    let (sv, sw) = (win.v_sample(k, 7), win.omega_sample(k, 7));
                    prop_assert!(in_vs(&veh, sv, sw) && in_vd(&veh, c, dt, sv, sw));
                }
            }
            None => prop_assert!(!both),
        }
    }

    #[test]
    fn commands_stay_in_vs_vd_and_va_and_never_break_a_limit(
        (cv, cw, th, x, y, seed) in arb_state(), kind in prop_oneof![Just(PlannerKind::Dwa), Just(PlannerKind::Fusion)]
    ) {
        let mut s = seed;
        let grid = OccupancyGrid::from_fn(20, 20, |_, _| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (s >> 59) == 0
        });
        let map = ProcessedMap::from_grid("random", grid);
        let veh = VehicleParams::default();
        let params = DwaParams::default();
        let obstacles: Vec<Capsule> = (0..8).map(|k| {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let a = (s >> 11) as f64 / (1u64 << 53) as f64;
            Capsule::disc(Disc { center: Point::new(x + 3.0 * (a * std::f64::consts::TAU + k as f64).cos(), y + 3.0 * (a * std::f64::consts::TAU).sin()), radius: 0.2 * a })
        }).collect();
        let mut dwa = DwaPlanner::new(veh, params);
        let c = Velocity::new(cv, cw);
        let pose = Pose::new(x, y, th);
        let out = dwa.step(&map, &StepInput {
            pose, velocity: c, target: Point::new(19.0 - x, 19.0 - y), target_is_goal: seed % 2 == 0,
            obstacles: &obstacles, kind,
        });
        let cmd = out.command;
        prop_assert!(in_vs(&veh, cmd.v, cmd.omega), "{:?}", cmd);
        prop_assert!(in_vd(&veh, c, params.dt, cmd.v, cmd.omega), "{:?} from {:?}", cmd, c);
        if out.status == StepStatus::Tracking {
            // every predicted point keeps the radius (exact brute-force check) …
            let traj = dwa.trajectory();
            let mut end_clear = f64::INFINITY;
            for p in traj.iter().skip(1) {
                let unk = obstacles.iter().map(|o| o.distance(p.x, p.y)).fold(f64::INFINITY, f64::min);
                end_clear = brute_known(&map, p.position()).min(unk);
                prop_assert!(end_clear > veh.radius, "point {:?} clearance {}", p, end_clear);
            }
            // … and the speed can stop before the nearest obstacle along it (Va, eq. 9)
            let length = cmd.v * params.steps() as f64 * params.dt;
            prop_assert!(in_va(&veh, cmd.v, length + end_clear.min(params.dist_cap) - veh.radius));
        }
    }
}
