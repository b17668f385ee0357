//! The rail geometry database of thesis Annex A, Table A.1, and its queries.

use std::fmt::Write as _;
use std::path::Path;

use nalgebra::Vector3;

use crate::irregularities::{Irregularities, IrregularityConfig};
use crate::layout::{LayoutConfig, ResolvedElement, DEFAULT_RAIL_INCLINATION};
use crate::rail::RailFrame;
use crate::GeometryError;

type V3 = Vector3<f64>;

/// Result of projecting a point onto a rail: the cross-section whose normal plane (the plane
/// through the rail point orthogonal to the rail tangent `t`) contains the point, and the point's
/// offsets in that plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Projection {
    /// Centreline arc length of the cross-section \[m\].
    pub s: f64,
    /// Offset along the rail frame's `n` (positive to the left) \[m\].
    pub lateral: f64,
    /// Offset along the rail frame's `b` (positive up) \[m\].
    pub vertical: f64,
}

/// One Table A.1 sample of one rail.
#[derive(Debug, Clone, Copy, PartialEq)]
struct RailSample {
    /// Rail reference point \[m\].
    pos: V3,
    /// dP/ds with respect to the centreline arc length (not unit: |dP/ds| = dσ/ds).
    deriv: V3,
    /// Unit lateral vector (left), orthogonal to `deriv`.
    n: V3,
    /// Rail arc length σ from the start of the track \[m\].
    sigma: f64,
    /// Chord estimates of dn/ds and db/ds over the interval from this sample to the next
    /// (`(n₊ − n)/h`, `(b₊ − b)/h` with the sample binormals `b = unit(deriv) × n`), used by
    /// [`TrackGeometry::rail_eval`] to apply irregularities. Set by [`TrackGeometry::finish`]
    /// once the samples are final; zero on the last sample and where the next sample has the
    /// same s (intervals `locate` never returns).
    dn: V3,
    db: V3,
}

/// Uniform-cell index of the sample arc lengths, for an O(1) [`TrackGeometry::locate`].
///
/// The range [s_0, s_last] is cut into `start.len() − 1` equal cells no longer than the shortest
/// sample interval (at most 4 per sample); `start[j]` is the binary-search position of the
/// cell's left end. A query starts there and walks to the exact position, so the result is the
/// one of the binary search over all samples for every s, whatever the rounding of the cell
/// number.
#[derive(Debug, Clone, Default)]
struct SampleIndex {
    s0: f64,
    inv_cell: f64,
    start: Vec<usize>,
}

impl SampleIndex {
    fn new(s: &[f64]) -> Self {
        let n = s.len();
        let len = s[n - 1] - s[0];
        let h_min = s
            .windows(2)
            .map(|w| w[1] - w[0])
            .filter(|&h| h > 0.0)
            .fold(f64::INFINITY, f64::min);
        let cells = if len > 0.0 && h_min.is_finite() {
            ((len / h_min).ceil().min((4 * n) as f64) as usize).max(1)
        } else {
            1
        };
        let inv_cell = cells as f64 / len;
        let start = (0..=cells)
            .map(|j| {
                let x = s[0] + len * (j as f64 / cells as f64);
                s.partition_point(|&v| v <= x)
            })
            .collect();
        SampleIndex {
            s0: s[0],
            inv_cell,
            start,
        }
    }

    /// `s.partition_point(|&v| v <= x)` for the samples `s` this index was built from.
    #[inline]
    fn partition_point(&self, s: &[f64], x: f64) -> usize {
        let cells = self.start.len() - 1;
        // Saturating float → int cast: NaN and negatives give 0, +∞ gives usize::MAX.
        let j = (((x - self.s0) * self.inv_cell) as usize).min(cells);
        let mut k = self.start[j];
        while k > 0 && s[k - 1] > x {
            k -= 1;
        }
        while k < s.len() && s[k] <= x {
            k += 1;
        }
        k
    }
}

/// The rail geometry database (thesis Annex A, Table A.1), per rail, with optional
/// irregularities (thesis §3.1, Pombo and Ambrósio refs. [81, 82]: irregularities are applied
/// to each rail separately).
///
/// # Storage and interpolation
/// The database holds samples at centreline arc lengths `s_k` (uniform within each layout
/// element at about `sample_spacing_m`, plus every element boundary). Each sample stores, for
/// each rail, the position, the derivative dP/ds, the lateral vector n and the rail's own arc
/// length σ. At an element boundary the sample is stored twice (same s): the first copy holds
/// the limits from the left and the second from the right, so that the rail tangent kinks and
/// curvature jumps of an idealised layout (e.g. the start of a linear cant ramp) are exact.
///
/// Between samples the position is a cubic Hermite interpolant of P and dP/ds (error
/// O(h⁴ |P''''|)/384 — for a 435 m circle sampled every metre, ≈ 1e-11 m, far below the
/// 1e-6 m the tests demand); the tangent is the interpolant's normalised derivative; n is
/// interpolated linearly and re-orthonormalised against t; b = t × n. Curvature is interpolated
/// linearly (exact for clothoids), the cant angle linearly in sin φ (exact for linear ramps). Outside [0, length] the geometry is
/// extended along the end tangents (frames held constant).
///
/// # Building
/// From a layout ([`TrackGeometry::from_layout`]), the centreline heading is integrated
/// analytically (ψ is quadratic in s on a clothoid) and the position by 8-point Gauss–Legendre
/// quadrature of (cos ψ, sin ψ) on panels with a heading change ≤ 0.05 rad (the Fresnel
/// integrals of the clothoid to machine precision). The cross-section is rotated by the cant
/// angle φ about the tangent, **pivoting about the centreline**: with n₀ the horizontal left
/// normal, n = cos φ n₀ + sin φ z, and the rails sit at P_c ± (w/2) n (rail 0 at +, left; rail 1
/// at −, right; w = rail spacing). Each rail's tangent is the true tangent of its own curve,
/// dP_r/ds = t_c ± (w/2)(−κ cos φ t_c + φ' b_c), so the rail frames differ from the centreline
/// frame by up to w φ'/2 (≈ 1e-3 rad on a steep cant ramp).
#[derive(Debug, Clone)]
pub struct TrackGeometry {
    s: Vec<f64>,
    kappa: Vec<f64>,
    cant: Vec<f64>,
    rails: [Vec<RailSample>; 2],
    rail_spacing: f64,
    gauge: Option<f64>,
    rail_inclination: f64,
    irregularities: Option<Irregularities>,
    /// Index for [`Self::locate`], built by [`Self::finish`].
    index: SampleIndex,
}

