//! [`VehicleSim`]: the vehicle on the track, integrated by the variable-step Adams
//! predictor-corrector, with online contact per wheelset and outputs at fixed times.
//!
//! **Coordinates: full 3D absolute.** Every body is integrated in global Cartesian coordinates
//! with Euler parameters, and the vehicle really travels along the track (its position grows
//! by V·t). Curves work because each wheelset's contact is evaluated against the rail frames at
//! its own arc length, found by projection every evaluation, and every suspension element acts in
//! body axes. The forward speed is not prescribed as a coordinate: the wheelsets' spin is
//! prescribed at Ω = V/r0 about their axles (a drive/brake holds the rolling speed), and the
//! longitudinal creep forces then keep the vehicle at V. The wheelset's pitch about its own axle
//! is therefore not a degree of freedom (its frame is the non-spinning axle frame), which removes
//! the stiff spin–creep mode (time constant `I_yy V/(2 f11 r0²)` ≈ 30 µs at 40 m/s) that would
//! otherwise bound an explicit integrator's step.

use crate::contact::{ContactModel, ContactQuery, PatchOut, WheelsetContactOut};
use crate::error::VehicleError;
use crate::system::{MultibodySystem, BODY_STATE};
use coupling::{ContactLoad, RailDeformation};
use nalgebra::{Matrix3, Vector3};
use ode_adams::{Adams, AdamsCheckpoint, AdamsOptions, OdeError, OdeSystem, RhsError};
use serde::{Deserialize, Serialize};
use std::sync::Arc;
use track_geometry::TrackGeometry;
use wheel_rail::{SectionHint, WheelsetState};

/// Derailment criteria (checked at every output sample and at the end of every `advance_to`).
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DerailmentCriteria {
    /// Nadal limit on Y/Q of a wheel [-]. Default 1.2: Nadal's formula
    /// `(tan γ − μ)/(1 + μ tan γ)` for the S1002 flange angle γ = 70° and μ = 0.36.
    pub nadal_limit: f64,
    /// Distance over which Y/Q must stay above the Nadal limit, together with a lift above
    /// `climb_lift`, to count as flange climb [m]. Default 2 m (the EN 14363 Y/Q window).
    pub climb_distance: f64,
    /// Wheel lift that, with Y/Q above the limit, indicates climbing [m]. Default 5 mm.
    pub climb_lift: f64,
    /// Wheel lift that alone is a derailment [m]. Default 20 mm (the S1002 flange is 28 mm high:
    /// beyond 20 mm the contact is on the flange tip).
    pub max_lift: f64,
    /// Longest time a wheel may run with no contact at all before it is reported [s].
    /// Default 0.1 s.
    pub max_unloaded_time: f64,
}

impl Default for DerailmentCriteria {
    fn default() -> Self {
        DerailmentCriteria {
            nadal_limit: 1.2,
            climb_distance: 2.0,
            climb_lift: 0.005,
            max_lift: 0.02,
            max_unloaded_time: 0.1,
        }
    }
}

/// Options of a simulation.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimOptions {
    /// Relative tolerance of the integrator [-]. Default 1e-5.
    pub rtol: f64,
    /// Absolute tolerance of the integrator on the position-level components (m, and the
    /// dimensionless Euler parameters) [-]. Default 1e-6.
    pub atol: f64,
    /// Absolute tolerance of the integrator on the velocity-level components (m/s, rad/s).
    /// Default 1e-6, like `atol`. On rigid track this tolerance on the wheelsets' vertical and
    /// roll velocities (the lightly damped 150–250 Hz wheelset-on-Hertz modes) sets the step
    /// size. Loosening it saves steps but raises the wheel-load (Q) error against a tight
    /// reference run several-fold (docs/performance.md), so the default is not loosened.
    pub velocity_atol: f64,
    /// Output interval [s] (0 = no sampled outputs). Default 0.005 s (200 Hz, the EN 14363
    /// minimum for random sampling).
    pub output_interval: f64,
    /// Derailment criteria.
    pub derailment: DerailmentCriteria,
    /// Find the wheelsets' static contact height before starting. Default true.
    pub settle_contact: bool,
    /// Lateral shift of every wheelset at t = 0 [m] (a perturbation for stability runs).
    /// Default 0.
    pub initial_lateral_offset: f64,
    /// Integrate the wheelsets' spin as a free DOF instead of prescribing Ω = V/r0 (the frame
    /// then spins with the wheel; attachments must lie on the axle line). Default false: it adds
    /// the stiff spin–creep mode (step sizes ~1e-4 s). For checks of the prescribed-spin model.
    pub free_spin: bool,
}

impl Default for SimOptions {
    fn default() -> Self {
        SimOptions {
            rtol: 1e-5,
            atol: 1e-6,
            velocity_atol: 1e-6,
            output_interval: 0.005,
            derailment: DerailmentCriteria::default(),
            settle_contact: true,
            initial_lateral_offset: 0.0,
            free_spin: false,
        }
    }
}

impl SimOptions {
    /// Check the options; `prefix` is the config table they came from.
    pub fn validate(&self, prefix: &str) -> Result<(), VehicleError> {
        let chk = |f: &str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && v >= lo && v <= hi {
                Ok(())
            } else {
                Err(VehicleError::config(
                    &format!("{prefix}{f}"),
                    format!("expected a value in [{lo}, {hi}], got {v}"),
                ))
            }
        };
        chk("rtol", self.rtol, 1e-12, 1e-2)?;
        chk("atol", self.atol, 1e-14, 1e-2)?;
        chk("velocity_atol", self.velocity_atol, 1e-14, 1.0)?;
        chk("output_interval", self.output_interval, 0.0, 10.0)?;
        let d = &self.derailment;
        chk("derailment.nadal_limit", d.nadal_limit, 0.1, 10.0)?;
        chk("derailment.climb_distance", d.climb_distance, 0.0, 100.0)?;
        chk("derailment.climb_lift", d.climb_lift, 0.0, 0.1)?;
        chk("derailment.max_lift", d.max_lift, 0.0, 0.1)?;
        chk(
            "derailment.max_unloaded_time",
            d.max_unloaded_time,
            0.0,
            100.0,
        )?;
        chk(
            "initial_lateral_offset",
            self.initial_lateral_offset,
            -0.01,
            0.01,
        )
    }
}

