//! The multibody system: rigid bodies in Cartesian coordinates with Euler parameters, kinematic
//! joints as algebraic constraints solved at acceleration level with Baumgarte stabilisation, and
//! force elements (thesis ch. 2; Nikravesh ch. 6–7).
//!
//! **State.** Per body, 13 numbers: position `r` (3, global), Euler parameters `p` (4),
//! velocity `ṙ` (3, global), angular velocity `ω′` (3, body frame). `ṗ = ½ Lᵀ ω′` with a
//! normalisation term (see [`crate::math::euler_rate`]).
//!
//! **Equations of motion** (Newton–Euler with Lagrange multipliers, Nikravesh eq. 6.128):
//! ```text
//! [ M   Φ_vᵀ ] [ v̇ ]   [ F ]          M = diag(m I, J′) per body,  v = (ṙ, ω′)
//! [ Φ_v  0   ] [ λ ] = [ γ̂ ]          F = (f, n′ − ω̃′ J′ ω′)
//! γ̂ = γ − 2α Φ̇ − β² Φ                (Baumgarte stabilisation)
//! ```
//! `M` is diagonal (principal axes), so the system is solved through the Schur complement
//! `(Φ_v M⁻¹ Φ_vᵀ) λ = Φ_v M⁻¹ F − γ̂`, a small dense system of one row per constraint, by
//! Gaussian elimination with partial pivoting into preallocated storage.
//!
//! **Prescribed spin.** A body may carry a prescribed spin `Ω` about its body `y′` axis (the
//! wheelset axle). Its frame is then the *non-spinning* axle frame: the axisymmetric wheelset's
//! inertia is constant in it, the total angular velocity is `ω′ + Ω e_y`, the gyroscopic term is
//! `ω̃′ J′ (ω′ + Ω e_y)`, and `ω′_y` is held at zero (the moment about the axle is reacted by
//! the drive that keeps the rolling speed; it is reported, not integrated).

use crate::error::VehicleError;
use crate::force::{Attach, BumpStop, Bushing, Characteristic, ForceElement, Spring};
use crate::math;
use nalgebra::{Matrix3, Vector3, Vector4};

/// Number of state entries per body.
pub const BODY_STATE: usize = 13;

/// A rigid body.
#[derive(Clone, Debug)]
pub struct Body {
    /// Name (used in error messages and outputs).
    pub name: String,
    /// Mass [kg], > 0.
    pub mass: f64,
    /// Principal moments of inertia about the body axes through the centre of mass [kg·m²].
    pub inertia: Vector3<f64>,
    /// Prescribed spin about the body `y′` axis [rad/s], for wheelsets; `None` otherwise.
    pub spin: Option<f64>,
}

/// Kinematics of one body at the current state (cached per evaluation).
#[derive(Clone, Copy, Debug)]
pub struct BodyKin {
    /// Centre of mass, global [m].
    pub r: Vector3<f64>,
    /// Rotation matrix body → global.
    pub a: Matrix3<f64>,
    /// Velocity of the centre of mass, global [m/s].
    pub v: Vector3<f64>,
    /// Angular velocity of the body frame, body axes [rad/s].
    pub w_body: Vector3<f64>,
    /// Angular velocity of the body frame, global axes [rad/s].
    pub w: Vector3<f64>,
    /// Prescribed spin about body `y′` [rad/s] (0 when none).
    pub spin: f64,
}

impl BodyKin {
    const GROUND: BodyKin = BodyKin {
        r: Vector3::new(0.0, 0.0, 0.0),
        a: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        v: Vector3::new(0.0, 0.0, 0.0),
        w_body: Vector3::new(0.0, 0.0, 0.0),
        w: Vector3::new(0.0, 0.0, 0.0),
        spin: 0.0,
    };

    /// Total angular velocity (frame + spin), global axes [rad/s].
    pub fn omega_total(&self) -> Vector3<f64> {
        self.w + self.a.column(1) * self.spin
    }
}