/// Gauss–Legendre nodes and weights on [−1, 1], computed by Newton's method on P_n.
fn gauss_legendre(n: usize) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(n);
    for i in 0..n {
        // Chebyshev-like initial guess for the i-th root.
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, x);
            for k in 2..=n {
                let kf = k as f64;
                let p2 = ((2.0 * kf - 1.0) * x * p1 - (kf - 1.0) * p0) / kf;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
            let dx = p1 / dp;
            x -= dx;
            if dx.abs() < 1e-16 {
                break;
            }
        }
        out.push((x, 2.0 / ((1.0 - x * x) * dp * dp)));
    }
    out
}

/// Normalises `v` (returns `fallback` for a zero vector).
fn unit_or(v: V3, fallback: V3) -> V3 {
    let m = v.norm();
    if m > 0.0 && m.is_finite() {
        v / m
    } else {
        fallback
    }
}

/// Builds a right-handed orthonormal frame from a tangent direction and an approximate lateral.
fn frame_from(s: f64, position: V3, deriv: V3, n_approx: V3) -> RailFrame {
    let t = unit_or(deriv, V3::x());
    let n = unit_or(n_approx - t * n_approx.dot(&t), V3::y());
    let b = t.cross(&n);
    RailFrame {
        s,
        position,
        t,
        n,
        b,
    }
}

/// Centreline state of a layout element at local coordinate u.
struct ElementState {
    t: V3,
    n: V3,
    b: V3,
    kappa: f64,
    phi: f64,
    dphi: f64,
}

fn element_state(e: &ResolvedElement, u: f64, psi: f64, w: f64) -> ElementState {
    let frac = u / e.length;
    let kappa = e.kappa0 + (e.kappa1 - e.kappa0) * frac;
    let h = e.cant0 + (e.cant1 - e.cant0) * frac;
    let phi = (h / w).asin();
    let dphi = (e.cant1 - e.cant0) / e.length / (w * phi.cos());
    let (sp, cp) = psi.sin_cos();
    let t = V3::new(cp, sp, 0.0);
    let n0 = V3::new(-sp, cp, 0.0);
    let z = V3::z();
    let (sf, cf) = phi.sin_cos();
    ElementState {
        t,
        n: n0 * cf + z * sf,
        b: -n0 * sf + z * cf,
        kappa,
        phi,
        dphi,
    }
}

/// Heading of the centreline at local coordinate u of an element starting with heading psi0.
fn heading(e: &ResolvedElement, psi0: f64, u: f64) -> f64 {
    psi0 + e.kappa0 * u + (e.kappa1 - e.kappa0) * u * u / (2.0 * e.length)
}

/// Sign of a rail's offset along n: +1 left (rail 0), −1 right (rail 1).
fn side(r: usize) -> f64 {
    if r == 0 {
        1.0
    } else {
        -1.0
    }
}

fn rail_deriv(st: &ElementState, r: usize, half: f64) -> V3 {
    let dn = -st.t * (st.kappa * st.phi.cos()) + st.b * st.dphi;
    st.t + dn * (side(r) * half)
}

/// Index of a rail: 0 stays 0 (left), anything else is the right rail.
fn rail_index(rail: u32) -> usize {
    debug_assert!(
        rail <= 1,
        "rail index {rail} out of range (0 left, 1 right)"
    );
    usize::from(rail != 0)
}

/// Column names of the Table A.1 file (see [`TrackGeometry::write_table`]).
fn table_columns() -> Vec<String> {
    let mut c = vec![
        "s_m".to_string(),
        "curvature_per_m".to_string(),
        "cant_rad".to_string(),
    ];
    for r in 0..2 {
        for name in [
            "arc_length_m",
            "x_m",
            "y_m",
            "z_m",
            "tx",
            "ty",
            "tz",
            "nx",
            "ny",
            "nz",
            "bx",
            "by",
            "bz",
        ] {
            c.push(format!("rail{r}_{name}"));
        }
    }
    c
}

/// Interpolated design state of one rail at s: (position, dP/ds, d²P/ds², lateral estimate,
/// dn/ds estimate, db/ds estimate).
#[derive(Debug, Clone, Copy)]
struct RailEval {
    p: V3,
    d1: V3,
    d2: V3,
    n: V3,
    dn: V3,
    db: V3,
}

impl TrackGeometry {
    /// Builds the Table A.1 database from a layout (see the type-level docs for the method and
    /// its accuracy). The layout is validated first.
    pub fn from_layout(layout: &LayoutConfig) -> Result<Self, GeometryError> {
        let elems = layout.resolve()?;
        let w = layout.rail_spacing_m;
        let half = 0.5 * w;
        let gl = gauss_legendre(8);
        let mut g = TrackGeometry {
            s: Vec::new(),
            kappa: Vec::new(),
            cant: Vec::new(),
            rails: [Vec::new(), Vec::new()],
            rail_spacing: w,
            gauge: layout.gauge_m,
            rail_inclination: layout.rail_inclination,
            irregularities: None,
            index: SampleIndex::default(),
        };
        let mut pos = V3::from(layout.start.position_m);
        let mut psi0 = layout.start.heading_rad;
        let mut s0 = 0.0_f64;
        let mut sigma = [0.0_f64; 2];
        for e in &elems {
            let m = ((e.length / layout.sample_spacing_m).ceil() as usize).max(1);
            let h = e.length / m as f64;
            let push = |g: &mut TrackGeometry, u: f64, s: f64, p: V3, sigma: [f64; 2]| {
                let st = element_state(e, u, heading(e, psi0, u), w);
                g.s.push(s);
                g.kappa.push(st.kappa);
                g.cant.push(st.phi);
                for r in 0..2 {
                    let deriv = rail_deriv(&st, r, half);
                    let t = deriv / deriv.norm();
                    let n = (st.n - t * st.n.dot(&t)).normalize();
                    g.rails[r].push(RailSample {
                        pos: p + st.n * (side(r) * half),
                        deriv,
                        n,
                        sigma: sigma[r],
                        dn: V3::zeros(),
                        db: V3::zeros(),
                    });
                }
            };
            push(&mut g, 0.0, s0, pos, sigma);
            for j in 0..m {
                let (ua, ub) = (
                    j as f64 * h,
                    if j + 1 == m {
                        e.length
                    } else {
                        (j + 1) as f64 * h
                    },
                );
                // Panels with a heading change of at most 0.05 rad: 8-point Gauss–Legendre is
                // then exact to rounding for cos ψ, sin ψ and the rail speeds.
                let dpsi = (heading(e, psi0, ub) - heading(e, psi0, ua)).abs();
                let panels = ((dpsi / 0.05).ceil() as usize).max(1);
                let ph = (ub - ua) / panels as f64;
                let mut dp = V3::zeros();
                let mut dsig = [0.0_f64; 2];
                for k in 0..panels {
                    let pa = ua + k as f64 * ph;
                    for &(x, wgt) in &gl {
                        let u = pa + 0.5 * ph * (x + 1.0);
                        let psi = heading(e, psi0, u);
                        let st = element_state(e, u, psi, w);
                        let c = 0.5 * ph * wgt;
                        dp += st.t * c;
                        for r in 0..2 {
                            dsig[r] += rail_deriv(&st, r, half).norm() * c;
                        }
                    }
                }
                pos += dp;
                sigma[0] += dsig[0];
                sigma[1] += dsig[1];
                let s = if j + 1 == m { s0 + e.length } else { s0 + ub };
                push(&mut g, ub, s, pos, sigma);
            }
            psi0 = heading(e, psi0, e.length);
            s0 += e.length;
        }
        g.finish();
        Ok(g)
    }

