//! Newmark time integration of `M a + C v + K d = f` (thesis §3.2.2, eqs. 3.21–3.26).
//!
//! With γ and β the Newmark parameters (the thesis calls them ζ and γ; trapezoidal rule
//! γ = ½, β = ¼ by default), the constants of eq. (3.26) are
//! `a0 = 1/(βΔt²)`, `a1 = γ/(βΔt)`, `a2 = 1/(βΔt)`, `a3 = 1/(2β) − 1`, `a4 = γ/β − 1`,
//! `a5 = Δt/2 (γ/β − 2)`, `a6 = Δt(1 − γ)`, `a7 = γΔt`.
//! `K̂ = K + a0 M + a1 C` (eq. 3.24) is factorised **once** (sparse Cholesky, AMD ordering). Each
//! step forms `f̂ = f + M(a0 d + a2 v + a3 a) + C(a1 d + a4 v + a5 a)` (eq. 3.25, one fused pass
//! over the shared pattern), solves `K̂ d_{t+Δt} = f̂` (eq. 3.23), and updates
//! `a_{t+Δt} = a0 (d_{t+Δt} − d_t) − a2 v_t − a3 a_t` (eq. 3.21 generalised) and
//! `v_{t+Δt} = v_t + a6 a_t + a7 a_{t+Δt}` (eq. 3.22 generalised).
//!
//! Loads come through one trait, [`LoadSource`]; inside a step the contact loads are iterated
//! (§3.2.2.2): the first prediction of the contact-point kinematics is the state at `t`, and the
//! loop stops when `max |Δd| < ε_d` and `max |Δv| < ε_v` over the contact points. Sources whose
//! loads do not depend on the kinematics (moving loads, recordings) take one solve per step.
//!
//! Time is `t = n Δt` from the integer step counter `n`, never accumulated. No allocation and no
//! re-factorisation happen inside the time loop (all buffers are sized at construction).
//!
//! **Moving window** ([`NewmarkParams::window`], `[solver.window]`): the same scheme on a moving
//! active sub-domain around the loads, with the rest of the track held in its static gravity
//! state (superposition `d = d_g + u`, see [`crate::window`]). [`Newmark::advance`] shifts the
//! window before a step when the loads approach its front; [`Newmark::step`] never shifts (call
//! [`Newmark::ensure_window_for_loads`] first, before the checkpoint of a co-simulation window,
//! so that a rollback never crosses a shift). Only a shift allocates (sub-matrix extraction,
//! numeric re-factorisation on the reused symbolic analysis). The state accessors
//! ([`Newmark::displacement`] …, [`Newmark::rail_kinematics`]) always give the **total** state
//! of the whole track in global DOF numbering; checkpoints hold only the window's dynamic state.

use crate::error::{FeError, Result};
use crate::factor::Cholesky;
use crate::model::TrackModel;
use crate::rail_point::{locate, Located};
use crate::statics::diag_pos;
use crate::window::{Placement, WindowParams, WindowPos, OUTSIDE};
use coupling::{ContactLoad, RailKinematics, RailPoint};
use std::cell::Cell;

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
    /// Optional moving active window (`[solver.window]`, [`crate::window`]); absent = the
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

/// Saved solver state for rollback (co-simulation windows).
///
/// Full-domain solver: `d`, `v`, `a` are the whole state. Windowed solver: they are the
/// window's dynamic state `u, u̇, ü` in window-local numbering, and `window` says which window
/// (the held part of the track is constant, so this is the whole state).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Checkpoint {
    /// Step index.
    pub step: u64,
    /// Displacements.
    pub d: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
    /// Accelerations.
    pub a: Vec<f64>,
    /// The active window the state belongs to (`None`: full domain, or a full-state copy from
    /// [`Newmark::full_state_into`]).
    pub window: Option<WindowPos>,
}

/// Per-step statistics.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepReport {
    /// Step index reached.
    pub step: u64,
    /// Time reached [s].
    pub time: f64,
    /// Solves done in this step (contact iterations).
    pub iterations: usize,
    /// Final max |Δd| at the contact points [m].
    pub residual_displacement: f64,
    /// Final max |Δv| at the contact points [m/s].
    pub residual_velocity: f64,
    /// Whether the moving window shifted before this step.
    pub shifted: bool,
}

/// The upper triangle of M and C (diagonal included) on their own compact pattern: the entries
/// where M or C is non-zero, so the per-step SpMV of eq. (3.25) reads about a quarter of the bytes
/// of the full shared pattern.
#[derive(Debug, Clone)]
struct MassDamping {
    col_ptr: Vec<u32>,
    row: Vec<u32>,
    m: Vec<f64>,
    c: Vec<f64>,
}

impl MassDamping {
    fn new(sys: &crate::assembly::System) -> MassDamping {
        let mut col_ptr = Vec::with_capacity(sys.n + 1);
        let (mut row, mut m, mut c) = (Vec::new(), Vec::new(), Vec::new());
        col_ptr.push(0);
        for j in 0..sys.n {
            let a = sys.col_ptr[j] as usize;
            for p in a..a + sys.col_nnz_upper[j] as usize {
                if sys.m[p] != 0.0 || sys.c[p] != 0.0 {
                    row.push(sys.row_idx[p]);
                    m.push(sys.m[p]);
                    c.push(sys.c[p]);
                }
            }
            col_ptr.push(row.len() as u32);
        }
        MassDamping { col_ptr, row, m, c }
    }

