//! The Newmark time loop allocates nothing: a counting global allocator checks 200 steps with
//! moving loads (after one warm-up step) and 50 co-simulation `step` calls, for the full-domain
//! solver and for the moving-window solver between shifts (a shift allocates by design: it
//! extracts the new window's sub-matrices and re-factorises; the steps checked here do not
//! shift, which is asserted).
#![allow(unsafe_code)] // a GlobalAlloc wrapper needs `unsafe impl`; test binary only.

use fe_track::{read_track_file, TrackModel};
use fe_track::{MovingLoad, MovingLoads};
use fe_track::{Newmark, NewmarkParams};
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn time_loop_does_not_allocate() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/tracks/annex-c-thesis-fit.toml");
    let mut cfg = read_track_file(&path).unwrap();
    cfg.geometry = fe_track::GeometryConfig::Straight {
        length: 30.0,
        rail_spacing: 1.7,
    };
    cfg.segments[0].length = 30.0;
    let model = TrackModel::build(cfg, path.parent().unwrap(), "test").unwrap();
    let geom = model.geometry.clone();
    let mut nm = Newmark::new(model, NewmarkParams::trapezoidal(1e-4)).unwrap();
    let loads: Vec<MovingLoad> = (0..8)
        .map(|i| MovingLoad {
            wheel: i,
            rail: i % 2,
            start_s: 5.0 + (i / 2) as f64 * 2.5,
            speed: 20.0,
            vertical: 8e4,
            lateral: 5e3,
            longitudinal: 1e3,
            offset: [0.0, 0.0],
        })
        .collect();
    let mut src = MovingLoads::new(loads, vec![(0.0, 1.0), (1.0, 1.2)], geom);
    nm.advance(&mut src).unwrap();
    let fixed: Vec<coupling::ContactLoad> = (0..8).map(|i| src.load_at(i, 0.0)).collect();
    let mut cp = nm.checkpoint();
    let before = ALLOCS.load(Ordering::Relaxed);
    for _ in 0..200 {
        nm.advance(&mut src).unwrap();
    }
    nm.checkpoint_into(&mut cp);
    for _ in 0..50 {
        nm.step(&fixed).unwrap();
    }
    nm.restore(&cp).unwrap();
    let p = fixed[0].point;
    let k = nm.rail_kinematics(&p).unwrap();
    let after = ALLOCS.load(Ordering::Relaxed);
    assert!(k.is_finite());
    assert_eq!(
        after - before,
        0,
        "the time loop allocated {} times",
        after - before
    );
    assert_eq!(nm.step_index(), 201);

    // The moving-window solver, between shifts.
    let mut cfg = read_track_file(&path).unwrap();
    cfg.geometry = fe_track::GeometryConfig::Straight {
        length: 120.0,
        rail_spacing: 1.7,
    };
    cfg.segments[0].length = 120.0;
    let model = TrackModel::build(cfg, path.parent().unwrap(), "test").unwrap();
    let geom = model.geometry.clone();
    let params = NewmarkParams {
        window: Some(fe_track::WindowParams {
            length_m: 60.0,
            margin_behind_m: 15.0,
            margin_ahead_m: 15.0,
            shift_m: 10.0,
        }),
        ..NewmarkParams::trapezoidal(1e-4)
    };
    let mut nm = Newmark::new(model, params).unwrap();
    let loads: Vec<MovingLoad> = (0..8)
        .map(|i| MovingLoad {
            wheel: i,
            rail: i % 2,
            start_s: 20.0 + (i / 2) as f64 * 2.5,
            speed: 20.0,
            vertical: 8e4,
            lateral: 5e3,
            longitudinal: 1e3,
            offset: [0.0, 0.0],
        })
        .collect();
    let mut src = MovingLoads::new(loads, vec![], geom);
    let l0: Vec<coupling::ContactLoad> = (0..8).map(|i| src.load_at(i, 0.0)).collect();
    nm.initialise_static(&l0).unwrap();
    assert!(!nm.advance(&mut src).unwrap().shifted);
    let fixed: Vec<coupling::ContactLoad> = (0..8).map(|i| src.load_at(i, 0.0)).collect();
    let mut cp = nm.checkpoint();
    let pos = nm.window_pos();
    let before = ALLOCS.load(Ordering::Relaxed);
    let mut shifted = false;
    for _ in 0..200 {
        shifted |= nm.advance(&mut src).unwrap().shifted;
    }
    nm.checkpoint_into(&mut cp);
    for _ in 0..50 {
        nm.ensure_window_for_loads(&fixed).unwrap();
        nm.step(&fixed).unwrap();
    }
    nm.restore(&cp).unwrap();
    let k = nm.rail_kinematics(&fixed[0].point).unwrap();
    let after = ALLOCS.load(Ordering::Relaxed);
    assert!(!shifted && nm.window_pos() == pos);
    assert!(k.is_finite());
    assert_eq!(
        after - before,
        0,
        "the windowed time loop allocated {} times",
        after - before
    );
}