    /// Derived data, computed once the samples are final: the chord frame rates of each
    /// interval (the expressions [`Self::rail_eval`] would otherwise evaluate on every call,
    /// from the same operands, hence the same bits) and the interval index.
    fn finish(&mut self) {
        let s = &self.s;
        for rs in &mut self.rails {
            let bin: Vec<V3> = rs
                .iter()
                .map(|a| unit_or(a.deriv, V3::x()).cross(&a.n))
                .collect();
            for k in 0..rs.len() {
                let h = if k + 1 < rs.len() {
                    s[k + 1] - s[k]
                } else {
                    0.0
                };
                let (dn, db) = if h > 0.0 {
                    ((rs[k + 1].n - rs[k].n) / h, (bin[k + 1] - bin[k]) / h)
                } else {
                    (V3::zeros(), V3::zeros())
                };
                rs[k].dn = dn;
                rs[k].db = db;
            }
        }
        self.index = SampleIndex::new(&self.s);
    }

    /// A straight, level, uncanted track along +x from the origin, with the given rail spacing,
    /// no gauge and the default inclination (1/40).
    ///
    /// # Panics
    /// If `length_m` is not in (0, 1e6] or `rail_spacing_m` is not in [0.5, 2.5] (programmer
    /// error; use [`TrackGeometry::try_straight`] for user data).
    pub fn straight(length_m: f64, rail_spacing_m: f64) -> Self {
        match Self::try_straight(length_m, rail_spacing_m) {
            Ok(g) => g,
            Err(e) => panic!("TrackGeometry::straight: {e}"),
        }
    }

    /// Fallible form of [`TrackGeometry::straight`].
    pub fn try_straight(length_m: f64, rail_spacing_m: f64) -> Result<Self, GeometryError> {
        let mut layout = LayoutConfig::straight(length_m, rail_spacing_m);
        // A straight is represented exactly by two samples (linear Hermite segment); keep the
        // default spacing anyway so that irregularity-free tables look like layout tables.
        layout.rail_inclination = DEFAULT_RAIL_INCLINATION;
        Self::from_layout(&layout)
    }

    /// Centreline length \[m\].
    pub fn length(&self) -> f64 {
        self.s[self.s.len() - 1]
    }

    /// Distance between the two rail reference points \[m\].
    pub fn rail_spacing(&self) -> f64 {
        self.rail_spacing
    }

    /// Nominal gauge \[m\], if the layout or table gave one.
    pub fn gauge(&self) -> Option<f64> {
        self.gauge
    }

    /// Rail inclination as a slope (tan of the angle), e.g. 0.025 for 1:40. It does not rotate
    /// the frames; the contact code applies it to the rail profile.
    pub fn rail_inclination(&self) -> f64 {
        self.rail_inclination
    }

    /// The centreline arc lengths of the database samples \[m\] (non-decreasing; element
    /// boundaries appear twice).
    pub fn sample_arc_lengths(&self) -> &[f64] {
        &self.s
    }

    /// The irregularities applied, if any.
    pub fn irregularities(&self) -> Option<&Irregularities> {
        self.irregularities.as_ref()
    }

    /// Applies per-rail irregularities (replacing any already applied). [`Self::rail_frame`]
    /// then includes them; [`Self::design_rail_frame`] does not.
    ///
    /// With v(s) the vertical and l(s) the lateral irregularity of a rail, the rail point is
    /// P = P_d + l n_d + v b_d, with n_d, b_d the design frame; the tangent is the normalised
    /// dP/ds and n, b are re-orthonormalised about it.
    pub fn with_irregularities(mut self, irr: Irregularities) -> Self {
        self.irregularities = Some(irr);
        self
    }

    /// Applies the irregularities an [`IrregularityConfig`] asks for (none, a table resolved
    /// relative to `base_dir`, or a PSD synthesis over [0, length]).
    pub fn with_irregularity_config(
        self,
        cfg: &IrregularityConfig,
        base_dir: &Path,
    ) -> Result<Self, GeometryError> {
        Ok(
            match Irregularities::from_config(cfg, base_dir, self.length())? {
                Some(irr) => self.with_irregularities(irr),
                None => self.without_irregularities(),
            },
        )
    }

    /// Removes the irregularities.
    pub fn without_irregularities(mut self) -> Self {
        self.irregularities = None;
        self
    }

    /// Locates the interval [s_i, s_{i+1}] (of positive length) holding s, for s inside the
    /// track. Returns (i, u ∈ [0, 1], h).
    #[inline(always)]
    fn locate(&self, s: f64) -> (usize, f64, f64) {
        let last = self.s.len() - 1;
        let k = self.index.partition_point(&self.s, s);
        let i = k.saturating_sub(1).min(last - 1);
        let w = &self.s[i..i + 2];
        let h = w[1] - w[0];
        let u = ((s - w[0]) / h).clamp(0.0, 1.0);
        (i, u, h)
    }