    /// From an upper-triangle CSC sub-matrix (window), keeping the entries where M or C ≠ 0.
    fn from_upper(u: &LocalUpper) -> MassDamping {
        let n = u.col_nnz.len();
        let mut col_ptr = Vec::with_capacity(n + 1);
        let (mut row, mut m, mut c) = (Vec::new(), Vec::new(), Vec::new());
        col_ptr.push(0);
        for j in 0..n {
            for p in u.col_ptr[j] as usize..u.col_ptr[j + 1] as usize {
                if u.m[p] != 0.0 || u.c[p] != 0.0 {
                    row.push(u.row[p]);
                    m.push(u.m[p]);
                    c.push(u.c[p]);
                }
            }
            col_ptr.push(row.len() as u32);
        }
        MassDamping { col_ptr, row, m, c }
    }

    /// `y = g + M x1 + C x2` using the symmetric upper storage (one pass over the values).
    fn apply(&self, g: &[f64], x1: &[f64], x2: &[f64], y: &mut [f64]) {
        y.copy_from_slice(g);
        for j in 0..y.len() {
            let (a, b) = (self.col_ptr[j] as usize, self.col_ptr[j + 1] as usize);
            let (u, w) = (x1[j], x2[j]);
            let mut acc = 0.0;
            for p in a..b {
                let i = self.row[p] as usize;
                let (mv, cv) = (self.m[p], self.c[p]);
                if i == j {
                    acc += mv * u + cv * w;
                } else {
                    y[i] += mv * u + cv * w;
                    acc += mv * x1[i] + cv * x2[i];
                }
            }
            y[j] += acc;
        }
    }
}

/// The upper triangle (diagonal last in each column) of the window's principal sub-matrices.
#[derive(Debug, Default)]
struct LocalUpper {
    col_ptr: Vec<u32>,
    col_nnz: Vec<u32>,
    row: Vec<u32>,
    /// `K + a0 M + a1 C` (eq. 3.24), same arithmetic as the full-domain K̂.
    khat: Vec<f64>,
    k: Vec<f64>,
    m: Vec<f64>,
    c: Vec<f64>,
}

/// Extract the principal sub-matrices of the window DOFs `glob` (sorted global DOFs;
/// `loc_of[global]` = local index or [`OUTSIDE`]). Global DOFs are numbered along the track, so
/// the map is monotone and the rows stay sorted and upper.
fn extract_upper(
    sys: &crate::assembly::System,
    glob: &[u32],
    loc_of: &[u32],
    kc: &[f64; 8],
) -> LocalUpper {
    let mut u = LocalUpper {
        col_ptr: Vec::with_capacity(glob.len() + 1),
        col_nnz: Vec::with_capacity(glob.len()),
        ..Default::default()
    };
    u.col_ptr.push(0);
    for &g in glob {
        let a = sys.col_ptr[g as usize] as usize;
        let before = u.row.len();
        for p in a..a + sys.col_nnz_upper[g as usize] as usize {
            let l = loc_of[sys.row_idx[p] as usize];
            if l != OUTSIDE {
                u.row.push(l);
                u.khat.push(sys.k[p] + kc[0] * sys.m[p] + kc[1] * sys.c[p]);
                u.k.push(sys.k[p]);
                u.m.push(sys.m[p]);
                u.c.push(sys.c[p]);
            }
        }
        u.col_nnz.push((u.row.len() - before) as u32);
        u.col_ptr.push(u.row.len() as u32);
    }
    u
}

/// The free DOFs of the active nodes of window `p`, ascending.
fn window_dofs(model: &TrackModel, place: &Placement, p: WindowPos) -> Vec<u32> {
    let sys = &model.system;
    let mut g = Vec::new();
    for node in 0..model.mesh.nodes.len() {
        if place.node_active(p, node) {
            for c in 0..6 {
                let j = sys.dof[6 * node + c];
                if j != crate::assembly::FIXED {
                    g.push(j);
                }
            }
        }
    }
    debug_assert!(g.windows(2).all(|w| w[0] < w[1]));
    g
}

/// Regularised static stiffness on an upper pattern: `ε · max_i K_ii` (ε = 1e-12, as
/// [`crate::statics::StaticOptions`]) added to the rotational diagonal entries (the diagonal is
/// the last entry of each upper column). `owner(j)` is the component of column `j`.
fn regularise(col_ptr: &[u32], k: &mut [f64], kmax: f64, owner: impl Fn(usize) -> u8) {
    for j in 0..col_ptr.len() - 1 {
        if owner(j) >= 3 {
            k[col_ptr[j + 1] as usize - 1] += 1e-12 * kmax;
        }
    }
}

