//! The wheelset contact model: online contact search on the real profiles, Hertz normal force
//! with hysteresis damping, creepages with spin, and creep forces.
//!
//! # Geometry
//! Wheelset body axes: x forward, y to the left, z up; `rotation` maps body to global. The
//! tread datum of the left wheel (side 0) lies at body `y = +e`, the right one (side 1) at
//! `y = −e`, with `e = flange_back/2 + datum_from_flange_back` (S1002: 1.360/2 + 0.070 = 0.750 m).
//! Wheel id = `2·wheelset + side`; side 0 runs on rail 0 (left), side 1 on rail 1.
//!
//! Each rail's cross-section comes from a [`RailGeometry`] (the `track-geometry` crate, or
//! [`StraightTrack`]): a reference point at top-of-rail height with axes `t, n, b` (n to the
//! left, b up). The rail profile (inclination applied) is placed in that section so that its
//! gauge point (14 mm below the top) lies at `gauge/2` from the middle between the two rail
//! reference points, and its top at the reference height. A [`coupling::RailDeformation`]
//! shifts the section by the rail displacement (`n`, `b` components) and tilts it by the
//! rotation about `t` (first order).
//!
//! # Contact search (per wheel)
//! 1. For the wheel circle at profile coordinate `S`, the point closest to the rail (lowest
//!    along the rail's `b`) is `p(S) = c_datum + σ S e_y − (r0 + F(S)) w`, with `e_y` the axle
//!    and `w` the unit projection of `b` normal to the axle (exact for any yaw and roll).
//! 2. Projected into the rail section, `p(S)` gives lateral `ℓ(S)` and height `v(S)`; the
//!    vertical gap is `g(S) = v(S) − h_rail(ℓ(S))`.
//! 3. `g` and its exact derivative are sampled on a lateral grid over the part of the wheel
//!    profile above the rail head (step
//!    `search.grid_step`, default 1 mm); every sign change of `g'` from − to + brackets a local
//!    minimum (ends included when `g` rises inward). The scan is *bounded*: a binary tree over
//!    the grid intervals holds exact bounds of `F` and `F'` (per cubic piece: end values, slope
//!    roots, vertex), a sparse table exact bounds of the rail slope over 0.5 mm blocks, and
//!    interval arithmetic on `g' = (vs + vf F') − (ρh'(y) + tilt)(ls + lf F')` over a node
//!    proves the sign of `g'` at all its grid points (margin 1e-9), so that only the points of
//!    undecided nodes are evaluated. It finds exactly the brackets of the exhaustive scan
//!    ([`WheelsetContactModel::wheel_geometry_exhaustive`], the reference kept for tests and
//!    benchmarks), so the results are bit-identical (tests/search.rs), for any yaw, roll, rail
//!    offset and tilt. The wheel profile values at the grid points are tabulated.
//! 4. Each bracketed minimum is refined by a safeguarded Newton iteration on `g'(S) = 0`
//!    inside its bracket (exact spline derivatives), from the bracket's midpoint, to within
//!    ~1e-9 m of the root (`NEWTON_TOL`). The lowest is the
//!    primary contact; the lowest other minimum at least `search.min_separation` away is the
//!    second candidate (tread + flange two-point contact).
//! 5. Slot: with two candidates the one nearer the flange is the flange patch; a single one is
//!    a flange patch when `S < flange_zone_start` (default −26 mm, the S1002 B/C section joint).
//! 6. Conformal valleys. Where the wheel and rail profiles are conformal (the S1002 flange root,
//!    circle R13 of section D, in the UIC60 gauge corner R13: `B = ½(κ_w + κ_r) ≈ 0`), `g(S)` is
//!    level within µm over a valley 3–5 mm wide along which the contact angle turns by 25–30°,
//!    and its lowest point — hence γ, the normal, the penetration `−g cos γ` and the Hertz
//!    curvatures — jumps across the valley under a µm change of the pose (the force by up to
//!    ~300 kN). For every candidate with interference, the search-grid points (≈ 2 mm apart,
//!    within 7 mm) whose gap is within `τ = min(|g|, max(50 µm, |g|/4))` of the minimum
//!    and connected to it below that level give the angular spread σ of the rail normal over
//!    the valley; the contact point is moved from the minimum `S_m` to
//!    `S* = S_m + λ (S_c − S_m)` and `B` to `(1 − λ) B̃(S*) + λ B_c`, with `S_c`, `B_c` the
//!    weighted centroid and mean curvature of the valley (weights: depth below the cut level)
//!    and `λ` rising smoothly from 0 at σ = 2° to 1 at σ = 4°; `B̃(S*)` is the point curvature
//!    at `S*` limited to the range between `B(S_m)` and `B_c`. The gap stays the minimum's.
//!    All weights are continuous in the pose, so the force field is too. A Hertzian valley
//!    (narrow, or a wide tread valley whose normal barely turns) has σ < 2° and keeps the
//!    lowest point bit for bit; a rigorous bound of the rail slope over the reach of the
//!    detection usually proves that without evaluating a single grid point.
//!
//! At the minimum the wheel and rail slopes are equal; the contact angle γ is the rail slope
//! angle (positive when the normal leans towards the track centre, i.e. ~70° on the flange).
//! The normal penetration is `δ = −g·cos γ` (vertical interference of locally plane surfaces).
//! Curvatures for Hertz: `A = cos γ/(2 r)` (rolling direction; straight rail), `B = ½(κ_w + κ_r)`
//! from the profile curvatures in the section (convex positive, concave negative), both bounded
//! below by `MIN_CURVATURE_RATIO` times the other (near-conformal contact is outside Hertz).

use crate::creep::{creep_forces, CreepForces, CreepModel, Creepage, KalkerTable, PatchMechanics};
use crate::error::ContactError;
use crate::hertz::{combined_modulus, lankarani_nikravesh, HertzShape};
use crate::profile::{RailProfile, WheelProfile};
use coupling::{ContactLoad, RailDeformation, RailKinematics, RailPoint};
use nalgebra::{Matrix3, Vector3};

/// Smallest allowed ratio between the two relative curvatures (bounds the ellipse axis ratio
/// near 1:0.07; Kalker's table ends at 1:0.1 and is clamped there).
pub const MIN_CURVATURE_RATIO: f64 = 0.02;

/// One rail cross-section: reference point and axes, global frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RailSection {
    /// Centreline arc length of the section [m].
    pub s: f64,
    /// Rail reference point (rail axis at top-of-rail height) [m].
    pub position: Vector3<f64>,
    /// Tangent (along increasing s).
    pub t: Vector3<f64>,
    /// Lateral axis, pointing left.
    pub n: Vector3<f64>,
    /// Up axis (binormal, canted with the track).
    pub b: Vector3<f64>,
}

