//! Contact geometry, conicity, the evaluate API and the contact tool.
mod common;

use coupling::{RailDeformation, RailKinematics, RigidRails};
use nalgebra::{Matrix3, Rotation3, Vector3};
use track_geometry::StraightTrack;
use wheel_rail::*;

fn model() -> WheelsetContactModel {
    ContactModelConfig::manchester()
        .build(std::path::Path::new("."))
        .unwrap()
}

#[test]
fn delta_r_vanishes_at_centre_and_is_odd() {
    let m = model();
    let c = rigid_contact(&m, 0.0, 0.0).unwrap();
    // Symmetric profiles, symmetric placement: the two wheels are mirror images, so Δr(0) and
    // the roll vanish up to rounding of the mirrored arithmetic (1e-15 m).
    assert!(c.delta_r().abs() < 1e-12, "Δr(0) = {}", c.delta_r());
    assert!(c.roll.abs() < 1e-12);
    for y in [0.7e-3, 2.3e-3, 4.1e-3, 6.2e-3] {
        let p = rigid_contact(&m, y, 0.0).unwrap().delta_r();
        let n = rigid_contact(&m, -y, 0.0).unwrap().delta_r();
        assert!((p + n).abs() < 1e-10, "y = {y}: {p} vs {n}");
        assert!(p > 0.0);
    }
}

#[test]
fn flange_contact_angle_reaches_seventy_degrees() {
    // S1002 section E is a straight flank at atan(2.747477419) = 70.000°, the steepest part of
    // the flange face in contact range. Sweeping the shift through flange contact, the largest
    // contact angle must be that flank angle: within 0.5° (the rail's gauge corner must match
    // the slope; off the flank the angle falls).
    let m = model();
    let mut max_angle: f64 = 0.0;
    for i in 0..=80 {
        let y = 4e-3 + i as f64 * 5e-5;
        let c = rigid_contact(&m, y, 0.0).unwrap();
        if let Some(g) = c.primary_contact(0) {
            max_angle = max_angle.max(g.contact_angle);
        }
    }
    eprintln!("max flange contact angle: {:.3}°", max_angle.to_degrees());
    assert!((max_angle.to_degrees() - 70.0).abs() < 0.5);
}

#[test]
fn grid_step_does_not_change_the_contact() {
    // The Newton refinement converges to the same minima from the default 1 mm grid and from a
    // 0.25 mm grid, over the whole sweep range with yaw (both candidates of both wheels).
    // Exception: a second tread contact of the centred wheelset sits at the R300/R80 joint of
    // the rail head, where the rail curvature jumps and the C2 spline rings; there several
    // minima lie within ±0.3 mm with gaps equal to 0.2 µm, and the grids may pick different
    // ones: accept |ΔS| < 0.5 mm with |Δgap| < 0.5 µm (same valley, no effect on the load).
    let m1 = model();
    let mut cfg = ContactModelConfig::manchester();
    cfg.search.grid_step_m = 2.5e-4;
    let m2 = cfg.build(std::path::Path::new(".")).unwrap();
    for i in 0..=64 {
        let y = -8e-3 + 2.5e-4 * i as f64;
        let a = rigid_contact(&m1, y, 2.4 * y).unwrap();
        let b = rigid_contact(&m2, y, 2.4 * y).unwrap();
        for side in 0..2 {
            let (ca, cb) = (
                a.primary_contact(side).unwrap(),
                b.primary_contact(side).unwrap(),
            );
            assert!(
                (ca.wheel_s - cb.wheel_s).abs() < 1e-8,
                "y = {y} side {side}"
            );
            assert!((ca.rolling_radius - cb.rolling_radius).abs() < 1e-10);
            for k in 0..2 {
                match (a.wheels[side][k], b.wheels[side][k]) {
                    (Some(x), Some(z)) => assert!(
                        (x.wheel_s - z.wheel_s).abs() < 1e-8
                            || x.gap > 1e-4
                            || ((x.wheel_s - z.wheel_s).abs() < 5e-4
                                && (x.gap - z.gap).abs() < 5e-7),
                        "y = {y} side {side} slot {k}: S {} vs {}, gaps {} {}",
                        x.wheel_s,
                        z.wheel_s,
                        x.gap,
                        z.gap
                    ),
                    (None, None) => {}
                    (x, z) => {
                        // A candidate only one grid sees must be far from contact (> 0.1 mm).
                        let g = x.or(z).unwrap().gap;
                        assert!(g > 1e-4, "y = {y} side {side} slot {k}: gap {g}");
                    }
                }
            }
        }
    }
}

