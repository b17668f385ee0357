//! The predictor of the rail kinematics at `t_{n+1}` for the first iteration of a window, per
//! contact point (`zero`, `constant` = `x_n`, `linear` = `2x_n − x_{n−1}`), and the matching
//! of contact points between windows and iterations by position.

use super::config::Predictor;
use crate::contract::{ContactLoad, RailKinematics};

/// Where a contact point is: wheel, rail and position in the rail cross-section.
///
/// Contact points are matched between windows and iterations by *position*, not by their
/// patch number: the vehicle numbers a wheel's patches in order, so when the first of two
/// patches vanishes (a two-point contact zone) the remaining one is renumbered, and a
/// patch-number match would hand it the rail kinematics of a point 30 mm away on the rail
/// head (θ × Δe of tens of µm: thesis §3.5.2 Case 3 diverged at t = 6.95 s that way).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Site {
    wheel: u32,
    rail: u32,
    /// `RailPoint::offset` (lateral, vertical) [m].
    offset: [f64; 2],
}

pub(super) fn site(l: &ContactLoad) -> Site {
    Site {
        wheel: l.wheel,
        rail: l.point.rail,
        offset: l.point.offset,
    }
}

/// Index of the entry at the site nearest to `at` (same wheel and rail, smallest offset
/// distance, first on ties), or of the first entry of the same wheel if none is on that rail.
fn nearest<T>(v: &[T], at: &Site, site_of: impl Fn(&T) -> Site) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, e) in v.iter().enumerate() {
        let s = site_of(e);
        if s.wheel != at.wheel || s.rail != at.rail {
            continue;
        }
        let d = (s.offset[0] - at.offset[0]).powi(2) + (s.offset[1] - at.offset[1]).powi(2);
        if best.is_none_or(|(_, b)| d < b) {
            best = Some((i, d));
        }
    }
    best.map(|(i, _)| i)
        .or_else(|| v.iter().position(|e| site_of(e).wheel == at.wheel))
}

/// The rail kinematics at converged windows, per contact point, for the predictor.
#[derive(Debug, Default)]
pub(super) struct History {
    /// (site, kinematics) at `t_n` (the last converged window's end).
    last: Vec<(Site, RailKinematics)>,
    /// … at `t_{n−1}`.
    prev: Vec<(Site, RailKinematics)>,
}

fn find<'a>(v: &'a [(Site, RailKinematics)], at: &Site) -> Option<&'a (Site, RailKinematics)> {
    nearest(v, at, |e| e.0).map(|i| &v[i])
}

pub(super) fn map3(a: &[f64; 3], b: &[f64; 3], f: impl Fn(f64, f64) -> f64) -> [f64; 3] {
    [f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2])]
}

impl History {
    pub(super) fn predict(&self, p: Predictor, at: &Site) -> RailKinematics {
        let last = find(&self.last, at);
        match (p, last) {
            (Predictor::Zero, _) | (_, None) => RailKinematics::default(),
            (Predictor::Constant, Some((_, x))) => *x,
            // the previous value of the same point: the one nearest to where it was at t_n
            (Predictor::Linear, Some((s, x))) => match find(&self.prev, s) {
                None => *x,
                Some((_, y)) => {
                    let ex = |a: f64, b: f64| 2.0 * a - b;
                    RailKinematics {
                        displacement: map3(&x.displacement, &y.displacement, ex),
                        rotation: map3(&x.rotation, &y.rotation, ex),
                        velocity: map3(&x.velocity, &y.velocity, ex),
                    }
                }
            },
        }
    }

    pub(super) fn push(&mut self, loads: &[ContactLoad], kin: &[RailKinematics]) {
        std::mem::swap(&mut self.last, &mut self.prev);
        self.last.clear();
        self.last
            .extend(loads.iter().zip(kin).map(|(l, k)| (site(l), *k)));
    }
}

