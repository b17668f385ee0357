//! The iceoryx2 implementation of [`Transport`] (between processes, zero-copy shared memory).
//!
//! One channel between the driver and a solver uses, per direction, a publish-subscribe service
//! carrying [`Message`] and an event service to wake the receiver; plus a heartbeat service on
//! which the solver publishes a counter from a background thread. All service names carry the
//! run id: `railsim/<run id>/<channel>/<direction>/…`, so two runs on one machine never meet.
//!
//! Waiting: the receiver busy-polls its subscriber for an **adaptive spin budget**, then blocks
//! on the event listener in slices of at most `IpcOptions::slice` (10 ms). The budget is
//! `3 × s ×` a running mean of this endpoint's recent waits (exponential, weight 1/8, each
//! sample capped at the maximum), clamped to `[20 µs, IpcOptions::spin]` (default maximum
//! 2 ms): a peer whose compute takes a fraction of a millisecond per request is awaited by
//! spinning (the reply is seen at once, DESIGN §8) instead of by an OS wake-up, while a wait
//! longer than the budget falls back to blocking.
//!
//! The scale `s ∈ [1/256, 1]` protects a **loaded machine** (more runnable threads than cores,
//! where a spinner takes the core its peer needs and, in CFS, the spinning is charged against
//! both processes' share, DESIGN §8): `s` is divided by 4 when a gap of more than 500 µs
//! between two polls shows the spinning thread was preempted (the wait then blocks at once),
//! and halved when a full-scale budget was spun in vain; every other wait raises it by 5 %
//! (up to 1).
//!
//! Above that, an adaptive endpoint does not spin at all while the machine is oversubscribed
//! (more runnable tasks than cores plus 0.75, averaged over the last ~0.5 s of
//! `/proc/loadavg` samples): spinning only pays when the peer has a core of its own (timings
//! in `docs/performance.md`). The spin can be fixed per process with the environment variable
//! [`SPIN_ENV`]. The spin does not `sched_yield`: on a loaded machine yielding hands the core
//! to unrelated processes.
//!
//! Between blocking slices a wait checks the overall deadline, the peer's heartbeat age, an
//! optional liveness hook (the orchestrator checks its children's exit status there), and every
//! 100 ms the iceoryx2 node list for the
//! peer's node in state `NodeState::Dead` (DESIGN §8: a dead server's ports look connected
//! until someone runs dead-node cleanup). Dead nodes are cleaned up with
//! `try_cleanup_dead_nodes()` when detected, at connect time and on drop.
//!
//! iceoryx2's own SIGINT/SIGTERM handlers are disabled (`SignalHandlingMode::Disabled`): the
//! CLI handles signals.

use crate::error::ProtocolError;
use crate::msg::{Message, MessageKind};
use crate::transport::{accept, Transport};
use iceoryx2::node::NodeView;
use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// A check run periodically while waiting (e.g. "has my child process exited?").
pub type LivenessHook = Box<dyn FnMut() -> Result<(), ProtocolError>>;

/// Which end of a channel this endpoint is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum End {
    /// The coupling driver (orchestrator).
    Driver,
    /// The solver (track, vehicle or replayer process).
    Solver,
}