#[test]
fn conicity_method_is_exact_for_a_cone() {
    // A cone of conicity γ has Δr = 2γy; its Klingel wavelength is 2π√(e0 r0/γ) for every
    // amplitude, so Annex B must return γ. RK4 with 2 mm steps over a ~8 m wavelength and the
    // linear zero-crossing interpolation are accurate to ~1e-8 relative; allow 1e-6.
    let g = 0.2;
    let dr = DeltaR {
        y0: -0.01,
        h: 1e-4,
        values: (0..=200)
            .map(|i| 2.0 * g * (-0.01 + 1e-4 * i as f64))
            .collect(),
    };
    for amp in [1e-3, 3e-3, 6e-3] {
        let k = conicity_klingel(&dr, amp, 0.75, 0.46).unwrap();
        assert!((k - g).abs() < 1e-6 * g, "amp {amp}: {k}");
        assert!((conicity_harmonic(&dr, amp) - g).abs() < 1e-9);
    }
}

#[test]
fn equivalent_conicity_s1002_uic60() {
    let m = model();
    let c = equivalent_conicities(&m).unwrap();
    for (i, (k, h)) in c.iter().enumerate() {
        eprintln!(
            "equivalent conicity {} mm: Annex B {:.4}, harmonic {:.4}",
            i + 1,
            k,
            h
        );
    }
    // Below flange contact (amplitudes 1–4 mm; the flangeway clearance is 5 mm) the Klingel
    // integration and the first-harmonic linearisation describe the same mildly nonlinear Δr and
    // agree within 3 % (observed ≤ 1.5 %).
    for (k, h) in &c[..4] {
        assert!((k - h).abs() < 0.03 * k);
    }
    // The task's expected range for new S1002 / UIC60 1:40 / 1435 mm / 1360 mm at 3 mm
    // (no primary source was found): 0.15–0.25.
    assert!(c[2].0 > 0.15 && c[2].0 < 0.25, "γe(3 mm) = {}", c[2].0);
    // Independent data: the Manchester SIMPACK files (wheel .prw, rail .prr as laid) give the
    // same conicity within 0.01 (absolute; observed 1e-5) at 2–4 mm; the head circles differ from the .prr by
    // ≤ 0.04 mm on the gauge side (profiles test), which moves Δr by a few hundredths of a mm.
    let mut cfg = ContactModelConfig::manchester();
    cfg.wheel.profile = common::data("MBench_S1002_v3.prw").display().to_string();
    cfg.rail.profile = common::data("MBench_UIC60_v3.prr").display().to_string();
    cfg.rail.profile_already_inclined = true;
    let mf = cfg.build(std::path::Path::new(".")).unwrap();
    let cf = equivalent_conicities(&mf).unwrap();
    for i in 1..4 {
        eprintln!(
            "files: {} mm: {:.6} (analytic {:.6}), gauge points {:.4} / {:.4} mm, rail {}",
            i + 1,
            cf[i].0,
            c[i].0,
            mf.rail.gauge_point_y * 1e3,
            m.rail.gauge_point_y * 1e3,
            mf.rail.name
        );
        assert!((cf[i].0 - c[i].0).abs() < 0.01);
    }
}

fn pose(y: f64, yaw: f64, z: f64, roll: f64) -> (Vector3<f64>, Matrix3<f64>) {
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw)
        * Rotation3::from_axis_angle(&Vector3::x_axis(), roll);
    (Vector3::new(10.0, y, z), *r.matrix())
}

/// A wheelset at rest in the pose of [`pose`].
fn resting(y: f64, yaw: f64, z: f64, roll: f64) -> WheelsetState {
    let (position, rotation) = pose(y, yaw, z, roll);
    WheelsetState {
        position,
        rotation,
        velocity: Vector3::zeros(),
        omega: Vector3::zeros(),
    }
}