    /// Interpolated design state of rail r at s. The frame rates dn/ds, db/ds (chord
    /// estimates, used only to apply irregularities) are computed when `frame_rates` is set and
    /// are zero otherwise; d²P/ds² is computed when `D2` is set and is zero otherwise (the
    /// frame queries do not need it). The other values do not depend on either switch.
    #[inline(always)]
    fn rail_eval<const D2: bool>(&self, r: usize, s: f64, frame_rates: bool) -> RailEval {
        let rs = &self.rails[r];
        let last = rs.len() - 1;
        if s <= self.s[0] || s >= self.s[last] {
            let k = if s <= self.s[0] { 0 } else { last };
            let a = &rs[k];
            return RailEval {
                p: a.pos + a.deriv * (s - self.s[k]),
                d1: a.deriv,
                d2: V3::zeros(),
                n: a.n,
                dn: V3::zeros(),
                db: V3::zeros(),
            };
        }
        let (i, u, h) = self.locate(s);
        let ab = &rs[i..i + 2];
        let (a, b) = (&ab[0], &ab[1]);
        let (u2, u3) = (u * u, u * u * u);
        let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
        let h10 = u3 - 2.0 * u2 + u;
        let h01 = -2.0 * u3 + 3.0 * u2;
        let h11 = u3 - u2;
        let p = a.pos * h00 + a.deriv * (h * h10) + b.pos * h01 + b.deriv * (h * h11);
        let d1 = (a.pos * (6.0 * u2 - 6.0 * u) + b.pos * (-6.0 * u2 + 6.0 * u)) / h
            + a.deriv * (3.0 * u2 - 4.0 * u + 1.0)
            + b.deriv * (3.0 * u2 - 2.0 * u);
        let d2 = if D2 {
            (a.pos * (12.0 * u - 6.0) + b.pos * (-12.0 * u + 6.0)) / (h * h)
                + (a.deriv * (6.0 * u - 4.0) + b.deriv * (6.0 * u - 2.0)) / h
        } else {
            V3::zeros()
        };
        let n = a.n * (1.0 - u) + b.n * u;
        let (dn, db) = if frame_rates {
            // (b.n − a.n)/h and (b_b − b_a)/h, precomputed by `finish`.
            (a.dn, a.db)
        } else {
            (V3::zeros(), V3::zeros())
        };
        RailEval {
            p,
            d1,
            d2,
            n,
            dn,
            db,
        }
    }

    /// State of rail r at s including irregularities, as (position, dP/ds, d²P/ds², lateral
    /// estimate). d²P/ds² only when `D2` is set (zero otherwise).
    #[inline(always)]
    fn effective_eval<const D2: bool>(&self, r: usize, s: f64) -> (V3, V3, V3, V3) {
        let e = self.rail_eval::<D2>(r, s, self.irregularities.is_some());
        match &self.irregularities {
            None => (e.p, e.d1, e.d2, e.n),
            Some(irr) => {
                let f = frame_from(s, e.p, e.d1, e.n);
                let (v, l) = irr.eval::<D2>(r, s);
                let p = e.p + f.n * l[0] + f.b * v[0];
                let d1 = e.d1 + f.n * l[1] + f.b * v[1] + e.dn * l[0] + e.db * v[0];
                let d2 = if D2 {
                    e.d2 + f.n * l[2] + f.b * v[2]
                } else {
                    V3::zeros()
                };
                (p, d1, d2, f.n)
            }
        }
    }

    /// The pose of rail `rail` (0 left, 1 right) at centreline arc length `s`, including the
    /// irregularities if applied.
    pub fn rail_frame(&self, rail: u32, s: f64) -> RailFrame {
        let (p, d1, _, n) = self.effective_eval::<false>(rail_index(rail), s);
        frame_from(s, p, d1, n)
    }

    /// The design pose of rail `rail` (0 left, 1 right) at `s`, without irregularities.
    pub fn design_rail_frame(&self, rail: u32, s: f64) -> RailFrame {
        let e = self.rail_eval::<false>(rail_index(rail), s, false);
        frame_from(s, e.p, e.d1, e.n)
    }

    /// The design pose of the track centreline at `s`: the midpoint of the two design rails,
    /// its tangent, n along the (canted) line from the right to the left rail, b = t × n.
    pub fn centreline_frame(&self, s: f64) -> RailFrame {
        let l = self.rail_eval::<false>(0, s, false);
        let r = self.rail_eval::<false>(1, s, false);
        frame_from(s, (l.p + r.p) * 0.5, (l.d1 + r.d1) * 0.5, l.p - r.p)
    }

    /// Rail arc length σ of rail `rail` at centreline arc length `s` \[m\] (cubic Hermite in σ and
    /// dσ/ds = |dP/ds|; design geometry).
    pub fn rail_arc_length(&self, rail: u32, s: f64) -> f64 {
        let rs = &self.rails[rail_index(rail)];
        let last = rs.len() - 1;
        if s <= self.s[0] {
            return rs[0].sigma + rs[0].deriv.norm() * (s - self.s[0]);
        }
        if s >= self.s[last] {
            return rs[last].sigma + rs[last].deriv.norm() * (s - self.s[last]);
        }
        let (i, u, h) = self.locate(s);
        let (a, b) = (&rs[i], &rs[i + 1]);
        let (u2, u3) = (u * u, u * u * u);
        a.sigma * (2.0 * u3 - 3.0 * u2 + 1.0)
            + a.deriv.norm() * h * (u3 - 2.0 * u2 + u)
            + b.sigma * (-2.0 * u3 + 3.0 * u2)
            + b.deriv.norm() * h * (u3 - u2)
    }

    /// Linear interpolation of a per-sample quantity (end values held outside the track).
    fn lerp_field(&self, v: &[f64], s: f64) -> f64 {
        let last = self.s.len() - 1;
        if s <= self.s[0] {
            return v[0];
        }
        if s >= self.s[last] {
            return v[last];
        }
        let (i, u, _) = self.locate(s);
        v[i] * (1.0 - u) + v[i + 1] * u
    }

    /// Design curvature of the centreline at `s` [1/m], positive when curving left.
    pub fn curvature(&self, s: f64) -> f64 {
        self.lerp_field(&self.kappa, s)
    }

    /// Design cant angle at `s` \[rad\], positive when the left rail is higher
    /// (rotation about the tangent; sin φ = superelevation / rail spacing).
    ///
    /// Interpolated linearly in sin φ (= superelevation / rail spacing) between samples, which
    /// is exact on the linear superelevation ramps of a layout.
    pub fn cant_angle(&self, s: f64) -> f64 {
        let last = self.s.len() - 1;
        if s <= self.s[0] {
            return self.cant[0];
        }
        if s >= self.s[last] {
            return self.cant[last];
        }
        let (i, u, _) = self.locate(s);
        (self.cant[i].sin() * (1.0 - u) + self.cant[i + 1].sin() * u).asin()
    }

