//! What a contact evaluation returns: candidate geometry, patches, wheelset totals.

use crate::creep::{CreepForces, Creepage};
use coupling::{ContactLoad, RailKinematics, RailPoint};
use nalgebra::Vector3;

/// Geometry of one contact candidate (no forces).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactGeometry {
    /// Wheel profile coordinate S of the contact [m] (from the tread datum, field side +).
    pub wheel_s: f64,
    /// Rail profile coordinate y of the contact [m] (from the rail top, field side +).
    pub rail_y: f64,
    /// Vertical gap along the rail's b [m] (negative = interference).
    pub gap: f64,
    /// Contact angle γ [rad] (positive: normal leaning towards the track centre).
    pub contact_angle: f64,
    /// `cos γ` (from the rail slope m: `1/√(1 + m²)`, without a trigonometric call).
    pub cos_contact_angle: f64,
    /// Rolling radius r0 + F(S) [m].
    pub rolling_radius: f64,
    /// Relative curvature in the rolling direction A [1/m].
    pub curvature_a: f64,
    /// Relative curvature across B [1/m].
    pub curvature_b: f64,
    /// Point of the wheel surface, global [m].
    pub wheel_point: Vector3<f64>,
    /// Point of the rail surface below it, global [m].
    pub rail_point: Vector3<f64>,
    /// Contact normal (unit, from rail into wheel), global.
    pub normal: Vector3<f64>,
    /// Centreline arc length of the contact [m].
    pub s: f64,
    /// Position in the undeformed rail section `[lateral along n, vertical along b]` from the
    /// reference point [m] (the rail's material point, for the load on the rail).
    pub section_offset: [f64; 2],
    /// The section's axes (t, n, b).
    pub axes: [Vector3<f64>; 3],
}

/// Contact geometry of one wheel: up to two candidates `[tread, flange]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelGeometry {
    /// `[tread slot, flange slot]`.
    pub candidates: [Option<ContactGeometry>; 2],
    /// Rail kinematics used for this wheel.
    pub rail: RailKinematics,
    /// Centreline arc length of the rail section through the wheel's tread datum [m].
    pub section_s: f64,
}

/// Result for one contact patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchResult {
    /// Wheel id (2·wheelset + side).
    pub wheel: u32,
    /// Side: 0 left, 1 right.
    pub side: u32,
    /// Patch: 0 tread, 1 flange.
    pub patch: u32,
    /// Contact point (midway between wheel and rail surface points), global [m].
    pub point: Vector3<f64>,
    /// Unit normal from rail into wheel, global.
    pub normal: Vector3<f64>,
    /// Unit rolling direction in the tangent plane, global.
    pub longitudinal: Vector3<f64>,
    /// Unit lateral direction `normal × longitudinal`, global.
    pub lateral: Vector3<f64>,
    /// Normal force on the wheel N [N] (elastic + damping, ≥ 0).
    pub normal_force: f64,
    /// Creep forces on the wheel in the contact frame (Fx along `longitudinal`, Fy along
    /// `lateral`, Mz about `normal`).
    pub creep: CreepForces,
    /// Creepages.
    pub creepage: Creepage,
    /// Contact angle γ [rad].
    pub contact_angle: f64,
    /// Rolling radius [m].
    pub rolling_radius: f64,
    /// Wheel profile coordinate [m].
    pub wheel_s: f64,
    /// Rail profile coordinate [m].
    pub rail_y: f64,
    /// Normal penetration δ [m].
    pub penetration: f64,
    /// Semi-axes `[a (rolling), b (lateral)]` [m].
    pub semi_axes: [f64; 2],
    /// Maximum Hertz pressure [Pa].
    pub max_pressure: f64,
    /// Total force on the wheel, global [N].
    pub force_on_wheel: Vector3<f64>,
    /// Vertical wheel load Q: force on the wheel along the rail section's b (up) [N].
    pub q: f64,
    /// Lateral force Y of the wheel on the rail along the section's n (track left positive) [N].
    pub y: f64,
    /// Where the load acts on the rail.
    pub rail_point: RailPoint,
    /// The load on the rail (global), for the co-simulation.
    pub load_on_rail: ContactLoad,
}

/// Result for one wheelset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelsetContactResult {
    /// Total contact force on the wheelset, global [N].
    pub force: Vector3<f64>,
    /// Total contact moment on the wheelset about its centre, global [N·m].
    pub moment: Vector3<f64>,
    /// Patches `(left tread, left flange, right tread, right flange)`.
    pub patches: [Option<PatchResult>; 4],
    /// Centreline arc length of each wheel's rail section `[left, right]` [m] (their mean is
    /// the wheelset's arc length, a hint for the next evaluation).
    pub section_s: [f64; 2],
}

impl WheelsetContactResult {
    /// No force, no patches, both sections at `s_hint` [m] (what
    /// [`WheelsetContactModel::evaluate_into`] starts from).
    pub fn empty(s_hint: f64) -> Self {
        WheelsetContactResult {
            force: Vector3::zeros(),
            moment: Vector3::zeros(),
            patches: [None; 4],
            section_s: [s_hint; 2],
        }
    }
}
