//! Conformal valleys (module docs of [`crate::model`], step 6): where the wheel and rail
//! profiles are conformal the lowest point of the gap is ill-defined, and the contact point
//! and curvature are blended towards the valley's centroid.

use super::search::{lateral_curvature, GapEval, WheelSetup};
use super::WheelsetContactModel;

/// The conformal-valley correction of one candidate (`WheelsetContactModel::conformal_blend`).
#[derive(Clone, Copy, Debug)]
pub(super) struct Blend {
    /// Weight `λ ∈ (0, 1]` of the valley centroid.
    pub(super) lambda: f64,
    /// Valley centroid `S_c` [m].
    pub(super) s_c: f64,
    /// Relative lateral curvature `B` at the minimum [1/m].
    pub(super) b_min: f64,
    /// Weighted mean of `B` over the valley `B_c` [1/m].
    pub(super) b_c: f64,
}

/// Depth floor τ0 of the valley window of a contact [m]: grid points whose gap lies within
/// `τ = min(|g|, max(τ0, κ|g|))` of a minimum of gap `g < 0` (and are connected to it below
/// that level) count as level with it (`WheelsetContactModel::conformal_blend`). Up to
/// `|g| = τ0` the window is the whole interpenetration region; it is constant from τ0 to
/// τ0/κ = 200 µm, which holds the Hertz approach of most wheel loads (≈ 80–100 µm at 55 kN on
/// the tread), and there the contact point is translation-exact: lowering the rail by d
/// changes every gap by d and nothing else, so a vertical rail motion does not move the
/// contact point; beyond, κ|g| lets a deep conformal contact spread over its valley (the
/// S1002/UIC60 1:20 flange-root valley tilts by ≈ 1.8 µm per µm of lateral shift,
/// tan 69° − tan 40°).
///
/// Why 50 µm (compared with 25 µm and 100 µm, docs/performance.md): a smaller floor lets a
/// wheel hop on the S1002/UIC60 1:20 curve exit of the Alfa Pendular-like trailer; a larger
/// one makes the contact point follow the rail's vertical motion over a wider range of
/// approaches, and the coupled thesis §3.5.2 Case 3 then leaves more windows unconverged. The
/// force steps across the conformal flange root and the tread → flange transition stay bounded
/// (tests/geometry.rs). Tread contacts keep the exact lowest point (σ < 2°) with any of the
/// three values.
const VALLEY_DEPTH: f64 = 5.0e-5;
/// Depth fraction κ of the valley window (see [`VALLEY_DEPTH`]).
const VALLEY_DEPTH_FRACTION: f64 = 0.25;
/// Angular spread σ of the contact normal over the valley window [rad] up to which the contact
/// point is the exact lowest point (λ = 0): 2°. Over a Hertzian valley the normal turns by
/// the rail curvature times the window width, e.g. 3.3 m⁻¹ (UIC60 R300) × 5 mm ≈ 1° on the
/// S1002/UIC60 treads.
const CONFORMAL_SPREAD_START: f64 = 0.035;
/// Angular spread σ from which the contact point is the valley centroid (λ = 1): 4°. A level
/// valley over which the normal turns by Δ has σ ≈ Δ/√12: 8.4° for the 29° of the
/// S1002/UIC60 1:20 flange root.
const CONFORMAL_SPREAD_FULL: f64 = 0.07;
/// Spacing of the centroid lattice [m]: 0.25 mm, 15–30 points across a conformal valley (a
/// finer lattice costs proportionally more and barely changes the force steps of the tests).
/// The lattice is fixed in `S` (independent of the search grid), so the sums stay continuous
/// in the pose at any spacing; the spacing only sets how finely the spline curvature (which
/// rings over ~0.5 mm at profile joints) is averaged.
const CENTROID_STEP: f64 = 2.5e-4;
/// Target spacing of the detection lattice [m]: every `max(1, round(2 mm / grid step))`-th
/// search-grid point (tabulated profile values), i.e. every second point at the default 1 mm
/// grid: a few points across a 4–5 mm conformal valley, half the cost of every point on the
/// wide S1002/UIC60 1:40 tread valleys (5–20 mm within 25 µm), and the same cost at any grid.
pub(super) const DETECT_STEP: f64 = 2e-3;
/// Reach `(d0, d1)` of the detection walk from the minimum [m]: full weight up to 5 mm, none
/// from 7 mm (a 4–5 mm conformal valley is covered from either end; the wide tread valleys are
/// cut, and a rigorous bound of the rail slope over ±7 mm usually proves λ = 0 without a walk).
const DETECT_REACH: (f64, f64) = (5e-3, 7e-3);
/// Weight of the minimum itself in the valley sums, relative to a lattice point at the full
/// depth τ (small: when the minimum jumps across a level valley the sums change by this much).
const SEED_WEIGHT: f64 = 0.05;

