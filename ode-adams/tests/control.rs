//! Landing, checkpoints, restarts, options and failure reporting.

mod common;

use common::*;
use ode_adams::{Adams, AdamsOptions, OdeError, OdeSystem, RhsError};

fn opts(tol: f64) -> AdamsOptions {
    AdamsOptions {
        rtol: tol,
        atol: tol,
        ..Default::default()
    }
}

#[test]
fn advance_to_lands_exactly_on_window_ends_and_matches_free_run() {
    // 1000 coupling windows t_n = n·1e-3 on x'' = -100 x (1.6 periods).
    let tol = 1e-10;
    let mut sys = Oscillator::new(10.0);
    let mut ode = Adams::new(0.0, &[1.0, 0.0], opts(tol)).unwrap();
    for n in 1..=1000 {
        let t_out = n as f64 * 1e-3;
        ode.advance_to(&mut sys, t_out).unwrap();
        assert_eq!(ode.t().to_bits(), t_out.to_bits(), "window {n}");
        // tstop mode: the right-hand side is never evaluated beyond the window end.
        assert!(sys.max_t <= t_out, "evaluated at {} > {t_out}", sys.max_t);
    }
    // The window splitting keeps equal steps, so the order still rises on this smooth problem.
    assert!(ode.stats().order >= 7, "{:?}", ode.stats());

    let mut free_sys = Oscillator::new(10.0);
    let mut free = Adams::new(0.0, &[1.0, 0.0], opts(tol)).unwrap();
    free.advance_to(&mut free_sys, 1.0).unwrap();
    // Both runs are within their global error of the exact solution; with the neutral
    // stability of the oscillator that is ≤ 3·steps·tol·(1 + |y|max = 11) (see accuracy.rs),
    // so they agree to the sum of the two bounds.
    let exact = sys.exact(1.0);
    let b_win = 3.0 * ode.stats().steps as f64 * tol * 11.0;
    let b_free = 3.0 * free.stats().steps as f64 * tol * 11.0;
    assert!(max_diff(ode.y(), &exact) <= b_win);
    assert!(max_diff(free.y(), &exact) <= b_free);
    assert!(max_diff(ode.y(), free.y()) <= b_win + b_free);
}

#[test]
fn windows_longer_than_the_step_are_split_into_equal_steps() {
    // Window 0.1 s with natural steps of ~0.01 s: every window is covered by equal steps, and
    // the step never exceeds h_max.
    let h_max = 0.004;
    let mut sys = Oscillator::new(10.0);
    let mut ode = Adams::new(
        0.0,
        &[1.0, 0.0],
        AdamsOptions {
            h_max,
            ..opts(1e-9)
        },
    )
    .unwrap();
    for n in 1..=20 {
        let t_out = n as f64 * 0.1;
        let steps_before = ode.stats().steps;
        ode.advance_to(&mut sys, t_out).unwrap();
        assert_eq!(ode.t(), t_out);
        let taken = ode.stats().steps - steps_before;
        assert!(ode.stats().last_step <= h_max * (1.0 + 1e-12));
        if n > 2 {
            // 0.1/0.004 = 25 steps of exactly h_max (within rounding), no sliver step.
            assert_eq!(taken, 25, "window {n}");
        }
    }
    let err = max_diff(ode.y(), &sys.exact(2.0));
    assert!(err <= 3.0 * ode.stats().steps as f64 * 1e-9 * 11.0);
}

