//! The contact-load iteration inside a Newmark step (§3.2.2.2): a load that depends on the rail
//! kinematics, F_z = −k_c (δ0 + u_z) (a preloaded spring pressing on the rail from a fixed point),
//! iterated to ε_d, ε_v, must reproduce the same track with that spring assembled into K.

use coupling::{ContactLoad, RailKinematics, RailPoint};
use fe_track::{read_track_file, TrackModel};
use fe_track::{Component, Spring, GROUND};
use fe_track::{LoadSource, Newmark, NewmarkParams};
use std::path::PathBuf;

const KC: f64 = 20e6;
const DELTA0: f64 = 5e-3;

struct SpringContact {
    point: RailPoint,
}

impl LoadSource for SpringContact {
    fn points(&mut self, _s: u64, _t: f64, out: &mut Vec<RailPoint>) -> fe_track::Result<()> {
        out.push(self.point);
        Ok(())
    }
    fn loads(
        &mut self,
        _s: u64,
        _t: f64,
        kin: &[RailKinematics],
        out: &mut Vec<ContactLoad>,
    ) -> fe_track::Result<()> {
        out.push(ContactLoad {
            wheel: 0,
            patch: 0,
            point: self.point,
            force: [0.0, 0.0, -KC * (DELTA0 + kin[0].displacement[2])],
            moment: [0.0; 3],
        });
        Ok(())
    }
}

struct Constant {
    load: ContactLoad,
}

impl LoadSource for Constant {
    fn loads(
        &mut self,
        _s: u64,
        _t: f64,
        _k: &[RailKinematics],
        out: &mut Vec<ContactLoad>,
    ) -> fe_track::Result<()> {
        out.push(self.load);
        Ok(())
    }
    fn uses_kinematics(&self) -> bool {
        false
    }
}

fn short_track() -> TrackModel {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/tracks/annex-c-thesis-fit.toml");
    let mut cfg = read_track_file(&path).unwrap();
    cfg.geometry = fe_track::GeometryConfig::Straight {
        length: 24.0,
        rail_spacing: 1.7,
    };
    cfg.segments[0].length = 24.0;
    cfg.gravity.enabled = false;
    TrackModel::build(cfg, path.parent().unwrap(), "test").unwrap()
}

/// The iterated solution stops when the contact-point changes are below ε_d = 1e-13 m and
/// ε_v = 1e-9 m/s; the fixed-point map contracts (k_c below the track's dynamic point
/// stiffness), so the remaining error is ≲ ε/(1 − ρ): tolerance 1e-10 m over the whole state.
#[test]
fn iterated_contact_matches_assembled_spring() {
    let m = short_track();
    let k = m.mesh.sleeper_nearest(12.0).unwrap();
    let s = m.mesh.sleepers[k].s + 0.1; // a rail node between sleepers
    let node = m.mesh.rails[0].nodes[m.mesh.rails[0]
        .s
        .iter()
        .position(|&x| (x - s).abs() < 1e-9)
        .unwrap()];
    let point = RailPoint {
        rail: 0,
        _pad: 0,
        s,
        offset: [0.0; 2],
    };
    let mut p = NewmarkParams::trapezoidal(2e-4);
    p.tolerance_displacement = 1e-13;
    p.tolerance_velocity = 1e-9;
    p.max_iterations = 200;
    let mut a = Newmark::new(m, p).unwrap();
    // Same track with the spring assembled.
    let mut mesh = short_track().mesh;
    mesh.springs.push(Spring {
        nodes: [node, GROUND],
        rotation: nalgebra::Matrix3::identity(),
        stiffness: [0.0, 0.0, KC, 0.0, 0.0, 0.0],
        damping: [0.0; 6],
        component: Component::Pad,
    });
    let mb = TrackModel::from_mesh(mesh, a.model().geometry.clone(), 0.0);
    let mut b = Newmark::new(mb, p).unwrap();
    let mut contact = SpringContact { point };
    let mut preload = Constant {
        load: ContactLoad {
            wheel: 0,
            patch: 0,
            point,
            force: [0.0, 0.0, -KC * DELTA0],
            moment: [0.0; 3],
        },
    };
    let mut iters = 0;
    for _ in 0..100 {
        let r = a.advance(&mut contact).unwrap();
        iters = iters.max(r.iterations);
        b.advance(&mut preload).unwrap();
    }
    let err = a
        .displacement()
        .iter()
        .zip(b.displacement())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let peak = b.displacement().iter().map(|x| x.abs()).fold(0.0, f64::max);
    eprintln!(
        "contact iteration: max iterations/step {iters}, max |Δd| {err:e} m (peak {peak:e} m)"
    );
    assert!(iters > 2, "the iteration must actually iterate");
    assert!(err < 1e-10, "{err:e}");
}

/// A diverging run stops with an error naming the step, time and DOF (here a load far beyond
/// anything physical drives the rail past the 1 m divergence bound in the first step).
#[test]
fn divergence_is_reported_with_step_and_dof() {
    let m = short_track();
    let mut nm = Newmark::new(m, NewmarkParams::trapezoidal(1e-3)).unwrap();
    let load = ContactLoad {
        wheel: 0,
        patch: 0,
        point: RailPoint {
            rail: 0,
            _pad: 0,
            s: 12.0,
            offset: [0.0; 2],
        },
        force: [0.0, 0.0, -1e12],
        moment: [0.0; 3],
    };
    match nm.step(&[load]) {
        Err(fe_track::FeError::Diverged { step, time, .. }) => {
            assert_eq!(step, 1);
            assert!((time - 1e-3).abs() < 1e-15);
        }
        other => panic!("expected divergence, got {other:?}"),
    }
    let nan = ContactLoad {
        force: [f64::NAN, 0.0, 0.0],
        ..load
    };
    let mut nm = Newmark::new(short_track(), NewmarkParams::trapezoidal(1e-3)).unwrap();
    assert!(matches!(nm.step(&[nan]), Err(fe_track::FeError::Load(_))));
}

/// Clamped rail ends remove the 6 DOFs of each of the four rail end nodes.
#[test]
fn clamped_rail_ends_remove_their_dofs() {
    let free = short_track().dof_count();
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/tracks/annex-c-thesis-fit.toml");
    let mut cfg = read_track_file(&path).unwrap();
    cfg.geometry = fe_track::GeometryConfig::Straight {
        length: 24.0,
        rail_spacing: 1.7,
    };
    cfg.segments[0].length = 24.0;
    cfg.gravity.enabled = false;
    cfg.rail_ends = fe_track::RailEnds::Clamped;
    let clamped = TrackModel::build(cfg, path.parent().unwrap(), "test")
        .unwrap()
        .dof_count();
    assert_eq!(free - clamped, 24);
}
