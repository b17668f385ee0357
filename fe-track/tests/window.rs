//! The moving active window against the full-domain solution (tests for [`fe_track::window`]).
//!
//! The same Newmark run (Annex C thesis-fit track, one bogie of 70 kN wheels at 20 m/s,
//! Δt = 1 ms, static start) is made on the whole track and with a moving window that shifts at
//! least twice. The window holds the track outside it at the static gravity state, which is the
//! full solution minus its load response `u`. So the windowed error is driven by the
//! full-domain `u` at the held end sections: statically that is `e^{−βx}` of the load response
//! at a margin `x` from the nearest load (β ≈ 0.9 1/m here, see `beta()`), and dynamically the
//! free vibration left behind the bogie and the waves it sheds. The tests measure that driving
//! amplitude `B` in the full run at the windowed run's held sections, and require the windowed
//! error at the load points and at fixed probes to be below `2 B` (a wave reflected at a held
//! section can at most double the amplitude there; the error decays again on the way back to
//! the probes) plus 1e-12 of the peak for round-off. They also bound `B` itself by the a-priori
//! estimate, so the test cannot pass with a large, self-consistent `B`.

use coupling::{ContactLoad, RailPoint};
use fe_track::WindowParams;
use fe_track::{read_track_file, TrackModel};
use fe_track::{GeometryConfig, TrackConfig};
use fe_track::{MovingLoad, MovingLoads};
use fe_track::{Newmark, NewmarkParams};
use std::path::PathBuf;

fn tracks() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/tracks")
}

fn straight_cfg(len: f64) -> TrackConfig {
    let mut cfg = read_track_file(&tracks().join("annex-c-thesis-fit.toml")).unwrap();
    cfg.geometry = GeometryConfig::Straight {
        length: len,
        rail_spacing: 1.7,
    };
    cfg.segments[0].length = len;
    cfg
}

/// A short curved and canted piece: 40 m straight, 40 m clothoid to R ≈ 435 m with 0.10 m
/// cant, 70 m of curve (the layout of configs/tracks/curved-thesis-approx.toml, shortened).
fn curved_cfg() -> TrackConfig {
    let mut cfg = read_track_file(&tracks().join("curved-thesis-approx.toml")).unwrap();
    let text = r#"
rail_spacing_m = 1.7
gauge_m = 1.668
rail_inclination = 0.05
sample_spacing_m = 1.0
[[elements]]
type = "straight"
length_m = 40.0
[[elements]]
type = "clothoid"
length_m = 40.0
curvature_end_per_m = -0.0023
cant_end_m = 0.10
[[elements]]
type = "circular"
length_m = 70.0
curvature_per_m = -0.0023
cant_m = 0.10
"#;
    cfg.geometry = GeometryConfig::Layout {
        layout: toml::from_str(text).unwrap(),
    };
    cfg.segments[0].length = 150.0;
    cfg
}

fn build(cfg: &TrackConfig) -> TrackModel {
    TrackModel::build(cfg.clone(), &tracks(), "test").unwrap()
}

/// One two-axle bogie (2.7 m wheelbase), 70 kN per wheel, leading axle at `lead`.
fn bogie(lead: f64, lateral: f64) -> Vec<MovingLoad> {
    (0..4)
        .map(|i| MovingLoad {
            wheel: i,
            rail: i % 2,
            start_s: lead - 2.7 * (i / 2) as f64,
            speed: 20.0,
            vertical: 70e3,
            lateral: if i % 2 == 0 { lateral } else { -lateral },
            longitudinal: 0.0,
            offset: [0.0; 2],
        })
        .collect()
}

const WINDOW: WindowParams = WindowParams {
    length_m: 60.0,
    margin_behind_m: 20.0,
    margin_ahead_m: 20.0,
    shift_m: 10.0,
};

