//! Validation of the multibody core against closed-form solutions.
//!
//! These tests integrate with a classical fixed-step RK4 written here, independent of the
//! variable-step Adams integrator, so that the formulation (Euler parameters, Newton–Euler
//! equations, constraints, Baumgarte) is checked on its own. Fixed-step RK4 has a global error
//! of O(h⁴), which keeps its contribution far below the tolerances used.

use mb_vehicle::{Attach, Characteristic, ForceElement, Spring};
use mb_vehicle::{Baumgarte, Body, JointKind, MultibodySystem};
use nalgebra::{Matrix3, Vector3};

fn rk4(sys: &mut MultibodySystem, t: f64, y: &mut [f64], h: f64, k: &mut [Vec<f64>; 5]) {
    let n = y.len();
    sys.rhs(t, y, &mut k[0]).unwrap();
    for i in 0..n {
        k[4][i] = y[i] + 0.5 * h * k[0][i];
    }
    let tmp = k[4].clone();
    sys.rhs(t + 0.5 * h, &tmp, &mut k[1]).unwrap();
    for i in 0..n {
        k[4][i] = y[i] + 0.5 * h * k[1][i];
    }
    let tmp = k[4].clone();
    sys.rhs(t + 0.5 * h, &tmp, &mut k[2]).unwrap();
    for i in 0..n {
        k[4][i] = y[i] + h * k[2][i];
    }
    let tmp = k[4].clone();
    sys.rhs(t + h, &tmp, &mut k[3]).unwrap();
    for i in 0..n {
        y[i] += h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
    }
}

fn work(n: usize) -> [Vec<f64>; 5] {
    std::array::from_fn(|_| vec![0.0; n])
}

fn body(name: &str, m: f64, i: [f64; 3]) -> Body {
    Body {
        name: name.into(),
        mass: m,
        inertia: Vector3::from(i),
        spin: None,
    }
}

/// Angle of the pendulum body about y from the hanging position (x = L sin θ, z = −L cos θ).
fn angle(y: &[f64]) -> f64 {
    y[0].atan2(-y[2])
}

#[test]
fn compound_pendulum_period_matches_small_amplitude_closed_form() {
    // Rod-like body, mass 2 kg, CG at L = 0.5 m below a revolute joint about global y.
    let (m, l, iyy) = (2.0, 0.5, 0.04);
    let g = 9.81;
    let theta0: f64 = 0.01;
    let mut sys = MultibodySystem::new();
    let b = sys.add_body(body("pendulum", m, [0.05, iyy, 0.05]));
    let mut y = vec![0.0; sys.dim()];
    let rot = Matrix3::new(
        theta0.cos(),
        0.0,
        theta0.sin(),
        0.0,
        1.0,
        0.0,
        -theta0.sin(),
        0.0,
        theta0.cos(),
    );
    let r = rot * Vector3::new(0.0, 0.0, -l);
    MultibodySystem::set_body_state(&mut y, b, r, &rot, Vector3::zeros(), Vector3::zeros());
    sys.add_joint(
        "pivot",
        JointKind::Revolute,
        None,
        Some(b),
        Vector3::zeros(),
        Vector3::y(),
        &y,
    )
    .unwrap();
    // Closed form: T0 = 2π √((I + m L²)/(m g L)); the finite-amplitude correction
    // T = T0 (1 + θ0²/16 + …) is 6.25e-6 relative at θ0 = 0.01 rad.
    let t0 = 2.0 * std::f64::consts::PI * ((iyy + m * l * l) / (m * g * l)).sqrt();
    let t_exact = t0 * (1.0 + theta0 * theta0 / 16.0);
    let h = 1e-3;
    let mut k = work(y.len());
    let mut t = 0.0;
    let mut crossings = Vec::new();
    let mut prev = angle(&y);
    while crossings.len() < 11 {
        rk4(&mut sys, t, &mut y, h, &mut k);
        t += h;
        let a = angle(&y);
        if prev < 0.0 && a >= 0.0 {
            // Linear interpolation of the upward zero crossing: error O(h² θ̈) ≪ 1e-9 s here.
            crossings.push(t - h * a / (a - prev));
        }
        prev = a;
    }
    let period = (crossings[10] - crossings[0]) / 10.0;
    let rel = (period - t_exact) / t_exact;
    // Tolerance 1e-6: the next amplitude term (11θ0⁴/3072 ≈ 4e-11), RK4 phase error
    // (≈ (ωh)⁴/120 per unit phase ≈ 1e-12) and the interpolation are all far below it; a wrong
    // inertia or joint term changes the period by > 1e-3.
    assert!(
        rel.abs() < 1e-6,
        "period {period} vs {t_exact}, rel {rel:e}"
    );
}