/// Where the rails are: implemented for `track_geometry::TrackGeometry` and [`StraightTrack`].
pub trait RailGeometry {
    /// Distance between the two rail reference points [m].
    fn rail_spacing(&self) -> f64;
    /// The cross-section of rail `rail` nearest to the global point `p`, searching from the
    /// centreline arc length `s_hint`.
    fn section_near(&self, rail: u32, p: &Vector3<f64>, s_hint: f64) -> RailSection;
}

/// A straight, level track along global x: rail 0 at `y = +spacing/2`, rail 1 at `−spacing/2`,
/// tops at `z = 0`, `s = x`. For the contact geometry tool and tests.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StraightTrack {
    /// Distance between the rail reference points [m] (e.g. 1.5).
    pub rail_spacing: f64,
}

impl RailGeometry for StraightTrack {
    fn rail_spacing(&self) -> f64 {
        self.rail_spacing
    }
    fn section_near(&self, rail: u32, p: &Vector3<f64>, _s_hint: f64) -> RailSection {
        let y = if rail == 0 { 0.5 } else { -0.5 } * self.rail_spacing;
        RailSection {
            s: p.x,
            position: Vector3::new(p.x, y, 0.0),
            t: Vector3::x(),
            n: Vector3::y(),
            b: Vector3::z(),
        }
    }
}

/// The kinematic state of a wheelset (global frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelsetState {
    /// Position of the wheelset centre (middle of the axle) [m].
    pub position: Vector3<f64>,
    /// Rotation body → global (body x forward, y left, z up).
    pub rotation: Matrix3<f64>,
    /// Velocity of the centre [m/s].
    pub velocity: Vector3<f64>,
    /// Angular velocity, global [rad/s].
    pub omega: Vector3<f64>,
}

/// Numerical and physical parameters of [`WheelsetContactModel`] (see
/// [`crate::config::ContactModelConfig`] for units, defaults and sources).
#[derive(Clone, Debug, PartialEq)]
pub struct ContactParams {
    /// Nominal rolling radius r0 at the tread datum [m].
    pub nominal_radius: f64,
    /// Lateral distance from the wheelset centre to each tread datum [m].
    pub datum_half_distance: f64,
    /// Track gauge [m].
    pub gauge: f64,
    /// Wheel profile coordinate below which a single contact is a flange contact [m].
    pub flange_zone_start: f64,
    /// Young's modulus [Pa].
    pub youngs_modulus: f64,
    /// Poisson ratio.
    pub poisson_ratio: f64,
    /// Friction coefficient (Polach 2005: maximum μ0).
    pub friction: f64,
    /// Creep law.
    pub creep: CreepModel,
    /// Lankarani–Nikravesh `(restitution, reference velocity [m/s])`, or `None` for no damping.
    pub damping: Option<(f64, f64)>,
    /// Lateral search grid step on the wheel profile [m].
    pub grid_step: f64,
    /// Minimum lateral separation of two contact points on one wheel [m].
    pub min_separation: f64,
    /// Rolling speed below which creepages are normalised by this speed instead [m/s].
    pub min_rolling_speed: f64,
    /// Normal penetration beyond which evaluation fails (derailment / blow-up) [m].
    pub max_penetration: f64,
}

/// Geometry of one contact candidate (no forces).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactGeometry {
    /// Wheel profile coordinate S of the contact [m] (from the tread datum, field side +).
    pub wheel_s: f64,
    /// Rail profile coordinate y of the contact [m] (from the rail top, field side +).
    pub rail_y: f64,
    /// Vertical gap along the rail's b [m] (negative = interference).
    pub gap: f64,
    /// Contact angle γ [rad] (positive: normal leaning towards the track centre).
    pub contact_angle: f64,
    /// `cos γ` (from the rail slope m: `1/√(1 + m²)`, without a trigonometric call).
    pub cos_contact_angle: f64,
    /// Rolling radius r0 + F(S) [m].
    pub rolling_radius: f64,
    /// Relative curvature in the rolling direction A [1/m].
    pub curvature_a: f64,
    /// Relative curvature across B [1/m].
    pub curvature_b: f64,
    /// Point of the wheel surface, global [m].
    pub wheel_point: Vector3<f64>,
    /// Point of the rail surface below it, global [m].
    pub rail_point: Vector3<f64>,
    /// Contact normal (unit, from rail into wheel), global.
    pub normal: Vector3<f64>,
    /// Centreline arc length of the contact [m].
    pub s: f64,
    /// Position in the undeformed rail section `[lateral along n, vertical along b]` from the
    /// reference point [m] (the rail's material point, for the load on the rail).
    pub section_offset: [f64; 2],
    /// The section's axes (t, n, b).
    pub axes: [Vector3<f64>; 3],
}

/// Contact geometry of one wheel: up to two candidates `[tread, flange]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelGeometry {
    /// `[tread slot, flange slot]`.
    pub candidates: [Option<ContactGeometry>; 2],
    /// Rail kinematics used for this wheel.
    pub rail: RailKinematics,
    /// Centreline arc length of the rail section through the wheel's tread datum [m].
    pub section_s: f64,
}

/// Result for one contact patch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PatchResult {
    /// Wheel id (2·wheelset + side).
    pub wheel: u32,
    /// Side: 0 left, 1 right.
    pub side: u32,
    /// Patch: 0 tread, 1 flange.
    pub patch: u32,
    /// Contact point (midway between wheel and rail surface points), global [m].
    pub point: Vector3<f64>,
    /// Unit normal from rail into wheel, global.
    pub normal: Vector3<f64>,
    /// Unit rolling direction in the tangent plane, global.
    pub longitudinal: Vector3<f64>,
    /// Unit lateral direction `normal × longitudinal`, global.
    pub lateral: Vector3<f64>,
    /// Normal force on the wheel N [N] (elastic + damping, ≥ 0).
    pub normal_force: f64,
    /// Creep forces on the wheel in the contact frame (Fx along `longitudinal`, Fy along
    /// `lateral`, Mz about `normal`).
    pub creep: CreepForces,
    /// Creepages.
    pub creepage: Creepage,
    /// Contact angle γ [rad].
    pub contact_angle: f64,
    /// Rolling radius [m].
    pub rolling_radius: f64,
    /// Wheel profile coordinate [m].
    pub wheel_s: f64,
    /// Rail profile coordinate [m].
    pub rail_y: f64,
    /// Normal penetration δ [m].
    pub penetration: f64,
    /// Semi-axes `[a (rolling), b (lateral)]` [m].
    pub semi_axes: [f64; 2],
    /// Maximum Hertz pressure [Pa].
    pub max_pressure: f64,
    /// Total force on the wheel, global [N].
    pub force_on_wheel: Vector3<f64>,
    /// Vertical wheel load Q: force on the wheel along the rail section's b (up) [N].
    pub q: f64,
    /// Lateral force Y of the wheel on the rail along the section's n (track left positive) [N].
    pub y: f64,
    /// Where the load acts on the rail.
    pub rail_point: RailPoint,
    /// The load on the rail (global), for the co-simulation.
    pub load_on_rail: ContactLoad,
}