/// Per-step record of a run.
#[derive(Default)]
struct Record {
    /// `[step][load]` rail displacement (x, y, z) at the load points.
    at_loads: Vec<Vec<[f64; 3]>>,
    /// `[step][probe]` rail displacement at the probes.
    at_probes: Vec<Vec<[f64; 3]>>,
    /// Window sections per step (windowed run).
    sections: Vec<(f64, f64)>,
    /// Steps before which the window shifted.
    shifts: Vec<usize>,
}

/// What the full run measures at the windowed run's held sections: `(sections per step, d_g)`.
type Held<'a> = Option<(&'a [(f64, f64)], &'a [f64])>;

fn run(
    model: TrackModel,
    window: Option<WindowParams>,
    loads: &[MovingLoad],
    probes: &[RailPoint],
    steps: usize,
    held: Held,
) -> (Newmark, Record, f64) {
    let geom = model.geometry.clone();
    let params = NewmarkParams {
        window,
        ..NewmarkParams::trapezoidal(1e-3)
    };
    let mut nm = Newmark::new(model, params).unwrap();
    let mut src = MovingLoads::new(loads.to_vec(), vec![], geom);
    let l0: Vec<ContactLoad> = (0..loads.len()).map(|i| src.load_at(i, 0.0)).collect();
    nm.initialise_static(&l0).unwrap();
    let mut rec = Record::default();
    let mut b: f64 = 0.0;
    let zeros = vec![0.0; nm.model().dof_count()];
    for n in 1..=steps {
        let r = nm.advance(&mut src).unwrap();
        if r.shifted {
            rec.shifts.push(n);
        }
        let t = nm.time();
        rec.at_loads.push(
            (0..loads.len())
                .map(|i| {
                    nm.rail_kinematics(&src.load_at(i, t).point)
                        .unwrap()
                        .displacement
                })
                .collect(),
        );
        rec.at_probes.push(
            probes
                .iter()
                .map(|p| nm.rail_kinematics(p).unwrap().displacement)
                .collect(),
        );
        if let Some(w) = nm.window_stats() {
            rec.sections.push((w.back_s, w.front_s));
        }
        if let Some((sec, dg)) = held {
            let (back, front) = sec[n - 1];
            for s in [back, front] {
                if s.is_finite() {
                    for rail in 0..2 {
                        let p = rp(rail, s);
                        let u = nm.rail_kinematics(&p).unwrap().displacement;
                        let g = nm.rail_kinematics_of(&p, dg, &zeros).unwrap().displacement;
                        for c in 0..3 {
                            b = b.max((u[c] - g[c]).abs());
                        }
                    }
                }
            }
        }
    }
    (nm, rec, b)
}

fn max_diff(a: &[Vec<[f64; 3]>], b: &[Vec<[f64; 3]>], c: usize) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.iter().zip(y).map(move |(p, q)| (p[c] - q[c]).abs()))
        .fold(0.0, f64::max)
}

fn rp(rail: u32, s: f64) -> RailPoint {
    RailPoint {
        rail,
        _pad: 0,
        s,
        offset: [0.0; 2],
    }
}

/// Errors of the windowed run against the full one, relative to the peak |u_z| at the loads.
struct Comparison {
    peak: f64,
    /// max |Δu| at the load points, per component [m].
    at_loads: [f64; 3],
    /// max |Δu| at the probes, per component [m].
    at_probes: [f64; 3],
    /// Driving amplitude: max |u| (full run, load response) at the held sections [m].
    b: f64,
    /// Largest step-to-step change of the error at a shift step [m].
    jump: f64,
    shifts: usize,
    refactorisations: u64,
}

