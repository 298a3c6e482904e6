//! Preprocessing of a 2000 × 2000 map with 500 mixed obstacles (issue target:
//! under 1 s in release). Run with `cargo bench -p skyplan-core --bench preprocess`.
//!
//! The map is generated deterministically: 200 star-shaped polygons (many of
//! them concave), 150 circles and 150 curves with arcs (sectors, stadiums,
//! circular segments and crescents), radii 3–40 cells, scattered over the map.

use criterion::{criterion_group, criterion_main, Criterion};
use skyplan_core::clearance::ClearanceField;
use skyplan_core::map::{Bounds, Coord, CurveSegment, MapLimits, MapSpec, Obstacle};
use skyplan_core::preprocess::preprocess;
use std::f64::consts::{PI, TAU};
use std::hint::black_box;

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + self.next() * (hi - lo)
    }
}

fn c(x: f64, y: f64) -> Coord {
    Coord::new(x, y)
}

fn at(cx: f64, cy: f64, r: f64, t: f64) -> Coord {
    c(cx + r * t.cos(), cy + r * t.sin())
}

/// The benchmark map: `size` × `size` cells at resolution 1 with `n` obstacles.
pub fn mixed_map(size: f64, n: usize, seed: u64) -> MapSpec {
    let mut rng = Rng(seed | 1);
    let mut obstacles = Vec::with_capacity(n);
    for k in 0..n {
        let (cx, cy) = (rng.range(0.0, size), rng.range(0.0, size));
        let r = rng.range(3.0, 40.0);
        let o = match k % 10 {
            0..=3 => {
                // Star polygon; alternating radii make it concave.
                let m = 5 + (rng.next() * 8.0) as usize;
                let vertices = (0..m)
                    .map(|i| {
                        let t = (i as f64 + rng.range(0.0, 0.45)) * TAU / m as f64;
                        let rr = if i % 2 == 0 {
                            r
                        } else {
                            r * rng.range(0.3, 1.0)
                        };
                        at(cx, cy, rr, t)
                    })
                    .collect();
                Obstacle::Polygon { vertices }
            }
            4..=6 => Obstacle::Circle {
                center: c(cx, cy),
                radius: r,
            },
            7 => {
                // Sector (concave when the sweep exceeds π).
                let t0 = rng.range(0.0, TAU);
                Obstacle::Curve {
                    start: at(cx, cy, r, t0),
                    segments: vec![
                        CurveSegment::Arc {
                            center: c(cx, cy),
                            sweep: rng.range(0.5, TAU - 0.5),
                        },
                        CurveSegment::LineTo(c(cx, cy)),
                    ],
                }
            }
            8 => {
                // Stadium: two lines joined by half circles.
                let dir = rng.range(0.0, TAU);
                let len = rng.range(2.0, 30.0);
                let rr = r * 0.4;
                let (dx, dy) = (dir.cos(), dir.sin());
                let (nx, ny) = (-dy, dx);
                let (bx, by) = (cx + dx * len, cy + dy * len);
                Obstacle::Curve {
                    start: c(cx - nx * rr, cy - ny * rr),
                    segments: vec![
                        CurveSegment::LineTo(c(bx - nx * rr, by - ny * rr)),
                        CurveSegment::Arc {
                            center: c(bx, by),
                            sweep: PI,
                        },
                        CurveSegment::LineTo(c(cx + nx * rr, cy + ny * rr)),
                        CurveSegment::Arc {
                            center: c(cx, cy),
                            sweep: PI,
                        },
                    ],
                }
            }
            _ => {
                // Crescent: disc minus an offset disc.
                let (r1, r2, d) = (r, r * 0.8, r * 0.7);
                let rot = rng.range(0.0, TAU);
                let x = (r1 * r1 - r2 * r2 + d * d) / (2.0 * d);
                let y = (r1 * r1 - x * x).sqrt();
                let (ax, ay) = (rot.cos(), rot.sin());
                let (c2x, c2y) = (cx + ax * d, cy + ay * d);
                let pa = (cx + ax * x - ay * y, cy + ay * x + ax * y);
                let pb = (cx + ax * x + ay * y, cy + ay * x - ax * y);
                let ang = |ox: f64, oy: f64, p: (f64, f64)| (p.1 - oy).atan2(p.0 - ox);
                let outer = (ang(cx, cy, pb) - ang(cx, cy, pa)).rem_euclid(TAU);
                let inner = -(ang(c2x, c2y, pb) - ang(c2x, c2y, pa)).rem_euclid(TAU);
                Obstacle::Curve {
                    start: c(pa.0, pa.1),
                    segments: vec![
                        CurveSegment::Arc {
                            center: c(cx, cy),
                            sweep: outer,
                        },
                        CurveSegment::Arc {
                            center: c(c2x, c2y),
                            sweep: inner,
                        },
                    ],
                }
            }
        };
        obstacles.push(o);
    }
    MapSpec {
        name: "bench-2000".into(),
        bounds: Bounds {
            min: c(0.0, 0.0),
            max: c(size, size),
        },
        resolution: 1.0,
        obstacles,
    }
}

fn bench(c: &mut Criterion) {
    let spec = mixed_map(2000.0, 500, 0x5eed);
    let limits = MapLimits::default();
    let m = preprocess(&spec, &limits).expect("benchmark map is valid");
    eprintln!(
        "bench map: {} x {} cells, {} obstacles, {} occupied ({:.1} %), {} µs in one run",
        m.width(),
        m.height(),
        spec.obstacles.len(),
        m.occupied(),
        100.0 * m.occupied() as f64 / (m.width() * m.height()) as f64,
        m.preprocess_us
    );
    let mut g = c.benchmark_group("preprocess");
    g.sample_size(20);
    g.bench_function("2000x2000_500_mixed_obstacles", |b| {
        b.iter(|| preprocess(black_box(&spec), &limits).unwrap())
    });
    // Same grid without obstacles: grid allocation + clearance field only, so
    // the difference to the benchmark above is the obstacle work.
    let empty = MapSpec {
        obstacles: vec![],
        ..spec.clone()
    };
    g.bench_function("2000x2000_no_obstacles", |b| {
        b.iter(|| preprocess(black_box(&empty), &limits).unwrap())
    });
    g.bench_function("validate_only", |b| {
        b.iter(|| black_box(&spec).validate(&limits).unwrap())
    });
    g.bench_function("clearance_field_only", |b| {
        b.iter(|| ClearanceField::new(black_box(&m.grid)))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
