//! The moving active window of a Newmark run (DESIGN.md §8: "a shorter active domain … is where
//! large speed-ups live").
//!
//! **Superposition.** The track is linear, so the total displacement is split as
//! `d = d_g + u`: `d_g = K⁻¹ f_g` is the static gravity solution of the *whole* track (one
//! sparse Cholesky of the full K at construction, with the rotational regularisation of
//! [`crate::statics::StaticOptions`]), and `u` is the response to the contact loads,
//! `M ü + C u̇ + K u = Σ Nᵀ f_c + r_g`, where `r_g = f_g − K d_g` is the (round-off/regularisation
//! sized) residual of the gravity solve, kept so that the split is algebraically the same
//! equation as the full-domain one. `u` is integrated only on the **active window**: the DOFs of
//! the nodes strictly between two sleeper cross-sections (the window's end cross-sections: the rail
//! nodes at those sleepers and the sleepers themselves are *held*, `u = u̇ = ü = 0`). That is the
//! full Newmark scheme (eqs. 3.21–3.26) on the principal sub-matrices of M, C, K for the window
//! DOFs, which is exactly what holding the other DOFs at zero gives. Outside the window the state
//! is the held one: `d = d_g`, `v = a = 0`. Where the window reaches a track end, that end is
//! the real (free or clamped) end of the model, not a held section.
//!
//! **Why the truncation is small.** The load response decays away from the loads: statically like
//! `e^{−β x}` with the beam-on-foundation wavenumber `β = (k/4EI)^{1/4}` (≈ 0.9 1/m for the Annex C
//! thesis-fit track, so `e^{−27}` at 30 m), and the free vibrations left behind the loads decay
//! with the pad/foundation damping while the loads move on. Holding `u = 0` at a cross-section
//! a margin `m` away from the nearest load therefore changes the solution there by about the
//! full-domain `u` at that section, which decays again on the way back to the loads. The
//! verification tests (`tests/window.rs`) measure both numbers.
//!
//! **Shifts.** When the leading load comes closer than `margin_ahead_m` to the window's front
//! section (or, for loads moving backwards, the trailing one closer than `margin_behind_m` to
//! the back), the window moves by `shift_m` (snapped to whole sleeper bays, repeated until the
//! loads are covered). The new window's sub-matrices are extracted from the global M, C, K
//! (built once); when the new window has the same sparsity pattern as the old one (always, on a
//! uniform mesh away from the track ends) the symbolic factorisation (AMD ordering, elimination
//! tree) is reused and only the numeric factorisation is redone. The state `u, u̇, ü` is mapped
//! by global DOF; DOFs entering the window start at zero dynamic state (they were held), DOFs
//! leaving it return to the held state. Shifts allocate; steps between shifts do not. Shifts are
//! a deterministic function of the load positions, so the same inputs give bit-identical
//! outputs.

use crate::error::{FeError, Result};
use crate::mesh::{Mesh, NodeKind};
use serde::{Deserialize, Serialize};

/// The `[solver.window]` table: the moving active window (module docs). Lengths are centreline
/// arc lengths [m].
///
/// Defaults: `margin_behind_m = margin_ahead_m = 30`, `shift_m = 15`, `length_m = 120`. At
/// 30 m the static load response of the Annex C track has decayed by `e^{−βx} ≈ e^{−27}`
/// (β ≈ 0.9 1/m, module docs) and a point 30 m behind a load at 20 m/s was passed 1.5 s ago,
/// ≈ 60 periods of the ≈ 40 Hz sleeper-on-foundation mode; the verification tests show
/// differences against the full domain of order 1e-4 of the peak with margins of 20 m. With
/// the default 120 m a vehicle whose extreme axles are up to
/// `120 − 30 − 30 − 15 = 45 m` apart fits.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindowParams {
    /// Window length [m], default 120; must exceed
    /// `margin_behind_m + margin_ahead_m + shift_m` (the loads' span must fit in the
    /// remainder). Snapped up to whole sleeper bays.
    #[serde(default = "default_length")]
    pub length_m: f64,
    /// Minimum distance from the rearmost load to the window's back section [m], ≥ 0,
    /// default 30.
    #[serde(default = "default_margin")]
    pub margin_behind_m: f64,
    /// Minimum distance from the leading load to the window's front section [m], ≥ 0,
    /// default 30. When the leading load comes closer, the window shifts.
    #[serde(default = "default_margin")]
    pub margin_ahead_m: f64,
    /// Shift step [m], > 0, default 15; snapped to whole sleeper bays (at least one).
    #[serde(default = "default_shift")]
    pub shift_m: f64,
}