/// The guess that the vehicle used at each of the points of `loads`.
///
/// The vehicle was given `guess` at the previous iterate's `points`; it moves each rail
/// cross-section rigidly by the guess of the first point of that wheel and rail (`mb_vehicle`'s
/// `rail_reference_motion`). A load at (nearly) the same place as a previous point saw that
/// point's guess. A load at a *new* place — a patch that appeared in a two-point contact zone —
/// saw the guess of the nearest previous point `j` carried rigidly to the new place; to first
/// order that is `g_j + (x_i − x_{i'})`, where `x_i`, `x_{i'}` are the track's answers at the
/// new load and at the load `i'` that sits where `j` was. Without that correction the new
/// load's residual is the rail cross-section's `θ × Δe` (1e-5 m for θ = 1.1 mrad over the
/// 9 mm between a tread and a flange-root patch), not a coupling error, and relaxing towards it
/// moved that wheel's rail by micrometres. If no load sits at `j`'s place (the old point also
/// vanished) the plain `g_j` is used; with no previous point on that wheel, `fallback`.
pub(super) fn guess_at_loads(
    points: &[ContactLoad],
    guess: &[RailKinematics],
    loads: &[ContactLoad],
    kin: &[RailKinematics],
    out: &mut Vec<RailKinematics>,
    fallback: impl Fn(&Site) -> RailKinematics,
) {
    out.clear();
    for (i, l) in loads.iter().enumerate() {
        let at = site(l);
        let Some(j) = nearest(points, &at, site) else {
            out.push(fallback(&at));
            continue;
        };
        let g = guess[j];
        let pj = site(&points[j]);
        let owner = nearest(loads, &pj, site);
        match owner {
            Some(o) if o != i && site(&loads[o]).rail == at.rail => {
                let d = |a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]| {
                    [c[0] + a[0] - b[0], c[1] + a[1] - b[1], c[2] + a[2] - b[2]]
                };
                out.push(RailKinematics {
                    displacement: d(&kin[i].displacement, &kin[o].displacement, &g.displacement),
                    rotation: g.rotation,
                    velocity: d(&kin[i].velocity, &kin[o].velocity, &g.velocity),
                });
            }
            _ => out.push(g),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::test_support::load;
    use super::*;

    fn kin(z: f64) -> RailKinematics {
        RailKinematics {
            displacement: [0.0, 0.0, z],
            rotation: [1e-3, 0.0, 0.0],
            velocity: [0.0; 3],
        }
    }

    /// Regression (thesis §3.5.2 Case 3 diverged at t = 6.95 s): a wheel in two-point contact
    /// (tread patch 0 at 4 mm, flange-root patch 1 at −31 mm) loses its tread patch, and the
    /// vehicle renumbers the flange-root patch as patch 0. The predictor must continue the
    /// flange-root point's history, not the vanished tread point's.
    #[test]
    fn predictor_follows_a_renumbered_patch_by_position() {
        let mut h = History::default();
        let before = [load(0, 0, 0.004), load(0, 1, -0.031), load(1, 0, 0.002)];
        h.push(&before, &[kin(-1.0e-3), kin(-1.1e-3), kin(-2.0e-3)]);
        h.push(&before, &[kin(-1.2e-3), kin(-1.3e-3), kin(-2.0e-3)]);
        // patch 0 is now the flange-root point (moved 0.2 mm since t_n)
        let after = load(0, 0, -0.0312);
        let p = h.predict(Predictor::Linear, &site(&after));
        // linear extrapolation of the flange-root point: 2 (−1.3) − (−1.1) = −1.5 mm
        assert!((p.displacement[2] + 1.5e-3).abs() < 1e-15, "{p:?}");
        assert_eq!(h.predict(Predictor::Constant, &site(&after)), kin(-1.3e-3));
        // the tread point is still found where it was
        assert_eq!(
            h.predict(Predictor::Constant, &site(&load(0, 0, 0.0041))),
            kin(-1.2e-3)
        );
        // a wheel with no history on that rail falls back to its first entry; none: zero
        assert_eq!(
            h.predict(Predictor::Constant, &site(&load(7, 0, 0.0))),
            RailKinematics::default()
        );
    }
}
