//! A load moving at constant speed on a beam on a Kelvin (spring + dashpot) foundation, against
//! the steady-state solution of Frýba, and its low-speed limit against the static response.
//!
//! Reference: the steady state in the moving coordinate ξ = x − vt solves
//! `EI W'''' + m v² W'' − c v W' + k W = P δ(ξ)`, so
//! `W(ξ) = (P/π) ∫₀^∞ Re[e^{iqξ} / (EI q⁴ − m v² q² + k − i c v q)] dq`
//! (Frýba, *Vibration of solids and structures under moving loads*, ch. 6). We evaluate this
//! Fourier integral numerically (composite Simpson) — an independent computation, not FE.

mod common;
use common::*;
use coupling::RailPoint;
use fe_track::Rayleigh;
use fe_track::{node_values, solve_static, PointLoad, StaticOptions};
use fe_track::{MovingLoad, MovingLoads};
use fe_track::{Newmark, NewmarkParams};

const K: f64 = 50e6; // N/m²
const C: f64 = 33e3; // N·s/m²  (ζ = c / (2√(km)) ≈ 0.3)

fn fryba(xi: f64, p: f64, ei: f64, m: f64, v: f64) -> f64 {
    let beta = (K / (4.0 * ei)).powf(0.25);
    let qmax = 80.0 * beta;
    let n = 200_000; // even
    let h = qmax / n as f64;
    let f = |q: f64| {
        let re = ei * q.powi(4) - m * v * v * q * q + K;
        let im = -C * v * q;
        let (c, s) = ((q * xi).cos(), (q * xi).sin());
        // Re[(c + i s)/(re + i im)] = (c re + s im)/(re² + im²)
        (c * re + s * im) / (re * re + im * im)
    };
    let mut sum = f(0.0) + f(qmax);
    for i in 1..n {
        let q = i as f64 * h;
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(q);
    }
    p / std::f64::consts::PI * sum * h / 3.0
}

fn model(l: f64, n: usize) -> fe_track::TrackModel {
    beam_model(
        n,
        l,
        rail_props(),
        Rayleigh::default(),
        Some(([K, K, K, 1e3, 0.0, 0.0], [C, C, C, 0.0, 0.0, 0.0])),
        vec![],
    )
}

fn run_moving(v: f64, x0: f64, t_end: f64, dt: f64) -> (Newmark, f64) {
    let (l, n) = (30.0, 600);
    let m = model(l, n);
    let geom = m.geometry.clone();
    // Start from the static deflection under the load at its start position (at rest), so
    // that no start-up transient is excited: the trapezoidal rule does not damp the
    // high-frequency modes a suddenly applied load would excite.
    let r0 = solve_static(
        &m,
        &[PointLoad {
            point: RailPoint {
                rail: 0,
                _pad: 0,
                s: x0,
                offset: [0.0; 2],
            },
            force: [0.0, 0.0, -1e5],
            moment: [0.0; 3],
        }],
        &StaticOptions {
            rotational_regularisation: 0.0,
        },
    )
    .unwrap();
    let nd = m.system.n;
    let mut nm = Newmark::new(m, NewmarkParams::trapezoidal(dt)).unwrap();
    nm.set_state(&r0.d, &vec![0.0; nd], &vec![0.0; nd]);
    let mut src = MovingLoads::new(
        vec![MovingLoad {
            wheel: 0,
            rail: 0,
            start_s: x0,
            speed: v,
            vertical: 1e5,
            lateral: 0.0,
            longitudinal: 0.0,
            offset: [0.0; 2],
        }],
        vec![],
        geom,
    );
    let steps = (t_end / dt).round() as u64;
    for _ in 0..steps {
        nm.advance(&mut src).unwrap();
    }
    (nm, x0 + v * steps as f64 * dt)
}

