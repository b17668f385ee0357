//! The exchanged data: contact loads, rail points and kinematics, the init announcement, roles,
//! abort codes and the capacities of one exchange.
//!
//! These types are `#[repr(C)]`, `Copy`, and hold no heap data, so that the shared-memory
//! messages of `shm-protocol` embed them directly (with the `zero-copy` feature they implement
//! iceoryx2's `ZeroCopySend`; the derive checks at compile time that every field is plain data).
//!
//! Conventions (DESIGN.md §2): SI units; global frame right-handed with z up; rail 0 is the
//! left rail and rail 1 the right one, looking towards increasing centreline arc length `s`.

// The ZeroCopySend derive emits an `unsafe impl` (the trait is unsafe because the type must be
// self-contained and position independent: true for these plain `#[repr(C)]` numbers).
#![cfg_attr(feature = "zero-copy", allow(unsafe_code))]

#[cfg(feature = "zero-copy")]
use iceoryx2_bb_derive_macros::ZeroCopySend;
#[cfg(feature = "zero-copy")]
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::{Deserialize, Serialize};

/// Version of the co-simulation contract: the layout of the exchanged types and the meaning of
/// the messages that carry them. Bump on any change of either.
pub const PROTOCOL_VERSION: u32 = 2;

/// Capacity of one exchange of contact points: a six-car trainset has 6 cars × 4 axles × 2
/// wheels × up to 2 patches (tread and flange) = 96 points; 128 leaves headroom.
pub const MAX_CONTACT_POINTS: usize = 128;

/// Capacity of the per-wheel data of the init stage: 6 cars × 4 axles × 2 wheels = 48; 64
/// leaves headroom.
pub const MAX_WHEELS: usize = 64;

/// Index of the left rail (looking towards increasing `s`).
pub const LEFT_RAIL: u32 = 0;
/// Index of the right rail.
pub const RIGHT_RAIL: u32 = 1;

/// A point on a rail: the cross-section at centreline arc length `s`, and a position inside that
/// cross-section.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "zero-copy", derive(ZeroCopySend))]
pub struct RailPoint {
    /// Rail index: [`LEFT_RAIL`] (0) or [`RIGHT_RAIL`] (1).
    pub rail: u32,
    /// Padding to keep the layout explicit and 8-byte aligned; always 0.
    pub _pad: u32,
    /// Centreline arc length of the cross-section [m], `0 ≤ s ≤ track length`.
    pub s: f64,
    /// Position of the point in the rail cross-section relative to the rail reference point,
    /// `[lateral along n, vertical along b]` of the rail frame [m].
    pub offset: [f64; 2],
}

/// One wheel-rail contact load acting **on the rail**, at the end of a coupling window.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "zero-copy", derive(ZeroCopySend))]
pub struct ContactLoad {
    /// Wheel id, numbered by the vehicle side (0-based, unique within the train).
    pub wheel: u32,
    /// Contact patch on that wheel: 0 = tread, 1 = flange (up to two points per wheel).
    pub patch: u32,
    /// Where the load acts.
    pub point: RailPoint,
    /// Force on the rail, global frame [N].
    pub force: [f64; 3],
    /// Moment on the rail about the contact point, global frame [N·m].
    pub moment: [f64; 3],
}

/// Rail kinematics at a rail point: the FE side's answer to a [`ContactLoad`].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
#[cfg_attr(feature = "zero-copy", derive(ZeroCopySend))]
pub struct RailKinematics {
    /// Displacement of the rail point from its undeformed position, global frame [m].
    pub displacement: [f64; 3],
    /// Small rotation of the rail cross-section, global frame [rad].
    pub rotation: [f64; 3],
    /// Velocity of the rail point, global frame [m/s].
    pub velocity: [f64; 3],
}

impl RailKinematics {
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.displacement
            .iter()
            .chain(&self.rotation)
            .chain(&self.velocity)
            .all(|v| v.is_finite())
    }
}

impl ContactLoad {
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.point.s.is_finite()
            && self.point.offset.iter().all(|v| v.is_finite())
            && self.force.iter().chain(&self.moment).all(|v| v.is_finite())
    }
}