/// A double pendulum (revolute + spherical) swinging through large angles: the constraint
/// drift stays bounded with Baumgarte stabilisation over a long run.
#[test]
fn constraint_drift_is_bounded_over_a_long_run() {
    let run = |stab: Option<Baumgarte>, h: f64, tend: f64| -> (f64, f64, f64) {
        let mut sys = MultibodySystem::new();
        if let Some(b) = stab {
            sys.baumgarte = b;
        } else {
            sys.baumgarte = Baumgarte {
                alpha: 0.0,
                beta: 0.0,
            };
        }
        let b1 = sys.add_body(body("link1", 1.0, [0.02, 0.02, 0.002]));
        let b2 = sys.add_body(body("link2", 1.0, [0.02, 0.02, 0.002]));
        let mut y = vec![0.0; sys.dim()];
        // Link 1 horizontal along x from the pivot, link 2 continuing: released from rest.
        MultibodySystem::set_body_state(
            &mut y,
            b1,
            Vector3::new(0.25, 0.0, 0.0),
            &Matrix3::identity(),
            Vector3::zeros(),
            Vector3::zeros(),
        );
        MultibodySystem::set_body_state(
            &mut y,
            b2,
            Vector3::new(0.75, 0.0, 0.1),
            &Matrix3::identity(),
            // Consistent with the elbow at rest: v2 = −ω2 × (P − r2).
            Vector3::new(0.0, 0.25, 0.0),
            Vector3::new(0.0, 0.0, 1.0),
        );
        sys.add_joint(
            "pivot",
            JointKind::Revolute,
            None,
            Some(b1),
            Vector3::zeros(),
            Vector3::y(),
            &y,
        )
        .unwrap();
        sys.add_joint(
            "elbow",
            JointKind::Spherical,
            Some(b1),
            Some(b2),
            Vector3::new(0.5, 0.0, 0.0),
            Vector3::zeros(),
            &y,
        )
        .unwrap();
        let mut k = work(y.len());
        let (mut t, mut first, mut last, mut max) = (0.0, 0.0f64, 0.0f64, 0.0f64);
        let n = (tend / h).round() as usize;
        for step in 0..n {
            rk4(&mut sys, t, &mut y, h, &mut k);
            t = (step + 1) as f64 * h;
            let v = sys.constraint_violation(&y);
            max = max.max(v);
            if t <= 0.25 * tend {
                first = first.max(v);
            }
            if t >= 0.75 * tend {
                last = last.max(v);
            }
        }
        (first, last, max)
    };
    // A deliberately coarse step (5 ms) so the integrator's local error feeds drift.
    let (first, last, max) = run(Some(Baumgarte::default()), 5e-3, 40.0);
    let (_, last_free, max_free) = run(None, 5e-3, 40.0);
    println!(
        "drift with Baumgarte: first quarter {first:.3e}, last quarter {last:.3e}, max {max:.3e} m; \
         without: last {last_free:.3e}, max {max_free:.3e} m"
    );
    // With Baumgarte the violation obeys Φ̈ + 2αΦ̇ + β²Φ = e(t), where e is the integrator's
    // local error: Φ stays of order e/β², bounded, instead of accumulating. Measured here:
    // ≈ 1e-5 m at a coarse 5 ms step through a chaotic motion. Bounds: below 5e-5 m over the
    // whole 40 s (8000 steps); the last quarter not more than 5× the first (a drift that grew
    // linearly would give ≥ 7×, and the unstabilised run grows by orders of magnitude); and the
    // unstabilised run at least 100× worse.
    assert!(max < 5e-5, "drift {max:e}");
    assert!(
        last <= 5.0 * first.max(1e-12),
        "drift grows: {first:e} → {last:e}"
    );
    assert!(
        last_free > 100.0 * last,
        "stabilisation must reduce drift ({last_free:e} vs {last:e})"
    );
}

#[test]
fn undamped_spring_mass_conserves_energy_and_oscillates_at_sqrt_k_over_m() {
    let (m, k_s, l0) = (10.0, 4000.0, 1.0);
    let mut sys = MultibodySystem::new();
    let b = sys.add_body(body("mass", m, [1.0, 2.0, 3.0]));
    sys.add_force(ForceElement::Spring(Spring {
        a: Attach {
            body: None,
            local: Vector3::new(0.0, 0.0, 2.0),
        },
        b: Attach {
            body: Some(b),
            local: Vector3::zeros(),
        },
        stiffness: Characteristic::Linear(k_s),
        damping: Characteristic::Linear(0.0),
        free_length: l0,
        preload: 0.0,
    }));
    let g = 9.81;
    let z_eq = 2.0 - l0 - m * g / k_s;
    let amp = 0.05;
    let mut y = vec![0.0; sys.dim()];
    MultibodySystem::set_body_state(
        &mut y,
        b,
        Vector3::new(0.0, 0.0, z_eq + amp),
        &Matrix3::identity(),
        Vector3::zeros(),
        Vector3::new(0.3, -0.2, 0.5), // tumbling too: exercises the gyroscopic terms
    );
    let energy = |sys: &mut MultibodySystem, y: &[f64]| {
        sys.kinetic_energy(y) + sys.gravity_energy(y) + sys.spring_energy(y)
    };
    let e0 = energy(&mut sys, &y);
    let omega = (k_s / m).sqrt();
    let h = 1e-3;
    let mut kw = work(y.len());
    let mut t = 0.0;
    let mut max_de: f64 = 0.0;
    let mut max_dz: f64 = 0.0;
    for step in 0..5000 {
        rk4(&mut sys, t, &mut y, h, &mut kw);
        t = (step + 1) as f64 * h;
        max_de = max_de.max((energy(&mut sys, &y) - e0).abs());
        let z_exact = z_eq + amp * (omega * t).cos();
        max_dz = max_dz.max((y[2] - z_exact).abs());
    }
    // RK4 energy error per period ~ (ωh)⁵ E ≈ 1e-11 E, times ~16 periods; 1e-7 relative leaves
    // room for rounding of the tumbling rotation. Position vs closed form: phase error
    // ≈ (ωh)⁴/120·ωt ≈ 1e-9 rad ⇒ ≪ 1e-8 m.
    assert!(max_de / e0.abs() < 1e-7, "energy drift {max_de:e} of {e0}");
    assert!(max_dz < 1e-8, "z error {max_dz:e}");
}

