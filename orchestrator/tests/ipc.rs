//! The iceoryx2 transport between threads of one process (each with its own nodes): the same
//! code path as between processes. Cross-process tests (SIGKILL, SIGSTOP) live in the
//! orchestrator crate.

use coupling::*;
use orchestrator::{DummyTrack, DummyTrackParams, DummyVehicle, DummyVehicleParams};
use shm_protocol::*;
use std::time::{Duration, Instant};

fn run_id(tag: &str) -> String {
    let n = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .subsec_nanos();
    format!("t{}-{tag}-{n:x}", std::process::id())
}

fn dl() -> Deadlines {
    Deadlines {
        handshake: Duration::from_secs(5),
        reply: Duration::from_secs(5),
    }
}

fn nop(_: &WindowStats) {}

/// Options for the three-endpoints-in-one-process tests (driver, track and vehicle threads on
/// two cores): a short fixed spin. The adaptive spin is made for two processes on two cores;
/// three spinning threads on two cores oversubscribe them (DESIGN §8), which the adaptive
/// back-off survives but slowly (≈ 10 s here instead of 0.4 s).
fn three() -> IpcOptions {
    IpcOptions {
        spin: Duration::from_micros(50),
        adaptive_spin: false,
        ..IpcOptions::default()
    }
}

type Solver = std::thread::JoinHandle<Result<(), ProtocolError>>;

/// Start both dummy solvers in threads serving over iceoryx2; returns their join handles.
fn spawn_solvers(
    id: &str,
    cfg: &CouplingConfig,
    out: Option<std::path::PathBuf>,
    track_opts: ServeOptions,
    vehicle_opts: ServeOptions,
) -> (Solver, Solver) {
    let (id1, c1, o1) = (id.to_string(), cfg.clone(), out.clone());
    let th = std::thread::spawn(move || {
        let mut t = IpcTransport::open(&id1, "track", End::Solver, "driver", three())?;
        let mut s = DummyTrack::new(
            DummyTrackParams::default(),
            c1.time_step,
            c1.windows,
            o1.as_deref(),
        );
        serve_track(&mut t, &mut s, &track_opts)
    });
    let (id2, c2, o2) = (id.to_string(), cfg.clone(), out);
    let vh = std::thread::spawn(move || {
        let mut t = IpcTransport::open(&id2, "vehicle", End::Solver, "driver", three())?;
        let mut s = DummyVehicle::new(
            DummyVehicleParams::default(),
            c2.time_step,
            c2.windows,
            o2.as_deref(),
        );
        serve_vehicle(&mut t, &mut s, &vehicle_opts)
    });
    (th, vh)
}

fn driver_ends(id: &str) -> (RemoteTrack<IpcTransport>, RemoteVehicle<IpcTransport>) {
    let t = IpcTransport::open(id, "track", End::Driver, "track", three()).unwrap();
    let v = IpcTransport::open(id, "vehicle", End::Driver, "vehicle", three()).unwrap();
    (
        RemoteTrack::new(t, "track", dl()),
        RemoteVehicle::new(v, "vehicle", dl()),
    )
}

#[test]
fn ipc_run_is_bit_identical_to_the_direct_run_and_leaves_no_services() {
    let cfg = CouplingConfig::new(1e-4, 200);
    let d1 = tempfile::tempdir().unwrap();
    let d2 = tempfile::tempdir().unwrap();
    let outs = |d: &std::path::Path| DriverOutputs {
        coupling_log: None,
        recording: Some(d.join("recording.rsrec")),
    };
    {
        let mut t = DummyTrack::new(
            DummyTrackParams::default(),
            cfg.time_step,
            cfg.windows,
            Some(d1.path()),
        );
        let mut v = DummyVehicle::new(
            DummyVehicleParams::default(),
            cfg.time_step,
            cfg.windows,
            Some(d1.path()),
        );
        run_coupled(&cfg, &mut t, &mut v, &outs(d1.path()), &mut nop).unwrap();
    }
    let id = run_id("bit");
    {
        let (mut rt, mut rv) = driver_ends(&id);
        let (th, vh) = spawn_solvers(
            &id,
            &cfg,
            Some(d2.path().into()),
            ServeOptions::default(),
            ServeOptions::default(),
        );
        run_coupled(&cfg, &mut rt, &mut rv, &outs(d2.path()), &mut nop).unwrap();
        th.join().unwrap().unwrap();
        vh.join().unwrap().unwrap();
    }
    for f in ["track.csv", "vehicle.csv", "recording.rsrec"] {
        let a = std::fs::read(d1.path().join(f)).unwrap();
        let b = std::fs::read(d2.path().join(f)).unwrap();
        assert!(a == b, "{f} differs");
    }
    assert!(!channel_exists(&id, "track").unwrap());
    assert!(!channel_exists(&id, "vehicle").unwrap());
}