#[test]
fn evaluate_statics_creepages_and_track_geometry() {
    let m = model();
    let rc = rigid_contact(&m, 0.0, 0.0).unwrap();
    let dz = 5e-5;
    let (p, r) = pose(0.0, 0.0, rc.height - dz, 0.0);
    let v = 20.0;
    let state = WheelsetState {
        position: p,
        rotation: r,
        velocity: Vector3::new(v, 0.0, 0.0),
        omega: Vector3::new(0.0, v / m.params.nominal_radius, 0.0),
    };
    let track = StraightTrack {
        length: 100.0,
        rail_spacing: 1.5,
    };
    let res = m
        .evaluate(&ContactQuery {
            track: &track,
            rails: &RigidRails,
            wheelset: 0,
            s_hint: 10.0,
            state: &state,
            t: 0.0,
        })
        .unwrap();
    let mut fz = 0.0;
    for (i, pr) in res.patches.iter().enumerate() {
        let Some(pr) = pr else { continue };
        assert_eq!(pr.wheel, (i / 2) as u32);
        // Creepages of steady rolling, independently: wheel velocity at the contact point is
        // V(1 − r/r0) forward, so ξ = 1 − r/r0, η = 0, and φ = ω·n/V = ∓sin γ / r0.
        let xi = 1.0 - pr.rolling_radius / m.params.nominal_radius;
        assert!(
            (pr.creepage.longitudinal - xi).abs() < 1e-9,
            "ξ {} vs {xi}",
            pr.creepage.longitudinal
        );
        assert!(pr.creepage.lateral.abs() < 1e-9);
        let sign = if pr.side == 0 { -1.0 } else { 1.0 };
        let phi = sign * pr.contact_angle.sin() / m.params.nominal_radius;
        assert!((pr.creepage.spin - phi).abs() < 1e-6 * phi.abs().max(1e-3));
        // Normal force is Hertz at the penetration (no approach velocity: no damping part).
        let geo_gap = pr.penetration;
        assert!(geo_gap > 0.0 && geo_gap < dz);
        fz += pr.force_on_wheel.z;
        // Load on the rail is the opposite of the force on the wheel.
        assert!((pr.load_on_rail.force[2] + pr.force_on_wheel.z).abs() < 1e-9);
        assert_eq!(pr.load_on_rail.point.rail, pr.side);
    }
    // Mirror symmetry of the centred wheelset: no net lateral force, no roll moment
    // (rounding of the mirrored arithmetic: 1e-9 of the load).
    assert!((res.force.z - fz).abs() < 1e-9 * fz);
    assert!(res.force.y.abs() < 1e-9 * fz, "Fy = {}", res.force.y);
    assert!(res.moment.x.abs() < 1e-9 * fz);
    // The same wheelset on track-geometry's straight track (rail 0 on the left, along +x)
    // gives the same forces: only the rail reference points differ, and the gauge places the
    // heads (interpolation of the track database: 1e-9 relative).
    let tg = track_geometry::TrackGeometry::straight(100.0, 1.5);
    let res2 = m
        .evaluate(&ContactQuery {
            track: &tg,
            rails: &RigidRails,
            wheelset: 0,
            s_hint: 10.0,
            state: &state,
            t: 0.0,
        })
        .unwrap();
    assert!(
        (res2.force - res.force).norm() < 1e-6 * fz,
        "{} vs {}",
        res2.force,
        res.force
    );
}

/// All rails lowered by a fixed amount.
struct Lowered(f64);
impl RailDeformation for Lowered {
    fn at(&self, _w: u32, _r: u32, _s: f64, _t: f64) -> RailKinematics {
        RailKinematics {
            displacement: [0.0, 0.0, -self.0],
            ..Default::default()
        }
    }
}

#[test]
fn rail_deformation_offsets_the_penetration() {
    // Lowering both rails by d reduces every vertical interference by exactly d (the search is
    // translation-exact), i.e. the normal penetration by d·cos γ.
    let m = model();
    let rc = rigid_contact(&m, 2e-3, 0.0).unwrap();
    let state = resting(2e-3, 0.0, rc.height - 8e-5, rc.roll);
    let track = StraightTrack {
        length: 100.0,
        rail_spacing: 1.5,
    };
    let a = m
        .evaluate(&ContactQuery {
            track: &track,
            rails: &RigidRails,
            wheelset: 1,
            s_hint: 10.0,
            state: &state,
            t: 0.0,
        })
        .unwrap();
    let d = 2e-5;
    let b = m
        .evaluate(&ContactQuery {
            track: &track,
            rails: &Lowered(d),
            wheelset: 1,
            s_hint: 10.0,
            state: &state,
            t: 0.0,
        })
        .unwrap();
    let mut n = 0;
    for (pa, pb) in a.patches.iter().zip(&b.patches) {
        if let (Some(pa), Some(pb)) = (pa, pb) {
            let c = pa.contact_angle.cos();
            assert!(
                (pa.penetration - pb.penetration - d * c).abs() < 1e-12,
                "{} {}",
                pa.penetration,
                pb.penetration
            );
            assert_eq!(pa.wheel / 2, 1, "wheel ids 2·wheelset + side");
            n += 1;
        }
    }
    assert!(n >= 2);
}

