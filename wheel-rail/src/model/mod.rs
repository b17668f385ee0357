//! The wheelset contact model: online contact search on the real profiles, Hertz normal force
//! with hysteresis damping, creepages with spin, and creep forces.
//!
//! # Geometry
//! Wheelset body axes: x forward, y to the left, z up; `rotation` maps body to global. The
//! tread datum of the left wheel (side 0) lies at body `y = +e`, the right one (side 1) at
//! `y = −e`, with `e = flange_back/2 + datum_from_flange_back` (S1002: 1.360/2 + 0.070 = 0.750 m).
//! Wheel id = `2·wheelset + side`; side 0 runs on rail 0 (left), side 1 on rail 1.
//!
//! Each rail's cross-section comes from a [`RailGeometry`] (the `track-geometry` crate, or
//! [`StraightTrack`]): a reference point at top-of-rail height with axes `t, n, b` (n to the
//! left, b up). The rail profile (inclination applied) is placed in that section so that its
//! gauge point (14 mm below the top) lies at `gauge/2` from the middle between the two rail
//! reference points, and its top at the reference height. A [`coupling::RailDeformation`]
//! shifts the section by the rail displacement (`n`, `b` components) and tilts it by the
//! rotation about `t` (first order).
//!
//! # Contact search (per wheel)
//! 1. For the wheel circle at profile coordinate `S`, the point closest to the rail (lowest
//!    along the rail's `b`) is `p(S) = c_datum + σ S e_y − (r0 + F(S)) w`, with `e_y` the axle
//!    and `w` the unit projection of `b` normal to the axle (exact for any yaw and roll).
//! 2. Projected into the rail section, `p(S)` gives lateral `ℓ(S)` and height `v(S)`; the
//!    vertical gap is `g(S) = v(S) − h_rail(ℓ(S))`.
//! 3. `g` and its exact derivative are sampled on a lateral grid over the part of the wheel
//!    profile above the rail head (step
//!    `search.grid_step`, default 1 mm); every sign change of `g'` from − to + brackets a local
//!    minimum (ends included when `g` rises inward). The scan is *bounded*: a binary tree over
//!    the grid intervals holds exact bounds of `F` and `F'` (per cubic piece: end values, slope
//!    roots, vertex), a sparse table exact bounds of the rail slope over 0.5 mm blocks, and
//!    interval arithmetic on `g' = (vs + vf F') − (ρh'(y) + tilt)(ls + lf F')` over a node
//!    proves the sign of `g'` at all its grid points (margin 1e-9), so that only the points of
//!    undecided nodes are evaluated. It finds exactly the brackets of the exhaustive scan
//!    ([`WheelsetContactModel::wheel_geometry_exhaustive`], the reference kept for tests and
//!    benchmarks), so the results are bit-identical (tests/search.rs), for any yaw, roll, rail
//!    offset and tilt. The wheel profile values at the grid points are tabulated.
//! 4. Each bracketed minimum is refined by a safeguarded Newton iteration on `g'(S) = 0`
//!    inside its bracket (exact spline derivatives), from the bracket's midpoint, to within
//!    ~1e-9 m of the root (`NEWTON_TOL`). The lowest is the
//!    primary contact; the lowest other minimum at least `search.min_separation` away is the
//!    second candidate (tread + flange two-point contact).
//! 5. Slot: with two candidates the one nearer the flange is the flange patch; a single one is
//!    a flange patch when `S < flange_zone_start` (default −26 mm, the S1002 B/C section joint).
//! 6. Conformal valleys. Where the wheel and rail profiles are conformal (the S1002 flange root,
//!    circle R13 of section D, in the UIC60 gauge corner R13: `B = ½(κ_w + κ_r) ≈ 0`), `g(S)` is
//!    level within µm over a valley 3–5 mm wide along which the contact angle turns by 25–30°,
//!    and its lowest point — hence γ, the normal, the penetration `−g cos γ` and the Hertz
//!    curvatures — jumps across the valley under a µm change of the pose (the force by up to
//!    ~300 kN). For every candidate with interference, the search-grid points (≈ 2 mm apart,
//!    within 7 mm) whose gap is within `τ = min(|g|, max(50 µm, |g|/4))` of the minimum
//!    and connected to it below that level give the angular spread σ of the rail normal over
//!    the valley; the contact point is moved from the minimum `S_m` to
//!    `S* = S_m + λ (S_c − S_m)` and `B` to `(1 − λ) B̃(S*) + λ B_c`, with `S_c`, `B_c` the
//!    weighted centroid and mean curvature of the valley (weights: depth below the cut level)
//!    and `λ` rising smoothly from 0 at σ = 2° to 1 at σ = 4°; `B̃(S*)` is the point curvature
//!    at `S*` limited to the range between `B(S_m)` and `B_c`. The gap stays the minimum's.
//!    All weights are continuous in the pose, so the force field is too. A Hertzian valley
//!    (narrow, or a wide tread valley whose normal barely turns) has σ < 2° and keeps the
//!    lowest point bit for bit; a rigorous bound of the rail slope over the reach of the
//!    detection usually proves that without evaluating a single grid point.
//!
//! At the minimum the wheel and rail slopes are equal; the contact angle γ is the rail slope
//! angle (positive when the normal leans towards the track centre, i.e. ~70° on the flange).
//! The normal penetration is `δ = −g·cos γ` (vertical interference of locally plane surfaces).
//! Curvatures for Hertz: `A = cos γ/(2 r)` (rolling direction; straight rail), `B = ½(κ_w + κ_r)`
//! from the profile curvatures in the section (convex positive, concave negative), both bounded
//! below by `MIN_CURVATURE_RATIO` times the other (near-conformal contact is outside Hertz).

