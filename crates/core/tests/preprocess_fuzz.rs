//! `preprocess` returns `Ok` or a field-naming error on arbitrary input: never
//! a panic (NaN, infinities, huge or tiny numbers, degenerate shapes).

use proptest::prelude::*;
use skyplan_core::map::{Bounds, Coord, CurveSegment, MapLimits, MapSpec, Obstacle};
use skyplan_core::preprocess::preprocess;

fn num() -> impl Strategy<Value = f64> {
    prop_oneof![
        30 => -5.0f64..25.0,
        10 => (-10i32..30).prop_map(|v| v as f64 * 0.5),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(0.0),
        1 => prop_oneof![Just(1e11), Just(-1e11), Just(1e13), Just(1e-300), Just(-0.0)],
    ]
}

fn coord() -> impl Strategy<Value = Coord> {
    (num(), num()).prop_map(|(x, y)| Coord::new(x, y))
}

fn segment() -> impl Strategy<Value = CurveSegment> {
    prop_oneof![
        coord().prop_map(CurveSegment::LineTo),
        (coord(), prop_oneof![num(), -7.0f64..7.0])
            .prop_map(|(center, sweep)| CurveSegment::Arc { center, sweep }),
    ]
}

fn obstacle() -> impl Strategy<Value = Obstacle> {
    prop_oneof![
        prop::collection::vec(coord(), 0..8).prop_map(|vertices| Obstacle::Polygon { vertices }),
        (coord(), num()).prop_map(|(center, radius)| Obstacle::Circle { center, radius }),
        (coord(), prop::collection::vec(segment(), 0..6))
            .prop_map(|(start, segments)| Obstacle::Curve { start, segments }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn preprocess_never_panics_on_arbitrary_maps(
        bounds in prop_oneof![
            8 => (-5.0f64..5.0, -5.0f64..5.0, 1.0f64..40.0, 1.0f64..40.0)
                .prop_map(|(x, y, w, h)| Bounds { min: Coord::new(x, y), max: Coord::new(x + w, y + h) }),
            1 => (coord(), coord()).prop_map(|(min, max)| Bounds { min, max }),
        ],
        resolution in prop_oneof![4 => Just(1.0), 4 => 0.3f64..2.0, 1 => num()],
        obstacles in prop::collection::vec(obstacle(), 0..5),
    ) {
        let spec = MapSpec { name: "fuzz".into(), bounds, resolution, obstacles };
        match preprocess(&spec, &MapLimits { max_cells: 20_000 }) {
            Ok(m) => {
                prop_assert_eq!(m.grid.len(), m.width() * m.height());
                prop_assert_eq!(m.polygons.len(), spec.obstacles.len());
            }
            Err(e) => {
                prop_assert!(!e.field().is_empty());
                prop_assert!(e.to_string().starts_with(&e.field()) || e.field() == "bounds" || e.field() == "name",
                    "message {:?} does not lead with its field {:?}", e.to_string(), e.field());
            }
        }
    }
}
