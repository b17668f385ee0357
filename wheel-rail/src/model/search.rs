//! The contact search of one wheel (module docs of [`crate::model`], steps 1–5): the gap
//! function `g(S)` between the wheel circle at profile coordinate `S` and the rail profile in
//! the rail section, the bounded scan for its local minima, their refinement and the choice of
//! the two candidates.

use super::query::{ContactQuery, SectionHint};
use super::result::WheelGeometry;
use super::WheelsetContactModel;
use crate::error::ContactError;
use crate::profile::{RailProfile, WheelProfile};
use coupling::RailKinematics;
use nalgebra::{Matrix3, Vector3};
use track_geometry::{RailFrame, RailGeometry};

/// Per-profile data of the bounded contact search, built once in
/// [`WheelsetContactModel::new`] and never modified (so results cannot depend on history).
#[derive(Clone, Debug)]
pub(super) struct SearchTables {
    /// `F, F', F''` at every grid point `S_k = s_lo + h·k`, `k = 0..=grid_n`: the very values
    /// `WheelProfile::eval` returns there (evaluated with the same expression).
    pub(super) grid_f: Vec<crate::spline::Eval>,
    /// The grid points `S_k = s_lo + h·k` themselves (the same expression, evaluated once: an
    /// integer-to-float conversion and a multiply-add less per visited point).
    pub(super) grid_s: Vec<f64>,
    /// Segment tree over the grid intervals (`leaves` leaves, node 1 = root, children
    /// `2i, 2i+1`): rigorous `[F_min, F_max, F'_min, F'_max]` over the node's S range.
    pub(super) wheel_tree: Vec<[f64; 4]>,
    pub(super) leaves: usize,
    /// Sparse table of rigorous rail slope bounds `[h'_min, h'_max]` over blocks of
    /// `RAIL_BLOCK` m of the rail profile: level `L` (offset `L·rail_nb`) holds the bounds over
    /// `2^L` consecutive blocks starting at each block.
    pub(super) rail_table: Vec<[f64; 2]>,
    pub(super) rail_nb: usize,
    pub(super) rail_y0: f64,
}

/// Width of the rail blocks of the search's slope table [m] (0.5 mm: five spline pieces).
const RAIL_BLOCK: f64 = 5.0e-4;
/// Nodes spanning at most this many grid intervals are scanned point by point.
///
/// With `SCAN_START = 16`: a start node whose sign `dg_sign` cannot prove is scanned as its two
/// halves. (leaf, start) = (8, 16) was chosen by instruction counts on the wheelset poses of
/// the vehicle benchmark against other pairs of powers of two (docs/performance.md): one point
/// evaluation costs about as much as one node test, and smaller nodes rarely decide near a
/// contact. The choice does not change results (tests/search.rs).
const SCAN_LEAF: usize = 8;
/// Size (in grid intervals, a power of two) of the tree nodes the bounded scan starts from.
const SCAN_START: usize = 16;
const _: () = assert!(SCAN_START.is_power_of_two());
/// Depth-first stack of the bounded scan below a start node of at most `SCAN_START` intervals.
const SCAN_STACK: usize = SCAN_START.trailing_zeros() as usize + 1;
/// Margin of the sign test on the bounded `g'` (dimensionless slope): far above the rounding
/// of the evaluated `g'` (~1e-15 for slopes of order 1), far below any slope that matters.
const SIGN_MARGIN: f64 = 1e-9;

impl SearchTables {
    pub(super) fn build(
        wheel: &WheelProfile,
        rail: &RailProfile,
        s_lo: f64,
        h: f64,
        grid_n: usize,
    ) -> Self {
        let grid_s: Vec<f64> = (0..=grid_n).map(|k| s_lo + h * k as f64).collect();
        let grid_f = grid_s.iter().map(|&s| wheel.eval(s)).collect();
        let leaves = grid_n.next_power_of_two();
        let empty = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        let mut wheel_tree = vec![empty; 2 * leaves];
        for j in 0..grid_n {
            let (f, d) = wheel.bounds(s_lo + h * j as f64, s_lo + h * (j + 1) as f64);
            wheel_tree[leaves + j] = [f[0], f[1], d[0], d[1]];
        }
        for i in (1..leaves).rev() {
            let (a, b) = (wheel_tree[2 * i], wheel_tree[2 * i + 1]);
            wheel_tree[i] = [
                a[0].min(b[0]),
                a[1].max(b[1]),
                a[2].min(b[2]),
                a[3].max(b[3]),
            ];
        }
        let (y0, y1) = (rail.y_min(), rail.y_max());
        let rail_nb = (((y1 - y0) / RAIL_BLOCK).ceil() as usize).max(1);
        let mut levels = 1;
        while (1usize << levels) <= rail_nb {
            levels += 1;
        }
        let mut rail_table = vec![[f64::INFINITY, f64::NEG_INFINITY]; levels * rail_nb];
        for i in 0..rail_nb {
            let a = y0 + RAIL_BLOCK * i as f64;
            let b = (y0 + RAIL_BLOCK * (i + 1) as f64).min(y1);
            rail_table[i] = rail.bounds(a, b).1;
        }
        for l in 1..levels {
            let half = 1usize << (l - 1);
            for i in 0..rail_nb {
                let a = rail_table[(l - 1) * rail_nb + i];
                let b = if i + half < rail_nb {
                    rail_table[(l - 1) * rail_nb + i + half]
                } else {
                    a
                };
                rail_table[l * rail_nb + i] = [a[0].min(b[0]), a[1].max(b[1])];
            }
        }
        SearchTables {
            grid_f,
            grid_s,
            wheel_tree,
            leaves,
            rail_table,
            rail_nb,
            rail_y0: y0,
        }
    }

