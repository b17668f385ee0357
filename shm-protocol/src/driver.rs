//! The coupling driver (DESIGN §5, thesis §3.4 and Annex B).
//!
//! Window `n → n+1`, iteration `k` (block Gauss-Seidel on the rail kinematics):
//!
//! 1. the vehicle integrates over `[t_n, t_{n+1}]` with the rail kinematics guess `g_k` at
//!    `t_{n+1}` (from the predictor when `k = 0`, else from the relaxed last iterate), and
//!    returns the contact loads at `t_{n+1}`;
//! 2. the track solves the window under those loads and returns the rail kinematics `x_k` at
//!    the load points;
//! 3. the residual `r_k = x_k − g_k` is measured as `res_d = max |Δdisplacement|` [m] and
//!    `res_v = max |Δvelocity|` [m/s]. The window has converged when `res_d ≤ ε_d` and
//!    `res_v ≤ ε_v`; then both sides keep their state ("Converged"). Otherwise the next guess
//!    is `g_{k+1} = g_k + ω_k r_k` and both sides roll back to their checkpoint at `t_n`.
//!
//! The relaxation factor is constant (`ω_k = ω_0`) or Aitken's dynamic one (Irons & Tuck;
//! Küttler & Wall 2008): `ω_k = −ω_{k−1} · r_{k−1}ᵀ(r_k − r_{k−1}) / |r_k − r_{k−1}|²`, on the
//! vector of displacements, rotations and `Δt`-scaled velocities (so that all entries are
//! lengths or angles of one scale) per wheel and rail, which keeps its size when contact
//! patches appear or vanish (`slot_residuals`), clamped to `[−2, 2]`. The guess at a patch
//! that appeared is the guess the vehicle actually used there (`guess_at_loads`).
//!
//! The explicit mode does one pass per window (`k = 0` only), with the predictor's guess.
//!
//! The one-way mode (`coupling.mode = "one_way"`, thesis §3.5.2 Case 2 "realistic vehicle
//! forces from a vehicle simulation") does one pass per window with **zero** rail kinematics
//! for the vehicle: the vehicle runs on rigid rails, and the track receives its loads. The
//! track's answer is not fed back; the logged residual is then the size of the neglected
//! feedback (`|x_k − 0|`), and the window is logged as not converged. The recording is written
//! as usual, so `railsim replay` of it is Case 2 and reproduces the run's FE outputs.
//!
//! Predictor for the rail kinematics at `t_{n+1}`, per contact point `(wheel, patch)`:
//! `zero`, `constant` (`x_n`) or `linear` (`2x_n − x_{n−1}`, second-order extrapolation).

use crate::error::ProtocolError;
use crate::msg::{hex, InitInfo, Role, MAX_CONTACT_POINTS, MAX_WHEELS};
use crate::record::RecordingWriter;
use crate::sides::{TrackSide, VehicleSide, WindowCtx};
use coupling::{ContactLoad, RailKinematics};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Implicit (iterated) or explicit (one pass) coupling.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CouplingMode {
    /// Iterate each window until the tolerances hold (thesis §3.4).
    #[default]
    Implicit,
    /// One pass per window (fast baseline).
    Explicit,
    /// One pass per window, the vehicle on rigid rails, the track loaded by the vehicle's
    /// forces (no feedback; thesis §3.5.2 Case 2; module doc).
    OneWay,
}

/// What to do when the iteration limit is hit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Policy {
    /// Stop the run with [`ProtocolError::NotConverged`].
    #[default]
    Strict,
    /// Log a warning, accept the last iterate, continue.
    Warn,
}

/// Acceleration of the fixed-point iteration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Acceleration {
    /// Constant under-relaxation `ω_0`.
    None,
    /// Aitken's dynamic relaxation.
    #[default]
    Aitken,
}

/// Predictor of the rail kinematics at `t_{n+1}` for the first iteration.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Predictor {
    /// Zero (rigid rails).
    Zero,
    /// The value at `t_n`.
    Constant,
    /// Linear extrapolation `2x_n − x_{n−1}`.
    #[default]
    Linear,
}