/// Initial frames of the bodies that ride on others, so that a run may start inside a curve
/// or transition with unstrained suspensions.
///
/// A rigid body carried at two points (a bogie on its two wheelsets, the carbody on its two
/// bogies) cannot follow a curved centreline: its reference line is the *chord* between its
/// supports. Placing it on the centreline at its own arc length instead offsets its ends from
/// the supports by the versine `L²/(2R)` (45 mm for the 19 m bogie spacing of benchmark
/// vehicle 1 on R = 1000 m), which the suspension would see as a large initial deflection.
/// Here each bogie's track point is the point of the chord between its wheelsets' centreline
/// points at the bogie's longitudinal position (linear interpolation along the chord), and the
/// carbody's likewise between the bogies' track points; the x axis is the chord direction, z
/// the mean of the supports' `b` made normal to it (cant), y = z × x. `None` for wheelsets and
/// for bodies without two supports (placed on the centreline at their own arc length). On a
/// straight track this is the centreline placement.
fn chord_frames(
    layout: &Layout,
    nominal: &[Vector3<f64>],
    track: &TrackGeometry,
    start_s: f64,
) -> Vec<Option<track_geometry::RailFrame>> {
    let mut out: Vec<Option<track_geometry::RailFrame>> = vec![None; nominal.len()];
    // Track point and frame of each body: wheelsets on the centreline at their arc length.
    let centre = |i: usize| track.centreline_frame(start_s + nominal[i].x);
    let chord =
        |x: f64, a: (f64, track_geometry::RailFrame), b: (f64, track_geometry::RailFrame)| {
            let ((xa, fa), (xb, fb)) = if a.0 >= b.0 { (a, b) } else { (b, a) };
            let d = fa.position - fb.position;
            let len = d.norm();
            if !(xa > xb && len > 0.0) {
                return None;
            }
            let t = d / len;
            let lam = (x - xb) / (xa - xb);
            let position = fb.position + d * lam;
            let bm = fa.b + fb.b;
            let b = (bm - t * t.dot(&bm)).normalize();
            let n = b.cross(&t);
            Some(track_geometry::RailFrame {
                s: fb.s + (fa.s - fb.s) * lam,
                position,
                t,
                n,
                b,
            })
        };
    // The two supports of `i` among `cands`: the nearest in front and behind (by nominal x).
    let supports = |i: usize, cands: &[usize]| {
        let x = nominal[i].x;
        let front = cands
            .iter()
            .filter(|&&j| nominal[j].x > x)
            .min_by(|&&a, &&b| nominal[a].x.total_cmp(&nominal[b].x))
            .copied();
        let rear = cands
            .iter()
            .filter(|&&j| nominal[j].x < x)
            .max_by(|&&a, &&b| nominal[a].x.total_cmp(&nominal[b].x))
            .copied();
        front.zip(rear)
    };
    let frame_of = |j: usize, out: &[Option<track_geometry::RailFrame>]| {
        (nominal[j].x, out[j].unwrap_or_else(|| centre(j)))
    };
    for &bg in &layout.bogies {
        if let Some((f, r)) = supports(bg, &layout.wheelsets) {
            out[bg] = chord(nominal[bg].x, frame_of(f, &out), frame_of(r, &out));
        }
    }
    if let Some((cb, _, _)) = &layout.carbody {
        let cb = *cb;
        if let Some((f, r)) = supports(cb, &layout.bogies) {
            out[cb] = chord(nominal[cb].x, frame_of(f, &out), frame_of(r, &out));
        }
    }
    out
}

/// Which bodies are what, for outputs and contact.
#[derive(Clone, Debug)]
pub struct Layout {
    /// Carbody body index, the longitudinal positions (body frame) of its output points above
    /// the bogie centres, and their height above the centre of mass [m].
    pub carbody: Option<(usize, Vec<f64>, f64)>,
    /// Bogie frame body indices.
    pub bogies: Vec<usize>,
    /// Wheelset body indices, from the front; wheelset `k` has wheels `2k` (left), `2k+1`.
    pub wheelsets: Vec<usize>,
}

/// Time histories sampled at fixed output times, one row per sample.
#[derive(Clone, Debug, Default)]
pub struct OutputTable {
    /// Channel names with units (see the crate README).
    pub names: Vec<String>,
    /// Row-major samples, `names.len()` values per row.
    pub data: Vec<f64>,
}

impl OutputTable {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        if self.names.is_empty() {
            0
        } else {
            self.data.len() / self.names.len()
        }
    }
    /// Index of a channel by name.
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }
    /// One channel as a vector.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = self.index(name)?;
        let n = self.names.len();
        Some(self.data.chunks(n).map(|r| r[i]).collect())
    }
    /// Write as CSV with a header line of channel names.
    pub fn write_csv(&self, path: &std::path::Path) -> Result<(), VehicleError> {
        use std::io::Write;
        let err = |e: std::io::Error| VehicleError::Write {
            path: path.to_path_buf(),
            message: e.to_string(),
        };
        let f = std::fs::File::create(path).map_err(err)?;
        let mut w = std::io::BufWriter::new(f);
        writeln!(w, "{}", self.names.join(",")).map_err(err)?;
        let n = self.names.len();
        let mut line = String::new();
        for row in self.data.chunks(n) {
            line.clear();
            for (i, v) in row.iter().enumerate() {
                if i > 0 {
                    line.push(',');
                }
                // No value (contact position / creepage of a wheel without contact, stored as
                // NaN in memory) is an empty field, never the text `NaN`.
                if v.is_finite() {
                    use std::fmt::Write as _;
                    let _ = write!(line, "{v:.9e}");
                }
            }
            writeln!(w, "{line}").map_err(err)?;
        }
        w.flush().map_err(err)
    }
}

/// Per-wheel running state of the derailment monitor.
#[derive(Clone, Copy, Debug, Default)]
struct WheelMonitor {
    /// Distance travelled with Y/Q above the limit and lift above `climb_lift` [m].
    climb_distance: f64,
    /// Time without contact [s].
    unloaded_time: f64,
}

/// Statistics of a simulation.
#[derive(Clone, Copy, Debug, Default, Serialize)]
pub struct SimStats {
    /// Accepted integrator steps.
    pub steps: u64,
    /// Rejected integrator steps.
    pub rejected_steps: u64,
    /// Right-hand-side evaluations by the integrator.
    pub rhs_evals: u64,
    /// Extra evaluations for outputs and contact loads.
    pub output_evals: u64,
    /// Order of the next step.
    pub order: usize,
    /// Size of the last accepted step [s].
    pub last_step: f64,
}

