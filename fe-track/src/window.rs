//! The moving active window of a Newmark run (DESIGN.md §8: "a shorter active domain … is where
//! large speed-ups live"): its parameters are [`WindowParams`], its placement on the mesh is
//! [`Placement`], and [`Windowed`] is the part of the solver state that the window adds to
//! [`crate::Newmark`].
//!
//! **Superposition.** The track is linear, so the total displacement is split as
//! `d = d_g + u`: `d_g = K⁻¹ f_g` is the static gravity solution of the *whole* track (one
//! sparse Cholesky of the full K at construction, with the rotational regularisation of
//! [`crate::StaticOptions`]), and `u` is the response to the contact loads,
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

mod placement;

pub use placement::WindowPos;
pub(crate) use placement::{Placement, OUTSIDE};

use crate::assembly::{System, FIXED};
use crate::config::WindowParams;
use crate::error::{FeError, Result};
use crate::factor::Cholesky;
use crate::mass_damping::MassDamping;
use crate::model::TrackModel;
use crate::rail_point::Located;
use crate::statics::diag_pos;
use coupling::RailPoint;

/// The name of K̂ in factorisation errors.
pub(crate) const KHAT_WHAT: &str = "K̂ = K + a0 M + a1 C";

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

impl LocalUpper {
    fn mass_damping(&self) -> MassDamping {
        MassDamping::from_upper(&self.col_ptr, &self.row, &self.m, &self.c)
    }
}

/// Extract the principal sub-matrices of the window DOFs `glob` (sorted global DOFs;
/// `loc_of[global]` = local index or [`OUTSIDE`]). Global DOFs are numbered along the track, so
/// the map is monotone and the rows stay sorted and upper.
fn extract_upper(sys: &System, glob: &[u32], loc_of: &[u32], kc: &[f64; 8]) -> LocalUpper {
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
                if j != FIXED {
                    g.push(j);
                }
            }
        }
    }
    debug_assert!(g.windows(2).all(|w| w[0] < w[1]));
    g
}

/// The global → window-local DOF map of the window DOFs `glob`.
fn local_map(n: usize, glob: &[u32]) -> Vec<u32> {
    let mut loc_of = vec![OUTSIDE; n];
    for (i, &g) in glob.iter().enumerate() {
        loc_of[g as usize] = i as u32;
    }
    loc_of
}

/// Regularised static stiffness on an upper pattern: `ε · max_i K_ii` (ε = 1e-12, as
/// [`crate::StaticOptions`]) added to the rotational diagonal entries (the diagonal is
/// the last entry of each upper column). `owner(j)` is the component of column `j`.
fn regularise(col_ptr: &[u32], k: &mut [f64], kmax: f64, owner: impl Fn(usize) -> u8) {
    for j in 0..col_ptr.len() - 1 {
        if owner(j) >= 3 {
            k[col_ptr[j + 1] as usize - 1] += 1e-12 * kmax;
        }
    }
}

