//! [`RailGeometry`] for the Table A.1 database, with the section search of the wheel-rail
//! contact.

use crate::rail::{RailFrame, RailGeometry};
use crate::TrackGeometry;
use nalgebra::Vector3;

/// Most iterations of the section search before it falls back to [`TrackGeometry::project`].
const MAX_ITER: usize = 12;

/// Residual `|g|` at which the section search stops \[m\] (plus the rounding of `p − P`).
///
/// An error δs in the section moves its plane along the rail and turns its axes by `κ·δs`
/// (κ ≲ 5e-3 1/m, the curvature of the irregular rail); a wheel point ≈ 0.5 m away then
/// sees a gap error ≈ 0.5·κ·δs = 2.5e-12 m at δs = 1e-9 m, i.e. 3e-8 of a 0.08 mm Hertz
/// approach, far below a vehicle integrator's 1e-6 m tolerance.
const SECTION_TOL: f64 = 1e-9;

impl RailGeometry for TrackGeometry {
    fn length(&self) -> f64 {
        TrackGeometry::length(self)
    }

    fn rail_spacing(&self) -> f64 {
        TrackGeometry::rail_spacing(self)
    }

    fn rail_frame(&self, rail: u32, s: f64) -> RailFrame {
        TrackGeometry::rail_frame(self, rail, s)
    }

    fn centreline_frame(&self, s: f64) -> RailFrame {
        TrackGeometry::centreline_frame(self, s)
    }

    /// The root of `g(s) = (p − P(s))·t(s)` (`P`, `t` the rail reference point and unit
    /// tangent, with the irregularities), by secant iteration on the rail frames alone, from
    /// `s_hint`.
    ///
    /// `g' = −|P'| + (p − P)·t'`, within a few per mille of −1 for a point near the rail (rail
    /// stretch `|P'| = 1 ± e·κ`, and `|p − P| ≲ 0.5 m` times the rail curvature): the first step
    /// uses −1, later steps the secant slope (kept within [−2, −0.5]). It stops when
    /// `|g| ≤ SECTION_TOL` and returns the frame evaluated there (one frame evaluation per
    /// iteration, none extra at the end). If it has not converged after `MAX_ITER` iterations
    /// it falls back to [`TrackGeometry::project`] + [`TrackGeometry::rail_frame`].
    fn section_near(&self, rail: u32, p: &Vector3<f64>, s_hint: f64) -> RailFrame {
        let tol = SECTION_TOL + 4.0 * f64::EPSILON * p.amax();
        let mut s = if s_hint.is_finite() { s_hint } else { 0.0 };
        let mut prev: Option<(f64, f64)> = None;
        for _ in 0..MAX_ITER {
            let f = self.rail_frame(rail, s);
            let g = (p - f.position).dot(&f.t);
            if g.abs() <= tol {
                return f;
            }
            let mut slope = -1.0;
            if let Some((sp, gp)) = prev {
                let ds = s - sp;
                if ds != 0.0 {
                    let sl = (g - gp) / ds;
                    if (-2.0..=-0.5).contains(&sl) {
                        slope = sl;
                    }
                }
            }
            prev = Some((s, g));
            s -= g / slope;
            if !s.is_finite() {
                break;
            }
        }
        let pr = self.project(rail, p, s_hint);
        self.rail_frame(rail, pr.s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn section_matches_the_projection() {
        // A curved, canted track (R 300 m after a clothoid) and points 0.46 m above and 0.1 m
        // beside the rails, from hints 20 mm off: the section must be the one found by
        // `TrackGeometry::project` (to 1e-12) to 2e-9 m in s (the search stops at
        // |g| ≤ 1e-9 m with a slope |g'| ≥ 0.99), with the same frame to that. The points keep
        // > 1 m from the element joints: where a cant ramp ends the rail tangent has a kink
        // (≈ 1.7 mrad here), g(s) jumps by |p − P|·Δθ ≈ 0.5 mm there and the section is only
        // defined to that.
        let layout: crate::LayoutConfig = toml::from_str(
            r#"
            rail_spacing_m = 1.5
            elements = [
              { type = "straight", length_m = 50.0 },
              { type = "clothoid", length_m = 60.0, curvature_end_per_m = 0.00333, cant_end_m = -0.1 },
              { type = "circular", length_m = 100.0, curvature_per_m = 0.00333, cant_m = -0.1 },
            ]
            "#,
        )
        .expect("layout");
        let tg = TrackGeometry::from_layout(&layout).expect("track");
        for rail in 0..2u32 {
            for i in 0..40 {
                let s0 = 21.3 + 4.5 * i as f64;
                let f = tg.rail_frame(rail, s0);
                let p = f.position + f.b * 0.46 + f.n * 0.1;
                let sec = tg.section_near(rail, &p, s0 + 0.02);
                let pr = tg.project(rail, &p, s0 + 0.02);
                assert!(
                    (sec.s - pr.s).abs() < 2e-9,
                    "rail {rail} s {s0}: {} vs {}",
                    sec.s,
                    pr.s
                );
                assert!((p - sec.position).dot(&sec.t).abs() <= 1e-9 + 1e-12);
                let g = tg.rail_frame(rail, pr.s);
                assert!((sec.position - g.position).norm() < 3e-9);
                assert!((sec.t - g.t).norm() < 1e-10 && (sec.b - g.b).norm() < 1e-10);
            }
        }
    }
}