/// A checkpoint of a [`VehicleSim`] (integrator, outputs, monitors, caches).
#[derive(Clone, Debug)]
pub struct VehicleCheckpoint {
    adams: AdamsCheckpoint,
    next_out: u64,
    out_len: usize,
    monitor: Vec<WheelMonitor>,
    loads: Vec<ContactLoad>,
    s_hint: Vec<f64>,
    r_hint: Vec<Vector3<f64>>,
    rail_hints: Vec<[SectionHint; 2]>,
    last_monitor_t: f64,
    output_evals: u64,
}

/// Everything the right-hand side needs.
#[derive(Debug)]
pub(crate) struct Core {
    pub(crate) mb: MultibodySystem,
    pub(crate) layout: Layout,
    contact: Box<dyn ContactModel>,
    pub(crate) track: Arc<TrackGeometry>,
    pub(crate) s_hint: Vec<f64>,
    /// Wheelset centres at the evaluation that gave `s_hint` [m] (for the next hint).
    pub(crate) r_hint: Vec<Vector3<f64>>,
    /// Each wheel's rail section at the previous evaluation (`[wheelset][rail]`), the contact
    /// model's starting points for its section search (checkpointed with the hints above).
    rail_hints: Vec<[SectionHint; 2]>,
    pub(crate) contact_out: Vec<WheelsetContactOut>,
    /// The state of the last successful evaluation, `(t, y)`, while `last_valid`: the
    /// kinematics, wrenches and contact results cached in `mb` and `contact_out` belong to it.
    last_t: f64,
    last_y: Vec<f64>,
    last_valid: bool,
}

impl Core {
    fn eval(
        &mut self,
        t: f64,
        y: &[f64],
        dydt: &mut [f64],
        rails: &dyn RailDeformation,
    ) -> Result<(), VehicleError> {
        self.last_valid = false;
        self.mb.update_kinematics(y);
        self.mb.clear_forces();
        self.mb.apply_force_elements();
        let len = self.track.length();
        let finds = self.contact.finds_sections();
        for (k, &b) in self.layout.wheelsets.iter().enumerate() {
            let kin = *self.mb.kin(b);
            let off_track = |s: f64| VehicleError::OffTrack {
                time: t,
                wheelset: k as u32,
                s,
                length: len,
            };
            // The contact model projects each wheel on its rail itself: the arc length of the
            // previous evaluation (checkpointed) is a hint close enough for its Newton
            // iteration, which saves a projection of the centre per wheelset and evaluation.
            let s = if finds {
                // First-order update along the wheelset's own x axis (within a few mrad of
                // the track tangent): moves the hint by V·Δt to within ~0.1 µm, so that each
                // wheel's projection converges in one or two iterations.
                let ex: Vector3<f64> = kin.a.column(0).into();
                self.s_hint[k] + (kin.r - self.r_hint[k]).dot(&ex)
            } else {
                self.track.project(0, &kin.r, self.s_hint[k]).s
            };
            if !(s > 0.0 && s < len && s.is_finite()) {
                return Err(off_track(s));
            }
            self.s_hint[k] = s;
            let st = WheelsetState {
                position: kin.r,
                rotation: kin.a,
                velocity: kin.v,
                omega: kin.omega_total(),
            };
            let q = ContactQuery {
                track: &self.track,
                rails,
                wheelset: k as u32,
                s_hint: s,
                state: &st,
                t,
            };
            self.contact
                .evaluate_hinted(&q, &mut self.rail_hints[k], &mut self.contact_out[k])
                .map_err(|source| VehicleError::Contact {
                    time: t,
                    wheelset: k as u32,
                    source,
                })?;
            let out = &self.contact_out[k];
            if finds {
                let s = out.s;
                if !(s > 0.0 && s < len && s.is_finite()) {
                    return Err(off_track(s));
                }
                self.s_hint[k] = s;
                self.r_hint[k] = kin.r;
            }
            self.mb.apply_wrench(b, out.force, out.moment);
        }
        self.mb.solve(t, y, dydt)?;
        self.last_t = t;
        self.last_y.copy_from_slice(y);
        self.last_valid = true;
        Ok(())
    }

    /// Whether the cached results are those of an evaluation at exactly `(t, y)` (bitwise).
    fn evaluated_at(&self, t: f64, y: &[f64]) -> bool {
        self.last_valid
            && self.last_t.to_bits() == t.to_bits()
            && self.last_y.len() == y.len()
            && self
                .last_y
                .iter()
                .zip(y)
                .all(|(a, b)| a.to_bits() == b.to_bits())
    }
}

struct OdeWrap<'a> {
    core: &'a mut Core,
    rails: &'a dyn RailDeformation,
    err: Option<VehicleError>,
}

impl OdeSystem for OdeWrap<'_> {
    fn dim(&self) -> usize {
        self.core.mb.dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        match self.core.eval(t, y, dydt, self.rails) {
            Ok(()) => Ok(()),
            Err(e) => {
                let m = e.to_string();
                self.err = Some(e);
                Err(RhsError::new(m))
            }
        }
    }
}

const DOF_NAMES: [&str; BODY_STATE] = [
    "position.x",
    "position.y",
    "position.z",
    "euler_parameter.e0",
    "euler_parameter.e1",
    "euler_parameter.e2",
    "euler_parameter.e3",
    "velocity.x",
    "velocity.y",
    "velocity.z",
    "angular_velocity.roll",
    "angular_velocity.pitch",
    "angular_velocity.yaw",
];

/// The vehicle running on a track: see the [module documentation](self).
#[derive(Debug)]
pub struct VehicleSim {
    pub(crate) core: Core,
    adams: Adams,
    speed: f64,
    opts: SimOptions,
    next_out: u64,
    /// Time histories at the output times `k · output_interval`.
    pub outputs: OutputTable,
    monitor: Vec<WheelMonitor>,
    last_monitor_t: f64,
    loads: Vec<ContactLoad>,
    scratch: Vec<f64>,
    row: Vec<f64>,
    output_evals: u64,
    static_wheel_load: f64,
}