/// One scalar constraint equation.
#[derive(Clone, Copy, Debug)]
enum Primitive {
    /// Component `axis` (global) of `P_j − P_i`.
    Point {
        i: Option<usize>,
        si: Vector3<f64>,
        j: Option<usize>,
        sj: Vector3<f64>,
        axis: usize,
    },
    /// `a_i · a_j = 0` (dot-1, Nikravesh eq. 4.11).
    Dot1 {
        i: Option<usize>,
        ai: Vector3<f64>,
        j: Option<usize>,
        aj: Vector3<f64>,
    },
    /// `a_i · (P_j − P_i) = 0` (dot-2, Nikravesh eq. 4.12).
    Dot2 {
        i: Option<usize>,
        ai: Vector3<f64>,
        si: Vector3<f64>,
        j: Option<usize>,
        sj: Vector3<f64>,
    },
    /// `ω′_y = 0` of a prescribed-spin body (velocity level only).
    SpinLock { body: usize },
}

/// The kind of a kinematic joint.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    /// 3 translations locked.
    Spherical,
    /// Spherical + 2 rotations locked: rotation about one axis free.
    Revolute,
    /// Translation along and rotation about one axis free.
    Cylindrical,
    /// Translation along one axis free.
    Translational,
    /// All 6 relative motions locked.
    Fixed,
}

/// A kinematic joint, expanded into scalar constraint equations.
#[derive(Clone, Debug)]
pub struct Joint {
    /// Name for messages.
    pub name: String,
    /// Its kind.
    pub kind: JointKind,
    rows: Vec<Primitive>,
}

/// Jacobian of one scalar constraint: up to two bodies, 6 velocity entries each `(ṙ, ω′)`.
#[derive(Clone, Copy, Debug, Default)]
struct JacRow {
    bodies: [Option<usize>; 2],
    vals: [[f64; 6]; 2],
    /// `γ` (minus the quadratic velocity terms of `Φ̈`).
    gamma: f64,
    /// `Φ` (0 for velocity-level rows).
    phi: f64,
}

/// Wrench accumulator of one body: force (global) and moment (body axes).
#[derive(Clone, Copy, Debug, Default)]
pub struct Wrench {
    /// Force, global [N].
    pub force: Vector3<f64>,
    /// Moment about the centre of mass, body axes [N·m].
    pub moment: Vector3<f64>,
}

/// Baumgarte stabilisation parameters (`γ̂ = γ − 2αΦ̇ − β²Φ`).
#[derive(Clone, Copy, Debug)]
pub struct Baumgarte {
    /// Velocity feedback α [1/s].
    pub alpha: f64,
    /// Position feedback β [1/s].
    pub beta: f64,
}

impl Default for Baumgarte {
    /// α = β = 10 s⁻¹: critically damped drift decay with a 0.1 s time constant, slow against
    /// the integrator's steps and fast against a long run (Baumgarte 1972; Nikravesh §7.7 suggests
    /// values of this order for mechanical systems).
    fn default() -> Self {
        Baumgarte {
            alpha: 10.0,
            beta: 10.0,
        }
    }
}

/// A multibody system.
#[derive(Debug)]
pub struct MultibodySystem {
    bodies: Vec<Body>,
    joints: Vec<Joint>,
    forces: Vec<ForceElement>,
    /// Gravity acceleration, global [m/s²].
    pub gravity: Vector3<f64>,
    /// Constraint stabilisation.
    pub baumgarte: Baumgarte,
    /// Euler-parameter normalisation gain `k` [1/s] (see [`math::euler_rate`]).
    pub norm_gain: f64,
    kin: Vec<BodyKin>,
    wrench: Vec<Wrench>,
    rows: Vec<JacRow>,
    schur: Vec<f64>,
    lambda: Vec<f64>,
    accel: Vec<f64>,
}

impl MultibodySystem {
    /// An empty system with standard gravity (−9.81 m/s² along z).
    pub fn new() -> Self {
        MultibodySystem {
            bodies: Vec::new(),
            joints: Vec::new(),
            forces: Vec::new(),
            gravity: Vector3::new(0.0, 0.0, -9.81),
            baumgarte: Baumgarte::default(),
            norm_gain: 5.0,
            kin: Vec::new(),
            wrench: Vec::new(),
            rows: Vec::new(),
            schur: Vec::new(),
            lambda: Vec::new(),
            accel: Vec::new(),
        }
    }

    /// Add a body; returns its index.
    pub fn add_body(&mut self, body: Body) -> usize {
        self.bodies.push(body);
        self.kin.push(BodyKin::GROUND);
        self.wrench.push(Wrench::default());
        self.accel.resize(6 * self.bodies.len(), 0.0);
        self.bodies.len() - 1
    }

