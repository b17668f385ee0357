//! The convergence test of an iterate: the residual `r_k = x_k − g_k` measured as
//! `res_d = max |Δdisplacement|` [m] and `res_v = max |Δvelocity|` [m/s] against ε_d and ε_v
//! (thesis §3.2.2.2), divergence, and the power of the contact loads at the interface.

use super::config::{CouplingConfig, CouplingMode, Policy};
use crate::contract::{ContactLoad, RailKinematics};
use crate::error::CouplingError;

/// Residuals of `got` against `guess`: (max |Δdisplacement| [m], max |Δvelocity| [m/s]); NaN
/// when any difference is NaN.
pub(super) fn residuals(guess: &[RailKinematics], got: &[RailKinematics]) -> (f64, f64) {
    let mut rd = 0.0f64;
    let mut rv = 0.0f64;
    for (g, x) in guess.iter().zip(got) {
        for i in 0..3 {
            let d = (x.displacement[i] - g.displacement[i]).abs();
            let v = (x.velocity[i] - g.velocity[i]).abs();
            // NaN must win the max: f64::max would drop it.
            rd = if d.is_nan() || d > rd { d } else { rd };
            rv = if v.is_nan() || v > rv { v } else { rv };
        }
    }
    (rd, rv)
}

/// Power of the contact loads on the rail, `Σ F·v` [W].
pub(super) fn power(loads: &[ContactLoad], kin: &[RailKinematics]) -> f64 {
    loads
        .iter()
        .zip(kin)
        .map(|(l, k)| {
            l.force[0] * k.velocity[0] + l.force[1] * k.velocity[1] + l.force[2] * k.velocity[2]
        })
        .sum()
}

/// What to do after an iterate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Verdict {
    /// The tolerances hold: the window converged.
    Converged,
    /// A one-pass mode (explicit, one-way): the window ends after this pass; `converged` says
    /// whether the tolerances held.
    Pass {
        /// Whether the window is logged as converged.
        converged: bool,
    },
    /// The iteration limit was hit under policy `warn`: accept the last iterate.
    Accepted,
    /// Iterate again.
    Iterate,
}

/// Judge iterate `k` of window `n` (ending at `time` [s]) with residuals `rd` [m] and `rv`
/// [m/s]: diverged (error), converged, accepted, or iterate again; under policy `strict` the
/// iteration limit is an error.
pub(super) fn verdict(
    cfg: &CouplingConfig,
    n: u64,
    time: f64,
    k: u32,
    (rd, rv): (f64, f64),
) -> Result<Verdict, CouplingError> {
    if !(rd.is_finite() && rv.is_finite()) || rd > cfg.divergence_limit {
        return Err(CouplingError::Diverged {
            window: n,
            time,
            iteration: k,
            res_d: rd,
            res_v: rv,
        });
    }
    let ok = rd <= cfg.tolerance.displacement && rv <= cfg.tolerance.velocity;
    match cfg.mode {
        CouplingMode::Explicit => return Ok(Verdict::Pass { converged: ok }),
        CouplingMode::OneWay => return Ok(Verdict::Pass { converged: false }),
        CouplingMode::Implicit => {}
    }
    if ok {
        return Ok(Verdict::Converged);
    }
    if k + 1 >= cfg.max_iterations {
        return match cfg.policy {
            Policy::Strict => Err(CouplingError::NotConverged {
                window: n,
                time,
                iterations: k + 1,
                res_d: rd,
                res_v: rv,
                tol_d: cfg.tolerance.displacement,
                tol_v: cfg.tolerance.velocity,
            }),
            Policy::Warn => {
                tracing::warn!(
                    window = n,
                    res_d = rd,
                    res_v = rv,
                    "coupling not converged; accepting the last iterate"
                );
                Ok(Verdict::Accepted)
            }
        };
    }
    Ok(Verdict::Iterate)
}