impl VehicleSim {
    /// A vehicle from its config on the track, with the `wheel-rail` contact model built from
    /// `contact` (built-in profiles; file profiles relative to the working directory — use
    /// [`Self::with_options`] to give their folder), at forward speed `speed` [m/s] with the
    /// vehicle centre at arc length `start_s` [m], default [`SimOptions`].
    pub fn new(
        vehicle: &crate::config::VehicleConfig,
        contact: &wheel_rail::ContactModelConfig,
        track: Arc<TrackGeometry>,
        speed: f64,
        start_s: f64,
    ) -> Result<Self, VehicleError> {
        Self::with_options(
            vehicle,
            contact,
            std::path::Path::new("."),
            track,
            speed,
            start_s,
            SimOptions::default(),
        )
    }

    /// As [`Self::new`], with the folder for contact profile files and options.
    pub fn with_options(
        vehicle: &crate::config::VehicleConfig,
        contact: &wheel_rail::ContactModelConfig,
        profile_dir: &std::path::Path,
        track: Arc<TrackGeometry>,
        speed: f64,
        start_s: f64,
        opts: SimOptions,
    ) -> Result<Self, VehicleError> {
        let model = crate::wheel_rail_adapter::WheelRailContact::new(contact, profile_dir)?;
        Self::with_contact_model(vehicle, Box::new(model), track, speed, start_s, opts)
    }

    /// A vehicle from its config with any contact model.
    pub fn with_contact_model(
        vehicle: &crate::config::VehicleConfig,
        contact: Box<dyn ContactModel>,
        track: Arc<TrackGeometry>,
        speed: f64,
        start_s: f64,
        opts: SimOptions,
    ) -> Result<Self, VehicleError> {
        vehicle.validate()?;
        let r0c = contact.nominal_rolling_radius();
        let r0v = vehicle.bogie.wheelset.nominal_rolling_radius;
        if (r0c - r0v).abs() > 1e-3 {
            return Err(VehicleError::config(
                "bogie.wheelset.nominal_rolling_radius",
                format!("{r0v} m does not match the contact model's wheel radius {r0c} m"),
            ));
        }
        let vm = crate::vehicle::VehicleModel::build(vehicle);
        let layout = Layout {
            carbody: Some((
                crate::vehicle::CARBODY,
                vm.bogie_x.to_vec(),
                vm.floor_height - vehicle.carbody.centre_of_mass_height,
            )),
            bogies: vec![crate::vehicle::bogie(0), crate::vehicle::bogie(1)],
            wheelsets: (0..crate::vehicle::WHEELSETS)
                .map(crate::vehicle::wheelset)
                .collect(),
        };
        let nominal: Vec<Vector3<f64>> = vm.nominal.clone();
        Self::from_parts(
            vm.mb, layout, &nominal, contact, track, speed, start_s, opts,
        )
    }

    /// A simulation from an assembled multibody system: `nominal[i]` is body `i`'s centre of
    /// mass in the vehicle frame (x forward from the vehicle reference point, z above the rail).
    /// Wheelset bodies (those in `layout.wheelsets`) get the prescribed spin `V/r0`.
    pub fn from_parts(
        mut mb: MultibodySystem,
        layout: Layout,
        nominal: &[Vector3<f64>],
        contact: Box<dyn ContactModel>,
        track: Arc<TrackGeometry>,
        speed: f64,
        start_s: f64,
        opts: SimOptions,
    ) -> Result<Self, VehicleError> {
        opts.validate("")?;
        if !(speed.is_finite() && speed > 0.0 && speed < 150.0) {
            return Err(VehicleError::config(
                "speed",
                format!("expected a speed in (0, 150) m/s, got {speed}"),
            ));
        }
        let r0 = contact.nominal_rolling_radius();
        for &w in &layout.wheelsets {
            mb.body_mut(w).spin = if opts.free_spin {
                None
            } else {
                Some(speed / r0)
            };
        }
        let len = track.length();
        for (i, p) in nominal.iter().enumerate() {
            let s = start_s + p.x;
            if !(s > 1.0 && s < len - 1.0) {
                return Err(VehicleError::config(
                    "start_s",
                    format!(
                        "body `{}` would start at s = {s:.2} m, outside the track (0, {len:.2}) m",
                        mb.bodies()[i].name
                    ),
                ));
            }
        }
        // Place every body on the track at its own arc length; bogies and the carbody on the
        // chord of what carries them (see `chord_frames`).
        let chords = chord_frames(&layout, nominal, &track, start_s);
        let mut y = vec![0.0; mb.dim()];
        for (i, p) in nominal.iter().enumerate() {
            let s = start_s + p.x;
            let mut f = track.centreline_frame(s);
            if let Some(c) = chords[i] {
                f.position = c.position;
                (f.t, f.n, f.b) = (c.t, c.n, c.b);
            }
            let is_ws = layout.wheelsets.contains(&i);
            // Wheelsets are rolled to the actual cross level of the rails.
            let a = if is_ws {
                let d = track.rail_frame(0, s).position - track.rail_frame(1, s).position;
                let n = (d - f.t * f.t.dot(&d)).normalize();
                Matrix3::from_columns(&[f.t, n, f.t.cross(&n)])
            } else {
                Matrix3::from_columns(&[f.t, f.n, f.b])
            };
            let dy = if is_ws {
                opts.initial_lateral_offset
            } else {
                0.0
            };
            // Wheelsets sit on the actual rails (irregularities included): their reference is
            // the midpoint of the two rail reference points.
            let base = if is_ws {
                0.5 * (track.rail_frame(0, s).position + track.rail_frame(1, s).position)
            } else {
                f.position
            };
            let r = base + f.n * (p.y + dy) + f.b * p.z;
            let w = f.b * (speed * track.curvature(s));
            let mut wb = a.transpose() * w;
            if is_ws {
                wb.y = if opts.free_spin { speed / r0 } else { 0.0 };
            }
            MultibodySystem::set_body_state(&mut y, i, r, &a, f.t * speed, wb);
        }
        let nw = layout.wheelsets.len();
        let s_hint: Vec<f64> = layout
            .wheelsets
            .iter()
            .map(|&b| start_s + nominal[b].x)
            .collect();
        let r_hint: Vec<Vector3<f64>> = layout
            .wheelsets
            .iter()
            .map(|&b| {
                let o = BODY_STATE * b;
                Vector3::new(y[o], y[o + 1], y[o + 2])
            })
            .collect();
        let total_mass: f64 = mb.bodies().iter().map(|b| b.mass).sum();
        let static_wheel_load = total_mass * 9.81 / (2.0 * nw as f64);
        let mut core = Core {
            mb,
            layout,
            contact,
            track,
            s_hint,
            r_hint,
            rail_hints: vec![[SectionHint::NONE; 2]; nw],
            contact_out: vec![WheelsetContactOut::default(); nw],
            last_t: f64::NAN,
            last_y: vec![0.0; y.len()],
            last_valid: false,
        };
        if opts.settle_contact {
            settle(&mut core, &mut y, nominal, 2.0 * static_wheel_load)?;
        }
        let adams = Adams::new(
            0.0,
            &y,
            AdamsOptions {
                rtol: opts.rtol,
                atol: opts.atol,
                ..Default::default()
            },
        )
        .map_err(|e| map_ode(e, &core, None))?;
        let mut adams = adams;
        let atol: Vec<f64> = (0..y.len())
            .map(|i| {
                if i % BODY_STATE < 7 {
                    opts.atol
                } else {
                    opts.velocity_atol
                }
            })
            .collect();
        adams
            .set_component_atol(&atol)
            .map_err(|e| map_ode(e, &core, None))?;
        let names = channel_names(&core.layout);
        let n = y.len();
        let mut sim = VehicleSim {
            core,
            adams,
            speed,
            opts,
            next_out: 0,
            outputs: OutputTable {
                names,
                data: Vec::new(),
            },
            monitor: vec![WheelMonitor::default(); 2 * nw],
            last_monitor_t: 0.0,
            loads: Vec::with_capacity(4 * nw),
            scratch: vec![0.0; n],
            row: Vec::new(),
            output_evals: 0,
            static_wheel_load,
        };
        sim.row = vec![0.0; sim.outputs.names.len()];
        sim.evaluate_now(&coupling::RigidRails, 0.0)?;
        if sim.opts.output_interval > 0.0 {
            sim.sample(0.0)?;
            sim.next_out = 1;
        }
        Ok(sim)
    }