fn compare(cfg: &TrackConfig, loads: &[MovingLoad], steps: usize, probes_s: &[f64]) -> Comparison {
    let probes: Vec<RailPoint> = probes_s
        .iter()
        .flat_map(|&s| [rp(0, s), rp(1, s)])
        .collect();
    let (nw, rw, _) = run(build(cfg), Some(WINDOW), loads, &probes, steps, None);
    let d_static = nw.static_state().unwrap().to_vec();
    let (_nf, rf, b) = run(
        build(cfg),
        None,
        loads,
        &probes,
        steps,
        Some((&rw.sections, &d_static)),
    );
    // The probes must stay inside the window for the whole run (the held region reports the
    // static state by design, checked separately).
    for &(back, front) in &rw.sections {
        for &s in probes_s {
            assert!(
                s > back && s < front,
                "probe {s} outside window {back} … {front}"
            );
        }
    }
    let peak = rf
        .at_loads
        .iter()
        .flatten()
        .map(|u| u[2].abs())
        .fold(0.0, f64::max);
    let mut jump: f64 = 0.0;
    for &k in &rw.shifts {
        let i = k - 1; // record index of the step after which… (step k is record k − 1)
        if i >= 1 {
            for l in 0..loads.len() {
                for c in 0..3 {
                    let e1 = rw.at_loads[i][l][c] - rf.at_loads[i][l][c];
                    let e0 = rw.at_loads[i - 1][l][c] - rf.at_loads[i - 1][l][c];
                    jump = jump.max((e1 - e0).abs());
                }
            }
        }
    }
    let st = nw.window_stats().unwrap();
    Comparison {
        peak,
        at_loads: std::array::from_fn(|c| max_diff(&rw.at_loads, &rf.at_loads, c)),
        at_probes: std::array::from_fn(|c| max_diff(&rw.at_probes, &rf.at_probes, c)),
        b,
        jump,
        shifts: rw.shifts.len(),
        refactorisations: st.numeric_refactorisations,
    }
}

/// The bounds of the module docs: error ≤ 2B + 1e-12 peak at loads and probes, the error's jump
/// at a shift step within twice that (a jump is the change of an error bounded by it), B itself
/// below the a-priori cap `(v/c_cr)² · peak`: the dynamic part of a moving-load response (and
/// of the start transient from the static state) is of order (v/c_cr)² of the quasi-static one;
/// for this track k ≈ 17.5e6 N/m² per rail (7 × 3e6 N/m foundation per sleeper over 2 rails and
/// 0.6 m), EI = 6.38e6 N·m², m ≈ 331 kg/m (rail + half a sleeper per metre), so
/// c_cr = (4kEI/m²)^¼ ≈ 250 m/s and (20/250)² ≈ 6e-3. At 20 m from the loads the static part of
/// u is 1.7e-9 of the peak (measured by `static_response_decays_like_a_winkler_beam`), so B is
/// the dynamic field; halving or doubling the margins shows the same picture.
fn check(c: &Comparison, what: &str) {
    eprintln!(
        "{what}: peak {:.4e} m, {} shifts ({} numeric re-factorisations), B = {:.3e} m ({:.2e} of peak)",
        c.peak,
        c.shifts,
        c.refactorisations,
        c.b,
        c.b / c.peak
    );
    for k in 0..3 {
        eprintln!(
            "  component {k}: max |windowed − full| at loads {:.3e} m ({:.2e} of peak), at probes {:.3e} m ({:.2e})",
            c.at_loads[k],
            c.at_loads[k] / c.peak,
            c.at_probes[k],
            c.at_probes[k] / c.peak
        );
    }
    eprintln!(
        "  largest error jump at a shift step {:.3e} m ({:.2e} of peak)",
        c.jump,
        c.jump / c.peak
    );
    assert!(c.shifts >= 2, "{what}: only {} shifts", c.shifts);
    assert!(
        c.refactorisations >= 1,
        "{what}: symbolic reuse not exercised"
    );
    assert!(
        c.b < 6e-3 * c.peak,
        "{what}: B = {} above the a-priori cap",
        c.b
    );
    let bound = 2.0 * c.b + 1e-12 * c.peak;
    for k in 0..3 {
        assert!(
            c.at_loads[k] <= bound,
            "{what}: component {k} at loads {} > {bound}",
            c.at_loads[k]
        );
        assert!(
            c.at_probes[k] <= bound,
            "{what}: component {k} at probes {} > {bound}",
            c.at_probes[k]
        );
    }
    assert!(
        c.jump <= 2.0 * bound,
        "{what}: jump {} > {}",
        c.jump,
        2.0 * bound
    );
}

