//! The `[solver]` table: Newmark γ, β, Δt, the contact-iteration tolerances and the optional
//! moving window, with the constants of eq. (3.26).

use crate::config::WindowParams;
use crate::error::{FeError, Result};

/// Newmark and iteration parameters.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct NewmarkParams {
    /// Time step Δt [s], > 0.
    pub time_step: f64,
    /// Newmark γ (thesis ζ), default ½ (trapezoidal rule). Must be ≥ ½.
    #[serde(default = "half")]
    pub gamma: f64,
    /// Newmark β (thesis γ), default ¼. Unconditional stability needs β ≥ (γ + ½)²/4.
    #[serde(default = "quarter")]
    pub beta: f64,
    /// Contact-point displacement tolerance ε_d [m] (§3.2.2.2), > 0. Default 1e-9 m.
    #[serde(default = "eps_d")]
    pub tolerance_displacement: f64,
    /// Contact-point velocity tolerance ε_v [m/s], > 0. Default 1e-6 m/s.
    #[serde(default = "eps_v")]
    pub tolerance_velocity: f64,
    /// Maximum contact iterations per step, ≥ 1. Default 50.
    #[serde(default = "max_it")]
    pub max_iterations: usize,
    /// Any |d_i| above this bound [m or rad] stops the run as divergent. Default 1.0.
    #[serde(default = "bound")]
    pub divergence_bound: f64,
    /// Optional moving active window (`[solver.window]`, [`WindowParams`]); absent = the
    /// whole track is integrated (default).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<WindowParams>,
}

fn half() -> f64 {
    0.5
}
fn quarter() -> f64 {
    0.25
}
fn eps_d() -> f64 {
    1e-9
}
fn eps_v() -> f64 {
    1e-6
}
fn max_it() -> usize {
    50
}
fn bound() -> f64 {
    1.0
}

impl NewmarkParams {
    /// The trapezoidal rule with time step `dt` and default tolerances.
    pub fn trapezoidal(dt: f64) -> Self {
        NewmarkParams {
            time_step: dt,
            gamma: 0.5,
            beta: 0.25,
            tolerance_displacement: eps_d(),
            tolerance_velocity: eps_v(),
            max_iterations: max_it(),
            divergence_bound: bound(),
            window: None,
        }
    }

    /// Check the parameters; `prefix` is the field path (e.g. `solver`). Returns warnings (e.g.
    /// conditional stability) on success.
    pub fn validate(&self, file: &str, prefix: &str) -> Result<Vec<String>> {
        let pos = |f: &str, v: f64| -> Result<()> {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(FeError::config(
                    file,
                    format!("{prefix}.{f}"),
                    format!("expected a finite number > 0, got {v}"),
                ))
            }
        };
        pos("time_step", self.time_step)?;
        pos("beta", self.beta)?;
        pos("tolerance_displacement", self.tolerance_displacement)?;
        pos("tolerance_velocity", self.tolerance_velocity)?;
        pos("divergence_bound", self.divergence_bound)?;
        if !(self.gamma.is_finite() && self.gamma >= 0.5) {
            return Err(FeError::config(
                file,
                format!("{prefix}.gamma"),
                format!(
                    "expected γ ≥ 0.5 (γ < ½ gives negative numerical damping), got {}",
                    self.gamma
                ),
            ));
        }
        if self.max_iterations == 0 {
            return Err(FeError::config(
                file,
                format!("{prefix}.max_iterations"),
                "expected ≥ 1",
            ));
        }
        if let Some(win) = &self.window {
            win.validate(file, &format!("{prefix}.window"))?;
        }
        let mut w = Vec::new();
        let lim = 0.25 * (self.gamma + 0.5).powi(2);
        if self.beta < lim {
            w.push(format!(
                "{file}: {prefix}.beta = {} < (γ + ½)²/4 = {lim}: the scheme is only conditionally stable",
                self.beta
            ));
        }
        Ok(w)
    }

    /// The constants a0 … a7 of eq. (3.26).
    pub fn constants(&self) -> [f64; 8] {
        let (g, b, dt) = (self.gamma, self.beta, self.time_step);
        [
            1.0 / (b * dt * dt),
            g / (b * dt),
            1.0 / (b * dt),
            1.0 / (2.0 * b) - 1.0,
            g / b - 1.0,
            0.5 * dt * (g / b - 2.0),
            dt * (1.0 - g),
            g * dt,
        ]
    }
}