    /// Current time [s].
    pub fn time(&self) -> f64 {
        self.adams.t()
    }

    /// The nominal speed [m/s].
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// The static load per wheel, `m_total g / (number of wheels)` [N].
    pub fn static_wheel_load(&self) -> f64 {
        self.static_wheel_load
    }

    /// The state vector at the current time.
    pub fn state(&self) -> &[f64] {
        self.adams.y()
    }

    /// The multibody system (bodies, force elements).
    pub fn system(&self) -> &MultibodySystem {
        &self.core.mb
    }

    /// The body layout.
    pub fn layout(&self) -> &Layout {
        &self.core.layout
    }

    /// The contact results of each wheelset at the current time.
    pub fn contact_results(&self) -> &[WheelsetContactOut] {
        &self.core.contact_out
    }

    /// Current arc length of each wheelset [m].
    pub fn wheelset_s(&self) -> &[f64] {
        &self.core.s_hint
    }

    /// Integrator statistics.
    pub fn stats(&self) -> SimStats {
        let s = self.adams.stats();
        SimStats {
            steps: s.steps,
            rejected_steps: s.rejected_steps,
            rhs_evals: s.rhs_evals,
            output_evals: self.output_evals,
            order: s.order,
            last_step: s.last_step,
        }
    }

    /// The contact loads on the rails at the current time (cleared, then filled): one per
    /// contact patch, wheel id `2·wheelset + side`.
    pub fn contact_loads(&self, out: &mut Vec<ContactLoad>) {
        out.clear();
        out.extend_from_slice(&self.loads);
    }

    /// Save the full state (integrator, outputs written so far, monitors, caches).
    pub fn checkpoint(&self) -> VehicleCheckpoint {
        VehicleCheckpoint {
            adams: self.adams.checkpoint(),
            next_out: self.next_out,
            out_len: self.outputs.data.len(),
            monitor: self.monitor.clone(),
            loads: self.loads.clone(),
            s_hint: self.core.s_hint.clone(),
            r_hint: self.core.r_hint.clone(),
            rail_hints: self.core.rail_hints.clone(),
            last_monitor_t: self.last_monitor_t,
            output_evals: self.output_evals,
        }
    }

    /// Overwrite an existing checkpoint with the current state, reusing its buffers: after the
    /// first window this allocates nothing (the co-simulation checkpoints every window).
    pub fn checkpoint_into(&self, c: &mut VehicleCheckpoint) {
        self.adams.checkpoint_into(&mut c.adams);
        c.next_out = self.next_out;
        c.out_len = self.outputs.data.len();
        c.monitor.clone_from(&self.monitor);
        c.loads.clone_from(&self.loads);
        c.s_hint.clone_from(&self.core.s_hint);
        c.r_hint.clone_from(&self.core.r_hint);
        c.rail_hints.clone_from(&self.core.rail_hints);
        c.last_monitor_t = self.last_monitor_t;
        c.output_evals = self.output_evals;
    }

    /// Return to a checkpoint taken by [`VehicleSim::checkpoint`] or
    /// [`VehicleSim::checkpoint_into`]; the following integration is bit-identical to the first one.
    pub fn restore(&mut self, c: &VehicleCheckpoint) {
        self.core.last_valid = false;
        self.adams.restore(&c.adams);
        self.next_out = c.next_out;
        self.outputs.data.truncate(c.out_len);
        self.monitor.clone_from(&c.monitor);
        self.loads.clone_from(&c.loads);
        self.core.s_hint.clone_from(&c.s_hint);
        self.core.r_hint.clone_from(&c.r_hint);
        self.core.rail_hints.clone_from(&c.rail_hints);
        self.last_monitor_t = c.last_monitor_t;
        self.output_evals = c.output_evals;
    }