mod conformal;
mod patch;
mod query;
mod result;
mod search;

pub use patch::MIN_CURVATURE_RATIO;
pub use query::{ContactQuery, SectionHint, WheelsetState};
pub use result::{ContactGeometry, PatchResult, WheelGeometry, WheelsetContactResult};

use crate::creep::{CreepModel, KalkerTable};
use crate::error::ContactError;
use crate::profile::{RailProfile, WheelProfile};
use conformal::DETECT_STEP;
use nalgebra::Vector3;
use search::SearchTables;
use track_geometry::RailGeometry;

/// Numerical and physical parameters of [`WheelsetContactModel`] (see
/// [`crate::ContactModelConfig`] for units, defaults and sources).
#[derive(Clone, Debug, PartialEq)]
pub struct ContactParams {
    /// Nominal rolling radius r0 at the tread datum [m].
    pub nominal_radius: f64,
    /// Lateral distance from the wheelset centre to each tread datum [m].
    pub datum_half_distance: f64,
    /// Track gauge [m].
    pub gauge: f64,
    /// Wheel profile coordinate below which a single contact is a flange contact [m].
    pub flange_zone_start: f64,
    /// Young's modulus [Pa].
    pub youngs_modulus: f64,
    /// Poisson ratio.
    pub poisson_ratio: f64,
    /// Friction coefficient (Polach 2005: maximum μ0).
    pub friction: f64,
    /// Creep law.
    pub creep: CreepModel,
    /// Lankarani–Nikravesh `(restitution, reference velocity [m/s])`, or `None` for no damping.
    pub damping: Option<(f64, f64)>,
    /// Lateral search grid step on the wheel profile [m].
    pub grid_step: f64,
    /// Minimum lateral separation of two contact points on one wheel [m].
    pub min_separation: f64,
    /// Rolling speed below which creepages are normalised by this speed instead [m/s].
    pub min_rolling_speed: f64,
    /// Normal penetration beyond which evaluation fails (derailment / blow-up) [m].
    pub max_penetration: f64,
}

/// The wheelset contact model: profiles plus parameters.
#[derive(Clone, Debug)]
pub struct WheelsetContactModel {
    /// Wheel profile (both wheels, mirrored for the right one).
    pub wheel: WheelProfile,
    /// Rail profile as laid (both rails, mirrored for the right one).
    pub rail: RailProfile,
    /// Parameters. The search grid (`grid_step`) and the Poisson ratio are baked into the
    /// precomputed search and Kalker tables by [`Self::new`]: to change them, build a new model.
    pub params: ContactParams,
    /// Kalker's table at `params.poisson_ratio`.
    kalker: KalkerTable,
    /// Search range on the wheel profile and the grid count.
    s_lo: f64,
    grid_n: usize,
    grid_h: f64,
    /// Stride of the conformal-valley detection lattice in grid intervals (`DETECT_STEP`).
    detect_stride: usize,
    /// Precomputed search data (profile-only, never changed after construction).
    search: SearchTables,
}

