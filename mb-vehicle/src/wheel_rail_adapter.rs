//! The `wheel-rail` crate's online contact as the vehicle's [`ContactModel`].

use crate::contact::{ContactModel, ContactState, PatchOut, WheelsetContactOut};
use crate::error::VehicleError;
use coupling::RailDeformation;
use std::path::Path;
use track_geometry::TrackGeometry;
use wheel_rail::{ContactModelConfig, WheelsetContactModel, WheelsetState};

/// [`WheelsetContactModel`] (S1002/UIC60 or file profiles, Hertz + Lankarani–Nikravesh,
/// Kalker / Shen–Hedrick–Elkins / Polach creep) behind the vehicle's contact interface.
#[derive(Debug, Clone)]
pub struct WheelRailContact {
    /// The model.
    pub model: WheelsetContactModel,
}

impl WheelRailContact {
    /// Build from a contact config; profile paths are relative to `base_dir`. The track's rail
    /// spacing must fit the contact's gauge (checked by the model's search at run time).
    pub fn new(cfg: &ContactModelConfig, base_dir: &Path) -> Result<Self, VehicleError> {
        let model = cfg.build(base_dir).map_err(|e| VehicleError::Input {
            path: base_dir.join("[contact]"),
            message: e.to_string(),
        })?;
        Ok(WheelRailContact { model })
    }
}

impl ContactModel for WheelRailContact {
    fn evaluate(
        &self,
        track: &TrackGeometry,
        rails: &dyn RailDeformation,
        wheelset: u32,
        s_hint: f64,
        st: &ContactState,
        t: f64,
        out: &mut WheelsetContactOut,
    ) -> Result<(), String> {
        let ws = WheelsetState {
            position: st.position,
            rotation: st.rotation,
            velocity: st.velocity,
            omega: st.omega,
        };
        let r = self
            .model
            .evaluate(track, rails, wheelset, s_hint, &ws, t)
            .map_err(|e| e.to_string())?;
        out.force = r.force;
        out.moment = r.moment;
        out.s = 0.5 * (r.section_s[0] + r.section_s[1]);
        out.count = 0;
        for p in r.patches.iter().flatten() {
            out.patches[out.count] = PatchOut {
                wheel: p.wheel,
                patch: p.patch,
                normal_force: p.normal_force,
                creepage: [p.creepage.longitudinal, p.creepage.lateral, p.creepage.spin],
                point: p.point,
                rail_lateral: p.rail_point.offset[0],
                load: p.load_on_rail,
            };
            out.count += 1;
        }
        Ok(())
    }

    fn nominal_rolling_radius(&self) -> f64 {
        self.model.params.nominal_radius
    }

    fn nominal_half_distance(&self) -> f64 {
        self.model.params.datum_half_distance
    }

    /// Each wheel's rail section is found by projection from the hint (Newton to 1e-12 m).
    fn finds_sections(&self) -> bool {
        true
    }
}