    /// Add a force element.
    pub fn add_force(&mut self, f: ForceElement) {
        self.forces.push(f);
    }

    /// The bodies.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// Mutable body access (e.g. to set the prescribed spin).
    pub fn body_mut(&mut self, i: usize) -> &mut Body {
        &mut self.bodies[i]
    }

    /// The force elements.
    pub fn forces(&self) -> &[ForceElement] {
        &self.forces
    }

    /// Number of state entries.
    pub fn dim(&self) -> usize {
        BODY_STATE * self.bodies.len()
    }

    /// Cached kinematics of body `i` (valid after [`Self::update_kinematics`]).
    pub fn kin(&self, i: usize) -> &BodyKin {
        &self.kin[i]
    }

    /// Write an initial state for body `i`.
    pub fn set_body_state(
        y: &mut [f64],
        i: usize,
        r: Vector3<f64>,
        a: &Matrix3<f64>,
        v: Vector3<f64>,
        w_body: Vector3<f64>,
    ) {
        let o = BODY_STATE * i;
        let p = math::from_rotation(a);
        y[o..o + 3].copy_from_slice(r.as_slice());
        y[o + 3..o + 7].copy_from_slice(p.as_slice());
        y[o + 7..o + 10].copy_from_slice(v.as_slice());
        y[o + 10..o + 13].copy_from_slice(w_body.as_slice());
    }

    /// Add a joint between bodies `i` and `j` (`None` = ground) at the global point `point` with
    /// the global axis `axis` (ignored for spherical and fixed), both taken in the configuration
    /// of state `y`. Returns the joint index.
    pub fn add_joint(
        &mut self,
        name: &str,
        kind: JointKind,
        i: Option<usize>,
        j: Option<usize>,
        point: Vector3<f64>,
        axis: Vector3<f64>,
        y: &[f64],
    ) -> Result<usize, VehicleError> {
        self.update_kinematics(y);
        let ki = i.map(|b| self.kin[b]).unwrap_or(BodyKin::GROUND);
        let kj = j.map(|b| self.kin[b]).unwrap_or(BodyKin::GROUND);
        let li = |g: Vector3<f64>| ki.a.transpose() * (g - ki.r);
        let lj = |g: Vector3<f64>| kj.a.transpose() * (g - kj.r);
        let vi = |g: Vector3<f64>| ki.a.transpose() * g;
        let vj = |g: Vector3<f64>| kj.a.transpose() * g;
        let h = if kind == JointKind::Spherical || kind == JointKind::Fixed {
            Vector3::z()
        } else {
            let n = axis.norm();
            if !(n.is_finite() && n > 0.0) {
                return Err(VehicleError::config(
                    &format!("joint `{name}`.axis"),
                    "expected a non-zero finite axis".into(),
                ));
            }
            axis / n
        };
        // Two unit vectors perpendicular to h, and to each other.
        let f = {
            let t = if h.x.abs() < 0.9 {
                Vector3::x()
            } else {
                Vector3::y()
            };
            (t - h * h.dot(&t)).normalize()
        };
        let g = h.cross(&f);
        let mut rows = Vec::new();
        let point_rows = |rows: &mut Vec<Primitive>| {
            for axis in 0..3 {
                rows.push(Primitive::Point {
                    i,
                    si: li(point),
                    j,
                    sj: lj(point),
                    axis,
                });
            }
        };
        match kind {
            JointKind::Spherical => point_rows(&mut rows),
            JointKind::Revolute => {
                point_rows(&mut rows);
                rows.push(Primitive::Dot1 {
                    i,
                    ai: vi(h),
                    j,
                    aj: vj(f),
                });
                rows.push(Primitive::Dot1 {
                    i,
                    ai: vi(h),
                    j,
                    aj: vj(g),
                });
            }
            JointKind::Cylindrical | JointKind::Translational => {
                rows.push(Primitive::Dot1 {
                    i,
                    ai: vi(h),
                    j,
                    aj: vj(f),
                });
                rows.push(Primitive::Dot1 {
                    i,
                    ai: vi(h),
                    j,
                    aj: vj(g),
                });
                rows.push(Primitive::Dot2 {
                    i,
                    ai: vi(f),
                    si: li(point),
                    j,
                    sj: lj(point),
                });
                rows.push(Primitive::Dot2 {
                    i,
                    ai: vi(g),
                    si: li(point),
                    j,
                    sj: lj(point),
                });
                if kind == JointKind::Translational {
                    rows.push(Primitive::Dot1 {
                        i,
                        ai: vi(f),
                        j,
                        aj: vj(g),
                    });
                }
            }
            JointKind::Fixed => {
                point_rows(&mut rows);
                let (e1, e2, e3) = (Vector3::x(), Vector3::y(), Vector3::z());
                rows.push(Primitive::Dot1 {
                    i,
                    ai: vi(e1),
                    j,
                    aj: vj(e2),
                });
                rows.push(Primitive::Dot1 {
                    i,
                    ai: vi(e2),
                    j,
                    aj: vj(e3),
                });
                rows.push(Primitive::Dot1 {
                    i,
                    ai: vi(e3),
                    j,
                    aj: vj(e1),
                });
            }
        }
        self.joints.push(Joint {
            name: name.to_string(),
            kind,
            rows,
        });
        self.resize_constraint_storage();
        Ok(self.joints.len() - 1)
    }