/// Straight Annex C (thesis-fit) track, 200 m; bogie from s = 60 m for 1.2 s (three shifts).
#[test]
fn windowed_matches_full_domain_on_a_straight_track() {
    let c = compare(
        &straight_cfg(200.0),
        &bogie(60.0, 0.0),
        1200,
        &[62.0, 70.0, 75.0],
    );
    check(&c, "straight");
}

/// The same on a curved (R ≈ 435 m) and canted (0.10 m) piece, with ±10 kN lateral wheel loads,
/// so that the lateral and longitudinal components are exercised too.
#[test]
fn windowed_matches_full_domain_on_a_curved_canted_track() {
    let c = compare(&curved_cfg(), &bogie(50.0, 10e3), 1000, &[52.0, 60.0, 66.0]);
    check(&c, "curved");
}

/// The static response to a wheelset decays like a beam on an elastic foundation, `e^{−βx}`
/// with β ≈ 0.9–1 1/m (β³ = P/(8 EI w0) from the peak w0): the basis of the margin defaults.
#[test]
fn static_response_decays_like_a_winkler_beam() {
    use fe_track::{solve_static, PointLoad, StaticOptions};
    let mut cfg = straight_cfg(200.0);
    cfg.gravity.enabled = false;
    let m = build(&cfg);
    let p = 70e3;
    let loads: Vec<PointLoad> = (0..2)
        .map(|r| PointLoad {
            point: rp(r, 100.0),
            force: [0.0, 0.0, -p],
            moment: [0.0; 3],
        })
        .collect();
    let r = solve_static(&m, &loads, &StaticOptions::default()).unwrap();
    let nm = Newmark::new(m, NewmarkParams::trapezoidal(1e-3)).unwrap();
    let z = vec![0.0; r.d.len()];
    let w = |x: f64| {
        nm.rail_kinematics_of(&rp(0, 100.0 + x), &r.d, &z)
            .unwrap()
            .displacement[2]
            .abs()
    };
    let (w0, w20, w30) = (w(0.0), w(20.0), w(30.0));
    let beta = (p / (8.0 * 210e9 * 30.383e-6 * w0)).cbrt();
    eprintln!(
        "w0 {w0:.4e} m, β {beta:.3} 1/m, w(20)/w0 {:.2e}, w(30)/w0 {:.2e}",
        w20 / w0,
        w30 / w0
    );
    assert!(beta > 0.8 && beta < 1.1);
    // Envelope √2 e^{−βx} of the Winkler solution, with β from the peak; the discrete support
    // decays a little faster, so the envelope is an upper bound.
    assert!(w20 / w0 < 2f64.sqrt() * (-beta * 20.0).exp());
    assert!(w30 / w0 < 2f64.sqrt() * (-beta * 30.0).exp());
}

/// A window longer than the track covers all of it: then only the superposition `d_g + u`
/// differs from the full-domain solver, by round-off (1e-10 of the peak: ~1e3 steps of
/// accumulated ε ≈ 1e-16 relative rounding in d_g + u and in the SpMV order, with margin).
#[test]
fn window_over_the_whole_track_equals_the_full_domain() {
    let cfg = straight_cfg(30.0);
    let loads = bogie(12.0, 0.0);
    let w = WindowParams {
        length_m: 100.0,
        ..WINDOW
    };
    let (nw, rw, _) = run(build(&cfg), Some(w), &loads, &[], 200, None);
    let (_nf, rf, _) = run(build(&cfg), None, &loads, &[], 200, None);
    assert_eq!(nw.active_dof_count(), nw.model().dof_count());
    let peak = rf
        .at_loads
        .iter()
        .flatten()
        .map(|u| u[2].abs())
        .fold(0.0, f64::max);
    let e = max_diff(&rw.at_loads, &rf.at_loads, 2);
    eprintln!(
        "whole-track window: |Δ| {e:.3e} m ({:.2e} of peak)",
        e / peak
    );
    assert!(e < 1e-10 * peak);
}

