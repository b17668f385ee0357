//! The variable-step, variable-order Adams PECE integrator (see the crate documentation for
//! the method and its formulas).

use crate::{AdamsOptions, OdeError, OdeSystem, MAX_ORDER};

/// Rows of the difference table: `Φ_1 … Φ_{k+2}` for `k ≤ MAX_ORDER`.
const NPHI: usize = MAX_ORDER + 2;
/// Length of the 1-based coefficient arrays (`ψ_0 … ψ_{MAX_ORDER+2}`).
const NC: usize = MAX_ORDER + 3;
/// Shampine & Gordon's `u`: the smallest `u` with `1 + u > 1` in f64.
const U: f64 = f64::EPSILON;
/// Round-off floor of the step size relative to `|t|` (S&G `FOURU`).
const FOURU: f64 = 4.0 * U;
/// Two step sizes whose relative difference is below this count as "the same step size"
/// for the constant-step counter `ns` (see [`Adams`]). Shampine & Gordon compare bitwise;
/// the relaxed test keeps `ns` growing when `advance_to` splits a window into equal steps
/// whose sizes differ only by round-off of `t_out - t`.
const SAME_STEP_RTOL: f64 = 1e-6;
/// Relative slack when deciding how many equal steps to use to land on `t_out`.
const LANDING_SLACK: f64 = 1e-6;
/// Relative rounding allowance on `h_max` when splitting a window into equal steps.
const H_MAX_SLACK: f64 = 1e-12;

/// `|γ*_j|`, j = 0 … NC-1: the error constants of the constant-step Adams–Moulton formulas,
/// from the generating-function recurrence `γ*_0 = 1`, `γ*_m = -Σ_{j=1}^{m} γ*_{m-j}/(j+1)`
/// (Hairer–Nørsett–Wanner I, §III.1). Values: 1, 1/2, 1/12, 1/24, 19/720, 3/160, …
/// Shampine & Gordon's `GSTR(k)` is `|γ*_k|` rounded to three digits; we use the exact values.
const GSTAR: [f64; NC] = gstar_table();

const fn gstar_table() -> [f64; NC] {
    let mut g = [0.0; NC];
    g[0] = 1.0;
    let mut m = 1;
    while m < NC {
        let mut s = 0.0;
        let mut j = 1;
        while j <= m {
            s += g[m - j] / (j as f64 + 1.0);
            j += 1;
        }
        g[m] = -s;
        m += 1;
    }
    let mut i = 0;
    while i < NC {
        if g[i] < 0.0 {
            g[i] = -g[i];
        }
        i += 1;
    }
    g
}

/// Everything that defines the integrator's future: saved and restored by checkpoints.
#[derive(Debug, Clone)]
struct State {
    /// Current time `x_{n}`.
    t: f64,
    /// Start of the last accepted step (`= t` before the first step).
    t_prev: f64,
    /// Current solution `y_n`.
    y: Vec<f64>,
    /// `f(x_n, y_n)` (the final E of PECE).
    yp: Vec<f64>,
    /// Modified divided differences `Φ_i(n)`, row `i` (1-based) at `(i-1)·n`.
    phi: Vec<f64>,
    /// Propagated round-off correction of the corrector (S&G `PHI(·,15)`).
    rnd_corr: Vec<f64>,
    /// `ψ_i(n) = x_n - x_{n-i}`, 1-based; `psi[0] = 0`.
    psi: [f64; NC],
    /// Order for the next step.
    k: usize,
    /// Order used in the last accepted step (0 before the first step).
    kold: usize,
    /// Step size proposed for the next step.
    h: f64,
    /// Size of the last accepted step (0 before the first step).
    hold: f64,
    /// Number of consecutive steps taken with (essentially) the current step size.
    ns: usize,
    /// Start-up phase: order raised and step doubled after every step.
    phase1: bool,
    /// Whether the start-up block has run (false after `new` and `reset`).
    started: bool,
    /// True: no propagated round-off control (the tolerance is far above round-off).
    nornd: bool,
    steps: u64,
    rejected: u64,
    rhs_evals: u64,
}

impl State {
    /// Copies `src` into `self` reusing the allocations (no allocation when sizes agree).
    fn copy_from(&mut self, src: &State) {
        self.t = src.t;
        self.t_prev = src.t_prev;
        self.y.clone_from(&src.y);
        self.yp.clone_from(&src.yp);
        self.phi.clone_from(&src.phi);
        self.rnd_corr.clone_from(&src.rnd_corr);
        self.psi = src.psi;
        self.k = src.k;
        self.kold = src.kold;
        self.h = src.h;
        self.hold = src.hold;
        self.ns = src.ns;
        self.phase1 = src.phase1;
        self.started = src.started;
        self.nornd = src.nornd;
        self.steps = src.steps;
        self.rejected = src.rejected;
        self.rhs_evals = src.rhs_evals;
    }
}

