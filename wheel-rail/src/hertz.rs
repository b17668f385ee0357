//! Hertz normal contact with exact complete elliptic integrals, and Lankarani–Nikravesh
//! hysteresis damping.
//!
//! With relative curvatures `A` (rolling direction) and `B` (lateral), the contact ellipse has
//! semi-axes `a` (rolling) and `b` (lateral). Let `k = minor/major ≤ 1`, `e² = 1 − k²`, and
//! `K(e)`, `E(e)` the complete elliptic integrals. Hertz (Johnson, *Contact Mechanics*, eq. 4.39):
//!
//! - `max(A,B)/min(A,B) = [E(e)/k² − K(e)] / [K(e) − E(e)]` fixes `k` (solved by a secant
//!   iteration on `ln k`);
//! - `major·minor² = 3 N k E(e) / (2π E* (A+B))`, i.e. `minor³ = 3 N k E / (2π E* (A+B))`;
//! - `δ = p0·minor·K(e)/E*`, `p0 = 3N/(2π a b)`;
//!
//! with `E* = E / (2(1−ν²))` for two bodies of the same steel. The major axis lies along the
//! smaller curvature. Hence `N = K_H δ^1.5`, `a, b ∝ N^{1/3}`.
//! `K(e) = π / (2·AGM(1, k))`, and `E(e)` follows from the same AGM sequence (Legendre).

use std::f64::consts::PI;

/// Complete elliptic integrals `(K, E)` of modulus `e`, given the complementary modulus
/// `k = √(1−e²)` (`0 < k ≤ 1`), by the arithmetic–geometric mean.
///
/// `K = π/(2 M)`, `E = K·(1 − Σ 2^{n−1} c_n²)` with `c_0 = e`, `c_{n+1} = (a_n − b_n)/2`.
pub fn elliptic_ke(k: f64) -> (f64, f64) {
    let k = k.clamp(1e-300, 1.0);
    let mut a = 1.0f64;
    let mut b = k;
    let e2 = 1.0 - k * k;
    let mut sum = 0.5 * e2; // 2^{-1} c0^2
    let mut pow = 0.5f64;
    for _ in 0..40 {
        // Quadratic convergence: |a − b| goes from ~1e-8·a to the rounding level in one step.
        // (A tolerance below the unit roundoff, as 1e-16·a was, is missed when a and b end
        // one ulp apart: the loop then ran ~14 times instead of 5–6.)
        if (a - b).abs() <= 4.0 * f64::EPSILON * a {
            break;
        }
        let c = 0.5 * (a - b);
        let an = 0.5 * (a + b);
        b = (a * b).sqrt();
        a = an;
        pow *= 2.0;
        sum += pow * c * c;
    }
    let kk = PI / (2.0 * a);
    (kk, kk * (1.0 - sum))
}

/// Curvature ratio `max/min` produced by an ellipse with axis ratio `k` (minor/major).
fn ratio_of_k(k: f64) -> f64 {
    if k >= 1.0 - 1e-12 {
        return 1.0;
    }
    let (kk, ee) = elliptic_ke(k);
    (ee / (k * k) - kk) / (kk - ee)
}

/// Range of the tabulated inverse `ln k(ln ratio)`: curvature ratios 1 … e^9 (≈ 8100).
const TABLE_LN_RATIO_MAX: f64 = 9.0;
const TABLE_N: usize = 901;

/// Natural spline of `ln k` against `ln(ratio)`, built once from exact AGM evaluations (solved
/// by secant iterations); used as the starting guess of a final secant polish.
fn axis_ratio_table() -> &'static crate::spline::CubicSpline {
    static TABLE: std::sync::OnceLock<crate::spline::CubicSpline> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        let h = TABLE_LN_RATIO_MAX / (TABLE_N - 1) as f64;
        let xs: Vec<f64> = (0..TABLE_N).map(|i| h * i as f64).collect();
        let ys: Vec<f64> = xs
            .iter()
            .map(|&lr| {
                if lr == 0.0 {
                    0.0
                } else {
                    let r = lr.exp();
                    secant_ln_k(r, (1.0 / r).powf(2.0 / 3.0).ln(), 1e-14)
                }
            })
            .collect();
        match crate::spline::CubicSpline::new(xs, ys) {
            Some(s) => s,
            None => unreachable!("uniform table knots are increasing"),
        }
    })
}

