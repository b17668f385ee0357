//! # shm-protocol: the railsim co-simulation messages and transports
//!
//! The coupling contract (exchanged types, participant traits, driver) is the `coupling`
//! crate; this crate carries it between processes (thesis §3.4 and Annex B; DESIGN §5):
//!
//! * the wire [`Message`]: `#[repr(C)]` + iceoryx2 `ZeroCopySend`, embedding the coupling
//!   types, fixed capacity ([`coupling::MAX_CONTACT_POINTS`] = 128 ≥ 96 for a six-car
//!   trainset), and the validation of every received message ([`Message::check`]);
//! * the [`Transport`] trait and the in-process [`ChannelTransport`];
//! * the iceoryx2 [`IpcTransport`] (run-id service names, spin-then-block waits, deadlines,
//!   heartbeats, dead-node detection and cleanup, iceoryx2 signal handlers off);
//! * the remote proxies [`RemoteTrack`] / [`RemoteVehicle`] and the solver-side serve loop
//!   ([`serve_track`] / [`serve_vehicle`]); the two-stage handshake (Init, then Run).
//!
//! Apart from the orchestrator's binaries, this is the only crate that depends on iceoryx2.

mod error;
mod ipc;
mod msg;
mod proxy;
mod serve;
mod transport;

pub use error::ProtocolError;
pub use ipc::{
    channel_exists, cleanup_dead_nodes, node_name_of, service_base, End, IpcOptions, IpcTransport,
    LivenessHook, SPIN_ENV,
};
pub use msg::{Control, Header, Message, MessageKind, MAGIC, TEXT_CAPACITY};
pub use proxy::{Deadlines, RemoteTrack, RemoteVehicle};
pub use serve::{serve_track, serve_vehicle, ServeOptions};
pub use transport::{channel_pair, ChannelTransport, Transport};