/// Scratch arrays, allocated once in [`Adams::new`]; their content never outlives a step.
#[derive(Debug, Clone)]
struct Work {
    /// Error weights `atol + rtol·|y_i|` at the start of the step.
    w: Vec<f64>,
    /// Predicted solution `p_{n+1}`.
    p: Vec<f64>,
    /// `f(x_{n+1}, p_{n+1})`.
    fp: Vec<f64>,
    /// Corrected solution `y_{n+1}` (trial).
    ynew: Vec<f64>,
    /// `f(x_{n+1}, y_{n+1})` (trial).
    fnew: Vec<f64>,
    /// Predicted differences `Φ^p_i(n+1) = Σ_{j=i}^{k} Φ*_j(n)`, row `i` at `(i-1)·n`.
    phip: Vec<f64>,
    /// Round-off correction of the predictor (S&G `PHI(·,16)`).
    rnd_pred: Vec<f64>,
    /// Trial value of `State::rnd_corr`.
    rnd_corr_new: Vec<f64>,
}

/// Coefficients of one step attempt (1-based arrays).
#[derive(Debug, Clone, Copy)]
struct Coef {
    psi: [f64; NC],
    alpha: [f64; NC],
    beta: [f64; NC],
    sigma: [f64; NC],
    g: [f64; NC],
}

impl Coef {
    const ZERO: Coef = Coef {
        psi: [0.0; NC],
        alpha: [0.0; NC],
        beta: [0.0; NC],
        sigma: [0.0; NC],
        g: [0.0; NC],
    };

    /// Coefficients for a step of size `h` at order `k` from the history `psi_old = ψ(n)`.
    fn compute(&mut self, h: f64, k: usize, psi_old: &[f64; NC]) {
        // ψ_i(n+1) = h + ψ_{i-1}(n), kept for every i so that the history stays complete when
        // the order is raised later.
        self.psi[0] = 0.0;
        self.psi[1] = h;
        for i in 2..=MAX_ORDER + 1 {
            self.psi[i] = h + psi_old[i - 1];
        }
        for i in 1..=k + 1 {
            self.alpha[i] = h / self.psi[i];
        }
        self.beta[1] = 1.0;
        for i in 2..=k + 1 {
            self.beta[i] = self.beta[i - 1] * self.psi[i - 1] / psi_old[i - 1];
        }
        self.sigma[1] = 1.0;
        for i in 1..=k {
            self.sigma[i + 1] = i as f64 * self.alpha[i] * self.sigma[i];
        }
        // g_i = G_{i,1}, with G_{1,q} = 1/q and G_{i,q} = G_{i-1,q} - α_{i-1} G_{i-1,q+1}.
        let mut w = [0.0; NC + 1];
        for q in 1..=k + 1 {
            w[q] = 1.0 / q as f64;
        }
        self.g[1] = w[1];
        for i in 2..=k + 1 {
            let a = self.alpha[i - 1];
            for q in 1..=k + 2 - i {
                w[q] -= a * w[q + 1];
            }
            self.g[i] = w[1];
        }
    }
}

/// Variable-step, variable-order (1–12) Adams–Bashforth–Moulton PECE integrator in modified
/// divided-difference form, after Shampine & Gordon's DE/STEP/INTRP.
///
/// See the [crate documentation](crate) for the method (formulas and references). All arrays
/// are allocated in [`Adams::new`]; `advance_to`, `advance_past`, `dense`, `restore` (with a
/// checkpoint of the same integrator) and [`Adams::checkpoint_into`] do not allocate.
#[derive(Debug, Clone)]
pub struct Adams {
    opts: AdamsOptions,
    /// Per-component absolute tolerances (empty: `opts.atol` for every component).
    atol_vec: Vec<f64>,
    n: usize,
    st: State,
    wk: Work,
    c: Coef,
}

/// The full state of an [`Adams`] integrator: time, solution, difference table, step-size
/// history, order, proposed step, start-up flags and the statistics counters. Restoring it
/// makes the following integration bit-identical to the one after the checkpoint was taken.
/// The options are not part of it (they belong to the integrator).
#[derive(Debug, Clone)]
pub struct AdamsCheckpoint {
    st: State,
}

impl AdamsCheckpoint {
    /// Time of the checkpointed state (s).
    pub fn t(&self) -> f64 {
        self.st.t
    }
}