    /// Integrate to exactly `t_end` [s] with variable steps, with the rails deformed as
    /// `rails` says, sampling outputs at the output times on the way. Afterwards
    /// [`Self::contact_loads`] gives the loads at `t_end`.
    ///
    /// Errors: integrator failure (with time, body and DOF), contact failure, off-track,
    /// derailment (with wheel and time).
    pub fn advance_to(
        &mut self,
        t_end: f64,
        rails: &dyn RailDeformation,
    ) -> Result<(), VehicleError> {
        if !(t_end.is_finite() && t_end >= self.time()) {
            return Err(VehicleError::config(
                "t_end",
                format!("expected a finite time ≥ {}, got {t_end}", self.time()),
            ));
        }
        // Only evaluations made inside this call are reused by `evaluate_now`: what a call
        // computes then depends on its own integration alone, so a window repeated after
        // `restore` is bit-identical to the first pass.
        self.core.last_valid = false;
        // Room for every output row of this call up front (no reallocation inside the loop).
        if self.opts.output_interval > 0.0 {
            let rows = ((t_end - self.time()) / self.opts.output_interval).ceil() + 1.0;
            if rows.is_finite() && rows < 1e8 {
                self.outputs
                    .data
                    .reserve(rows as usize * self.outputs.names.len());
            }
        }
        loop {
            let dt = self.opts.output_interval;
            let t_out = if dt > 0.0 {
                self.next_out as f64 * dt
            } else {
                f64::INFINITY
            };
            let target = t_out.min(t_end);
            if target > self.time() {
                let mut w = OdeWrap {
                    core: &mut self.core,
                    rails,
                    err: None,
                };
                if let Err(e) = self.adams.advance_to(&mut w, target) {
                    let inner = w.err.take();
                    return Err(map_ode(e, &self.core, inner));
                }
            }
            if target == t_out {
                self.evaluate_now(rails, target)?;
                self.sample(target)?;
                self.next_out += 1;
            }
            if target >= t_end {
                break;
            }
        }
        if self.opts.output_interval <= 0.0
            || (self.next_out - 1) as f64 * self.opts.output_interval != t_end
        {
            self.evaluate_now(rails, t_end)?;
            self.check_derailment(t_end)?;
        }
        Ok(())
    }

    /// Evaluate the right-hand side at the current state (for outputs and loads).
    ///
    /// When the integrator has just landed on `t`, its last evaluation (the final E of the PECE
    /// step) was at exactly this `(t, y)`, with the same rails: its cached kinematics, contact
    /// results and derivative `f(t, y)` are reused instead of evaluating again.
    fn evaluate_now(&mut self, rails: &dyn RailDeformation, t: f64) -> Result<(), VehicleError> {
        let y = self.adams.y();
        if self.adams.stats().steps > 0 && self.core.evaluated_at(t, y) {
            self.scratch.copy_from_slice(self.adams.yp());
        } else {
            self.core.eval(t, y, &mut self.scratch, rails)?;
            self.output_evals += 1;
        }
        self.loads.clear();
        for out in &self.core.contact_out {
            for p in &out.patches[..out.count] {
                self.loads.push(p.load);
            }
        }
        Ok(())
    }

    /// Per-wheel summaries from the last evaluation: (Q, Y outward, Y/Q, lift, main patch).
    fn wheel_summary(&self, k: usize, side: usize) -> (f64, f64, f64, f64, Option<PatchOut>) {
        let out = &self.core.contact_out[k];
        let s = self.core.s_hint[k];
        let fr = self.core.track.rail_frame(side as u32, s);
        let sign = if side == 0 { 1.0 } else { -1.0 };
        let (mut q, mut yl) = (0.0, 0.0);
        let mut main: Option<PatchOut> = None;
        for p in &out.patches[..out.count] {
            if p.wheel as usize != 2 * k + side {
                continue;
            }
            let f = Vector3::from(p.load.force);
            q += -f.dot(&fr.b);
            yl += f.dot(&fr.n);
            if main.is_none_or(|m| p.normal_force > m.normal_force) {
                main = Some(*p);
            }
        }
        let y_out = sign * yl;
        let yq = if q > 1.0 { y_out / q } else { 0.0 };
        // Lift: height of the nominal rolling-circle point above the rail reference point.
        let kin = self.core.mb.kin(self.core.layout.wheelsets[k]);
        let e0 = self.core.contact.nominal_half_distance();
        let r0 = self.core.contact.nominal_rolling_radius();
        let w = kin.r + kin.a.column(1) * (sign * e0);
        let lift = (w - fr.position).dot(&fr.b) - r0;
        (q, yl, yq, lift, main)
    }

    fn check_derailment(&mut self, t: f64) -> Result<(), VehicleError> {
        let dt = (t - self.last_monitor_t).max(0.0);
        self.last_monitor_t = t;
        let d = self.opts.derailment;
        for k in 0..self.core.layout.wheelsets.len() {
            for side in 0..2 {
                let (q, _, yq, lift, main) = self.wheel_summary(k, side);
                let m = &mut self.monitor[2 * k + side];
                let wheel = (2 * k + side) as u32;
                let side_name = if side == 0 { "left" } else { "right" };
                let s = self.core.s_hint[k];
                if main.is_none() || q <= 0.0 {
                    m.unloaded_time += dt;
                } else {
                    m.unloaded_time = 0.0;
                }
                if m.unloaded_time > d.max_unloaded_time {
                    return Err(VehicleError::Derailment {
                        time: t,
                        wheel,
                        side: side_name,
                        s,
                        reason: format!(
                            "loss of contact for {:.3} s (limit {} s)",
                            m.unloaded_time, d.max_unloaded_time
                        ),
                    });
                }
                if lift > d.max_lift {
                    return Err(VehicleError::Derailment {
                        time: t,
                        wheel,
                        side: side_name,
                        s,
                        reason: format!(
                            "wheel lift {:.1} mm exceeds {:.1} mm",
                            lift * 1e3,
                            d.max_lift * 1e3
                        ),
                    });
                }
                if yq > d.nadal_limit && lift > d.climb_lift {
                    m.climb_distance += dt * self.speed;
                } else {
                    m.climb_distance = 0.0;
                }
                if m.climb_distance > d.climb_distance {
                    return Err(VehicleError::Derailment {
                        time: t,
                        wheel,
                        side: side_name,
                        s,
                        reason: format!(
                            "flange climb: Y/Q = {yq:.2} > Nadal limit {} with lift {:.1} mm \
                             over {:.2} m",
                            d.nadal_limit,
                            lift * 1e3,
                            m.climb_distance
                        ),
                    });
                }
            }
        }
        Ok(())
    }