#[test]
fn evaluate_rejects_bad_state_and_excess_penetration() {
    let m = model();
    let track = StraightTrack {
        length: 100.0,
        rail_spacing: 1.5,
    };
    let mut state = WheelsetState {
        position: Vector3::new(0.0, 0.0, f64::NAN),
        rotation: Matrix3::identity(),
        velocity: Vector3::zeros(),
        omega: Vector3::zeros(),
    };
    assert!(matches!(
        m.evaluate(&ContactQuery {
            track: &track,
            rails: &RigidRails,
            wheelset: 0,
            s_hint: 0.0,
            state: &state,
            t: 0.0
        }),
        Err(ContactError::NonFinite { .. })
    ));
    state.position = Vector3::new(0.0, 0.0, m.params.nominal_radius - 0.01);
    assert!(matches!(
        m.evaluate(&ContactQuery {
            track: &track,
            rails: &RigidRails,
            wheelset: 0,
            s_hint: 0.0,
            state: &state,
            t: 0.0
        }),
        Err(ContactError::ExcessivePenetration { .. })
    ));
    // Lifted off: no patches, zero force.
    state.position.z = m.params.nominal_radius + 0.01;
    let r = m
        .evaluate(&ContactQuery {
            track: &track,
            rails: &RigidRails,
            wheelset: 0,
            s_hint: 0.0,
            state: &state,
            t: 0.0,
        })
        .unwrap();
    assert!(r.patches.iter().all(|p| p.is_none()) && r.force.norm() == 0.0);
}

#[test]
fn quasi_static_load_balances_the_wheel_load() {
    let m = model();
    for y in [0.0, 3e-3, 6e-3] {
        let rc = rigid_contact(&m, y, 2.4 * y).unwrap();
        let lp = loaded_patches(&m, &rc, 1e4, 2.0).unwrap();
        for side in 0..2 {
            let q: f64 = lp
                .iter()
                .filter(|p| p.side == side)
                .map(|p| p.result.normal_force * p.result.contact_angle.cos())
                .sum();
            // Bisection to 1e-16 m in Δz: the load balance is exact to ~1e-9 relative.
            assert!((q - 1e4).abs() < 1e-6 * 1e4, "y = {y}, side {side}: {q}");
        }
    }
}

#[test]
fn contact_tool_writes_the_contracted_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let case = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs/cases/contact-s1002-uic60.toml");
    let s = run_case(&case, dir.path()).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("contact.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "y_m,yaw_rad,side,patch,wheel_s_m,rail_y_m,contact_angle_rad,rolling_radius_m,normal_force_N,fx_N,fy_N,mz_Nm"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 42, "at least one row per shift and side");
    assert!(rows
        .iter()
        .all(|r| r.len() == 12 && r.iter().all(|v| v.is_finite())));
    // Yaw is 2.4 mrad per mm of shift.
    assert!(rows.iter().all(|r| (r[1] - 2.4 * r[0]).abs() < 1e-15));
    let dr = s["delta_r_m"].as_array().unwrap();
    assert_eq!(dr.len(), 21);
    assert_eq!(dr[0].as_f64().unwrap(), 0.0);
    for k in 1..=6 {
        let g = s[&format!("equivalent_conicity.{k}mm")].as_f64().unwrap();
        assert!(g.is_finite() && g > 0.0);
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("summary.json")).unwrap())
            .unwrap();
    assert!(summary["equivalent_conicity.3mm"].is_number());
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("manifest.json")).unwrap())
            .unwrap();
    assert_eq!(manifest["end"]["status"], "completed");
}

