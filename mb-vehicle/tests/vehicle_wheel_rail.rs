//! The vehicle with the `wheel-rail` online contact (S1002 on UIC60 1:40, gauge 1435 mm).

use coupling::RigidRails;
use mb_vehicle::VehicleConfig;
use mb_vehicle::WheelRailContact;
use mb_vehicle::{Body, MultibodySystem};
use mb_vehicle::{Layout, SimOptions, VehicleSim};
use nalgebra::{Matrix3, Vector3};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use track_geometry::TrackGeometry;
use wheel_rail::{ContactModelConfig, ContactQuery, WheelsetState};

fn configs() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/vehicles")
}

fn benchmark() -> VehicleConfig {
    VehicleConfig::from_file(&configs().join("manchester-benchmark-vehicle1.toml")).unwrap()
}

/// Static wheel loads with the real contact: m_total·g/8 per wheel on the symmetric vehicle,
/// every wheel, after 1.5 s at 20 m/s on a perfect straight track.
#[test]
fn static_wheel_loads_with_wheel_rail_contact() {
    let cfg = benchmark();
    let track = Arc::new(TrackGeometry::straight(300.0, 1.5));
    let opts = SimOptions {
        output_interval: 0.01,
        ..Default::default()
    };
    let mut sim = VehicleSim::with_options(
        &cfg,
        &ContactModelConfig::manchester(),
        Path::new("."),
        track,
        20.0,
        40.0,
        opts,
    )
    .unwrap();
    sim.advance_to(1.5, &RigidRails).unwrap();
    let q0 = cfg.total_mass() * 9.81 / 8.0;
    let t = sim.outputs.column("time_s").unwrap();
    let mut worst: f64 = 0.0;
    for k in 1..=4 {
        for side in ["L", "R"] {
            let q = sim.outputs.column(&format!("wheel{k}{side}.Q_N")).unwrap();
            let v: Vec<f64> = q
                .iter()
                .zip(&t)
                .filter(|(_, &t)| t >= 1.0)
                .map(|(q, _)| *q)
                .collect();
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            worst = worst.max(((mean - q0) / q0).abs());
        }
    }
    println!(
        "static wheel load {q0:.1} N; worst relative deviation {worst:.2e}; {:?}",
        sim.stats()
    );
    // Tolerance 2e-3 (110 N): the initial state is settled on the contact (secant to 1e-6 of
    // the load), so only the integrator error (rtol 1e-5 on a 0.1 mm Hertz deflection ⇒ ~1e-4
    // of the load), the small longitudinal creep transient (pitching the bogies through the
    // 0.46 m contact-to-axle lever arm) and the contact damping remain. A mass or preload
    // error of 1 % would exceed it five-fold.
    assert!(worst < 2e-3, "worst {worst:e}");
}

/// Rolling-radius difference Δr(y) of the contact model, at zero yaw, from the first-contact
/// geometry of each wheel (smallest gap).
fn delta_r(model: &WheelRailContact, track: &TrackGeometry, y: f64) -> f64 {
    let m = &model.model;
    let f = track.centreline_frame(50.0);
    let p = f.position + f.n * y + f.b * m.params.nominal_radius;
    let rot = Matrix3::from_columns(&[f.t, f.n, f.b]);
    let mut r = [0.0; 2];
    for side in 0..2 {
        let g = m
            .wheel_geometry(
                &ContactQuery {
                    track,
                    rails: &RigidRails,
                    wheelset: 0,
                    s_hint: 50.0,
                    state: &WheelsetState {
                        position: p,
                        rotation: rot,
                        velocity: Vector3::zeros(),
                        omega: Vector3::zeros(),
                    },
                    t: 0.0,
                },
                side,
            )
            .unwrap();
        let best = g
            .candidates
            .iter()
            .flatten()
            .min_by(|a, b| a.gap.total_cmp(&b.gap))
            .unwrap();
        r[side] = best.rolling_radius;
    }
    r[0] - r[1]
}

