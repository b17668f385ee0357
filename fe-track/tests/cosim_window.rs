//! The co-simulation FE side with a moving window and fixed-point histories
//! (`[track.cosim]`): the window shifts only before the checkpoint of a coupling window, so a
//! rollback (iteration 1 with the same loads) reproduces iteration 0 bit for bit, also in the
//! window that shifted; the history files carry the columns of `railsim fe`; and the windowed
//! side agrees with the full-domain side to the window tolerance of `tests/window.rs`.

use coupling::{ContactLoad, RailKinematics};
use coupling::{InitInfo, Participant, StartMode, TrackSide, WindowCtx};
use fe_track::FeTrackSide;
use fe_track::{MovingLoad, MovingLoads};
use std::path::{Path, PathBuf};

const WINDOWS: u64 = 400;
const DT: f64 = 1e-3;

fn write_track(dir: &Path, window: bool) -> PathBuf {
    let src =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/tracks/quickstart-60m.toml");
    let mut t = std::fs::read_to_string(src)
        .unwrap()
        .replace("length = 60.0", "length = 150.0");
    if window {
        t.push_str(
            "\n[track.cosim.window]\nlength_m = 60.0\nmargin_behind_m = 15.0\nmargin_ahead_m = 15.0\nshift_m = 5.0\n",
        );
    }
    t.push_str(
        "\n[track.cosim.output]\nevery = 10\nrail_points = [{ rail = 0, s = 48.0 }, { rail = 1, s = 48.0 }, { rail = 0, s = 140.0 }]\nsleeper_points = [{ s = 48.0, node = 1 }, { s = 48.0, node = 5 }]\n",
    );
    let p = dir.join(if window { "w.toml" } else { "f.toml" });
    std::fs::write(&p, t).unwrap();
    p
}

fn rp(rail: u32, s: f64) -> coupling::RailPoint {
    coupling::RailPoint {
        rail,
        _pad: 0,
        s,
        offset: [0.0; 2],
    }
}