/// Is the machine oversubscribed? A running mean (weight 0.3 per sample, one sample per 100 ms
/// at most, taken by whichever wait asks) of the number of runnable tasks in `/proc/loadavg`
/// (its fourth field, `running/total`, an instantaneous count including the reading thread)
/// above the number of cores plus 0.75. Two solver processes alone on two cores count 2
/// (one computing, one waiting); another CPU-bound process makes it 3 (loaded after ~4
/// samples), while a brief wake-up of a heartbeat thread or of the supervisor in one sample
/// raises the mean only to 2.3. Without `/proc/loadavg`: never.
fn machine_loaded() -> bool {
    use std::sync::atomic::AtomicU64;
    use std::sync::OnceLock;
    static START: OnceLock<(Instant, f64)> = OnceLock::new();
    static LAST_MS: AtomicU64 = AtomicU64::new(0);
    static MEAN_MILLI: AtomicU64 = AtomicU64::new(0);
    let (start, cores) = *START.get_or_init(|| {
        let n = std::thread::available_parallelism().map_or(1, |n| n.get());
        (Instant::now(), n as f64)
    });
    let now_ms = start.elapsed().as_millis() as u64 + 1;
    let last = LAST_MS.load(Ordering::Relaxed);
    if last == 0 || now_ms >= last + 100 {
        LAST_MS.store(now_ms, Ordering::Relaxed);
        let running = std::fs::read_to_string("/proc/loadavg").ok().and_then(|t| {
            t.split_whitespace()
                .nth(3)?
                .split('/')
                .next()?
                .parse::<f64>()
                .ok()
        });
        if let Some(r) = running {
            let m = if last == 0 {
                r
            } else {
                0.7 * (MEAN_MILLI.load(Ordering::Relaxed) as f64 / 1000.0) + 0.3 * r
            };
            MEAN_MILLI.store((m * 1000.0) as u64, Ordering::Relaxed);
        }
    }
    MEAN_MILLI.load(Ordering::Relaxed) as f64 / 1000.0 > cores + 0.75
}

/// A gap between two polls of a spin longer than this means the thread was preempted by a
/// competitor for the core.
/// (500 µs: longer than a short wake-up of another thread, e.g. the supervisor's checks, which
/// costs only its own duration; a CPU-bound competitor takes whole timeslices of ms.)
const PREEMPTED_GAP: Duration = Duration::from_micros(500);

/// Tunables of an iceoryx2 endpoint.
#[derive(Clone, Debug)]
pub struct IpcOptions {
    /// Longest busy-poll before blocking on the event. Default 2 ms. With `adaptive_spin` the
    /// actual budget is `clamp(3 × mean recent wait, 20 µs, spin)` (module doc); without it,
    /// exactly `spin` (0 = block at once: the supervisor's status channel).
    pub spin: Duration,
    /// Adapt the spin budget to the recent waits (default true).
    pub adaptive_spin: bool,
    /// The peer is considered hung when no heartbeat arrived for this long (only once a first
    /// heartbeat was seen; only checked by the driver end). Default 1 s.
    pub heartbeat_timeout: Duration,
    /// Heartbeat period of the solver end. Default 100 ms.
    pub heartbeat_period: Duration,
    /// Longest blocking slice of a wait, between the checks of deadline, heartbeats, liveness
    /// hook and dead nodes. Default 10 ms (the supervisor uses 50 ms: fewer wake-ups on the
    /// cores of the solvers).
    pub slice: Duration,
}

/// Environment variable that fixes the spin of every endpoint of a process built with
/// [`IpcOptions::default`] to this many µs, without adaptation (e.g. `0` on a heavily loaded
/// machine: always block). Unset: the adaptive spin.
pub const SPIN_ENV: &str = "RAILSIM_IPC_SPIN_US";

impl Default for IpcOptions {
    fn default() -> Self {
        let fixed = std::env::var(SPIN_ENV)
            .ok()
            .and_then(|v| v.trim().parse::<u64>().ok());
        IpcOptions {
            spin: fixed.map_or(Duration::from_millis(2), Duration::from_micros),
            adaptive_spin: fixed.is_none(),
            heartbeat_timeout: Duration::from_secs(1),
            heartbeat_period: Duration::from_millis(100),
            slice: Duration::from_millis(10),
        }
    }
}

fn ipc_err(op: &'static str) -> impl Fn(&dyn std::fmt::Debug) -> ProtocolError {
    move |e| ProtocolError::Ipc {
        op,
        detail: format!("{e:?}"),
    }
}

fn service_name(s: &str) -> Result<ServiceName, ProtocolError> {
    ServiceName::new(s).map_err(|e| ipc_err("service name")(&e))
}

fn node_name(s: &str) -> Result<NodeName, ProtocolError> {
    NodeName::new(s).map_err(|e| ipc_err("node name")(&e))
}

