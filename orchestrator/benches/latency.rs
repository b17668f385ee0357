//! Window round-trip latency with the solver dummies: one explicit coupling window (Advance →
//! Loads, Step → Kinematics, two Converged) through direct calls, the in-process channel
//! transport (solvers in threads) and the iceoryx2 transport (solvers in threads with their own
//! nodes; `railsim bench latency` measures the same across processes). Criterion reports the
//! mean; the median and p99 are printed from a separate timed loop.

use coupling::*;
use criterion::{criterion_group, criterion_main, Criterion};
use orchestrator::{DummyTrack, DummyTrackParams, DummyVehicle, DummyVehicleParams};
use shm_protocol::*;
use std::time::{Duration, Instant};

const WINDOWS: u64 = 1_000_000_000;

fn dl() -> Deadlines {
    Deadlines {
        handshake: Duration::from_secs(10),
        reply: Duration::from_secs(10),
    }
}

/// One window, as the driver does it in explicit mode.
fn window(
    n: u64,
    t: &mut dyn TrackSide,
    v: &mut dyn VehicleSide,
    loads: &mut Vec<coupling::ContactLoad>,
    kin: &mut Vec<coupling::RailKinematics>,
    points: &mut Vec<coupling::ContactLoad>,
) {
    let ctx = WindowCtx::new(n, 0, 1e-4);
    v.advance(&ctx, points, kin, loads).unwrap();
    t.solve(&ctx, loads, kin).unwrap();
    v.converged(n).unwrap();
    t.converged(n).unwrap();
    points.clear();
    points.extend_from_slice(loads);
}

fn handshake(t: &mut dyn TrackSide, v: &mut dyn VehicleSide) {
    let cfg = CouplingConfig::new(1e-4, WINDOWS);
    coupling::handshake(&cfg, t, v).unwrap();
}

fn stats(name: &str, t: &mut dyn TrackSide, v: &mut dyn VehicleSide, start: u64) -> u64 {
    let (mut l, mut k, mut p) = (Vec::new(), Vec::new(), Vec::new());
    let mut lat = Vec::with_capacity(20_000);
    for n in start..start + 20_000 {
        let t0 = Instant::now();
        window(n, t, v, &mut l, &mut k, &mut p);
        lat.push(t0.elapsed().as_secs_f64() * 1e6);
    }
    lat.sort_by(f64::total_cmp);
    println!(
        "{name}: median {:.2} µs, p99 {:.2} µs",
        lat[lat.len() / 2],
        lat[(lat.len() * 99).div_ceil(100) - 1]
    );
    start + 20_000
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("window_round_trip");
    // Direct calls.
    {
        let mut t = DummyTrack::new(DummyTrackParams::default(), 1e-4, WINDOWS, None);
        let mut v = DummyVehicle::new(DummyVehicleParams::default(), 1e-4, WINDOWS, None);
        handshake(&mut t, &mut v);
        let mut n = stats("direct", &mut t, &mut v, 0);
        let (mut l, mut k, mut p) = (Vec::new(), Vec::new(), Vec::new());
        g.bench_function("direct", |b| {
            b.iter(|| {
                window(n, &mut t, &mut v, &mut l, &mut k, &mut p);
                n += 1;
            })
        });
    }
    // Channels and iceoryx2, solvers in threads.
    for kind in ["in-process", "iceoryx2"] {
        let id = format!("bench{}-{kind}", std::process::id());
        let (mut rt, mut rv, th, vh): (Box<dyn TrackSide>, Box<dyn VehicleSide>, _, _) = if kind
            == "in-process"
        {
            let (td, mut ts) = channel_pair("driver", "track");
            let (vd, mut vs) = channel_pair("driver", "vehicle");
            let th = std::thread::spawn(move || {
                let mut s = DummyTrack::new(DummyTrackParams::default(), 1e-4, WINDOWS, None);
                let _ = serve_track(&mut ts, &mut s, &ServeOptions::default());
            });
            let vh = std::thread::spawn(move || {
                let mut s = DummyVehicle::new(DummyVehicleParams::default(), 1e-4, WINDOWS, None);
                let _ = serve_vehicle(&mut vs, &mut s, &ServeOptions::default());
            });
            (
                Box::new(RemoteTrack::new(td, "track", dl())),
                Box::new(RemoteVehicle::new(vd, "vehicle", dl())),
                th,
                vh,
            )
        } else {
            let td = IpcTransport::open(&id, "track", End::Driver, "track", IpcOptions::default())
                .unwrap();
            let vd = IpcTransport::open(
                &id,
                "vehicle",
                End::Driver,
                "vehicle",
                IpcOptions::default(),
            )
            .unwrap();
            let (i1, i2) = (id.clone(), id.clone());
            let th = std::thread::spawn(move || {
                let mut ts =
                    IpcTransport::open(&i1, "track", End::Solver, "driver", IpcOptions::default())
                        .unwrap();
                let mut s = DummyTrack::new(DummyTrackParams::default(), 1e-4, WINDOWS, None);
                let _ = serve_track(&mut ts, &mut s, &ServeOptions::default());
            });
            let vh = std::thread::spawn(move || {
                let mut vs = IpcTransport::open(
                    &i2,
                    "vehicle",
                    End::Solver,
                    "driver",
                    IpcOptions::default(),
                )
                .unwrap();
                let mut s = DummyVehicle::new(DummyVehicleParams::default(), 1e-4, WINDOWS, None);
                let _ = serve_vehicle(&mut vs, &mut s, &ServeOptions::default());
            });
            (
                Box::new(RemoteTrack::new(td, "track", dl())),
                Box::new(RemoteVehicle::new(vd, "vehicle", dl())),
                th,
                vh,
            )
        };
        handshake(rt.as_mut(), rv.as_mut());
        let mut n = stats(kind, rt.as_mut(), rv.as_mut(), 0);
        let (mut l, mut k, mut p) = (Vec::new(), Vec::new(), Vec::new());
        g.bench_function(kind, |b| {
            b.iter(|| {
                window(n, rt.as_mut(), rv.as_mut(), &mut l, &mut k, &mut p);
                n += 1;
            })
        });
        rt.finish().unwrap();
        rv.finish().unwrap();
        th.join().unwrap();
        vh.join().unwrap();
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
