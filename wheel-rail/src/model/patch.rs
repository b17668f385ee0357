//! Patch mechanics: the contact geometry of a candidate (point, normal, Hertz curvatures),
//! and its normal force, creepages and creep forces.

use super::conformal::Blend;
use super::query::WheelsetState;
use super::result::{ContactGeometry, PatchResult};
use super::search::{lateral_curvature, GapEval, WheelSetup};
use super::WheelsetContactModel;
use crate::creep::{creep_forces, Creepage, PatchMechanics};
use crate::hertz::{combined_modulus, lankarani_nikravesh, HertzShape};
use coupling::{ContactLoad, RailKinematics, RailPoint};
use nalgebra::{Matrix3, Vector3};
use track_geometry::RailFrame;

/// Smallest allowed ratio between the two relative curvatures (bounds the ellipse axis ratio
/// near 1:0.07; Kalker's table ends at 1:0.1 and is clamped there).
pub const MIN_CURVATURE_RATIO: f64 = 0.02;

impl WheelsetContactModel {
    /// Contact geometry at wheel profile coordinate `s` with the gap evaluation `e` there.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn candidate(
        &self,
        w: &WheelSetup,
        sec: &RailFrame,
        s: f64,
        e: &GapEval,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        sigma: f64,
        blend: Option<Blend>,
    ) -> ContactGeometry {
        let p = &self.params;
        let alpha = e.rail_slope.atan();
        // cos and sin of atan(m), algebraically.
        let ca = 1.0 / (1.0 + e.rail_slope * e.rail_slope).sqrt();
        let sa = e.rail_slope * ca;
        let normal = sec.n * (-sa) + sec.b * ca;
        let e_y: Vector3<f64> = rotation.column(1).into();
        let c_datum = position + e_y * (sigma * p.datum_half_distance);
        let wv = sec.b - e_y * sec.b.dot(&e_y);
        let wdir = wv / wv.norm();
        let r = p.nominal_radius + e.f;
        let wheel_point = c_datum + e_y * (sigma * s) - wdir * r;
        let x_long = sec.t.dot(&(wheel_point - sec.position));
        let rail_point = sec.position + sec.n * e.l + sec.b * e.rail_h + sec.t * x_long;
        let curv_a = ca.abs() / (2.0 * r);
        let mut curv_b = match blend {
            None => lateral_curvature(e),
            // Conformal valley: the point curvature here, limited to the range between the
            // minimum's and the valley mean (off the minimum the spline curvature can take any
            // value, e.g. negative on the concave part of g between two minima), blended into
            // the valley mean.
            Some(b) => {
                let (lo, hi) = if b.b_min <= b.b_c {
                    (b.b_min, b.b_c)
                } else {
                    (b.b_c, b.b_min)
                };
                (1.0 - b.lambda) * lateral_curvature(e).clamp(lo, hi) + b.lambda * b.b_c
            }
        };
        let curv_a = curv_a.max(MIN_CURVATURE_RATIO * curv_b.abs());
        curv_b = curv_b.max(MIN_CURVATURE_RATIO * curv_a);
        ContactGeometry {
            wheel_s: s,
            rail_y: w.sigma * (e.l - w.rail_off),
            gap: e.g,
            contact_angle: w.sigma * alpha,
            cos_contact_angle: ca,
            rolling_radius: r,
            curvature_a: curv_a,
            curvature_b: curv_b,
            wheel_point,
            rail_point,
            normal,
            s: sec.s + x_long,
            // Material point of the undeformed rail section (displacement and tilt removed).
            section_offset: [e.l - w.disp_n, e.rail_h - w.rail_dv - w.tilt * e.l],
            axes: [sec.t, sec.n, sec.b],
        }
    }

    /// Forces of one patch given its geometry, the elastic normal force, the wheelset state and
    /// the rail kinematics.
    pub fn patch_from_geometry(
        &self,
        wheel: u32,
        patch: u32,
        geo: &ContactGeometry,
        shape: &HertzShape,
        elastic_force: f64,
        state: &WheelsetState,
        rail: &RailKinematics,
    ) -> PatchResult {
        let p = &self.params;
        let side = wheel % 2;
        let point = 0.5 * (geo.wheel_point + geo.rail_point);
        let nrm = geo.normal;
        // Wheel material velocity at the (undeformed) wheel surface point, so that the
        // creepage matches the reported rolling radius (the midpoint would shift the radius by
        // half the interference).
        let v_wheel = state.velocity + state.omega.cross(&(geo.wheel_point - state.position));
        let v_rail = Vector3::from(rail.velocity);
        let dv = v_wheel - v_rail;
        let delta_dot = -dv.dot(&nrm);
        let n_force = match p.damping {
            Some((e, vref)) => lankarani_nikravesh(elastic_force, delta_dot, e, vref),
            None => elastic_force,
        };
        let t = geo.axes[0];
        let fwd = state.velocity.dot(&t);
        let dir = if fwd < 0.0 { -1.0 } else { 1.0 };
        let e1u = t - nrm * t.dot(&nrm);
        let e1 = e1u / e1u.norm() * dir;
        let e2 = nrm.cross(&e1);
        let speed = state.velocity.dot(&e1).abs().max(p.min_rolling_speed);
        let creepage = Creepage {
            longitudinal: dv.dot(&e1) / speed,
            lateral: dv.dot(&e2) / speed,
            spin: state.omega.dot(&nrm) / speed,
        };
        let hs = shape.at_load(elastic_force);
        let mech = PatchMechanics {
            a: hs.a,
            b: hs.b,
            shear_modulus: self.shear_modulus(),
            kalker: self.kalker.coefficients(hs.a, hs.b),
            normal_force: n_force,
            friction: p.friction,
            speed,
        };
        let creep = creep_forces(&p.creep, &mech, &creepage);
        let force_on_wheel = nrm * n_force + e1 * creep.fx + e2 * creep.fy;
        let moment = nrm * creep.mz;
        let rail_point = RailPoint {
            rail: side,
            _pad: 0,
            s: geo.s,
            offset: geo.section_offset,
        };
        let neg = -force_on_wheel;
        let negm = -moment;
        PatchResult {
            wheel,
            side,
            patch,
            point,
            normal: nrm,
            longitudinal: e1,
            lateral: e2,
            normal_force: n_force,
            creep,
            creepage,
            contact_angle: geo.contact_angle,
            rolling_radius: geo.rolling_radius,
            wheel_s: geo.wheel_s,
            rail_y: geo.rail_y,
            penetration: (-geo.gap * geo.cos_contact_angle).max(0.0),
            semi_axes: [hs.a, hs.b],
            max_pressure: hs.p0,
            force_on_wheel,
            q: force_on_wheel.dot(&geo.axes[2]),
            y: -force_on_wheel.dot(&geo.axes[1]),
            rail_point,
            load_on_rail: ContactLoad {
                wheel,
                patch,
                point: rail_point,
                force: [neg.x, neg.y, neg.z],
                moment: [negm.x, negm.y, negm.z],
            },
        }
    }

    /// Hertz shape of a candidate.
    pub fn hertz_shape(&self, geo: &ContactGeometry) -> HertzShape {
        HertzShape::new(
            geo.curvature_a,
            geo.curvature_b,
            combined_modulus(self.params.youngs_modulus, self.params.poisson_ratio),
        )
    }
}