/// Sub-critical speed (v = 200 m/s, c_cr = (4kEI/m²)^¼ ≈ 770 m/s). Error budget: spring lumping
/// (βh)²/12 ≈ 3e-4, Newmark phase error (ωΔt)²/12 < 1e-4 at the foundation frequency, the
/// run starts from the static deflection, and what transient remains decays as
/// e^(−c t/2m) ≈ e^(−16), quadrature < 1e-6. Tolerance 1e-3 of the
/// peak deflection.
#[test]
fn moving_load_matches_fryba_steady_state() {
    let p = rail_props();
    let (ei, m) = (p.young_modulus * p.inertia_y, p.density * p.area);
    let v = 200.0;
    let ccr = (4.0 * K * ei / (m * m)).powf(0.25);
    assert!(v < 0.3 * ccr);
    let (nm, x_load) = run_moving(v, 5.0, 0.06, 2e-5);
    let peak = fryba(0.0, 1e5, ei, m, v).abs();
    let mut max_err: f64 = 0.0;
    let mut fe_min = 0.0f64;
    for i in 0..=600 {
        let x = i as f64 * 0.05;
        let xi = x - x_load;
        if xi.abs() > 3.0 {
            continue;
        }
        let w = node_values(&nm.model().system, nm.displacement(), i)[2];
        fe_min = fe_min.min(w);
        let we = -fryba(xi, 1e5, ei, m, v);
        max_err = max_err.max((w - we).abs());
    }
    eprintln!(
        "Frýba: peak {peak:e} m, FE min {fe_min:e} m, max |error| {max_err:e} m ({:.2e})",
        max_err / peak
    );
    assert!(max_err < 1e-3 * peak);
    // The dynamic response differs from the static Winkler peak Pβ/2k (so the test is not
    // trivially static): damping shifts and lowers the peak by more than the tolerance.
    let beta = (K / (4.0 * ei)).powf(0.25);
    let w_static = 1e5 * beta / (2.0 * K);
    assert!((peak - w_static).abs() > 5e-3 * w_static);
}

fn static_diff(v: f64) -> (f64, f64, f64) {
    let p = rail_props();
    let (ei, m) = (p.young_modulus * p.inertia_y, p.density * p.area);
    let t_end = 0.1;
    let (nm, x_load) = run_moving(v, 15.0 - v * t_end, t_end, 1e-3);
    let stat_model = model(30.0, 600);
    let r = solve_static(
        &stat_model,
        &[PointLoad {
            point: RailPoint {
                rail: 0,
                _pad: 0,
                s: x_load,
                offset: [0.0; 2],
            },
            force: [0.0, 0.0, -1e5],
            moment: [0.0; 3],
        }],
        &StaticOptions {
            rotational_regularisation: 0.0,
        },
    )
    .unwrap();
    let peak = r.rail_max_abs[2];
    let (mut d_static, mut d_fryba): (f64, f64) = (0.0, 0.0);
    for i in 0..=600 {
        let x = i as f64 * 0.05;
        let a = node_values(&nm.model().system, nm.displacement(), i)[2];
        let b = node_values(&stat_model.system, &r.d, i)[2];
        d_static = d_static.max((a - b).abs());
        if (x - x_load).abs() < 3.0 {
            d_fryba = d_fryba.max((a + fryba(x - x_load, 1e5, ei, m, v)).abs());
        }
    }
    (d_static / peak, d_fryba / peak, peak)
}

/// At very low speed the response tends to the static one under the load at its current
/// position. To first order in v the difference is the viscous lag, proportional to c v: so
/// halving v twice must divide the difference by ≈ 4 (tolerance 3.5–4.5, the O(v²) inertia terms
/// are (v/c_cr)² ≈ 1e-7), and at 5 cm/s it must be below 1e-4 of the peak. The FE response at
/// low speed also matches Frýba's steady state at the same speed to the 1e-3 of the test above.
#[test]
fn low_speed_tends_to_static() {
    let (s1, f1, _) = static_diff(0.2);
    let (s2, f2, _) = static_diff(0.05);
    eprintln!("low speed: |dyn − static|/peak = {s1:.3e} (0.2 m/s), {s2:.3e} (0.05 m/s); |dyn − Frýba|/peak = {f1:.2e}, {f2:.2e}");
    let ratio = s1 / s2;
    assert!(ratio > 3.5 && ratio < 4.5, "ratio {ratio}");
    assert!(s2 < 1e-4);
    assert!(f1 < 1e-3 && f2 < 1e-3);
}