    fn spin_locks_as_rows(&self) -> bool {
        !self.joints.is_empty()
    }

    fn resize_constraint_storage(&mut self) {
        let mut m: usize = self.joints.iter().map(|j| j.rows.len()).sum();
        if self.spin_locks_as_rows() {
            m += self.bodies.iter().filter(|b| b.spin.is_some()).count();
        }
        self.rows.resize(m, JacRow::default());
        self.schur.resize(m * m, 0.0);
        self.lambda.resize(m, 0.0);
    }

    /// Number of scalar constraint equations (joints, plus spin locks when joints exist).
    pub fn constraint_count(&self) -> usize {
        self.rows.len()
    }

    /// Compute and cache the kinematics of every body from the state `y`.
    pub fn update_kinematics(&mut self, y: &[f64]) {
        for (i, b) in self.bodies.iter().enumerate() {
            let o = BODY_STATE * i;
            let p = Vector4::new(y[o + 3], y[o + 4], y[o + 5], y[o + 6]);
            let a = math::rotation(&p);
            let w_body = Vector3::new(y[o + 10], y[o + 11], y[o + 12]);
            self.kin[i] = BodyKin {
                r: Vector3::new(y[o], y[o + 1], y[o + 2]),
                a,
                v: Vector3::new(y[o + 7], y[o + 8], y[o + 9]),
                w_body,
                w: a * w_body,
                spin: b.spin.unwrap_or(0.0),
            };
        }
    }

    fn kin_of(&self, b: Option<usize>) -> &BodyKin {
        match b {
            Some(i) => &self.kin[i],
            None => &BodyKin::GROUND,
        }
    }

    /// Global position and velocity of an attachment point (body frame, no spin: attachments sit
    /// on the non-spinning part, e.g. axleboxes).
    pub fn point(&self, at: &Attach) -> (Vector3<f64>, Vector3<f64>) {
        let k = self.kin_of(at.body);
        let s = k.a * at.local;
        (k.r + s, k.v + k.w.cross(&s))
    }

    /// Zero the wrenches and apply gravity.
    pub fn clear_forces(&mut self) {
        for (w, b) in self.wrench.iter_mut().zip(&self.bodies) {
            w.force = self.gravity * b.mass;
            w.moment = Vector3::zeros();
        }
    }

    /// Apply a global force `f` at the global point `p` of body `b` (ground: ignored).
    #[inline]
    pub fn apply_force_at(&mut self, b: Option<usize>, f: Vector3<f64>, p: Vector3<f64>) {
        if let Some(i) = b {
            let k = &self.kin[i];
            let m = k.a.transpose() * (p - k.r).cross(&f);
            self.wrench[i].force += f;
            self.wrench[i].moment += m;
        }
    }

    /// Apply a global force `f` through the centre of mass and a global moment `m` to body `b`.
    #[inline]
    pub fn apply_wrench(&mut self, b: usize, f: Vector3<f64>, m: Vector3<f64>) {
        let k = &self.kin[b];
        self.wrench[b].force += f;
        self.wrench[b].moment += k.a.transpose() * m;
    }