/// Rail deformation as seen by the vehicle's contact search.
///
/// A rigid track returns zero everywhere ([`RigidRails`]); the co-simulation fills it with the
/// kinematics the FE side returned for each wheel, interpolated in time inside the window.
pub trait RailDeformation {
    /// Kinematics of rail `rail` under wheel `wheel` at centreline arc length `s` [m] and time
    /// `t` [s].
    fn at(&self, wheel: u32, rail: u32, s: f64, t: f64) -> RailKinematics;
}

/// A rigid track: no rail deformation anywhere.
#[derive(Clone, Copy, Debug, Default)]
pub struct RigidRails;

impl RailDeformation for RigidRails {
    fn at(&self, _wheel: u32, _rail: u32, _s: f64, _t: f64) -> RailKinematics {
        RailKinematics::default()
    }
}

/// Who takes part in a run.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    /// The coupling driver.
    Driver = 1,
    /// The FE track solver.
    Track = 2,
    /// The MB vehicle solver.
    Vehicle = 3,
    /// A force replayer standing in for the vehicle.
    Replayer = 4,
}

impl Role {
    /// Decode a raw role value.
    pub fn from_raw(v: u32) -> Option<Role> {
        Some(match v {
            1 => Role::Driver,
            2 => Role::Track,
            3 => Role::Vehicle,
            4 => Role::Replayer,
            _ => return None,
        })
    }
}

/// Why a run stops early (sent to every participant with the stop).
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AbortCode {
    /// Unspecified.
    Other = 0,
    /// The user interrupted the run.
    Interrupted = 1,
    /// A peer process died.
    PeerDied = 2,
    /// A wait ran past its deadline (hung peer).
    Deadline = 3,
    /// The coupling did not converge (policy `strict`).
    NotConverged = 4,
    /// The coupling diverged.
    Diverged = 5,
    /// A solver failed inside a window.
    SolverFailure = 6,
    /// The init stage failed (version, hash or size mismatch).
    HandshakeFailed = 7,
    /// A message failed validation.
    InvalidMessage = 8,
}

impl AbortCode {
    /// Decode a raw code (unknown values map to [`AbortCode::Other`]).
    pub fn from_raw(v: u32) -> AbortCode {
        use AbortCode::*;
        match v {
            1 => Interrupted,
            2 => PeerDied,
            3 => Deadline,
            4 => NotConverged,
            5 => Diverged,
            6 => SolverFailure,
            7 => HandshakeFailed,
            8 => InvalidMessage,
            _ => Other,
        }
    }
}

/// Stage-1 (init) data: what each participant announces, and what the driver sends back as the
/// agreed run.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "zero-copy", derive(ZeroCopySend))]
pub struct InitInfo {
    /// SHA-256 of the participant's own model (track mesh config, vehicle config, recording).
    pub model_hash: [u8; 32],
    /// SHA-256 of the rail geometry the participant uses; both solvers must agree.
    pub track_hash: [u8; 32],
    /// Coupling window length = FE time step Δt_FE [s].
    pub time_step: f64,
    /// Number of windows of the run.
    pub windows: u64,
    /// Number of wheels (vehicle side; 0 from the track side).
    pub wheels: u32,
    /// Maximum number of contact points the participant will send or accept.
    pub max_points: u32,
    /// Number of non-zero contact loads at t0 (must be 0 unless the run starts in static
    /// equilibrium: thesis Annex B).
    pub initial_contacts: u32,
    /// Padding, 0.
    pub _pad: u32,
    /// Initial centreline arc length of each wheel [m] (first `wheels` entries used).
    pub initial_position: [f64; MAX_WHEELS],
}

impl Default for InitInfo {
    fn default() -> Self {
        InitInfo {
            model_hash: [0; 32],
            track_hash: [0; 32],
            time_step: 0.0,
            windows: 0,
            wheels: 0,
            max_points: 0,
            initial_contacts: 0,
            _pad: 0,
            initial_position: [0.0; MAX_WHEELS],
        }
    }
}

/// Hex form of a 32-byte hash.
pub fn hex(h: &[u8; 32]) -> String {
    h.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rigid_rails_are_zero_and_finite() {
        let k = RigidRails.at(3, RIGHT_RAIL, 12.0, 0.5);
        assert_eq!(k, RailKinematics::default());
        assert!(k.is_finite());
    }

    #[test]
    fn non_finite_load_is_detected() {
        let mut l = ContactLoad::default();
        assert!(l.is_finite());
        l.force[2] = f64::NAN;
        assert!(!l.is_finite());
    }
}