#[test]
fn case_errors_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let case = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../configs/cases/contact-s1002-uic60.toml");
    let text = std::fs::read_to_string(&case).unwrap();
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, text.replace("gauge_m = 1.435", "gauge_mm = 1435")).unwrap();
    let e = ContactCase::read(&p).unwrap_err().to_string();
    assert!(e.contains("gauge_mm"), "{e}");
    std::fs::write(
        &p,
        text.replace("wheel_load_n = 10000.0", "wheel_load_n = -1.0"),
    )
    .unwrap();
    let e = ContactCase::read(&p)
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("operating.wheel_load_n"), "{e}");
    std::fs::write(&p, text.replace("gauge_m = 1.435", "gauge_m = 1.2")).unwrap();
    let e = ContactCase::read(&p)
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(e.contains("contact.rail.gauge_m"), "{e}");
}

/// Regression (limit cycle of the benchmark vehicle on S1002/UIC60 1:40 at every speed): near
/// the centred position each wheel touches the near-conformal rail head at two minima of the
/// gap inside one interference region, and one of them folds away (merges with the maximum
/// between them) as the wheelset moves laterally. Counting each minimum's full depth dropped a
/// loaded patch (~70 kN) at once, so the normal force was discontinuous in y: not a gradient
/// field, it can do net work around a closed (lateral, vertical) loop (a spurious energy
/// source for the hunting motion). The forces must be continuous in the pose.
///
/// Check: at the loaded height of the centred wheelset (axle load ≈ 110 kN), scan y over
/// ±2 mm in 5 µm steps with the wheelset at rest (pure elastic normal forces). Lipschitz bound
/// of a continuous Hertz field: dN/dy = 1.5 (N/δ) dδ/dy with N ≤ 1.1e5 N, δ ≥ 0.1 mm and
/// |dδ/dy| ≤ tan γ ≲ 0.1 on the tread gives ≤ 1.7e8 N/m, i.e. ≤ 830 N per step; the bound
/// below (2 kN on Fz and Fy, 1.5 kN·m on the roll moment, lever 0.75 m) leaves a factor ≈ 2.4
/// for the load shift between the two minima. The old search jumped by tens of kN.
#[test]
fn contact_forces_are_continuous_through_the_two_point_zone() {
    let m = model();
    let rc = rigid_contact(&m, 0.0, 0.0).unwrap();
    let track = StraightTrack {
        length: 100.0,
        rail_spacing: 1.5,
    };
    let eval_at = |y: f64, z: f64| {
        let state = resting(y, 0.0, z, 0.0);
        m.evaluate(&ContactQuery {
            track: &track,
            rails: &RigidRails,
            wheelset: 0,
            s_hint: 10.0,
            state: &state,
            t: 0.0,
        })
        .unwrap()
    };
    // Height carrying the benchmark axle load 2·54.5 kN at y = 0 (bisection).
    let (mut lo, mut hi) = (rc.height - 1e-3, rc.height);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if eval_at(0.0, mid).force.z > 1.09e5 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let z = 0.5 * (lo + hi);
    let eval = |y: f64| eval_at(y, z);
    let h = 5e-6;
    let n = 400;
    let mut prev = eval(-(n as f64) * h);
    let (mut jz, mut jy, mut jm) = (0.0f64, 0.0f64, 0.0f64);
    for k in -n + 1..=n {
        let cur = eval(k as f64 * h);
        jz = jz.max((cur.force.z - prev.force.z).abs());
        jy = jy.max((cur.force.y - prev.force.y).abs());
        jm = jm.max((cur.moment.x - prev.moment.x).abs());
        prev = cur;
    }
    println!("largest step over 5 µm: Fz {jz:.0} N, Fy {jy:.0} N, Mx {jm:.0} N·m");
    assert!(
        jz < 2e3 && jy < 2e3 && jm < 1.5e3,
        "Fz {jz} Fy {jy} Mx {jm}"
    );
}