/// Result for one wheelset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelsetContactResult {
    /// Total contact force on the wheelset, global [N].
    pub force: Vector3<f64>,
    /// Total contact moment on the wheelset about its centre, global [N·m].
    pub moment: Vector3<f64>,
    /// Patches `(left tread, left flange, right tread, right flange)`.
    pub patches: [Option<PatchResult>; 4],
    /// Centreline arc length of each wheel's rail section `[left, right]` [m] (their mean is
    /// the wheelset's arc length, a hint for the next evaluation).
    pub section_s: [f64; 2],
}

impl WheelsetContactResult {
    /// No force, no patches, both sections at `s_hint` [m] (what
    /// [`WheelsetContactModel::evaluate_into`] starts from).
    pub fn empty(s_hint: f64) -> Self {
        WheelsetContactResult {
            force: Vector3::zeros(),
            moment: Vector3::zeros(),
            patches: [None; 4],
            section_s: [s_hint; 2],
        }
    }
}

/// The wheelset contact model: profiles plus parameters.
#[derive(Clone, Debug)]
pub struct WheelsetContactModel {
    /// Wheel profile (both wheels, mirrored for the right one).
    pub wheel: WheelProfile,
    /// Rail profile as laid (both rails, mirrored for the right one).
    pub rail: RailProfile,
    /// Parameters. The search grid (`grid_step`) and the Poisson ratio are baked into the
    /// precomputed search and Kalker tables by [`Self::new`]: to change them, build a new model.
    pub params: ContactParams,
    /// Kalker's table at `params.poisson_ratio`.
    kalker: KalkerTable,
    /// Search range on the wheel profile and the grid count.
    s_lo: f64,
    grid_n: usize,
    grid_h: f64,
    /// Stride of the conformal-valley detection lattice in grid intervals (`DETECT_STEP`).
    detect_stride: usize,
    /// Precomputed search data (profile-only, never changed after construction).
    search: SearchTables,
}

/// Per-profile data of the bounded contact search, built once in
/// [`WheelsetContactModel::new`] and never modified (so results cannot depend on history).
#[derive(Clone, Debug)]
struct SearchTables {
    /// `F, F', F''` at every grid point `S_k = s_lo + h·k`, `k = 0..=grid_n`: the very values
    /// `WheelProfile::eval` returns there (evaluated with the same expression).
    grid_f: Vec<crate::spline::Eval>,
    /// The grid points `S_k = s_lo + h·k` themselves (the same expression, evaluated once: an
    /// integer-to-float conversion and a multiply-add less per visited point).
    grid_s: Vec<f64>,
    /// Segment tree over the grid intervals (`leaves` leaves, node 1 = root, children
    /// `2i, 2i+1`): rigorous `[F_min, F_max, F'_min, F'_max]` over the node's S range.
    wheel_tree: Vec<[f64; 4]>,
    leaves: usize,
    /// Sparse table of rigorous rail slope bounds `[h'_min, h'_max]` over blocks of
    /// `RAIL_BLOCK` m of the rail profile: level `L` (offset `L·rail_nb`) holds the bounds over
    /// `2^L` consecutive blocks starting at each block.
    rail_table: Vec<[f64; 2]>,
    rail_nb: usize,
    rail_y0: f64,
}

