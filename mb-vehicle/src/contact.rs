//! The contact interface of the vehicle, and a linear conical-wheel reference model.
//!
//! [`VehicleSim`](crate::VehicleSim) asks a [`ContactModel`] once per wheelset per
//! right-hand-side evaluation for the total force and moment on the wheelset and the contact
//! patches. The production model is the `wheel-rail` crate's online contact (see
//! [`crate::wheel_rail_adapter`]); [`ConicalContact`] is a linear reference model (conical
//! wheels on knife-edge rails, Kalker-linear creep) whose kinematics are known in closed form,
//! used to test the vehicle independently of the real profiles.

use coupling::{ContactLoad, RailPoint};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};
use track_geometry::TrackGeometry;
use wheel_rail::{ContactError, SectionHint};

/// One contact query of the vehicle: a wheelset on the rails of its [`TrackGeometry`].
pub type ContactQuery<'a> = wheel_rail::ContactQuery<'a, TrackGeometry>;

/// One contact patch on one wheel.
#[derive(Clone, Copy, Debug, Default)]
pub struct PatchOut {
    /// Wheel id (2·wheelset + side).
    pub wheel: u32,
    /// 0 = tread, 1 = flange.
    pub patch: u32,
    /// Normal force [N] (≥ 0).
    pub normal_force: f64,
    /// Creepages: longitudinal [-], lateral [-], spin [1/m].
    pub creepage: [f64; 3],
    /// Contact point, global [m].
    pub point: Vector3<f64>,
    /// Lateral position of the contact point on the rail head, from the rail reference point
    /// along the rail's n (left) [m].
    pub rail_lateral: f64,
    /// The load on the rail (global), with its rail point.
    pub load: ContactLoad,
}

/// Result of one wheelset: totals and patches.
#[derive(Clone, Debug, Default)]
pub struct WheelsetContactOut {
    /// Total force on the wheelset, global [N].
    pub force: Vector3<f64>,
    /// Total moment on the wheelset about its centre, global [N·m].
    pub moment: Vector3<f64>,
    /// The patches (first `count` valid), up to 4 (2 per wheel).
    pub patches: [PatchOut; 4],
    /// Number of valid patches.
    pub count: usize,
    /// Centreline arc length of the wheelset found by the evaluation [m] (models with
    /// [`ContactModel::finds_sections`]).
    pub s: f64,
}

/// What the vehicle needs from a wheel-rail contact model.
pub trait ContactModel: std::fmt::Debug + Send {
    /// Evaluate the queried wheelset (wheels `2·wheelset` left and `2·wheelset+1` right),
    /// writing into `out`. The query's `s_hint` is the wheelset's centreline arc length
    /// estimate.
    fn evaluate(
        &self,
        q: &ContactQuery<'_>,
        out: &mut WheelsetContactOut,
    ) -> Result<(), ContactError>;

    /// Nominal rolling radius r0 [m] of the wheels.
    fn nominal_rolling_radius(&self) -> f64;

    /// Half the lateral distance between the nominal rolling circles, e0 [m].
    fn nominal_half_distance(&self) -> f64;

    /// Whether [`Self::evaluate`] finds the rail sections itself from any nearby `s_hint` and
    /// reports the wheelset's arc length in [`WheelsetContactOut::s`]. Then
    /// [`VehicleSim`](crate::VehicleSim) passes the arc length of the previous evaluation as
    /// the hint instead of projecting the wheelset centre first. Default `false` (the hint is
    /// the exact projection of the centre on rail 0).
    fn finds_sections(&self) -> bool {
        false
    }

    /// As [`Self::evaluate`], with a per-rail memory of the previous evaluation's rail
    /// sections (`hints[rail]`, updated in place) that a model which searches the sections
    /// itself may use as a better starting point than the query's `s_hint`. The result must
    /// not depend on the hints beyond the model's section-search tolerance. Default: ignores
    /// the hints and calls [`Self::evaluate`].
    fn evaluate_hinted(
        &self,
        q: &ContactQuery<'_>,
        hints: &mut [SectionHint; 2],
        out: &mut WheelsetContactOut,
    ) -> Result<(), ContactError> {
        let _ = hints;
        self.evaluate(q, out)
    }
}

/// Parameters of the conical reference contact.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConicalContactConfig {
    /// Conicity λ [-] (0, 0.5): rolling radius `r = r0 ± λ y`.
    pub conicity: f64,
    /// Nominal rolling radius r0 [m].
    pub nominal_rolling_radius: f64,
    /// Half distance between the rolling circles e0 [m].
    pub half_distance: f64,
    /// Hertz constant `K` in `N = K δ^1.5` [N/m^1.5]; default 8e10 (≈ 0.1 mm at 60 kN).
    pub hertz_constant: f64,
    /// Normal damping in `N = K δ^1.5 (1 + c δ̇)` [s/m]; default 0.
    pub damping: f64,
    /// Kalker longitudinal coefficient f11 at the reference load [N].
    pub f11: f64,
    /// Kalker lateral coefficient f22 at the reference load [N].
    pub f22: f64,
    /// Reference normal load for f11, f22 (they scale with `(N/N_ref)^(2/3)`) [N].
    pub reference_load: f64,
    /// Friction coefficient μ (creep force saturated at μN) [-].
    pub friction: f64,
}