#[test]
fn version_mismatch_over_ipc_is_a_clear_error() {
    let cfg = CouplingConfig::new(1e-4, 10);
    let id = run_id("ver");
    let (mut rt, mut rv) = driver_ends(&id);
    let bad = ServeOptions {
        version_override: Some(99),
        idle_deadline: Some(Duration::from_secs(3)),
        ..ServeOptions::default()
    };
    let ok = ServeOptions {
        idle_deadline: Some(Duration::from_secs(3)),
        ..ServeOptions::default()
    };
    let (th, vh) = spawn_solvers(&id, &cfg, None, bad, ok);
    let e = ProtocolError::from(
        run_coupled(&cfg, &mut rt, &mut rv, &DriverOutputs::default(), &mut nop).unwrap_err(),
    );
    assert!(
        matches!(e, ProtocolError::VersionMismatch { found: 99, .. }),
        "{e}"
    );
    drop((rt, rv));
    // Both solvers end (the vehicle gets the Abort, the track's deadline or Abort).
    let _ = th.join().unwrap();
    let _ = vh.join().unwrap();
}

#[test]
fn over_capacity_count_over_ipc_is_rejected() {
    let cfg = CouplingConfig::new(1e-4, 10);
    let id = run_id("cap");
    let (mut rt, mut rv) = driver_ends(&id);
    let forge = ServeOptions {
        forge_count_at: Some(4),
        idle_deadline: Some(Duration::from_secs(3)),
        ..ServeOptions::default()
    };
    let ok = ServeOptions {
        idle_deadline: Some(Duration::from_secs(3)),
        ..ServeOptions::default()
    };
    let (th, vh) = spawn_solvers(&id, &cfg, None, ok, forge);
    let e = ProtocolError::from(
        run_coupled(&cfg, &mut rt, &mut rv, &DriverOutputs::default(), &mut nop).unwrap_err(),
    );
    assert!(
        matches!(
            e,
            ProtocolError::CountOverCapacity {
                count: 200,
                capacity: 128,
                ..
            }
        ),
        "{e}"
    );
    drop((rt, rv));
    let _ = th.join().unwrap();
    let _ = vh.join().unwrap();
}

#[test]
fn a_silent_peer_gives_a_deadline_error_not_a_hang() {
    let id = run_id("dl");
    let mut t =
        IpcTransport::open(&id, "track", End::Driver, "track", IpcOptions::default()).unwrap();
    // The solver end exists (so nothing is dead) but never sends anything.
    let _silent =
        IpcTransport::open(&id, "track", End::Solver, "driver", IpcOptions::default()).unwrap();
    let mut m = Message::boxed();
    let t0 = Instant::now();
    let e = t
        .recv(&mut m, Duration::from_millis(300), "init announcement")
        .unwrap_err();
    let el = t0.elapsed();
    assert!(matches!(e, ProtocolError::Deadline { .. }), "{e}");
    assert!(
        el >= Duration::from_millis(300) && el < Duration::from_secs(2),
        "{el:?}"
    );
}

/// Echo every message back after busy-computing for `delay` (a peer with a fixed compute).
fn echo(id: String, delay: Duration, n: usize) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        let mut t =
            IpcTransport::open(&id, "echo", End::Solver, "driver", IpcOptions::default()).unwrap();
        t.wait_for_peer(Duration::from_secs(5), "driver").unwrap();
        let mut m = Message::boxed();
        for _ in 0..n {
            t.recv(&mut m, Duration::from_secs(5), "ping").unwrap();
            let t0 = Instant::now();
            while t0.elapsed() < delay {
                std::hint::spin_loop();
            }
            t.send(&m).unwrap();
        }
    })
}

#[test]
fn the_spin_budget_adapts_to_the_peers_compute_and_stays_capped() {
    let mut budgets = Vec::new();
    for (tag, delay) in [("fast", Duration::ZERO), ("slow", Duration::from_millis(1))] {
        let id = run_id(tag);
        let mut d =
            IpcTransport::open(&id, "echo", End::Driver, "echo", IpcOptions::default()).unwrap();
        let n = 60;
        let h = echo(id.clone(), delay, n);
        d.wait_for_peer(Duration::from_secs(5), "echo").unwrap();
        let mut m = Message::boxed();
        for w in 0..n as u64 {
            m.begin(MessageKind::Converged, Role::Driver, w, 0);
            d.send(&m).unwrap();
            d.recv(&mut m, Duration::from_secs(5), "echo").unwrap();
            assert_eq!(m.header.window, w);
        }
        h.join().unwrap();
        budgets.push((d.spin_state(), d.spin_budget()));
    }
    // Budget = clamp(3 · s · mean wait, 20 µs, 5 ms). Every wait on the 1 ms peer lasts at
    // least its compute, so its mean wait is ≥ 1 ms less the EMA's start-up residue
    // ((7/8)^60 ≈ 3e-4). The scale s (preemption back-off) depends on the machine's load, so
    // only its range is checked.
    let cap = IpcOptions::default().spin;
    for ((mean, scale), budget) in &budgets {
        assert!((1.0 / 256.0..=1.0).contains(scale), "{scale}");
        let expect = (3.0 * scale * mean.as_secs_f64()).clamp(20e-6, cap.as_secs_f64());
        // Both sides rounded to whole nanoseconds (the mean before ×3·s): 10 ns.
        assert!(
            (budget.as_secs_f64() - expect).abs() < 1e-8,
            "{budget:?} vs {expect}"
        );
    }
    // (The fast peer's mean is not compared: with the other tests' threads competing for two
    // cores, its waits measure the contention.)
    let slow = budgets[1].0 .0;
    assert!(slow >= Duration::from_micros(999), "{slow:?}");
}
