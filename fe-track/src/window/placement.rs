//! Where the moving window lies on the mesh: its end cross-sections (sleepers), which nodes it
//! integrates, and where it moves when the loads approach its margins (`window` module docs).

use crate::config::WindowParams;
use crate::error::{FeError, Result};
use crate::mesh::{Mesh, NodeKind};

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
    pub fn starting_at(&self, first: usize) -> WindowPos {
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
                let q = self.starting_at(i);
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
                p = self.starting_at(i);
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