/// The moving-window part of the solver state (module docs): the held static state, the
/// window's DOF maps and sparsity pattern, and the total state of the whole track. The
/// window's own dynamic state `u, u̇, ü` (window-local numbering) stays in the solver, which
/// integrates it exactly like a full-domain state.
#[derive(Debug)]
pub(crate) struct Windowed {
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

impl Windowed {
    /// The static gravity state of the whole track and the first window (at the track start),
    /// with the window's K̂ factorised (Newmark constants `kc`, eq. 3.26) and its M, C.
    pub(crate) fn new(
        model: &TrackModel,
        kc: &[f64; 8],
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
        let pos = place.starting_at(0);
        let glob = window_dofs(model, &place, pos);
        let loc_of = local_map(n, &glob);
        let u = extract_upper(sys, &glob, &loc_of, kc);
        let khat = Cholesky::factorize(
            glob.len(),
            &u.col_ptr,
            &u.col_nnz,
            &u.row,
            &u.khat,
            KHAT_WHAT,
        )?;
        let mc = u.mass_damping();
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

    /// Move the window to `p` (a different position): extract the sub-matrices, factorise
    /// into `khat` (reusing the symbolic analysis when the pattern is unchanged), and map the
    /// window-local state `d`, `v`, `a` by global DOF (entering DOFs start at zero, leaving ones
    /// return to the held state). Returns the new window's M, C. Allocates. On error nothing
    /// but `khat` has changed.
    pub(crate) fn move_to(
        &mut self,
        model: &TrackModel,
        kc: &[f64; 8],
        p: WindowPos,
        khat: &mut Cholesky,
        d: &mut Vec<f64>,
        v: &mut Vec<f64>,
        a: &mut Vec<f64>,
    ) -> Result<MassDamping> {
        let sys = &model.system;
        let glob = window_dofs(model, &self.place, p);
        let loc_of = local_map(sys.n, &glob);
        let u = extract_upper(sys, &glob, &loc_of, kc);
        let n = glob.len();
        let (mut nd, mut nv, mut na) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        for (i, &g) in glob.iter().enumerate() {
            let o = self.loc_of[g as usize];
            if o != OUTSIDE {
                nd[i] = d[o as usize];
                nv[i] = v[o as usize];
                na[i] = a[o as usize];
            }
        }
        let same = u.col_ptr == self.col_ptr && u.row == self.row;
        if same {
            khat.refactorize(&u.col_ptr, &u.col_nnz, &u.row, &u.khat, KHAT_WHAT)?;
        } else {
            *khat = Cholesky::factorize(n, &u.col_ptr, &u.col_nnz, &u.row, &u.khat, KHAT_WHAT)?;
        }
        let mc = u.mass_damping();
        // DOFs leaving the window return to the held state; entering ones were held.
        for &g in &self.glob {
            let g = g as usize;
            if loc_of[g] == OUTSIDE {
                self.d[g] = self.d_static[g];
                self.v[g] = 0.0;
                self.a[g] = 0.0;
            }
        }
        self.g_local = glob.iter().map(|&g| self.g_resid[g as usize]).collect();
        self.glob = glob;
        self.loc_of = loc_of;
        self.col_ptr = u.col_ptr;
        self.col_nnz = u.col_nnz;
        self.row = u.row;
        self.pos = p;
        self.stats.back_s = self.place.back_s(p);
        self.stats.front_s = self.place.front_s(p);
        self.stats.active_dofs = n;
        self.stats.shifts += 1;
        if same {
            self.stats.numeric_refactorisations += 1;
        } else {
            self.stats.symbolic_factorisations += 1;
        }
        *d = nd;
        *v = nv;
        *a = na;
        Ok(mc)
    }

    /// The window to use for loads spanning the arc lengths `[s_min, s_max]`: `None` if the
    /// current one covers them with the margins ([`Placement::next`]).
    pub(crate) fn next_pos(&self, s_min: f64, s_max: f64) -> Result<Option<WindowPos>> {
        self.place.next(self.pos, s_min, s_max)
    }

    /// Write the window's `d_g + u`, `u̇`, `ü` (window-local `d`, `v`, `a`) into the total
    /// state of the whole track.
    pub(crate) fn scatter(&mut self, d: &[f64], v: &[f64], a: &[f64]) {
        for (i, &g) in self.glob.iter().enumerate() {
            let g = g as usize;
            self.d[g] = self.d_static[g] + d[i];
            self.v[g] = v[i];
            self.a[g] = a[i];
        }
    }

    /// The window-local state `u = d − d_g`, `u̇ = v`, `ü = a` of the whole-track vectors
    /// `d`, `v`, `a` (global numbering), into `ld`, `lv`, `la`.
    pub(crate) fn gather(
        &self,
        d: &[f64],
        v: &[f64],
        a: &[f64],
        ld: &mut [f64],
        lv: &mut [f64],
        la: &mut [f64],
    ) {
        for (i, &g) in self.glob.iter().enumerate() {
            let g = g as usize;
            ld[i] = d[g] - self.d_static[g];
            lv[i] = v[g];
            la[i] = a[g];
        }
    }

    /// Accept the solution `rhs` = `u_{t+Δt}` of a step: update the window-local `d`, `v`, `a`
    /// (eqs. 3.21–3.22 with the constants `k`) and the total state. Returns the first global
    /// DOF whose total displacement is not finite or exceeds `bound`.
    pub(crate) fn accept(
        &mut self,
        k: &[f64; 8],
        rhs: &[f64],
        d: &mut [f64],
        v: &mut [f64],
        a: &mut [f64],
        bound: f64,
    ) -> Option<usize> {
        let mut bad: Option<usize> = None;
        for i in 0..d.len() {
            let dn = rhs[i];
            let an = k[0] * (dn - d[i]) - k[2] * v[i] - k[3] * a[i];
            let vn = v[i] + k[6] * a[i] + k[7] * an;
            v[i] = vn;
            a[i] = an;
            d[i] = dn;
            let g = self.glob[i] as usize;
            let total = self.d_static[g] + dn;
            self.d[g] = total;
            self.v[g] = vn;
            self.a[g] = an;
            if bad.is_none() && (!total.is_finite() || total.abs() > bound) {
                bad = Some(g);
            }
        }
        bad
    }

    /// Map a located load point to window-local DOFs; error if any DOF is held.
    pub(crate) fn localise(&self, loc: &mut Located, p: &RailPoint) -> Result<()> {
        for q in 0..12 {
            let j = loc.dofs[q];
            if j != FIXED {
                let l = self.loc_of[j as usize];
                if l == OUTSIDE {
                    return Err(FeError::LoadOutsideWindow {
                        rail: p.rail,
                        s: p.s,
                        back: self.stats.back_s,
                        front: self.stats.front_s,
                    });
                }
                loc.dofs[q] = l;
            }
        }
        Ok(())
    }

    /// Solve the window's static equilibrium `K_w u = f` in place (window-local `f`), with
    /// the rotational regularisation `ε · max K_ii` of the whole track (ε = 1e-12). Uses a
    /// temporary factorisation.
    pub(crate) fn solve_static(&self, sys: &System, kc: &[f64; 8], f: &mut [f64]) -> Result<()> {
        let mut u = extract_upper(sys, &self.glob, &self.loc_of, kc);
        regularise(&u.col_ptr, &mut u.k, self.kmax, |j| {
            sys.dof_owner[self.glob[j] as usize].1
        });
        let mut kf = Cholesky::factorize(
            self.glob.len(),
            &u.col_ptr,
            &u.col_nnz,
            &u.row,
            &u.k,
            "K (initial equilibrium on the window)",
        )?;
        kf.solve_in_place(f);
        Ok(())
    }

    /// Number of window DOFs.
    pub(crate) fn active_dofs(&self) -> usize {
        self.glob.len()
    }

    /// The current position.
    pub(crate) fn pos(&self) -> WindowPos {
        self.pos
    }

    /// Position and counters.
    pub(crate) fn stats(&self) -> WindowStats {
        self.stats
    }

    /// `r_g` on the window DOFs (window-local).
    pub(crate) fn g_local(&self) -> &[f64] {
        &self.g_local
    }

    /// The static gravity state `d_g` of the whole track.
    pub(crate) fn static_state(&self) -> &[f64] {
        &self.d_static
    }

    /// Window-local index of global DOF `j`, or `None` when it is held.
    #[inline]
    pub(crate) fn local(&self, j: usize) -> Option<usize> {
        let l = self.loc_of[j];
        (l != OUTSIDE).then_some(l as usize)
    }

    /// Total displacements of the whole track.
    pub(crate) fn displacement(&self) -> &[f64] {
        &self.d
    }

    /// Velocities of the whole track.
    pub(crate) fn velocity(&self) -> &[f64] {
        &self.v
    }

    /// Accelerations of the whole track.
    pub(crate) fn acceleration(&self) -> &[f64] {
        &self.a
    }
}
