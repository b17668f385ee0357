//! Hertz and creep-force validation against CONTACT (E. Vollebregt) reference data.
mod common;

use wheel_rail::*;

/// The CONTACT `tractcurv` case: A = 8.0e-4 /mm, B = 2.814e-4 /mm, N = 106.7 kN, G = 82 GPa,
/// ν = 0.28.
const G: f64 = 82e9;
const NU: f64 = 0.28;
const FN: f64 = 106_700.0;

fn tractcurv_shape() -> (HertzShape, HertzSolution) {
    let e = 2.0 * G * (1.0 + NU);
    let hs = HertzShape::new(0.8, 0.2814, combined_modulus(e, NU));
    let sol = hs.at_load(FN);
    (hs, sol)
}

fn mech(sol: &HertzSolution, mu: f64) -> PatchMechanics {
    PatchMechanics {
        a: sol.a,
        b: sol.b,
        shear_modulus: G,
        kalker: KalkerCoefficients::new(sol.a, sol.b, NU),
        normal_force: FN,
        friction: mu,
        speed: 10.0,
    }
}

#[test]
fn hertz_matches_contact_test_vector() {
    let (hs, s) = tractcurv_shape();
    // CONTACT prints B = 0.2814E-03 (4 digits, ±5e-8 /mm → ±1.8e-4 relative), which moves a/b
    // by ≤ 1.2e-4 relative; the printed a/b = 0.5000 has ±5e-5. Allow 3e-4.
    assert!((s.a / s.b - 0.5).abs() < 3e-4, "a/b = {}", s.a / s.b);
    // √(ab) printed 8.915 mm (±5e-4 mm); plus the B rounding (1/3 power: 6e-5 rel → 5e-4 mm).
    let c = (s.a * s.b).sqrt() * 1e3;
    assert!((c - 8.915).abs() < 1e-3, "sqrt(ab) = {c} mm");
    // Semi-axes AA, BB printed 6.304 / 12.61 mm.
    assert!((s.a * 1e3 - 6.304).abs() < 1e-3 && (s.b * 1e3 - 12.61).abs() < 6e-3);
    // Approach printed 7.651E-02 mm (±5e-6 mm) plus the B rounding (2/3 power of the curvature
    // sum → ≤ 3e-5 relative → 2.3e-6 mm): allow 1e-5 mm.
    let d = s.delta * 1e3;
    assert!((d - 0.07651).abs() < 1e-5, "delta = {d} mm");
    // PMAX 640.7 MPa is the maximum of CONTACT's discretised pressure on a 48×44 grid (element
    // centres do not hit the ellipse centre exactly, and the discrete solution smooths the
    // peak); the analytic Hertz p0 is 641.05 MPa. Allow 0.1 %.
    let p0 = s.p0 / 1e6;
    assert!((p0 - 640.7).abs() / 640.7 < 1e-3, "p0 = {p0} MPa");
    // N = K_H δ^1.5 round trip (exact up to rounding).
    assert!((hs.force(s.delta) - FN).abs() / FN < 1e-12);
    eprintln!(
        "Hertz: a/b = {:.6}, sqrt(ab) = {:.5} mm, delta = {:.6} mm, p0 = {:.2} MPa",
        s.a / s.b,
        c,
        d,
        p0
    );
}

#[test]
fn hertz_m_n_r_table() {
    // Classical Hertz coefficients printed to 3 decimals in the contact README. Our values come
    // from exact elliptic integrals; allow one unit in the last printed place (±1e-3 absolute),
    // the 10° entry of m (6.612 vs 6.6115 exact) being the largest rounding difference.
    let table = [
        (10.0, 6.612, 0.311, 0.428),
        (20.0, 3.816, 0.412, 0.604),
        (30.0, 2.731, 0.493, 0.726),
        (40.0, 2.136, 0.567, 0.818),
        (50.0, 1.754, 0.641, 0.887),
        (60.0, 1.486, 0.717, 0.938),
        (70.0, 1.285, 0.800, 0.973),
        (80.0, 1.128, 0.893, 0.993),
        (90.0, 1.0, 1.0, 1.0),
    ];
    for (th, m, n, r) in table {
        let c = f64::to_radians(th).cos();
        for (a, b) in [(1.0 - c, 1.0 + c), (1.0 + c, 1.0 - c)] {
            let hs = HertzShape::new(a * 0.3, b * 0.3, 1.1e11);
            let [mm, nn, rr] = hs.mnr();
            assert!((mm - m).abs() <= 1e-3, "θ = {th}: m = {mm} vs {m}");
            assert!((nn - n).abs() <= 1e-3, "θ = {th}: n = {nn} vs {n}");
            assert!((rr - r).abs() <= 1e-3, "θ = {th}: r = {rr} vs {r}");
            assert!((hs.theta().to_degrees() - th).abs() < 1e-9);
        }
    }
}