fn windowed_solver(len: f64) -> (Newmark, MovingLoads) {
    let model = build(&straight_cfg(len));
    let geom = model.geometry.clone();
    let params = NewmarkParams {
        window: Some(WINDOW),
        ..NewmarkParams::trapezoidal(1e-3)
    };
    let nm = Newmark::new(model, params).unwrap();
    (nm, MovingLoads::new(bogie(30.0, 5e3), vec![], geom))
}

/// Checkpoint/restore is bit-exact within a window and across a shift, and windowed runs are
/// deterministic.
#[test]
fn checkpoint_restore_across_windows_is_bit_exact() {
    let (mut nm, mut src) = windowed_solver(120.0);
    let l0: Vec<ContactLoad> = (0..4).map(|i| src.load_at(i, 0.0)).collect();
    nm.initialise_static(&l0).unwrap();
    for _ in 0..100 {
        nm.advance(&mut src).unwrap();
    }
    let cp = nm.checkpoint();
    let pos0 = nm.window_pos();
    // Advance until past a shift, then 20 more steps.
    let mut shifted = 0;
    let mut n = 0;
    while shifted == 0 || n < 20 {
        if nm.advance(&mut src).unwrap().shifted {
            shifted += 1;
        }
        if shifted > 0 {
            n += 1;
        }
    }
    assert_ne!(nm.window_pos(), pos0);
    let end_step = nm.step_index();
    let d1 = nm.displacement().to_vec();
    let v1 = nm.velocity().to_vec();
    // Roll back across the shift and replay.
    nm.restore(&cp).unwrap();
    assert_eq!(nm.window_pos(), pos0);
    while nm.step_index() < end_step {
        nm.advance(&mut src).unwrap();
    }
    assert!(
        nm.displacement() == d1.as_slice(),
        "restore across a shift is not exact"
    );
    assert!(nm.velocity() == v1.as_slice());
    // An independent run gives the same bits.
    let (mut nm2, mut src2) = windowed_solver(120.0);
    nm2.initialise_static(&l0).unwrap();
    while nm2.step_index() < end_step {
        nm2.advance(&mut src2).unwrap();
    }
    assert!(
        nm2.displacement() == d1.as_slice(),
        "windowed runs are not deterministic"
    );
    // Co-simulation pattern: ensure the window, checkpoint, step, roll back, step again.
    let t = nm.time() + 1e-3;
    let loads: Vec<ContactLoad> = (0..4).map(|i| src.load_at(i, t)).collect();
    nm.ensure_window_for_loads(&loads).unwrap();
    let mut c = nm.checkpoint();
    nm.step(&loads).unwrap();
    let k1 = nm.rail_kinematics(&loads[0].point).unwrap();
    nm.restore(&c).unwrap();
    nm.step(&loads).unwrap();
    let k2 = nm.rail_kinematics(&loads[0].point).unwrap();
    assert_eq!(k1, k2);
    nm.checkpoint_into(&mut c);
    assert_eq!(c.window, nm.window_pos());
}