impl WheelsetContactModel {
    /// Build a model from profiles and parameters (checks the parameter ranges).
    pub fn new(
        wheel: WheelProfile,
        rail: RailProfile,
        params: ContactParams,
    ) -> Result<Self, ContactError> {
        let bad = |field: &str, v: f64, e: &str| ContactError::InvalidParameter {
            field: field.to_string(),
            value: v.to_string(),
            expected: e.to_string(),
        };
        let p = &params;
        if !(p.nominal_radius > 0.1 && p.nominal_radius < 2.0) {
            return Err(bad(
                "wheel.nominal_radius_m",
                p.nominal_radius,
                "0.1 < r0 < 2 m",
            ));
        }
        if !(p.gauge > 0.5 && p.gauge < 2.0) {
            return Err(bad("rail.gauge_m", p.gauge, "0.5 < gauge < 2 m"));
        }
        if !(p.datum_half_distance > 0.25 && p.datum_half_distance < 1.2) {
            return Err(bad(
                "wheel.flange_back_distance_m",
                p.datum_half_distance,
                "tread datum 0.25–1.2 m from the centre",
            ));
        }
        if !(p.youngs_modulus > 1e9) {
            return Err(bad(
                "material.youngs_modulus_pa",
                p.youngs_modulus,
                "E > 1e9 Pa",
            ));
        }
        if !(0.0..0.5).contains(&p.poisson_ratio) {
            return Err(bad(
                "material.poisson_ratio",
                p.poisson_ratio,
                "0 ≤ ν < 0.5",
            ));
        }
        if !(p.friction > 0.0 && p.friction <= 2.0) {
            return Err(bad("friction.coefficient", p.friction, "0 < μ ≤ 2"));
        }
        if !(p.grid_step >= 1e-5 && p.grid_step <= 5e-3) {
            return Err(bad(
                "search.grid_step_m",
                p.grid_step,
                "1e-5 ≤ step ≤ 5e-3 m",
            ));
        }
        if !(p.min_separation >= p.grid_step && p.min_separation < 0.05) {
            return Err(bad(
                "search.min_separation_m",
                p.min_separation,
                "grid step ≤ separation < 0.05 m",
            ));
        }
        if !(p.min_rolling_speed > 0.0) {
            return Err(bad(
                "search.min_rolling_speed_m_s",
                p.min_rolling_speed,
                "> 0 m/s",
            ));
        }
        if !(p.max_penetration > 0.0) {
            return Err(bad("search.max_penetration_m", p.max_penetration, "> 0 m"));
        }
        if let Some((e, v)) = p.damping {
            if !(0.0..=1.0).contains(&e) {
                return Err(bad("damping.restitution", e, "0 ≤ e ≤ 1"));
            }
            if !(v > 0.0) {
                return Err(bad("damping.reference_velocity_m_s", v, "> 0 m/s"));
            }
        }
        p.creep.validate("creep")?;
        let s_lo = wheel.s_min() + 1e-5;
        let s_hi = wheel.s_max() - 1e-5;
        let grid_n = (((s_hi - s_lo) / p.grid_step).ceil() as usize).max(4);
        let grid_h = (s_hi - s_lo) / grid_n as f64;
        let search = SearchTables::build(&wheel, &rail, s_lo, grid_h, grid_n);
        let detect_stride = ((DETECT_STEP / grid_h).round() as usize).max(1);
        let kalker = KalkerTable::at_poisson(params.poisson_ratio);
        Ok(WheelsetContactModel {
            wheel,
            rail,
            params,
            s_lo,
            grid_n,
            grid_h,
            detect_stride,
            search,
            kalker,
        })
    }