impl ConicalContactConfig {
    /// The conical reference for Manchester benchmark vehicle 1 at conicity `conicity`: its
    /// wheels (r0 = 0.46 m, e0 = 0.75 m, `docs/reference/vehicles/`), the defaults
    /// documented on the fields (K = 8e10 N/m^1.5, no damping), f11 = f22 = 1e7 N at a
    /// 60 kN reference load, μ = 0.4. Change fields with struct update syntax.
    pub fn manchester(conicity: f64) -> Self {
        ConicalContactConfig {
            conicity,
            nominal_rolling_radius: 0.46,
            half_distance: 0.75,
            hertz_constant: 8e10,
            damping: 0.0,
            f11: 1.0e7,
            f22: 1.0e7,
            reference_load: 60e3,
            friction: 0.4,
        }
    }
}

/// Conical wheels on knife-edge rails with Kalker-linear creep saturated at μN.
///
/// Per wheel (side σ = +1 left, −1 right), with `y` the lateral offset of the wheelset centre from
/// the midpoint of the two rail reference points: rolling radius `r_σ = r0 + σλy`; contact point
/// `C = W − r_σ d`, `W` the wheel's rolling-circle centre at `±e0` on the axle, `d` the downward
/// unit vector in the wheel plane; penetration `δ = (P_rail − C)·b`; normal `N = Kδ^1.5`;
/// creepages from the wheel material velocity at C relative to the rail, divided by the speed;
/// forces `Fx = −f11 ξx`, `Fy = −f22 ξy`, limited to `μN`. No spin creep, no gravitational
/// stiffness: a linear model whose free-wheelset wavelength is Klingel's `2π√(e0 r0/λ)`.
#[derive(Clone, Copy, Debug)]
pub struct ConicalContact {
    /// Its parameters.
    pub cfg: ConicalContactConfig,
}

impl ContactModel for ConicalContact {
    fn evaluate(
        &self,
        q: &ContactQuery<'_>,
        out: &mut WheelsetContactOut,
    ) -> Result<(), ContactError> {
        let (track, rails, wheelset, s_hint, st, t) =
            (q.track, q.rails, q.wheelset, q.s_hint, q.state, q.t);
        let c = &self.cfg;
        out.force = Vector3::zeros();
        out.moment = Vector3::zeros();
        out.count = 0;
        let axle = st.rotation.column(1).into_owned();
        let fl = track.rail_frame(0, s_hint);
        let fr = track.rail_frame(1, s_hint);
        let mid = 0.5 * (fl.position + fr.position);
        let y = (st.position - mid).dot(&fl.n);
        let speed = st.velocity.norm().max(1e-3);
        for (side, sigma) in [(0u32, 1.0), (1u32, -1.0)] {
            let wheel = 2 * wheelset + side;
            let w = st.position + axle * (sigma * c.half_distance);
            let proj = track.project(side, &w, s_hint);
            let f = track.rail_frame(side, proj.s);
            let rk = rails.at(wheel, side, proj.s, t);
            let p_rail = f.position + Vector3::from(rk.displacement);
            let r = c.nominal_rolling_radius + sigma * c.conicity * y;
            let down = {
                let d = -f.b + axle * f.b.dot(&axle);
                d / d.norm()
            };
            let cp = w + down * r;
            let delta = (p_rail - cp).dot(&f.b);
            if delta <= 0.0 {
                continue;
            }
            let vc = st.velocity + st.omega.cross(&(cp - st.position)) - Vector3::from(rk.velocity);
            let delta_dot = -vc.dot(&f.b);
            let n = (c.hertz_constant * delta.powf(1.5) * (1.0 + c.damping * delta_dot)).max(0.0);
            let scale = (n / c.reference_load).powf(2.0 / 3.0);
            let xi = vc.dot(&f.t) / speed;
            let eta = vc.dot(&f.n) / speed;
            let mut fx = -c.f11 * scale * xi;
            let mut fy = -c.f22 * scale * eta;
            let ft = (fx * fx + fy * fy).sqrt();
            let lim = c.friction * n;
            if ft > lim {
                fx *= lim / ft;
                fy *= lim / ft;
            }
            let fw = f.b * n + f.t * fx + f.n * fy;
            out.force += fw;
            out.moment += (cp - st.position).cross(&fw);
            let k = out.count;
            out.patches[k] = PatchOut {
                wheel,
                patch: 0,
                normal_force: n,
                creepage: [xi, eta, 0.0],
                point: cp,
                rail_lateral: (cp - f.position).dot(&f.n),
                load: ContactLoad {
                    wheel,
                    patch: 0,
                    point: RailPoint {
                        rail: side,
                        _pad: 0,
                        s: proj.s,
                        offset: [(cp - f.position).dot(&f.n), 0.0],
                    },
                    force: [-fw[0], -fw[1], -fw[2]],
                    moment: [0.0; 3],
                },
            };
            out.count += 1;
        }
        Ok(())
    }

    fn nominal_rolling_radius(&self) -> f64 {
        self.cfg.nominal_rolling_radius
    }

    fn nominal_half_distance(&self) -> f64 {
        self.cfg.half_distance
    }
}
