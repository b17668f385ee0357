//! # shm-protocol: the railsim co-simulation protocol
//!
//! The vehicle (multibody, variable step) and the flexible track (FE, fixed step Δt) run as two
//! processes and exchange, per coupling window, the contact loads and the rail kinematics at
//! the contact points (thesis §3.4 and Annex B; DESIGN §5). This crate holds:
//!
//! * [`msg`]: the wire messages, `#[repr(C)]` + iceoryx2 `ZeroCopySend`, fixed capacity
//!   ([`MAX_CONTACT_POINTS`] = 128 ≥ 96 for a six-car trainset), [`PROTOCOL_VERSION`], and the
//!   validation of every received message;
//! * [`transport`]: the [`Transport`] trait and the in-process [`ChannelTransport`];
//! * [`ipc`]: the iceoryx2 [`IpcTransport`] (run-id service names, spin-then-block waits,
//!   deadlines, heartbeats, dead-node detection and cleanup, iceoryx2 signal handlers off);
//! * [`sides`]: the [`TrackSide`] / [`VehicleSide`] traits, the remote proxies and the
//!   solver-side serve loop; the two-stage handshake (Init, then Run);
//! * [`driver`]: the coupling driver (implicit with ε_d/ε_v, strict/warn, explicit, relaxation,
//!   Aitken, predictor) and its per-window coupling log;
//! * [`record`]: the converged contact-load recording (postcard);
//! * [`dummy`]: deterministic solver dummies and the force replayer;
//! * [`case`]: the `run`/`replay` case file; [`participant`]: the solver-process `main`.

pub mod case;
pub mod driver;
pub mod dummy;
pub mod error;
pub mod ipc;
pub mod msg;
pub mod participant;
pub mod record;
pub mod sides;
pub mod transport;

pub use driver::{run_coupled, CouplingConfig, DriverOutputs, DriverReport, WindowStats};
pub use error::ProtocolError;
pub use ipc::IpcTransport;
pub use msg::{Message, MessageKind, Role, MAX_CONTACT_POINTS, MAX_WHEELS, PROTOCOL_VERSION};
pub use sides::{RemoteTrack, RemoteVehicle, TrackSide, VehicleSide, WindowCtx};
pub use transport::{channel_pair, ChannelTransport, Transport};
