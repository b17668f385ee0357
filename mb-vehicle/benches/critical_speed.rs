//! Critical (hunting) speed of Manchester benchmark vehicle 1 by a speed sweep (run once,
//! `cargo bench -p mb-vehicle --bench critical_speed`).
//!
//! Method: straight track without irregularities; every wheelset starts 3 mm off centre; run
//! 6 s. The run is *unstable* when the peak lateral motion of the leading wheelset in the last
//! second is not below its peak in the second second (the perturbation does not decay; a
//! run stopped by derailment counts as unstable). The sweep goes up in 10 m/s steps, then
//! bisects between the last stable and first unstable speed to 1 m/s. This is the nonlinear critical
//! speed for a 3 mm perturbation (the speed above which the perturbation does not die out).
//! Two contact models: the linear conical reference at the S1002 equivalent conicity, and the
//! wheel-rail online contact on the real profiles.

use coupling::RigidRails;
use mb_vehicle::VehicleConfig;
use mb_vehicle::{ConicalContact, ConicalContactConfig};
use mb_vehicle::{SimOptions, VehicleSim};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use track_geometry::TrackGeometry;
use wheel_rail::ContactModelConfig;

fn amplitude(cfg: &VehicleConfig, speed: f64, conical: Option<f64>) -> f64 {
    let duration = 6.0;
    let track = Arc::new(TrackGeometry::straight(speed * duration + 80.0, 1.5));
    let mut contact = ContactModelConfig::manchester();
    contact.friction.coefficient = 0.32;
    let opts = SimOptions {
        output_interval: 0.005,
        initial_lateral_offset: 0.003,
        ..Default::default()
    };
    let mut sim = match conical {
        None => VehicleSim::with_options(cfg, &contact, Path::new("."), track, speed, 30.0, opts)
            .unwrap(),
        Some(lambda) => {
            let model = ConicalContact {
                cfg: ConicalContactConfig {
                    friction: 0.32,
                    ..ConicalContactConfig::manchester(lambda)
                },
            };
            VehicleSim::with_contact_model(cfg, Box::new(model), track, speed, 30.0, opts).unwrap()
        }
    };
    match sim.advance_to(duration, &RigidRails) {
        Ok(()) => {}
        Err(e) => {
            println!("  {speed:.1} m/s: stopped: {e}");
            return f64::INFINITY;
        }
    }
    let t = sim.outputs.column("time_s").unwrap();
    let y = sim.outputs.column("axle1.lateral_displacement_m").unwrap();
    let peak = |t0: f64, t1: f64| {
        y.iter()
            .zip(&t)
            .filter(|(_, &t)| t >= t0 && t < t1)
            .fold(0.0f64, |m, (y, _)| m.max(y.abs()))
    };
    // Growth ratio of the peak lateral motion: last second over the second second.
    peak(duration - 1.0, duration + 1.0) / peak(1.0, 2.0).max(1e-9)
}

fn sweep(cfg: &VehicleConfig, label: &str, conical: Option<f64>) {
    println!("{label}:");
    let unstable = |ratio: f64| ratio >= 1.0;
    let mut lo = None;
    let mut hi = None;
    let mut v = 10.0;
    while v <= 100.0 {
        let a = amplitude(cfg, v, conical);
        println!("  {v:.1} m/s: growth ratio {a:.3}");
        if unstable(a) {
            hi = Some(v);
            break;
        }
        lo = Some(v);
        v += 10.0;
    }
    let (Some(mut lo), Some(mut hi)) = (lo, hi) else {
        println!("  critical speed not bracketed in 10–100 m/s (stable up to {lo:?}, unstable from {hi:?})");
        return;
    };
    while hi - lo > 1.0 {
        let m = 0.5 * (lo + hi);
        let a = amplitude(cfg, m, conical);
        println!("  {m:.2} m/s: growth ratio {a:.3}");
        if unstable(a) {
            hi = m;
        } else {
            lo = m;
        }
    }
    println!(
        "  critical speed ({label}): between {lo:.2} and {hi:.2} m/s ({:.0}–{:.0} km/h)",
        lo * 3.6,
        hi * 3.6
    );
}

fn main() {
    let cfg = VehicleConfig::from_file(
        &PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../configs/vehicles/manchester-benchmark-vehicle1.toml"),
    )
    .unwrap();
    // The linear reference: conical wheels at λ = 0.18, the S1002/UIC60 1:40 equivalent
    // conicity at 3 mm amplitude (tests/vehicle_wheel_rail.rs), Kalker-linear creep.
    sweep(&cfg, "conical wheels, λ = 0.18", Some(0.18));
    sweep(
        &cfg,
        "S1002 / UIC60 1:40, wheel-rail contact, μ = 0.32",
        None,
    );
}
