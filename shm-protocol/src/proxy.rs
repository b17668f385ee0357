//! The remote proxies: a [`TrackSide`] / [`VehicleSide`] in another process (or thread),
//! reached over a [`Transport`]. Every call of the coupling driver becomes one request and one
//! reply (`Step`→`Kinematics`, `Advance`→`Loads`), with deadlines; the peer runs
//! [`crate::serve_track`] / [`crate::serve_vehicle`].

use crate::error::ProtocolError;
use crate::msg::{Control, Message, MessageKind};
use crate::transport::Transport;
use coupling::{
    AbortCode, CommTimes, ContactLoad, CouplingError, Headlines, InitInfo, Participant,
    RailKinematics, Role, TrackSide, VehicleSide, WindowCtx,
};
use std::time::{Duration, Instant};

/// The control flag of a `Step`/`Advance` for window call `ctx`.
pub(crate) fn control(ctx: &WindowCtx) -> Control {
    if ctx.iteration == 0 {
        Control::Fresh
    } else {
        Control::Iterate
    }
}

/// Deadlines of a remote proxy.
#[derive(Clone, Copy, Debug)]
pub struct Deadlines {
    /// Stage 1: waiting for the solver's announcement (process start-up, model building).
    pub handshake: Duration,
    /// Stage 2: waiting for one reply (one window's compute).
    pub reply: Duration,
}

impl Default for Deadlines {
    fn default() -> Self {
        Deadlines {
            handshake: Duration::from_secs(60),
            reply: Duration::from_secs(30),
        }
    }
}

/// Shared machinery of the two proxies.
#[derive(Debug)]
struct Proxy<T: Transport> {
    t: T,
    name: String,
    out: Box<Message>,
    inp: Box<Message>,
    deadlines: Deadlines,
    times: CommTimes,
    done: bool,
}

impl<T: Transport> Proxy<T> {
    fn new(t: T, name: &str, deadlines: Deadlines) -> Self {
        Proxy {
            t,
            name: name.into(),
            out: Message::boxed(),
            inp: Message::boxed(),
            deadlines,
            times: CommTimes::default(),
            done: false,
        }
    }

    fn peer_abort(&self) -> ProtocolError {
        ProtocolError::PeerAborted {
            peer: self.name.clone(),
            window: self.inp.header.window,
            code: AbortCode::from_raw(self.inp.header.code),
            reason: self.inp.text(),
        }
    }

    fn announce(&mut self, expected: &[Role]) -> Result<(Role, InitInfo), ProtocolError> {
        let kind = self
            .t
            .recv(&mut self.inp, self.deadlines.handshake, "init announcement")?;
        match kind {
            MessageKind::Init => {}
            MessageKind::Abort => return Err(self.peer_abort()),
            other => {
                return Err(ProtocolError::Unexpected {
                    from: self.name.clone(),
                    found: other,
                    window: self.inp.header.window,
                    iteration: self.inp.header.iteration,
                    expected: "Init",
                    expected_window: 0,
                    expected_iteration: 0,
                })
            }
        }
        let role = self.inp.role().ok_or_else(|| ProtocolError::OutOfRange {
            from: self.name.clone(),
            kind,
            index: 0,
            field: "role",
            value: self.inp.header.role.to_string(),
            expected: "a known role",
        })?;
        if !expected.contains(&role) {
            return Err(ProtocolError::RoleMismatch {
                channel: self.name.clone(),
                expected: expected[0],
                found: role,
            });
        }
        Ok((role, self.inp.init))
    }

    fn accept(&mut self, run: &InitInfo, loads: &[ContactLoad]) -> Result<(), ProtocolError> {
        self.out.begin(MessageKind::InitAck, Role::Driver, 0, 0);
        self.out.init = *run;
        self.out.set_loads(loads, "driver")?;
        self.t.send(&self.out)
    }