/// Secant iteration on `ln ratio(k) − ln target` in `x = ln k`, from `x0`.
fn secant_ln_k(target: f64, x0: f64, tol: f64) -> f64 {
    let f = |x: f64| ratio_of_k(x.exp()).ln() - target.ln();
    let mut x0 = x0.min(-1e-14);
    let mut x1 = x0 * 0.999;
    let (mut f0, mut f1) = (f(x0), f(x1));
    for _ in 0..40 {
        if f1.abs() < tol || (f1 - f0).abs() < 1e-300 {
            break;
        }
        let x2 = (x1 - f1 * (x1 - x0) / (f1 - f0)).min(-1e-14);
        x0 = x1;
        f0 = f1;
        x1 = x2;
        f1 = f(x1);
    }
    x1
}

/// Axis ratio `k = minor/major` for the curvature ratio `target = large/small > 1`: from the
/// table of exact solutions (spline interpolation error < 1e-9 in ln k, checked by a unit
/// test) for ratios up to e^9, else by secant iteration from Greenwood's estimate.
fn solve_axis_ratio(target: f64, small_over_large: f64) -> f64 {
    let lr = target.ln();
    if lr < TABLE_LN_RATIO_MAX {
        axis_ratio_table().eval(lr).f.min(0.0).exp()
    } else {
        secant_ln_k(target, small_over_large.powf(2.0 / 3.0).ln(), 1e-12).exp()
    }
}

/// The shape of a Hertz contact: everything that does not depend on the load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzShape {
    /// Rolling-direction semi-axis at unit load, `a = a1·N^{1/3}` [m·N^{-1/3}].
    pub a1: f64,
    /// Lateral semi-axis at unit load [m·N^{-1/3}].
    pub b1: f64,
    /// Hertz stiffness `K_H` in `N = K_H δ^{1.5}` [N/m^{1.5}].
    pub k_hertz: f64,
    /// Axis ratio minor/major `k`.
    pub k: f64,
    /// Relative curvatures `(A, B)` [1/m] and combined modulus `E*` [Pa] the shape was solved
    /// for (kept for [`Self::theta`] and [`Self::mnr`], which the force path does not need).
    curv: [f64; 2],
    e_star: f64,
    /// Normal approach at unit load `δ1` [m·N^{-2/3}].
    delta1: f64,
}

/// A Hertz solution at a given load.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HertzSolution {
    /// Rolling-direction semi-axis `a` [m].
    pub a: f64,
    /// Lateral semi-axis `b` [m].
    pub b: f64,
    /// Normal approach δ [m].
    pub delta: f64,
    /// Maximum pressure p0 [Pa].
    pub p0: f64,
}

/// Combined modulus `E* = E/(2(1−ν²))` of two identical elastic bodies [Pa].
pub fn combined_modulus(youngs: f64, poisson: f64) -> f64 {
    youngs / (2.0 * (1.0 - poisson * poisson))
}

impl HertzShape {
    /// Solve the Hertz shape for relative curvatures `A` (rolling) and `B` (lateral) [1/m], both
    /// > 0, and combined modulus `E*` [Pa].
    pub fn new(curv_a: f64, curv_b: f64, e_star: f64) -> Self {
        let (small, large) = if curv_a <= curv_b {
            (curv_a, curv_b)
        } else {
            (curv_b, curv_a)
        };
        let target = (large / small).max(1.0);
        let k = if target <= 1.0 + 1e-12 {
            1.0
        } else {
            solve_axis_ratio(target, small / large)
        };
        let (kk, ee) = elliptic_ke(k);
        let sum = curv_a + curv_b;
        // Unit load N = 1.
        let minor = (3.0 * k * ee / (2.0 * PI * e_star * sum)).cbrt();
        let major = minor / k;
        let p0 = 3.0 / (2.0 * PI * minor * major);
        let delta1 = p0 * minor * kk / e_star;
        let (a1, b1) = if curv_a >= curv_b {
            (minor, major)
        } else {
            (major, minor)
        };
        HertzShape {
            a1,
            b1,
            k_hertz: 1.0 / crate::pow_1_5(delta1),
            k,
            curv: [curv_a, curv_b],
            e_star,
            delta1,
        }
    }