/// The moving-window part of the solver state.
#[derive(Debug)]
struct Windowed {
    place: Placement,
    pos: WindowPos,
    /// Window-local → global DOF.
    glob: Vec<u32>,
    /// Global → window-local DOF, or [`OUTSIDE`].
    loc_of: Vec<u32>,
    /// Static gravity solution of the whole track, `d_g`.
    d_static: Vec<f64>,
    /// `r_g = f_g − K d_g` (global).
    g_resid: Vec<f64>,
    /// `r_g` on the window DOFs: the load-independent force of eq. (3.25) for `u`.
    g_local: Vec<f64>,
    /// Total state of the whole track, `d = d_g + u` (held: `d_g`), `v`, `a`.
    d: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    /// The upper pattern the current factor was built on.
    col_ptr: Vec<u32>,
    col_nnz: Vec<u32>,
    row: Vec<u32>,
    /// max |K_ii| of the whole track (regularisation of the static solves).
    kmax: f64,
    stats: WindowStats,
}

/// Counters and the current position of the moving window.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct WindowStats {
    /// Back section [m] (−inf: the window reaches the track start).
    pub back_s: f64,
    /// Front section [m] (+inf: the track end).
    pub front_s: f64,
    /// Active (integrated) DOFs.
    pub active_dofs: usize,
    /// Window changes after the first placement (shifts, and re-windowing on restore).
    pub shifts: u64,
    /// Full symbolic + numeric factorisations of the window K̂ (new pattern).
    pub symbolic_factorisations: u64,
    /// Numeric re-factorisations on a reused symbolic analysis.
    pub numeric_refactorisations: u64,
}

/// Capacity reserved for points and loads (a six-car trainset has 96 wheels × 2 patches).
pub const LOAD_CAPACITY: usize = 256;

const KHAT_WHAT: &str = "K̂ = K + a0 M + a1 C";

/// The Newmark solver on a built track model.
#[derive(Debug)]
pub struct Newmark {
    model: TrackModel,
    params: NewmarkParams,
    k: [f64; 8],
    khat: Cholesky,
    step: u64,
    /// Active state (full domain: the state; windowed: the window's `u, u̇, ü`).
    d: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    x1: Vec<f64>,
    x2: Vec<f64>,
    base: Vec<f64>,
    mc: MassDamping,
    rhs: Vec<f64>,
    win: Option<Box<Windowed>>,
    points: Vec<RailPoint>,
    located: Vec<Located>,
    kin: Vec<RailKinematics>,
    kin_new: Vec<RailKinematics>,
    loads: Vec<ContactLoad>,
    hints: [Cell<usize>; 2],
}

impl Newmark {
    /// Build the solver: factorise `K̂` once. The full-domain solver starts at rest and
    /// undeformed; the windowed one ([`NewmarkParams::window`]) at rest in the static gravity
    /// state `d_g` (one factorisation of the whole K), with the window at the track start. Call
    /// [`Newmark::initialise_static`] to start from static equilibrium under loads.
    pub fn new(model: TrackModel, params: NewmarkParams) -> Result<Newmark> {
        params.validate("<solver>", "solver")?;
        let k = params.constants();
        let sys = &model.system;
        let n = sys.n;
        let (khat, mc, win) = match params.window {
            None => {
                let khat_vals: Vec<f64> = (0..sys.nnz())
                    .map(|p| sys.k[p] + k[0] * sys.m[p] + k[1] * sys.c[p])
                    .collect();
                let khat = Cholesky::factorize(
                    n,
                    &sys.col_ptr,
                    &sys.col_nnz_upper,
                    &sys.row_idx,
                    &khat_vals,
                    KHAT_WHAT,
                )?;
                (khat, MassDamping::new(sys), None)
            }
            Some(wp) => {
                let (khat, mc, w) = Self::first_window(&model, &k, wp)?;
                (khat, mc, Some(Box::new(w)))
            }
        };
        let na = win.as_ref().map_or(n, |w| w.glob.len());
        Ok(Newmark {
            params,
            k,
            khat,
            step: 0,
            d: vec![0.0; na],
            v: vec![0.0; na],
            a: vec![0.0; na],
            x1: vec![0.0; na],
            x2: vec![0.0; na],
            base: vec![0.0; na],
            mc,
            rhs: vec![0.0; na],
            win,
            points: Vec::with_capacity(LOAD_CAPACITY),
            located: Vec::with_capacity(LOAD_CAPACITY),
            kin: Vec::with_capacity(LOAD_CAPACITY),
            kin_new: Vec::with_capacity(LOAD_CAPACITY),
            loads: Vec::with_capacity(LOAD_CAPACITY),
            hints: [Cell::new(0), Cell::new(0)],
            model,
        })
    }