    /// Record one output row at time `t` from the last evaluation.
    fn sample(&mut self, t: f64) -> Result<(), VehicleError> {
        let g = self.core.mb.gravity;
        let mut row = std::mem::take(&mut self.row);
        let mut c = 0;
        let mut push = |v: f64| {
            row[c] = if v.is_finite() { v } else { f64::NAN };
            c += 1;
        };
        push(t);
        push(self.core.s_hint[0]);
        let ref_body = self
            .core
            .layout
            .carbody
            .as_ref()
            .map(|c| c.0)
            .unwrap_or(self.core.layout.wheelsets[0]);
        let kref = *self.core.mb.kin(ref_body);
        push(kref.v.dot(&kref.a.column(0)));
        // Accelerations: specific force of the point in body axes (what a body-mounted
        // accelerometer reads), vertical with 1 g removed.
        let acc = |mb: &MultibodySystem, dydt: &[f64], b: usize, s_local: Vector3<f64>| {
            let k = mb.kin(b);
            let o = BODY_STATE * b;
            let a_cg = Vector3::new(dydt[o + 7], dydt[o + 8], dydt[o + 9]);
            let wd = k.a * Vector3::new(dydt[o + 10], dydt[o + 11], dydt[o + 12]);
            let s = k.a * s_local;
            let a = a_cg + wd.cross(&s) + k.w.cross(&k.w.cross(&s));
            let spec = k.a.transpose() * (a - g);
            (spec.y, spec.z - g.norm())
        };
        if let Some((cb, xs, zoff)) = &self.core.layout.carbody {
            for &x in xs {
                let (ay, az) = acc(
                    &self.core.mb,
                    &self.scratch,
                    *cb,
                    Vector3::new(x, 0.0, *zoff),
                );
                push(ay);
                push(az);
            }
        }
        for &b in &self.core.layout.bogies {
            let (ay, az) = acc(&self.core.mb, &self.scratch, b, Vector3::zeros());
            push(ay);
            push(az);
        }
        for k in 0..self.core.layout.wheelsets.len() {
            let b = self.core.layout.wheelsets[k];
            let (ay, az) = acc(&self.core.mb, &self.scratch, b, Vector3::zeros());
            push(ay);
            push(az);
            let kin = self.core.mb.kin(b);
            let s = self.core.s_hint[k];
            let fl = self.core.track.rail_frame(0, s);
            let fr = self.core.track.rail_frame(1, s);
            let mid = 0.5 * (fl.position + fr.position);
            push((kin.r - mid).dot(&fl.n));
            let fwd = kin.a.column(0);
            push(fwd.dot(&fl.n).atan2(fwd.dot(&fl.t)));
            let mut sum_y = 0.0;
            let mut cols = [[0.0; 9]; 2];
            for side in 0..2 {
                let (q, yl, yq, lift, main) = self.wheel_summary(k, side);
                sum_y += yl;
                let sign = if side == 0 { 1.0 } else { -1.0 };
                let (lat, cr) = match main {
                    Some(p) => (p.rail_lateral, p.creepage),
                    None => (f64::NAN, [f64::NAN; 3]),
                };
                cols[side] = [sign * yl, q, yq, lat, cr[0], cr[1], cr[2], lift, 0.0];
            }
            push(sum_y);
            for col in &cols {
                for &v in &col[..8] {
                    push(v);
                }
            }
        }
        self.outputs.data.extend_from_slice(&row);
        self.row = row;
        self.check_derailment(t)
    }
}

/// Channel names of a layout, in output order (documented in the crate README).
pub fn channel_names(l: &Layout) -> Vec<String> {
    let mut n = vec![
        "time_s".to_string(),
        "distance_m".to_string(),
        "speed_m_s".to_string(),
    ];
    if let Some((_, xs, _)) = &l.carbody {
        for i in 0..xs.len() {
            n.push(format!("carbody.above_bogie{}.acc_lateral_m_s2", i + 1));
            n.push(format!("carbody.above_bogie{}.acc_vertical_m_s2", i + 1));
        }
    }
    for i in 0..l.bogies.len() {
        n.push(format!("bogie{}.acc_lateral_m_s2", i + 1));
        n.push(format!("bogie{}.acc_vertical_m_s2", i + 1));
    }
    for k in 0..l.wheelsets.len() {
        let a = format!("axle{}", k + 1);
        n.push(format!("{a}.acc_lateral_m_s2"));
        n.push(format!("{a}.acc_vertical_m_s2"));
        n.push(format!("{a}.lateral_displacement_m"));
        n.push(format!("{a}.yaw_rad"));
        n.push(format!("{a}.sum_Y_N"));
        for side in ["L", "R"] {
            let w = format!("wheel{}{side}", k + 1);
            for ch in [
                "Y_N",
                "Q_N",
                "Y_over_Q",
                "contact_lateral_m",
                "creepage_longitudinal",
                "creepage_lateral",
                "creepage_spin_1_m",
                "lift_m",
            ] {
                n.push(format!("{w}.{ch}"));
            }
        }
    }
    n
}

/// Map an integrator error to a vehicle error naming the time, body and DOF.
fn map_ode(e: OdeError, core: &Core, inner: Option<VehicleError>) -> VehicleError {
    if let Some(inner) = inner {
        return inner;
    }
    let bodies = core.mb.bodies();
    match e {
        OdeError::NonFinite { time, index } => {
            let b = index / BODY_STATE;
            VehicleError::Integrator {
                time,
                body: bodies.get(b).map(|b| b.name.clone()).unwrap_or("-".into()),
                dof: DOF_NAMES[index % BODY_STATE].into(),
                message: "a state component became NaN or infinite".into(),
            }
        }
        OdeError::StepSizeTooSmall { time, h } => {
            // Name the body with the largest acceleration: the likeliest culprit.
            let mut best = (0usize, 0.0f64);
            for (i, b) in bodies.iter().enumerate() {
                let w = core.mb.wrench(i);
                let a = w.force.norm() / b.mass;
                if a > best.1 {
                    best = (i, a);
                }
            }
            VehicleError::Integrator {
                time,
                body: bodies[best.0].name.clone(),
                dof: "acceleration".into(),
                message: format!(
                    "step size fell to h = {h:e} s (largest acceleration {:.3e} m/s² on this body)",
                    best.1
                ),
            }
        }
        e => VehicleError::Integrator {
            time: f64::NAN,
            body: "-".into(),
            dof: "-".into(),
            message: e.to_string(),
        },
    }
}