/// Bad loads are clear errors: a load outside the window in `step` (which never shifts), a
/// load off the track, and a load span longer than the window can carry.
#[test]
fn loads_outside_window_or_track_are_errors() {
    let (mut nm, src) = windowed_solver(150.0);
    let mut far = src.load_at(0, 0.0);
    far.point.s = 140.0;
    let e = nm.step(&[far]).unwrap_err();
    assert!(
        matches!(e, fe_track::FeError::LoadOutsideWindow { .. }),
        "{e}"
    );
    assert!(e.to_string().contains("outside the active window"), "{e}");
    let mut off = far;
    off.point.s = 400.0;
    let e = nm.ensure_window_for_loads(&[off]).unwrap_err();
    assert!(matches!(e, fe_track::FeError::OffTrack { .. }), "{e}");
    let mut a = far;
    a.point.s = 30.0;
    let mut b = far;
    b.point.s = 45.0; // span 15 m > 60 − 20 − 20 − 10 = 10 m
    let e = nm.ensure_window_for_loads(&[a, b]).unwrap_err();
    assert!(matches!(e, fe_track::FeError::WindowTooShort { .. }), "{e}");
    assert!(e.to_string().contains("solver.window.length_m"), "{e}");
    // The held region reports the static gravity state.
    let p = rp(0, 140.0);
    let k = nm.rail_kinematics(&p).unwrap();
    let z = vec![0.0; nm.model().dof_count()];
    let g = nm
        .rail_kinematics_of(&p, nm.static_state().unwrap(), &z)
        .unwrap();
    assert_eq!(k.displacement, g.displacement);
    assert_eq!(k.velocity, [0.0; 3]);
}

/// `[solver.window]` / `[track.cosim.window]` errors name the file and the field.
#[test]
fn window_config_errors() {
    let ok = WINDOW;
    assert!(ok.validate("f.toml", "solver.window").is_ok());
    let cases = [
        (
            WindowParams {
                length_m: 50.0,
                ..ok
            },
            "solver.window.length_m",
        ),
        (
            WindowParams {
                margin_ahead_m: -1.0,
                ..ok
            },
            "solver.window.margin_ahead_m",
        ),
        (
            WindowParams {
                margin_behind_m: f64::NAN,
                ..ok
            },
            "solver.window.margin_behind_m",
        ),
        (WindowParams { shift_m: 0.0, ..ok }, "solver.window.shift_m"),
    ];
    for (w, field) in cases {
        let e = w
            .validate("f.toml", "solver.window")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("f.toml: field `") && e.contains(field), "{e}");
    }
    let dir = tempfile::tempdir().unwrap();
    let track = tracks().join("annex-c-thesis-fit.toml");
    let case = |extra: &str, initial: &str| -> String {
        let p = dir.path().join("case.toml");
        std::fs::write(
            &p,
            format!(
                r#"[case]
name = "w"
kind = "fe"
[track]
file = "{}"
[solver]
time_step = 1e-3
{extra}
[run]
duration = 0.1
initial_state = "{initial}"
[[loads]]
rail = 0
start_s = 100.0
speed = 20.0
vertical = 1e5
[[loads]]
rail = 0
start_s = 70.0
speed = 20.0
vertical = 1e5
"#,
                track.display()
            ),
        )
        .unwrap();
        match fe_track::load_fe_case(&p) {
            Ok(_) => String::new(),
            Err(e) => e.to_string(),
        }
    };
    let good = "[solver.window]\nlength_m = 120.0";
    assert_eq!(case(good, "static"), "");
    let e = case("[solver.window]\nlength_m = 40.0", "static");
    assert!(
        e.contains("case.toml") && e.contains("solver.window.length_m"),
        "{e}"
    );
    let e = case("[solver.window]\nlength = 40.0", "static");
    assert!(e.contains("unknown field `length`"), "{e}");
    let e = case(good, "rest");
    assert!(e.contains("run.initial_state"), "{e}");
    let e = case(
        "[solver.window]\nlength_m = 55.0\nmargin_ahead_m = 10\nmargin_behind_m = 10\nshift_m = 10",
        "static",
    );
    assert!(
        e.contains("solver.window.length_m") && e.contains("span 30"),
        "{e}"
    );
    // Track config: [track.cosim.window].
    let mut t = std::fs::read_to_string(&track).unwrap();
    t.push_str("\n[track.cosim.window]\nshift_m = -5.0\n");
    let tp = dir.path().join("track.toml");
    std::fs::write(&tp, t).unwrap();
    let cfg = read_track_file(&tp).unwrap();
    let e = cfg.validate("track.toml").unwrap_err().to_string();
    assert!(
        e.contains("track.toml") && e.contains("track.cosim.window.shift_m"),
        "{e}"
    );
}