#[test]
fn windowed_cosim_side_rolls_back_exactly_and_writes_histories() {
    let dir = tempfile::tempdir().unwrap();
    let side = |window: bool| {
        let out = dir.path().join(if window { "w" } else { "f" });
        std::fs::create_dir_all(&out).unwrap();
        FeTrackSide::new(
            &write_track(dir.path(), window),
            DT,
            WINDOWS,
            StartMode::StaticEquilibrium,
            Some(&out),
        )
        .unwrap()
    };
    let (mut sw, mut sf) = (side(true), side(false));
    let geom = sw.solver().model().geometry.clone();
    let bogie: Vec<MovingLoad> = (0..4)
        .map(|i| MovingLoad {
            wheel: i,
            rail: i % 2,
            start_s: 43.0 - 2.5 * (i / 2) as f64,
            speed: 20.0,
            vertical: 70e3,
            lateral: 3e3,
            longitudinal: 0.0,
            offset: [0.0, 0.0],
        })
        .collect();
    let src = MovingLoads::new(bogie, vec![], geom);
    let at = |t: f64| -> Vec<ContactLoad> { (0..4).map(|i| src.load_at(i, t)).collect() };
    for s in [&mut sw, &mut sf] {
        s.announce().unwrap();
        s.initial_loads(&at(0.0)).unwrap();
        s.accept(&InitInfo::default()).unwrap();
    }
    let d_g = sw.solver().static_state().unwrap().to_vec();
    let zeros = vec![0.0; d_g.len()];
    let (mut k0, mut k1, mut kf): (
        Vec<RailKinematics>,
        Vec<RailKinematics>,
        Vec<RailKinematics>,
    ) = (Vec::new(), Vec::new(), Vec::new());
    let (mut err, mut b, mut peak) = (0.0f64, 0.0f64, 0.0f64);
    for w in 0..WINDOWS {
        let loads = at((w + 1) as f64 * DT);
        sw.solve(&WindowCtx::new(w, 0, DT), &loads, &mut k0)
            .unwrap();
        sw.solve(&WindowCtx::new(w, 1, DT), &loads, &mut k1)
            .unwrap();
        assert_eq!(k0, k1, "rollback in window {w} is not exact");
        sw.converged(w).unwrap();
        sf.solve(&WindowCtx::new(w, 0, DT), &loads, &mut kf)
            .unwrap();
        sf.converged(w).unwrap();
        for (p, q) in k1.iter().zip(&kf) {
            for c in 0..3 {
                err = err.max((p.displacement[c] - q.displacement[c]).abs());
            }
        }
        for l in &loads {
            let k = sf.solver().rail_kinematics(&l.point).unwrap();
            peak = peak.max(k.displacement[2].abs());
        }
        // B of tests/window.rs: the full side's load response at the held sections.
        let st = sw.solver().window_stats().unwrap();
        for s in [st.back_s, st.front_s] {
            if s.is_finite() {
                for rail in 0..2 {
                    let u = sf.solver().rail_kinematics(&rp(rail, s)).unwrap();
                    let g = sf
                        .solver()
                        .rail_kinematics_of(&rp(rail, s), &d_g, &zeros)
                        .unwrap();
                    for c in 0..3 {
                        b = b.max((u.displacement[c] - g.displacement[c]).abs());
                    }
                }
            }
        }
    }
    sw.finish().unwrap();
    sf.finish().unwrap();
    let st = sw.solver().window_stats().unwrap();
    // The bogie leads at 43 m and moves 8 m: the window (front at ≈ 60 m, margin 15 m,
    // shift 5 m) shifts twice.
    assert!(st.shifts >= 2, "{st:?}");
    // The bound of tests/window.rs: windowed error ≤ 2B + round-off.
    eprintln!(
        "cosim windowed vs full: max |Δ| {err:.3e} m, B {b:.3e} m, peak {peak:.3e} m, {} shifts",
        st.shifts
    );
    assert!(err <= 2.0 * b + 1e-12 * peak, "{err} > 2 × {b}");
    assert!(b < 6e-3 * peak);
    for name in ["rail_history.csv", "sleeper_history.csv"] {
        let w = std::fs::read_to_string(dir.path().join("w").join(name)).unwrap();
        let f = std::fs::read_to_string(dir.path().join("f").join(name)).unwrap();
        let hw = w.lines().next().unwrap();
        assert_eq!(hw, f.lines().next().unwrap());
        // One row at t0 and one every 10 windows.
        assert_eq!(w.lines().count(), 1 + 1 + (WINDOWS / 10) as usize, "{name}");
    }
    let w = std::fs::read_to_string(dir.path().join("w/rail_history.csv")).unwrap();
    // Same columns as `railsim fe` (fe_case.rs / history.rs).
    assert!(w.starts_with(
        "time_s,rail0_s48_ux_m,rail0_s48_uy_m,rail0_s48_uz_m,rail0_s48_vx_m_s,rail0_s48_vy_m_s,rail0_s48_vz_m_s,rail1_s48_ux_m"
    ));
    let last = w.lines().last().unwrap();
    assert!(last.starts_with("4.000000000e-1,"), "{last}");
    let s = std::fs::read_to_string(dir.path().join("w/sleeper_history.csv")).unwrap();
    assert!(s.starts_with("time_s,sleeper_s48_node1_ux_m,sleeper_s48_node1_uy_m,sleeper_s48_node1_uz_m,sleeper_s48_node5_ux_m"));
}

/// The shipped co-simulation track (1100 m curved, estimated rotational stiffnesses) builds,
/// with its window and the 8 + 8 history points of the thesis locations.
#[test]
fn shipped_cosim_track_builds_with_window_and_histories() {
    let p = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../configs/tracks/curved-thesis-approx-cosim.toml");
    let cfg = fe_track::read_track_file(&p).unwrap();
    let cs = cfg.cosim.clone().unwrap();
    assert_eq!(cs.output.rail_points.len(), 8);
    assert_eq!(cs.output.sleeper_points.len(), 8);
    assert!(cfg.sleepers["Sleeper1"].pad.stiffness.torsion > 1e3);
    let side = FeTrackSide::new(&p, 1e-3, 10, StartMode::Rest, None).unwrap();
    let st = side.solver().window_stats().unwrap();
    assert!(st.active_dofs < side.solver().model().dof_count() / 5);
    assert_eq!(side.solver().model().geometry.rail_spacing(), 1.7);
}