    /// Evaluate every force element and add it to the wrenches.
    pub fn apply_force_elements(&mut self) {
        // Take the list out for the loop (no allocation) so the wrenches can be updated.
        let forces = std::mem::take(&mut self.forces);
        for fe in &forces {
            match fe {
                ForceElement::Spring(s) => {
                    let (fa, pa, fb, pb) = self.spring_force(s);
                    self.apply_force_at(s.a.body, fa, pa);
                    self.apply_force_at(s.b.body, fb, pb);
                }
                ForceElement::Bushing(b) => {
                    let (f, pa, pb, t) = self.bushing_force(b);
                    self.apply_force_at(b.a.body, -f, pa);
                    self.apply_force_at(b.b.body, f, pb);
                    if let Some(i) = b.a.body {
                        self.apply_wrench(i, Vector3::zeros(), -t);
                    }
                    if let Some(i) = b.b.body {
                        self.apply_wrench(i, Vector3::zeros(), t);
                    }
                }
                ForceElement::BumpStop(s) => {
                    let (f, pa, pb) = self.bump_force(s);
                    self.apply_force_at(s.a.body, -f, pa);
                    self.apply_force_at(s.b.body, f, pb);
                }
            }
        }
        self.forces = forces;
    }

    /// Forces of a point-to-point spring: (force on a, point a, force on b, point b).
    fn spring_force(&self, s: &Spring) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (pa, va) = self.point(&s.a);
        let (pb, vb) = self.point(&s.b);
        let d = pb - pa;
        let l = d.norm();
        if l < 1e-12 {
            return (Vector3::zeros(), pa, Vector3::zeros(), pb);
        }
        let u = d / l;
        let ldot = u.dot(&(vb - va));
        let tension = s.preload + s.stiffness.eval(l - s.free_length) + s.damping.eval(ldot);
        (u * tension, pa, -u * tension, pb)
    }

    /// Relative displacement and rate of a bushing in its element axes, and the points.
    pub fn bushing_deflection(
        &self,
        b: &Bushing,
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let frame_g = self.kin_of(b.a.body).a * b.frame;
        self.bushing_deflection_in(b, &frame_g)
    }

    /// [`Self::bushing_deflection`] with the element frame in global axes, `A_a · frame`, given.
    fn bushing_deflection_in(
        &self,
        b: &Bushing,
        frame_g: &Matrix3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (pa, va) = self.point(&b.a);
        let (pb, vb) = self.point(&b.b);
        let to_elem = frame_g.transpose();
        let d = to_elem * (pb - pa) - b.offset;
        let dd = to_elem * (vb - va);
        (d, dd, pa, pb)
    }

    /// Bushing force on `b` (global), points, and torque on `b` (global).
    fn bushing_force(
        &self,
        b: &Bushing,
    ) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let ka = self.kin_of(b.a.body);
        let frame_g = ka.a * b.frame;
        let (d, dd, pa, pb) = self.bushing_deflection_in(b, &frame_g);
        let mut fe = b.preload;
        for k in 0..3 {
            fe[k] -= b.stiffness[k].eval(d[k]) + b.damping[k].eval(dd[k]);
        }
        let mut t = Vector3::zeros();
        if b.has_rotation {
            let kb = self.kin_of(b.b.body);
            let rel = frame_g.transpose() * kb.a * b.frame_b;
            let th = math::small_rotation(&rel);
            let thd = frame_g.transpose() * (kb.w - ka.w);
            let mut te = Vector3::zeros();
            for k in 0..3 {
                te[k] = -(b.rot_stiffness[k].eval(th[k]) + b.rot_damping[k].eval(thd[k]));
            }
            t = frame_g * te;
        }
        (frame_g * fe, pa, pb, t)
    }

    /// Bump-stop force on `b` (global) and points.
    fn bump_force(&self, s: &BumpStop) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>) {
        let (pa, _) = self.point(&s.a);
        let (pb, _) = self.point(&s.b);
        let ka = self.kin_of(s.a.body);
        let frame_g = ka.a * s.frame;
        let d = frame_g.column(s.axis).dot(&(pb - pa)) - s.offset;
        let pen = d.abs() - s.clearance;
        if pen <= 0.0 {
            return (Vector3::zeros(), pa, pb);
        }
        let f = -d.signum() * s.stiffness.eval(pen);
        (frame_g.column(s.axis) * f, pa, pb)
    }

    /// The current wrench on body `i` (after forces are applied).
    pub fn wrench(&self, i: usize) -> &Wrench {
        &self.wrench[i]
    }

    /// Fill the constraint rows (Φ, Jacobian, γ) from the cached kinematics.
    fn fill_rows(&mut self) {
        let mut r = 0;
        for jn in 0..self.joints.len() {
            for pi in 0..self.joints[jn].rows.len() {
                let prim = self.joints[jn].rows[pi];
                self.rows[r] = self.primitive_row(&prim);
                r += 1;
            }
        }
        if self.spin_locks_as_rows() {
            for b in 0..self.bodies.len() {
                if self.bodies[b].spin.is_some() {
                    self.rows[r] = self.primitive_row(&Primitive::SpinLock { body: b });
                    r += 1;
                }
            }
        }
    }

    fn primitive_row(&self, prim: &Primitive) -> JacRow {
        let mut row = JacRow::default();
        match *prim {
            Primitive::Point { i, si, j, sj, axis } => {
                let (ki, kj) = (self.kin_of(i), self.kin_of(j));
                let (gi, gj) = (ki.a * si, kj.a * sj);
                let e = Vector3::ith(axis, 1.0);
                row.phi = (kj.r + gj - ki.r - gi)[axis];
                // e·(ω × s) = ω·(s × e) = ω′·Aᵀ(s × e).
                let ci = ki.a.transpose() * gi.cross(&e);
                let cj = kj.a.transpose() * gj.cross(&e);
                row.bodies = [i, j];
                row.vals[0] = [-e[0], -e[1], -e[2], -ci[0], -ci[1], -ci[2]];
                row.vals[1] = [e[0], e[1], e[2], cj[0], cj[1], cj[2]];
                let q = kj.w.cross(&kj.w.cross(&gj)) - ki.w.cross(&ki.w.cross(&gi));
                row.gamma = -q[axis];
            }
            Primitive::Dot1 { i, ai, j, aj } => {
                let (ki, kj) = (self.kin_of(i), self.kin_of(j));
                let (a, b) = (ki.a * ai, kj.a * aj);
                row.phi = a.dot(&b);
                let ci = ki.a.transpose() * a.cross(&b);
                let cj = kj.a.transpose() * b.cross(&a);
                row.bodies = [i, j];
                row.vals[0] = [0.0, 0.0, 0.0, ci[0], ci[1], ci[2]];
                row.vals[1] = [0.0, 0.0, 0.0, cj[0], cj[1], cj[2]];
                let (ad, bd) = (ki.w.cross(&a), kj.w.cross(&b));
                let q = ki.w.cross(&ad).dot(&b) + 2.0 * ad.dot(&bd) + a.dot(&kj.w.cross(&bd));
                row.gamma = -q;
            }
            Primitive::Dot2 { i, ai, si, j, sj } => {
                let (ki, kj) = (self.kin_of(i), self.kin_of(j));
                let a = ki.a * ai;
                let (gi, gj) = (ki.a * si, kj.a * sj);
                let d = kj.r + gj - ki.r - gi;
                let dd = kj.v + kj.w.cross(&gj) - ki.v - ki.w.cross(&gi);
                row.phi = a.dot(&d);
                let ci = ki.a.transpose() * a.cross(&(d + gi));
                let cj = kj.a.transpose() * gj.cross(&a);
                row.bodies = [i, j];
                row.vals[0] = [-a[0], -a[1], -a[2], ci[0], ci[1], ci[2]];
                row.vals[1] = [a[0], a[1], a[2], cj[0], cj[1], cj[2]];
                let ad = ki.w.cross(&a);
                let ddd_quad = kj.w.cross(&kj.w.cross(&gj)) - ki.w.cross(&ki.w.cross(&gi));
                let q = ki.w.cross(&ad).dot(&d) + 2.0 * ad.dot(&dd) + a.dot(&ddd_quad);
                row.gamma = -q;
            }
            Primitive::SpinLock { body } => {
                row.bodies = [Some(body), None];
                row.vals[0] = [0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
                row.gamma = 0.0;
                row.phi = 0.0;
            }
        }
        row
    }

    /// Largest absolute position-level constraint violation `max |Φ|` at state `y` [m or –].
    pub fn constraint_violation(&mut self, y: &[f64]) -> f64 {
        self.update_kinematics(y);
        self.fill_rows();
        self.rows.iter().map(|r| r.phi.abs()).fold(0.0, f64::max)
    }

    /// Velocity-level violation `max |Φ_v v|` at state `y`.
    pub fn velocity_violation(&mut self, y: &[f64]) -> f64 {
        self.update_kinematics(y);
        self.fill_rows();
        let mut m: f64 = 0.0;
        for r in &self.rows {
            m = m.max(self.row_rate(r).abs());
        }
        m
    }

    fn row_rate(&self, r: &JacRow) -> f64 {
        let mut s = 0.0;
        for (slot, b) in r.bodies.iter().enumerate() {
            if let Some(b) = *b {
                let k = &self.kin[b];
                let v = [
                    k.v[0],
                    k.v[1],
                    k.v[2],
                    k.w_body[0],
                    k.w_body[1],
                    k.w_body[2],
                ];
                for c in 0..6 {
                    s += r.vals[slot][c] * v[c];
                }
            }
        }
        s
    }

    /// Generalised force of body `i`: `(f, n′ − ω̃′ J′ (ω′ + Ω e_y))`.
    fn generalised_force(&self, i: usize) -> [f64; 6] {
        let b = &self.bodies[i];
        let k = &self.kin[i];
        let w = &self.wrench[i];
        let wt = k.w_body + Vector3::new(0.0, k.spin, 0.0);
        let h = b.inertia.component_mul(&wt);
        let n = w.moment - k.w_body.cross(&h);
        [w.force[0], w.force[1], w.force[2], n[0], n[1], n[2]]
    }

    fn inv_mass(&self, i: usize) -> [f64; 6] {
        let b = &self.bodies[i];
        let im = 1.0 / b.mass;
        [
            im,
            im,
            im,
            1.0 / b.inertia[0],
            1.0 / b.inertia[1],
            1.0 / b.inertia[2],
        ]
    }

    /// Solve the equations of motion for the accelerations with the wrenches applied so far and
    /// write `dy/dt`. `t` is used in error messages.
    pub fn solve(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), VehicleError> {
        let nb = self.bodies.len();
        for i in 0..nb {
            let f = self.generalised_force(i);
            let w = self.inv_mass(i);
            for c in 0..6 {
                self.accel[6 * i + c] = f[c] * w[c];
            }
            if self.bodies[i].spin.is_some() && !self.spin_locks_as_rows() {
                self.accel[6 * i + 4] = 0.0;
            }
        }
        let m = self.rows.len();
        if m > 0 {
            self.fill_rows();
            let (al, be) = (self.baumgarte.alpha, self.baumgarte.beta);
            // Right-hand side J M⁻¹F − γ̂ (accel holds M⁻¹F).
            for r in 0..m {
                let row = &self.rows[r];
                let mut s = 0.0;
                for (slot, b) in row.bodies.iter().enumerate() {
                    if let Some(b) = *b {
                        for c in 0..6 {
                            s += row.vals[slot][c] * self.accel[6 * b + c];
                        }
                    }
                }
                let phidot = self.row_rate(row);
                let gamma_hat = row.gamma - 2.0 * al * phidot - be * be * row.phi;
                self.lambda[r] = s - gamma_hat;
            }
            // Schur complement S = J M⁻¹ Jᵀ.
            for r in 0..m {
                for c in 0..m {
                    let (ra, rb) = (&self.rows[r], &self.rows[c]);
                    let mut s = 0.0;
                    for (sa, ba) in ra.bodies.iter().enumerate() {
                        let Some(ba) = *ba else { continue };
                        for (sb, bb) in rb.bodies.iter().enumerate() {
                            if Some(ba) == *bb {
                                let w = self.inv_mass(ba);
                                for k in 0..6 {
                                    s += ra.vals[sa][k] * w[k] * rb.vals[sb][k];
                                }
                            }
                        }
                    }
                    self.schur[r * m + c] = s;
                }
            }
            gauss_solve(&mut self.schur, &mut self.lambda, m).map_err(|row| {
                VehicleError::Constraint {
                    time: t,
                    message: format!(
                        "singular constraint Jacobian at equation {row} (redundant or \
                         ill-posed joints)"
                    ),
                }
            })?;
            // v̇ = M⁻¹(F − Jᵀλ).
            for r in 0..m {
                let row = self.rows[r];
                for (slot, b) in row.bodies.iter().enumerate() {
                    if let Some(b) = *b {
                        let w = self.inv_mass(b);
                        for c in 0..6 {
                            self.accel[6 * b + c] -= w[c] * row.vals[slot][c] * self.lambda[r];
                        }
                    }
                }
            }
        }
        for i in 0..nb {
            let o = BODY_STATE * i;
            let k = &self.kin[i];
            let p = Vector4::new(y[o + 3], y[o + 4], y[o + 5], y[o + 6]);
            let pd = math::euler_rate(&p, &k.w_body, self.norm_gain);
            dydt[o..o + 3].copy_from_slice(&y[o + 7..o + 10]);
            dydt[o + 3..o + 7].copy_from_slice(pd.as_slice());
            dydt[o + 7..o + 13].copy_from_slice(&self.accel[6 * i..6 * i + 6]);
        }
        Ok(())
    }

    /// One full right-hand side without external forces: kinematics, gravity, force elements,
    /// solve.
    pub fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), VehicleError> {
        self.update_kinematics(y);
        self.clear_forces();
        self.apply_force_elements();
        self.solve(t, y, dydt)
    }

    /// Kinetic energy `Σ ½ m |ṙ|² + ½ ω′ᵀ J′ ω′` (frame rotation; spin excluded) [J].
    pub fn kinetic_energy(&mut self, y: &[f64]) -> f64 {
        self.update_kinematics(y);
        let mut e = 0.0;
        for (b, k) in self.bodies.iter().zip(&self.kin) {
            e += 0.5 * b.mass * k.v.norm_squared()
                + 0.5 * k.w_body.component_mul(&b.inertia).dot(&k.w_body);
        }
        e
    }

    /// Gravitational potential energy `−Σ m g·r` [J].
    pub fn gravity_energy(&mut self, y: &[f64]) -> f64 {
        self.update_kinematics(y);
        self.bodies
            .iter()
            .zip(&self.kin)
            .map(|(b, k)| -b.mass * self.gravity.dot(&k.r))
            .sum()
    }

    /// Elastic energy of the linear point-to-point springs (`½ k (l − l0)² + T0 (l − l0)`) [J].
    pub fn spring_energy(&mut self, y: &[f64]) -> f64 {
        self.update_kinematics(y);
        let mut e = 0.0;
        for f in &self.forces {
            if let ForceElement::Spring(s) = f {
                if let Characteristic::Linear(k) = s.stiffness {
                    let (pa, _) = self.point(&s.a);
                    let (pb, _) = self.point(&s.b);
                    let x = (pb - pa).norm() - s.free_length;
                    e += 0.5 * k * x * x + s.preload * x;
                }
            }
        }
        e
    }
}