    /// Angle θ with `cos θ = |B−A|/(A+B)` [rad] (the argument of the classical Hertz tables).
    pub fn theta(&self) -> f64 {
        let [curv_a, curv_b] = self.curv;
        ((curv_b - curv_a).abs() / (curv_a + curv_b))
            .min(1.0)
            .acos()
    }

    /// Hertz coefficients `[m, n, r]` of `a,b = (m,n)[3N/(4E*(A+B))]^{1/3}` (m ≥ n, m along
    /// the smaller curvature) and `δ = r[9N²(A+B)/(16E*²)]^{1/3}` (Johnson, *Contact Mechanics*,
    /// §4.2).
    pub fn mnr(&self) -> [f64; 3] {
        let sum = self.curv[0] + self.curv[1];
        let e_star = self.e_star;
        let c_ab = (3.0 / (4.0 * e_star * sum)).cbrt();
        let c_d = (9.0 * sum / (16.0 * e_star * e_star)).cbrt();
        let (major, minor) = (self.a1.max(self.b1), self.a1.min(self.b1));
        [major / c_ab, minor / c_ab, self.delta1 / c_d]
    }

    /// Solution for a given normal force `N` [N] (> 0).
    pub fn at_load(&self, n: f64) -> HertzSolution {
        let c = n.max(0.0).cbrt();
        let (a, b) = (self.a1 * c, self.b1 * c);
        let delta = (n.max(0.0) / self.k_hertz).powf(2.0 / 3.0);
        let p0 = if a * b > 0.0 {
            1.5 * n / (PI * a * b)
        } else {
            0.0
        };
        HertzSolution { a, b, delta, p0 }
    }

    /// Elastic normal force at normal approach δ [m]: `K_H δ^{1.5}` (0 for δ ≤ 0).
    pub fn force(&self, delta: f64) -> f64 {
        if delta <= 0.0 {
            0.0
        } else {
            self.k_hertz * delta * delta.sqrt()
        }
    }
}

/// Lankarani–Nikravesh hysteresis damping (Lankarani & Nikravesh, J. Mech. Des. 112, 1990):
/// `N = K δ^{1.5} [1 + 3(1−e²) δ̇ / (4 v_ref)]`, clamped at `N ≥ 0`.
///
/// The impact velocity δ̇⁻ of the original model is undefined in persistent rolling contact, so
/// a fixed reference velocity `v_ref` replaces it: the damping coefficient is then the constant
/// `χ = 3K(1−e²)/(4 v_ref)`, i.e. a hysteresis factor that does not depend on history.
pub fn lankarani_nikravesh(elastic: f64, delta_dot: f64, restitution: f64, v_ref: f64) -> f64 {
    let factor = 1.0 + 3.0 * (1.0 - restitution * restitution) * delta_dot / (4.0 * v_ref);
    (elastic * factor).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_ratio_table_matches_direct_solution() {
        // Off the table nodes, the tabulated ln k must equal the direct secant solution to
        // 1e-9 (the claim in `solve_axis_ratio`).
        for i in 0..400 {
            let lr = 0.0113 + i as f64 * 0.0224;
            let r = f64::exp(lr);
            let direct = secant_ln_k(r, (1.0 / r).powf(2.0 / 3.0).ln(), 1e-14);
            let tab = axis_ratio_table().eval(lr).f;
            assert!(
                (direct - tab).abs() < 1e-9,
                "ln ratio {lr}: {direct} vs {tab}"
            );
        }
    }

    #[test]
    fn elliptic_integrals_at_known_points() {
        // K(0) = E(0) = π/2 exactly; K(e=sin 45°) = 1.854074677301372, E = 1.350643881047675
        // (Abramowitz & Stegun Table 17.1, 15+ digits), AGM converges quadratically to 1e-15.
        let (k0, e0) = elliptic_ke(1.0);
        assert!((k0 - PI / 2.0).abs() < 1e-15 && (e0 - PI / 2.0).abs() < 1e-15);
        let (k, e) = elliptic_ke(0.5f64.sqrt());
        assert!((k - 1.854074677301372).abs() < 1e-13);
        assert!((e - 1.350643881047675).abs() < 1e-13);
    }
}