/// Node name of a channel end: `railsim-<run>-<channel>-<end>`.
pub fn node_name_of(run_id: &str, channel: &str, end: End) -> String {
    let e = match end {
        End::Driver => "driver",
        End::Solver => "solver",
    };
    format!("railsim-{run_id}-{channel}-{e}")
}

/// Base service name of a channel: `railsim/<run>/<channel>`.
pub fn service_base(run_id: &str, channel: &str) -> String {
    format!("railsim/{run_id}/{channel}")
}

fn quiet() {
    static QUIET: std::sync::Once = std::sync::Once::new();
    QUIET.call_once(|| set_log_level(LogLevel::Error));
}

/// Create a node with iceoryx2's signal handlers disabled (and its log limited to errors:
/// its default-config notice is noise on the CLI's stderr).
fn create_node(name: &str) -> Result<Node<ipc::Service>, ProtocolError> {
    quiet();
    NodeBuilder::new()
        .name(&node_name(name)?)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<ipc::Service>()
        .map_err(|e| ipc_err("create node")(&e))
}

/// Remove the stale resources of every dead iceoryx2 node on this machine. Returns the number
/// of nodes cleaned up.
pub fn cleanup_dead_nodes() -> u64 {
    match create_node("railsim-cleanup") {
        Ok(n) => n.try_cleanup_dead_nodes().cleanups,
        Err(_) => 0,
    }
}

/// Does any iceoryx2 publish-subscribe service of this run's channel still exist?
pub fn channel_exists(run_id: &str, channel: &str) -> Result<bool, ProtocolError> {
    quiet();
    let base = service_base(run_id, channel);
    for dir in ["down", "up"] {
        let name = service_name(&format!("{base}/{dir}/msg"))?;
        let exists = ipc::Service::does_exist(
            &name,
            Config::global_config(),
            MessagingPattern::PublishSubscribe,
        )
        .map_err(|e| ipc_err("does_exist")(&e))?;
        if exists {
            return Ok(true);
        }
    }
    Ok(false)
}

/// State of the peer's node in the iceoryx2 node list.
fn peer_node_dead(peer_node: &str) -> bool {
    let mut dead = false;
    let _ = Node::<ipc::Service>::list(Config::global_config(), |state| {
        if let NodeState::Dead(view) = &state {
            if let Some(d) = view.details() {
                if d.name().as_str() == peer_node {
                    dead = true;
                    return CallbackProgression::Stop;
                }
            }
        }
        CallbackProgression::Continue
    });
    dead
}

/// One end of an iceoryx2 channel.
pub struct IpcTransport {
    peer: String,
    peer_node: String,
    node: Node<ipc::Service>,
    out_svc:
        iceoryx2::service::port_factory::publish_subscribe::PortFactory<ipc::Service, Message, ()>,
    publisher: Publisher<ipc::Service, Message, ()>,
    subscriber: Subscriber<ipc::Service, Message, ()>,
    notifier: Notifier<ipc::Service>,
    listener: Listener<ipc::Service>,
    heartbeat_in: Option<Subscriber<ipc::Service, u64, ()>>,
    heartbeat_thread: Option<(Arc<AtomicBool>, std::thread::JoinHandle<()>)>,
    last_heartbeat: Option<Instant>,
    liveness: Option<LivenessHook>,
    opts: IpcOptions,
    /// Running mean of the recent waits [s] (adaptive spin).
    mean_wait: f64,
    /// Spin scale `s` (module doc).
    spin_scale: f64,
    seq_out: u64,
    seq_in: u64,
}

impl std::fmt::Debug for IpcTransport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("IpcTransport")
            .field("peer", &self.peer)
            .field("peer_node", &self.peer_node)
            .field("seq_out", &self.seq_out)
            .field("seq_in", &self.seq_in)
            .finish()
    }
}