    /// Send `self.out`, wait for a reply of `kind` for the same window and iteration.
    fn call(&mut self, kind: MessageKind, expect: &'static str) -> Result<f64, ProtocolError> {
        let t0 = Instant::now();
        let (w, k) = (self.out.header.window, self.out.header.iteration);
        self.t.send(&self.out)?;
        let t1 = Instant::now();
        let got = self.t.recv(&mut self.inp, self.deadlines.reply, expect)?;
        let t2 = Instant::now();
        if got == MessageKind::Abort {
            self.done = true;
            return Err(self.peer_abort());
        }
        if got != kind || self.inp.header.window != w || self.inp.header.iteration != k {
            return Err(ProtocolError::Unexpected {
                from: self.name.clone(),
                found: got,
                window: self.inp.header.window,
                iteration: self.inp.header.iteration,
                expected: expect,
                expected_window: w,
                expected_iteration: k,
            });
        }
        let compute = self.inp.header.compute_ns as f64 * 1e-9;
        self.times.exchange += (t1 - t0).as_secs_f64();
        self.times.wait += ((t2 - t1).as_secs_f64() - compute).max(0.0);
        Ok(compute)
    }

    fn oneway(&mut self, kind: MessageKind, window: u64) -> Result<(), ProtocolError> {
        self.out.begin(kind, Role::Driver, window, 0);
        self.t.send(&self.out)
    }

    fn finish(&mut self) -> Result<Headlines, ProtocolError> {
        self.out.begin(MessageKind::Finish, Role::Driver, 0, 0);
        self.call(MessageKind::Finished, "Finished")?;
        self.done = true;
        Ok(self.inp.headlines())
    }

    fn abort(&mut self, code: AbortCode, reason: &str) {
        if self.done {
            return;
        }
        self.out.begin(MessageKind::Abort, Role::Driver, 0, 0);
        self.out.header.code = code as u32;
        self.out.set_text(reason);
        let _ = self.t.send(&self.out);
        self.done = true;
    }

    fn check_count(&self, expected: usize, kind: MessageKind) -> Result<(), ProtocolError> {
        if self.inp.count() != expected {
            return Err(ProtocolError::OutOfRange {
                from: self.name.clone(),
                kind,
                index: 0,
                field: "count",
                value: self.inp.count().to_string(),
                expected: "one item per contact point sent",
            });
        }
        Ok(())
    }
}

/// A [`TrackSide`] in another process (or thread), reached over a transport.
#[derive(Debug)]
pub struct RemoteTrack<T: Transport> {
    p: Proxy<T>,
    init_loads: Vec<ContactLoad>,
}

impl<T: Transport> RemoteTrack<T> {
    /// Wrap a transport connected to a process running [`serve_track`].
    pub fn new(t: T, name: &str, deadlines: Deadlines) -> Self {
        RemoteTrack {
            p: Proxy::new(t, name, deadlines),
            init_loads: Vec::new(),
        }
    }

    /// The transport (e.g. to install a liveness hook).
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.p.t
    }
}

impl<T: Transport> Participant for RemoteTrack<T> {
    fn name(&self) -> &str {
        &self.p.name
    }
    fn announce(&mut self) -> Result<(Role, InitInfo), CouplingError> {
        Ok(self.p.announce(&[Role::Track])?)
    }
    fn accept(&mut self, run: &InitInfo) -> Result<(), CouplingError> {
        Ok(self.p.accept(run, &self.init_loads)?)
    }
    fn converged(&mut self, window: u64) -> Result<(), CouplingError> {
        Ok(self.p.oneway(MessageKind::Converged, window)?)
    }
    fn finish(&mut self) -> Result<Headlines, CouplingError> {
        Ok(self.p.finish()?)
    }
    fn abort(&mut self, code: AbortCode, reason: &str) {
        self.p.abort(code, reason)
    }
    fn take_comm_times(&mut self) -> CommTimes {
        std::mem::take(&mut self.p.times)
    }
}

impl<T: Transport> TrackSide for RemoteTrack<T> {
    fn initial_loads(&mut self, loads: &[ContactLoad]) -> Result<(), CouplingError> {
        self.init_loads.clear();
        self.init_loads.extend_from_slice(loads);
        Ok(())
    }
    fn solve(
        &mut self,
        ctx: &WindowCtx,
        loads: &[ContactLoad],
        out: &mut Vec<RailKinematics>,
    ) -> Result<f64, CouplingError> {
        Ok(self.solve_inner(ctx, loads, out)?)
    }
}