/// Integration statistics, cumulative since [`Adams::new`] (restored by [`Adams::restore`],
/// kept by [`Adams::reset`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Stats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected step attempts (error test failed or a non-finite evaluation).
    pub rejected_steps: u64,
    /// Right-hand-side evaluations (2 per accepted step, 1 per attempt rejected by the error
    /// test, 1 per start or restart; attempts rejected for NaN/∞ use 0–2).
    pub rhs_evals: u64,
    /// Order to be used for the next step (1 before the first step).
    pub order: usize,
    /// Step size proposed for the next step (s) (0 before the first step).
    pub h: f64,
    /// Size of the last accepted step (s) (0 before the first step).
    pub last_step: f64,
}

/// Index of the first non-finite entry.
fn first_non_finite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

/// Weighted RMS norm `sqrt((1/n) Σ (v_i/w_i)²)`.
fn rms(v: &[f64], w: &[f64]) -> f64 {
    let s: f64 = v.iter().zip(w).map(|(a, b)| (a / b) * (a / b)).sum();
    (s / v.len().max(1) as f64).sqrt()
}

fn same_step(h: f64, hold: f64) -> bool {
    (h - hold).abs() <= SAME_STEP_RTOL * hold.abs()
}

impl Adams {
    /// Creates an integrator at `(t0, y0)`. The right-hand side is first evaluated by the
    /// first `advance_*` call (the start-up step at order 1).
    ///
    /// Errors: [`OdeError::InvalidOptions`] (see [`AdamsOptions::validate`]),
    /// [`OdeError::NonFinite`] if `t0` or a component of `y0` is not finite.
    pub fn new(t0: f64, y0: &[f64], opts: AdamsOptions) -> Result<Self, OdeError> {
        opts.validate()?;
        if !t0.is_finite() {
            return Err(OdeError::InvalidTarget {
                time: t0,
                t_out: t0,
                reason: "the initial time is not finite",
            });
        }
        if let Some(index) = first_non_finite(y0) {
            return Err(OdeError::NonFinite { time: t0, index });
        }
        let n = y0.len();
        let z = vec![0.0; n];
        let st = State {
            t: t0,
            t_prev: t0,
            y: y0.to_vec(),
            yp: z.clone(),
            phi: vec![0.0; NPHI * n],
            rnd_corr: z.clone(),
            psi: [0.0; NC],
            k: 1,
            kold: 0,
            h: 0.0,
            hold: 0.0,
            ns: 0,
            phase1: true,
            started: false,
            nornd: true,
            steps: 0,
            rejected: 0,
            rhs_evals: 0,
        };
        let wk = Work {
            w: z.clone(),
            p: z.clone(),
            fp: z.clone(),
            ynew: z.clone(),
            fnew: z.clone(),
            phip: vec![0.0; (MAX_ORDER + 1) * n],
            rnd_pred: z.clone(),
            rnd_corr_new: z,
        };
        Ok(Self {
            opts,
            atol_vec: Vec::new(),
            n,
            st,
            wk,
            c: Coef::ZERO,
        })
    }

    /// Sets one absolute tolerance per component (units of that component), replacing
    /// [`AdamsOptions::atol`] in the weights `w_i = atol_i + rtol·|y_i|`. For systems whose
    /// components have different units (positions and velocities). Each must be finite and
    /// `> 0`; the length must be [`Self::dim`]. Not part of a checkpoint (an option).
    pub fn set_component_atol(&mut self, atol: &[f64]) -> Result<(), OdeError> {
        if atol.len() != self.n {
            return Err(OdeError::DimensionMismatch {
                what: "component atol",
                expected: self.n,
                got: atol.len(),
            });
        }
        if let Some(a) = atol.iter().find(|a| !(a.is_finite() && **a > 0.0)) {
            return Err(OdeError::InvalidOptions {
                field: "atol",
                reason: format!("component tolerances must be finite and > 0, got {a}"),
            });
        }
        self.atol_vec = atol.to_vec();
        Ok(())
    }

    /// Fill the error weights `w_i = atol_i + rtol·|y_i|` for the state `y`.
    fn weights(opts: &AdamsOptions, atol_vec: &[f64], y: &[f64], w: &mut [f64]) {
        if atol_vec.is_empty() {
            for (w, y) in w.iter_mut().zip(y) {
                *w = opts.atol + opts.rtol * y.abs();
            }
        } else {
            for ((w, y), a) in w.iter_mut().zip(y).zip(atol_vec) {
                *w = a + opts.rtol * y.abs();
            }
        }
    }

    /// The options this integrator was built with.
    pub fn options(&self) -> &AdamsOptions {
        &self.opts
    }