/// Regression (Alfa Pendular-like trailer hopping at axle 3, Iberian gauge): S1002 (r0 0.445 m,
/// flange back 1.592 m) on UIC60 1:20, gauge 1.668 m, rail spacing 1.7 m, wheelset yawed
/// 5.1 mrad and pressed ~0.2 mm into the left rail's gauge corner — the pose of the run. The
/// S1002 flange-root circle (R13, section D) and the UIC60 gauge-corner circle (R13) are
/// conformal, so the gap is level within µm over a 4–5 mm wide valley (contact angle 40°–69°):
/// the lowest point used to jump across it within 2 µm of lateral shift and the left wheel's
/// force with it (by ~280 kN). Scan y over 6.80–7.10 mm in 2 µm steps at rest (elastic forces).
/// Bound on a continuous field per 2 µm step: Hertz part 1.5 (N/δ)|dδ/dy|·Δy with N ≤ 3e5 N,
/// δ ≥ 0.1 mm, |dδ/dy| ≤ 1 gives ≤ 9 kN; rotation of the normal N·|dγ/dy|·Δy with the contact
/// angle crossing the 29° valley over ≥ 40 µm (checked below) gives ≤ 3.8 kN; so 15 kN.
///
/// The lowest-point contact jumped by 294.9 kN at y = 6.954 mm; the valley-centroid contact
/// point of conformal valleys (model docs, step 6) makes the field continuous.
#[test]
fn contact_force_is_continuous_across_the_conformal_flange_root() {
    let mut cfg = ContactModelConfig::manchester();
    cfg.wheel.nominal_radius_m = 0.445;
    cfg.wheel.flange_back_distance_m = 1.592;
    cfg.rail.inclination = 0.05;
    cfg.rail.gauge_m = 1.668;
    let m = cfg.build(std::path::Path::new(".")).unwrap();
    let track = StraightTrack {
        length: 100.0,
        rail_spacing: 1.7,
    };
    let left_force = |y: f64| {
        let state = resting(y, 5.1e-3, 0.444745, 1.0e-4);
        let res = m
            .evaluate(&ContactQuery {
                track: &track,
                rails: &RigidRails,
                wheelset: 0,
                s_hint: 10.0,
                state: &state,
                t: 0.0,
            })
            .unwrap();
        let mut f = Vector3::zeros();
        let mut gmax = 0.0f64;
        for p in res.patches[..2].iter().flatten() {
            f += p.force_on_wheel;
            gmax = gmax.max(p.contact_angle);
        }
        (f, gmax)
    };
    let h = 2e-6;
    let (mut prev, _) = left_force(6.80e-3);
    let (mut jump, mut at) = (0.0f64, 0.0);
    let (mut g_lo, mut g_hi) = (f64::INFINITY, 0.0f64);
    // Shifts where the flange contact angle last was below 40° and first above 69°.
    let (mut y_below, mut y_above) = (f64::NAN, f64::NAN);
    for k in 1..=150 {
        let y = 6.80e-3 + h * k as f64;
        let (cur, g) = left_force(y);
        let d = (cur - prev).norm();
        if d > jump {
            (jump, at) = (d, y);
        }
        g_lo = g_lo.min(g);
        g_hi = g_hi.max(g);
        if g.to_degrees() < 40.0 {
            y_below = y;
        }
        if g.to_degrees() > 69.0 && y_above.is_nan() {
            y_above = y;
        }
        prev = cur;
    }
    println!(
        "largest change of the left wheel force per 2 µm: {:.1} kN at y = {:.3} mm; \
         flange contact angle {:.1}°–{:.1}°, from 40° to 69° over y = {:.3}–{:.3} mm",
        jump * 1e-3,
        at * 1e3,
        g_lo.to_degrees(),
        g_hi.to_degrees(),
        y_below * 1e3,
        y_above * 1e3
    );
    // The scan must actually cross the valley (else the test proves nothing), and the
    // premise of the bound: the 29° crossing takes at least 40 µm of shift.
    assert!(g_lo.to_degrees() < 42.0 && g_hi.to_degrees() > 66.0);
    assert!(
        y_above - y_below >= 40e-6,
        "valley crossed over {y_below}–{y_above}"
    );
    assert!(
        jump < 15e3,
        "left wheel force jumps by {jump} N at y = {at}"
    );
}