#[test]
fn kalker_linear_slope_is_exact_for_every_model() {
    let (_, s) = tractcurv_shape();
    let p = mech(&s, 0.33);
    let k = p.kalker;
    let ab = s.a * s.b;
    // Independent expectation from the formula and the coefficients.
    // Tiny creepages: SHE deviates at first order in β = F/(μN) (−β/3 relative), Polach at
    // second order in ε; at 1e-10 both are below 3e-8 relative.
    let xi = 1e-10;
    let eta = 1e-10;
    let phi = 1e-10; // 1/m
    let fx = -G * ab * k.c11 * xi;
    let fy = -G * ab * k.c22 * eta;
    let fy_spin = -G * ab.powf(1.5) * k.c23 * phi;
    let lin = kalker_linear(
        &p,
        &Creepage {
            longitudinal: xi,
            lateral: 0.0,
            spin: 0.0,
        },
    );
    assert!((lin.fx - fx).abs() <= 1e-14 * fx.abs());
    let models = [
        CreepModel::KalkerLinear,
        CreepModel::ShenHedrickElkins,
        CreepModel::Polach1999,
        CreepModel::Polach2005 {
            reduction_adhesion: 1.0,
            reduction_slip: 1.0,
            friction_limit_ratio: 1.0,
            friction_decay_s_per_m: 0.0,
        },
    ];
    for m in &models {
        let f = creep_forces(
            m,
            &p,
            &Creepage {
                longitudinal: xi,
                lateral: 0.0,
                spin: 0.0,
            },
        );
        assert!(
            (f.fx - fx).abs() <= 1e-7 * fx.abs(),
            "{m:?}: fx {} vs {fx}",
            f.fx
        );
        let f = creep_forces(
            m,
            &p,
            &Creepage {
                longitudinal: 0.0,
                lateral: eta,
                spin: 0.0,
            },
        );
        assert!(
            (f.fy - fy).abs() <= 1e-7 * fy.abs(),
            "{m:?}: fy {} vs {fy}",
            f.fy
        );
    }
    for m in &models[..3] {
        let f = creep_forces(
            m,
            &p,
            &Creepage {
                longitudinal: 0.0,
                lateral: 0.0,
                spin: phi,
            },
        );
        // Polach's spin term reproduces Kalker's C23 slope exactly in the limit (module docs).
        assert!(
            (f.fy - fy_spin).abs() <= 1e-6 * fy_spin.abs(),
            "{m:?}: spin fy {} vs {fy_spin}",
            f.fy
        );
    }
    // CONTACT's exact theory at ξ = 1e-5 gives Fx = −247.0 N; Kalker's table values are
    // rounded to 3 digits and CONTACT discretises the patch (48×44): expect agreement within
    // 3 %.
    let f = kalker_linear(
        &p,
        &Creepage {
            longitudinal: 1e-5,
            lateral: 0.0,
            spin: 0.0,
        },
    );
    let refs = common::parse_tractcurv();
    let r0 = refs[0];
    assert!((r0.cksi - 1e-5).abs() < 1e-12);
    let rel = (f.fx - r0.fx) / r0.fx;
    eprintln!(
        "Kalker linear at xi = 1e-5: {:.1} N vs CONTACT {:.1} N ({:+.2} %)",
        f.fx,
        r0.fx,
        rel * 100.0
    );
    assert!(rel.abs() < 0.03);
}

/// Max |F − F_ref| / (μ N) over a CONTACT series.
fn max_diff(model: &CreepModel, series: usize, mu: f64) -> f64 {
    let (_, s) = tractcurv_shape();
    let p = mech(&s, mu);
    let refs = common::parse_tractcurv();
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for r in refs.iter().filter(|r| r.series == series) {
        assert!((r.fn_ - FN).abs() < 1.0);
        let f = creep_forces(
            model,
            &p,
            &Creepage {
                longitudinal: r.cksi,
                lateral: 0.0,
                spin: 0.0,
            },
        );
        worst = worst.max(((f.fx - r.fx) / (0.33 * FN)).abs());
        count += 1;
    }
    assert_eq!(count, 30, "30 cases per series in tractcurv.ref_out");
    worst
}

