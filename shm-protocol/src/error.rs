//! The one error enum of the crate.

use crate::msg::MessageKind;
use coupling::{AbortCode, CouplingError, Role};
use std::path::PathBuf;

/// Everything that can go wrong in the messages and the transports, and the coupling errors of
/// a run driven over them. Each variant carries the facts needed to diagnose it.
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
    /// File I/O failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The error.
        #[source]
        source: std::io::Error,
    },
    /// The coupling failed (handshake, convergence, a solver, a recording).
    #[error(transparent)]
    Coupling(CouplingError),
}

impl From<CouplingError> for ProtocolError {
    /// A coupling error; a transport error that crossed the coupling layer (a proxy's
    /// [`CouplingError::Peer`]) comes back as itself.
    fn from(e: CouplingError) -> Self {
        match e {
            CouplingError::Peer { code, source } => match source.downcast::<ProtocolError>() {
                Ok(p) => *p,
                Err(source) => ProtocolError::Coupling(CouplingError::Peer { code, source }),
            },
            other => ProtocolError::Coupling(other),
        }
    }
}

impl From<ProtocolError> for CouplingError {
    /// A transport error as seen by the coupling layer: boxed as the `source` of
    /// [`CouplingError::Peer`] with its abort code; a coupling error unwrapped.
    fn from(e: ProtocolError) -> Self {
        match e {
            ProtocolError::Coupling(c) => c,
            other => CouplingError::Peer {
                code: other.abort_code(),
                source: Box::new(other),
            },
        }
    }
}

impl ProtocolError {
    /// The abort code that best describes this error, sent to peers when the run stops.
    pub fn abort_code(&self) -> AbortCode {
        match self {
            ProtocolError::PeerDead { .. } => AbortCode::PeerDied,
            ProtocolError::Deadline { .. } | ProtocolError::PeerHung { .. } => AbortCode::Deadline,
            ProtocolError::HostFailed { code, .. } => *code,
            ProtocolError::VersionMismatch { .. } | ProtocolError::RoleMismatch { .. } => {
                AbortCode::HandshakeFailed
            }
            ProtocolError::CountOverCapacity { .. }
            | ProtocolError::NonFinite { .. }
            | ProtocolError::OutOfRange { .. }
            | ProtocolError::BadMagic { .. }
            | ProtocolError::UnknownKind { .. }
            | ProtocolError::SequenceGap { .. }
            | ProtocolError::Unexpected { .. } => AbortCode::InvalidMessage,
            ProtocolError::Coupling(c) => c.abort_code(),
            ProtocolError::PeerAborted { .. }
            | ProtocolError::ChannelClosed { .. }
            | ProtocolError::Ipc { .. }
            | ProtocolError::Io { .. } => AbortCode::Other,
        }
    }
}