#[test]
fn checkpoint_restore_is_bit_identical() {
    let mut sys = Arenstorf::default();
    let mut ode = Adams::new(0.0, &ARENSTORF_Y0, opts(1e-9)).unwrap();
    ode.advance_to(&mut sys, 3.0).unwrap();
    let cp = ode.checkpoint();
    assert_eq!(cp.t(), 3.0);
    // First pass over a "window" sequence.
    let mut first = Vec::new();
    for n in 1..=50 {
        ode.advance_to(&mut sys, 3.0 + n as f64 * 0.01).unwrap();
        first.push((ode.y().to_vec(), ode.stats()));
    }
    let mut dense_first = [0.0; 4];
    ode.dense(ode.t() - 0.5 * ode.stats().last_step, &mut dense_first)
        .unwrap();
    // Repeat after restore: bitwise equal states, counters and dense output.
    for round in 0..2 {
        ode.restore(&cp);
        assert_eq!(ode.t(), 3.0);
        for (n, (y, st)) in first.iter().enumerate() {
            ode.advance_to(&mut sys, 3.0 + (n + 1) as f64 * 0.01)
                .unwrap();
            let same = ode
                .y()
                .iter()
                .zip(y)
                .all(|(a, b)| a.to_bits() == b.to_bits());
            assert!(same, "round {round}, window {n}: state differs");
            assert_eq!(&ode.stats(), st);
        }
        let mut d = [0.0; 4];
        ode.dense(ode.t() - 0.5 * ode.stats().last_step, &mut d)
            .unwrap();
        assert!(d
            .iter()
            .zip(&dense_first)
            .all(|(a, b)| a.to_bits() == b.to_bits()));
    }
    // checkpoint_into reuses a checkpoint and gives the same state.
    let mut cp2 = cp.clone();
    ode.checkpoint_into(&mut cp2);
    let y_now = ode.y().to_vec();
    ode.advance_to(&mut sys, 4.0).unwrap();
    ode.restore(&cp2);
    assert_eq!(ode.y(), &y_now[..]);
}

/// y' = +1, switched by the user to y' = -1 at t = 1 (a discontinuity announced with reset,
/// as a co-simulation does when a model event happens at a window end).
struct Kink {
    switched: bool,
}
impl OdeSystem for Kink {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, _t: f64, _y: &[f64], f: &mut [f64]) -> Result<(), RhsError> {
        f[0] = if self.switched { -1.0 } else { 1.0 };
        Ok(())
    }
}

#[test]
fn reset_restarts_at_order_one_after_a_discontinuity() {
    let mut ode = Adams::new(0.0, &[0.0], opts(1e-10)).unwrap();
    let mut sys = Kink { switched: false };
    ode.advance_to(&mut sys, 1.0).unwrap();
    // Piecewise linear solution: every Adams formula integrates it exactly (up to rounding,
    // ~1e-15 per step).
    assert!((ode.y()[0] - 1.0).abs() <= 1e-12);
    let y1 = ode.y().to_vec();
    sys.switched = true;
    ode.reset(1.0, &y1);
    assert_eq!(ode.stats().order, 1);
    let evals = ode.stats().rhs_evals;
    ode.advance_to(&mut sys, 2.5).unwrap();
    assert!((ode.y()[0] - (-0.5)).abs() <= 1e-12, "{}", ode.y()[0]);
    // Statistics are cumulative across the restart.
    assert!(ode.stats().rhs_evals > evals);
}

#[test]
fn finite_time_blow_up_is_reported_near_the_singularity() {
    // y' = y², y(0) = 1: y = 1/(1-t). z = 1/y obeys z' = -1, and a relative error ε of y is an
    // absolute error ε·z ≤ ε of z, so the numerical blow-up time differs from 1 by at most the
    // accumulated relative error, ≲ steps·3·rtol (per-step bound as in accuracy.rs).
    for tol in [1e-6, 1e-10] {
        let mut ode = Adams::new(0.0, &[1.0], opts(tol)).unwrap();
        let err = ode.advance_to(&mut BlowUp, 2.0).unwrap_err();
        let time = match err {
            OdeError::StepSizeTooSmall { time, h } => {
                assert!(h > 0.0 && h < 1e-12, "h = {h:e}");
                time
            }
            OdeError::NonFinite { time, .. } => time,
            e => panic!("unexpected error {e:?}"),
        };
        let bound = 3.0 * tol * ode.stats().steps as f64;
        assert!(
            (time - 1.0).abs() <= bound,
            "tol {tol:e}: stopped at {time}"
        );
        // The integrator stays at its last accepted step, with a finite state.
        assert!(ode.t() <= time && ode.y()[0].is_finite());
        assert!(err.to_string().contains("step size too small"));
    }
}