    /// Projects point `p` onto rail `rail`, starting the search at `s_hint`.
    ///
    /// Solves (p − P(s))·t(s) = 0 by Newton's method with the exact derivative
    /// −|P'| + (p − P)·t' (t' from the interpolant), stopping when the step is below 1e-12 m
    /// (at most 50 iterations). The returned offsets are (p − P(s))·n and (p − P(s))·b in the
    /// rail frame at s (irregularities included if applied). Beyond the track ends the geometry
    /// is extended along the end tangents, so `s` may lie outside [0, length]; use
    /// [`Self::project_checked`] to treat that as an error.
    pub fn project(&self, rail: u32, p: &Vector3<f64>, s_hint: f64) -> Projection {
        self.project_impl(rail, p, s_hint).0
    }

    /// Like [`Self::project`], but fails if the iteration does not converge or the point lies
    /// beyond an end of the track.
    pub fn project_checked(
        &self,
        rail: u32,
        p: &Vector3<f64>,
        s_hint: f64,
    ) -> Result<Projection, GeometryError> {
        let (proj, converged, residual) = self.project_impl(rail, p, s_hint);
        if !converged {
            return Err(GeometryError::ProjectionNotConverged {
                rail,
                s_hint_m: s_hint,
                residual_m: residual,
            });
        }
        let len = self.length();
        // 1e-9 m: far above the Newton stopping tolerance, far below any physical offset.
        if proj.s < -1e-9 || proj.s > len + 1e-9 {
            return Err(GeometryError::OffTrack {
                rail,
                s_m: proj.s,
                length_m: len,
            });
        }
        Ok(proj)
    }

    fn project_impl(&self, rail: u32, p: &Vector3<f64>, s_hint: f64) -> (Projection, bool, f64) {
        let r = rail_index(rail);
        let mut s = if s_hint.is_finite() { s_hint } else { 0.0 };
        let mut converged = false;
        let mut residual = f64::NAN;
        for _ in 0..50 {
            let (pos, d1, d2, _) = self.effective_eval::<true>(r, s);
            let speed = d1.norm();
            let t = d1 / speed;
            let d = p - pos;
            let f = d.dot(&t);
            residual = f;
            let dt = (d2 - t * d2.dot(&t)) / speed;
            let mut fp = -speed + d.dot(&dt);
            if fp > -0.1 * speed {
                // Far from the curve's evolute this never happens; fall back to a gradient step.
                fp = -speed;
            }
            let ds = -f / fp;
            s += ds;
            if ds.abs() < 1e-12 {
                converged = true;
                break;
            }
        }
        let (pos, d1, _, n) = self.effective_eval::<false>(r, s);
        let fr = frame_from(s, pos, d1, n);
        let d = p - pos;
        (
            Projection {
                s,
                lateral: d.dot(&fr.n),
                vertical: d.dot(&fr.b),
            },
            converged,
            residual,
        )
    }