    /// Rigorous bounds of the rail slope `h'(y)` (as evaluated, linear continuation included)
    /// for `y ∈ [ya, yb]`.
    #[inline]
    pub(super) fn rail_slope(&self, ya: f64, yb: f64) -> [f64; 2] {
        let nb = self.rail_nb;
        // Multiplying by the rounded reciprocal moves u by ~1e-16 relative: covered by the
        // 1 nm widening of the query interval (crate::model::WheelsetContactModel::dg_sign).
        let idx = |y: f64| {
            let u = (y - self.rail_y0) * (1.0 / RAIL_BLOCK);
            if u <= 0.0 {
                0
            } else {
                // (Through i64: the same index for the positive `u` here, and a cheaper
                // conversion than the unsigned one without AVX-512.)
                (u as i64 as usize).min(nb - 1)
            }
        };
        let (i0, i1) = (idx(ya), idx(yb));
        let len = i1 - i0 + 1;
        let l = (usize::BITS - 1 - len.leading_zeros()) as usize;
        let a = self.rail_table[l * nb + i0];
        let b = self.rail_table[l * nb + i1 + 1 - (1 << l)];
        [a[0].min(b[0]), a[1].max(b[1])]
    }
}

/// Local minima of the gap found by the scan: `(bracket start, grid estimate of g)`, at most
/// `MAX_MINIMA` (the deepest are kept).
pub(super) struct MinimaList {
    m: [(f64, f64); MAX_MINIMA],
    n: usize,
}

impl MinimaList {
    fn push(&mut self, s: f64, g: f64) {
        if self.n < MAX_MINIMA {
            self.m[self.n] = (s, g);
            self.n += 1;
        } else if let Some(worst) =
            (0..MAX_MINIMA).max_by(|&a, &b| self.m[a].1.total_cmp(&self.m[b].1))
        {
            if g < self.m[worst].1 {
                self.m[worst] = (s, g);
            }
        }
    }
}

/// Which grid scan [`WheelsetContactModel::wheel_geometry`] uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Scan {
    /// Interval bounds skip the grid points where the sign of `g'` is proven.
    Bounded,
    /// Every grid point (the reference).
    Exhaustive,
}

/// Per-wheel linear maps of the search (see module docs).
#[derive(Clone, Copy, Debug)]
pub(super) struct WheelSetup {
    pub(super) sigma: f64,
    pub(super) l0: f64,
    pub(super) ls: f64,
    pub(super) lf: f64,
    pub(super) v0: f64,
    pub(super) vs: f64,
    pub(super) vf: f64,
    pub(super) rail_off: f64,
    pub(super) disp_n: f64,
    pub(super) rail_dv: f64,
    pub(super) tilt: f64,
}

#[derive(Clone, Copy, Debug, Default)]
pub(super) struct GapEval {
    pub(super) g: f64,
    pub(super) dg: f64,
    pub(super) ddg: f64,
    pub(super) l: f64,
    pub(super) dl: f64,
    pub(super) dv: f64,
    pub(super) ddl: f64,
    pub(super) ddv: f64,
    pub(super) f: f64,
    pub(super) rail_h: f64,
    pub(super) rail_slope: f64,
    pub(super) rail_curv: f64,
}

pub(super) const MAX_MINIMA: usize = 8;

/// Newton step below which the refinement of a minimum stops [m] (after taking the step):
/// the contact point is then within ~1e-9 m of the root of `g'`, three orders below the
/// vehicle integrator's 1e-6 m error tolerance, and the rolling radius within `|F'|·1e-9`
/// ≈ 3e-11 m (`WheelsetContactModel::refine`).
const NEWTON_TOL: f64 = 1e-9;

/// The interval `{c·x : x ∈ [a, b]}` as `(lo, hi)`.
#[inline]
pub(super) fn span(c: f64, a: f64, b: f64) -> (f64, f64) {
    let (x, y) = (c * a, c * b);
    if x <= y {
        (x, y)
    } else {
        (y, x)
    }
}

/// Relative lateral curvature `B = ½(κ_w + κ_r)` at a gap evaluation, before clamping (profile
/// curvatures in the rail section, convex positive).
#[inline]
pub(super) fn lateral_curvature(e: &GapEval) -> f64 {
    let kr = -e.rail_curv / crate::pow_1_5(1.0 + e.rail_slope * e.rail_slope);
    let kw =
        e.dl.signum() * (e.dl * e.ddv - e.dv * e.ddl) / crate::pow_1_5(e.dl * e.dl + e.dv * e.dv);
    0.5 * (kr + kw)
}