/// Find the heights at which each wheelset's contact carries `axle_load` [N] (secant on the
/// vertical offset), then lift the bogies and carbody by the mean offsets so that the suspension
/// starts at its reference deflection.
fn settle(
    core: &mut Core,
    y: &mut [f64],
    nominal: &[Vector3<f64>],
    axle_load: f64,
) -> Result<(), VehicleError> {
    core.mb.update_kinematics(y);
    let mut offsets = vec![0.0; core.layout.wheelsets.len()];
    let rails = coupling::RigidRails;
    for k in 0..core.layout.wheelsets.len() {
        let b = core.layout.wheelsets[k];
        let kin = *core.mb.kin(b);
        let up = core.track.centreline_frame(core.s_hint[k]).b;
        let load_at = |dz: f64, core: &mut Core| -> Result<f64, VehicleError> {
            let st = WheelsetState {
                position: kin.r + up * dz,
                rotation: kin.a,
                velocity: kin.v,
                omega: kin.omega_total(),
            };
            let q = ContactQuery {
                track: &core.track,
                rails: &rails,
                wheelset: k as u32,
                s_hint: core.s_hint[k],
                state: &st,
                t: 0.0,
            };
            core.contact
                .evaluate(&q, &mut core.contact_out[k])
                .map_err(|source| VehicleError::Contact {
                    time: 0.0,
                    wheelset: k as u32,
                    source,
                })?;
            Ok(core.contact_out[k].force.dot(&up))
        };
        // Bracket: move down until loaded above the target, up until unloaded (0.5 mm steps,
        // inside the contact model's penetration limit).
        let (mut lo, mut hi) = (-0.0005, 0.0005);
        let mut flo = load_at(lo, core)? - axle_load;
        let mut fhi = load_at(hi, core)? - axle_load;
        let mut tries = 0;
        while flo < 0.0 && tries < 20 {
            lo -= 0.0005;
            flo = load_at(lo, core)? - axle_load;
            tries += 1;
        }
        while fhi > 0.0 && tries < 40 {
            hi += 0.0005;
            fhi = load_at(hi, core)? - axle_load;
            tries += 1;
        }
        if flo < 0.0 || fhi > 0.0 {
            return Err(VehicleError::StaticContactHeight {
                wheelset: k as u32,
                load_low: flo,
                low: lo,
                load_high: fhi,
                high: hi,
            });
        }
        // Bisection with a secant guess (Illinois-free; 60 iterations at most, to 1e-10 m).
        let mut dz = 0.5 * (lo + hi);
        for _ in 0..60 {
            let f = load_at(dz, core)? - axle_load;
            if f > 0.0 {
                lo = dz;
                flo = f;
            } else {
                hi = dz;
                fhi = f;
            }
            let sec = lo - flo * (hi - lo) / (fhi - flo);
            dz = if sec > lo && sec < hi {
                sec
            } else {
                0.5 * (lo + hi)
            };
            if (hi - lo) < 1e-10 || f.abs() < 1e-6 * axle_load {
                break;
            }
        }
        // Offset from the design height: rail midpoint deviation plus the contact offset.
        let design = core.track.centreline_frame(core.s_hint[k]);
        offsets[k] = dz + (kin.r - design.position).dot(&design.b) - nominal[b].z;
        core.mb.update_kinematics(y);
        let o = BODY_STATE * b;
        for c in 0..3 {
            y[o + c] += up[c] * dz;
        }
    }
    let mean_all = offsets.iter().sum::<f64>() / offsets.len() as f64;
    let nb = core.mb.bodies().len();
    for i in 0..nb {
        if core.layout.wheelsets.contains(&i) {
            continue;
        }
        let dz = mean_all;
        let o = BODY_STATE * i;
        let up = core.mb.kin(i).a.column(2).into_owned();
        for c in 0..3 {
            y[o + c] += up[c] * dz;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{ConicalContact, ConicalContactConfig};
    use coupling::RigidRails;

    fn sim() -> VehicleSim {
        let vehicle = crate::config::VehicleConfig::from_file(
            &std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                .join("../configs/vehicles/manchester-benchmark-vehicle1.toml"),
        )
        .expect("vehicle");
        let contact = Box::new(ConicalContact {
            cfg: ConicalContactConfig::manchester(0.1),
        });
        let opts = SimOptions {
            initial_lateral_offset: 2e-3,
            ..Default::default()
        };
        let track = Arc::new(TrackGeometry::straight(200.0, 1.5));
        VehicleSim::with_contact_model(&vehicle, contact, track, 20.0, 40.0, opts).expect("sim")
    }

    /// Outputs at landed times reuse the integrator's last evaluation: it must be the one at
    /// exactly `(t, y)`, and a fresh evaluation there must give the same derivative and contact.
    ///
    /// Tolerance: the fresh evaluation differs only in the arc-length hint from which the
    /// conical model projects the wheelsets on the rail (a Newton iteration converged to
    /// round-off), so 1e-12 of each quantity's scale (plus 1e-12 absolute) is a round-off bound.
    #[test]
    fn output_samples_reuse_the_evaluation_at_the_landed_state() {
        let mut s = sim();
        s.advance_to(0.1, &RigidRails).expect("run");
        // 20 samples after t = 0, none needing its own evaluation (only the initial one at
        // t = 0, before the integrator has a derivative).
        assert_eq!(s.outputs.rows(), 21);
        assert_eq!(s.stats().output_evals, 1);
        let t = s.time();
        let y = s.adams.y().to_vec();
        assert!(s.core.evaluated_at(t, &y));
        let reused_f = s.adams.yp().to_vec();
        let reused_out = s.core.contact_out.clone();
        let mut f = vec![0.0; y.len()];
        s.core.eval(t, &y, &mut f, &RigidRails).expect("eval");
        let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-12 * scale + 1e-12;
        let fscale = reused_f.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        for (i, (a, b)) in reused_f.iter().zip(&f).enumerate() {
            assert!(close(*a, *b, fscale), "dy/dt[{i}]: {a} vs {b}");
        }
        for (a, b) in reused_out.iter().zip(&s.core.contact_out) {
            let sc = a.force.norm();
            for c in 0..3 {
                assert!(close(a.force[c], b.force[c], sc));
                assert!(close(a.moment[c], b.moment[c], sc));
            }
        }
        // A state that was not evaluated is not taken for the cached one.
        let mut y2 = y.clone();
        y2[0] += 1e-9;
        assert!(!s.core.evaluated_at(t, &y2));
        assert!(!s.core.evaluated_at(t + 1e-9, &y));
    }
}