/// Regression (thesis §3.5.2 Case 3 diverged where a wheel's tread patch vanished): two patches
/// of one wheel at different places on the rail head (tread at +4 mm, flange root at −30 mm,
/// 10 mm lower) must describe the SAME motion of the rail cross-section. The FE sends each
/// point's kinematics relative to the t0 static state under that wheel, taken at the point's
/// own offset; the vehicle side recovers the cross-section motion as `u − θ × e`
/// (e = n·lat + b·vert). That must agree between the patches. With the old reference (the t0
/// kinematics of the first patch's point) they differed by θ0 × Δe, and the wheel's rail
/// jumped when its first patch vanished. Straight track, same s: equal to rounding
/// (|u| ~ 1e-4 m → 1e-12 bound); θ × Δe is asserted ≫ that, so the check is not vacuous.
#[test]
fn both_patches_of_a_wheel_send_the_same_cross_section_motion() {
    let dir = tempfile::tempdir().unwrap();
    let mut side = FeTrackSide::new(
        &write_track(dir.path(), false),
        DT,
        10,
        StartMode::StaticEquilibrium,
        None,
    )
    .unwrap();
    let geom = side.solver().model().geometry.clone();
    let patch = |p: u32, lat: f64, vert: f64, fy: f64, fz: f64| ContactLoad {
        wheel: 0,
        patch: p,
        point: coupling::RailPoint {
            rail: 0,
            _pad: 0,
            s: 60.3,
            offset: [lat, vert],
        },
        force: [0.0, fy, fz],
        moment: [0.0; 3],
    };
    let loads = vec![
        patch(0, 0.004, 0.0, -2e3, -40e3),
        patch(1, -0.030, -0.010, -6e3, -15e3),
        ContactLoad {
            wheel: 1,
            patch: 0,
            point: rp(1, 60.3),
            force: [0.0, 2e3, -55e3],
            moment: [0.0; 3],
        },
    ];
    side.announce().unwrap();
    side.initial_loads(&loads).unwrap();
    side.accept(&InitInfo::default()).unwrap();
    // The loads grow in window 0 (vertical ×1.5, lateral ×3), so the rail moves and rolls
    // relative to its t0 static state.
    let later: Vec<ContactLoad> = loads
        .iter()
        .map(|l| ContactLoad {
            force: [0.0, 3.0 * l.force[1], 1.5 * l.force[2]],
            ..*l
        })
        .collect();
    let mut kin = Vec::new();
    side.solve(&WindowCtx::new(0, 0, DT), &later, &mut kin)
        .unwrap();
    let section = |i: usize| {
        let l = &later[i];
        let f = geom.rail_frame(l.point.rail, l.point.s);
        let e = f.n * l.point.offset[0] + f.b * l.point.offset[1];
        let th = nalgebra::Vector3::from(kin[i].rotation);
        nalgebra::Vector3::from(kin[i].displacement) - th.cross(&e)
    };
    let (a, b) = (section(0), section(1));
    assert!((a - b).norm() < 1e-12, "patch 0 {a:?} vs patch 1 {b:?}");
    // not vacuous: the relative roll times the patches' distance is far above the bound, and
    // the rail did move
    let droll = nalgebra::Vector3::from(kin[1].rotation).norm() * 0.0344;
    assert!(
        droll > 1e-7,
        "relative rail roll × patch distance only {droll:e} m"
    );
    assert!(a.norm() > 1e-6, "the rail hardly moved: {a:?}");
    // the old reference's error, θ0 × Δe with θ0 the t0 static roll (absolute − relative):
    let abs = side
        .solver()
        .rail_kinematics(&later[1].point)
        .unwrap()
        .rotation;
    let th0 = nalgebra::Vector3::from(abs) - nalgebra::Vector3::from(kin[1].rotation);
    let old_err = th0.norm() * 0.0344;
    assert!(
        old_err > 1e-7,
        "t0 rail roll × patch distance only {old_err:e} m"
    );
}
