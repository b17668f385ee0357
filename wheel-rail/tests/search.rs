//! The bounded contact search against the exhaustive grid scan it replaces.
//!
//! `wheel_geometry` skips the grid points where interval bounds (exact bounds of the profile
//! splines over each node of a tree of grid intervals, and of the rail slope over the lateral
//! range the node can reach) prove the sign of `g'(S)`; `wheel_geometry_exhaustive` evaluates
//! `g'` at every grid point. A local minimum is a − → + sign change of `g'` between two grid
//! points, so both scans must find the same brackets with the same gap estimates, and the
//! refinement after the scan is shared code: the results must be **bit-identical** (tolerance
//! zero; forces are a deterministic function of this geometry and the state, so they are
//! identical too). Any pose where the bound were not rigorous would show up here as a missing or
//! moved minimum.

use coupling::{RailDeformation, RailKinematics, RigidRails};
use nalgebra::{Matrix3, Rotation3, Vector3};
use track_geometry::StraightTrack;
use wheel_rail::*;

/// Rails shifted laterally and vertically and tilted about their axis (exercises the rail
/// offset and tilt terms of the bounds).
struct Shifted;
impl RailDeformation for Shifted {
    fn at(&self, _w: u32, r: u32, _s: f64, _t: f64) -> RailKinematics {
        let sgn = if r == 0 { 1.0 } else { -1.0 };
        RailKinematics {
            displacement: [0.0, 1.5e-3 * sgn, -4e-4],
            rotation: [8e-3 * sgn, 0.0, 0.0],
            velocity: [0.0; 3],
        }
    }
}

fn pose(y: f64, yaw: f64, z: f64, roll: f64) -> (Vector3<f64>, Matrix3<f64>) {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
    (Vector3::new(10.0, y, z), *r.matrix())
}

#[test]
fn bounded_search_equals_exhaustive_scan() {
    let track = StraightTrack {
        length: 100.0,
        rail_spacing: 1.5,
    };
    let mut two_point = 0;
    let mut flange_only = 0;
    let mut tread_only = 0;
    let mut poses = 0;
    // (4 mm: the coarsest grid the default `min_separation` allows; the scan's nodes span
    // the widest profile ranges there.)
    for grid in [1e-3, 2.5e-4, 2e-3, 4e-3, 1e-5] {
        // The finest allowed grid (13 000 intervals) on a thinned sweep: deep trees.
        let thin = grid < 1e-4;
        let mut cfg = ContactModelConfig::manchester();
        cfg.search.grid_step_m = grid;
        let m = cfg.build(std::path::Path::new(".")).unwrap();
        let r0 = m.params.nominal_radius;
        let rails: [&dyn RailDeformation; 2] = [&RigidRails, &Shifted];
        for (ri, rails) in rails.iter().enumerate() {
            // Lateral shifts through tread, two-point and flange contact on either wheel.
            for i in 0..=96 {
                if thin && i % 8 != 0 {
                    continue;
                }
                let y = -12e-3 + 2.5e-4 * i as f64;
                for yaw in [-30e-3, -6e-3, 0.0, 2.4 * y, 25e-3] {
                    for roll in [-12e-3, -2e-3, 0.0, 1.3e-3, 15e-3] {
                        for dz in [-1e-4, 0.0, 2e-3] {
                            let (p, r) = pose(y, yaw, r0 + dz, roll);
                            for side in 0..2 {
                                let a = m.wheel_geometry(
                                    &ContactQuery {
                                        track: &track,
                                        rails: *rails,
                                        wheelset: 0,
                                        s_hint: 10.0,
                                        state: &WheelsetState {
                                            position: p,
                                            rotation: r,
                                            velocity: Vector3::zeros(),
                                            omega: Vector3::zeros(),
                                        },
                                        t: 0.0,
                                    },
                                    side,
                                );
                                let b = m.wheel_geometry_exhaustive(
                                    &ContactQuery {
                                        track: &track,
                                        rails: *rails,
                                        wheelset: 0,
                                        s_hint: 10.0,
                                        state: &WheelsetState {
                                            position: p,
                                            rotation: r,
                                            velocity: Vector3::zeros(),
                                            omega: Vector3::zeros(),
                                        },
                                        t: 0.0,
                                    },
                                    side,
                                );
                                poses += 1;
                                match (&a, &b) {
                                    (Ok(a), Ok(b)) => {
                                        assert_eq!(
                                            a, b,
                                            "grid {grid} rails {ri} y {y} yaw {yaw} roll {roll} \
                                             dz {dz} side {side}"
                                        );
                                        let c = a.candidates;
                                        match (c[0], c[1]) {
                                            (Some(t), Some(f)) if t.gap < 0.0 && f.gap < 0.0 => {
                                                two_point += 1
                                            }
                                            (None, Some(f)) if f.gap < 0.0 => flange_only += 1,
                                            (Some(t), None) if t.gap < 0.0 => tread_only += 1,
                                            _ => {}
                                        }
                                    }
                                    (Err(ea), Err(eb)) => {
                                        assert_eq!(ea.to_string(), eb.to_string())
                                    }
                                    _ => panic!(
                                        "grid {grid} y {y} yaw {yaw} roll {roll} dz {dz} side \
                                         {side}: {a:?} vs {b:?}"
                                    ),
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    eprintln!(
        "{poses} wheel poses: {tread_only} tread, {flange_only} flange, {two_point} two-point"
    );
    // The sweep must really contain every contact kind (not a vacuous comparison).
    assert!(tread_only > 1000 && flange_only > 100 && two_point > 100);
}

#[test]
fn bounded_search_on_track_geometry_with_irregular_rails() {
    // The same on track-geometry's straight track: the section axes there come from the
    // database interpolation, so n, b are not exactly the global axes.
    let m = ContactModelConfig::manchester()
        .build(std::path::Path::new("."))
        .unwrap();
    let tg = track_geometry::TrackGeometry::straight(100.0, 1.5);
    for i in 0..=60 {
        let y = -9e-3 + 3e-4 * i as f64;
        for (yaw, roll) in [(0.0, 0.0), (2.4 * y, 1e-3), (-0.01, -4e-3)] {
            let (p, r) = pose(y, yaw, m.params.nominal_radius - 5e-5, roll);
            for side in 0..2 {
                let a = m
                    .wheel_geometry(
                        &ContactQuery {
                            track: &tg,
                            rails: &RigidRails,
                            wheelset: 1,
                            s_hint: 10.0,
                            state: &WheelsetState {
                                position: p,
                                rotation: r,
                                velocity: Vector3::zeros(),
                                omega: Vector3::zeros(),
                            },
                            t: 0.0,
                        },
                        side,
                    )
                    .unwrap();
                let b = m
                    .wheel_geometry_exhaustive(
                        &ContactQuery {
                            track: &tg,
                            rails: &RigidRails,
                            wheelset: 1,
                            s_hint: 10.0,
                            state: &WheelsetState {
                                position: p,
                                rotation: r,
                                velocity: Vector3::zeros(),
                                omega: Vector3::zeros(),
                            },
                            t: 0.0,
                        },
                        side,
                    )
                    .unwrap();
                assert_eq!(a, b, "y {y} yaw {yaw} roll {roll} side {side}");
            }
        }
    }
}
