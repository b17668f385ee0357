//! The one error enum of the crate.

use crate::msg::{AbortCode, MessageKind, Role};
use std::path::PathBuf;

/// Everything that can go wrong in the protocol, the transports, the coupling driver and the
/// recording files. Each variant carries the facts needed to diagnose it.
#[derive(Debug, thiserror::Error)]
pub enum ProtocolError {
    /// A message did not start with the protocol's magic number (not a railsim message).
    #[error("message from {from} has bad magic {found:#010x} (expected {expected:#010x})")]
    BadMagic {
        /// Who sent it.
        from: String,
        /// The magic number found.
        found: u32,
        /// The magic number expected.
        expected: u32,
    },
    /// The peer speaks another protocol version.
    #[error(
        "protocol version mismatch: {peer} speaks version {found}, this side speaks {expected}"
    )]
    VersionMismatch {
        /// Which peer.
        peer: String,
        /// Its version.
        found: u32,
        /// Ours.
        expected: u32,
    },
    /// The peer announced a role other than the one expected on that channel.
    #[error(
        "role mismatch on the {channel} channel: expected {expected:?}, peer announced {found:?}"
    )]
    RoleMismatch {
        /// The channel.
        channel: String,
        /// Expected role.
        expected: Role,
        /// Announced role.
        found: Role,
    },
    /// The two sides were built from different models (track hash mismatch), or a recording does
    /// not belong to this track.
    #[error("model hash mismatch ({what}): {left_name} has {left}, {right_name} has {right}")]
    ModelHashMismatch {
        /// What was compared, e.g. "track geometry".
        what: String,
        /// First party.
        left_name: String,
        /// Its hash (hex).
        left: String,
        /// Second party.
        right_name: String,
        /// Its hash (hex).
        right: String,
    },
    /// The sizes announced in the init stage disagree.
    #[error("init mismatch from {peer}: field `{field}` is {found}, expected {expected}")]
    InitMismatch {
        /// Which peer.
        peer: String,
        /// The field.
        field: &'static str,
        /// Its value.
        found: String,
        /// The expected value.
        expected: String,
    },
    /// Contact at the initial time (Annex B: no contact is allowed at t0).
    #[error("{peer} reports {count} contact load(s) at t0; no contact is allowed at the initial time (thesis Annex B) unless the case sets coupling.start = \"static_equilibrium\"")]
    ContactAtStart {
        /// Which peer.
        peer: String,
        /// Number of non-zero loads at t0.
        count: u32,
    },
    /// A message's item count exceeds the fixed capacity.
    #[error("{kind:?} message from {from}: count {count} exceeds capacity {capacity}")]
    CountOverCapacity {
        /// Who sent it.
        from: String,
        /// Message kind.
        kind: MessageKind,
        /// The count found.
        count: u32,
        /// The capacity.
        capacity: usize,
    },
    /// A message holds NaN or an infinite value.
    #[error("{kind:?} message from {from}, window {window} iteration {iteration}: non-finite value in `{field}` of item {index}")]
    NonFinite {
        /// Who sent it.
        from: String,
        /// Message kind.
        kind: MessageKind,
        /// Window number.
        window: u64,
        /// Iteration number.
        iteration: u32,
        /// Item index.
        index: usize,
        /// Field name.
        field: &'static str,
    },
    /// A message holds an out-of-range value (rail index, wheel id, …).
    #[error(
        "{kind:?} message from {from}: item {index}: `{field}` = {value} out of range ({expected})"
    )]
    OutOfRange {
        /// Who sent it.
        from: String,
        /// Message kind.
        kind: MessageKind,
        /// Item index.
        index: usize,
        /// Field name.
        field: &'static str,
        /// The value found.
        value: String,
        /// What was expected.
        expected: &'static str,
    },
    /// A message arrived that was not expected now.
    #[error("unexpected message from {from}: got {found:?} for window {window} iteration {iteration}, expected {expected} for window {expected_window} iteration {expected_iteration}")]
    Unexpected {
        /// Who sent it.
        from: String,
        /// What arrived.
        found: MessageKind,
        /// Its window.
        window: u64,
        /// Its iteration.
        iteration: u32,
        /// What was expected.
        expected: &'static str,
        /// The expected window.
        expected_window: u64,
        /// The expected iteration.
        expected_iteration: u32,
    },
    /// A message was lost or repeated on a channel.
    #[error("sequence gap on the channel from {peer}: expected message #{expected}, got #{found}")]
    SequenceGap {
        /// Which peer.
        peer: String,
        /// The expected sequence number.
        expected: u64,
        /// The one received.
        found: u64,
    },
    /// The message kind field holds an unknown value.
    #[error("message from {from} has unknown kind {raw}")]
    UnknownKind {
        /// Who sent it.
        from: String,
        /// The raw value.
        raw: u32,
    },
    /// No message arrived before the deadline.
    #[error("deadline: no {waiting_for} from {peer} within {seconds:.3} s")]
    Deadline {
        /// Which peer.
        peer: String,
        /// What we waited for.
        waiting_for: String,
        /// The deadline [s].
        seconds: f64,
    },
    /// The peer stopped sending heartbeats (hung or stopped, e.g. SIGSTOP).
    #[error("deadline: no heartbeat from {peer} for {seconds:.3} s (process hung or stopped) while waiting for {waiting_for}")]
    PeerHung {
        /// Which peer.
        peer: String,
        /// Seconds since the last heartbeat.
        seconds: f64,
        /// What we waited for.
        waiting_for: String,
    },
    /// The peer process died.
    #[error("{peer} died ({detail}) while waiting for {waiting_for}")]
    PeerDead {
        /// Which peer.
        peer: String,
        /// How it was detected (exit status, dead node).
        detail: String,
        /// What we waited for.
        waiting_for: String,
    },
    /// The peer aborted the run.
    #[error("{peer} aborted at window {window}: {code:?}: {reason}")]
    PeerAborted {
        /// Which peer.
        peer: String,
        /// Window.
        window: u64,
        /// Reason code.
        code: AbortCode,
        /// Reason text.
        reason: String,
    },
    /// The driver-hosting track process stopped the run (its reason, as it reported it).
    #[error("{reason} (reported by {host}, which hosts the coupling driver)")]
    HostFailed {
        /// The host process, e.g. `fe-track (pid 1234)`.
        host: String,
        /// Its abort code.
        code: AbortCode,
        /// Its reason.
        reason: String,
    },
    /// The other end of an in-process channel was dropped.
    #[error("in-process channel to {peer} closed")]
    ChannelClosed {
        /// Which peer.
        peer: String,
    },
    /// An iceoryx2 call failed.
    #[error("iceoryx2: {op}: {detail}")]
    Ipc {
        /// The operation.
        op: &'static str,
        /// The error text.
        detail: String,
    },
    /// A solver failed inside a window.
    #[error("{side} failed at window {window} iteration {iteration}: {reason}")]
    Solver {
        /// Which side.
        side: String,
        /// Window.
        window: u64,
        /// Iteration.
        iteration: u32,
        /// Why.
        reason: String,
    },
    /// Implicit coupling did not converge within the iteration limit (policy `strict`).
    #[error("coupling did not converge at window {window} (t = {time:.6} s) after {iterations} iterations: displacement residual {res_d:.3e} m (tol {tol_d:.1e}), velocity residual {res_v:.3e} m/s (tol {tol_v:.1e})")]
    NotConverged {
        /// Window.
        window: u64,
        /// Window end time [s].
        time: f64,
        /// Iterations done.
        iterations: u32,
        /// Displacement residual [m].
        res_d: f64,
        /// Velocity residual [m/s].
        res_v: f64,
        /// Displacement tolerance [m].
        tol_d: f64,
        /// Velocity tolerance [m/s].
        tol_v: f64,
    },
    /// The coupled iteration diverged (non-finite or exploding residuals).
    #[error("coupling diverged at window {window} (t = {time:.6} s), iteration {iteration}: displacement residual {res_d:.3e} m, velocity residual {res_v:.3e} m/s")]
    Diverged {
        /// Window.
        window: u64,
        /// Window end time [s].
        time: f64,
        /// Iteration.
        iteration: u32,
        /// Displacement residual [m].
        res_d: f64,
        /// Velocity residual [m/s].
        res_v: f64,
    },
    /// A configuration value is invalid.
    #[error("{file}: field `{field}`: {expected}")]
    Config {
        /// The file (or "<coupling>" for programmatic configs).
        file: String,
        /// The field.
        field: String,
        /// What was expected.
        expected: String,
    },
    /// A recording file is malformed.
    #[error("recording {path}: {detail}")]
    Recording {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// File I/O failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
}