fn default_length() -> f64 {
    120.0
}
fn default_margin() -> f64 {
    30.0
}
fn default_shift() -> f64 {
    15.0
}

impl Default for WindowParams {
    fn default() -> Self {
        WindowParams {
            length_m: default_length(),
            margin_behind_m: default_margin(),
            margin_ahead_m: default_margin(),
            shift_m: default_shift(),
        }
    }
}

impl WindowParams {
    /// Check the fields; `prefix` is the field path of the table (e.g. `solver.window`).
    pub fn validate(&self, file: &str, prefix: &str) -> Result<()> {
        let field = |f: &str| format!("{prefix}.{f}");
        for (f, v, strict) in [
            ("length_m", self.length_m, true),
            ("margin_behind_m", self.margin_behind_m, false),
            ("margin_ahead_m", self.margin_ahead_m, false),
            ("shift_m", self.shift_m, true),
        ] {
            let ok = v.is_finite() && if strict { v > 0.0 } else { v >= 0.0 };
            if !ok {
                return Err(FeError::config(
                    file,
                    field(f),
                    format!(
                        "expected a finite length {} 0 m, got {v}",
                        if strict { ">" } else { "≥" }
                    ),
                ));
            }
        }
        let need = self.margin_behind_m + self.margin_ahead_m + self.shift_m;
        if self.length_m <= need {
            return Err(FeError::config(
                file,
                field("length_m"),
                format!(
                    "expected more than margin_behind_m + margin_ahead_m + shift_m = {need} m \
                     (the loads must fit between the margins after a shift), got {} m",
                    self.length_m
                ),
            ));
        }
        Ok(())
    }

    /// The longest load span [m] the window can carry through a shift:
    /// `length_m − margin_behind_m − margin_ahead_m − shift_m`.
    pub fn max_load_span(&self) -> f64 {
        self.length_m - self.margin_behind_m - self.margin_ahead_m - self.shift_m
    }
}

/// Position of the active window: the sleepers of its back and front sections. `first == 0`
/// means the window reaches the track start (everything before the first sleeper and the first
/// sleeper are active); `last == number of sleepers − 1` likewise for the track end.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WindowPos {
    /// Sleeper index of the back section.
    pub first: usize,
    /// Sleeper index of the front section.
    pub last: usize,
}

/// Tolerance on arc lengths when snapping to sleepers [m] (well below any sleeper spacing, well
/// above the round-off of sums of metre-sized lengths).
const TOL: f64 = 1e-6;

/// Marker for "not in the window" in the global → local DOF map.
pub const OUTSIDE: u32 = u32::MAX;

/// Window placement on a mesh: sleeper positions and the per-node arc lengths.
#[derive(Clone, Debug)]
pub struct Placement {
    /// The parameters.
    pub params: WindowParams,
    sleeper_s: Vec<f64>,
    node_s: Vec<f64>,
    s_min: f64,
    s_max: f64,
}

impl Placement {
    /// Placement on `mesh` (needs at least two sleepers).
    pub fn new(mesh: &Mesh, params: WindowParams) -> Result<Placement> {
        if mesh.sleepers.len() < 2 {
            return Err(FeError::config(
                "<solver>",
                "solver.window",
                "the moving window needs a track mesh with sleepers (at least two)",
            ));
        }
        let sleeper_s: Vec<f64> = mesh.sleepers.iter().map(|s| s.s).collect();
        let node_s = mesh
            .nodes
            .iter()
            .map(|n| match n.kind {
                NodeKind::Rail { s, .. } => s,
                NodeKind::Sleeper { sleeper, .. } => sleeper_s[sleeper as usize],
            })
            .collect();
        let r = &mesh.rails[0].s;
        Ok(Placement {
            params,
            sleeper_s,
            node_s,
            s_min: r[0],
            s_max: r[r.len() - 1],
        })
    }