impl WheelsetContactModel {
    pub(super) fn setup(
        &self,
        side: usize,
        sec: &RailFrame,
        spacing: f64,
        rail: &RailKinematics,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
    ) -> Option<WheelSetup> {
        let p = &self.params;
        let sigma = if side == 0 { 1.0 } else { -1.0 };
        let e_y: Vector3<f64> = rotation.column(1).into();
        let c_datum = position + e_y * (sigma * p.datum_half_distance);
        let u = sec.b;
        let wv = u - e_y * u.dot(&e_y);
        let wn = wv.norm();
        if wn < 1e-6 {
            return None;
        }
        let w = wv / wn;
        let d0 = c_datum - sec.position - w * p.nominal_radius;
        let disp = Vector3::from(rail.displacement);
        let rot = Vector3::from(rail.rotation);
        let rho = sigma;
        let rail_off = rho * (0.5 * p.gauge - 0.5 * spacing - self.rail.gauge_point_y);
        Some(WheelSetup {
            sigma,
            l0: sec.n.dot(&d0),
            ls: sigma * sec.n.dot(&e_y),
            lf: -sec.n.dot(&w),
            v0: sec.b.dot(&d0),
            vs: sigma * sec.b.dot(&e_y),
            vf: -sec.b.dot(&w),
            rail_off: rail_off + sec.n.dot(&disp),
            disp_n: sec.n.dot(&disp),
            rail_dv: sec.b.dot(&disp),
            tilt: sec.t.dot(&rot),
        })
    }

    #[inline]
    pub(super) fn gap(&self, w: &WheelSetup, s: f64) -> GapEval {
        self.gap_with(w, s, self.wheel.eval(s))
    }

    /// The gap at grid point `k` (`S = s_lo + h·k`), with the tabulated wheel profile values
    /// (bit-identical to `gap(w, s_lo + h·k)`).
    #[inline]
    pub(super) fn gap_grid(&self, w: &WheelSetup, k: usize) -> GapEval {
        self.gap_with(w, self.search.grid_s[k], self.search.grid_f[k])
    }

    #[inline]
    pub(super) fn gap_with(&self, w: &WheelSetup, s: f64, f: crate::spline::Eval) -> GapEval {
        let l = w.l0 + w.ls * s + w.lf * f.f;
        let v = w.v0 + w.vs * s + w.vf * f.f;
        let dl = w.ls + w.lf * f.d1;
        let dv = w.vs + w.vf * f.d1;
        let ddl = w.lf * f.d2;
        let ddv = w.vf * f.d2;
        let rho = w.sigma;
        let yp = rho * (l - w.rail_off);
        let h = self.rail.eval(yp);
        let rail_h = h.f + w.rail_dv + w.tilt * l;
        let rail_slope = rho * h.d1 + w.tilt;
        let rail_curv = h.d2;
        GapEval {
            g: v - rail_h,
            dg: dv - rail_slope * dl,
            ddg: ddv - rail_curv * dl * dl - rail_slope * ddl,
            l,
            dl,
            dv,
            ddl,
            ddv,
            f: f.f,
            rail_h,
            rail_slope,
            rail_curv,
        }
    }

    /// Highest gap between two minima at `sa` (gap `ga`) and `sb` (gap `gb`): the larger end
    /// value and the gap at every search-grid point strictly between (a continuous function of
    /// the pose, which tends to `ga` when the minimum at `sa` merges with its maximum).
    pub(super) fn barrier(&self, w: &WheelSetup, sa: f64, sb: f64, ga: f64, gb: f64) -> f64 {
        let (lo, hi) = if sa < sb { (sa, sb) } else { (sb, sa) };
        let h = self.grid_h;
        let k0 = ((lo - self.s_lo) / h).floor() as i64 + 1;
        let k1 = ((hi - self.s_lo) / h).ceil() as i64 - 1;
        let mut m = ga.max(gb);
        let mut k = k0.max(0);
        while k <= k1.min(self.grid_n as i64) {
            let s = self.s_lo + h * k as f64;
            if s > lo && s < hi {
                // Gap only (same expression as `gap_grid(w, k).g`, inlined without the
                // derivatives).
                m = m.max(self.gap_slope_grid(w, k as usize).0);
            }
            k += 1;
        }
        m
    }