    /// Static gravity state of the whole track and the first window (at the track start).
    fn first_window(
        model: &TrackModel,
        k: &[f64; 8],
        wp: WindowParams,
    ) -> Result<(Cholesky, MassDamping, Windowed)> {
        let sys = &model.system;
        let n = sys.n;
        let place = Placement::new(&model.mesh, wp)?;
        let mut kmax: f64 = 0.0;
        for j in 0..n {
            kmax = kmax.max(sys.k[diag_pos(sys, j)].abs());
        }
        let mut d_static = vec![0.0; n];
        let mut g_resid = vec![0.0; n];
        if model.gravity.iter().any(|&g| g != 0.0) {
            let mut kv = sys.k.clone();
            for j in 0..n {
                if sys.dof_owner[j].1 >= 3 {
                    kv[diag_pos(sys, j)] += 1e-12 * kmax;
                }
            }
            let mut kc = Cholesky::factorize(
                n,
                &sys.col_ptr,
                &sys.col_nnz_upper,
                &sys.row_idx,
                &kv,
                "K (static gravity state of the whole track)",
            )?;
            d_static.copy_from_slice(&model.gravity);
            kc.solve_in_place(&mut d_static);
            sys.spmv(&sys.k, &d_static, &mut g_resid);
            for (r, g) in g_resid.iter_mut().zip(&model.gravity) {
                *r = g - *r;
            }
        }
        let pos = place.from_first(0);
        let glob = window_dofs(model, &place, pos);
        let mut loc_of = vec![OUTSIDE; n];
        for (i, &g) in glob.iter().enumerate() {
            loc_of[g as usize] = i as u32;
        }
        let u = extract_upper(sys, &glob, &loc_of, k);
        let khat = Cholesky::factorize(
            glob.len(),
            &u.col_ptr,
            &u.col_nnz,
            &u.row,
            &u.khat,
            KHAT_WHAT,
        )?;
        let mc = MassDamping::from_upper(&u);
        let g_local = glob.iter().map(|&g| g_resid[g as usize]).collect();
        let stats = WindowStats {
            back_s: place.back_s(pos),
            front_s: place.front_s(pos),
            active_dofs: glob.len(),
            shifts: 0,
            symbolic_factorisations: 1,
            numeric_refactorisations: 0,
        };
        let w = Windowed {
            place,
            pos,
            glob,
            loc_of,
            d: d_static.clone(),
            v: vec![0.0; n],
            a: vec![0.0; n],
            d_static,
            g_resid,
            g_local,
            col_ptr: u.col_ptr,
            col_nnz: u.col_nnz,
            row: u.row,
            kmax,
            stats,
        };
        Ok((khat, mc, w))
    }

    /// Move the window to `p`: extract the sub-matrices, factorise (reusing the symbolic
    /// analysis when the pattern is unchanged), map the state by global DOF. Allocates.
    fn set_window(&mut self, p: WindowPos) -> Result<()> {
        let Some(w) = self.win.as_deref() else {
            return Ok(());
        };
        if w.pos == p {
            return Ok(());
        }
        let sys = &self.model.system;
        let glob = window_dofs(&self.model, &w.place, p);
        let mut loc_of = vec![OUTSIDE; sys.n];
        for (i, &g) in glob.iter().enumerate() {
            loc_of[g as usize] = i as u32;
        }
        let u = extract_upper(sys, &glob, &loc_of, &self.k);
        let n = glob.len();
        let (mut d, mut v, mut a) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (i, &g) in glob.iter().enumerate() {
            let o = w.loc_of[g as usize];
            if o != OUTSIDE {
                d[i] = self.d[o as usize];
                v[i] = self.v[o as usize];
                a[i] = self.a[o as usize];
            }
        }
        let same = u.col_ptr == w.col_ptr && u.row == w.row;
        if same {
            self.khat
                .refactorize(&u.col_ptr, &u.col_nnz, &u.row, &u.khat, KHAT_WHAT)?;
        } else {
            self.khat = Cholesky::factorize(n, &u.col_ptr, &u.col_nnz, &u.row, &u.khat, KHAT_WHAT)?;
        }
        self.mc = MassDamping::from_upper(&u);
        let Some(w) = self.win.as_deref_mut() else {
            return Ok(());
        };
        // DOFs leaving the window return to the held state; entering ones were held.
        for &g in &w.glob {
            let g = g as usize;
            if loc_of[g] == OUTSIDE {
                w.d[g] = w.d_static[g];
                w.v[g] = 0.0;
                w.a[g] = 0.0;
            }
        }
        w.g_local = glob.iter().map(|&g| w.g_resid[g as usize]).collect();
        w.glob = glob;
        w.loc_of = loc_of;
        w.col_ptr = u.col_ptr;
        w.col_nnz = u.col_nnz;
        w.row = u.row;
        w.pos = p;
        w.stats.back_s = w.place.back_s(p);
        w.stats.front_s = w.place.front_s(p);
        w.stats.active_dofs = n;
        w.stats.shifts += 1;
        if same {
            w.stats.numeric_refactorisations += 1;
        } else {
            w.stats.symbolic_factorisations += 1;
        }
        self.d = d;
        self.v = v;
        self.a = a;
        self.x1 = vec![0.0; n];
        self.x2 = vec![0.0; n];
        self.base = vec![0.0; n];
        self.rhs = vec![0.0; n];
        self.scatter();
        Ok(())
    }

    /// Write the window's `d_g + u`, `u̇`, `ü` into the total state vectors.
    fn scatter(&mut self) {
        if let Some(w) = self.win.as_deref_mut() {
            for (i, &g) in w.glob.iter().enumerate() {
                let g = g as usize;
                w.d[g] = w.d_static[g] + self.d[i];
                w.v[g] = self.v[i];
                w.a[g] = self.a[i];
            }
        }
    }