    fn n(&self) -> usize {
        self.sleeper_s.len()
    }

    /// The window whose back section is sleeper `first`, `length_m` long (snapped up to a
    /// sleeper, clamped at the track end, where it is pulled back to keep its length).
    pub fn from_first(&self, first: usize) -> WindowPos {
        let sl = &self.sleeper_s;
        let n = self.n();
        let first = first.min(n - 1);
        let target = sl[first] + self.params.length_m - TOL;
        let last = (first + sl[first..].partition_point(|&s| s < target)).min(n - 1);
        if last == n - 1 {
            // Pulled back from the end: the last sleeper at or before s_end − length.
            let back = sl.partition_point(|&s| s <= sl[n - 1] - self.params.length_m + TOL);
            let f = back.saturating_sub(1).min(first);
            return WindowPos { first: f, last };
        }
        WindowPos { first, last }
    }

    /// Arc length of the back section, −∞ at the track start.
    pub fn back_s(&self, p: WindowPos) -> f64 {
        if p.first == 0 {
            f64::NEG_INFINITY
        } else {
            self.sleeper_s[p.first]
        }
    }

    /// Arc length of the front section, +∞ at the track end.
    pub fn front_s(&self, p: WindowPos) -> f64 {
        if p.last + 1 == self.n() {
            f64::INFINITY
        } else {
            self.sleeper_s[p.last]
        }
    }

    fn front_ok(&self, p: WindowPos, lmax: f64) -> bool {
        lmax <= self.front_s(p) - self.params.margin_ahead_m
    }

    fn back_ok(&self, p: WindowPos, lmin: f64) -> bool {
        lmin >= self.back_s(p) + self.params.margin_behind_m
    }

    /// The window to use for loads spanning `[lmin, lmax]` starting from `cur`: `None` if `cur`
    /// covers them with the margins; otherwise `cur` shifted by `shift_m` (whole bays, at
    /// least one) as many times as needed, forwards or backwards. Errors when the loads are
    /// off the meshed track or do not fit between the margins.
    pub fn next(&self, cur: WindowPos, lmin: f64, lmax: f64) -> Result<Option<WindowPos>> {
        if !(lmin.is_finite() && lmax.is_finite()) || lmin < self.s_min - 1e-9 {
            return Err(FeError::OffTrack {
                rail: 0,
                s: lmin,
                s_min: self.s_min,
                s_max: self.s_max,
            });
        }
        if lmax > self.s_max + 1e-9 {
            return Err(FeError::OffTrack {
                rail: 0,
                s: lmax,
                s_min: self.s_min,
                s_max: self.s_max,
            });
        }
        let (f, b) = (self.front_ok(cur, lmax), self.back_ok(cur, lmin));
        if f && b {
            return Ok(None);
        }
        let sl = &self.sleeper_s;
        let step = self.params.shift_m;
        let mut p = cur;
        if !f {
            while !self.front_ok(p, lmax) {
                let target = sl[p.first] + step - TOL;
                let i = sl.partition_point(|&s| s < target).max(p.first + 1);
                let q = self.from_first(i);
                if q == p {
                    break;
                }
                p = q;
            }
        } else {
            while !self.back_ok(p, lmin) && p.first > 0 {
                let target = sl[p.first] - step + TOL;
                let i = sl
                    .partition_point(|&s| s <= target)
                    .saturating_sub(1)
                    .min(p.first - 1);
                p = self.from_first(i);
            }
        }
        if !(self.front_ok(p, lmax) && self.back_ok(p, lmin)) {
            return Err(FeError::WindowTooShort {
                s_min: lmin,
                s_max: lmax,
                back: self.back_s(p),
                front: self.front_s(p),
                max_span: self.params.max_load_span(),
            });
        }
        Ok(Some(p))
    }

    /// Whether node `node` is active in window `p` (strictly between the end sections).
    pub fn node_active(&self, p: WindowPos, node: usize) -> bool {
        let s = self.node_s[node];
        let back = p.first == 0 || s > self.sleeper_s[p.first] + TOL;
        let front = p.last + 1 == self.n() || s < self.sleeper_s[p.last] - TOL;
        back && front
    }
}