/// Equivalent conicity at amplitude `a` by harmonic linearisation of Δr:
/// γe = (1/2a)·(1/π)∫₀^{2π} Δr(a sin θ) sin θ dθ (midpoint rule, 200 points).
fn gamma_e(model: &WheelRailContact, track: &TrackGeometry, a: f64) -> f64 {
    let n = 200;
    let mut s = 0.0;
    for i in 0..n {
        let th = (i as f64 + 0.5) * 2.0 * std::f64::consts::PI / n as f64;
        s += delta_r(model, track, a * th.sin()) * th.sin();
    }
    let b1 = s * 2.0 / n as f64;
    b1 / (2.0 * a)
}

/// A free wheelset at low speed with the real profiles oscillates with the Klingel wavelength
/// of the model's own equivalent conicity.
#[test]
fn free_wheelset_klingel_wavelength_with_own_conicity() {
    let contact = ContactModelConfig::manchester();
    let model = WheelRailContact::new(&contact, Path::new(".")).unwrap();
    let track = Arc::new(TrackGeometry::straight(200.0, 1.5));
    let (r0, e0) = (
        model.model.params.nominal_radius,
        model.model.params.datum_half_distance,
    );
    let amp = 0.003;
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
    let speed = 3.0;
    let opts = SimOptions {
        output_interval: 0.002,
        initial_lateral_offset: amp,
        ..Default::default()
    };
    let mut sim = VehicleSim::from_parts(
        mb,
        layout,
        &[Vector3::new(0.0, 0.0, r0)],
        Box::new(model.clone()),
        track.clone(),
        speed,
        20.0,
        opts,
    )
    .unwrap();
    let ge = gamma_e(&model, &track, amp);
    let klingel = 2.0 * std::f64::consts::PI * (e0 * r0 / ge).sqrt();
    sim.advance_to(2.3 * klingel / speed, &RigidRails).unwrap();
    let y = sim.outputs.column("axle1.lateral_displacement_m").unwrap();
    let x = sim.outputs.column("distance_m").unwrap();
    let mut cross = Vec::new();
    for i in 1..y.len() {
        if (y[i - 1] < 0.0) != (y[i] < 0.0) {
            cross.push(x[i - 1] + (x[i] - x[i - 1]) * (-y[i - 1]) / (y[i] - y[i - 1]));
        }
    }
    assert!(cross.len() >= 4, "{} crossings", cross.len());
    // Two half-periods per wavelength: mean over the crossings found.
    let wl = 2.0 * (cross[cross.len() - 1] - cross[0]) / (cross.len() - 1) as f64;
    let ymax = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let with_roll = klingel * (1.0 + ge * r0 / e0).sqrt();
    println!(
        "γe({amp} m) = {ge:.4}; Klingel {klingel:.3} m, with roll {with_roll:.3} m; measured \
         {wl:.3} m (rel {:.3e} / {:.3e}); max |y| {ymax:.4} m",
        (wl - klingel) / klingel,
        (wl - with_roll) / with_roll
    );
    // Tolerance 5 %: Klingel's formula neglects the roll the radius difference imposes; on
    // coned wheels that roll lengthens the wavelength by √(1 + γe r0/e0) − 1 ≈ 2.7 % here
    // (tests/vehicle_conical.rs reproduces that exactly). On the real profiles the contact
    // point also moves across the rail head, which partly cancels it, so the measured value
    // lies between the two bounds; γe also varies over the simulated amplitude (3.0–3.7 mm).
    // 5 % covers these; a wrong creep sign or conicity (γe off by 20 %) gives ≥ 10 %.
    let rel = (wl - klingel) / klingel;
    assert!(rel.abs() < 0.05, "wavelength {wl} vs Klingel {klingel}");
    assert!(
        wl > 0.97 * klingel && wl < 1.03 * with_roll,
        "wavelength {wl} outside [{klingel}, {with_roll}] ± 3 %"
    );
}