    /// Safeguarded Newton on `g'(S) = 0` inside `[lo, hi]`, from `s0`: the root and the gap
    /// evaluation there.
    ///
    /// Each iterate narrows the bracket of the sign change of `g'`; a Newton step that leaves
    /// the bracket (or `g'' ≤ 0`) is replaced by bisection. A Newton step shorter than
    /// [`NEWTON_TOL`] is taken and ends the iteration: the error after it is far below the
    /// step at a simple root (quadratic convergence) and about equal to it at a double root
    /// (the error halves per step), so the point is within ~1e-9 m of the root of `g'`;
    /// the gap error `g''·e²/2` is then below 1e-14 m for `g'' < 2e4 1/m` (S1002/UIC60: ≲ 40 1/m).
    /// Bisection steps end it when they are shorter than 1e-12 m.
    pub(super) fn refine(&self, w: &WheelSetup, s0: f64, lo: f64, hi: f64) -> (f64, GapEval) {
        let (mut lo, mut hi) = (lo, hi);
        let mut s = s0;
        for _ in 0..30 {
            let e = self.gap(w, s);
            // Keep a bracket of the sign change of g'.
            if e.dg > 0.0 {
                hi = s;
            } else {
                lo = s;
            }
            let newton = if e.ddg > 0.0 {
                s - e.dg / e.ddg
            } else {
                f64::NAN
            };
            // (Closed bracket for the last step: a converged iterate can sit on a bracket end,
            // e.g. when the rounded g' there is +1e-17.)
            if newton >= lo && newton <= hi && (newton - s).abs() < NEWTON_TOL {
                return (newton, self.gap(w, newton));
            }
            let next = if newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            if (next - s).abs() < 1e-12 {
                return (next, self.gap(w, next));
            }
            s = next;
        }
        (s, self.gap(w, s))
    }

    /// Contact geometry of wheel `side` (0 left, 1 right) of the queried wheelset (up to two
    /// candidates), for any gap sign.
    ///
    /// The grid scan is the bounded one (see [`Self::wheel_geometry_exhaustive`] for the
    /// reference): it gives bit-identical results.
    pub fn wheel_geometry<G: RailGeometry + ?Sized>(
        &self,
        q: &ContactQuery<'_, G>,
        side: usize,
    ) -> Result<WheelGeometry, ContactError> {
        self.wheel_geometry_impl(q, side, None, Scan::Bounded)
    }

    /// As [`Self::wheel_geometry`], with the plain scan that evaluates `g'` at every grid
    /// point: the reference of the bounded scan (tests, benchmarks). Same result, bit for bit.
    pub fn wheel_geometry_exhaustive<G: RailGeometry + ?Sized>(
        &self,
        q: &ContactQuery<'_, G>,
        side: usize,
    ) -> Result<WheelGeometry, ContactError> {
        self.wheel_geometry_impl(q, side, None, Scan::Exhaustive)
    }

    /// Exhaustive scan of grid points `k_lo..=k_hi` for sign changes − → + of `g'` (ends
    /// included when `g` rises inward).
    pub(super) fn scan_exhaustive(
        &self,
        w: &WheelSetup,
        k_lo: usize,
        k_hi: usize,
        list: &mut MinimaList,
    ) {
        let h = self.grid_h;
        let first = self.gap_grid(w, k_lo);
        if k_lo == 0 && first.dg > 0.0 {
            list.push(self.s_lo, first.g);
        }
        let (mut g_prev, mut dg_prev) = (first.g, first.dg);
        for k in k_lo + 1..=k_hi {
            let e = self.gap_grid(w, k);
            if dg_prev <= 0.0 && e.dg > 0.0 {
                list.push(self.s_lo + h * (k - 1) as f64, g_prev.min(e.g));
            }
            g_prev = e.g;
            dg_prev = e.dg;
        }
        if k_hi == self.grid_n && dg_prev <= 0.0 {
            list.push(self.s_lo + h * (self.grid_n - 1) as f64, g_prev);
        }
    }

    /// Rigorous bounds `(m₁, m₂)` of the rail slope in the wheel's section coordinates,
    /// `m = ρ·h'(y) + tilt`, over wheel profile points with `S ∈ [sa, sb]` and `F ∈ [flo, fhi]`:
    /// the lateral position `ℓ = l0 + ls·S + lf·F` lies in an interval, hence the rail profile
    /// coordinate `y = ρ(ℓ − rail_off)` (widened by 1 nm for the rounding of ℓ) and, from the
    /// sparse table, `h'(y)`. Used by the scan's sign test ([`Self::dg_sign`]) and by the
    /// conformal-valley shortcut.
    #[inline]
    pub(super) fn rail_slope_bounds(
        &self,
        w: &WheelSetup,
        sa: f64,
        sb: f64,
        flo: f64,
        fhi: f64,
    ) -> (f64, f64) {
        let (s1, s2) = span(w.ls, sa, sb);
        let (f1, f2) = span(w.lf, flo, fhi);
        let (lmin, lmax) = (w.l0 + s1 + f1, w.l0 + s2 + f2);
        let (ya, yb) = if w.sigma > 0.0 {
            (lmin - w.rail_off, lmax - w.rail_off)
        } else {
            (w.rail_off - lmax, w.rail_off - lmin)
        };
        let [hlo, hhi] = self.search.rail_slope(ya - 1e-9, yb + 1e-9);
        if w.sigma > 0.0 {
            (hlo + w.tilt, hhi + w.tilt)
        } else {
            (-hhi + w.tilt, -hlo + w.tilt)
        }
    }