    /// Shift the moving window, if needed, so that loads spanning the centreline arc lengths
    /// `[s_min, s_max]` are inside it with the configured margins (repeated shifts by
    /// `shift_m`). Returns whether it moved. A no-op for the full-domain solver. Errors: a load
    /// off the meshed track, or a load span that does not fit the window.
    pub fn ensure_window(&mut self, s_min: f64, s_max: f64) -> Result<bool> {
        let Some(w) = self.win.as_deref() else {
            return Ok(false);
        };
        match w.place.next(w.pos, s_min, s_max)? {
            None => Ok(false),
            Some(p) => {
                self.set_window(p)?;
                Ok(true)
            }
        }
    }

    /// [`Newmark::ensure_window`] for the arc lengths of `loads` (no-op when empty).
    pub fn ensure_window_for_loads(&mut self, loads: &[ContactLoad]) -> Result<bool> {
        if self.win.is_none() || loads.is_empty() {
            return Ok(false);
        }
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        for l in loads {
            if !l.point.s.is_finite() {
                return Err(FeError::Load(format!(
                    "non-finite arc length of the load of wheel {} patch {}",
                    l.wheel, l.patch
                )));
            }
            lo = lo.min(l.point.s);
            hi = hi.max(l.point.s);
        }
        self.ensure_window(lo, hi)
    }

    /// Position and counters of the moving window (`None`: full domain).
    pub fn window_stats(&self) -> Option<WindowStats> {
        self.win.as_deref().map(|w| w.stats)
    }

    /// The current window position (`None`: full domain).
    pub fn window_pos(&self) -> Option<WindowPos> {
        self.win.as_deref().map(|w| w.pos)
    }

    /// The static gravity state `d_g` of the whole track that the windowed solver holds
    /// outside its window (`None`: full domain).
    pub fn static_state(&self) -> Option<&[f64]> {
        self.win.as_deref().map(|w| w.d_static.as_slice())
    }

    /// Number of DOFs integrated per step (all DOFs for the full domain).
    pub fn active_dof_count(&self) -> usize {
        self.d.len()
    }

    /// Set the initial state to static equilibrium under gravity and `loads`, at rest:
    /// `K d0 = f_g + Σ Nᵀ f_c`, `v0 = a0 = 0` (consistent with eq. 3.1 at t = 0). This avoids the
    /// start-up transient of a suddenly applied load, which the trapezoidal rule would not damp
    /// in the high-frequency modes. Uses a second (temporary) factorisation of K, with the
    /// rotational regularisation of [`crate::statics::StaticOptions`] (ε = 1e-12).
    ///
    /// Windowed solver: first places the window over `loads`, then `d0 = d_g + u0` with
    /// `K_w u0 = Σ Nᵀ f_c` on the window (same regularisation, with `max K_ii` of the whole
    /// track) — the window's own static equilibrium, so the run starts without a transient.
    pub fn initialise_static(&mut self, loads: &[ContactLoad]) -> Result<()> {
        if self.win.is_some() {
            return self.initialise_static_window(loads);
        }
        let sys = &self.model.system;
        let n = sys.n;
        let mut kv = sys.k.clone();
        let mut maxd: f64 = 0.0;
        for j in 0..n {
            maxd = maxd.max(kv[diag_pos(sys, j)].abs());
        }
        for j in 0..n {
            if sys.dof_owner[j].1 >= 3 {
                kv[diag_pos(sys, j)] += 1e-12 * maxd;
            }
        }
        let mut kc = Cholesky::factorize(
            n,
            &sys.col_ptr,
            &sys.col_nnz_upper,
            &sys.row_idx,
            &kv,
            "K (initial equilibrium)",
        )?;
        let mut f = self.model.gravity.clone();
        for l in loads {
            let loc = self.locate(&l.point)?;
            loc.add_load(&l.force, &l.moment, &mut f);
        }
        kc.solve_in_place(&mut f);
        self.d.copy_from_slice(&f);
        self.v.iter_mut().for_each(|x| *x = 0.0);
        self.a.iter_mut().for_each(|x| *x = 0.0);
        Ok(())
    }

    fn initialise_static_window(&mut self, loads: &[ContactLoad]) -> Result<()> {
        self.ensure_window_for_loads(loads)?;
        let n = self.d.len();
        let mut f = vec![0.0; n];
        for l in loads {
            let mut loc = self.locate(&l.point)?;
            self.localise(&mut loc, &l.point)?;
            loc.add_load(&l.force, &l.moment, &mut f);
        }
        let Some(w) = self.win.as_deref() else {
            return Ok(());
        };
        let sys = &self.model.system;
        let mut u = extract_upper(sys, &w.glob, &w.loc_of, &self.k);
        regularise(&u.col_ptr, &mut u.k, w.kmax, |j| {
            sys.dof_owner[w.glob[j] as usize].1
        });
        let mut kc = Cholesky::factorize(
            n,
            &u.col_ptr,
            &u.col_nnz,
            &u.row,
            &u.k,
            "K (initial equilibrium on the window)",
        )?;
        kc.solve_in_place(&mut f);
        self.d.copy_from_slice(&f);
        self.v.iter_mut().for_each(|x| *x = 0.0);
        self.a.iter_mut().for_each(|x| *x = 0.0);
        self.scatter();
        Ok(())
    }