impl Default for MultibodySystem {
    fn default() -> Self {
        Self::new()
    }
}

/// In-place Gaussian elimination with partial pivoting of the `n×n` row-major `a`; `b` is
/// overwritten with the solution. Returns the failing row on a (numerically) singular matrix.
fn gauss_solve(a: &mut [f64], b: &mut [f64], n: usize) -> Result<(), usize> {
    let scale = a
        .iter()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        .max(f64::MIN_POSITIVE);
    for k in 0..n {
        let mut p = k;
        for r in k + 1..n {
            if a[r * n + k].abs() > a[p * n + k].abs() {
                p = r;
            }
        }
        if a[p * n + k].abs() <= 1e-13 * scale {
            return Err(k);
        }
        if p != k {
            for c in 0..n {
                a.swap(k * n + c, p * n + c);
            }
            b.swap(k, p);
        }
        let piv = a[k * n + k];
        for r in k + 1..n {
            let f = a[r * n + k] / piv;
            if f != 0.0 {
                for c in k..n {
                    a[r * n + c] -= f * a[k * n + c];
                }
                b[r] -= f * b[k];
            }
        }
    }
    for k in (0..n).rev() {
        let mut s = b[k];
        for c in k + 1..n {
            s -= a[k * n + c] * b[c];
        }
        b[k] = s / a[k * n + k];
    }
    Ok(())
}