/// How the run starts (the t0 rule of thesis Annex B).
///
/// * `rest` (default): both sides start at rest with **no contact load at t0**; the handshake
///   refuses a participant that announces contact at t0 ([`ProtocolError::ContactAtStart`]).
/// * `static_equilibrium`: a vehicle standing on the rails at t0. The vehicle announces its
///   contact count at t0 and sends its t0 contact loads with its `Init` announcement; the
///   driver passes them to the track with the `InitAck` ([`TrackSide::initial_loads`]), and
///   the track starts in static equilibrium under gravity and those loads (`v0 = a0 = 0`).
///   Contact at t0 is accepted in this mode only. The loads are stored in the recording's
///   header, so that a replay starts from the same equilibrium.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StartMode {
    /// At rest, no contact at t0.
    #[default]
    Rest,
    /// Static equilibrium under the vehicle's t0 contact loads.
    StaticEquilibrium,
}

/// Convergence tolerances (thesis §3.2.2.2, ε_d and ε_v).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerance {
    /// ε_d on the rail displacement change between iterates [m]. Default 1e-9 m (1 nm: about
    /// 1e-6 of a typical 1 mm rail deflection). Range > 0.
    #[serde(default = "default_tol_d")]
    pub displacement: f64,
    /// ε_v on the rail velocity change [m/s]. Default 1e-6 m/s. Range > 0.
    #[serde(default = "default_tol_v")]
    pub velocity: f64,
}

fn default_tol_d() -> f64 {
    1e-9
}
fn default_tol_v() -> f64 {
    1e-6
}

impl Default for Tolerance {
    fn default() -> Self {
        Tolerance {
            displacement: default_tol_d(),
            velocity: default_tol_v(),
        }
    }
}

/// The coupling settings (`[coupling]` table of a `run`/`replay` case).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CouplingConfig {
    /// Window length = FE time step Δt_FE [s]. Range (0, 0.01].
    pub time_step: f64,
    /// Number of windows; the run covers `[0, windows·Δt]`. Range ≥ 1.
    pub windows: u64,
    /// `implicit` (default), `explicit` or `one_way` (module doc).
    #[serde(default)]
    pub mode: CouplingMode,
    /// ε_d, ε_v.
    #[serde(default)]
    pub tolerance: Tolerance,
    /// Iteration limit per window (implicit mode). Default 20. Range ≥ 1.
    #[serde(default = "default_max_it")]
    pub max_iterations: u32,
    /// `strict` (default) or `warn`.
    #[serde(default)]
    pub policy: Policy,
    /// Initial / constant relaxation factor ω_0. Default 1 (no under-relaxation). Range (0, 1].
    #[serde(default = "default_relax")]
    pub relaxation: f64,
    /// `aitken` (default) or `none`.
    #[serde(default)]
    pub acceleration: Acceleration,
    /// `linear` (default), `constant` or `zero`.
    #[serde(default)]
    pub predictor: Predictor,
    /// A displacement residual above this is divergence [m]. Default 0.1 m (no rail deflects
    /// that far). Range > 0.
    #[serde(default = "default_div")]
    pub divergence_limit: f64,
    /// `rest` (default) or `static_equilibrium` (see [`StartMode`]).
    #[serde(default)]
    pub start: StartMode,
}

fn default_max_it() -> u32 {
    20
}
fn default_relax() -> f64 {
    1.0
}
fn default_div() -> f64 {
    0.1
}

impl CouplingConfig {
    /// A default implicit configuration for `windows` windows of `time_step`.
    pub fn new(time_step: f64, windows: u64) -> Self {
        CouplingConfig {
            time_step,
            windows,
            mode: CouplingMode::default(),
            tolerance: Tolerance::default(),
            max_iterations: default_max_it(),
            policy: Policy::default(),
            relaxation: default_relax(),
            acceleration: Acceleration::default(),
            predictor: Predictor::default(),
            divergence_limit: default_div(),
            start: StartMode::default(),
        }
    }