impl WheelsetContactModel {
    /// Walk the part of the valley of the minimum at `s_m` (gap `g_m < 0`) that lies below
    /// the cut level `g_m + tau`, outwards on the fixed lattice `S_k = s_lo + hl·k`,
    /// `k = 0..=k_max` (`eval(k) = (g(S_k), payload)`), calling `visit(S_k, u_k, payload)` with
    /// the weight `u_k = (g_m + tau − max_{[s_m, S_k]} g)/tau · taper(S_k) ∈ (0, 1]` of every
    /// point with `u_k > 0` (the walk stops at the first point at or above the cut, and with
    /// `reach = (d0, d1)` at the distance `d1` from `s_m`, the weights falling linearly to zero
    /// from `d0` to `d1`). The running
    /// maximum makes the weights beyond a barrier fall continuously to zero as the barrier
    /// rises to the cut level; the taper `1 − f·clamp((S − s_m)/(S_o − s_m), 0, 1)` towards the
    /// other candidate of the wheel (`partner = (S_o, f)`, `f` its load share) keeps the window
    /// from counting the partner's valley twice, and vanishes continuously when the partner
    /// folds away (`f → 0`).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub(super) fn valley_walk<T>(
        &self,
        s_m: f64,
        g_m: f64,
        tau: f64,
        partner: Option<(f64, f64)>,
        hl: f64,
        k_max: i64,
        reach: Option<(f64, f64)>,
        eval: impl Fn(i64) -> (f64, T),
        mut visit: impl FnMut(f64, f64, &T),
    ) {
        let level = g_m + tau;
        let kc = (s_m - self.s_lo) / hl;
        for (mut k, dir) in [(kc.floor() as i64 + 1, 1i64), (kc.ceil() as i64 - 1, -1)] {
            let mut m = g_m;
            while (0..=k_max).contains(&k) {
                let s = self.s_lo + hl * k as f64;
                // Distance taper: full weight up to `d0` from the minimum, none from `d1`.
                let near = match reach {
                    Some((d0, d1)) => {
                        let d = (s - s_m).abs();
                        if d >= d1 {
                            break;
                        }
                        ((d1 - d) / (d1 - d0)).min(1.0)
                    }
                    None => 1.0,
                };
                let (g, payload) = eval(k);
                m = m.max(g);
                let depth = level - m;
                if depth <= 0.0 {
                    break;
                }
                let taper = match partner {
                    Some((so, f)) if so != s_m => {
                        1.0 - f * ((s - s_m) / (so - s_m)).clamp(0.0, 1.0)
                    }
                    _ => 1.0,
                };
                visit(s, depth / tau * taper * near, &payload);
                k += dir;
            }
        }
    }

    /// Gap and rail slope at search-grid point `k` (the `g` and `rail_slope` of
    /// [`Self::gap_grid`], same expressions, without the derivatives).
    #[inline]
    pub(super) fn gap_slope_grid(&self, w: &WheelSetup, k: usize) -> (f64, f64) {
        let s = self.search.grid_s[k];
        let f = self.search.grid_f[k].f;
        let l = w.l0 + w.ls * s + w.lf * f;
        let v = w.v0 + w.vs * s + w.vf * f;
        let rho = w.sigma;
        let h = self.rail.eval(rho * (l - w.rail_off));
        (v - (h.f + w.rail_dv + w.tilt * l), rho * h.d1 + w.tilt)
    }

    /// Blend `λ ∈ [0, 1]` from the lowest-point contact (`λ = 0`) to the valley centroid
    /// (`λ = 1`) for the minimum at `s_m` (gap `g_m`), and the centroid data when `λ > 0`:
    /// `Some(Blend)` (see the module docs, step 6); `None` when `λ = 0`.
    ///
    /// Detection, on every `detect_stride`-th search-grid point (spacing ≈ `DETECT_STEP`,
    /// tabulated profile values, a few points): the weights `u_k` of [`Self::valley_walk`] with the window depth
    /// `τ = min(|g|, max(τ0, κ|g|))`, plus the minimum itself with its weight 1, and the rail
    /// slopes `m_k` there; the angular spread of the contact normal is estimated as
    /// `σ = sd_u(m) / (1 + mean_u(m)²)` (`dα = dm/(1 + m²)`). `λ` is the smoothstep of `σ` from
    /// `CONFORMAL_SPREAD_START` to `CONFORMAL_SPREAD_FULL`: zero for a Hertzian valley (narrow,
    /// or a wide tread valley with a nearly constant normal), one where the gap is level over
    /// a valley along which the normal turns (conformal circles, e.g. the S1002 flange root
    /// R13 in the UIC60 gauge corner R13).
    ///
    /// Centroid (only when `λ > 0`), on the lattice `s_lo + k·CENTROID_STEP`: `S_c = Σ u S
    /// / Σ u`, `B_c = Σ u B(S) / Σ u` (`B = ½(κ_w + κ_r)` unclamped), the minimum itself with
    /// weight `SEED_WEIGHT`. All weights are continuous in the pose, so are `σ`, `λ`, `S_c` and
    /// `B_c`, except through the seed and the start of the walks when the minimum jumps; it
    /// can only jump far across a valley that is level within τ, whose spread is large
    /// (`λ = 1`), and the centroid's seed weight is small.
    pub(super) fn conformal_blend(
        &self,
        w: &WheelSetup,
        s_m: f64,
        g_m: f64,
        e_m: &GapEval,
        partner: Option<(f64, f64)>,
    ) -> Option<Blend> {
        if !(g_m < 0.0) {
            return None;
        }
        let tau = (-g_m).min(VALLEY_DEPTH.max(VALLEY_DEPTH_FRACTION * -g_m));
        // Rigorous shortcut (same result, λ = 0): every detection point lies within
        // `DETECT_REACH.1` of `s_m`, so its rail slope lies in the slope bounds over the lateral
        // range of that S interval (wheel-tree root bounds of F, rail sparse table), and a
        // weighted standard deviation of values in [a, b] is at most (b − a)/2.
        {
            let [flo, fhi, _, _] = self.search.wheel_tree[1];
            let d = DETECT_REACH.1;
            let (m1, m2) = self.rail_slope_bounds(w, s_m - d, s_m + d, flo, fhi);
            let m_sq_min = if m1 <= 0.0 && m2 >= 0.0 {
                0.0
            } else {
                (m1 * m1).min(m2 * m2)
            };
            // The margin covers the rounding of the computed spread (≲ 1e-8 rad).
            if 0.5 * (m2 - m1) / (1.0 + m_sq_min) < CONFORMAL_SPREAD_START - 1e-7 {
                return None;
            }
        }
        let (mut su, mut sm, mut smm) = (0.0, 0.0, 0.0);
        let stride = self.detect_stride;
        self.valley_walk(
            s_m,
            g_m,
            tau,
            partner,
            self.grid_h * stride as f64,
            (self.grid_n / stride) as i64,
            Some(DETECT_REACH),
            |k| self.gap_slope_grid(w, k as usize * stride),
            |_, u, &m| {
                su += u;
                sm += u * m;
                smm += u * m * m;
            },
        );
        if su == 0.0 {
            // No detection point in the window: the minimum alone, no spread.
            return None;
        }
        let m0 = e_m.rail_slope;
        let (su, sm, smm) = (su + 1.0, sm + m0, smm + m0 * m0);
        let mean = sm / su;
        let var = (smm / su - mean * mean).max(0.0);
        let spread = var.sqrt() / (1.0 + mean * mean);
        let x =
            (spread - CONFORMAL_SPREAD_START) / (CONFORMAL_SPREAD_FULL - CONFORMAL_SPREAD_START);
        if !(x > 0.0) {
            return None;
        }
        let x = x.min(1.0);
        let lambda = x * x * (3.0 - 2.0 * x);
        let b0 = lateral_curvature(e_m);
        let (mut sw, mut sws, mut swb) = (SEED_WEIGHT, SEED_WEIGHT * s_m, SEED_WEIGHT * b0);
        let hl = CENTROID_STEP;
        self.valley_walk(
            s_m,
            g_m,
            tau,
            partner,
            hl,
            ((self.grid_h * self.grid_n as f64) / hl).floor() as i64,
            None,
            |k| {
                let e = self.gap(w, self.s_lo + hl * k as f64);
                (e.g, lateral_curvature(&e))
            },
            |s, u, &b| {
                sw += u;
                sws += u * s;
                swb += u * b;
            },
        );
        Some(Blend {
            lambda,
            s_c: sws / sw,
            b_min: b0,
            b_c: swb / sw,
        })
    }
}
