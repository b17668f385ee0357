//! Cost of the hot-path queries used by the contact search and the FE mesher.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use std::hint::black_box;
use track_geometry::{
    ElementConfig, Interpolation, Irregularities, LayoutConfig, StartPose, TrackGeometry,
};

fn curved() -> TrackGeometry {
    let layout = LayoutConfig {
        rail_spacing_m: 1.5,
        gauge_m: Some(1.435),
        rail_inclination: 0.025,
        sample_spacing_m: 1.0,
        start: StartPose::default(),
        elements: vec![
            ElementConfig::Straight {
                length_m: 200.0,
                cant_m: 0.0,
            },
            ElementConfig::Clothoid {
                length_m: 120.0,
                curvature_end_per_m: 0.0023,
                cant_end_m: -0.12,
            },
            ElementConfig::Circular {
                length_m: 400.0,
                curvature_per_m: 0.0023,
                cant_m: -0.12,
            },
            ElementConfig::Clothoid {
                length_m: 120.0,
                curvature_end_per_m: 0.0,
                cant_end_m: 0.0,
            },
            ElementConfig::Straight {
                length_m: 260.0,
                cant_m: 0.0,
            },
        ],
    };
    TrackGeometry::from_layout(&layout).expect("valid layout")
}

/// `curved()` with smooth mm-size irregularities on 2 cm samples (spline knots as in the
/// vehicle benchmark case).
fn curved_irregular() -> TrackGeometry {
    let s: Vec<f64> = (0..=55_000).map(|i| i as f64 * 0.02).collect();
    let wave = |a: f64, k: f64| -> Vec<f64> { s.iter().map(|&x| a * (k * x).sin()).collect() };
    let irr = Irregularities::from_rail_profiles(
        s.clone(),
        wave(2e-3, 0.41),
        wave(1e-3, 0.33),
        wave(2e-3, 0.47),
        wave(1e-3, 0.29),
        Interpolation::Cubic,
    )
    .expect("valid irregularities");
    curved().with_irregularities(irr)
}

fn bench(c: &mut Criterion) {
    let g = curved();
    let gi = curved_irregular();
    c.bench_function("rail_frame with irregularities", |b| {
        let mut s = 0.0;
        b.iter(|| {
            s = (s + 0.731) % 1100.0;
            black_box(gi.rail_frame(0, black_box(s)))
        })
    });
    c.bench_function("from_layout 1100 m", |b| b.iter(curved));
    c.bench_function("rail_frame", |b| {
        let mut s = 0.0;
        b.iter(|| {
            s = (s + 0.731) % 1100.0;
            black_box(g.rail_frame(0, black_box(s)))
        })
    });
    c.bench_function("project (hint 0.1 m off)", |b| {
        let mut s = 0.0;
        b.iter(|| {
            s = (s + 0.731) % 1090.0 + 1.0;
            let f = g.rail_frame(1, s);
            let p: Vector3<f64> = f.position + f.n * 0.02 + f.b * 0.01;
            black_box(g.project(1, &p, s + 0.1))
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