#[test]
fn rhs_error_is_reported_with_its_time() {
    let mut ode = Adams::new(0.0, &[1.0, 1.0], opts(1e-8)).unwrap();
    let err = ode
        .advance_to(&mut FailsAfter { t_fail: 0.5 }, 1.0)
        .unwrap_err();
    match &err {
        OdeError::Rhs { time, message } => {
            // The first evaluation past t_fail fails; it lies within one step of it.
            assert!(*time > 0.5 && *time <= 0.5 + ode.stats().h.max(ode.stats().last_step) * 2.0);
            assert_eq!(message, "derailment of wheelset 2");
        }
        e => panic!("unexpected {e:?}"),
    }
    assert!(ode.t() <= 0.5);
    assert!(err.to_string().contains("derailment of wheelset 2"));
}

#[test]
fn nan_in_the_rhs_is_reported_with_time_and_component() {
    let mut ode = Adams::new(0.0, &[1.0, 1.0], opts(1e-8)).unwrap();
    let err = ode
        .advance_to(&mut NanAfter { t_nan: 0.3 }, 1.0)
        .unwrap_err();
    match err {
        OdeError::NonFinite { time, index } => {
            assert_eq!(index, 1);
            // Steps are halved down to the round-off floor before giving up.
            assert!(time > 0.3 && time - 0.3 < 1e-12, "time {time}");
        }
        e => panic!("unexpected {e:?}"),
    }
    // Non-finite initial state.
    assert!(matches!(
        Adams::new(0.0, &[1.0, f64::NAN], opts(1e-6)),
        Err(OdeError::NonFinite { index: 1, .. })
    ));
}

#[test]
fn too_many_steps() {
    let mut sys = Oscillator::new(1.0);
    let mut ode = Adams::new(
        0.0,
        &[1.0, 0.0],
        AdamsOptions {
            max_steps: 10,
            ..opts(1e-10)
        },
    )
    .unwrap();
    let err = ode.advance_to(&mut sys, 100.0).unwrap_err();
    assert!(
        matches!(err, OdeError::TooManySteps { steps: 10, .. }),
        "{err:?}"
    );
}

#[test]
fn bad_options_and_calls_give_clear_errors() {
    let cases: [(AdamsOptions, &str); 8] = [
        (
            AdamsOptions {
                rtol: 0.0,
                ..Default::default()
            },
            "rtol",
        ),
        (
            AdamsOptions {
                rtol: f64::NAN,
                ..Default::default()
            },
            "rtol",
        ),
        (
            AdamsOptions {
                atol: -1.0,
                ..Default::default()
            },
            "atol",
        ),
        (
            AdamsOptions {
                h_initial: Some(0.0),
                ..Default::default()
            },
            "h_initial",
        ),
        (
            AdamsOptions {
                h_max: 0.0,
                ..Default::default()
            },
            "h_max",
        ),
        (
            AdamsOptions {
                h_min: 1.0,
                h_max: 0.5,
                ..Default::default()
            },
            "h_min",
        ),
        (
            AdamsOptions {
                max_order: 13,
                ..Default::default()
            },
            "max_order",
        ),
        (
            AdamsOptions {
                max_steps: 0,
                ..Default::default()
            },
            "max_steps",
        ),
    ];
    for (o, field) in cases {
        match Adams::new(0.0, &[1.0], o) {
            Err(OdeError::InvalidOptions { field: f, reason }) => {
                assert_eq!(f, field);
                assert!(!reason.is_empty());
            }
            other => panic!("{field}: {other:?}"),
        }
    }
    assert!(AdamsOptions::default().validate().is_ok());

    let mut sys = Oscillator::new(1.0);
    let mut ode = Adams::new(0.0, &[1.0, 0.0], AdamsOptions::default()).unwrap();
    ode.advance_to(&mut sys, 1.0).unwrap();
    assert!(matches!(
        ode.advance_to(&mut sys, 0.5),
        Err(OdeError::InvalidTarget { .. })
    ));
    assert!(matches!(
        ode.advance_to(&mut sys, f64::NAN),
        Err(OdeError::InvalidTarget { .. })
    ));
    ode.advance_to(&mut sys, 1.0).unwrap(); // no-op
    let mut out = [0.0; 2];
    assert!(matches!(
        ode.dense(1.5, &mut out),
        Err(OdeError::OutsideDenseRange { .. })
    ));
    assert!(matches!(
        ode.dense(1.0, &mut [0.0; 3]),
        Err(OdeError::DimensionMismatch { .. })
    ));
    let mut wrong = Decay { lambda: vec![-1.0] };
    assert!(matches!(
        ode.advance_to(&mut wrong, 2.0),
        Err(OdeError::DimensionMismatch { .. })
    ));
}