    /// Dimension `n` of the state.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Integrates to exactly `t_out` without ever evaluating the right-hand side beyond it
    /// ("tstop" mode: a coupling window end is a hard boundary). Afterwards `t() == t_out`
    /// bitwise and `y()` is the corrected solution of the last step, `y(t_out)`.
    ///
    /// When `t_out` is less than two proposed steps away, the remaining interval is split into
    /// equal steps (`m = ⌈(t_out - t)/h⌉`), so the last step is not a sliver. A remaining
    /// interval below the round-off floor `4·u·|t|` is covered by an Euler step
    /// `y += (t_out - t)·f(t, y)` (Shampine & Gordon's DE does the same).
    ///
    /// Errors: [`OdeError::InvalidTarget`] if `t_out` is not finite or `t_out < t()`;
    /// integration failures ([`OdeError::StepSizeTooSmall`], [`OdeError::NonFinite`],
    /// [`OdeError::TooManySteps`], [`OdeError::Rhs`]) leave the integrator at the last
    /// accepted step. `t_out == t()` is a no-op.
    pub fn advance_to<S: OdeSystem>(&mut self, sys: &mut S, t_out: f64) -> Result<(), OdeError> {
        self.advance(sys, t_out, true)
    }

    /// Integrates with free step sizes until `t() >= t_out`; the last step may end past
    /// `t_out` (the right-hand side may be evaluated beyond it). Use [`Adams::dense`] for the
    /// solution at `t_out`. A `t_out <= t()` is a no-op.
    ///
    /// Errors as for [`Adams::advance_to`].
    pub fn advance_past<S: OdeSystem>(&mut self, sys: &mut S, t_out: f64) -> Result<(), OdeError> {
        self.advance(sys, t_out, false)
    }