    /// Map a located load point to window-local DOFs; error if any DOF is held.
    fn localise(&self, loc: &mut Located, p: &RailPoint) -> Result<()> {
        let Some(w) = self.win.as_deref() else {
            return Ok(());
        };
        for q in 0..12 {
            let j = loc.dofs[q];
            if j != crate::assembly::FIXED {
                let l = w.loc_of[j as usize];
                if l == OUTSIDE {
                    return Err(FeError::LoadOutsideWindow {
                        rail: p.rail,
                        s: p.s,
                        back: w.stats.back_s,
                        front: w.stats.front_s,
                    });
                }
                loc.dofs[q] = l;
            }
        }
        Ok(())
    }

    /// The model.
    pub fn model(&self) -> &TrackModel {
        &self.model
    }
    /// The parameters.
    pub fn params(&self) -> &NewmarkParams {
        &self.params
    }
    /// Current step index n.
    pub fn step_index(&self) -> u64 {
        self.step
    }
    /// Current time `n Δt` [s].
    pub fn time(&self) -> f64 {
        self.step as f64 * self.params.time_step
    }
    /// Total displacements of the whole track (free DOFs, global numbering).
    pub fn displacement(&self) -> &[f64] {
        self.win.as_deref().map_or(&self.d, |w| &w.d)
    }
    /// Velocities (whole track).
    pub fn velocity(&self) -> &[f64] {
        self.win.as_deref().map_or(&self.v, |w| &w.v)
    }
    /// Accelerations (whole track).
    pub fn acceleration(&self) -> &[f64] {
        self.win.as_deref().map_or(&self.a, |w| &w.a)
    }
    /// The factorisation of K̂ (of the window, for the windowed solver).
    pub fn factor(&self) -> &Cholesky {
        &self.khat
    }

    /// Set the state from whole-track vectors (e.g. initial conditions in tests). Windowed
    /// solver: only the window's DOFs are taken (`u = d − d_g`); the rest stays held.
    pub fn set_state(&mut self, d: &[f64], v: &[f64], a: &[f64]) {
        match self.win.as_deref() {
            None => {
                self.d.copy_from_slice(d);
                self.v.copy_from_slice(v);
                self.a.copy_from_slice(a);
            }
            Some(w) => {
                for (i, &g) in w.glob.iter().enumerate() {
                    let g = g as usize;
                    self.d[i] = d[g] - w.d_static[g];
                    self.v[i] = v[g];
                    self.a[i] = a[g];
                }
                self.scatter();
            }
        }
    }

    /// Save the state (allocates the checkpoint).
    pub fn checkpoint(&self) -> Checkpoint {
        let mut c = Checkpoint::default();
        self.checkpoint_into(&mut c);
        c
    }

    /// Save the state into an existing checkpoint (no allocation once sized). Windowed solver:
    /// the window's dynamic state and position (module docs of [`Checkpoint`]).
    pub fn checkpoint_into(&self, c: &mut Checkpoint) {
        c.step = self.step;
        c.window = self.window_pos();
        c.d.clear();
        c.d.extend_from_slice(&self.d);
        c.v.clear();
        c.v.extend_from_slice(&self.v);
        c.a.clear();
        c.a.extend_from_slice(&self.a);
    }

    /// Copy the total state of the whole track (global numbering) into `c`, with
    /// `c.window = None`: e.g. a reference state for [`Newmark::rail_kinematics_of`]. Not a
    /// restorable checkpoint of a windowed solver.
    pub fn full_state_into(&self, c: &mut Checkpoint) {
        c.step = self.step;
        c.window = None;
        c.d.clear();
        c.d.extend_from_slice(self.displacement());
        c.v.clear();
        c.v.extend_from_slice(self.velocity());
        c.a.clear();
        c.a.extend_from_slice(self.acceleration());
    }

    /// Restore a state saved by [`Newmark::checkpoint`]. Exact (bit-identical continuation).
    /// A checkpoint of another window position moves the window back to it first (extraction
    /// and re-factorisation; a co-simulation never needs this, as shifts happen before the
    /// checkpoint of a coupling window). No allocation otherwise.
    pub fn restore(&mut self, c: &Checkpoint) -> Result<()> {
        let mismatch =
            |what: String| FeError::Load(format!("checkpoint does not match the solver: {what}"));
        match (self.window_pos(), c.window) {
            (None, None) => {}
            (Some(cur), Some(p)) => {
                if cur != p {
                    self.set_window(p)?;
                }
            }
            (cur, p) => {
                return Err(mismatch(format!(
                    "solver window {cur:?}, checkpoint window {p:?}"
                )))
            }
        }
        if c.d.len() != self.d.len() || c.v.len() != self.d.len() || c.a.len() != self.d.len() {
            return Err(mismatch(format!(
                "{} active DOFs, checkpoint holds {}",
                self.d.len(),
                c.d.len()
            )));
        }
        self.step = c.step;
        self.d.copy_from_slice(&c.d);
        self.v.copy_from_slice(&c.v);
        self.a.copy_from_slice(&c.a);
        self.scatter();
        Ok(())
    }