    /// Check ranges; `file` names the case file in errors.
    pub fn validate(&self, file: &str) -> Result<(), ProtocolError> {
        let err = |field: &str, expected: &str| {
            Err(ProtocolError::Config {
                file: file.into(),
                field: format!("coupling.{field}"),
                expected: expected.into(),
            })
        };
        if !(self.time_step.is_finite() && self.time_step > 0.0 && self.time_step <= 0.01) {
            return err("time_step", "a time step in (0, 0.01] s");
        }
        if self.windows == 0 {
            return err("windows", "at least 1 window");
        }
        if !(self.tolerance.displacement.is_finite() && self.tolerance.displacement > 0.0) {
            return err("tolerance.displacement", "a tolerance > 0 m");
        }
        if !(self.tolerance.velocity.is_finite() && self.tolerance.velocity > 0.0) {
            return err("tolerance.velocity", "a tolerance > 0 m/s");
        }
        if self.max_iterations == 0 {
            return err("max_iterations", "at least 1");
        }
        if !(self.relaxation.is_finite() && self.relaxation > 0.0 && self.relaxation <= 1.0) {
            return err("relaxation", "a relaxation factor in (0, 1]");
        }
        if !(self.divergence_limit.is_finite() && self.divergence_limit > 0.0) {
            return err("divergence_limit", "a limit > 0 m");
        }
        Ok(())
    }
}

/// One row of the coupling log.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WindowStats {
    /// Window `n`.
    pub window: u64,
    /// `t_{n+1}` [s].
    pub time: f64,
    /// Iterations done (1 in explicit mode).
    pub iterations: u32,
    /// Last displacement residual [m].
    pub res_d: f64,
    /// Last velocity residual [m/s].
    pub res_v: f64,
    /// Whether the tolerances held (always true... except under policy `warn`, or explicit).
    pub converged: bool,
    /// Number of contact loads at `t_{n+1}`.
    pub contacts: usize,
    /// Power of the contact loads on the rail as the vehicle sees it, `Σ F·v_guess` [W].
    pub power_vehicle: f64,
    /// The same with the FE rail velocities, `Σ F·v_FE` [W].
    pub power_track: f64,
    /// Wall time in MB compute [s].
    pub mb_compute: f64,
    /// Wall time in FE compute [s].
    pub fe_compute: f64,
    /// Wall time waiting for replies beyond the peers' compute [s].
    pub wait: f64,
    /// Wall time writing/reading messages [s].
    pub exchange: f64,
}

/// Totals of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DriverReport {
    /// Windows completed (converged or accepted).
    pub windows: u64,
    /// Iterations over all windows.
    pub iterations: u64,
    /// Largest number of iterations in a window.
    pub max_iterations: u32,
    /// Windows accepted without convergence (policy `warn`).
    pub unconverged: u64,
    /// Total MB compute [s].
    pub mb_compute: f64,
    /// Total FE compute [s].
    pub fe_compute: f64,
    /// Total waiting beyond compute [s].
    pub wait: f64,
    /// Total exchange [s].
    pub exchange: f64,
    /// Total wall time of the window loop [s].
    pub wall: f64,
}

/// Where the driver writes its outputs (each optional).
#[derive(Debug, Default)]
pub struct DriverOutputs {
    /// Coupling log CSV (one row per window, flushed per window).
    pub coupling_log: Option<PathBuf>,
    /// Converged contact-load recording.
    pub recording: Option<PathBuf>,
}

/// Header of the coupling log CSV.
pub const COUPLING_LOG_HEADER: &str = "window,time_s,iterations,res_displacement_m,res_velocity_m_per_s,converged,contacts,power_vehicle_W,power_track_W,mb_compute_s,fe_compute_s,wait_s,exchange_s\n";

/// Number of leading columns of the coupling log that are deterministic (the rest are wall
/// times).
pub const COUPLING_LOG_DETERMINISTIC_COLUMNS: usize = 9;

/// The announcements of both sides, as checked.
#[derive(Clone, Debug)]
pub struct Handshake {
    /// Track role and init data.
    pub track: (Role, InitInfo),
    /// Vehicle (or replayer) role and init data.
    pub vehicle: (Role, InitInfo),
    /// The vehicle's contact loads at t0 (`static_equilibrium` start; else empty).
    pub initial_loads: Vec<ContactLoad>,
}