    fn advance<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t_out: f64,
        land: bool,
    ) -> Result<(), OdeError> {
        if sys.dim() != self.n {
            return Err(OdeError::DimensionMismatch {
                what: "system dim()",
                expected: self.n,
                got: sys.dim(),
            });
        }
        if !t_out.is_finite() {
            return Err(OdeError::InvalidTarget {
                time: self.st.t,
                t_out,
                reason: "the target time is not finite",
            });
        }
        if t_out <= self.st.t {
            if land && t_out < self.st.t {
                return Err(OdeError::InvalidTarget {
                    time: self.st.t,
                    t_out,
                    reason: "advance_to cannot go back in time (the integrator runs forward only)",
                });
            }
            return Ok(());
        }
        if !self.st.started {
            self.start(sys, t_out)?;
        }
        let mut steps_call: u64 = 0;
        loop {
            let remaining = t_out - self.st.t;
            if remaining <= 0.0 {
                break;
            }
            if land && remaining < FOURU * self.st.t.abs() {
                // Sub-round-off remainder: Euler extrapolation (S&G DE, "extrapolate and return").
                for (y, f) in self.st.y.iter_mut().zip(&self.st.yp) {
                    *y += remaining * f;
                }
                self.st.t = t_out;
                break;
            }
            if steps_call >= self.opts.max_steps {
                return Err(OdeError::TooManySteps {
                    time: self.st.t,
                    steps: steps_call,
                });
            }
            let h_max = self.opts.h_max;
            let hprop = self.st.h.min(h_max);
            let (h, land_at) = if land {
                let ratio = remaining / hprop;
                if ratio <= 1.0 + LANDING_SLACK && remaining <= h_max * (1.0 + H_MAX_SLACK) {
                    (remaining, Some(t_out))
                } else {
                    let mut m = (ratio - LANDING_SLACK).ceil().max(2.0);
                    if remaining / m > h_max * (1.0 + H_MAX_SLACK) {
                        m += 1.0;
                    }
                    (remaining / m, None)
                }
            } else {
                (hprop, None)
            };
            self.step(sys, h, land_at)?;
            steps_call += 1;
        }
        Ok(())
    }

    /// Start-up (S&G STEP block 0): first derivative, difference table `Φ_1 = f_0`,
    /// `Φ_2 = 0`, order 1, initial step, round-off control decision.
    fn start<S: OdeSystem>(&mut self, sys: &mut S, t_out: f64) -> Result<(), OdeError> {
        let st = &mut self.st;
        let wk = &mut self.wk;
        let n = self.n;
        if let Some(index) = first_non_finite(&st.y) {
            return Err(OdeError::NonFinite { time: st.t, index });
        }
        sys.rhs(st.t, &st.y, &mut st.yp)
            .map_err(|e| OdeError::Rhs {
                time: st.t,
                message: e.message,
            })?;
        st.rhs_evals += 1;
        if let Some(index) = first_non_finite(&st.yp) {
            return Err(OdeError::NonFinite { time: st.t, index });
        }
        st.phi.fill(0.0);
        st.phi[..n].copy_from_slice(&st.yp);
        st.rnd_corr.fill(0.0);
        Self::weights(&self.opts, &self.atol_vec, &st.y, &mut wk.w);
        let fnorm = rms(&st.yp, &wk.w);
        let mut absh = match self.opts.h_initial {
            Some(h0) => h0,
            None => {
                let mut a = t_out - st.t;
                if 16.0 * fnorm * a * a > 1.0 {
                    a = 0.25 / fnorm.sqrt();
                }
                a
            }
        };
        absh = absh.min(self.opts.h_max).max(FOURU * st.t.abs());
        st.h = absh;
        st.hold = 0.0;
        st.k = 1;
        st.kold = 0;
        st.ns = 0;
        st.phase1 = true;
        // Propagated round-off control when the tolerance is within a factor 100 of the
        // round-off level 2u·‖y‖ (S&G STEP blocks 0 and 1).
        let round = 2.0 * U * rms(&st.y, &wk.w);
        st.nornd = 0.5 > 100.0 * round;
        // Fictitious equidistant history: only multiplies zero differences.
        for (i, p) in st.psi.iter_mut().enumerate() {
            *p = i as f64 * absh;
        }
        st.t_prev = st.t;
        st.started = true;
        Ok(())
    }

    /// One accepted step (S&G STEP blocks 1–4), retrying with smaller steps after rejections.
    fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        mut h: f64,
        land_at: Option<f64>,
    ) -> Result<(), OdeError> {
        let n = self.n;
        let kmax = self.opts.max_order;
        let opts = self.opts;
        let st = &mut self.st;
        let wk = &mut self.wk;
        let c = &mut self.c;
        Self::weights(&opts, &self.atol_vec, &st.y, &mut wk.w);
        let mut ifail = 0u32;
        let mut last_non_finite: Option<(f64, usize)> = None;
        loop {
            // The landing attempt ends exactly on t_out; after a rejection h is smaller.
            let landing = matches!(land_at, Some(te) if h == te - st.t);
            let t_end = match land_at {
                Some(te) if landing => te,
                _ => st.t + h,
            };
            let hmin = opts.h_min.max(FOURU * st.t.abs());
            if (h < hmin && !landing) || t_end <= st.t {
                return Err(match last_non_finite {
                    Some((time, index)) => OdeError::NonFinite { time, index },
                    None => OdeError::StepSizeTooSmall { time: st.t, h },
                });
            }
            let k = st.k;
            let ns = if same_step(h, st.hold) {
                if st.ns <= st.kold {
                    st.ns + 1
                } else {
                    st.ns
                }
            } else {
                1
            };

            // ---- Block 1: coefficients; predict.
            c.compute(h, k, &st.psi);
            {
                let (b, g) = (&c.beta, &c.g);
                let row = |i: usize| (i - 1) * n..i * n;
                let phip = &mut wk.phip;
                let phi = &st.phi;
                let p = &mut wk.p;
                // Φ*_k = β_k Φ_k; Φ^p_k = Φ*_k.
                for ((pp, acc), ph) in phip[row(k)].iter_mut().zip(p.iter_mut()).zip(&phi[row(k)]) {
                    let v = b[k] * ph;
                    *pp = v;
                    *acc = g[k] * v;
                }
                // Φ^p_i = Φ*_i + Φ^p_{i+1}, summing g_i Φ*_i from i = k down to 1.
                for i in (1..k).rev() {
                    let (lo, hi) = phip.split_at_mut(i * n);
                    let cur = &mut lo[(i - 1) * n..];
                    let next = &hi[..n];
                    for l in 0..n {
                        let v = b[i] * phi[(i - 1) * n + l];
                        cur[l] = v + next[l];
                        p[l] += g[i] * v;
                    }
                }
                if st.nornd {
                    for l in 0..n {
                        p[l] = st.y[l] + h * p[l];
                    }
                } else {
                    for l in 0..n {
                        let tau = h * p[l] - st.rnd_corr[l];
                        p[l] = st.y[l] + tau;
                        wk.rnd_pred[l] = (p[l] - st.y[l]) - tau;
                    }
                }
            }
            // ---- Evaluate at the prediction (a non-finite prediction is a rejection and is
            // never passed to the user's function).
            let mut nonfin = first_non_finite(&wk.p);
            if nonfin.is_none() {
                sys.rhs(t_end, &wk.p, &mut wk.fp)
                    .map_err(|e| OdeError::Rhs {
                        time: t_end,
                        message: e.message,
                    })?;
                st.rhs_evals += 1;
                nonfin = first_non_finite(&wk.fp);
            }

            // ---- Block 2: error estimates at orders k, k-1, k-2.
            let mut knew = k;
            let mut erk = f64::INFINITY;
            let mut erkm1 = 0.0;
            let mut accept = false;
            if let Some(index) = nonfin {
                last_non_finite = Some((t_end, index));
            } else {
                let phi1 = &wk.phip[..n];
                let (mut sk, mut skm1, mut skm2) = (0.0, 0.0, 0.0);
                for l in 0..n {
                    let inv_w = 1.0 / wk.w[l];
                    let e = wk.fp[l] - phi1[l];
                    if k >= 3 {
                        let v = (wk.phip[(k - 2) * n + l] + e) * inv_w;
                        skm2 += v * v;
                    }
                    if k >= 2 {
                        let v = (wk.phip[(k - 1) * n + l] + e) * inv_w;
                        skm1 += v * v;
                    }
                    sk += (e * inv_w) * (e * inv_w);
                }
                let nf = n.max(1) as f64;
                let mut erkm2 = 0.0;
                if k >= 3 {
                    erkm2 = h * c.sigma[k - 1] * GSTAR[k - 2] * (skm2 / nf).sqrt();
                }
                if k >= 2 {
                    erkm1 = h * c.sigma[k] * GSTAR[k - 1] * (skm1 / nf).sqrt();
                }
                let temp5 = h * (sk / nf).sqrt();
                let err = temp5 * (c.g[k] - c.g[k + 1]).abs();
                erk = temp5 * c.sigma[k + 1] * GSTAR[k];
                if k >= 3 {
                    if erkm1.max(erkm2) <= erk {
                        knew = k - 1;
                    }
                } else if k == 2 && erkm1 <= 0.5 * erk {
                    knew = 1;
                }
                if err <= 1.0 {
                    // ---- Block 4: correct and evaluate.
                    let tg = h * c.g[k + 1];
                    if st.nornd {
                        for l in 0..n {
                            wk.ynew[l] = wk.p[l] + tg * (wk.fp[l] - wk.phip[l]);
                        }
                    } else {
                        for l in 0..n {
                            let rho = tg * (wk.fp[l] - wk.phip[l]) - wk.rnd_pred[l];
                            wk.ynew[l] = wk.p[l] + rho;
                            wk.rnd_corr_new[l] = (wk.ynew[l] - wk.p[l]) - rho;
                        }
                    }
                    match first_non_finite(&wk.ynew) {
                        Some(index) => last_non_finite = Some((t_end, index)),
                        None => {
                            sys.rhs(t_end, &wk.ynew, &mut wk.fnew)
                                .map_err(|e| OdeError::Rhs {
                                    time: t_end,
                                    message: e.message,
                                })?;
                            st.rhs_evals += 1;
                            match first_non_finite(&wk.fnew) {
                                Some(index) => last_non_finite = Some((t_end, index)),
                                None => accept = true,
                            }
                        }
                    }
                }
            }

            if !accept {
                // ---- Block 3: failed step. Nothing of the state was modified; shrink h.
                st.rejected += 1;
                st.phase1 = false;
                ifail += 1;
                let mut factor = 0.5;
                if ifail >= 3 {
                    knew = 1;
                }
                if ifail > 3 && erk.is_finite() && 0.5 < 0.25 * erk {
                    factor = (0.5 / erk).sqrt();
                }
                h *= factor;
                st.k = knew;
                continue;
            }

            // ---- Accepted: update the differences Φ_i(n+1) (i = 1 … k+2).
            let bk1 = c.beta[k + 1];
            for l in 0..n {
                let e = wk.fnew[l] - wk.phip[l];
                let old = st.phi[k * n + l];
                st.phi[(k + 1) * n + l] = e - bk1 * old;
                st.phi[k * n + l] = e;
            }
            for i in 1..=k {
                let (lo, hi) = st.phi.split_at_mut(k * n);
                let e_row = &hi[..n];
                let r = (i - 1) * n..i * n;
                for ((ph, pp), e) in lo[r.clone()].iter_mut().zip(&wk.phip[r]).zip(e_row) {
                    *ph = pp + e;
                }
            }
            st.psi = c.psi;
            st.t_prev = st.t;
            st.t = t_end;
            std::mem::swap(&mut st.y, &mut wk.ynew);
            std::mem::swap(&mut st.yp, &mut wk.fnew);
            if !st.nornd {
                std::mem::swap(&mut st.rnd_corr, &mut wk.rnd_corr_new);
            }
            st.kold = k;
            st.hold = h;
            st.ns = ns;
            st.steps += 1;

            // ---- Order selection for the next step.
            if knew + 1 == k || k == kmax {
                st.phase1 = false;
            }
            let mut k_next = k;
            if st.phase1 {
                k_next = k + 1;
                erk = 0.0;
            } else if knew + 1 == k {
                k_next = k - 1;
                erk = erkm1;
            } else if k < ns {
                // k+1 ≤ ns: the last k+1 steps had the same size, Φ_{k+2} is reliable.
                let erkp1 = h * GSTAR[k + 1] * rms(&st.phi[(k + 1) * n..(k + 2) * n], &wk.w);
                if k == 1 {
                    if erkp1 < 0.5 * erk && k < kmax {
                        k_next = 2;
                        erk = erkp1;
                    }
                } else if erkm1 <= erk.min(erkp1) {
                    k_next = k - 1;
                    erk = erkm1;
                } else if erkp1 < erk && k < kmax {
                    k_next = k + 1;
                    erk = erkp1;
                }
            }
            // ---- Step size for the next step.
            let mut hnew = 2.0 * h;
            if !st.phase1 && 0.5 < erk * 2f64.powi(k_next as i32 + 1) {
                if 0.5 >= erk {
                    hnew = h;
                } else {
                    let r = (0.5 / erk).powf(1.0 / (k_next as f64 + 1.0));
                    hnew = (h * r.clamp(0.5, 0.9)).max(FOURU * st.t.abs());
                }
            }
            st.h = hnew.min(opts.h_max);
            st.k = k_next;
            return Ok(());
        }
    }

    /// Dense output: the solution at `t` inside the last accepted step `[t_prev, t()]`, from
    /// the corrector polynomial of that step (S&G INTRP; see the crate documentation).
    /// At `t == t()` it returns `y()` exactly.
    ///
    /// Errors: [`OdeError::DimensionMismatch`] if `out.len() != dim()`,
    /// [`OdeError::OutsideDenseRange`] if `t` is outside the last step (before the first step
    /// the range is the single point `t()`).
    pub fn dense(&self, t: f64, out: &mut [f64]) -> Result<(), OdeError> {
        self.interpolate(t, Some(out), None)
    }

    /// Dense output of the solution and of its derivative `y'(t)` (the derivative of the
    /// interpolating polynomial) inside the last step. Errors as for [`Adams::dense`].
    pub fn dense_with_derivative(
        &self,
        t: f64,
        y_out: &mut [f64],
        yp_out: &mut [f64],
    ) -> Result<(), OdeError> {
        if yp_out.len() != self.n {
            return Err(OdeError::DimensionMismatch {
                what: "dense derivative buffer",
                expected: self.n,
                got: yp_out.len(),
            });
        }
        self.interpolate(t, Some(y_out), Some(yp_out))
    }

    fn interpolate(
        &self,
        t: f64,
        y_out: Option<&mut [f64]>,
        yp_out: Option<&mut [f64]>,
    ) -> Result<(), OdeError> {
        let n = self.n;
        let st = &self.st;
        if let Some(o) = &y_out {
            if o.len() != n {
                return Err(OdeError::DimensionMismatch {
                    what: "dense output buffer",
                    expected: n,
                    got: o.len(),
                });
            }
        }
        let slack = FOURU * st.t.abs().max(st.t_prev.abs());
        if !(t >= st.t_prev - slack && t <= st.t + slack) {
            return Err(OdeError::OutsideDenseRange {
                t,
                t_min: st.t_prev,
                t_max: st.t,
            });
        }
        let hi = t - st.t;
        if hi == 0.0 || st.kold == 0 {
            if let Some(o) = y_out {
                o.copy_from_slice(&st.y);
            }
            if let Some(o) = yp_out {
                o.copy_from_slice(&st.yp);
            }
            return Ok(());
        }
        // G_{1,q} = 1/q; G_{j,q} = γ_j G_{j-1,q} - η_j G_{j-1,q+1},
        // γ_j = (hi + ψ_{j-2})/ψ_{j-1}, η_j = hi/ψ_{j-1}; ρ_j = γ_j ρ_{j-1}.
        let ki = st.kold + 1;
        let mut w = [0.0; NC + 1];
        let mut g = [0.0; NC];
        let mut rho = [0.0; NC];
        for (q, wq) in w.iter_mut().enumerate().take(ki + 1).skip(1) {
            *wq = 1.0 / q as f64;
        }
        g[1] = 1.0;
        rho[1] = 1.0;
        for j in 2..=ki {
            let gamma = (hi + st.psi[j - 2]) / st.psi[j - 1];
            let eta = hi / st.psi[j - 1];
            for q in 1..=ki + 1 - j {
                w[q] = gamma * w[q] - eta * w[q + 1];
            }
            g[j] = w[1];
            rho[j] = gamma * rho[j - 1];
        }
        if let Some(o) = y_out {
            o.fill(0.0);
            for i in (1..=ki).rev() {
                for (ol, ph) in o.iter_mut().zip(&st.phi[(i - 1) * n..i * n]) {
                    *ol += g[i] * ph;
                }
            }
            for (ol, y) in o.iter_mut().zip(&st.y) {
                *ol = y + hi * *ol;
            }
        }
        if let Some(o) = yp_out {
            o.fill(0.0);
            for i in (1..=ki).rev() {
                for (ol, ph) in o.iter_mut().zip(&st.phi[(i - 1) * n..i * n]) {
                    *ol += rho[i] * ph;
                }
            }
        }
        Ok(())
    }

    /// Current time (s).
    pub fn t(&self) -> f64 {
        self.st.t
    }

    /// Current solution `y(t())`.
    pub fn y(&self) -> &[f64] {
        &self.st.y
    }

    /// Derivative `f(t(), y())` from the last evaluation (valid after the first step).
    pub fn yp(&self) -> &[f64] {
        &self.st.yp
    }

    /// Snapshot of the full state (allocates; see [`Adams::checkpoint_into`] for reuse).
    pub fn checkpoint(&self) -> AdamsCheckpoint {
        AdamsCheckpoint {
            st: self.st.clone(),
        }
    }

    /// Overwrites `c` with the current state, reusing its buffers (no allocation when `c`
    /// came from this integrator).
    pub fn checkpoint_into(&self, c: &mut AdamsCheckpoint) {
        c.st.copy_from(&self.st);
    }

    /// Restores a snapshot taken by [`Adams::checkpoint`]: afterwards the integrator behaves
    /// bit-identically to when the checkpoint was taken (statistics included).
    ///
    /// # Panics
    /// If the checkpoint comes from an integrator of another dimension (a programming error).
    pub fn restore(&mut self, c: &AdamsCheckpoint) {
        assert_eq!(
            c.st.y.len(),
            self.n,
            "AdamsCheckpoint of dimension {} restored into an integrator of dimension {}",
            c.st.y.len(),
            self.n
        );
        self.st.copy_from(&c.st);
    }

    /// Restarts at `(t, y)` with order 1 and a fresh start-up phase (discards the history),
    /// e.g. after a discontinuity of the right-hand side. Statistics are kept.
    ///
    /// # Panics
    /// If `y.len() != dim()` (a programming error).
    pub fn reset(&mut self, t: f64, y: &[f64]) {
        assert_eq!(
            y.len(),
            self.n,
            "Adams::reset: state length differs from dim()"
        );
        self.st.t = t;
        self.st.t_prev = t;
        self.st.y.copy_from_slice(y);
        self.st.started = false;
        self.st.k = 1;
        self.st.kold = 0;
        self.st.hold = 0.0;
        self.st.h = 0.0;
        self.st.ns = 0;
        self.st.phase1 = true;
    }

    /// Statistics (cumulative) and the current order and step size.
    pub fn stats(&self) -> Stats {
        Stats {
            steps: self.st.steps,
            rejected_steps: self.st.rejected,
            rhs_evals: self.st.rhs_evals,
            order: self.st.k,
            h: self.st.h,
            last_step: self.st.hold,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gstar_matches_known_adams_moulton_constants() {
        // Exact rationals of the Adams–Moulton γ*_j (HNW I, §III.1, table of implicit Adams
        // coefficients).
        let exact = [
            1.0,
            1.0 / 2.0,
            1.0 / 12.0,
            1.0 / 24.0,
            19.0 / 720.0,
            3.0 / 160.0,
            863.0 / 60480.0,
            275.0 / 24192.0,
            33953.0 / 3628800.0,
        ];
        for (j, e) in exact.iter().enumerate() {
            // The recurrence accumulates a few rounding errors: 1e-14 relative is ample.
            assert!((GSTAR[j] - e).abs() <= 1e-14 * e, "gamma*_{j}");
        }
    }

    #[test]
    fn constant_step_g_are_adams_bashforth_coefficients() {
        // With constant steps, ψ_i = i·h, α_i = 1/i, and g_i must equal the AB coefficients
        // γ_{i-1} = 1, 1/2, 5/12, 3/8, 251/720, 95/288, 19087/60480 (HNW I, §III.1, table of
        // explicit Adams coefficients).
        let h = 0.1;
        // History of constant steps, built the way the integrator builds it.
        let mut psi = [0.0; NC];
        for i in 1..NC {
            psi[i] = h + psi[i - 1];
        }
        let mut c = Coef::ZERO;
        c.compute(h, 6, &psi);
        let exact = [
            1.0,
            0.5,
            5.0 / 12.0,
            3.0 / 8.0,
            251.0 / 720.0,
            95.0 / 288.0,
            19087.0 / 60480.0,
        ];
        for (i, e) in exact.iter().enumerate() {
            assert!((c.g[i + 1] - e).abs() <= 1e-14, "g_{}", i + 1);
            // ψ_i(n+1) and ψ_i(n) are computed by the same additions: β is 1 exactly.
            assert_eq!(c.beta[i + 1], 1.0);
        }
        // σ_{i+1} = i! Π α = 1 for constant steps.
        for i in 1..=7 {
            assert!((c.sigma[i] - 1.0).abs() <= 1e-15);
        }
    }
}
