//! Coupling-driver tests with the solver dummies, in one process (direct calls and channel
//! transports). The dummies form a linear two-mass system per wheel whose monolithic solution is
//! computed independently here (RK4 with a step 1000× finer than any window).

use coupling::*;
use orchestrator::{DummyTrack, DummyTrackParams, DummyVehicle, DummyVehicleParams, Replayer};
use shm_protocol::{
    channel_pair, serve_track, serve_vehicle, Deadlines, RemoteTrack, RemoteVehicle, ServeOptions,
};

fn nop(_: &WindowStats) {}

/// Monolithic reference: wheel (z_w, v_w) on contact spring-damper on rail (z_r, v_r) on a
/// Kelvin support; RK4 with step `h`. Returns z_r(T), z_w(T).
fn reference(tp: &DummyTrackParams, vp: &DummyVehicleParams, t_end: f64, h: f64) -> (f64, f64) {
    let f = |y: [f64; 4]| {
        let n = vp.contact_stiffness * (y[2] - y[0]) + vp.contact_damping * (y[3] - y[1]);
        [
            y[1],
            (-vp.wheel_load + n) / vp.wheel_mass,
            y[3],
            (-n - tp.rail_damping * y[3] - tp.rail_stiffness * y[2]) / tp.rail_mass,
        ]
    };
    let steps = (t_end / h).round() as usize;
    let mut y = [0.0; 4];
    let add = |y: [f64; 4], k: [f64; 4], s: f64| {
        [
            y[0] + s * k[0],
            y[1] + s * k[1],
            y[2] + s * k[2],
            y[3] + s * k[3],
        ]
    };
    for _ in 0..steps {
        let k1 = f(y);
        let k2 = f(add(y, k1, h / 2.0));
        let k3 = f(add(y, k2, h / 2.0));
        let k4 = f(add(y, k3, h));
        for i in 0..4 {
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    (y[2], y[0])
}

struct Outcome {
    rail_z: f64,
    wheel_z: f64,
    report: DriverReport,
    stats: Vec<WindowStats>,
}

fn run_direct(
    cfg: &CouplingConfig,
    tp: &DummyTrackParams,
    vp: &DummyVehicleParams,
    outputs: &DriverOutputs,
    out_dir: Option<&std::path::Path>,
) -> Result<Outcome, CouplingError> {
    let mut t = DummyTrack::new(tp.clone(), cfg.time_step, cfg.windows, out_dir);
    let mut v = DummyVehicle::new(vp.clone(), cfg.time_step, cfg.windows, out_dir);
    let mut stats = Vec::new();
    let report = run_coupled(cfg, &mut t, &mut v, outputs, &mut |s| stats.push(*s))?;
    Ok(Outcome {
        rail_z: t.rail(0)[0],
        wheel_z: v.wheel(0)[0],
        report,
        stats,
    })
}

fn tight(dt: f64, windows: u64) -> CouplingConfig {
    let mut c = CouplingConfig::new(dt, windows);
    c.tolerance.displacement = 1e-13;
    c.tolerance.velocity = 1e-10;
    c.max_iterations = 50;
    c
}

#[test]
fn implicit_coupling_converges_at_second_order_to_the_monolithic_solution() {
    let (tp, vp) = (DummyTrackParams::default(), DummyVehicleParams::default());
    let t_end: f64 = 0.02;
    let (zr_ref, zw_ref) = reference(&tp, &vp, t_end, 1e-7);
    // Sanity of the reference: the rail deflects downwards by a fraction of a millimetre
    // (static value P/k_r = 0.5 mm).
    assert!(zr_ref < -1e-5 && zr_ref > -2e-3, "{zr_ref}");
    let mut errs = Vec::new();
    for dt in [4e-4, 2e-4, 1e-4] {
        let windows = (t_end / dt).round() as u64;
        let o = run_direct(
            &tight(dt, windows),
            &tp,
            &vp,
            &DriverOutputs::default(),
            None,
        )
        .unwrap();
        errs.push(((o.rail_z - zr_ref).abs(), (o.wheel_z - zw_ref).abs()));
        // Every window met the tolerances.
        assert!(o.stats.iter().all(|s| s.converged && s.res_d <= 1e-13));
    }
    // Trapezoidal Newmark and a linear-in-time rail interpolation are both second order: each
    // halving of Δt should divide the error by ≈ 4. We require > 3 (observed order > 1.58),
    // leaving room for the pre-asymptotic range at the coarsest step.
    for w in errs.windows(2) {
        assert!(w[0].0 / w[1].0 > 3.0, "rail errors {errs:?}");
        assert!(w[0].1 / w[1].1 > 3.0, "wheel errors {errs:?}");
    }
    // At Δt = 1e-4 the error is below 1 % of the static rail deflection P/k_r = 0.5 mm.
    let static_deflection = vp.wheel_load / tp.rail_stiffness;
    assert!(errs[2].0 < 1e-2 * static_deflection, "{errs:?}");
}

#[test]
fn explicit_coupling_approaches_the_implicit_solution_as_dt_shrinks() {
    let (tp, vp) = (DummyTrackParams::default(), DummyVehicleParams::default());
    let t_end: f64 = 0.02;
    let mut gaps = Vec::new();
    for dt in [4e-4, 2e-4, 1e-4] {
        let windows = (t_end / dt).round() as u64;
        let imp = run_direct(
            &tight(dt, windows),
            &tp,
            &vp,
            &DriverOutputs::default(),
            None,
        )
        .unwrap();
        let mut c = tight(dt, windows);
        c.mode = CouplingMode::Explicit;
        let exp = run_direct(&c, &tp, &vp, &DriverOutputs::default(), None).unwrap();
        assert_eq!(exp.report.iterations, windows, "one pass per window");
        gaps.push((exp.rail_z - imp.rail_z).abs());
    }
    // The explicit (one-pass, predicted) coupling error is at least first order in Δt: each
    // halving must at least divide the gap by 1.8.
    for w in gaps.windows(2) {
        assert!(w[0] / w[1] > 1.8, "gaps {gaps:?}");
    }
}

#[test]
fn power_balance_at_the_interface_holds_to_the_coupling_tolerance() {
    let (tp, vp) = (DummyTrackParams::default(), DummyVehicleParams::default());
    let mut cfg = CouplingConfig::new(1e-4, 200);
    cfg.tolerance.velocity = 1e-6;
    let o = run_direct(&cfg, &tp, &vp, &DriverOutputs::default(), None).unwrap();
    // |Σ F·v_MB − Σ F·v_FE| ≤ Σ|F|·ε_v; |F| per wheel is bounded by the peak contact force,
    // below 2.5 P for this step-loaded, damped system.
    let bound = vp.wheels as f64 * 2.5 * vp.wheel_load * cfg.tolerance.velocity;
    let mut max_p = 0.0f64;
    for s in &o.stats {
        assert!((s.power_vehicle - s.power_track).abs() <= bound, "{s:?}");
        max_p = max_p.max(s.power_track.abs());
    }
    // The test is not vacuous: the interface power is many orders above the bound.
    assert!(max_p > 1e3 * bound, "{max_p}");
}

#[test]
fn aitken_needs_fewer_iterations_than_plain_relaxation_on_a_stiff_interface() {
    let tp = DummyTrackParams::default();
    // A stiff contact makes the block Gauss-Seidel iteration contract slowly (k_c/K̂ ≈ 0.6).
    let vp = DummyVehicleParams {
        contact_stiffness: 5e10,
        ..DummyVehicleParams::default()
    };
    let mut plain = tight(1e-4, 100);
    plain.acceleration = Acceleration::None;
    plain.relaxation = 0.5;
    plain.max_iterations = 200;
    let mut aitken = plain.clone();
    aitken.acceleration = Acceleration::Aitken;
    let p = run_direct(&plain, &tp, &vp, &DriverOutputs::default(), None).unwrap();
    let a = run_direct(&aitken, &tp, &vp, &DriverOutputs::default(), None).unwrap();
    assert!(
        a.report.iterations * 3 / 2 < p.report.iterations,
        "aitken {} vs plain {}",
        a.report.iterations,
        p.report.iterations
    );
    // Same converged answer (to the tolerance, amplified by the contraction).
    assert!((a.rail_z - p.rail_z).abs() < 1e-11);
}

#[test]
fn predictor_reduces_first_iteration_residuals() {
    let (tp, vp) = (DummyTrackParams::default(), DummyVehicleParams::default());
    let mut res = Vec::new();
    for pr in [Predictor::Zero, Predictor::Constant, Predictor::Linear] {
        let mut c = CouplingConfig::new(1e-4, 100);
        c.mode = CouplingMode::Explicit;
        c.predictor = pr;
        let o = run_direct(&c, &tp, &vp, &DriverOutputs::default(), None).unwrap();
        res.push(o.stats.iter().skip(5).map(|s| s.res_d).fold(0.0, f64::max));
    }
    assert!(res[1] < res[0] && res[2] < res[1], "{res:?}");
}

#[test]
fn strict_policy_stops_with_a_diagnostic_and_warn_goes_on() {
    let (tp, vp) = (DummyTrackParams::default(), DummyVehicleParams::default());
    let mut c = tight(1e-4, 20);
    c.max_iterations = 2;
    let e = run_direct(&c, &tp, &vp, &DriverOutputs::default(), None)
        .err()
        .unwrap();
    match &e {
        CouplingError::NotConverged {
            window, iterations, ..
        } => {
            assert_eq!(*iterations, 2);
            assert!(*window < 20);
        }
        other => panic!("{other}"),
    }
    assert!(e.to_string().contains("did not converge at window"));
    c.policy = Policy::Warn;
    let o = run_direct(&c, &tp, &vp, &DriverOutputs::default(), None).unwrap();
    assert_eq!(o.report.windows, 20);
    assert!(o.report.unconverged > 0);
}

#[test]
fn a_diverging_run_stops_with_window_and_residuals_and_no_nan_in_outputs() {
    let tp = DummyTrackParams::default();
    // k_c/K̂ ≈ 12: undamped Gauss-Seidel amplifies the residual ~12× per iteration.
    let vp = DummyVehicleParams {
        contact_stiffness: 1e12,
        ..DummyVehicleParams::default()
    };
    let mut c = CouplingConfig::new(1e-4, 50);
    c.acceleration = Acceleration::None;
    c.max_iterations = 100;
    let dir = tempfile::tempdir().unwrap();
    let outputs = DriverOutputs {
        coupling_log: Some(dir.path().join("coupling.csv")),
        recording: Some(dir.path().join("recording.rsrec")),
    };
    let e = run_direct(&c, &tp, &vp, &outputs, Some(dir.path()))
        .err()
        .unwrap();
    match &e {
        CouplingError::Diverged { window, res_d, .. } => {
            assert_eq!(*window, 0);
            assert!(res_d.is_finite() && *res_d > c.divergence_limit);
        }
        other => panic!("{other}"),
    }
    for f in ["coupling.csv", "track.csv", "vehicle.csv"] {
        let text = std::fs::read_to_string(dir.path().join(f)).unwrap();
        assert!(!text.to_lowercase().contains("nan"), "{f}: {text}");
    }
}

#[test]
fn nan_from_a_solver_is_rejected_naming_side_and_window() {
    let tp = DummyTrackParams {
        nan_at_window: Some(3),
        ..DummyTrackParams::default()
    };
    let e = run_direct(
        &CouplingConfig::new(1e-4, 10),
        &tp,
        &DummyVehicleParams::default(),
        &DriverOutputs::default(),
        None,
    )
    .err()
    .unwrap();
    assert!(
        matches!(&e, CouplingError::NonFinite { window: 3, from, .. } if from == "track"),
        "{e}"
    );
    let vp = DummyVehicleParams {
        nan_at_window: Some(4),
        ..DummyVehicleParams::default()
    };
    let e = run_direct(
        &CouplingConfig::new(1e-4, 10),
        &DummyTrackParams::default(),
        &vp,
        &DriverOutputs::default(),
        None,
    )
    .err()
    .unwrap();
    assert!(
        matches!(&e, CouplingError::NonFinite { window: 4, from, .. } if from == "vehicle"),
        "{e}"
    );
}

#[test]
fn handshake_mismatches_give_clear_errors() {
    let c = CouplingConfig::new(1e-4, 10);
    let tp = DummyTrackParams {
        track_hash_salt: 7,
        ..DummyTrackParams::default()
    };
    let e = run_direct(
        &c,
        &tp,
        &DummyVehicleParams::default(),
        &DriverOutputs::default(),
        None,
    )
    .err()
    .unwrap();
    assert!(matches!(e, CouplingError::ModelHashMismatch { .. }), "{e}");
    assert!(e.to_string().contains("rail geometry"));
    let vp = DummyVehicleParams {
        initial_contact: true,
        ..DummyVehicleParams::default()
    };
    let e = run_direct(
        &c,
        &DummyTrackParams::default(),
        &vp,
        &DriverOutputs::default(),
        None,
    )
    .err()
    .unwrap();
    assert!(
        matches!(e, CouplingError::ContactAtStart { count: 4, .. }),
        "{e}"
    );
    // The same vehicle is accepted with a static-equilibrium start (and only then).
    let mut cs = c.clone();
    cs.start = StartMode::StaticEquilibrium;
    run_direct(
        &cs,
        &DummyTrackParams::default(),
        &vp,
        &DriverOutputs::default(),
        None,
    )
    .expect("static_equilibrium start accepts contact at t0");
    // A solver built for another Δt.
    let mut t = DummyTrack::new(DummyTrackParams::default(), 2e-4, 10, None);
    let mut v = DummyVehicle::new(DummyVehicleParams::default(), 1e-4, 10, None);
    let e = run_coupled(&c, &mut t, &mut v, &DriverOutputs::default(), &mut nop).unwrap_err();
    assert!(
        matches!(
            e,
            CouplingError::InitMismatch {
                field: "time_step",
                ..
            }
        ),
        "{e}"
    );
}

#[test]
fn channel_transport_run_is_bit_identical_to_direct_calls() {
    let (tp, vp) = (DummyTrackParams::default(), DummyVehicleParams::default());
    let cfg = CouplingConfig::new(1e-4, 300);
    let d1 = tempfile::tempdir().unwrap();
    let d2 = tempfile::tempdir().unwrap();
    let outs = |d: &std::path::Path| DriverOutputs {
        coupling_log: Some(d.join("coupling.csv")),
        recording: Some(d.join("recording.rsrec")),
    };
    run_direct(&cfg, &tp, &vp, &outs(d1.path()), Some(d1.path())).unwrap();

    let (t_drv, mut t_srv) = channel_pair("driver", "track");
    let (v_drv, mut v_srv) = channel_pair("driver", "vehicle");
    let out2 = d2.path().to_path_buf();
    let (tp2, vp2, c2) = (tp.clone(), vp.clone(), cfg.clone());
    let out3 = out2.clone();
    let th = std::thread::spawn(move || {
        let mut s = DummyTrack::new(tp2, c2.time_step, c2.windows, Some(&out3));
        serve_track(&mut t_srv, &mut s, &ServeOptions::default())
    });
    let c3 = cfg.clone();
    let out4 = out2.clone();
    let vh = std::thread::spawn(move || {
        let mut s = DummyVehicle::new(vp2, c3.time_step, c3.windows, Some(&out4));
        serve_vehicle(&mut v_srv, &mut s, &ServeOptions::default())
    });
    let dl = Deadlines {
        handshake: std::time::Duration::from_secs(5),
        reply: std::time::Duration::from_secs(5),
    };
    let mut rt = RemoteTrack::new(t_drv, "track", dl);
    let mut rv = RemoteVehicle::new(v_drv, "vehicle", dl);
    run_coupled(&cfg, &mut rt, &mut rv, &outs(&out2), &mut nop).unwrap();
    th.join().unwrap().unwrap();
    vh.join().unwrap().unwrap();
    for f in ["track.csv", "vehicle.csv", "recording.rsrec"] {
        let a = std::fs::read(d1.path().join(f)).unwrap();
        let b = std::fs::read(d2.path().join(f)).unwrap();
        assert!(a == b, "{f} differs");
    }
}

#[test]
fn replaying_a_recording_reproduces_the_fe_outputs_bit_for_bit() {
    let (tp, vp) = (DummyTrackParams::default(), DummyVehicleParams::default());
    let cfg = CouplingConfig::new(1e-4, 200);
    let d1 = tempfile::tempdir().unwrap();
    let rec = d1.path().join("recording.rsrec");
    let outs = DriverOutputs {
        coupling_log: None,
        recording: Some(rec.clone()),
    };
    let o = run_direct(&cfg, &tp, &vp, &outs, Some(d1.path())).unwrap();
    // The implicit run iterated (else the test would not show that only converged loads count).
    assert!(o.report.iterations > cfg.windows);
    let d2 = tempfile::tempdir().unwrap();
    let mut t = DummyTrack::new(tp.clone(), cfg.time_step, cfg.windows, Some(d2.path()));
    let mut r = Replayer::open(&rec).unwrap();
    let mut rc = cfg.clone();
    rc.mode = CouplingMode::Explicit;
    run_coupled(&rc, &mut t, &mut r, &DriverOutputs::default(), &mut nop).unwrap();
    let a = std::fs::read(d1.path().join("track.csv")).unwrap();
    let b = std::fs::read(d2.path().join("track.csv")).unwrap();
    assert!(a == b, "replayed FE outputs differ");
    // Through another FE model the handshake refuses.
    let other = DummyTrackParams {
        rail_mass: 250.0,
        ..tp
    };
    let mut t = DummyTrack::new(other, cfg.time_step, cfg.windows, None);
    let mut r = Replayer::open(&rec).unwrap();
    let e = run_coupled(&rc, &mut t, &mut r, &DriverOutputs::default(), &mut nop).unwrap_err();
    assert!(matches!(e, CouplingError::ModelHashMismatch { .. }), "{e}");
    assert!(e.to_string().contains("recording"));
}

/// A vehicle whose wheel 0 shows a second, load-free contact patch 9 mm across the rail head at
/// every odd iteration: the flicker of a tiny tread patch in a two-point contact zone.
struct FlickeringPatch(DummyVehicle);

impl Participant for FlickeringPatch {
    fn name(&self) -> &str {
        self.0.name()
    }
    fn announce(&mut self) -> Result<(Role, InitInfo), CouplingError> {
        self.0.announce()
    }
    fn accept(&mut self, run: &InitInfo) -> Result<(), CouplingError> {
        self.0.accept(run)
    }
    fn converged(&mut self, window: u64) -> Result<(), CouplingError> {
        self.0.converged(window)
    }
    fn finish(&mut self) -> Result<Headlines, CouplingError> {
        self.0.finish()
    }
    fn abort(&mut self, code: AbortCode, reason: &str) {
        self.0.abort(code, reason)
    }
}

impl VehicleSide for FlickeringPatch {
    fn advance(
        &mut self,
        ctx: &WindowCtx,
        points: &[ContactLoad],
        rails: &[RailKinematics],
        out: &mut Vec<ContactLoad>,
    ) -> Result<f64, CouplingError> {
        let t = self.0.advance(ctx, points, rails, out)?;
        if ctx.iteration % 2 == 1 {
            let mut ghost = out[0];
            ghost.patch = 1;
            ghost.point.offset[0] += 0.009;
            ghost.force = [0.0; 3];
            out.push(ghost);
        }
        Ok(t)
    }
}

/// Regression (thesis §3.5.2 Case 3 diverged at t = 8.085 s): on an interface so stiff that
/// plain iteration diverges (k_c/K̂ ≈ 3, so ω = 1 multiplies the error by ≈ −3 per iterate), a
/// patch that appears and vanishes at every iteration must not stop Aitken. Aitken used to
/// restart from ω_0 = 1 at every change of the point set and then never had two residuals of
/// the same points again. The ghost patch carries no load, so the converged answer is the
/// flicker-free one.
#[test]
fn a_flickering_patch_does_not_stop_aitken_on_a_stiff_interface() {
    let tp = DummyTrackParams::default();
    let vp = DummyVehicleParams {
        contact_stiffness: 2.5e11,
        ..DummyVehicleParams::default()
    };
    let mut cfg = tight(1e-4, 40);
    cfg.tolerance.displacement = 1e-12;
    cfg.tolerance.velocity = 1e-8;
    cfg.max_iterations = 60;
    cfg.policy = Policy::Strict;
    // The interface really is that stiff: plain iteration (ω = 1, no Aitken) fails.
    let mut plain = cfg.clone();
    plain.acceleration = Acceleration::None;
    assert!(run_direct(&plain, &tp, &vp, &DriverOutputs::default(), None).is_err());

    let steady = run_direct(&cfg, &tp, &vp, &DriverOutputs::default(), None).unwrap();
    let mut t = DummyTrack::new(tp.clone(), cfg.time_step, cfg.windows, None);
    let mut v = FlickeringPatch(DummyVehicle::new(
        vp.clone(),
        cfg.time_step,
        cfg.windows,
        None,
    ));
    let report = run_coupled(&cfg, &mut t, &mut v, &DriverOutputs::default(), &mut nop)
        .expect("Aitken must converge through the flicker");
    // Both runs stop iterating at residuals ≤ 1e-12 m; with a contraction of Aitken's
    // iteration of ~0.5 per iterate the distance to the fixed point is ≤ ~2× that, and the
    // errors of 40 windows add at most linearly: 40 × 2 × 2 × 1e-12 ≈ 2e-10 m.
    let d = (t.rail(0)[0] - steady.rail_z).abs();
    assert!(
        d < 2e-10,
        "flicker changed the rail displacement by {d:e} m"
    );
    // And the flicker costs at most a few extra iterations per window.
    assert!(
        report.iterations <= steady.report.iterations + 3 * cfg.windows,
        "flicker {} vs steady {} iterations",
        report.iterations,
        steady.report.iterations
    );
}