    /// Rigorous sign of `g'` over the S range of grid points `ka..=kb` of wheel tree node
    /// `node`: `Some(true)` if `g' > 0` everywhere, `Some(false)` if `g' < 0` everywhere, `None`
    /// if undecided.
    ///
    /// With `F ∈ [F₋, F₊]`, `F' ∈ [D₋, D₊]` over the node (exact spline bounds), the lateral
    /// position `ℓ = l0 + ls·S + lf·F` lies in an interval, hence the rail profile coordinate and
    /// (sparse table) the rail slope `m = ρ·h'(y) + tilt`; then
    /// `g' = (vs + vf·F') − m·(ls + lf·F')` is bounded by interval arithmetic.
    #[inline]
    pub(super) fn dg_sign(
        &self,
        w: &WheelSetup,
        node: usize,
        ka: usize,
        kb: usize,
    ) -> Option<bool> {
        let [flo, fhi, dlo, dhi] = self.search.wheel_tree[node];
        let (sa, sb) = (self.search.grid_s[ka], self.search.grid_s[kb]);
        let (m1, m2) = self.rail_slope_bounds(w, sa, sb, flo, fhi);
        let (a1, a2) = span(w.vf, dlo, dhi);
        let (a1, a2) = (w.vs + a1, w.vs + a2);
        let (b1, b2) = span(w.lf, dlo, dhi);
        let (b1, b2) = (w.ls + b1, w.ls + b2);
        let (p1, p2, p3, p4) = (m1 * b1, m1 * b2, m2 * b1, m2 * b2);
        let mb_lo = p1.min(p2).min(p3.min(p4));
        let mb_hi = p1.max(p2).max(p3.max(p4));
        let (glo, ghi) = (a1 - mb_hi, a2 - mb_lo);
        if glo > SIGN_MARGIN {
            Some(true)
        } else if ghi < -SIGN_MARGIN {
            Some(false)
        } else {
            None
        }
    }

    /// The bounded scan: the same minima, in the same order and with the same values, as
    /// [`Self::scan_exhaustive`], but grid points are only evaluated where the sign of `g'` is
    /// not proven by [`Self::dg_sign`] on the wheel tree's nodes (depth-first, left to right).
    /// Sign changes can only sit at evaluated points or at the border between runs, where
    /// both neighbours' gaps are evaluated to form the same estimate as the exhaustive scan.
    pub(super) fn scan_bounded(
        &self,
        w: &WheelSetup,
        k_lo: usize,
        k_hi: usize,
        list: &mut MinimaList,
    ) {
        let sk = |k: usize| self.search.grid_s[k];
        // Last point with known sign: (index, dg > 0, exact g if evaluated).
        let mut last: Option<(usize, bool, Option<f64>)> = None;
        // Start from the tree nodes of `SCAN_START` intervals covering the range, left to right
        // (the levels above are too wide to decide anything on a rail head); below each, a
        // depth-first search (each split pops one node and pushes two of half the size, so the
        // stack holds at most `1 + log2(SCAN_START)` nodes: `SCAN_STACK`; a small array, as
        // zeroing a large one cost more than the whole scan of a rail head).
        let leaves = self.search.leaves;
        let size = SCAN_START.min(leaves);
        let level_first = leaves / size;
        let mut stack = [(0usize, 0usize, 0usize); SCAN_STACK];
        // Account for point k with sign `pos` (gap `g` if evaluated).
        let mut visit =
            |k: usize, pos: bool, g: Option<f64>, last: &mut Option<(usize, bool, Option<f64>)>| {
                match *last {
                    None => {
                        if k_lo == 0 && pos {
                            let g = g.unwrap_or_else(|| self.gap_grid(w, k).g);
                            list.push(self.s_lo, g);
                        }
                    }
                    Some((_, lpos, lg)) => {
                        if !lpos && pos {
                            let gp = lg.unwrap_or_else(|| self.gap_grid(w, k - 1).g);
                            let g = g.unwrap_or_else(|| self.gap_grid(w, k).g);
                            list.push(sk(k - 1), gp.min(g));
                        }
                    }
                }
                *last = Some((k, pos, g));
            };
        for j in k_lo / size..=(k_hi - 1) / size {
            stack[0] = (level_first + j, j * size, (j + 1) * size);
            let mut sp = 1;
            while sp > 0 {
                sp -= 1;
                let (node, a, b) = stack[sp];
                let (ca, cb) = (a.max(k_lo), b.min(k_hi));
                if ca >= cb {
                    continue;
                }
                let k_first = last.map_or(ca, |l| l.0 + 1).max(ca);
                if k_first > cb {
                    continue;
                }
                if b - a > SCAN_LEAF {
                    match self.dg_sign(w, node, ca, cb) {
                        Some(pos) => {
                            // Only the first new point can start a sign change; the run ends at cb.
                            visit(k_first, pos, None, &mut last);
                            if cb > k_first {
                                last = Some((cb, pos, None));
                            }
                        }
                        None => {
                            let mid = (a + b) / 2;
                            stack[sp] = (2 * node + 1, mid, b);
                            stack[sp + 1] = (2 * node, a, mid);
                            sp += 2;
                        }
                    }
                } else {
                    for k in k_first..=cb {
                        let e = self.gap_grid(w, k);
                        visit(k, e.dg > 0.0, Some(e.g), &mut last);
                    }
                }
            }
        }
        if let Some((k, pos, g)) = last {
            if k == self.grid_n && k_hi == self.grid_n && !pos {
                let g = g.unwrap_or_else(|| self.gap_grid(w, k).g);
                list.push(sk(self.grid_n - 1), g);
            }
        }
    }