    /// Writes the design geometry as a Table A.1 text file.
    ///
    /// # Format
    /// Comment lines start with `#`; `# key = value` lines carry metadata: `format_version = 1`,
    /// `rail_spacing_m` (required on reading), `rail_inclination`, `gauge_m` (optional). Then a
    /// comma-separated header row and one row per sample, with the columns
    ///
    /// `s_m, curvature_per_m, cant_rad,` then for `rail0` (left) and `rail1` (right):
    /// `arc_length_m, x_m, y_m, z_m, tx, ty, tz, nx, ny, nz, bx, by, bz`
    ///
    /// — the thesis' Table A.1 columns (rail arc length, position, t, n, b) for each rail, keyed
    /// by the centreline arc length, plus the design curvature and cant angle. Values are written
    /// with Rust's shortest round-trip formatting, so reading back is exact at the samples. A
    /// repeated `s_m` marks an element boundary (first row: limits from the left; second: from
    /// the right). Irregularities are **not** written (see
    /// [`Irregularities::write_table`](crate::Irregularities::write_table)).
    pub fn write_table(&self, path: &Path) -> Result<(), GeometryError> {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "# railsim track geometry database (thesis Annex A, Table A.1)"
        );
        let _ = writeln!(out, "# format_version = 1");
        let _ = writeln!(out, "# rail_spacing_m = {}", self.rail_spacing);
        let _ = writeln!(out, "# rail_inclination = {}", self.rail_inclination);
        if let Some(g) = self.gauge {
            let _ = writeln!(out, "# gauge_m = {g}");
        }
        let _ = writeln!(
            out,
            "# s_m: centreline arc length; curvature_per_m: + = curving left; cant_rad: + = left rail higher"
        );
        let _ = writeln!(
            out,
            "# per rail (0 left, 1 right): rail arc length, position (z up), unit t, n (left), b = t x n"
        );
        out.push_str(&table_columns().join(","));
        out.push('\n');
        for k in 0..self.s.len() {
            let _ = write!(out, "{},{},{}", self.s[k], self.kappa[k], self.cant[k]);
            for r in 0..2 {
                let a = &self.rails[r][k];
                let t = a.deriv / a.deriv.norm();
                let b = t.cross(&a.n);
                let _ = write!(out, ",{}", a.sigma);
                for v in [a.pos, t, a.n, b] {
                    let _ = write!(out, ",{},{},{}", v.x, v.y, v.z);
                }
            }
            out.push('\n');
        }
        std::fs::write(path, out).map_err(|source| GeometryError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads a Table A.1 file written by [`Self::write_table`] (or by hand in that format).
    ///
    /// Checks: header names, 29 numeric finite cells per row, s starting at 0 and
    /// non-decreasing (each s at most twice, not at the ends), rail arc length non-decreasing,
    /// t, n, b unit and orthogonal and right-handed to 1e-6, and the two rails
    /// `rail_spacing_m` apart to 1 mm. Errors name the file, the line and the column.
    ///
    /// The derivative dP/ds at each sample is rebuilt as t·dσ/ds, with dσ/ds from a
    /// second-order three-point difference of the arc-length column within each element.
    pub fn read_table(path: &Path) -> Result<Self, GeometryError> {
        let text = std::fs::read_to_string(path).map_err(|source| GeometryError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let terr = |line: usize, message: String| GeometryError::Table {
            path: path.to_path_buf(),
            line,
            message,
        };
        let columns = table_columns();
        let mut rail_spacing: Option<f64> = None;
        let mut gauge = None;
        let mut inclination = DEFAULT_RAIL_INCLINATION;
        let mut header_seen = false;
        let mut rows: Vec<(usize, Vec<f64>)> = Vec::new();
        for (ln0, raw) in text.lines().enumerate() {
            let ln = ln0 + 1;
            let line = raw.trim();
            if line.is_empty() {
                continue;
            }
            if let Some(comment) = line.strip_prefix('#') {
                if let Some((k, v)) = comment.split_once('=') {
                    let key = k.trim();
                    let parse = |v: &str| -> Result<f64, GeometryError> {
                        v.trim()
                            .parse::<f64>()
                            .ok()
                            .filter(|x| x.is_finite())
                            .ok_or_else(|| {
                                terr(
                                    ln,
                                    format!(
                                        "metadata `{key}`: expected a finite number, found `{}`",
                                        v.trim()
                                    ),
                                )
                            })
                    };
                    match key {
                        "rail_spacing_m" => rail_spacing = Some(parse(v)?),
                        "gauge_m" => gauge = Some(parse(v)?),
                        "rail_inclination" => inclination = parse(v)?,
                        "format_version" if v.trim() != "1" => {
                            return Err(terr(
                                ln,
                                format!("unsupported format_version `{}`, expected 1", v.trim()),
                            ));
                        }
                        _ => {}
                    }
                }
                continue;
            }
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            if !header_seen {
                if cells.len() != columns.len() {
                    return Err(terr(
                        ln,
                        format!(
                            "header has {} columns, expected {}: {}",
                            cells.len(),
                            columns.len(),
                            columns.join(",")
                        ),
                    ));
                }
                for (c, (found, want)) in cells.iter().zip(&columns).enumerate() {
                    if found != want {
                        return Err(GeometryError::Parse {
                            path: path.to_path_buf(),
                            line: ln,
                            column: c + 1,
                            column_name: want.clone(),
                            message: format!("header: expected `{want}`, found `{found}`"),
                        });
                    }
                }
                header_seen = true;
                continue;
            }
            if cells.len() != columns.len() {
                return Err(terr(
                    ln,
                    format!("row has {} fields, expected {}", cells.len(), columns.len()),
                ));
            }
            let mut vals = Vec::with_capacity(columns.len());
            for (c, cell) in cells.iter().enumerate() {
                match cell.parse::<f64>() {
                    Ok(x) if x.is_finite() => vals.push(x),
                    _ => {
                        return Err(GeometryError::Parse {
                            path: path.to_path_buf(),
                            line: ln,
                            column: c + 1,
                            column_name: columns[c].clone(),
                            message: format!("expected a finite number, found `{cell}`"),
                        })
                    }
                }
            }
            rows.push((ln, vals));
        }
        if !header_seen {
            return Err(terr(0, "no header row found".into()));
        }
        let rail_spacing = rail_spacing.ok_or_else(|| {
            terr(
                0,
                "missing metadata line `# rail_spacing_m = <value>`".into(),
            )
        })?;
        if !(0.5..=2.5).contains(&rail_spacing) {
            return Err(terr(
                0,
                format!("rail_spacing_m = {rail_spacing}: expected 0.5–2.5 m"),
            ));
        }
        if rows.len() < 2 {
            return Err(terr(
                0,
                format!("{} data rows, expected at least 2", rows.len()),
            ));
        }
        let (first_ln, first) = &rows[0];
        if first[0] != 0.0 {
            return Err(terr(
                *first_ln,
                format!("s_m starts at {}, expected 0", first[0]),
            ));
        }
        let mut g = TrackGeometry {
            s: Vec::with_capacity(rows.len()),
            kappa: Vec::with_capacity(rows.len()),
            cant: Vec::with_capacity(rows.len()),
            rails: [
                Vec::with_capacity(rows.len()),
                Vec::with_capacity(rows.len()),
            ],
            rail_spacing,
            gauge,
            rail_inclination: inclination,
            irregularities: None,
            index: SampleIndex::default(),
        };
        // Tolerance for unit/orthogonal vectors: 1e-6, well above the ~1e-16 of written
        // values and of any table printed with 8 or more significant digits.
        const VTOL: f64 = 1e-6;
        for (idx, (ln, v)) in rows.iter().enumerate() {
            let s = v[0];
            if idx > 0 {
                let prev = g.s[idx - 1];
                if s < prev {
                    return Err(terr(
                        *ln,
                        format!("s_m = {s} decreases (previous row {prev})"),
                    ));
                }
                if s == prev && idx >= 2 && g.s[idx - 2] == s {
                    return Err(terr(*ln, format!("s_m = {s} appears more than twice")));
                }
            }
            g.s.push(s);
            g.kappa.push(v[1]);
            g.cant.push(v[2]);
            let mut pos = [V3::zeros(); 2];
            for r in 0..2 {
                let o = 3 + 13 * r;
                let vec3 = |k: usize| V3::new(v[o + k], v[o + k + 1], v[o + k + 2]);
                let (p, t, n, b) = (vec3(1), vec3(4), vec3(7), vec3(10));
                for (name, x) in [("t", t), ("n", n), ("b", b)] {
                    if (x.norm() - 1.0).abs() > VTOL {
                        return Err(terr(
                            *ln,
                            format!(
                                "rail{r} {name} is not a unit vector (|{name}| = {})",
                                x.norm()
                            ),
                        ));
                    }
                }
                if t.dot(&n).abs() > VTOL || (t.cross(&n) - b).norm() > VTOL {
                    return Err(terr(*ln, format!("rail{r} t, n, b are not a right-handed orthonormal frame (b must equal t x n)")));
                }
                if idx > 0 && v[o] < g.rails[r][idx - 1].sigma {
                    return Err(terr(
                        *ln,
                        format!("rail{r}_arc_length_m = {} decreases", v[o]),
                    ));
                }
                pos[r] = p;
                g.rails[r].push(RailSample {
                    pos: p,
                    deriv: t, // speed applied below
                    n,
                    sigma: v[o],
                    dn: V3::zeros(),
                    db: V3::zeros(),
                });
            }
            let spacing = (pos[0] - pos[1]).norm();
            // 1 mm: the rails of a design table are exactly rail_spacing_m apart; a larger
            // difference means a wrong header or swapped/garbled columns.
            if (spacing - rail_spacing).abs() > 1e-3 {
                return Err(terr(
                    *ln,
                    format!("rails are {spacing} m apart, but rail_spacing_m = {rail_spacing}"),
                ));
            }
        }
        let last = g.s.len() - 1;
        if g.s[last] == g.s[last - 1] || (g.s.len() > 1 && g.s[1] == g.s[0]) {
            return Err(terr(
                rows[last].0,
                "s_m may not repeat at the ends of the table".into(),
            ));
        }
        // Rebuild dσ/ds per run of strictly increasing s.
        let mut start = 0;
        while start <= last {
            let mut end = start;
            while end < last && g.s[end + 1] > g.s[end] {
                end += 1;
            }
            for r in 0..2 {
                let sig: Vec<f64> = g.rails[r][start..=end].iter().map(|a| a.sigma).collect();
                let ss = &g.s[start..=end];
                let m = ss.len();
                for j in 0..m {
                    let speed = if m == 2 {
                        (sig[1] - sig[0]) / (ss[1] - ss[0])
                    } else if j == 0 {
                        let (h1, h2) = (ss[1] - ss[0], ss[2] - ss[1]);
                        -(2.0 * h1 + h2) / (h1 * (h1 + h2)) * sig[0]
                            + (h1 + h2) / (h1 * h2) * sig[1]
                            - h1 / (h2 * (h1 + h2)) * sig[2]
                    } else if j == m - 1 {
                        let (h1, h2) = (ss[m - 2] - ss[m - 3], ss[m - 1] - ss[m - 2]);
                        h2 / (h1 * (h1 + h2)) * sig[m - 3] - (h1 + h2) / (h1 * h2) * sig[m - 2]
                            + (2.0 * h2 + h1) / (h2 * (h1 + h2)) * sig[m - 1]
                    } else {
                        let (h1, h2) = (ss[j] - ss[j - 1], ss[j + 1] - ss[j]);
                        -h2 / (h1 * (h1 + h2)) * sig[j - 1]
                            + (h2 - h1) / (h1 * h2) * sig[j]
                            + h1 / (h2 * (h1 + h2)) * sig[j + 1]
                    };
                    if !(speed > 0.0 && speed.is_finite()) {
                        return Err(terr(rows[start + j].0, format!("rail{r}: rail arc length does not increase with s_m (dσ/ds = {speed})")));
                    }
                    g.rails[r][start + j].deriv *= speed;
                }
            }
            start = end + 1;
        }
        g.finish();
        Ok(g)
    }
}

#[cfg(test)]
mod tests {
    //! The fast paths of the frame queries (sample index, chord frame rates and irregularity
    //! slopes computed once, one segment search for both profiles of a rail, no d²P/ds²
    //! where it is not used) against the formulas they replace, bit for bit.

    use super::*;
    use crate::irregularities::Interpolation;
    use crate::layout::{ElementConfig, StartPose};

    /// `locate` as it was: binary search over all samples.
    fn ref_locate(g: &TrackGeometry, s: f64) -> (usize, f64, f64) {
        let last = g.s.len() - 1;
        let k = g.s.partition_point(|&x| x <= s);
        let i = k.saturating_sub(1).min(last - 1);
        let h = g.s[i + 1] - g.s[i];
        let u = ((s - g.s[i]) / h).clamp(0.0, 1.0);
        (i, u, h)
    }

    /// `rail_eval` as it was (chord frame rates recomputed, d²P/ds² always).
    fn ref_rail_eval(g: &TrackGeometry, r: usize, s: f64, frame_rates: bool) -> RailEval {
        let rs = &g.rails[r];
        let last = rs.len() - 1;
        if s <= g.s[0] || s >= g.s[last] {
            let k = if s <= g.s[0] { 0 } else { last };
            let a = &rs[k];
            return RailEval {
                p: a.pos + a.deriv * (s - g.s[k]),
                d1: a.deriv,
                d2: V3::zeros(),
                n: a.n,
                dn: V3::zeros(),
                db: V3::zeros(),
            };
        }
        let (i, u, h) = ref_locate(g, s);
        let (a, b) = (&rs[i], &rs[i + 1]);
        let (u2, u3) = (u * u, u * u * u);
        let h00 = 2.0 * u3 - 3.0 * u2 + 1.0;
        let h10 = u3 - 2.0 * u2 + u;
        let h01 = -2.0 * u3 + 3.0 * u2;
        let h11 = u3 - u2;
        let p = a.pos * h00 + a.deriv * (h * h10) + b.pos * h01 + b.deriv * (h * h11);
        let d1 = (a.pos * (6.0 * u2 - 6.0 * u) + b.pos * (-6.0 * u2 + 6.0 * u)) / h
            + a.deriv * (3.0 * u2 - 4.0 * u + 1.0)
            + b.deriv * (3.0 * u2 - 2.0 * u);
        let d2 = (a.pos * (12.0 * u - 6.0) + b.pos * (-12.0 * u + 6.0)) / (h * h)
            + (a.deriv * (6.0 * u - 4.0) + b.deriv * (6.0 * u - 2.0)) / h;
        let n = a.n * (1.0 - u) + b.n * u;
        let (dn, db) = if frame_rates {
            let ba = unit_or(a.deriv, V3::x()).cross(&a.n);
            let bb = unit_or(b.deriv, V3::x()).cross(&b.n);
            ((b.n - a.n) / h, (bb - ba) / h)
        } else {
            (V3::zeros(), V3::zeros())
        };
        RailEval {
            p,
            d1,
            d2,
            n,
            dn,
            db,
        }
    }

    /// `effective_eval` as it was (each irregularity profile evaluated on its own, by the
    /// formulas as they were).
    fn ref_effective_eval(g: &TrackGeometry, r: usize, s: f64) -> (V3, V3, V3, V3) {
        let e = ref_rail_eval(g, r, s, g.irregularities.is_some());
        match &g.irregularities {
            None => (e.p, e.d1, e.d2, e.n),
            Some(irr) => {
                let f = frame_from(s, e.p, e.d1, e.n);
                let rail = r as u32;
                let (v, l) = (
                    irr.profile(rail, 0).reference_eval(s),
                    irr.profile(rail, 1).reference_eval(s),
                );
                let p = e.p + f.n * l[0] + f.b * v[0];
                let d1 = e.d1 + f.n * l[1] + f.b * v[1] + e.dn * l[0] + e.db * v[0];
                let d2 = e.d2 + f.n * l[2] + f.b * v[2];
                (p, d1, d2, f.n)
            }
        }
    }

    fn bits(v: &V3) -> [u64; 3] {
        [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()]
    }

    fn frame_bits(f: &RailFrame) -> [[u64; 3]; 4] {
        [bits(&f.position), bits(&f.t), bits(&f.n), bits(&f.b)]
    }

    /// A curved, canted layout: cant ramps on the clothoids (rail tangent kinks at their ends),
    /// elements whose lengths are not multiples of the sample spacing (different uniform steps
    /// per element) and a 0.05 m element (the index then caps its cell count at 4 per sample,
    /// so a cell holds several samples near it), every boundary stored twice.
    fn curved_canted(sample_spacing_m: f64) -> TrackGeometry {
        let layout = LayoutConfig {
            rail_spacing_m: 1.5,
            gauge_m: Some(1.435),
            rail_inclination: 0.025,
            sample_spacing_m,
            start: StartPose::default(),
            elements: vec![
                ElementConfig::Straight {
                    length_m: 30.3,
                    cant_m: 0.0,
                },
                ElementConfig::Clothoid {
                    length_m: 47.7,
                    curvature_end_per_m: 0.004,
                    cant_end_m: -0.12,
                },
                ElementConfig::Circular {
                    length_m: 0.05,
                    curvature_per_m: 0.004,
                    cant_m: -0.12,
                },
                ElementConfig::Circular {
                    length_m: 61.1,
                    curvature_per_m: 0.004,
                    cant_m: -0.12,
                },
                ElementConfig::Clothoid {
                    length_m: 40.0,
                    curvature_end_per_m: -0.002,
                    cant_end_m: 0.06,
                },
                ElementConfig::Straight {
                    length_m: 21.0,
                    cant_m: 0.06,
                },
            ],
        };
        TrackGeometry::from_layout(&layout).expect("valid layout")
    }

    /// Irregularities on 0.25 m samples over [−1 m, len − 20 m] (so that the track also has
    /// stretches beyond either end of the profiles), a few mm of smooth waviness.
    fn irregularities(len: f64, interp: Interpolation) -> Irregularities {
        let n = ((len - 19.0) / 0.25) as usize;
        let s: Vec<f64> = (0..n).map(|i| -1.0 + 0.25 * i as f64).collect();
        let wave = |a: f64, k: f64, ph: f64| -> Vec<f64> {
            s.iter()
                .map(|&x| a * (k * x + ph).sin() + 0.3 * a * (2.7 * k * x).cos())
                .collect()
        };
        Irregularities::from_rail_profiles(
            s.clone(),
            wave(3e-3, 0.41, 0.1),
            wave(2e-3, 0.33, 1.2),
            wave(2.5e-3, 0.47, 2.3),
            wave(1.5e-3, 0.29, 0.7),
            interp,
        )
        .expect("valid irregularities")
    }

    /// Query points: every sample exactly, its neighbouring floats, points inside intervals,
    /// beyond both ends, and ±0.
    fn probes(g: &TrackGeometry) -> Vec<f64> {
        let mut out = vec![-5.0, -1e-300, -0.0, 0.0, g.length() + 3.0, f64::INFINITY];
        out.push(f64::NEG_INFINITY);
        for w in g.s.windows(2) {
            let (a, b) = (w[0], w[1]);
            out.extend([a, a.next_up(), a.next_down(), b.next_down()]);
            for f in [0.13, 0.5, 0.77] {
                out.push(a + (b - a) * f);
            }
        }
        out
    }

    #[test]
    fn sample_index_equals_the_binary_search() {
        for spacing in [1.0, 0.37, 2.9, 0.01] {
            let g = curved_canted(spacing);
            // The layout has duplicated boundary samples (the test would not exercise them
            // otherwise).
            assert!(g.s.windows(2).filter(|w| w[0] == w[1]).count() >= 5);
            for s in probes(&g) {
                assert_eq!(
                    g.index.partition_point(&g.s, s),
                    g.s.partition_point(|&x| x <= s),
                    "spacing {spacing}, s = {s:e}"
                );
                let (i, u, h) = g.locate(s);
                let (ri, ru, rh) = ref_locate(&g, s);
                assert_eq!(
                    (i, u.to_bits(), h.to_bits()),
                    (ri, ru.to_bits(), rh.to_bits())
                );
            }
            // NaN: the same interval (the first) and the same NaN.
            let (i, u, _) = g.locate(f64::NAN);
            assert_eq!((i, u.to_bits()), (0, ref_locate(&g, f64::NAN).1.to_bits()));
        }
    }

    #[test]
    fn frames_are_bit_identical_to_the_reference_formulas() {
        let dir = tempfile::tempdir().expect("temporary folder");
        for (spacing, interp, from_table) in [
            (1.0, Some(Interpolation::Cubic), false),
            (0.37, Some(Interpolation::Linear), false),
            (1.0, None, false),
            // Read back from a Table A.1 file: dP/ds rebuilt from finite differences.
            (0.37, Some(Interpolation::Cubic), true),
        ] {
            let mut g = curved_canted(spacing);
            if from_table {
                let path = dir.path().join("table.csv");
                g.write_table(&path).expect("write table");
                g = TrackGeometry::read_table(&path).expect("read table");
            }
            if let Some(interp) = interp {
                let irr = irregularities(g.length(), interp);
                g = g.with_irregularities(irr);
            }
            for s in probes(&g) {
                for rail in 0..2u32 {
                    let r = rail as usize;
                    let (p, d1, _, n) = ref_effective_eval(&g, r, s);
                    let want = frame_from(s, p, d1, n);
                    let got = g.rail_frame(rail, s);
                    assert_eq!(
                        frame_bits(&got),
                        frame_bits(&want),
                        "rail {rail}, s = {s:e}, spacing {spacing}, {interp:?}"
                    );
                    assert_eq!(got.s.to_bits(), s.to_bits());
                    // The projection's state, with d²P/ds².
                    let a = g.effective_eval::<true>(r, s);
                    let b = ref_effective_eval(&g, r, s);
                    for (x, y) in [(a.0, b.0), (a.1, b.1), (a.2, b.2), (a.3, b.3)] {
                        assert_eq!(bits(&x), bits(&y), "rail {rail}, s = {s:e}");
                    }
                    let e = ref_rail_eval(&g, r, s, false);
                    assert_eq!(
                        frame_bits(&g.design_rail_frame(rail, s)),
                        frame_bits(&frame_from(s, e.p, e.d1, e.n))
                    );
                }
            }
        }
    }
}