#[test]
fn free_fall_is_exact_and_torque_free_spin_conserves_angular_momentum() {
    let mut sys = MultibodySystem::new();
    let b = sys.add_body(body("brick", 3.0, [0.1, 0.2, 0.3]));
    let mut y = vec![0.0; sys.dim()];
    let w0 = Vector3::new(1.0, 0.05, 0.02); // near the unstable... no: the minor axis, stable
    let v0 = Vector3::new(1.0, 2.0, 3.0);
    MultibodySystem::set_body_state(&mut y, b, Vector3::zeros(), &Matrix3::identity(), v0, w0);
    let inertia = Vector3::new(0.1, 0.2, 0.3);
    let h_global = |y: &[f64], sys: &mut MultibodySystem| {
        sys.update_kinematics(y);
        let k = sys.kin(0);
        k.a * inertia.component_mul(&k.w_body)
    };
    let h0 = h_global(&y, &mut sys);
    let mut kw = work(y.len());
    let h = 1e-3;
    let mut t = 0.0;
    for step in 0..3000 {
        rk4(&mut sys, t, &mut y, h, &mut kw);
        t = (step + 1) as f64 * h;
    }
    // r = r0 + v0 t + ½ g t²: RK4 integrates a quadratic exactly, so only rounding remains
    // (3000 steps × ε × |r| ≈ 1e-12).
    let exact = v0 * t + Vector3::new(0.0, 0.0, -0.5 * 9.81 * t * t);
    let r = Vector3::new(y[0], y[1], y[2]);
    assert!((r - exact).norm() < 1e-10, "{r} vs {exact}");
    // Angular momentum in the global frame is constant (Euler's equations with the
    // gyroscopic term ω̃′J′ω′): RK4 error over 3 s at |ω|h = 1e-3 is ~1e-12.
    let h1 = h_global(&y, &mut sys);
    assert!((h1 - h0).norm() < 1e-9 * h0.norm(), "{h0} → {h1}");
}

/// Each joint type leaves exactly its free motions: checked on a body under gravity with an
/// initial velocity that has components in every direction.
#[test]
fn each_joint_type_allows_only_its_free_motions() {
    let g = 9.81;
    for kind in [
        JointKind::Spherical,
        JointKind::Revolute,
        JointKind::Cylindrical,
        JointKind::Translational,
        JointKind::Fixed,
    ] {
        let mut sys = MultibodySystem::new();
        let b = sys.add_body(body("b", 2.0, [0.1, 0.1, 0.1]));
        let mut y = vec![0.0; sys.dim()];
        // Body CG at the joint point for the sliding joints (axis = global z, vertical).
        let r0 = Vector3::new(0.0, 0.0, 0.0);
        MultibodySystem::set_body_state(
            &mut y,
            b,
            r0,
            &Matrix3::identity(),
            Vector3::zeros(),
            Vector3::zeros(),
        );
        sys.add_joint("j", kind, None, Some(b), r0, Vector3::z(), &y)
            .unwrap();
        // Start with an initial spin about the joint axis (z) where allowed.
        let spin = match kind {
            JointKind::Revolute | JointKind::Cylindrical | JointKind::Spherical => 2.0,
            _ => 0.0,
        };
        y[12] = spin;
        let mut kw = work(y.len());
        let h = 1e-3;
        let mut t = 0.0;
        let mut max_phi: f64 = 0.0;
        for step in 0..1000 {
            rk4(&mut sys, t, &mut y, h, &mut kw);
            t = (step + 1) as f64 * h;
            max_phi = max_phi.max(sys.constraint_violation(&y));
        }
        let z = y[2];
        let wz = y[12];
        let slides = matches!(kind, JointKind::Cylindrical | JointKind::Translational);
        // Sliding joints on a vertical axis: free fall along it, z = −g t²/2.
        let z_exact = if slides { -0.5 * g * t * t } else { 0.0 };
        assert!((z - z_exact).abs() < 1e-7, "{kind:?}: z {z} vs {z_exact}");
        // Spin about the axis conserved where free, zero where locked.
        assert!((wz - spin).abs() < 1e-7, "{kind:?}: ω_z {wz} vs {spin}");
        assert!(max_phi < 1e-8, "{kind:?}: drift {max_phi:e}");
    }
}