#[test]
fn creep_curves_against_contact_exact_theory() {
    // Series 1: Coulomb friction μ = 0.33, exact Kalker theory. The nonlinear approximations
    // are known to deviate from it around the saturation knee; the bounds are the observed
    // differences rounded up by ~15 % (they are not tuned per point): SHE 3.8 %, Polach 6.1 %.
    let she = max_diff(&CreepModel::ShenHedrickElkins, 0, 0.33);
    let p99 = max_diff(&CreepModel::Polach1999, 0, 0.33);
    // Series 2: extended CONTACT with falling friction μ = 0.14 + 0.19 exp(−w/1.25 m/s) and an
    // interfacial layer. Polach 2005 with μ0 = 0.33 and A = 0.14/0.33 from the CONTACT input;
    // k_A, k_S and B are empirical (Polach identifies them from measurements): identified here
    // on a 0.02/0.1 grid against this curve (k_A = k_S = 0.28, B = 0.6 s/m), so the bound
    // checks that the implementation can represent it; Polach's published dry set
    // (k_A = 1, k_S = 0.4, B from CONTACT) is reported for information only.
    let p05 = max_diff(
        &CreepModel::Polach2005 {
            reduction_adhesion: 0.28,
            reduction_slip: 0.28,
            friction_limit_ratio: 0.14 / 0.33,
            friction_decay_s_per_m: 0.6,
        },
        1,
        0.33,
    );
    let p05_dry = max_diff(
        &CreepModel::Polach2005 {
            reduction_adhesion: 1.0,
            reduction_slip: 0.4,
            friction_limit_ratio: 0.14 / 0.33,
            friction_decay_s_per_m: 0.8,
        },
        1,
        0.33,
    );
    eprintln!(
        "max |F - F_CONTACT|/(mu N): SHE {:.2} %, Polach 1999 {:.2} %, Polach 2005 (identified) {:.2} %, Polach 2005 (dry set) {:.2} %",
        she * 100.0,
        p99 * 100.0,
        p05 * 100.0,
        p05_dry * 100.0
    );
    assert!(she < 0.045, "SHE differs by {she}");
    assert!(p99 < 0.07, "Polach 1999 differs by {p99}");
    assert!(p05 < 0.025, "Polach 2005 differs by {p05}");
    // Saturation: at ξ = 0.25 the Coulomb models must sit at μN within 0.1 % (CONTACT 35210 N
    // vs μN = 35211 N).
    let (_, s) = tractcurv_shape();
    let p = mech(&s, 0.33);
    for m in [CreepModel::ShenHedrickElkins, CreepModel::Polach1999] {
        let f = creep_forces(
            &m,
            &p,
            &Creepage {
                longitudinal: 0.25,
                lateral: 0.0,
                spin: 0.0,
            },
        );
        assert!((f.fx.abs() - 0.33 * FN).abs() < 1e-3 * 0.33 * FN);
    }
}

/// Regression: Polach's spin term with *combined* lateral and spin creepage must also reduce
/// to Kalker's linear law at small creepage. Its shape factor is `δ = (ε_M² − 1)/(ε_M² + 1)`
/// (Polach 1999), a function of ε_M only; a δ built from η and φa stayed at 0 for η = φa, so
/// `K_M → −1/3` instead of `−(2/3)ε_M` and the spin force was ∝ μQ φ/s_C: orders of magnitude
/// too large at small creepage, and growing with μ. On the benchmark vehicle this drove hunting
/// limit cycles at 20–40 m/s that got worse with higher friction.
///
/// Creepages 1e-10 (ε, ε_M ~ 1e-5): Polach deviates from linear at second order in ε, so the
/// 1e-6 relative tolerance (as for the pure cases above) is loose by orders of magnitude.
#[test]
fn polach_combined_lateral_and_spin_is_linear_at_small_creepage() {
    let (_, s) = tractcurv_shape();
    let eta = 1e-10;
    for mu in [0.1, 0.33, 1.0] {
        let p = mech(&s, mu);
        for phi in [eta / s.a, -eta / s.a, 0.3 * eta / s.a] {
            let c = Creepage {
                longitudinal: 0.0,
                lateral: eta,
                spin: phi,
            };
            let k = p.kalker;
            let ab = s.a * s.b;
            let fy = -G * ab * k.c22 * eta - G * ab.powf(1.5) * k.c23 * phi;
            for m in [
                CreepModel::Polach1999,
                CreepModel::Polach2005 {
                    reduction_adhesion: 1.0,
                    reduction_slip: 1.0,
                    friction_limit_ratio: 1.0,
                    friction_decay_s_per_m: 0.0,
                },
            ] {
                let f = creep_forces(&m, &p, &c);
                assert!(
                    (f.fy - fy).abs() <= 1e-6 * fy.abs(),
                    "{m:?} μ = {mu}, φ = {phi}: fy {} vs Kalker {fy}",
                    f.fy
                );
            }
        }
    }
}