impl IpcTransport {
    /// Open (or create) the services of channel `channel` of run `run_id`, as `end`. The peer
    /// is named `peer` in diagnostics. The solver end starts a heartbeat thread.
    pub fn open(
        run_id: &str,
        channel: &str,
        end: End,
        peer: &str,
        opts: IpcOptions,
    ) -> Result<Self, ProtocolError> {
        let node = create_node(&node_name_of(run_id, channel, end))?;
        node.try_cleanup_dead_nodes();
        let base = service_base(run_id, channel);
        let (out_dir, in_dir) = match end {
            End::Driver => ("down", "up"),
            End::Solver => ("up", "down"),
        };
        let pubsub = |dir: &str| -> Result<_, ProtocolError> {
            node.service_builder(&service_name(&format!("{base}/{dir}/msg"))?)
                .publish_subscribe::<Message>()
                .max_publishers(1)
                .max_subscribers(1)
                .history_size(0)
                .subscriber_max_buffer_size(8)
                .open_or_create()
                .map_err(|e| ipc_err("open publish-subscribe service")(&e))
        };
        let event = |dir: &str| -> Result<_, ProtocolError> {
            node.service_builder(&service_name(&format!("{base}/{dir}/event"))?)
                .event()
                .open_or_create()
                .map_err(|e| ipc_err("open event service")(&e))
        };
        let out_svc = pubsub(out_dir)?;
        let in_svc = pubsub(in_dir)?;
        let out_ev = event(out_dir)?;
        let in_ev = event(in_dir)?;
        let publisher = out_svc
            .publisher_builder()
            .max_loaned_samples(2)
            .create()
            .map_err(|e| ipc_err("create publisher")(&e))?;
        let subscriber = in_svc
            .subscriber_builder()
            .buffer_size(8)
            .create()
            .map_err(|e| ipc_err("create subscriber")(&e))?;
        let notifier = out_ev
            .notifier_builder()
            .create()
            .map_err(|e| ipc_err("create notifier")(&e))?;
        let listener = in_ev
            .listener_builder()
            .create()
            .map_err(|e| ipc_err("create listener")(&e))?;
        let hb_name = format!("{base}/heartbeat");
        let (heartbeat_in, heartbeat_thread) = match end {
            End::Driver => {
                let svc = node
                    .service_builder(&service_name(&hb_name)?)
                    .publish_subscribe::<u64>()
                    .history_size(0)
                    .subscriber_max_buffer_size(4)
                    .open_or_create()
                    .map_err(|e| ipc_err("open heartbeat service")(&e))?;
                let sub = svc
                    .subscriber_builder()
                    .buffer_size(4)
                    .create()
                    .map_err(|e| ipc_err("create heartbeat subscriber")(&e))?;
                (Some(sub), None)
            }
            End::Solver => {
                let stop = Arc::new(AtomicBool::new(false));
                let stop2 = stop.clone();
                let name = format!("{}-hb", node_name_of(run_id, channel, end));
                let period = opts.heartbeat_period;
                let (ready_tx, ready_rx) = std::sync::mpsc::channel();
                let h = std::thread::spawn(move || {
                    heartbeat_loop(&name, &hb_name, period, &stop2, ready_tx)
                });
                match ready_rx.recv_timeout(Duration::from_secs(5)) {
                    Ok(Ok(())) => {}
                    Ok(Err(e)) => return Err(e),
                    Err(_) => {
                        return Err(ProtocolError::Ipc {
                            op: "start heartbeat",
                            detail: "heartbeat thread did not start within 5 s".into(),
                        })
                    }
                }
                (None, Some((stop, h)))
            }
        };
        let peer_end = match end {
            End::Driver => End::Solver,
            End::Solver => End::Driver,
        };
        Ok(IpcTransport {
            peer: peer.into(),
            peer_node: node_name_of(run_id, channel, peer_end),
            node,
            out_svc,
            publisher,
            subscriber,
            notifier,
            listener,
            heartbeat_in,
            heartbeat_thread,
            last_heartbeat: None,
            liveness: None,
            opts,
            mean_wait: 0.0,
            spin_scale: 1.0,
            seq_out: 0,
            seq_in: 0,
        })
    }