#[test]
fn advance_past_then_dense_at_the_output_point() {
    let tol = 1e-10;
    let mut sys = Oscillator::new(1.0);
    let mut ode = Adams::new(0.0, &[1.0, 0.0], opts(tol)).unwrap();
    let mut y = [0.0; 2];
    for n in 1..=50 {
        let t_out = n as f64 * 0.37;
        ode.advance_past(&mut sys, t_out).unwrap();
        assert!(ode.t() >= t_out);
        ode.dense(t_out, &mut y).unwrap();
        // Global error bound as in accuracy.rs (neutral problem, ≤ 3·steps·tol) plus the
        // interpolation error ≤ 10·tol.
        let bound = 3.0 * ode.stats().steps as f64 * tol + 10.0 * tol;
        assert!(max_diff(&y, &sys.exact(t_out)) <= bound);
    }
}

#[test]
fn start_up_phase_raises_order_and_doubles_the_step() {
    // advance_past to just beyond the current time takes exactly one step per call. The
    // initial step is given (the automatic one is bounded by the tiny distance to t_out);
    // 1e-5 is small enough for order 1 at this tolerance (local error ≈ h²/2 ≪ 1e-8).
    let mut sys = Oscillator::new(1.0);
    let o = AdamsOptions {
        h_initial: Some(1e-5),
        ..opts(1e-8)
    };
    let mut ode = Adams::new(0.0, &[1.0, 0.0], o).unwrap();
    let mut orders = Vec::new();
    for _ in 0..5 {
        let steps = ode.stats().steps;
        let t_next = ode.t() + 1e-9;
        ode.advance_past(&mut sys, t_next).unwrap();
        let s = ode.stats();
        assert_eq!(s.steps, steps + 1);
        // Phase 1 (no rejection on this smooth problem): next step = 2·this step.
        assert_eq!(s.h, 2.0 * s.last_step, "{s:?}");
        orders.push(s.order);
    }
    // First step at order 1, then one order more after every step.
    assert_eq!(orders, vec![2, 3, 4, 5, 6]);
    assert_eq!(ode.stats().rejected_steps, 0);
}

#[test]
fn max_order_is_respected() {
    let mut sys = Oscillator::new(1.0);
    let mut ode = Adams::new(
        0.0,
        &[1.0, 0.0],
        AdamsOptions {
            max_order: 4,
            ..opts(1e-10)
        },
    )
    .unwrap();
    let mut highest = 0;
    for n in 1..=200 {
        ode.advance_to(&mut sys, n as f64 * 0.1).unwrap();
        highest = highest.max(ode.stats().order);
    }
    assert_eq!(highest, 4);
    // Still accurate (neutral problem: err ≤ 3·steps·tol, see accuracy.rs).
    let err = max_diff(ode.y(), &sys.exact(20.0));
    assert!(err <= 3.0 * ode.stats().steps as f64 * 1e-10);
}