    /// Kinematics of a rail point in the current state (search from the last element used on
    /// that rail). Outside a moving window this is the held static state.
    pub fn rail_kinematics(&self, p: &RailPoint) -> Result<RailKinematics> {
        let loc = self.locate(p)?;
        Ok(loc.kinematics(self.displacement(), self.velocity()))
    }

    /// Rail kinematics at a rail point, interpolated from a given whole-track state `d`, `v`
    /// (e.g. a stored reference state) instead of the current one; same search and shape
    /// functions as [`Newmark::rail_kinematics`] (eqs. 3.27–3.34), and no copy of the state.
    pub fn rail_kinematics_of(
        &self,
        p: &RailPoint,
        d: &[f64],
        v: &[f64],
    ) -> Result<RailKinematics> {
        let loc = self.locate(p)?;
        Ok(loc.kinematics(d, v))
    }

    fn locate(&self, p: &RailPoint) -> Result<Located> {
        let h = self
            .hints
            .get(p.rail as usize)
            .map(|c| c.get())
            .unwrap_or(0);
        let loc = locate(
            &self.model.mesh,
            &self.model.system,
            self.model.geometry.as_ref(),
            p,
            h,
        )?;
        if let Some(c) = self.hints.get(p.rail as usize) {
            c.set(loc.element);
        }
        Ok(loc)
    }

    /// Form the load-independent part of `f̂` (eq. 3.25), `f_g + M(a0 d + a2 v + a3 a) +
    /// C(a1 d + a4 v + a5 a)`, into `base` (windowed: `r_g` on the window instead of `f_g`).
    fn form_base(&mut self) {
        let k = &self.k;
        for i in 0..self.d.len() {
            let (d, v, a) = (self.d[i], self.v[i], self.a[i]);
            self.x1[i] = k[0] * d + k[2] * v + k[3] * a;
            self.x2[i] = k[1] * d + k[4] * v + k[5] * a;
        }
        let g: &[f64] = match self.win.as_deref() {
            Some(w) => &w.g_local,
            None => &self.model.gravity,
        };
        self.mc.apply(g, &self.x1, &self.x2, &mut self.base);
    }

    /// Number of stored entries of the compact upper M/C pattern used per step.
    pub fn mass_damping_nnz(&self) -> usize {
        self.mc.row.len()
    }

    /// Solve for `d_{t+Δt}` into `rhs` with the loads in `self.loads`.
    fn solve_with_loads(&mut self) -> Result<()> {
        self.rhs.copy_from_slice(&self.base);
        for i in 0..self.loads.len() {
            let l = self.loads[i];
            if !l.is_finite() {
                return Err(FeError::Load(format!(
                    "non-finite contact load (wheel {}, patch {}) at step {}",
                    l.wheel,
                    l.patch,
                    self.step + 1
                )));
            }
            let mut loc = self.locate(&l.point)?;
            self.localise(&mut loc, &l.point)?;
            loc.add_load(&l.force, &l.moment, &mut self.rhs);
        }
        self.khat.solve_in_place(&mut self.rhs);
        Ok(())
    }

    /// Accept `rhs` as `d_{t+Δt}`: update a and v (eqs. 3.21–3.22), check divergence.
    fn accept(&mut self) -> Result<()> {
        let k = self.k;
        let bound = self.params.divergence_bound;
        let mut bad: Option<usize> = None;
        match self.win.as_deref_mut() {
            None => {
                for i in 0..self.d.len() {
                    let dn = self.rhs[i];
                    let an = k[0] * (dn - self.d[i]) - k[2] * self.v[i] - k[3] * self.a[i];
                    self.v[i] += k[6] * self.a[i] + k[7] * an;
                    self.a[i] = an;
                    self.d[i] = dn;
                    if bad.is_none() && (!dn.is_finite() || dn.abs() > bound) {
                        bad = Some(i);
                    }
                }
            }
            Some(w) => {
                for i in 0..self.d.len() {
                    let dn = self.rhs[i];
                    let an = k[0] * (dn - self.d[i]) - k[2] * self.v[i] - k[3] * self.a[i];
                    let vn = self.v[i] + k[6] * self.a[i] + k[7] * an;
                    self.v[i] = vn;
                    self.a[i] = an;
                    self.d[i] = dn;
                    let g = w.glob[i] as usize;
                    let total = w.d_static[g] + dn;
                    w.d[g] = total;
                    w.v[g] = vn;
                    w.a[g] = an;
                    if bad.is_none() && (!total.is_finite() || total.abs() > bound) {
                        bad = Some(g);
                    }
                }
            }
        }
        self.step += 1;
        if let Some(i) = bad {
            let x = self.displacement()[i];
            let (node, comp) = self.model.system.dof_owner[i];
            return Err(FeError::Diverged {
                step: self.step,
                time: self.time(),
                dof: i,
                node: node as usize,
                component: comp as usize,
                value: x,
                reason: if x.is_finite() {
                    format!("|value| exceeds the divergence bound {bound}")
                } else {
                    "not finite".into()
                },
            });
        }
        Ok(())
    }

    /// Advance exactly one Δt with the given loads (no iteration): the co-simulation hook. The
    /// loads act at the end of the step, `t_{n+1}`. Never shifts a moving window (a load
    /// outside it is an error): call [`Newmark::ensure_window_for_loads`] first.
    pub fn step(&mut self, loads: &[ContactLoad]) -> Result<()> {
        self.form_base();
        self.loads.clear();
        self.loads.extend_from_slice(loads);
        self.solve_with_loads()?;
        self.accept()
    }