/// Width of the rail blocks of the search's slope table [m] (0.5 mm: five spline pieces).
const RAIL_BLOCK: f64 = 5.0e-4;
/// Nodes spanning at most this many grid intervals are scanned point by point.
///
/// With `SCAN_START = 16`: a start node whose sign `dg_sign` cannot prove is scanned as its two
/// halves. Tuned on the wheelset poses of the mb-vehicle benchmark run (220 508 evaluations,
/// callgrind): (leaf, start) = (8, 16) costs 8 % fewer instructions per evaluation than
/// (4, 8), (2, 8), (4, 16) or (8, 32) — one point evaluation costs about as much as one node
/// test, and smaller nodes rarely decide near a contact. The choice does not change results
/// (tests/search.rs).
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
    fn build(wheel: &WheelProfile, rail: &RailProfile, s_lo: f64, h: f64, grid_n: usize) -> Self {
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
    fn rail_slope(&self, ya: f64, yb: f64) -> [f64; 2] {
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
struct MinimaList {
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
enum Scan {
    /// Interval bounds skip the grid points where the sign of `g'` is proven.
    Bounded,
    /// Every grid point (the reference).
    Exhaustive,
}

/// Per-wheel linear maps of the search (see module docs).
#[derive(Clone, Copy, Debug)]
struct WheelSetup {
    sigma: f64,
    l0: f64,
    ls: f64,
    lf: f64,
    v0: f64,
    vs: f64,
    vf: f64,
    rail_off: f64,
    disp_n: f64,
    rail_dv: f64,
    tilt: f64,
}

#[derive(Clone, Copy, Debug, Default)]
struct GapEval {
    g: f64,
    dg: f64,
    ddg: f64,
    l: f64,
    dl: f64,
    dv: f64,
    ddl: f64,
    ddv: f64,
    f: f64,
    rail_h: f64,
    rail_slope: f64,
    rail_curv: f64,
}

const MAX_MINIMA: usize = 8;

/// Newton step below which the refinement of a minimum stops [m] (after taking the step):
/// the contact point is then within ~1e-9 m of the root of `g'`, three orders below the
/// vehicle integrator's 1e-6 m error tolerance, and the rolling radius within `|F'|·1e-9`
/// ≈ 3e-11 m (`WheelsetContactModel::refine`).
const NEWTON_TOL: f64 = 1e-9;

/// The conformal-valley correction of one candidate (`WheelsetContactModel::conformal_blend`).
#[derive(Clone, Copy, Debug)]
struct Blend {
    /// Weight `λ ∈ (0, 1]` of the valley centroid.
    lambda: f64,
    /// Valley centroid `S_c` [m].
    s_c: f64,
    /// Relative lateral curvature `B` at the minimum [1/m].
    b_min: f64,
    /// Weighted mean of `B` over the valley `B_c` [1/m].
    b_c: f64,
}

/// Depth floor τ0 of the valley window of a contact [m]: grid points whose gap lies within
/// `τ = min(|g|, max(τ0, κ|g|))` of a minimum of gap `g < 0` (and are connected to it below
/// that level) count as level with it (`WheelsetContactModel::conformal_blend`). Up to
/// `|g| = τ0` the window is the whole interpenetration region; it is constant from τ0 to
/// τ0/κ = 200 µm, which holds the Hertz approach of most wheel loads (≈ 80–100 µm at 55 kN on
/// the tread), and there the contact point is translation-exact: lowering the rail by d
/// changes every gap by d and nothing else, so a vertical rail motion does not move the
/// contact point; beyond, κ|g| lets a deep conformal contact spread over its valley (the
/// S1002/UIC60 1:20 flange-root valley tilts by ≈ 1.8 µm per µm of lateral shift,
/// tan 69° − tan 40°).
///
/// 50 µm, measured against 25 µm and 100 µm:
/// - the Alfa Pendular-like trailer on the Iberian curve (S1002/UIC60 1:20) hopped on axle 3
///   at the curve exit with 25 µm (Q 0 ↔ 149 kN over 41.5–43.5 s, 716 k evaluations for
///   52 s); with 50 µm it does not (Q ≤ 65 kN, 666 k evaluations), nor with 100 µm;
/// - the coupled thesis §3.5.2 Case 3 (1:40) over its first 12 s: 37 windows unconverged with
///   50 µm, 39 with 25 µm, 112 with 100 µm (residual up to 5e-6 m instead of 2.8e-7 m: below
///   τ0 the contact point follows the approach, i.e. the rail's vertical motion);
/// - the largest force step per 2 µm across the 1:20 conformal flange root stays 7.3 kN, and
///   the largest 1 µm step through the 1:40 tread → flange transition falls from 17.2 to
///   12.1 kN (tests/geometry.rs).
///
/// Tread contacts keep the exact lowest point (σ < 2°): the vehicle benchmark on irregular
/// straight track takes the same 27 234 steps with any of the three values.
const VALLEY_DEPTH: f64 = 5.0e-5;
/// Depth fraction κ of the valley window (see [`VALLEY_DEPTH`]).
const VALLEY_DEPTH_FRACTION: f64 = 0.25;
/// Angular spread σ of the contact normal over the valley window [rad] up to which the contact
/// point is the exact lowest point (λ = 0): 2°. Over a Hertzian valley the normal turns by
/// the rail curvature times the window width, e.g. 3.3 m⁻¹ (UIC60 R300) × 5 mm ≈ 1° on the
/// S1002/UIC60 treads.
const CONFORMAL_SPREAD_START: f64 = 0.035;
/// Angular spread σ from which the contact point is the valley centroid (λ = 1): 4°. A level
/// valley over which the normal turns by Δ has σ ≈ Δ/√12: 8.4° for the 29° of the
/// S1002/UIC60 1:20 flange root.
const CONFORMAL_SPREAD_FULL: f64 = 0.07;
/// Spacing of the centroid lattice [m]: 0.25 mm, 15–30 points across a conformal valley (a
/// 0.1 mm lattice costs 2.5× more and changes the largest force step of the tests by < 2 kN).
/// The lattice is fixed in `S` (independent of the search grid), so the sums stay continuous
/// in the pose at any spacing; the spacing only sets how finely the spline curvature (which
/// rings over ~0.5 mm at profile joints) is averaged.
const CENTROID_STEP: f64 = 2.5e-4;
/// Target spacing of the detection lattice [m]: every `max(1, round(2 mm / grid step))`-th
/// search-grid point (tabulated profile values), i.e. every second point at the default 1 mm
/// grid: a few points across a 4–5 mm conformal valley, half the cost of every point on the
/// wide S1002/UIC60 1:40 tread valleys (5–20 mm within 25 µm), and the same cost at any grid.
const DETECT_STEP: f64 = 2e-3;
/// Reach `(d0, d1)` of the detection walk from the minimum [m]: full weight up to 5 mm, none
/// from 7 mm (a 4–5 mm conformal valley is covered from either end; the wide tread valleys are
/// cut, and a rigorous bound of the rail slope over ±7 mm usually proves λ = 0 without a walk).
const DETECT_REACH: (f64, f64) = (5e-3, 7e-3);
/// Weight of the minimum itself in the valley sums, relative to a lattice point at the full
/// depth τ (small: when the minimum jumps across a level valley the sums change by this much).
const SEED_WEIGHT: f64 = 0.05;

/// The interval `{c·x : x ∈ [a, b]}` as `(lo, hi)`.
#[inline]
fn span(c: f64, a: f64, b: f64) -> (f64, f64) {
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
fn lateral_curvature(e: &GapEval) -> f64 {
    let kr = -e.rail_curv / crate::pow_1_5(1.0 + e.rail_slope * e.rail_slope);
    let kw =
        e.dl.signum() * (e.dl * e.ddv - e.dv * e.ddl) / crate::pow_1_5(e.dl * e.dl + e.dv * e.dv);
    0.5 * (kr + kw)
}

impl WheelsetContactModel {
    /// Build a model from profiles and parameters (checks the parameter ranges).
    pub fn new(
        wheel: WheelProfile,
        rail: RailProfile,
        params: ContactParams,
    ) -> Result<Self, ContactError> {
        let bad = |field: &str, v: f64, e: &str| ContactError::InvalidParameter {
            field: field.to_string(),
            value: v.to_string(),
            expected: e.to_string(),
        };
        let p = &params;
        if !(p.nominal_radius > 0.1 && p.nominal_radius < 2.0) {
            return Err(bad(
                "wheel.nominal_radius_m",
                p.nominal_radius,
                "0.1 < r0 < 2 m",
            ));
        }
        if !(p.gauge > 0.5 && p.gauge < 2.0) {
            return Err(bad("rail.gauge_m", p.gauge, "0.5 < gauge < 2 m"));
        }
        if !(p.datum_half_distance > 0.25 && p.datum_half_distance < 1.2) {
            return Err(bad(
                "wheel.flange_back_distance_m",
                p.datum_half_distance,
                "tread datum 0.25–1.2 m from the centre",
            ));
        }
        if !(p.youngs_modulus > 1e9) {
            return Err(bad(
                "material.youngs_modulus_pa",
                p.youngs_modulus,
                "E > 1e9 Pa",
            ));
        }
        if !(0.0..0.5).contains(&p.poisson_ratio) {
            return Err(bad(
                "material.poisson_ratio",
                p.poisson_ratio,
                "0 ≤ ν < 0.5",
            ));
        }
        if !(p.friction > 0.0 && p.friction <= 2.0) {
            return Err(bad("friction.coefficient", p.friction, "0 < μ ≤ 2"));
        }
        if !(p.grid_step >= 1e-5 && p.grid_step <= 5e-3) {
            return Err(bad(
                "search.grid_step_m",
                p.grid_step,
                "1e-5 ≤ step ≤ 5e-3 m",
            ));
        }
        if !(p.min_separation >= p.grid_step && p.min_separation < 0.05) {
            return Err(bad(
                "search.min_separation_m",
                p.min_separation,
                "grid step ≤ separation < 0.05 m",
            ));
        }
        if !(p.min_rolling_speed > 0.0) {
            return Err(bad(
                "search.min_rolling_speed_m_s",
                p.min_rolling_speed,
                "> 0 m/s",
            ));
        }
        if !(p.max_penetration > 0.0) {
            return Err(bad("search.max_penetration_m", p.max_penetration, "> 0 m"));
        }
        if let Some((e, v)) = p.damping {
            if !(0.0..=1.0).contains(&e) {
                return Err(bad("damping.restitution", e, "0 ≤ e ≤ 1"));
            }
            if !(v > 0.0) {
                return Err(bad("damping.reference_velocity_m_s", v, "> 0 m/s"));
            }
        }
        p.creep.validate("creep")?;
        let s_lo = wheel.s_min() + 1e-5;
        let s_hi = wheel.s_max() - 1e-5;
        let grid_n = (((s_hi - s_lo) / p.grid_step).ceil() as usize).max(4);
        let grid_h = (s_hi - s_lo) / grid_n as f64;
        let search = SearchTables::build(&wheel, &rail, s_lo, grid_h, grid_n);
        let detect_stride = ((DETECT_STEP / grid_h).round() as usize).max(1);
        let kalker = KalkerTable::at_poisson(params.poisson_ratio);
        Ok(WheelsetContactModel {
            wheel,
            rail,
            params,
            s_lo,
            grid_n,
            grid_h,
            detect_stride,
            search,
            kalker,
        })
    }

    /// Shear modulus G = E / (2(1+ν)) [Pa].
    pub fn shear_modulus(&self) -> f64 {
        self.params.youngs_modulus / (2.0 * (1.0 + self.params.poisson_ratio))
    }

    fn setup(
        &self,
        side: usize,
        sec: &RailSection,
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
    fn gap(&self, w: &WheelSetup, s: f64) -> GapEval {
        self.gap_with(w, s, self.wheel.eval(s))
    }

    /// The gap at grid point `k` (`S = s_lo + h·k`), with the tabulated wheel profile values
    /// (bit-identical to `gap(w, s_lo + h·k)`).
    #[inline]
    fn gap_grid(&self, w: &WheelSetup, k: usize) -> GapEval {
        self.gap_with(w, self.search.grid_s[k], self.search.grid_f[k])
    }

    #[inline]
    fn gap_with(&self, w: &WheelSetup, s: f64, f: crate::spline::Eval) -> GapEval {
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
    fn barrier(&self, w: &WheelSetup, sa: f64, sb: f64, ga: f64, gb: f64) -> f64 {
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

    /// Walk the part of the valley of the minimum at `s_m` (gap `g_m < 0`) that lies below
    /// the cut level `g_m + tau`, outwards on the fixed lattice `S_k = s_lo + hl·k`,
    /// `k = 0..=k_max` (`eval(k) = (g(S_k), payload)`), calling `visit(S_k, u_k, payload)` with
    /// the weight `u_k = (g_m + tau − max_{[s_m, S_k]} g)/tau · taper(S_k) ∈ (0, 1]` of every
    /// point with `u_k > 0` (the walk stops at the first point at or above the cut, and with
    /// `reach = (d0, d1)` at the distance `d1` from `s_m`, the weights falling linearly to zero
    /// from `d0` to `d1`). The running
    /// maximum makes the weights beyond a barrier fall continuously to zero as the barrier
    /// rises to the cut level; the taper `1 − f·clamp((S − s_m)/(S_o − s_m), 0, 1)` towards the
    /// other candidate of the wheel (`partner = (S_o, f)`, `f` its load share) keeps the window
    /// from counting the partner's valley twice, and vanishes continuously when the partner
    /// folds away (`f → 0`).
    #[inline]
    #[allow(clippy::too_many_arguments)]
    fn valley_walk<T>(
        &self,
        s_m: f64,
        g_m: f64,
        tau: f64,
        partner: Option<(f64, f64)>,
        hl: f64,
        k_max: i64,
        reach: Option<(f64, f64)>,
        eval: impl Fn(i64) -> (f64, T),
        mut visit: impl FnMut(f64, f64, &T),
    ) {
        let level = g_m + tau;
        let kc = (s_m - self.s_lo) / hl;
        for (mut k, dir) in [(kc.floor() as i64 + 1, 1i64), (kc.ceil() as i64 - 1, -1)] {
            let mut m = g_m;
            while (0..=k_max).contains(&k) {
                let s = self.s_lo + hl * k as f64;
                // Distance taper: full weight up to `d0` from the minimum, none from `d1`.
                let near = match reach {
                    Some((d0, d1)) => {
                        let d = (s - s_m).abs();
                        if d >= d1 {
                            break;
                        }
                        ((d1 - d) / (d1 - d0)).min(1.0)
                    }
                    None => 1.0,
                };
                let (g, payload) = eval(k);
                m = m.max(g);
                let depth = level - m;
                if depth <= 0.0 {
                    break;
                }
                let taper = match partner {
                    Some((so, f)) if so != s_m => {
                        1.0 - f * ((s - s_m) / (so - s_m)).clamp(0.0, 1.0)
                    }
                    _ => 1.0,
                };
                visit(s, depth / tau * taper * near, &payload);
                k += dir;
            }
        }
    }

    /// Gap and rail slope at search-grid point `k` (the `g` and `rail_slope` of
    /// [`Self::gap_grid`], same expressions, without the derivatives).
    #[inline]
    fn gap_slope_grid(&self, w: &WheelSetup, k: usize) -> (f64, f64) {
        let s = self.search.grid_s[k];
        let f = self.search.grid_f[k].f;
        let l = w.l0 + w.ls * s + w.lf * f;
        let v = w.v0 + w.vs * s + w.vf * f;
        let rho = w.sigma;
        let h = self.rail.eval(rho * (l - w.rail_off));
        (v - (h.f + w.rail_dv + w.tilt * l), rho * h.d1 + w.tilt)
    }

    /// Blend `λ ∈ [0, 1]` from the lowest-point contact (`λ = 0`) to the valley centroid
    /// (`λ = 1`) for the minimum at `s_m` (gap `g_m`), and the centroid data when `λ > 0`:
    /// `Some(Blend)` (see the module docs, step 6); `None` when `λ = 0`.
    ///
    /// Detection, on every `detect_stride`-th search-grid point (spacing ≈ `DETECT_STEP`,
    /// tabulated profile values, a few points): the weights `u_k` of [`Self::valley_walk`] with the window depth
    /// `τ = min(|g|, max(τ0, κ|g|))`, plus the minimum itself with its weight 1, and the rail
    /// slopes `m_k` there; the angular spread of the contact normal is estimated as
    /// `σ = sd_u(m) / (1 + mean_u(m)²)` (`dα = dm/(1 + m²)`). `λ` is the smoothstep of `σ` from
    /// `CONFORMAL_SPREAD_START` to `CONFORMAL_SPREAD_FULL`: zero for a Hertzian valley (narrow,
    /// or a wide tread valley with a nearly constant normal), one where the gap is level over
    /// a valley along which the normal turns (conformal circles, e.g. the S1002 flange root
    /// R13 in the UIC60 gauge corner R13).
    ///
    /// Centroid (only when `λ > 0`), on the lattice `s_lo + k·CENTROID_STEP`: `S_c = Σ u S
    /// / Σ u`, `B_c = Σ u B(S) / Σ u` (`B = ½(κ_w + κ_r)` unclamped), the minimum itself with
    /// weight `SEED_WEIGHT`. All weights are continuous in the pose, so are `σ`, `λ`, `S_c` and
    /// `B_c`, except through the seed and the start of the walks when the minimum jumps; it
    /// can only jump far across a valley that is level within τ, whose spread is large
    /// (`λ = 1`), and the centroid's seed weight is small.
    fn conformal_blend(
        &self,
        w: &WheelSetup,
        s_m: f64,
        g_m: f64,
        e_m: &GapEval,
        partner: Option<(f64, f64)>,
    ) -> Option<Blend> {
        if !(g_m < 0.0) {
            return None;
        }
        let tau = (-g_m).min(VALLEY_DEPTH.max(VALLEY_DEPTH_FRACTION * -g_m));
        // Rigorous shortcut (same result, λ = 0): every detection point lies within
        // `DETECT_REACH.1` of `s_m`, so its rail slope lies in the slope bounds over the lateral
        // range of that S interval (wheel-tree root bounds of F, rail sparse table), and a
        // weighted standard deviation of values in [a, b] is at most (b − a)/2.
        {
            let [flo, fhi, _, _] = self.search.wheel_tree[1];
            let d = DETECT_REACH.1;
            let (m1, m2) = self.rail_slope_bounds(w, s_m - d, s_m + d, flo, fhi);
            let m_sq_min = if m1 <= 0.0 && m2 >= 0.0 {
                0.0
            } else {
                (m1 * m1).min(m2 * m2)
            };
            // The margin covers the rounding of the computed spread (≲ 1e-8 rad).
            if 0.5 * (m2 - m1) / (1.0 + m_sq_min) < CONFORMAL_SPREAD_START - 1e-7 {
                return None;
            }
        }
        let (mut su, mut sm, mut smm) = (0.0, 0.0, 0.0);
        let stride = self.detect_stride;
        self.valley_walk(
            s_m,
            g_m,
            tau,
            partner,
            self.grid_h * stride as f64,
            (self.grid_n / stride) as i64,
            Some(DETECT_REACH),
            |k| self.gap_slope_grid(w, k as usize * stride),
            |_, u, &m| {
                su += u;
                sm += u * m;
                smm += u * m * m;
            },
        );
        if su == 0.0 {
            // No detection point in the window: the minimum alone, no spread.
            return None;
        }
        let m0 = e_m.rail_slope;
        let (su, sm, smm) = (su + 1.0, sm + m0, smm + m0 * m0);
        let mean = sm / su;
        let var = (smm / su - mean * mean).max(0.0);
        let spread = var.sqrt() / (1.0 + mean * mean);
        let x =
            (spread - CONFORMAL_SPREAD_START) / (CONFORMAL_SPREAD_FULL - CONFORMAL_SPREAD_START);
        if !(x > 0.0) {
            return None;
        }
        let x = x.min(1.0);
        let lambda = x * x * (3.0 - 2.0 * x);
        let b0 = lateral_curvature(e_m);
        let (mut sw, mut sws, mut swb) = (SEED_WEIGHT, SEED_WEIGHT * s_m, SEED_WEIGHT * b0);
        let hl = CENTROID_STEP;
        self.valley_walk(
            s_m,
            g_m,
            tau,
            partner,
            hl,
            ((self.grid_h * self.grid_n as f64) / hl).floor() as i64,
            None,
            |k| {
                let e = self.gap(w, self.s_lo + hl * k as f64);
                (e.g, lateral_curvature(&e))
            },
            |s, u, &b| {
                sw += u;
                sws += u * s;
                swb += u * b;
            },
        );
        Some(Blend {
            lambda,
            s_c: sws / sw,
            b_min: b0,
            b_c: swb / sw,
        })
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
    fn refine(&self, w: &WheelSetup, s0: f64, lo: f64, hi: f64) -> (f64, GapEval) {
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

    /// Contact geometry of one wheel (up to two candidates), for any gap sign.
    ///
    /// The grid scan is the bounded one (see [`Self::wheel_geometry_exhaustive`] for the
    /// reference): it gives bit-identical results.
    pub fn wheel_geometry<G: RailGeometry + ?Sized>(
        &self,
        track: &G,
        rails: &dyn RailDeformation,
        wheelset: u32,
        side: usize,
        s_hint: f64,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        t: f64,
    ) -> Result<WheelGeometry, ContactError> {
        self.wheel_geometry_impl(
            track,
            rails,
            wheelset,
            side,
            s_hint,
            position,
            rotation,
            t,
            Scan::Bounded,
        )
    }

    /// As [`Self::wheel_geometry`], with the plain scan that evaluates `g'` at every grid
    /// point: the reference of the bounded scan (tests, benchmarks). Same result, bit for bit.
    pub fn wheel_geometry_exhaustive<G: RailGeometry + ?Sized>(
        &self,
        track: &G,
        rails: &dyn RailDeformation,
        wheelset: u32,
        side: usize,
        s_hint: f64,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        t: f64,
    ) -> Result<WheelGeometry, ContactError> {
        self.wheel_geometry_impl(
            track,
            rails,
            wheelset,
            side,
            s_hint,
            position,
            rotation,
            t,
            Scan::Exhaustive,
        )
    }

    /// Exhaustive scan of grid points `k_lo..=k_hi` for sign changes − → + of `g'` (ends
    /// included when `g` rises inward).
    fn scan_exhaustive(&self, w: &WheelSetup, k_lo: usize, k_hi: usize, list: &mut MinimaList) {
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
    fn rail_slope_bounds(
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
    fn dg_sign(&self, w: &WheelSetup, node: usize, ka: usize, kb: usize) -> Option<bool> {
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
    fn scan_bounded(&self, w: &WheelSetup, k_lo: usize, k_hi: usize, list: &mut MinimaList) {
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

    fn wheel_geometry_impl<G: RailGeometry + ?Sized>(
        &self,
        track: &G,
        rails: &dyn RailDeformation,
        wheelset: u32,
        side: usize,
        s_hint: f64,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        t: f64,
        scan: Scan,
    ) -> Result<WheelGeometry, ContactError> {
        let p = &self.params;
        let wheel_id = 2 * wheelset + side as u32;
        let sigma = if side == 0 { 1.0 } else { -1.0 };
        let e_y: Vector3<f64> = rotation.column(1).into();
        let c_datum = position + e_y * (sigma * p.datum_half_distance);
        let sec = track.section_near(side as u32, &c_datum, s_hint);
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

    /// Contact geometry at wheel profile coordinate `s` with the gap evaluation `e` there.
    #[allow(clippy::too_many_arguments)]
    fn candidate(
        &self,
        w: &WheelSetup,
        sec: &RailSection,
        s: f64,
        e: &GapEval,
        position: &Vector3<f64>,
        rotation: &Matrix3<f64>,
        sigma: f64,
        blend: Option<Blend>,
    ) -> ContactGeometry {
        let p = &self.params;
        let alpha = e.rail_slope.atan();
        // cos and sin of atan(m), algebraically.
        let ca = 1.0 / (1.0 + e.rail_slope * e.rail_slope).sqrt();
        let sa = e.rail_slope * ca;
        let normal = sec.n * (-sa) + sec.b * ca;
        let e_y: Vector3<f64> = rotation.column(1).into();
        let c_datum = position + e_y * (sigma * p.datum_half_distance);
        let wv = sec.b - e_y * sec.b.dot(&e_y);
        let wdir = wv / wv.norm();
        let r = p.nominal_radius + e.f;
        let wheel_point = c_datum + e_y * (sigma * s) - wdir * r;
        let x_long = sec.t.dot(&(wheel_point - sec.position));
        let rail_point = sec.position + sec.n * e.l + sec.b * e.rail_h + sec.t * x_long;
        let curv_a = ca.abs() / (2.0 * r);
        let mut curv_b = match blend {
            None => lateral_curvature(e),
            // Conformal valley: the point curvature here, limited to the range between the
            // minimum's and the valley mean (off the minimum the spline curvature can take any
            // value, e.g. negative on the concave part of g between two minima), blended into
            // the valley mean.
            Some(b) => {
                let (lo, hi) = if b.b_min <= b.b_c {
                    (b.b_min, b.b_c)
                } else {
                    (b.b_c, b.b_min)
                };
                (1.0 - b.lambda) * lateral_curvature(e).clamp(lo, hi) + b.lambda * b.b_c
            }
        };
        let curv_a = curv_a.max(MIN_CURVATURE_RATIO * curv_b.abs());
        curv_b = curv_b.max(MIN_CURVATURE_RATIO * curv_a);
        ContactGeometry {
            wheel_s: s,
            rail_y: w.sigma * (e.l - w.rail_off),
            gap: e.g,
            contact_angle: w.sigma * alpha,
            cos_contact_angle: ca,
            rolling_radius: r,
            curvature_a: curv_a,
            curvature_b: curv_b,
            wheel_point,
            rail_point,
            normal,
            s: sec.s + x_long,
            // Material point of the undeformed rail section (displacement and tilt removed).
            section_offset: [e.l - w.disp_n, e.rail_h - w.rail_dv - w.tilt * e.l],
            axes: [sec.t, sec.n, sec.b],
        }
    }

    /// Forces of one patch given its geometry, the elastic normal force, the wheelset state and
    /// the rail kinematics.
    pub fn patch_from_geometry(
        &self,
        wheel: u32,
        patch: u32,
        geo: &ContactGeometry,
        shape: &HertzShape,
        elastic_force: f64,
        state: &WheelsetState,
        rail: &RailKinematics,
    ) -> PatchResult {
        let p = &self.params;
        let side = wheel % 2;
        let point = 0.5 * (geo.wheel_point + geo.rail_point);
        let nrm = geo.normal;
        // Wheel material velocity at the (undeformed) wheel surface point, so that the
        // creepage matches the reported rolling radius (the midpoint would shift the radius by
        // half the interference).
        let v_wheel = state.velocity + state.omega.cross(&(geo.wheel_point - state.position));
        let v_rail = Vector3::from(rail.velocity);
        let dv = v_wheel - v_rail;
        let delta_dot = -dv.dot(&nrm);
        let n_force = match p.damping {
            Some((e, vref)) => lankarani_nikravesh(elastic_force, delta_dot, e, vref),
            None => elastic_force,
        };
        let t = geo.axes[0];
        let fwd = state.velocity.dot(&t);
        let dir = if fwd < 0.0 { -1.0 } else { 1.0 };
        let e1u = t - nrm * t.dot(&nrm);
        let e1 = e1u / e1u.norm() * dir;
        let e2 = nrm.cross(&e1);
        let speed = state.velocity.dot(&e1).abs().max(p.min_rolling_speed);
        let creepage = Creepage {
            longitudinal: dv.dot(&e1) / speed,
            lateral: dv.dot(&e2) / speed,
            spin: state.omega.dot(&nrm) / speed,
        };
        let hs = shape.at_load(elastic_force);
        let mech = PatchMechanics {
            a: hs.a,
            b: hs.b,
            shear_modulus: self.shear_modulus(),
            kalker: self.kalker.coefficients(hs.a, hs.b),
            normal_force: n_force,
            friction: p.friction,
            speed,
        };
        let creep = creep_forces(&p.creep, &mech, &creepage);
        let force_on_wheel = nrm * n_force + e1 * creep.fx + e2 * creep.fy;
        let moment = nrm * creep.mz;
        let rail_point = RailPoint {
            rail: side,
            _pad: 0,
            s: geo.s,
            offset: geo.section_offset,
        };
        let neg = -force_on_wheel;
        let negm = -moment;
        PatchResult {
            wheel,
            side,
            patch,
            point,
            normal: nrm,
            longitudinal: e1,
            lateral: e2,
            normal_force: n_force,
            creep,
            creepage,
            contact_angle: geo.contact_angle,
            rolling_radius: geo.rolling_radius,
            wheel_s: geo.wheel_s,
            rail_y: geo.rail_y,
            penetration: (-geo.gap * geo.cos_contact_angle).max(0.0),
            semi_axes: [hs.a, hs.b],
            max_pressure: hs.p0,
            force_on_wheel,
            q: force_on_wheel.dot(&geo.axes[2]),
            y: -force_on_wheel.dot(&geo.axes[1]),
            rail_point,
            load_on_rail: ContactLoad {
                wheel,
                patch,
                point: rail_point,
                force: [neg.x, neg.y, neg.z],
                moment: [negm.x, negm.y, negm.z],
            },
        }
    }

    /// Hertz shape of a candidate.
    pub fn hertz_shape(&self, geo: &ContactGeometry) -> HertzShape {
        HertzShape::new(
            geo.curvature_a,
            geo.curvature_b,
            combined_modulus(self.params.youngs_modulus, self.params.poisson_ratio),
        )
    }

    /// Evaluate the contact of one wheelset: search, normal and creep forces, totals.
    ///
    /// `wheelset` numbers the wheels (`2·wheelset + side`), `s_hint` is the centreline arc
    /// length near the wheelset (for the projection), `t` the time for the rail deformation.
    /// Patches without interference are `None`. No heap allocation. (Writes the result into a
    /// caller's buffer with [`Self::evaluate_into`].)
    pub fn evaluate<G: RailGeometry + ?Sized>(
        &self,
        track: &G,
        rails: &dyn RailDeformation,
        wheelset: u32,
        s_hint: f64,
        state: &WheelsetState,
        t: f64,
    ) -> Result<WheelsetContactResult, ContactError> {
        let mut result = WheelsetContactResult::empty(s_hint);
        self.evaluate_into(track, rails, wheelset, s_hint, state, t, &mut result)?;
        Ok(result)
    }

    /// [`Self::evaluate`] into `result` (every field overwritten; on an error its content is
    /// unspecified). The patches are built in place: a wheelset's result is ~1.7 kB (copies
    /// of such values, `memcpy`, were 2.9 % of the vehicle benchmark's instructions before
    /// this and the other in-place changes of session 4, 1.8 % after).
    #[allow(clippy::too_many_arguments)]
    pub fn evaluate_into<G: RailGeometry + ?Sized>(
        &self,
        track: &G,
        rails: &dyn RailDeformation,
        wheelset: u32,
        s_hint: f64,
        state: &WheelsetState,
        t: f64,
        result: &mut WheelsetContactResult,
    ) -> Result<(), ContactError> {
        let finite = state.position.iter().all(|v| v.is_finite())
            && state.rotation.iter().all(|v| v.is_finite())
            && state.velocity.iter().all(|v| v.is_finite())
            && state.omega.iter().all(|v| v.is_finite());
        if !finite {
            return Err(ContactError::NonFinite {
                wheelset,
                wheel: 2 * wheelset,
                what: "wheelset state",
            });
        }
        result.force = Vector3::zeros();
        result.moment = Vector3::zeros();
        result.section_s = [s_hint; 2];
        for p in result.patches.iter_mut() {
            *p = None;
        }
        for side in 0..2usize {
            let wheel = 2 * wheelset + side as u32;
            let geo = self.wheel_geometry(
                track,
                rails,
                wheelset,
                side,
                s_hint,
                &state.position,
                &state.rotation,
                t,
            )?;
            result.section_s[side] = geo.section_s;
            for slot in 0..2 {
                let Some(c) = &geo.candidates[slot] else {
                    continue;
                };
                if c.gap >= 0.0 {
                    continue;
                }
                let delta = -c.gap * c.cos_contact_angle;
                if delta > self.params.max_penetration {
                    return Err(ContactError::ExcessivePenetration {
                        wheel,
                        penetration: delta,
                        limit: self.params.max_penetration,
                    });
                }
                let shape = self.hertz_shape(c);
                let n_el = shape.force(delta);
                let pr = result.patches[2 * side + slot].insert(self.patch_from_geometry(
                    wheel,
                    slot as u32,
                    c,
                    &shape,
                    n_el,
                    state,
                    &geo.rail,
                ));
                if !pr.force_on_wheel.iter().all(|v| v.is_finite()) {
                    return Err(ContactError::NonFinite {
                        wheelset,
                        wheel,
                        what: "contact force",
                    });
                }
                result.force += pr.force_on_wheel;
                result.moment +=
                    (pr.point - state.position).cross(&pr.force_on_wheel) + pr.normal * pr.creep.mz;
            }
        }
        Ok(())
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

    /// Regression (session 4): the refinement threw away a converged Newton iterate. Newton
    /// from the bracket midpoint reached the root with a last step in [1e-12, 1e-8] m, the
    /// next iterate sat on the root, its rounded `g'` (±1e-17) made it a bracket end, the next
    /// Newton point equalled it, failed the strict "inside the bracket" test and was replaced
    /// by bisection of a bracket still ~0.5 mm wide, which went on to another minimum of the
    /// same 1 mm grid bracket (the flat S1002/UIC60 1:40 tread holds two there, 0.24 mm
    /// apart). Now a Newton step below `NEWTON_TOL` ends the iteration.
    ///
    /// The cases are the first wheels of the mb-vehicle benchmark (contact micro-benchmark
    /// and vehicle run) where this happened, as logged from the old code: 91 of its 652 000
    /// refinements. Reference: plain Newton from the midpoint (it converges inside the bracket
    /// for all of them); the refinement must return that root to 2e-9 m (the accepted step
    /// bounds the remaining error; doubled for margin), where the old code was ≥ 0.19 mm off.
    #[test]
    fn refinement_keeps_the_root_newton_converged_to() {
        let m = crate::config::ContactModelConfig::manchester()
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
