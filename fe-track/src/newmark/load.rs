//! The one load trait of the time integration.

use crate::error::Result;
use coupling::{ContactLoad, RailKinematics, RailPoint};

/// Where the loads of each step come from: moving loads, a recording, or the co-simulation.
pub trait LoadSource {
    /// The rail points whose kinematics the source needs at step `step` (time `t` = end of the
    /// step). Push into `out` (cleared by the caller). Default: none.
    fn points(&mut self, step: u64, t: f64, out: &mut Vec<RailPoint>) -> Result<()> {
        let _ = (step, t, out);
        Ok(())
    }
    /// The loads on the rails at the end of step `step` (time `t`), given the current prediction
    /// `kin` of the kinematics at [`LoadSource::points`]. Push into `out` (cleared by the caller).
    fn loads(
        &mut self,
        step: u64,
        t: f64,
        kin: &[RailKinematics],
        out: &mut Vec<ContactLoad>,
    ) -> Result<()>;
    /// Whether the loads depend on `kin` (then the step iterates, §3.2.2.2). Default true.
    fn uses_kinematics(&self) -> bool {
        true
    }
}
