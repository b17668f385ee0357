//! Vehicle tests with the linear conical reference contact ([`ConicalContact`]): known
//! closed-form answers, independent of the real wheel and rail profiles.

use coupling::RigidRails;
use mb_vehicle::VehicleConfig;
use mb_vehicle::{Body, MultibodySystem};
use mb_vehicle::{ConicalContact, ConicalContactConfig};
use mb_vehicle::{Layout, SimOptions, VehicleSim};
use nalgebra::Vector3;
use std::path::PathBuf;
use std::sync::Arc;
use track_geometry::TrackGeometry;

fn configs() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/vehicles")
}

fn conical(lambda: f64, r0: f64) -> ConicalContact {
    ConicalContact {
        cfg: ConicalContactConfig {
            nominal_rolling_radius: r0,
            ..ConicalContactConfig::manchester(lambda)
        },
    }
}

/// Static wheel loads equal the weight distribution, m_total·g/8 per wheel for the symmetric
/// benchmark vehicle, after settling from an unsettled start (wheels just touching).
#[test]
fn static_wheel_loads_equal_weight_distribution() {
    let cfg = VehicleConfig::from_file(&configs().join("manchester-benchmark-vehicle1.toml"))
        .expect("benchmark config");
    let track = Arc::new(TrackGeometry::straight(200.0, 1.5));
    let opts = SimOptions {
        settle_contact: false,
        output_interval: 0.01,
        ..Default::default()
    };
    let mut sim =
        VehicleSim::with_contact_model(&cfg, Box::new(conical(0.1, 0.46)), track, 10.0, 40.0, opts)
            .unwrap();
    sim.advance_to(4.0, &RigidRails).unwrap();
    let q0 = cfg.total_mass() * 9.81 / 8.0;
    let t = sim.outputs.column("time_s").unwrap();
    let mut worst: f64 = 0.0;
    for k in 1..=4 {
        for side in ["L", "R"] {
            let q = sim.outputs.column(&format!("wheel{k}{side}.Q_N")).unwrap();
            // Mean over the last 0.5 s.
            let (sum, n) = q
                .iter()
                .zip(&t)
                .filter(|(_, &t)| t >= 3.5)
                .fold((0.0, 0), |(s, n), (q, _)| (s + q, n + 1));
            let mean = sum / n as f64;
            worst = worst.max(((mean - q0) / q0).abs());
        }
    }
    println!("static wheel load {q0:.1} N, worst relative deviation {worst:.2e}");
    // Tolerance 1e-3 (55 N): the carbody bounce (≈1.2 Hz, ζ ≈ 0.17 from 4 × 20 kN·s/m) excited
    // by the ≈0.1 mm drop onto the contact has decayed to a few per cent of a ≈40 N amplitude
    // after 3.5 s; the integrator tolerance (rtol 1e-5 on the 0.1 mm contact deflection)
    // contributes ≲ 1e-4 of the load. A wrong preload, mass or lever arm moves loads by > 1 %.
    assert!(worst < 1e-3, "worst deviation {worst:e}");
}

/// A free wheelset (no suspension) on conical wheels at low speed runs a kinematic sinusoid.
///
/// Klingel's wavelength 2π√(e0 r0/λ) follows from pure rolling with `ẏ = Vψ`. On a coned
/// wheelset the roll `φ = λy/e0` that the radius difference imposes also moves the wheel's
/// material point at the contact laterally by `r0 φ̇`, so pure rolling gives
/// `ẏ (1 + λ r0/e0) = Vψ` and the wavelength `2π√(e0 r0 (1 + λ r0/e0)/λ)` — 3.0 % longer than
/// Klingel's at λ = 0.1, r0 = 0.46 m, e0 = 0.75 m. The test checks the corrected value tightly
/// and reports both.
#[test]
fn free_conical_wheelset_follows_klingel_wavelength() {
    let (lambda, r0, e0) = (0.1, 0.46, 0.75);
    let mut mb = MultibodySystem::new();
    let b = mb.add_body(Body {
        name: "wheelset1".into(),
        mass: 1813.0,
        inertia: Vector3::new(1120.0, 112.0, 1120.0),
        spin: Some(0.0),
    });
    let layout = Layout {
        carbody: None,
        bogies: vec![],
        wheelsets: vec![b],
    };
    let track = Arc::new(TrackGeometry::straight(200.0, 2.0 * e0));
    let opts = SimOptions {
        output_interval: 0.002,
        ..Default::default()
    };
    let speed = 3.0;
    let mut sim = VehicleSim::from_parts(
        mb,
        layout,
        &[Vector3::new(0.0, 0.001, r0)],
        Box::new(conical(lambda, r0)),
        track,
        speed,
        10.0,
        opts,
    )
    .unwrap();
    let klingel = 2.0 * std::f64::consts::PI * (e0 * r0 / lambda).sqrt();
    let with_roll = klingel * (1.0 + lambda * r0 / e0).sqrt();
    // Three wavelengths.
    sim.advance_to(3.2 * klingel / speed, &RigidRails).unwrap();
    let y = sim.outputs.column("axle1.lateral_displacement_m").unwrap();
    let x = sim.outputs.column("distance_m").unwrap();
    let mut up = Vec::new();
    for i in 1..y.len() {
        if y[i - 1] < 0.0 && y[i] >= 0.0 {
            up.push(x[i - 1] + (x[i] - x[i - 1]) * (-y[i - 1]) / (y[i] - y[i - 1]));
        }
    }
    assert!(up.len() >= 2, "no oscillation: {} crossings", up.len());
    let wl = (up[up.len() - 1] - up[0]) / (up.len() - 1) as f64;
    let rel = (wl - with_roll) / with_roll;
    println!(
        "Klingel {klingel:.4} m, with roll {with_roll:.4} m, measured {wl:.4} m, rel {rel:.2e} \
         (vs plain Klingel {:.2e})",
        (wl - klingel) / klingel
    );
    // Tolerance 0.2 %: the inertial correction of the linear theory (free wheelset, m and I with
    // creep coefficients ≈ 2.8 MN at this load, V = 3 m/s) is ≈ (mV²/2f22)(I V²/2f11e0²)k⁴ and
    // a growth-rate term, both < 1e-3 relative in wavelength; zero-crossing interpolation on
    // 6 mm output spacing adds < 1e-4. Omitting the roll term would be off by 3 %.
    assert!(rel.abs() < 2e-3, "wavelength {wl} vs {with_roll}");
}