/// S1002 on UIC60 1:40, standard gauge (the benchmark vehicle's contact): a quasi-static sweep
/// of the lateral shift y = 4–7 mm through the tread → flange two-point zone (the flange patch
/// appears near 4.4 mm, the tread patch unloads near 5.2 mm) and on through the flange root
/// (the flange contact angle rises gradually from 16° to ≈ 45°, then to 70° within a few µm
/// near 6.25 mm, where the S1002 flange root and the UIC60 gauge corner are conformal). Pose at each y: the rigid contact (height and roll
/// with both wheels just touching) pressed down by 80 µm (tread loads ≈ 60 kN, as in the
/// benchmark), at rest (elastic forces), yaw 0 and 2.4 mrad per mm of shift. The coupled
/// co-simulation has to cross this zone, so every patch force must be a continuous function
/// of the pose: a patch appears and vanishes with zero force (Hertz, N ∝ δ^1.5), no patch
/// flickers, and no force jumps.
///
/// Method: 1 µm steps. Every step that changes a patch force by more than 1 kN, and every
/// step where a patch appears or vanishes (an absent patch counts as zero force), is halved
/// 20 times, keeping the half with the larger change of that patch's force. A jump keeps its
/// size under halving; a continuous field's change over the final 1e-12 m is below 1 N unless
/// its slope exceeds 1e12 N/m (a force change of 1e9 N per mm, far above any contact
/// stiffness, ~1e9 N/m). So: each halved change < 1 N, and each patch slot changes between
/// absent and present at most once over the sweep. The lowest-point contact jumped by
/// 69 kN (yaw 0) at the flange root.
#[test]
fn patch_forces_are_continuous_through_the_tread_flange_transition() {
    let m = model();
    let track = StraightTrack {
        length: 100.0,
        rail_spacing: 1.5,
    };
    let dz = 8e-5;
    for yaw_per_m in [0.0, 2.4] {
        let forces = |y: f64| -> [Option<Vector3<f64>>; 4] {
            let yaw = yaw_per_m * y;
            let rc = rigid_contact(&m, y, yaw).unwrap();
            let state = resting(y, yaw, rc.height - dz, rc.roll);
            let res = m
                .evaluate(&ContactQuery {
                    track: &track,
                    rails: &RigidRails,
                    wheelset: 0,
                    s_hint: 10.0,
                    state: &state,
                    t: 0.0,
                })
                .unwrap();
            res.patches.map(|p| p.map(|p| p.force_on_wheel))
        };
        let change = |a: Option<Vector3<f64>>, b: Option<Vector3<f64>>| {
            (a.unwrap_or_else(Vector3::zeros) - b.unwrap_or_else(Vector3::zeros)).norm()
        };
        let h = 1e-6;
        let (y0, n) = (4e-3, 3000);
        let mut prev = forces(y0);
        let mut events = [0usize; 4];
        let mut max_step = [0.0f64; 4];
        let (mut refined, mut worst) = (0usize, 0.0f64);
        for k in 1..=n {
            let y = y0 + h * k as f64;
            let cur = forces(y);
            for slot in 0..4 {
                let d = change(prev[slot], cur[slot]);
                max_step[slot] = max_step[slot].max(d);
                let event = prev[slot].is_some() != cur[slot].is_some();
                if event {
                    events[slot] += 1;
                    println!(
                        "yaw {yaw_per_m} mrad/mm: patch {slot} {} at y = {:.3} mm with {:.0} N",
                        if cur[slot].is_some() {
                            "appears"
                        } else {
                            "vanishes"
                        },
                        y * 1e3,
                        d
                    );
                }
                if !(event || d > 1e3) {
                    continue;
                }
                refined += 1;
                let (mut a, mut b) = (y - h, y);
                let (mut fa, mut fb) = (prev[slot], cur[slot]);
                for _ in 0..20 {
                    let mid = 0.5 * (a + b);
                    let fm = forces(mid)[slot];
                    if change(fa, fm) >= change(fm, fb) {
                        (b, fb) = (mid, fm);
                    } else {
                        (a, fa) = (mid, fm);
                    }
                }
                let dh = change(fa, fb);
                worst = worst.max(dh);
                assert!(
                    dh < 1.0,
                    "yaw {yaw_per_m}: patch {slot} force jumps by {dh} N at y = {a} \
                     (step change {d} N)"
                );
            }
            prev = cur;
        }
        println!(
            "yaw {yaw_per_m} mrad/mm: largest 1 µm step per patch (left tread, left flange, \
             right tread, right flange) {:.0?} N; {refined} steps halved, largest change \
             over 1e-12 m {worst:.2e} N",
            max_step
        );
        // Not vacuous: the flange patch appears and the tread patch unloads on the left wheel,
        // and the flange root crossing is among the halved steps.
        assert_eq!(events[..2], [1, 1], "left wheel patch events {events:?}");
        assert!(events.iter().all(|&e| e <= 1), "patch flicker {events:?}");
        assert!(refined >= 3 && max_step[1] > 1e3);
    }
}