    /// Shear modulus G = E / (2(1+ν)) [Pa].
    pub fn shear_modulus(&self) -> f64 {
        self.params.youngs_modulus / (2.0 * (1.0 + self.params.poisson_ratio))
    }

    /// Evaluate the contact of one wheelset: search, normal and creep forces, totals.
    ///
    /// Patches without interference are `None`. No heap allocation. (Writes the result into a
    /// caller's buffer with [`Self::evaluate_into`].)
    pub fn evaluate<G: RailGeometry + ?Sized>(
        &self,
        q: &ContactQuery<'_, G>,
    ) -> Result<WheelsetContactResult, ContactError> {
        let mut result = WheelsetContactResult::empty(q.s_hint);
        self.evaluate_into(q, &mut result)?;
        Ok(result)
    }

    /// [`Self::evaluate`] into `result` (every field overwritten; on an error its content is
    /// unspecified). The patches are built in place, without copying the (large) result.
    pub fn evaluate_into<G: RailGeometry + ?Sized>(
        &self,
        q: &ContactQuery<'_, G>,
        result: &mut WheelsetContactResult,
    ) -> Result<(), ContactError> {
        self.evaluate_impl(q, None, result)
    }

    /// [`Self::evaluate_into`], with each wheel's section search started from the prediction
    /// of its previous section, `hints[side]`, updated in place ([`SectionHint`]). The result
    /// is that of [`Self::evaluate_into`] to the section-search tolerance.
    pub fn evaluate_hinted<G: RailGeometry + ?Sized>(
        &self,
        q: &ContactQuery<'_, G>,
        hints: &mut [SectionHint; 2],
        result: &mut WheelsetContactResult,
    ) -> Result<(), ContactError> {
        self.evaluate_impl(q, Some(hints), result)
    }

    fn evaluate_impl<G: RailGeometry + ?Sized>(
        &self,
        q: &ContactQuery<'_, G>,
        mut hints: Option<&mut [SectionHint; 2]>,
        result: &mut WheelsetContactResult,
    ) -> Result<(), ContactError> {
        let (state, wheelset, s_hint) = (q.state, q.wheelset, q.s_hint);
        let finite = state.position.iter().all(|v| v.is_finite())
            && state.rotation.iter().all(|v| v.is_finite())
            && state.velocity.iter().all(|v| v.is_finite())
            && state.omega.iter().all(|v| v.is_finite());
        if !finite {
            return Err(ContactError::NonFinite {
                wheelset,
                wheel: 2 * wheelset,
                what: "wheelset state",
            });
        }
        result.force = Vector3::zeros();
        result.moment = Vector3::zeros();
        result.section_s = [s_hint; 2];
        for p in result.patches.iter_mut() {
            *p = None;
        }
        for side in 0..2usize {
            let wheel = 2 * wheelset + side as u32;
            let hint = hints.as_deref_mut().map(|h| &mut h[side]);
            let geo = self.wheel_geometry_impl(q, side, hint, search::Scan::Bounded)?;
            result.section_s[side] = geo.section_s;
            for slot in 0..2 {
                let Some(c) = &geo.candidates[slot] else {
                    continue;
                };
                if c.gap >= 0.0 {
                    continue;
                }
                let delta = -c.gap * c.cos_contact_angle;
                if delta > self.params.max_penetration {
                    return Err(ContactError::ExcessivePenetration {
                        wheel,
                        penetration: delta,
                        limit: self.params.max_penetration,
                    });
                }
                let shape = self.hertz_shape(c);
                let n_el = shape.force(delta);
                let pr = result.patches[2 * side + slot].insert(self.patch_from_geometry(
                    wheel,
                    slot as u32,
                    c,
                    &shape,
                    n_el,
                    state,
                    &geo.rail,
                ));
                if !pr.force_on_wheel.iter().all(|v| v.is_finite()) {
                    return Err(ContactError::NonFinite {
                        wheelset,
                        wheel,
                        what: "contact force",
                    });
                }
                result.force += pr.force_on_wheel;
                result.moment +=
                    (pr.point - state.position).cross(&pr.force_on_wheel) + pr.normal * pr.creep.mz;
            }
        }
        Ok(())
    }
}
