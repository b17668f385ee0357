//! The one error enum of the coupling layer.

use crate::contract::AbortCode;
use std::path::PathBuf;

/// A boxed error from another layer (a solver's own error, a transport's error).
pub type BoxError = Box<dyn std::error::Error + Send + Sync + 'static>;

/// Everything that can go wrong in the coupling: the handshake, the window loop, a solver
/// inside a window, the configuration and the recording files. Each variant carries the facts
/// needed to diagnose it. Errors of the layers below (solvers, transports) are kept as their
/// typed `source`.
#[derive(Debug, thiserror::Error)]
pub enum CouplingError {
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
    /// A side handed the driver more contact points than one exchange holds.
    #[error("{what} message from {from}: count {count} exceeds capacity {capacity}")]
    OverCapacity {
        /// Which side.
        from: String,
        /// What was handed over, e.g. `Loads`.
        what: &'static str,
        /// The count found.
        count: usize,
        /// The capacity.
        capacity: usize,
    },
    /// A side handed the driver NaN or an infinite value.
    #[error("{what} message from {from}, window {window} iteration {iteration}: non-finite value in `{field}` of item {index}")]
    NonFinite {
        /// Which side.
        from: String,
        /// What was handed over, e.g. `Loads`.
        what: &'static str,
        /// Window number.
        window: u64,
        /// Iteration number.
        iteration: u32,
        /// Item index.
        index: usize,
        /// Field name.
        field: &'static str,
    },
    /// The track returned another number of rail kinematics than it was given loads.
    #[error("{side} failed at window {window} iteration {iteration}: returned {found} kinematics for {expected} loads")]
    CountMismatch {
        /// Which side.
        side: String,
        /// Window.
        window: u64,
        /// Iteration.
        iteration: u32,
        /// Kinematics returned.
        found: usize,
        /// Loads given.
        expected: usize,
    },
    /// A side received contact loads at t0 but does not start in static equilibrium.
    #[error("{side} failed at window 0 iteration 0: {why}")]
    UnexpectedInitialLoads {
        /// Which side.
        side: String,
        /// Why they cannot be used.
        why: &'static str,
    },
    /// A solver failed inside a window; `source` is the solver's own error.
    #[error("{side} failed at window {window} iteration {iteration}: {source}")]
    Solver {
        /// Which side.
        side: String,
        /// Window.
        window: u64,
        /// Iteration.
        iteration: u32,
        /// The solver's error.
        #[source]
        source: BoxError,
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
    /// A side could not write its outputs (`source` is the output layer's error, naming the
    /// file).
    #[error("{source}")]
    Output {
        /// The output error.
        #[source]
        source: BoxError,
    },
    /// The link to a remote side failed, or the peer stopped the run (`source` is the
    /// transport's error, e.g. `shm_protocol::ProtocolError`); `code` is what to tell the
    /// other participants.
    #[error("{source}")]
    Peer {
        /// The abort code that describes the failure.
        code: AbortCode,
        /// The transport's error.
        #[source]
        source: BoxError,
    },
}

impl CouplingError {
    /// The abort code that best describes this error, sent to peers when the run stops.
    pub fn abort_code(&self) -> AbortCode {
        match self {
            CouplingError::NotConverged { .. } => AbortCode::NotConverged,
            CouplingError::Diverged { .. } => AbortCode::Diverged,
            CouplingError::Solver { .. }
            | CouplingError::CountMismatch { .. }
            | CouplingError::UnexpectedInitialLoads { .. } => AbortCode::SolverFailure,
            CouplingError::Peer { code, .. } => *code,
            CouplingError::ModelHashMismatch { .. }
            | CouplingError::InitMismatch { .. }
            | CouplingError::ContactAtStart { .. } => AbortCode::HandshakeFailed,
            CouplingError::OverCapacity { .. } | CouplingError::NonFinite { .. } => {
                AbortCode::InvalidMessage
            }
            CouplingError::Config { .. }
            | CouplingError::Recording { .. }
            | CouplingError::Output { .. }
            | CouplingError::Io { .. } => AbortCode::Other,
        }
    }

    /// A solver's own error inside window `window`, iteration `iteration`.
    pub fn solver(
        side: &str,
        window: u64,
        iteration: u32,
        source: impl Into<BoxError>,
    ) -> CouplingError {
        CouplingError::Solver {
            side: side.into(),
            window,
            iteration,
            source: source.into(),
        }
    }

    /// An output error of a side.
    pub fn output(source: impl Into<BoxError>) -> CouplingError {
        CouplingError::Output {
            source: source.into(),
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: &std::path::Path) -> impl Fn(std::io::Error) -> CouplingError + '_ {
        move |source| CouplingError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
}