impl ProtocolError {
    /// The abort code that best describes this error, sent to peers when the run stops.
    pub fn abort_code(&self) -> AbortCode {
        match self {
            ProtocolError::NotConverged { .. } => AbortCode::NotConverged,
            ProtocolError::Diverged { .. } => AbortCode::Diverged,
            ProtocolError::PeerDead { .. } => AbortCode::PeerDied,
            ProtocolError::Deadline { .. } | ProtocolError::PeerHung { .. } => AbortCode::Deadline,
            ProtocolError::Solver { .. } => AbortCode::SolverFailure,
            ProtocolError::HostFailed { code, .. } => *code,
            ProtocolError::VersionMismatch { .. }
            | ProtocolError::ModelHashMismatch { .. }
            | ProtocolError::InitMismatch { .. }
            | ProtocolError::RoleMismatch { .. }
            | ProtocolError::ContactAtStart { .. } => AbortCode::HandshakeFailed,
            ProtocolError::CountOverCapacity { .. }
            | ProtocolError::NonFinite { .. }
            | ProtocolError::OutOfRange { .. }
            | ProtocolError::BadMagic { .. }
            | ProtocolError::UnknownKind { .. }
            | ProtocolError::SequenceGap { .. }
            | ProtocolError::Unexpected { .. } => AbortCode::InvalidMessage,
            _ => AbortCode::Other,
        }
    }
}