/// Check both announcements against the case and each other (stage 1).
pub fn check_handshake(
    cfg: &CouplingConfig,
    track_name: &str,
    track: &(Role, InitInfo),
    vehicle_name: &str,
    vehicle: &(Role, InitInfo),
) -> Result<(), ProtocolError> {
    for (name, (_, info)) in [(track_name, track), (vehicle_name, vehicle)] {
        if info.time_step.to_bits() != cfg.time_step.to_bits() {
            return Err(ProtocolError::InitMismatch {
                peer: name.into(),
                field: "time_step",
                found: format!("{}", info.time_step),
                expected: format!("{}", cfg.time_step),
            });
        }
        if info.windows != cfg.windows {
            return Err(ProtocolError::InitMismatch {
                peer: name.into(),
                field: "windows",
                found: info.windows.to_string(),
                expected: cfg.windows.to_string(),
            });
        }
        if info.initial_contacts != 0 && cfg.start != StartMode::StaticEquilibrium {
            return Err(ProtocolError::ContactAtStart {
                peer: name.into(),
                count: info.initial_contacts,
            });
        }
    }
    if vehicle.1.max_points > track.1.max_points {
        return Err(ProtocolError::InitMismatch {
            peer: vehicle_name.into(),
            field: "max_points",
            found: vehicle.1.max_points.to_string(),
            expected: format!("at most the track's {}", track.1.max_points),
        });
    }
    if vehicle.0 == Role::Replayer && vehicle.1.model_hash != track.1.model_hash {
        return Err(ProtocolError::ModelHashMismatch {
            what: "FE track model of the recording".into(),
            left_name: track_name.into(),
            left: hex(&track.1.model_hash),
            right_name: format!("{vehicle_name} (recorded run)"),
            right: hex(&vehicle.1.model_hash),
        });
    }
    if track.1.track_hash != vehicle.1.track_hash {
        return Err(ProtocolError::ModelHashMismatch {
            what: "rail geometry (track hash)".into(),
            left_name: track_name.into(),
            left: hex(&track.1.track_hash),
            right_name: vehicle_name.into(),
            right: hex(&vehicle.1.track_hash),
        });
    }
    Ok(())
}

/// Where a contact point is: wheel, rail and position in the rail cross-section.
///
/// Contact points are matched between windows and iterations by *position*, not by their
/// patch number: the vehicle numbers a wheel's patches in order, so when the first of two
/// patches vanishes (a two-point contact zone) the remaining one is renumbered, and a
/// patch-number match would hand it the rail kinematics of a point 30 mm away on the rail
/// head (θ × Δe of tens of µm: thesis §3.5.2 Case 3 diverged at t = 6.95 s that way).
#[derive(Clone, Copy, Debug, PartialEq)]
struct Site {
    wheel: u32,
    rail: u32,
    /// `RailPoint::offset` (lateral, vertical) [m].
    offset: [f64; 2],
}

fn site(l: &ContactLoad) -> Site {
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
struct History {
    /// (site, kinematics) at `t_n` (the last converged window's end).
    last: Vec<(Site, RailKinematics)>,
    /// … at `t_{n−1}`.
    prev: Vec<(Site, RailKinematics)>,
}

fn find<'a>(v: &'a [(Site, RailKinematics)], at: &Site) -> Option<&'a (Site, RailKinematics)> {
    nearest(v, at, |e| e.0).map(|i| &v[i])
}

fn map3(a: &[f64; 3], b: &[f64; 3], f: impl Fn(f64, f64) -> f64) -> [f64; 3] {
    [f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2])]
}

