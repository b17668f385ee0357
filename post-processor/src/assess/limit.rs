//! The limit value of a quantity in a zone (§4.2, Tables 4.1–4.3), or its `[limits]` override.

use super::catalogue::QuantitySpec;
use crate::config::AssessmentConfig;
use crate::limits;

/// The limit of `spec` in `zone` [SI]; `mean_radius` [m] is the zone's mean radius (∞ for
/// straight track). Notes on reduced limits go to `notes`.
pub(super) fn limit_for(
    c: &AssessmentConfig,
    spec: &QuantitySpec,
    zone: u8,
    mean_radius: f64,
    notes: &mut Vec<String>,
) -> f64 {
    if let Some(l) = c.limits.get(spec.id) {
        return *l;
    }
    let v = &c.vehicle;
    let s = c.assessment.standard;
    let q0 = v.static_axle_load_n / 2.0;
    let lim = match spec.id {
        "sum_guiding_force" => limits::sum_guiding_force_max(v.static_axle_load_n, v.vehicle_type),
        "sum_guiding_force_rms" => limits::instability_rms_limit(limits::sum_guiding_force_max(
            v.static_axle_load_n,
            v.vehicle_type,
        )),
        "y_over_q" | "y_over_q_recalculated" => limits::Y_OVER_Q_MAX,
        "overturning" => limits::ETA_MAX,
        "axle_box_force" => limits::axle_box_force_max(v.static_axle_load_n, v.vehicle_type, s),
        "axle_box_force_rms" => limits::instability_rms_limit(limits::axle_box_force_max(
            v.static_axle_load_n,
            v.vehicle_type,
            s,
        )),
        "bogie_lateral_acc" => {
            let l = limits::bogie_lateral_acc_max(v.bogie_mass_kg);
            match c.partial_test.bogie_lateral_acc_max_m_per_s2 {
                Some(y) => {
                    let r = limits::reduced_limit(l, y);
                    notes.push(format!("partial test: reduced limit (eq. 4.6) {r:.4} m/s² from {l:.4} m/s² and ŷ = {y} m/s²"));
                    r
                }
                None => l,
            }
        }
        "bogie_lateral_acc_rms" => {
            limits::instability_rms_limit(limits::bogie_lateral_acc_max(v.bogie_mass_kg))
        }
        "axle_lateral_acc_rms" => limits::AXLE_LATERAL_RMS_MAX,
        "carbody_lateral_acc" => {
            let l = limits::carbody_lateral_acc_max(
                v.vehicle_type,
                zone,
                v.has_bogies,
                v.static_axle_load_n,
            );
            match c.partial_test.carbody_lateral_acc_max_m_per_s2 {
                Some(y) => limits::reduced_limit(l, y),
                None => l,
            }
        }
        "carbody_vertical_acc" => {
            limits::carbody_vertical_acc_max(v.vehicle_type, v.suspension_levels)
        }
        "quasi_static_guiding_force" | "quasi_static_guiding_force_recalculated" => {
            limits::quasi_static_guiding_force(s, mean_radius)
        }
        "quasi_static_wheel_force" => {
            limits::quasi_static_wheel_force(s, v.vehicle_type, q0, v.admissible_speed_m_per_s)
        }
        "max_wheel_force" => {
            limits::max_wheel_force(s, v.vehicle_type, q0, v.admissible_speed_m_per_s)
        }
        "ride_lateral_quasi_static" => limits::ride_limits(v.vehicle_type, v.has_bogies)[0],
        "ride_lateral_max" => limits::ride_limits(v.vehicle_type, v.has_bogies)[1],
        "ride_vertical_max" => limits::ride_limits(v.vehicle_type, v.has_bogies)[2],
        "ride_lateral_rms" => limits::ride_limits(v.vehicle_type, v.has_bogies)[3],
        "ride_vertical_rms" => limits::ride_limits(v.vehicle_type, v.has_bogies)[4],
        _ => f64::INFINITY,
    };
    lim
}