/// Gravitational stiffness: a wheelset pressed onto the rails with its axle load and shifted
/// laterally feels a net lateral contact force back towards the track centre (the normal forces
/// lean inwards more on the side it moved to). Checks the sign conventions across the
/// vehicle/contact interface.
#[test]
fn lateral_shift_gives_restoring_gravitational_force() {
    let model = WheelRailContact::new(&ContactModelConfig::manchester(), Path::new(".")).unwrap();
    let track = TrackGeometry::straight(200.0, 1.5);
    use mb_vehicle::{ContactModel, WheelsetContactOut};
    let f = track.centreline_frame(50.0);
    let rot = Matrix3::from_columns(&[f.t, f.n, f.b]);
    let load = 2.0 * 54_546.0;
    for y in [0.002, 0.004, 0.006] {
        // Find the height carrying the load (bisection on the vertical offset).
        let mut out = WheelsetContactOut::default();
        let eval = |dz: f64, out: &mut WheelsetContactOut| {
            let st = WheelsetState {
                position: f.position + f.n * y + f.b * (0.46 + dz),
                rotation: rot,
                velocity: Vector3::zeros(),
                omega: Vector3::zeros(),
            };
            let q = ContactQuery {
                track: &track,
                rails: &RigidRails,
                wheelset: 0,
                s_hint: 50.0,
                state: &st,
                t: 0.0,
            };
            model.evaluate(&q, out).unwrap();
            out.force.dot(&f.b)
        };
        let (mut lo, mut hi) = (-0.0015, 0.0015);
        for _ in 0..60 {
            let m = 0.5 * (lo + hi);
            if eval(m, &mut out) > load {
                lo = m;
            } else {
                hi = m;
            }
        }
        eval(0.5 * (lo + hi), &mut out);
        let lateral = out.force.dot(&f.n);
        println!(
            "y = {y}: lateral contact force {lateral:.0} N ({} patches)",
            out.count
        );
        assert!(
            lateral < 0.0,
            "shift +{y} m gives lateral force {lateral} N (must restore)"
        );
    }
}

/// Regression: the benchmark vehicle on the real profiles kept a ±3.6 mm, 12.5 m-wavelength
/// limit cycle from a 3 mm offset at every speed from 5–10 m/s up. Two causes in `wheel-rail`:
/// 1. Polach's spin force (`creep.rs`) used a shape factor δ built from η and φa instead of
///    `δ = (ε_M² − 1)/(ε_M² + 1)`: with lateral and spin creepage of similar size it gave a
///    lateral force of kN at vanishing creepage (3.5 kN instead of 3 mN in
///    `tests/hertz_creep.rs`), a dry-friction-like force that sustains the oscillation.
/// 2. Near the centred position each wheel touches the near-conformal UIC60 head at two gap
///    minima in one interference region; the search counted both at full depth and dropped a
///    ~70 kN patch at once when one minimum folded away (`model.rs`; normal force
///    discontinuous in y, see `tests/geometry.rs`).
///
/// At 20 m/s the vehicle is far below its critical speed (the conical reference at the 3 mm
/// equivalent conicity 0.18 is stable to ~90 m/s, benches/critical_speed.rs), so the 3 mm
/// perturbation must decay: the peak in the last of 5 s must be below 10 % of it (0.3 mm).
/// Before the fixes it stayed at 3.6 mm. With only the Polach bug left the vehicle still hunted
/// at ±3.5 mm (20 m/s, μ = 0.32); with only the search bug left a residual 16–40 µm motion
/// remained at 30–40 m/s. With both fixed it decays to ~1e-7 m.
#[test]
fn benchmark_vehicle_on_real_profiles_decays_at_20_m_s() {
    let cfg = benchmark();
    let speed = 20.0;
    let duration = 5.0;
    let track = Arc::new(TrackGeometry::straight(speed * duration + 80.0, 1.5));
    let opts = SimOptions {
        output_interval: 0.005,
        initial_lateral_offset: 0.003,
        ..Default::default()
    };
    let mut sim = VehicleSim::with_options(
        &cfg,
        &ContactModelConfig::manchester(),
        Path::new("."),
        track,
        speed,
        30.0,
        opts,
    )
    .unwrap();
    sim.advance_to(duration, &RigidRails).unwrap();
    let t = sim.outputs.column("time_s").unwrap();
    let y = sim.outputs.column("axle1.lateral_displacement_m").unwrap();
    let peak = |t0: f64| {
        y.iter()
            .zip(&t)
            .filter(|(_, &t)| t >= t0)
            .fold(0.0f64, |m, (y, _)| m.max(y.abs()))
    };
    let last = peak(duration - 1.0);
    println!("peak |y| of the leading wheelset in the last second: {last:.3e} m");
    assert!(last < 3e-4, "no decay: peak {last} m in the last second");
}