impl History {
    fn predict(&self, p: Predictor, at: &Site) -> RailKinematics {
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

    fn push(&mut self, loads: &[ContactLoad], kin: &[RailKinematics]) {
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
fn guess_at_loads(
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

/// Values per slot of the Aitken vector: displacement (3), rotation (3), `Δt`·velocity (3).
const SLOT_LEN: usize = 9;

/// The residual `x − g` per wheel and rail (slot `2·wheel + rail`, `SLOT_LEN` values each:
/// displacement, rotation and `Δt`-scaled velocity, so that all entries are lengths or angles
/// of one scale), taken at the first load of that wheel and rail; zero for a slot without a
/// load. The vehicle moves each rail cross-section under a wheel rigidly by one guess
/// ([`guess_at_loads`]), so the residuals of a wheel's patches agree, and this vector keeps
/// its size and meaning when a patch appears or vanishes. A residual per *point* changed size
/// then: Aitken had to restart from ω_0 = 1, and on a stiff interface (gain ≈ −2.7, thesis
/// §3.5.2 Case 3 at t = 8.085 s, where a 10 N tread patch flickered in and out at every
/// iteration) it never got two comparable residuals again and the iteration diverged.
/// Wheels beyond `MAX_WHEELS` (not accepted by the handshake) are left out.
fn slot_residuals(
    loads: &[ContactLoad],
    guess: &[RailKinematics],
    kin: &[RailKinematics],
    dt: f64,
    out: &mut Vec<f64>,
) {
    out.clear();
    out.resize(SLOT_LEN * 2 * MAX_WHEELS, 0.0);
    let mut filled = [false; 2 * MAX_WHEELS];
    for ((l, g), x) in loads.iter().zip(guess).zip(kin) {
        let slot = 2 * l.wheel as usize + (l.point.rail & 1) as usize;
        if slot >= filled.len() || filled[slot] {
            continue;
        }
        filled[slot] = true;
        let r = &mut out[SLOT_LEN * slot..SLOT_LEN * (slot + 1)];
        for c in 0..3 {
            r[c] = x.displacement[c] - g.displacement[c];
            r[3 + c] = x.rotation[c] - g.rotation[c];
            r[6 + c] = (x.velocity[c] - g.velocity[c]) * dt;
        }
    }
}

fn residuals(guess: &[RailKinematics], got: &[RailKinematics]) -> (f64, f64) {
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

fn power(loads: &[ContactLoad], kin: &[RailKinematics]) -> f64 {
    loads
        .iter()
        .zip(kin)
        .map(|(l, k)| {
            l.force[0] * k.velocity[0] + l.force[1] * k.velocity[1] + l.force[2] * k.velocity[2]
        })
        .sum()
}

/// Run the coupled simulation: handshake, then all windows, then Finish. On any error both
/// sides receive an Abort with the reason code, and the error is returned; the log and the
/// recording then hold every window completed before it. `progress` is called after each
/// window.
pub fn run_coupled(
    cfg: &CouplingConfig,
    track: &mut dyn TrackSide,
    vehicle: &mut dyn VehicleSide,
    outputs: &DriverOutputs,
    progress: &mut dyn FnMut(&WindowStats),
) -> Result<DriverReport, ProtocolError> {
    let mut report = DriverReport::default();
    let r = run_inner(cfg, track, vehicle, outputs, progress, &mut report);
    match r {
        Ok(()) => Ok(report),
        Err(e) => {
            let reason = e.to_string();
            track.abort(e.abort_code(), &reason);
            vehicle.abort(e.abort_code(), &reason);
            Err(e)
        }
    }
}

/// The handshake of stage 1 (used by [`run_coupled`]; public for tests).
pub fn handshake(
    cfg: &CouplingConfig,
    track: &mut dyn TrackSide,
    vehicle: &mut dyn VehicleSide,
) -> Result<Handshake, ProtocolError> {
    let t = track.announce()?;
    let v = vehicle.announce()?;
    check_handshake(cfg, track.name(), &t, vehicle.name(), &v)?;
    let mut run = InitInfo {
        time_step: cfg.time_step,
        windows: cfg.windows,
        wheels: v.1.wheels,
        max_points: MAX_CONTACT_POINTS as u32,
        track_hash: t.1.track_hash,
        ..InitInfo::default()
    };
    run.initial_position = v.1.initial_position;
    let mut initial_loads = Vec::new();
    if cfg.start == StartMode::StaticEquilibrium {
        vehicle.initial_loads(&mut initial_loads)?;
        if initial_loads.len() > MAX_CONTACT_POINTS {
            return Err(ProtocolError::CountOverCapacity {
                from: vehicle.name().into(),
                kind: crate::msg::MessageKind::Init,
                count: initial_loads.len() as u32,
                capacity: MAX_CONTACT_POINTS,
            });
        }
        if let Some(i) = initial_loads.iter().position(|l| !l.is_finite()) {
            return Err(ProtocolError::NonFinite {
                from: vehicle.name().into(),
                kind: crate::msg::MessageKind::Init,
                window: 0,
                iteration: 0,
                index: i,
                field: "initial load",
            });
        }
        track.initial_loads(&initial_loads)?;
    }
    track.accept(&run)?;
    vehicle.accept(&run)?;
    Ok(Handshake {
        track: t,
        vehicle: v,
        initial_loads,
    })
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> ProtocolError + '_ {
    move |source| ProtocolError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn run_inner(
    cfg: &CouplingConfig,
    track: &mut dyn TrackSide,
    vehicle: &mut dyn VehicleSide,
    outputs: &DriverOutputs,
    progress: &mut dyn FnMut(&WindowStats),
    report: &mut DriverReport,
) -> Result<(), ProtocolError> {
    cfg.validate("<coupling>")?;
    let hs = handshake(cfg, track, vehicle)?;
    let mut log = match &outputs.coupling_log {
        Some(p) => {
            let mut f = std::fs::File::create(p).map_err(io_err(p))?;
            f.write_all(COUPLING_LOG_HEADER.as_bytes())
                .map_err(io_err(p))?;
            Some((f, p.clone()))
        }
        None => None,
    };
    let mut rec = match &outputs.recording {
        Some(p) => Some(RecordingWriter::create(
            p,
            &hs.track.1.model_hash,
            &hs.vehicle.1.model_hash,
            &hs.track.1.track_hash,
            cfg.time_step,
            cfg.windows,
            &hs.initial_loads,
        )?),
        None => None,
    };
    let dt = cfg.time_step;
    let cap = MAX_CONTACT_POINTS;
    let mut history = History::default();
    // Points of the last converged loads (the keys for the next window's first guess).
    let mut points: Vec<ContactLoad> = Vec::with_capacity(cap);
    let mut guess: Vec<RailKinematics> = Vec::with_capacity(cap);
    let mut loads: Vec<ContactLoad> = Vec::with_capacity(cap);
    let mut kin: Vec<RailKinematics> = Vec::with_capacity(cap);
    let mut g_for_loads: Vec<RailKinematics> = Vec::with_capacity(cap);
    let (mut r_prev, mut r_cur) = (
        Vec::with_capacity(SLOT_LEN * 2 * MAX_WHEELS),
        Vec::with_capacity(SLOT_LEN * 2 * MAX_WHEELS),
    );
    let mut row = String::with_capacity(256);
    let loop_start = Instant::now();
    let max_it = match cfg.mode {
        CouplingMode::Implicit => cfg.max_iterations,
        CouplingMode::Explicit | CouplingMode::OneWay => 1,
    };
    // One-way: the vehicle always sees rigid rails.
    let predictor = match cfg.mode {
        CouplingMode::OneWay => Predictor::Zero,
        _ => cfg.predictor,
    };
    for n in 0..cfg.windows {
        let mut st = WindowStats {
            window: n,
            time: (n + 1) as f64 * dt,
            ..WindowStats::default()
        };
        guess.clear();
        guess.extend(points.iter().map(|p| history.predict(predictor, &site(p))));
        let mut omega = cfg.relaxation;
        let mut have_prev_r = false;
        let mut k = 0u32;
        loop {
            let ctx = WindowCtx::new(n, k, dt);
            st.mb_compute += vehicle.advance(&ctx, &points, &guess, &mut loads)?;
            if loads.len() > cap {
                return Err(ProtocolError::CountOverCapacity {
                    from: vehicle.name().into(),
                    kind: crate::msg::MessageKind::Loads,
                    count: loads.len() as u32,
                    capacity: cap,
                });
            }
            for (i, l) in loads.iter().enumerate() {
                if !l.is_finite() {
                    return Err(ProtocolError::NonFinite {
                        from: vehicle.name().into(),
                        kind: crate::msg::MessageKind::Loads,
                        window: n,
                        iteration: k,
                        index: i,
                        field: "load",
                    });
                }
            }
            st.fe_compute += track.solve(&ctx, &loads, &mut kin)?;
            if kin.len() != loads.len() {
                return Err(ProtocolError::Solver {
                    side: track.name().into(),
                    window: n,
                    iteration: k,
                    reason: format!(
                        "returned {} kinematics for {} loads",
                        kin.len(),
                        loads.len()
                    ),
                });
            }
            if let Some(i) = kin.iter().position(|x| !x.is_finite()) {
                return Err(ProtocolError::NonFinite {
                    from: track.name().into(),
                    kind: crate::msg::MessageKind::Kinematics,
                    window: n,
                    iteration: k,
                    index: i,
                    field: "rail kinematics",
                });
            }
            // The guess as seen at the points of these loads.
            guess_at_loads(&points, &guess, &loads, &kin, &mut g_for_loads, |at| {
                history.predict(predictor, at)
            });
            let (rd, rv) = residuals(&g_for_loads, &kin);
            st.iterations = k + 1;
            st.res_d = rd;
            st.res_v = rv;
            if !(rd.is_finite() && rv.is_finite()) || rd > cfg.divergence_limit {
                return Err(ProtocolError::Diverged {
                    window: n,
                    time: st.time,
                    iteration: k,
                    res_d: rd,
                    res_v: rv,
                });
            }
            let ok = rd <= cfg.tolerance.displacement && rv <= cfg.tolerance.velocity;
            match cfg.mode {
                CouplingMode::Explicit => {
                    st.converged = ok;
                    break;
                }
                CouplingMode::OneWay => {
                    st.converged = false;
                    break;
                }
                CouplingMode::Implicit => {}
            }
            if ok {
                st.converged = true;
                break;
            }
            if k + 1 >= max_it {
                match cfg.policy {
                    Policy::Strict => {
                        return Err(ProtocolError::NotConverged {
                            window: n,
                            time: st.time,
                            iterations: k + 1,
                            res_d: rd,
                            res_v: rv,
                            tol_d: cfg.tolerance.displacement,
                            tol_v: cfg.tolerance.velocity,
                        })
                    }
                    Policy::Warn => {
                        tracing::warn!(
                            window = n,
                            res_d = rd,
                            res_v = rv,
                            "coupling not converged; accepting the last iterate"
                        );
                        report.unconverged += 1;
                        break;
                    }
                }
            }
            // Next guess on the new point set. Aitken works on the residual per wheel and rail
            // ([`slot_residuals`]), which keeps its size and meaning when a patch appears or
            // vanishes between iterates.
            std::mem::swap(&mut r_prev, &mut r_cur);
            slot_residuals(&loads, &g_for_loads, &kin, dt, &mut r_cur);
            if cfg.acceleration == Acceleration::Aitken && have_prev_r {
                let mut num = 0.0;
                let mut den = 0.0;
                for (a, b) in r_prev.iter().zip(&r_cur) {
                    let d = b - a;
                    num += a * d;
                    den += d * d;
                }
                if den > 0.0 {
                    omega = (-omega * num / den).clamp(-2.0, 2.0);
                }
            }
            have_prev_r = true;
            // g_{k+1} = g_k + ω r_k on the points of the loads.
            points.clear();
            points.extend_from_slice(&loads);
            guess.clear();
            for (g, x) in g_for_loads.iter().zip(&kin) {
                let r = |a: f64, b: f64| a + omega * (b - a);
                guess.push(RailKinematics {
                    displacement: map3(&g.displacement, &x.displacement, r),
                    rotation: map3(&g.rotation, &x.rotation, r),
                    velocity: map3(&g.velocity, &x.velocity, r),
                });
            }
            k += 1;
        }
        st.contacts = loads.len();
        st.power_vehicle = power(&loads, &g_for_loads);
        st.power_track = power(&loads, &kin);
        vehicle.converged(n)?;
        track.converged(n)?;
        let ct = track.take_comm_times();
        let cv = vehicle.take_comm_times();
        st.wait = ct.wait + cv.wait;
        st.exchange = ct.exchange + cv.exchange;
        history.push(&loads, &kin);
        points.clear();
        points.extend_from_slice(&loads);
        if let Some(r) = rec.as_mut() {
            r.write_window(n, &loads)?;
        }
        if let Some((f, p)) = log.as_mut() {
            use std::fmt::Write as _;
            row.clear();
            let _ = writeln!(
                row,
                "{},{:e},{},{:e},{:e},{},{},{:e},{:e},{:e},{:e},{:e},{:e}",
                st.window,
                st.time,
                st.iterations,
                st.res_d,
                st.res_v,
                st.converged as u8,
                st.contacts,
                st.power_vehicle,
                st.power_track,
                st.mb_compute,
                st.fe_compute,
                st.wait,
                st.exchange
            );
            f.write_all(row.as_bytes()).map_err(io_err(p))?;
        }
        report.windows += 1;
        report.iterations += st.iterations as u64;
        report.max_iterations = report.max_iterations.max(st.iterations);
        report.mb_compute += st.mb_compute;
        report.fe_compute += st.fe_compute;
        report.wait += st.wait;
        report.exchange += st.exchange;
        progress(&st);
    }
    vehicle.finish()?;
    track.finish()?;
    if let Some(r) = rec {
        r.finish()?;
    }
    report.wall = loop_start.elapsed().as_secs_f64();
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use coupling::RailPoint;

    fn load(wheel: u32, patch: u32, lat: f64) -> ContactLoad {
        ContactLoad {
            wheel,
            patch,
            point: RailPoint {
                rail: wheel % 2,
                _pad: 0,
                s: 10.0,
                offset: [lat, -1e-3],
            },
            force: [0.0, 0.0, -5e4],
            moment: [0.0; 3],
        }
    }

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

    /// A tread patch appears next to a wheel's flange-root patch (thesis §3.5.2 Case 3). The
    /// rail cross-section is rigid: the track's answer at a point at offset `e` is
    /// `u + θ × e`. The vehicle used one guess per wheel and rail, carried rigidly; the
    /// residual at the new patch must then equal the residual at the old one (to rounding),
    /// not the cross-section's `θ × Δe`.
    #[test]
    fn a_new_patch_is_compared_with_the_guess_carried_to_it() {
        let th = [1.1e-3, 0.0, 0.0];
        // In this test the rail frame is the global one: lateral = y, vertical = z.
        let at = |u: [f64; 3], off: [f64; 2]| RailKinematics {
            displacement: [
                u[0] + th[1] * off[1] - th[2] * off[0],
                u[1] + th[2] * 0.0 - th[0] * off[1],
                u[2] + th[0] * off[0] - th[1] * 0.0,
            ],
            rotation: th,
            velocity: [0.0; 3],
        };
        let flange = load(0, 0, -0.0237);
        let tread = load(0, 0, -0.0148);
        let mut flange1 = flange;
        flange1.patch = 1;
        let u_guess = [0.0, 4.5e-5, 4.8e-5];
        let u_true = [0.0, 4.6e-5, 4.7e-5];
        let points = [flange];
        let guess = [at(u_guess, flange.point.offset)];
        let loads = [tread, flange1];
        let kin = [
            at(u_true, tread.point.offset),
            at(u_true, flange1.point.offset),
        ];
        let mut g = Vec::new();
        guess_at_loads(&points, &guess, &loads, &kin, &mut g, |_| {
            RailKinematics::default()
        });
        let r = |i: usize, c: usize| kin[i].displacement[c] - g[i].displacement[c];
        for c in 0..3 {
            // |u| ~ 5e-5 m: a few roundings of that size, ~1e-20 m
            assert!((r(0, c) - r(1, c)).abs() < 1e-18, "component {c}");
            assert!((r(1, c) - (u_true[c] - u_guess[c])).abs() < 1e-18);
        }
        // The plain nearest-point guess would leave θ × Δe = 1.1e-3 × 8.9 mm ≈ 9.8e-6 m in
        // the tread patch's vertical residual.
        let plain = kin[0].displacement[2] - guess[0].displacement[2];
        assert!((plain - (u_true[2] - u_guess[2])).abs() > 9e-6);

        // The Aitken vector has one slot per wheel and rail, whatever the patches.
        let mut a = Vec::new();
        let mut b = Vec::new();
        slot_residuals(&loads, &g, &kin, 5e-4, &mut a);
        slot_residuals(&[flange1], &g[1..], &kin[1..], 5e-4, &mut b);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert!((x - y).abs() < 1e-18);
        }
    }
}