    /// [`Self::wheel_geometry`] with the given scan; the section search starts from the
    /// prediction of `hint` when given (and updates it), else from the query's `s_hint`.
    pub(super) fn wheel_geometry_impl<G: RailGeometry + ?Sized>(
        &self,
        q: &ContactQuery<'_, G>,
        side: usize,
        hint: Option<&mut SectionHint>,
        scan: Scan,
    ) -> Result<WheelGeometry, ContactError> {
        let (track, rails, wheelset, t) = (q.track, q.rails, q.wheelset, q.t);
        let (position, rotation) = (&q.state.position, &q.state.rotation);
        let p = &self.params;
        let wheel_id = 2 * wheelset + side as u32;
        let sigma = if side == 0 { 1.0 } else { -1.0 };
        let e_y: Vector3<f64> = rotation.column(1).into();
        let c_datum = position + e_y * (sigma * p.datum_half_distance);
        let sec = match hint {
            Some(h) => {
                let sec = track.section_near(side as u32, &c_datum, h.predict(&c_datum, q.s_hint));
                *h = SectionHint {
                    s: sec.s,
                    p: c_datum,
                    t: sec.t,
                };
                sec
            }
            None => track.section_near(side as u32, &c_datum, q.s_hint),
        };
        let rk = rails.at(wheel_id, side as u32, sec.s, t);
        if !rk.is_finite() {
            return Err(ContactError::NonFinite {
                wheelset,
                wheel: wheel_id,
                what: "rail kinematics",
            });
        }
        let w = self
            .setup(side, &sec, track.rail_spacing(), &rk, position, rotation)
            .ok_or(ContactError::DegeneratePose { wheelset })?;

        // Grid scan for local minima by sign changes of g'(S) (exact spline derivative), which
        // also catches shallow minima between grid points; ends count when g rises inward.
        // No allocation (fixed array).
        let mut list = MinimaList {
            m: [(0.0f64, f64::INFINITY); MAX_MINIMA],
            n: 0,
        };
        let h = self.grid_h;
        // Scan only the part of the wheel profile that lies over the rail head (kept profile
        // range ± 3 mm): outside it there is no rail to touch. ℓ(S) ≈ l0 + ls·S + lf·F(S), with
        // |F| ≤ 40 mm bounding the lf term.
        let (k_lo, k_hi) = {
            let (ya, yb) = (self.rail.y_min(), self.rail.y_max());
            let (la, lb) = (w.rail_off + w.sigma * ya, w.rail_off + w.sigma * yb);
            let margin = 3e-3 + 0.04 * w.lf.abs();
            if w.ls.abs() > 0.5 {
                let (sa, sb) = ((la - w.l0) / w.ls, (lb - w.l0) / w.ls);
                let (smin, smax) = (
                    sa.min(sb) - margin / w.ls.abs(),
                    sa.max(sb) + margin / w.ls.abs(),
                );
                let k0 = ((smin - self.s_lo) / h).floor().max(0.0) as usize;
                let k1 = (((smax - self.s_lo) / h).ceil().max(0.0) as usize).min(self.grid_n);
                if k1 > k0 + 1 {
                    (k0, k1)
                } else {
                    return Err(ContactError::NoContact { wheel: wheel_id });
                }
            } else {
                (0, self.grid_n)
            }
        };
        match scan {
            Scan::Bounded => self.scan_bounded(&w, k_lo, k_hi, &mut list),
            Scan::Exhaustive => self.scan_exhaustive(&w, k_lo, k_hi, &mut list),
        }
        let (minima, nmin) = (list.m, list.n);
        if nmin == 0 {
            return Err(ContactError::NoContact { wheel: wheel_id });
        }
        let s_hi = self.s_lo + h * self.grid_n as f64;
        // Refine every bracketed minimum (near-conformal treads have several shallow minima
        // within µm of each other, so grid values cannot rank them), then take the lowest as the
        // primary and the lowest one at least `min_separation` away as the secondary.
        let mut refined = [(0.0f64, f64::INFINITY); MAX_MINIMA];
        // The gap evaluation at each refined minimum (reused by its candidate).
        let mut refined_e = [GapEval::default(); MAX_MINIMA];
        for i in 0..nmin {
            let lo = minima[i].0;
            let hi = (lo + h).min(s_hi);
            let (s, e) = self.refine(&w, 0.5 * (lo + hi), lo, hi);
            refined_e[i] = e;
            refined[i] = (s, e.g);
        }
        let mut i1 = 0;
        for i in 1..nmin {
            if refined[i].1 < refined[i1].1 {
                i1 = i;
            }
        }
        // Effective gap of every other minimum: its depth below the barrier (the highest gap
        // on the way) to the nearest deeper minimum on either side, i.e. its topological
        // persistence, capped by its own depth: `g_eff = max(g, g − g_barrier)`. A shallow
        // minimum that merges with its neighbouring maximum (fold of g(S) on the
        // near-conformal S1002/UIC60 tread) then unloads continuously instead of dropping a
        // loaded patch at once, and two minima of equal depth swap roles without a jump. With
        // a positive barrier (separate interference regions, e.g. tread + flange) g_eff = g.
        let mut g_eff = [f64::INFINITY; MAX_MINIMA];
        // The barrier between minimum `i` and the primary `i1`, when computed here (reused for
        // the pair below: the same grid points in the same order).
        let mut barrier_to_primary = [None; MAX_MINIMA];
        for i in 0..nmin {
            if i == i1 {
                g_eff[i] = refined[i].1;
                continue;
            }
            let (si, gi) = refined[i];
            // Only the nearest deeper minimum on each side matters: a farther one on the same
            // side spans a superset of grid points with the same end term max(g_i, g_j) = g_i,
            // so its barrier is at least as high and the minimum over all deeper ones is the
            // minimum over these two (same value, fewer grid evaluations).
            let (mut left, mut right): (Option<usize>, Option<usize>) = (None, None);
            for j in 0..nmin {
                if j == i || !(refined[j].1 < gi || (refined[j].1 == gi && j < i)) {
                    continue;
                }
                let sj = refined[j].0;
                if sj <= si {
                    if left.is_none_or(|l| sj > refined[l].0) {
                        left = Some(j);
                    }
                } else if right.is_none_or(|r| sj < refined[r].0) {
                    right = Some(j);
                }
            }
            let mut barrier = f64::INFINITY;
            for j in [left, right].into_iter().flatten() {
                let b = self.barrier(&w, si, refined[j].0, gi, refined[j].1);
                if j == i1 {
                    barrier_to_primary[i] = Some(b);
                }
                barrier = barrier.min(b);
            }
            g_eff[i] = gi.max(gi - barrier);
        }
        let mut i2: Option<usize> = None;
        for i in 0..nmin {
            if i != i1
                && (refined[i].0 - refined[i1].0).abs() >= p.min_separation
                && i2.is_none_or(|j| g_eff[i] < g_eff[j])
            {
                i2 = Some(i);
            }
        }
        if !refined[i1].1.is_finite() {
            return Err(ContactError::NonFinite {
                wheelset,
                wheel: wheel_id,
                what: "contact gap",
            });
        }
        // Candidate at minimum `i` (at `s`, gap `g`), moved towards its valley centroid where
        // the valley is conformal (step 6; `partner`: the other candidate and its load share).
        let make = |i: usize, partner: Option<(f64, f64)>| {
            let (s, g) = refined[i];
            let e = refined_e[i];
            match self.conformal_blend(&w, s, g, &e, partner) {
                None => self.candidate(&w, &sec, s, &e, position, rotation, sigma, None),
                Some(b) => {
                    let s_star = s + b.lambda * (b.s_c - s);
                    let e_star = self.gap(&w, s_star);
                    self.candidate(
                        &w,
                        &sec,
                        s_star,
                        &e_star,
                        position,
                        rotation,
                        sigma,
                        Some(b),
                    )
                }
            }
        };
        let mut out = [None, None];
        match i2 {
            Some(j) => {
                let (sa, sb) = (refined[i1].0, refined[j].0);
                let (ga, gb) = (refined[i1].1, refined[j].1);
                // `barrier` is symmetric in its two minima (sorted ends, the same grid points),
                // except for its start value `ga.max(gb)` when `ga == gb` (±0): reuse the value
                // computed for `g_eff` only when the two gaps differ.
                let gbar = match barrier_to_primary[j] {
                    Some(b) if ga != gb => b,
                    _ => self.barrier(&w, sa, sb, ga, gb),
                };
                // Load shares of the two minima (the depth split below; with separate
                // interference regions, gbar ≥ 0, the full depths): they taper each valley
                // window towards the other minimum, continuously as either one folds away.
                let (qa, qb) = (gbar.min(0.0) - ga, gbar.min(0.0) - gb);
                let (share_a, share_b) = if qa + qb > 0.0 {
                    (qa / (qa + qb), qb / (qa + qb))
                } else {
                    (0.5, 0.5)
                };
                let mut primary = make(i1, Some((sb, share_b)));
                let mut second = make(j, Some((sa, share_a)));
                // The gap stays the minimum's (the rigid approach; the valley centroid only
                // places the point, the normal and the curvatures).
                primary.gap = ga;
                second.gap = gb;
                // Two minima of one connected interference region (negative barrier g_b
                // between them): each gets its own depth below the barrier, p = g_b − g, plus
                // a share of the common depth −g_b in proportion to p. Continuous when the
                // shallower minimum folds away (p → 0), when the two swap roles (symmetric),
                // and when the barrier crosses zero (back to the full depths −g).
                if gbar < 0.0 {
                    let (pa, pb) = (gbar - ga, gbar - gb);
                    let tot = pa + pb;
                    let (fa, fb) = if tot > 0.0 {
                        (pa / tot, pb / tot)
                    } else {
                        (0.5, 0.5)
                    };
                    primary.gap = -(pa - gbar * fa);
                    second.gap = -(pb - gbar * fb);
                }
                let (tread, flange) = if sa > sb {
                    (primary, second)
                } else {
                    (second, primary)
                };
                out[0] = Some(tread);
                out[1] = Some(flange);
            }
            None => {
                let (s, g) = refined[i1];
                let slot = if s < p.flange_zone_start { 1 } else { 0 };
                let mut c = make(i1, None);
                c.gap = g;
                out[slot] = Some(c);
            }
        }
        Ok(WheelGeometry {
            candidates: out,
            rail: rk,
            section_s: sec.s,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Plain Newton on `g'` from `s0`, no safeguard: `Some(root)` if it converges (step below
    /// 1e-14 m) without leaving `[lo, hi]`.
    fn plain_newton(
        m: &WheelsetContactModel,
        w: &WheelSetup,
        s0: f64,
        lo: f64,
        hi: f64,
    ) -> Option<f64> {
        let mut x = s0;
        for _ in 0..60 {
            let g = m.gap(w, x);
            if !(g.ddg > 0.0) {
                return None;
            }
            let step = g.dg / g.ddg;
            x -= step;
            if !(lo..=hi).contains(&x) {
                return None;
            }
            if step.abs() < 1e-14 {
                return Some(x);
            }
        }
        None
    }

    /// Regression: the refinement must not throw away a converged Newton iterate. When Newton
    /// from the bracket midpoint reaches the root with a last step in [1e-12, 1e-8] m, the
    /// next iterate sits on the root and its rounded `g'` (±1e-17) can make it a bracket end;
    /// the next Newton point then equals it and fails a strict "inside the bracket" test, and
    /// bisection of a bracket still ~0.5 mm wide goes on to another minimum of the same 1 mm
    /// grid bracket (the flat S1002/UIC60 1:40 tread holds two there, 0.24 mm apart). A
    /// Newton step below `NEWTON_TOL` ends the iteration.
    ///
    /// The cases are wheel poses of the vehicle benchmark where the defect showed, with the
    /// result the defective refinement gave (`old`). Reference: plain Newton from the midpoint
    /// (it converges inside the bracket for all of them); the refinement must return that root
    /// to 2e-9 m (the accepted step bounds the remaining error; doubled for margin), where the
    /// defective one was ≥ 0.19 mm off.
    #[test]
    fn refinement_keeps_the_root_newton_converged_to() {
        let m = crate::ContactModelConfig::manchester()
            .build(std::path::Path::new("."))
            .expect("model");
        let (lo, hi) = (-7.8426153846154e-3, -6.845076923076938e-3);
        // (sigma, l0, ls, lf, v0, vs, vf, old result)
        let cases = [
            (
                -1.0,
                4.5327971354036656e-5,
                -1.0,
                -0.0,
                -9.999999999998899e-5,
                -0.0,
                -1.0,
                -7.6086265977839615e-3,
            ),
            (
                -1.0,
                2.490710155222491e-4,
                -0.9999999948652435,
                -4.612656341743289e-5,
                -2.432210765640703e-4,
                4.612656360521075e-5,
                -0.9999999989361702,
                -7.13481571418231e-3,
            ),
            (
                -1.0,
                3.641751354308172e-5,
                -0.9999996261230057,
                -2.3908569216230975e-4,
                -2.4287019498273253e-4,
                2.3908577471767138e-4,
                -0.9999999714189959,
                -7.652944451674647e-3,
            ),
            (
                1.0,
                -5.587406856017415e-5,
                0.9999998236684369,
                -2.4309299158670937e-4,
                -2.396081457251916e-4,
                -2.4309302726898744e-4,
                -0.9999999704528896,
                -7.569889234555224e-3,
            ),
        ];
        for (sigma, l0, ls, lf, v0, vs, vf, old) in cases {
            let w = WheelSetup {
                sigma,
                l0,
                ls,
                lf,
                v0,
                vs,
                vf,
                rail_off: sigma * 0.01053952310876384,
                disp_n: 0.0,
                rail_dv: 0.0,
                tilt: 0.0,
            };
            let mid = 0.5 * (lo + hi);
            let root = plain_newton(&m, &w, mid, lo, hi).expect("Newton converges");
            assert!(
                (root - old).abs() > 1.9e-4,
                "l0 {l0}: not a case of the defect"
            );
            let (s, e) = m.refine(&w, mid, lo, hi);
            assert!((s - root).abs() < 2e-9, "l0 {l0}: refined {s}, root {root}");
            assert_eq!(e.g, m.gap(&w, s).g);
        }
    }
}
