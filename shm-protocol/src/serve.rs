//! The solver-side server loop: makes any local [`TrackSide`] / [`VehicleSide`] speak the
//! protocol over any [`Transport`], for the remote proxies of [`crate::RemoteTrack`] /
//! [`crate::RemoteVehicle`]. The two-stage handshake (Init, then Run) and one reply per
//! request.

use crate::error::ProtocolError;
use crate::msg::{Message, MessageKind};
use crate::proxy::control;
use crate::transport::Transport;
use coupling::{
    AbortCode, Participant, Role, TrackSide, VehicleSide, WindowCtx, MAX_CONTACT_POINTS,
};
use std::time::{Duration, Instant};

/// Test hooks of the server loop (fault injection for the reliability tests).
#[derive(Clone, Debug, Default)]
pub struct ServeOptions {
    /// Announce this protocol version instead of the real one.
    pub version_override: Option<u32>,
    /// At this window, send a reply whose count is forged to exceed the capacity.
    pub forge_count_at: Option<u64>,
    /// Deadline for the driver's next command [s] (default 60 s).
    pub idle_deadline: Option<Duration>,
}

enum Local<'a> {
    Track(&'a mut dyn TrackSide),
    Vehicle(&'a mut dyn VehicleSide),
}

impl Local<'_> {
    /// The role-independent part of the side.
    fn common(&mut self) -> &mut dyn Participant {
        match self {
            Local::Track(s) => *s,
            Local::Vehicle(s) => *s,
        }
    }
}

/// Serve a local track side over a transport until the driver says Finish (Ok) or Abort
/// (Err [`ProtocolError::PeerAborted`]), or an error occurs (then an Abort is sent to the
/// driver with the reason).
pub fn serve_track<T: Transport>(
    t: &mut T,
    side: &mut dyn TrackSide,
    opts: &ServeOptions,
) -> Result<(), ProtocolError> {
    serve(t, Local::Track(side), opts)
}

/// Serve a local vehicle side (or replayer) over a transport; see [`serve_track`].
pub fn serve_vehicle<T: Transport>(
    t: &mut T,
    side: &mut dyn VehicleSide,
    opts: &ServeOptions,
) -> Result<(), ProtocolError> {
    serve(t, Local::Vehicle(side), opts)
}

fn serve<T: Transport>(
    t: &mut T,
    mut side: Local<'_>,
    opts: &ServeOptions,
) -> Result<(), ProtocolError> {
    let mut out = Message::boxed();
    let mut inp = Message::boxed();
    let e = match serve_inner(t, &mut side, opts, &mut out, &mut inp) {
        Ok(()) => return Ok(()),
        Err(e) => e,
    };
    let role = out.role().unwrap_or(Role::Track);
    if !matches!(e, ProtocolError::PeerAborted { .. }) {
        side.common().abort(e.abort_code(), &e.to_string());
        out.begin(
            MessageKind::Abort,
            role,
            inp.header.window,
            inp.header.iteration,
        );
        out.header.code = e.abort_code() as u32;
        out.set_text(&e.to_string());
        let _ = t.send(&out);
    }
    Err(e)
}