impl<T: Transport> RemoteTrack<T> {
    fn solve_inner(
        &mut self,
        ctx: &WindowCtx,
        loads: &[ContactLoad],
        out: &mut Vec<RailKinematics>,
    ) -> Result<f64, ProtocolError> {
        let t0 = Instant::now();
        self.p
            .out
            .begin(MessageKind::Step, Role::Driver, ctx.window, ctx.iteration);
        self.p.out.header.code = control(ctx) as u32;
        self.p.out.set_loads(loads, "driver")?;
        self.p.times.exchange += t0.elapsed().as_secs_f64();
        let c = self.p.call(MessageKind::Kinematics, "Kinematics")?;
        let t1 = Instant::now();
        self.p.check_count(loads.len(), MessageKind::Kinematics)?;
        self.p.inp.kinematics_into(out);
        self.p.times.exchange += t1.elapsed().as_secs_f64();
        Ok(c)
    }
}

/// A [`VehicleSide`] in another process (or thread), reached over a transport.
#[derive(Debug)]
pub struct RemoteVehicle<T: Transport> {
    p: Proxy<T>,
    init_loads: Vec<ContactLoad>,
}

impl<T: Transport> RemoteVehicle<T> {
    /// Wrap a transport connected to a process running [`serve_vehicle`].
    pub fn new(t: T, name: &str, deadlines: Deadlines) -> Self {
        RemoteVehicle {
            p: Proxy::new(t, name, deadlines),
            init_loads: Vec::new(),
        }
    }

    /// The transport (e.g. to install a liveness hook).
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.p.t
    }
}

impl<T: Transport> Participant for RemoteVehicle<T> {
    fn name(&self) -> &str {
        &self.p.name
    }
    fn announce(&mut self) -> Result<(Role, InitInfo), CouplingError> {
        let r = self.p.announce(&[Role::Vehicle, Role::Replayer])?;
        self.p.inp.loads_into(&mut self.init_loads);
        Ok(r)
    }
    fn accept(&mut self, run: &InitInfo) -> Result<(), CouplingError> {
        Ok(self.p.accept(run, &[])?)
    }
    fn converged(&mut self, window: u64) -> Result<(), CouplingError> {
        Ok(self.p.oneway(MessageKind::Converged, window)?)
    }
    fn finish(&mut self) -> Result<Headlines, CouplingError> {
        Ok(self.p.finish()?)
    }
    fn abort(&mut self, code: AbortCode, reason: &str) {
        self.p.abort(code, reason)
    }
    fn take_comm_times(&mut self) -> CommTimes {
        std::mem::take(&mut self.p.times)
    }
}

impl<T: Transport> VehicleSide for RemoteVehicle<T> {
    fn initial_loads(&mut self, out: &mut Vec<ContactLoad>) -> Result<(), CouplingError> {
        out.clear();
        out.extend_from_slice(&self.init_loads);
        Ok(())
    }
    fn advance(
        &mut self,
        ctx: &WindowCtx,
        points: &[ContactLoad],
        rails: &[RailKinematics],
        out: &mut Vec<ContactLoad>,
    ) -> Result<f64, CouplingError> {
        Ok(self.advance_inner(ctx, points, rails, out)?)
    }
}

impl<T: Transport> RemoteVehicle<T> {
    fn advance_inner(
        &mut self,
        ctx: &WindowCtx,
        points: &[ContactLoad],
        rails: &[RailKinematics],
        out: &mut Vec<ContactLoad>,
    ) -> Result<f64, ProtocolError> {
        let t0 = Instant::now();
        self.p.out.begin(
            MessageKind::Advance,
            Role::Driver,
            ctx.window,
            ctx.iteration,
        );
        self.p.out.header.code = control(ctx) as u32;
        self.p.out.set_kinematics(rails, "driver")?;
        self.p.out.set_loads(points, "driver")?;
        self.p.times.exchange += t0.elapsed().as_secs_f64();
        let c = self.p.call(MessageKind::Loads, "Loads")?;
        let t1 = Instant::now();
        self.p.inp.loads_into(out);
        self.p.times.exchange += t1.elapsed().as_secs_f64();
        Ok(c)
    }
}
