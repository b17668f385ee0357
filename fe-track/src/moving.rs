//! Moving wheel loads (thesis §3.5.2, Case 1): constant (or time-scaled) loads travelling along
//! the rails at a constant speed.

use crate::error::{FeError, Result};
use crate::newmark::LoadSource;
use coupling::{ContactLoad, RailKinematics, RailPoint};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use track_geometry::RailGeometry;

/// One moving wheel load.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MovingLoad {
    /// Wheel id (for the loads output).
    #[serde(default)]
    pub wheel: u32,
    /// Rail: 0 left, 1 right.
    pub rail: u32,
    /// Centreline arc length at t = 0 [m].
    pub start_s: f64,
    /// Speed along increasing s [m/s] (may be 0 or negative).
    pub speed: f64,
    /// Vertical load pressing the rail down [N] (acts along −b of the rail frame).
    pub vertical: f64,
    /// Lateral load along +n of the rail frame (towards the left) [N]. Default 0.
    #[serde(default)]
    pub lateral: f64,
    /// Longitudinal load along +t [N]. Default 0.
    #[serde(default)]
    pub longitudinal: f64,
    /// Point of application relative to the rail reference point, `[lateral, vertical]` [m].
    #[serde(default)]
    pub offset: [f64; 2],
}

/// A set of moving loads with an optional common time variation.
#[derive(Clone, Debug)]
pub struct MovingLoads {
    /// The loads.
    pub loads: Vec<MovingLoad>,
    /// Optional `(t, factor)` table, strictly increasing t; the factor scales every load,
    /// linearly interpolated, held constant outside the table.
    pub time_factor: Vec<(f64, f64)>,
    geometry: Arc<dyn RailGeometry>,
}

impl MovingLoads {
    /// New source on `geometry`.
    pub fn new(
        loads: Vec<MovingLoad>,
        time_factor: Vec<(f64, f64)>,
        geometry: Arc<dyn RailGeometry>,
    ) -> Self {
        MovingLoads {
            loads,
            time_factor,
            geometry,
        }
    }

    /// The time factor at `t`.
    pub fn factor(&self, t: f64) -> f64 {
        let tab = &self.time_factor;
        if tab.is_empty() {
            return 1.0;
        }
        if t <= tab[0].0 {
            return tab[0].1;
        }
        for w in tab.windows(2) {
            if t <= w[1].0 {
                let r = (t - w[0].0) / (w[1].0 - w[0].0);
                return w[0].1 + r * (w[1].1 - w[0].1);
            }
        }
        tab[tab.len() - 1].1
    }

    /// Position of load `i` at time `t` [m].
    pub fn s_at(&self, i: usize, t: f64) -> f64 {
        self.loads[i].start_s + self.loads[i].speed * t
    }

    /// The contact load of wheel `i` at `t` (global force).
    pub fn load_at(&self, i: usize, t: f64) -> ContactLoad {
        let l = &self.loads[i];
        let s = self.s_at(i, t);
        let f = self.geometry.rail_frame(l.rail, s);
        let k = self.factor(t);
        let force = (f.t * l.longitudinal + f.n * l.lateral - f.b * l.vertical) * k;
        ContactLoad {
            wheel: l.wheel,
            patch: 0,
            point: RailPoint {
                rail: l.rail,
                _pad: 0,
                s,
                offset: l.offset,
            },
            force: [force.x, force.y, force.z],
            moment: [0.0; 3],
        }
    }
}

impl LoadSource for MovingLoads {
    fn loads(
        &mut self,
        step: u64,
        t: f64,
        _kin: &[RailKinematics],
        out: &mut Vec<ContactLoad>,
    ) -> Result<()> {
        for i in 0..self.loads.len() {
            let l = self.load_at(i, t);
            if !l.is_finite() {
                return Err(FeError::Load(format!(
                    "wheel {} load not finite at step {step}",
                    l.wheel
                )));
            }
            out.push(l);
        }
        Ok(())
    }
    fn uses_kinematics(&self) -> bool {
        false
    }
}