    /// Install a check run every ≤10 ms while waiting (e.g. the child's exit status).
    pub fn set_liveness(&mut self, hook: LivenessHook) {
        self.liveness = Some(hook);
    }

    /// Remove the stale resources of dead nodes now (returns how many were cleaned).
    pub fn cleanup_dead_nodes(&self) -> u64 {
        self.node.try_cleanup_dead_nodes().cleanups
    }

    /// Receive a message if one is waiting, without blocking (checked like [`Transport::recv`]).
    pub fn poll(&mut self, out: &mut Message) -> Result<Option<MessageKind>, ProtocolError> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => {
                out.copy_used_from(sample.payload());
                drop(sample);
                self.drain_heartbeats();
                accept(out, &self.peer, &mut self.seq_in).map(Some)
            }
            Ok(None) => Ok(None),
            Err(e) => Err(ipc_err("receive")(&e)),
        }
    }

    /// Rename the peer (diagnostics), e.g. once its process id is known.
    pub fn set_peer(&mut self, name: &str) {
        self.peer = name.into();
    }

    /// Wait until the peer's subscriber is connected to our outgoing service, so that a first
    /// message is not lost (the services keep no history). Checks the liveness hook every
    /// millisecond.
    pub fn wait_for_peer(
        &mut self,
        timeout: Duration,
        waiting_for: &str,
    ) -> Result<(), ProtocolError> {
        let start = Instant::now();
        loop {
            if self.out_svc.dynamic_config().number_of_subscribers() > 0 {
                return Ok(());
            }
            if start.elapsed() > timeout {
                return Err(ProtocolError::Deadline {
                    peer: self.peer.clone(),
                    waiting_for: waiting_for.into(),
                    seconds: timeout.as_secs_f64(),
                });
            }
            if let Some(h) = self.liveness.as_mut() {
                h()?;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
    }

    /// The running mean of the recent waits and the spin scale `s` (module doc).
    pub fn spin_state(&self) -> (Duration, f64) {
        (Duration::from_secs_f64(self.mean_wait), self.spin_scale)
    }

    /// The current spin budget (module doc).
    pub fn spin_budget(&self) -> Duration {
        if !self.opts.adaptive_spin {
            return self.opts.spin;
        }
        let max = self.opts.spin.as_secs_f64();
        Duration::from_secs_f64(
            (3.0 * self.spin_scale * self.mean_wait).clamp(20e-6_f64.min(max), max),
        )
    }

    fn note_wait(&mut self, waited: Duration) {
        let w = waited.as_secs_f64().min(self.opts.spin.as_secs_f64());
        self.mean_wait += (w - self.mean_wait) / 8.0;
    }

    fn drain_heartbeats(&mut self) {
        if let Some(hb) = &self.heartbeat_in {
            while let Ok(Some(_)) = hb.receive() {
                self.last_heartbeat = Some(Instant::now());
            }
        }
    }
}

fn heartbeat_loop(
    node: &str,
    service: &str,
    period: Duration,
    stop: &AtomicBool,
    ready: std::sync::mpsc::Sender<Result<(), ProtocolError>>,
) {
    let setup = || -> Result<_, ProtocolError> {
        let node = create_node(node)?;
        let svc = node
            .service_builder(&service_name(service)?)
            .publish_subscribe::<u64>()
            .history_size(0)
            .subscriber_max_buffer_size(4)
            .open_or_create()
            .map_err(|e| ipc_err("open heartbeat service")(&e))?;
        let p = svc
            .publisher_builder()
            .create()
            .map_err(|e| ipc_err("create heartbeat publisher")(&e))?;
        Ok((node, svc, p))
    };
    let (_node, _svc, publisher) = match setup() {
        Ok(v) => {
            let _ = ready.send(Ok(()));
            v
        }
        Err(e) => {
            let _ = ready.send(Err(e));
            return;
        }
    };
    let mut n = 0u64;
    while !stop.load(Ordering::Relaxed) {
        let _ = publisher.send_copy(n);
        n += 1;
        std::thread::sleep(period);
    }
}

impl Drop for IpcTransport {
    fn drop(&mut self) {
        if let Some((stop, h)) = self.heartbeat_thread.take() {
            stop.store(true, Ordering::Relaxed);
            let _ = h.join();
        }
        self.node.try_cleanup_dead_nodes();
    }
}

impl Transport for IpcTransport {
    fn peer(&self) -> &str {
        &self.peer
    }

    fn send(&mut self, msg: &Message) -> Result<(), ProtocolError> {
        let sample = self
            .publisher
            .loan_uninit()
            .map_err(|e| ipc_err("loan sample")(&e))?;
        // One copy of the message into shared memory, then the sequence number in place.
        let mut sample = sample.write_payload(*msg);
        sample.payload_mut().header.seq = self.seq_out;
        sample.send().map_err(|e| ipc_err("send sample")(&e))?;
        self.notifier.notify().map_err(|e| ipc_err("notify")(&e))?;
        self.seq_out += 1;
        Ok(())
    }

    fn recv(
        &mut self,
        out: &mut Message,
        timeout: Duration,
        waiting_for: &str,
    ) -> Result<MessageKind, ProtocolError> {
        let start = Instant::now();
        let mut last_node_check = start;
        // On an oversubscribed machine, block at once (module doc).
        let mut budget = if self.opts.adaptive_spin && machine_loaded() {
            Duration::ZERO
        } else {
            self.spin_budget()
        };
        let full = self.spin_scale >= 1.0;
        let mut last_poll = start;
        let mut backed_off = false;
        loop {
            match self.subscriber.receive() {
                Ok(Some(sample)) => {
                    out.copy_used_from(sample.payload());
                    drop(sample);
                    if !backed_off {
                        self.spin_scale = (1.05 * self.spin_scale).min(1.0);
                    }
                    self.note_wait(start.elapsed());
                    self.drain_heartbeats();
                    return accept(out, &self.peer, &mut self.seq_in);
                }
                Ok(None) => {}
                Err(e) => return Err(ipc_err("receive")(&e)),
            }
            let now = Instant::now();
            let elapsed = now - start;
            if elapsed < budget {
                if now - last_poll > PREEMPTED_GAP {
                    // Preempted while spinning: the machine is oversubscribed; block now.
                    self.spin_scale = (0.25 * self.spin_scale).max(1.0 / 256.0);
                    budget = Duration::ZERO;
                    backed_off = true;
                } else {
                    last_poll = now;
                    std::hint::spin_loop();
                    continue;
                }
            } else if full && !backed_off && budget > Duration::ZERO {
                // The full budget was spun in vain (the peer was slow, or starved of a core
                // by this spin): halve the scale.
                self.spin_scale *= 0.5;
                backed_off = true;
            }
            if elapsed > timeout {
                return Err(ProtocolError::Deadline {
                    peer: self.peer.clone(),
                    waiting_for: waiting_for.into(),
                    seconds: timeout.as_secs_f64(),
                });
            }
            self.drain_heartbeats();
            if let Some(t) = self.last_heartbeat {
                let age = now - t;
                if self.heartbeat_in.is_some() && age > self.opts.heartbeat_timeout {
                    return Err(ProtocolError::PeerHung {
                        peer: self.peer.clone(),
                        seconds: age.as_secs_f64(),
                        waiting_for: waiting_for.into(),
                    });
                }
            }
            if let Some(h) = self.liveness.as_mut() {
                h()?;
            }
            if now - last_node_check > Duration::from_millis(100) {
                last_node_check = now;
                if peer_node_dead(&self.peer_node) {
                    self.node.try_cleanup_dead_nodes();
                    return Err(ProtocolError::PeerDead {
                        peer: self.peer.clone(),
                        detail: format!("iceoryx2 node `{}` is dead", self.peer_node),
                        waiting_for: waiting_for.into(),
                    });
                }
            }
            let slice = (timeout - elapsed).min(self.opts.slice);
            self.listener
                .timed_wait(|_| {}, slice)
                .map_err(|e| ipc_err("event wait")(&e))?;
        }
    }
}