    /// New displacement and velocity of global DOF `j` from `d` = `rhs` (prediction).
    fn predicted_dof(&self, j: usize) -> (f64, f64) {
        let k = &self.k;
        let (l, offset) = match self.win.as_deref() {
            None => (j, 0.0),
            Some(w) => {
                let l = w.loc_of[j];
                if l == OUTSIDE {
                    return (w.d_static[j], 0.0);
                }
                (l as usize, w.d_static[j])
            }
        };
        let dn = self.rhs[l];
        let an = k[0] * (dn - self.d[l]) - k[2] * self.v[l] - k[3] * self.a[l];
        (offset + dn, self.v[l] + k[6] * self.a[l] + k[7] * an)
    }

    /// Kinematics at the located points from `d` = `rhs` (prediction) and the implied velocity.
    fn predicted_kinematics(&self, out: &mut Vec<RailKinematics>) {
        out.clear();
        for loc in &self.located {
            let mut du = nalgebra::SMatrix::<f64, 12, 1>::zeros();
            let mut dv = nalgebra::SMatrix::<f64, 12, 1>::zeros();
            for q in 0..12 {
                let j = loc.dofs[q];
                if j != crate::assembly::FIXED {
                    let (dn, vn) = self.predicted_dof(j as usize);
                    du[q] = dn;
                    dv[q] = vn;
                }
            }
            let u = loc.global * du;
            let w = loc.global * dv;
            out.push(RailKinematics {
                displacement: [u[0], u[1], u[2]],
                rotation: [u[3], u[4], u[5]],
                velocity: [w[0], w[1], w[2]],
            });
        }
    }

    /// Advance one Δt with loads from `src`, iterating on the contact loads until ε_d and ε_v
    /// hold at the contact points (§3.2.2.2). A moving window shifts, if needed, after the
    /// first evaluation of the loads and before the step is formed.
    pub fn advance(&mut self, src: &mut dyn LoadSource) -> Result<StepReport> {
        let n1 = self.step + 1;
        let t = n1 as f64 * self.params.time_step;
        let mut points = std::mem::take(&mut self.points);
        points.clear();
        let r = src.points(n1, t, &mut points);
        self.points = points;
        r?;
        self.located.clear();
        self.kin.clear();
        for i in 0..self.points.len() {
            let p = self.points[i];
            let loc = self.locate(&p)?;
            let k = loc.kinematics(self.displacement(), self.velocity());
            self.located.push(loc);
            self.kin.push(k);
        }
        let iterate = src.uses_kinematics() && !self.points.is_empty();
        let mut report = StepReport {
            step: n1,
            time: t,
            ..Default::default()
        };
        let mut loads = std::mem::take(&mut self.loads);
        let mut kin_new = std::mem::take(&mut self.kin_new);
        let result = (|| -> Result<()> {
            loop {
                loads.clear();
                src.loads(n1, t, &self.kin, &mut loads)?;
                if report.iterations == 0 {
                    report.shifted = self.ensure_window_for_loads(&loads)?;
                    self.form_base();
                }
                std::mem::swap(&mut self.loads, &mut loads);
                let r = self.solve_with_loads();
                std::mem::swap(&mut self.loads, &mut loads);
                r?;
                report.iterations += 1;
                if !iterate {
                    return Ok(());
                }
                self.predicted_kinematics(&mut kin_new);
                let (mut dd, mut dv) = (0.0f64, 0.0f64);
                for (a, b) in kin_new.iter().zip(&self.kin) {
                    for c in 0..3 {
                        dd = dd.max((a.displacement[c] - b.displacement[c]).abs());
                        dv = dv.max((a.velocity[c] - b.velocity[c]).abs());
                    }
                }
                report.residual_displacement = dd;
                report.residual_velocity = dv;
                std::mem::swap(&mut self.kin, &mut kin_new);
                if dd < self.params.tolerance_displacement && dv < self.params.tolerance_velocity {
                    return Ok(());
                }
                if report.iterations >= self.params.max_iterations {
                    return Err(FeError::NotConverged {
                        step: n1,
                        time: t,
                        iterations: report.iterations,
                        dd,
                        dv,
                    });
                }
            }
        })();
        self.loads = loads;
        self.kin_new = kin_new;
        result?;
        self.accept()?;
        Ok(report)
    }

    /// Total kinetic + strain energy `½ vᵀ M v + ½ dᵀ K d` [J] of the whole track (allocates;
    /// for tests).
    pub fn energy(&self) -> f64 {
        let sys = &self.model.system;
        let (d, v) = (self.displacement(), self.velocity());
        let mut y = vec![0.0; sys.n];
        sys.spmv(&sys.m, v, &mut y);
        let kin: f64 = 0.5 * y.iter().zip(v).map(|(a, b)| a * b).sum::<f64>();
        sys.spmv(&sys.k, d, &mut y);
        let pot: f64 = 0.5 * y.iter().zip(d).map(|(a, b)| a * b).sum::<f64>();
        kin + pot
    }
}