#[test]
fn h_min_stops_early() {
    // With h_min = 1e-6 the blow-up of y' = y² is reported once the step would drop below
    // it; the exact step there is about tol^(1/(k+1))·(1 - t), so this happens well before
    // the round-off floor, but still close to the singularity.
    let mut ode = Adams::new(
        0.0,
        &[1.0],
        AdamsOptions {
            h_min: 1e-6,
            ..opts(1e-8)
        },
    )
    .unwrap();
    match ode.advance_to(&mut BlowUp, 2.0).unwrap_err() {
        OdeError::StepSizeTooSmall { time, h } => {
            assert!(h < 1e-6);
            assert!(time < 1.0 && time > 0.99, "time {time}");
        }
        e => panic!("{e:?}"),
    }
}

#[test]
fn propagated_round_off_control_at_strict_tolerance() {
    // rtol = atol = 1e-14 is within a factor 100 of the round-off level 2u·‖y/w‖ ≈ 0.02, so the
    // compensated (Shampine–Gordon) summation is active. Contractive problem: global error of
    // the order of the local errors, ≤ 3·tol·steps (as in accuracy.rs), plus rounding of
    // exp() in the reference (1 ulp).
    let tol = 1e-14;
    let mut sys = Decay {
        lambda: vec![-1.0, -0.1],
    };
    let mut ode = Adams::new(0.0, &[1.0, 1.0], opts(tol)).unwrap();
    ode.advance_to(&mut sys, 10.0).unwrap();
    let exact = [(-10.0f64).exp(), (-1.0f64).exp()];
    let err = max_diff(ode.y(), &exact);
    assert!(
        err <= 3.0 * tol * ode.stats().steps as f64 + 1e-16,
        "{err:e}"
    );
    assert!(ode.stats().order >= 7);
}

#[test]
fn component_tolerances_weight_each_component() {
    // x'' = -ω² x with ω = 10: the velocity is 10× the position, so a velocity tolerance 10×
    // the position tolerance weights both alike (the dimensionally consistent choice).
    let (rtol, atol) = (1e-12, 1e-8);
    let run = |comp: Option<[f64; 2]>| {
        let mut sys = Oscillator::new(10.0);
        let o = AdamsOptions {
            rtol,
            atol,
            ..Default::default()
        };
        let mut ode = Adams::new(0.0, &[1.0, 0.0], o).unwrap();
        if let Some(c) = comp {
            ode.set_component_atol(&c).unwrap();
        }
        ode.advance_to(&mut sys, 1.0).unwrap();
        (ode.y().to_vec(), ode.stats(), sys.exact(1.0))
    };
    // Equal component tolerances are the scalar tolerance, bit for bit (same weights).
    let (y0, s0, _) = run(None);
    let (y1, s1, _) = run(Some([atol, atol]));
    assert_eq!(y0, y1);
    assert_eq!(s0, s1);
    // A 10× looser velocity tolerance takes fewer steps, and the error stays within the
    // accuracy.rs bound 3·steps·tol·(1 + |y|max) of the looser weight for each component.
    let (y2, s2, exact) = run(Some([atol, 10.0 * atol]));
    assert!(s2.steps < s0.steps, "{s2:?} vs {s0:?}");
    let bound = 3.0 * s2.steps as f64 * 10.0 * atol * 11.0;
    assert!(max_diff(&y2, &exact) <= bound);
    // Wrong length or a non-positive tolerance is refused.
    let mut ode = Adams::new(0.0, &[1.0, 0.0], opts(1e-6)).unwrap();
    assert!(matches!(
        ode.set_component_atol(&[1e-6]),
        Err(OdeError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        ode.set_component_atol(&[1e-6, 0.0]),
        Err(OdeError::InvalidOptions { field: "atol", .. })
    ));
}