fn serve_inner<T: Transport>(
    t: &mut T,
    side: &mut Local<'_>,
    opts: &ServeOptions,
    out: &mut Message,
    inp: &mut Message,
) -> Result<(), ProtocolError> {
    let idle = opts.idle_deadline.unwrap_or(Duration::from_secs(60));
    let peer = t.peer().to_string();
    let (role, info) = side.common().announce()?;
    out.begin(MessageKind::Init, role, 0, 0);
    out.init = info;
    let mut init_loads = Vec::with_capacity(MAX_CONTACT_POINTS);
    if let Local::Vehicle(s) = &mut *side {
        s.initial_loads(&mut init_loads)?;
        out.set_loads(&init_loads, "vehicle")?;
    }
    if let Some(v) = opts.version_override {
        out.header.version = v;
    }
    t.send(out)?;
    let abort_of = |inp: &Message| ProtocolError::PeerAborted {
        peer: peer.clone(),
        window: inp.header.window,
        code: AbortCode::from_raw(inp.header.code),
        reason: inp.text(),
    };
    match t.recv(inp, idle, "init acknowledgement")? {
        MessageKind::InitAck => {
            if let Local::Track(s) = &mut *side {
                inp.loads_into(&mut init_loads);
                s.initial_loads(&init_loads)?;
            }
            side.common().accept(&inp.init)?
        }
        MessageKind::Abort => {
            let e = abort_of(inp);
            side.common()
                .abort(AbortCode::from_raw(inp.header.code), &inp.text());
            return Err(e);
        }
        other => {
            return Err(ProtocolError::Unexpected {
                from: peer.clone(),
                found: other,
                window: inp.header.window,
                iteration: inp.header.iteration,
                expected: "InitAck",
                expected_window: 0,
                expected_iteration: 0,
            })
        }
    }
    let dt = inp.init.time_step;
    let mut loads = Vec::with_capacity(MAX_CONTACT_POINTS);
    let mut kin = Vec::with_capacity(MAX_CONTACT_POINTS);
    let mut produced_loads = Vec::with_capacity(MAX_CONTACT_POINTS);
    let mut produced_kin = Vec::with_capacity(MAX_CONTACT_POINTS);
    loop {
        let kind = t.recv(inp, idle, "the next command")?;
        let (w, k) = (inp.header.window, inp.header.iteration);
        let ctx = WindowCtx::new(w, k, dt);
        let expected_control = control(&ctx) as u32;
        match (kind, &mut *side) {
            (MessageKind::Step, Local::Track(s)) => {
                check_control(inp, expected_control, &peer)?;
                inp.loads_into(&mut loads);
                let c = s.solve(&ctx, &loads, &mut produced_kin)?;
                out.begin(MessageKind::Kinematics, role, w, k);
                out.set_kinematics(&produced_kin, "track")?;
                out.header.compute_ns = (c * 1e9) as u64;
                forge(out, opts, w);
                t.send(out)?;
            }
            (MessageKind::Advance, Local::Vehicle(s)) => {
                check_control(inp, expected_control, &peer)?;
                inp.loads_into(&mut loads);
                inp.kinematics_into(&mut kin);
                let c = s.advance(&ctx, &loads, &kin, &mut produced_loads)?;
                out.begin(MessageKind::Loads, role, w, k);
                out.set_loads(&produced_loads, "vehicle")?;
                out.header.compute_ns = (c * 1e9) as u64;
                forge(out, opts, w);
                t.send(out)?;
            }
            (MessageKind::Converged, s) => s.common().converged(w)?,
            (MessageKind::Finish, s) => {
                let t0 = Instant::now();
                let h = s.common().finish()?;
                out.begin(MessageKind::Finished, role, 0, 0);
                out.set_headlines(&h);
                out.header.compute_ns = t0.elapsed().as_nanos() as u64;
                t.send(out)?;
                return Ok(());
            }
            (MessageKind::Abort, s) => {
                s.common()
                    .abort(AbortCode::from_raw(inp.header.code), &inp.text());
                return Err(abort_of(inp));
            }
            (other, _) => {
                return Err(ProtocolError::Unexpected {
                    from: peer.clone(),
                    found: other,
                    window: w,
                    iteration: k,
                    expected: "a command for this role",
                    expected_window: w,
                    expected_iteration: k,
                })
            }
        }
    }
}

fn check_control(inp: &Message, expected: u32, peer: &str) -> Result<(), ProtocolError> {
    if inp.header.code != expected {
        return Err(ProtocolError::OutOfRange {
            from: peer.into(),
            kind: inp.kind().unwrap_or(MessageKind::Step),
            index: 0,
            field: "control",
            value: inp.header.code.to_string(),
            expected: "Fresh (0) on iteration 0, Iterate (1) after",
        });
    }
    Ok(())
}

fn forge(out: &mut Message, opts: &ServeOptions, window: u64) {
    if opts.forge_count_at == Some(window) {
        out.header.count = (MAX_CONTACT_POINTS + 72) as u32;
    }
}
