//! The participant lifecycle: one [`Participant`] trait for what every side does (announce,
//! accept, converged, finish, abort), and the role traits [`TrackSide`] and [`VehicleSide`]
//! for the one call per coupling iteration that differs.
//!
//! The coupling driver ([`crate::run_coupled`]) is generic over a track and a vehicle side. In
//! a single-process run those are the solvers themselves; in a two-process run they are the
//! remote proxies of `shm-protocol`, which forward every call to a solver process. The
//! arithmetic is the same code in both cases and the messages carry the `f64` values bit for
//! bit, so both runs give bit-identical results.

use crate::contract::{AbortCode, ContactLoad, InitInfo, RailKinematics, Role};
use crate::error::CouplingError;

/// One call of window `n`, iteration `k`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowCtx {
    /// Window index `n`.
    pub window: u64,
    /// Iteration `k` (0 = first pass: checkpoint; > 0 = roll back to the checkpoint first).
    pub iteration: u32,
    /// `t_n = n·Δt` [s].
    pub t_start: f64,
    /// `t_{n+1} = (n+1)·Δt` [s]: the MB side must land exactly on it.
    pub t_end: f64,
}

impl WindowCtx {
    /// The context of window `n`, iteration `k`, for time step `dt` (times from integers, never
    /// accumulated: DESIGN §2).
    pub fn new(window: u64, iteration: u32, dt: f64) -> Self {
        WindowCtx {
            window,
            iteration,
            t_start: window as f64 * dt,
            t_end: (window + 1) as f64 * dt,
        }
    }
}

/// Wall time spent communicating since the last call of `take_comm_times` [s].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CommTimes {
    /// Writing and reading messages (copies, validation, send calls).
    pub exchange: f64,
    /// Blocked waiting for a reply, beyond the peer's own compute time.
    pub wait: f64,
}

/// Headline values of a run, computed by the solvers over the converged windows they wrote
/// (the `summary.json` keys in brackets). A value is `None` when its side does not compute it
/// or wrote no contact rows.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Headlines {
    /// Largest |absolute rail displacement z| at a contact point [m]
    /// (`rail.max_abs_displacement_m.z`).
    pub rail_max_abs_displacement_z: Option<f64>,
    /// Largest |rail displacement z| at a contact point measured from the initial equilibrium,
    /// as sent to the vehicle [m] (`rail.max_abs_dynamic_displacement_m.z`).
    pub rail_max_abs_dynamic_displacement_z: Option<f64>,
    /// Largest vertical wheel load (sum over a wheel's contact patches in one window) [N]
    /// (`wheel.max_vertical_load_N`).
    pub wheel_max_vertical_load: Option<f64>,
}

impl Headlines {
    /// Each value of `self`, else the one of `other`.
    pub fn or(self, other: Headlines) -> Headlines {
        Headlines {
            rail_max_abs_displacement_z: self
                .rail_max_abs_displacement_z
                .or(other.rail_max_abs_displacement_z),
            rail_max_abs_dynamic_displacement_z: self
                .rail_max_abs_dynamic_displacement_z
                .or(other.rail_max_abs_dynamic_displacement_z),
            wheel_max_vertical_load: self
                .wheel_max_vertical_load
                .or(other.wheel_max_vertical_load),
        }
    }

    /// The values as (`summary.json` key, value), in key order, present ones only.
    pub fn entries(&self) -> Vec<(&'static str, f64)> {
        [
            (
                "rail.max_abs_displacement_m.z",
                self.rail_max_abs_displacement_z,
            ),
            (
                "rail.max_abs_dynamic_displacement_m.z",
                self.rail_max_abs_dynamic_displacement_z,
            ),
            ("wheel.max_vertical_load_N", self.wheel_max_vertical_load),
        ]
        .into_iter()
        .filter_map(|(k, v)| v.map(|v| (k, v)))
        .collect()
    }
}

/// What every side of the coupling does, whatever its role.
pub trait Participant {
    /// Name for diagnostics and the manifest (e.g. `fe-track`).
    fn name(&self) -> &str;
    /// Stage 1: announce role and init data.
    fn announce(&mut self) -> Result<(Role, InitInfo), CouplingError>;
    /// Stage 1: the driver accepted both announcements; `run` holds the agreed sizes.
    fn accept(&mut self, run: &InitInfo) -> Result<(), CouplingError>;
    /// Window `window` converged: keep the state, record its outputs (all rows of the window
    /// at once, so that a stopped run leaves whole windows).
    fn converged(&mut self, window: u64) -> Result<(), CouplingError>;
    /// The run is complete: flush outputs; return the side's headline values. Default: nothing
    /// to flush, no headline values.
    fn finish(&mut self) -> Result<Headlines, CouplingError> {
        Ok(Headlines::default())
    }
    /// The run stops early (best effort, never fails). Default: nothing to do.
    fn abort(&mut self, _code: AbortCode, _reason: &str) {}
    /// Communication times since the last call (zero for local sides).
    fn take_comm_times(&mut self) -> CommTimes {
        CommTimes::default()
    }
}

/// The FE track side of the coupling.
pub trait TrackSide: Participant {
    /// Stage 1, `static_equilibrium` start only (before [`Participant::accept`]): the vehicle's
    /// contact loads at t0; the track starts in static equilibrium under gravity and them.
    /// The default refuses any load (a side without a static start).
    fn initial_loads(&mut self, loads: &[ContactLoad]) -> Result<(), CouplingError> {
        if loads.is_empty() {
            return Ok(());
        }
        Err(CouplingError::UnexpectedInitialLoads {
            side: self.name().into(),
            why: "this track side has no static_equilibrium start",
        })
    }
    /// Stage 2: solve window `ctx` under `loads` (acting at `t_{n+1}`). On iteration 0,
    /// checkpoint the state at `t_n` first; on later iterations restore it first. Write the
    /// rail kinematics at `t_{n+1}` at each load's point into `out` (same order). Returns the
    /// compute wall time [s].
    fn solve(
        &mut self,
        ctx: &WindowCtx,
        loads: &[ContactLoad],
        out: &mut Vec<RailKinematics>,
    ) -> Result<f64, CouplingError>;
}

/// The MB vehicle side of the coupling (or a force replayer in its place).
pub trait VehicleSide: Participant {
    /// Stage 1: the contact loads at t0 (sent with the `Init` announcement; used by the
    /// `static_equilibrium` start). Default: none.
    fn initial_loads(&mut self, out: &mut Vec<ContactLoad>) -> Result<(), CouplingError> {
        out.clear();
        Ok(())
    }
    /// Stage 2: advance over window `ctx` (checkpoint on iteration 0, restore on later ones),
    /// with the rail kinematics `rails[i]` at `t_{n+1}` for the contact point `points[i]` (the
    /// points of the previous loads; interpolate in time inside the window), landing exactly on
    /// `t_{n+1}`. Write the contact loads at `t_{n+1}` into `out`. Returns the compute wall time
    /// [s].
    fn advance(
        &mut self,
        ctx: &WindowCtx,
        points: &[ContactLoad],
        rails: &[RailKinematics],
        out: &mut Vec<ContactLoad>,
    ) -> Result<f64, CouplingError>;
}

impl std::fmt::Debug for dyn TrackSide {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "TrackSide({})", self.name())
    }
}

impl std::fmt::Debug for dyn VehicleSide {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "VehicleSide({})", self.name())
    }
}
