//! Physics of the coupled run with the real solvers (quickstart track and vehicle), checked
//! against an independent computation: the FE static solver (`fe_track::newmark::Newmark::
//! initialise_static`, not used by the dynamic run after t0) under the loads of the run, and
//! the vehicle's weight from its masses. Also the one-way coupling mode (thesis §3.5.2 Case 2).
//! Every spawned process is killed on drop and every wait has a deadline.

use coupling::{
    AbortCode, ContactLoad, CouplingError, InitInfo, Participant, RailKinematics, Role, TrackSide,
    WindowCtx, MAX_CONTACT_POINTS,
};
use fe_track::{read_track_file, TrackModel};
use fe_track::{Newmark, NewmarkParams};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

mod common;
use common::*;

fn track_config() -> PathBuf {
    configs().join("tracks/quickstart-60m.toml")
}

/// The quickstart case with some lines replaced (`key =` prefix → new line), absolute paths.
fn case(dir: &Path, name: &str, set: &[(&str, &str)]) -> PathBuf {
    let text = std::fs::read_to_string(configs().join("cases/quickstart.toml")).unwrap();
    let mut out = String::new();
    for l in text.lines() {
        let mut l = l.replace("../", &format!("{}/", s(&configs())));
        if l.starts_with("name =") {
            l = format!("name = \"{name}\"");
        }
        for (k, v) in set {
            if l.starts_with(&format!("{k} =")) {
                l = format!("{k} = {v}");
            }
        }
        out.push_str(&l);
        out.push('\n');
    }
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, out).unwrap();
    p
}

/// `track.csv` rows: (window, wheel, patch) → (rail, s, force_z, sent z, absolute z).
type TrackRows = BTreeMap<(u64, u32, u32), (u32, f64, f64, f64, f64)>;

fn track_rows(dir: &Path) -> TrackRows {
    let text = std::fs::read_to_string(dir.join("track.csv")).unwrap();
    let mut it = text.lines();
    let h: Vec<&str> = it.next().unwrap().split(',').collect();
    let col = |n: &str| h.iter().position(|c| *c == n).unwrap();
    let (cw, cwh, cp, cr, cs, cf, cd, ca) = (
        col("window"),
        col("wheel"),
        col("patch"),
        col("rail"),
        col("s_m"),
        col("force_z_N"),
        col("displacement_z_m"),
        col("absolute_displacement_z_m"),
    );
    it.map(|l| {
        let f: Vec<&str> = l.split(',').collect();
        (
            (
                f[cw].parse().unwrap(),
                f[cwh].parse().unwrap(),
                f[cp].parse().unwrap(),
            ),
            (
                f[cr].parse().unwrap(),
                f[cs].parse().unwrap(),
                f[cf].parse().unwrap(),
                f[cd].parse().unwrap(),
                f[ca].parse().unwrap(),
            ),
        )
    })
    .collect()
}

/// An FE static solver on the quickstart track, built from its config (Δt only names the
/// Newmark constants; statics do not depend on it).
fn static_solver() -> Newmark {
    let p = track_config();
    let tc = read_track_file(&p).unwrap();
    let model = TrackModel::build(tc, p.parent().unwrap(), s(&p)).unwrap();
    Newmark::new(model, NewmarkParams::trapezoidal(2e-4)).unwrap()
}

/// The FE static rail kinematics at each load's point under gravity and `loads`.
fn static_under(nm: &mut Newmark, loads: &[ContactLoad]) -> Vec<RailKinematics> {
    nm.initialise_static(loads).unwrap();
    loads
        .iter()
        .map(|l| nm.rail_kinematics(&l.point).unwrap())
        .collect()
}

#[test]
fn static_start_has_no_transient_and_the_deflection_under_the_wheels_is_the_static_solution() {
    // 5 m/s for 0.2 s: the vehicle travels 1 m, half the length over which the static sag
    // re-appeared with the old t0-state reference. Sleeper passing at 5/0.6 = 8.3 Hz, below the
    // ~16 Hz bounce of the sleepers on the soft foundation (√(k/m), k = 3 MN/m, m ≈ 300 kg).
    let d = tempfile::tempdir().unwrap();
    let c = case(d.path(), "slow", &[("speed", "5.0"), ("windows", "1000")]);
    let o = d.path().join("o");
    let r = run_to_end(
        &["run", s(&c), "--out", s(&o), "--in-process"],
        Duration::from_secs(240),
    );
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let rows = track_rows(&o);
    let rec = coupling::Recording::read(&o.join("recording.rsrec")).unwrap();
    let init = &rec.header.initial_loads;
    let wheels: std::collections::BTreeSet<u32> = init.iter().map(|l| l.wheel).collect();
    assert_eq!(wheels.len(), 8, "8 wheels in contact at t0");
    let last = rec.frames.len() as u64 - 1;
    assert_eq!(last, 999);

    let mut nm = static_solver();
    // The t0 static deflection under each wheel (FE static solver, the vehicle's t0 loads).
    let st0 = static_under(&mut nm, init);
    let delta0: Vec<f64> = st0.iter().map(|k| k.displacement[2]).collect();
    let delta_mean = delta0.iter().sum::<f64>() / delta0.len() as f64;
    // Old reference, for comparison: the t0 equilibrium *state* at the wheels' points at the end.
    let end_loads = &rec.frames[last as usize].loads;
    let old_ref: Vec<f64> = end_loads
        .iter()
        .map(|l| {
            // The state under the t0 loads is still in `nm` (static_under above).
            nm.rail_kinematics(&l.point).unwrap().displacement[2]
        })
        .collect();
    // Sleeper-position variation of the static deflection: the same loads half a sleeper
    // spacing (0.3 m) further on.
    let shifted: Vec<ContactLoad> = init
        .iter()
        .map(|l| {
            let mut l = *l;
            l.point.s += 0.3;
            l
        })
        .collect();
    let st_sh = static_under(&mut nm, &shifted);
    // Slope of the t0 static deflection at each wheel (central difference, ±1 cm).
    nm.initialise_static(init).unwrap();
    let slope: Vec<f64> = init
        .iter()
        .map(|l| {
            let mut a = l.point;
            let mut b = l.point;
            a.s -= 0.01;
            b.s += 0.01;
            (nm.rail_kinematics(&b).unwrap().displacement[2]
                - nm.rail_kinematics(&a).unwrap().displacement[2])
                / 0.02
        })
        .collect();
    // Viscous lag of the foundation (Kelvin layer, τ = c/k = 31e3/3e6 s, Table C.3 values of
    // the quickstart track): to first order the deflection under a load moving at v is the
    // static one shifted by v·τ, i.e. it changes by v·τ·dw/ds. At 5 m/s that is ≈ 11 µm
    // (0.6 % of the deflection): front wheels of a bogie stand higher, rear ones lower. The
    // allowance is 3× that first-order estimate (the pad and sleeper layers and the inertia of
    // the sleepers add to the lag; measured: 1.9×).
    let (v, tau) = (5.0, 31e3 / 3e6);
    let lag = 3.0 * v * tau * slope.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let sleeper_var = st_sh
        .iter()
        .zip(&delta0)
        .map(|(k, d0)| (k.displacement[2] - d0).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "t0 static deflection under the wheels: mean {delta_mean:.4e} m, spread {:.3e} m; \
         sleeper-position variation {sleeper_var:.3e} m; lag allowance {lag:.3e} m",
        delta0.iter().cloned().fold(f64::MIN, f64::max)
            - delta0.iter().cloned().fold(f64::MAX, f64::min)
    );

    // (1) No start transient. The rail displacement the vehicle sees (`displacement_z_m`,
    // relative to its settle reference) starts at 0 and may vary only by the change of the
    // deflection under a moving wheel: the sleeper-position variation plus the viscous lag.
    let bound = sleeper_var + lag;
    let mut worst_sent = 0.0f64;
    // Vertical load per (window, wheel), summed over its patches.
    let mut wheel_load: BTreeMap<(u64, u32), f64> = BTreeMap::new();
    for ((w, wh, _), (_, _, fz, _, _)) in &rows {
        *wheel_load.entry((*w, *wh)).or_default() += fz;
    }
    let worst_load = wheel_load
        .iter()
        .map(|((_, wh), f)| ((f - wheel_load[&(0, *wh)]) / wheel_load[&(0, *wh)]).abs())
        .fold(0.0, f64::max);
    for ((w, wh, _), (_, _, _, sent, _)) in &rows {
        worst_sent = worst_sent.max(sent.abs());
        assert!(
            sent.abs() <= bound,
            "window {w} wheel {wh}: rail displacement seen by the vehicle {sent:.3e} m exceeds {bound:.3e} m"
        );
    }
    // The old t0-state reference would have shown the vehicle `abs − state_t0(s)`: the static
    // sag re-appearing as the wheels leave their t0 positions. It violates the bound.
    let old_worst = end_loads
        .iter()
        .zip(&old_ref)
        .map(|(l, r)| (rows[&(last, l.wheel, l.patch)].4 - r).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "max |displacement seen by the vehicle| {worst_sent:.3e} m (bound {bound:.3e} m; \
         old t0-state reference after 1 m: {old_worst:.3e} m); max wheel-load change {:.3} %",
        100.0 * worst_load
    );
    assert!(old_worst > 3.0 * bound, "{old_worst:.3e} vs {bound:.3e}");
    // Wheel loads stay at their t0 values to 2 %: a change of the deflection under a wheel by
    // the bound above (≈ 40 µm) changes its load by at most the primary-suspension force of
    // that change, ≈ 1.2 MN/m · 40 µm ≈ 50 N (0.1 %); the margin covers the sleeper-passing
    // response of the unsprung mass.
    assert!(worst_load < 0.02, "wheel load changed by {worst_load:.4}");

    // (2) Physics reference. At the windows below, the absolute rail deflection under each
    // wheel equals the FE static solution under that window's wheel loads (independent static
    // solve), up to the viscous-lag allowance above (the only first-order dynamic effect at
    // 5 m/s: the sleeper-passing excitation at 8.3 Hz is sub-resonant and acts on the 0.2 %
    // sleeper-position variation only) and the coupling tolerance (ε_d = 1e-8 m).
    for n in [250u64, 500, 999] {
        let loads = &rec.frames[n as usize].loads;
        let st = static_under(&mut nm, loads);
        for (l, k) in loads.iter().zip(&st) {
            let abs = rows[&(n, l.wheel, l.patch)].4;
            let err = (abs - k.displacement[2]).abs();
            eprintln!(
                "window {n} wheel {} patch {}: coupled {abs:.5e} m, static {:.5e} m, diff {:.2} %",
                l.wheel,
                l.patch,
                k.displacement[2],
                100.0 * err / k.displacement[2].abs()
            );
            assert!(
                err <= lag + 1e-8,
                "window {n} wheel {}: |{abs:.5e} − {:.5e}| > {lag:.3e} m",
                l.wheel,
                k.displacement[2]
            );
        }
        // The wheels carry the vehicle's weight: Σ vertical wheel loads = m·g (from the
        // vehicle's masses), to 0.5 % (vertical accelerations of the car at 5 m/s on a
        // uniform track are below 0.05 m/s²).
        let sum: f64 = loads.iter().map(|l| -l.force[2]).sum();
        let weight = vehicle_weight(&c);
        eprintln!("window {n}: Σ wheel loads {sum:.1} N, weight {weight:.1} N");
        assert!(((sum - weight) / weight).abs() < 0.005, "{sum} vs {weight}");
    }
}

/// The vehicle's weight m·g [N] from its model (8 × the static wheel load = Σ masses · 9.81).
fn vehicle_weight(case: &Path) -> f64 {
    let lc = orchestrator::LoadedCase::load(case).unwrap();
    let v = lc.mb_vehicle_side(None).unwrap();
    8.0 * v.sim().static_wheel_load()
}

/// A track that never deforms: zero rail kinematics at every load point.
struct RigidTrack {
    track_hash: [u8; 32],
    dt: f64,
    windows: u64,
}

impl Participant for RigidTrack {
    fn name(&self) -> &str {
        "rigid-track"
    }
    fn announce(&mut self) -> Result<(Role, InitInfo), CouplingError> {
        Ok((
            Role::Track,
            InitInfo {
                track_hash: self.track_hash,
                time_step: self.dt,
                windows: self.windows,
                max_points: MAX_CONTACT_POINTS as u32,
                ..Default::default()
            },
        ))
    }
    fn accept(&mut self, _: &InitInfo) -> Result<(), CouplingError> {
        Ok(())
    }
    fn converged(&mut self, _: u64) -> Result<(), CouplingError> {
        Ok(())
    }
    fn abort(&mut self, _: AbortCode, _: &str) {}
}

impl TrackSide for RigidTrack {
    fn initial_loads(&mut self, _: &[ContactLoad]) -> Result<(), CouplingError> {
        Ok(())
    }
    fn solve(
        &mut self,
        _: &WindowCtx,
        loads: &[ContactLoad],
        out: &mut Vec<RailKinematics>,
    ) -> Result<f64, CouplingError> {
        out.clear();
        out.resize(loads.len(), RailKinematics::default());
        Ok(0.0)
    }
}

#[test]
fn one_way_run_replays_bit_for_bit_and_its_vehicle_runs_on_rigid_rails() {
    let d = tempfile::tempdir().unwrap();
    let c = case(
        d.path(),
        "oneway",
        &[("windows", "150"), ("mode", "\"one_way\"")],
    );
    let dl = Duration::from_secs(240);
    // The one-way run, two processes.
    let o1 = d.path().join("oneway");
    let r = run_to_end(&["run", s(&c), "--out", s(&o1)], dl);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let log = std::fs::read_to_string(o1.join("coupling.csv")).unwrap();
    assert_eq!(log.lines().count(), 151);
    // One pass per window; the track is loaded (its rail deflects).
    assert!(log
        .lines()
        .skip(1)
        .all(|l| l.split(',').nth(2) == Some("1")));
    let rows = track_rows(&o1);
    assert!(
        rows.values().all(|r| r.4 < -1e-3),
        "rail deflected under every wheel"
    );

    // Case 2: replay of the recording reproduces the one-way run's FE outputs bit for bit.
    let rc = d.path().join("replay.toml");
    std::fs::write(
        &rc,
        format!(
            "[case]\nname = \"replay\"\nkind = \"replay\"\n[replay]\nrecording = \"{}\"\n\
             [track]\nsolver = \"fe-track\"\nconfig = \"{}\"\n",
            s(&o1.join("recording.rsrec")),
            s(&track_config())
        ),
    )
    .unwrap();
    let o2 = d.path().join("replay");
    let r = run_to_end(&["replay", s(&rc), "--out", s(&o2)], dl);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    assert!(
        std::fs::read(o1.join("track.csv")).unwrap()
            == std::fs::read(o2.join("track.csv")).unwrap(),
        "replayed FE outputs differ from the one-way run's"
    );

    // The vehicle of the one-way run equals the vehicle on rigid rails: the same vehicle
    // side, driven in explicit mode against a track that never deforms.
    let lc = orchestrator::LoadedCase::load(&c).unwrap();
    let o3 = d.path().join("rigid");
    std::fs::create_dir_all(&o3).unwrap();
    let mut v = lc.mb_vehicle_side(Some(&o3)).unwrap();
    let geo = track_geometry::GeometryConfig::from_track_file(&track_config())
        .unwrap()
        .track_geometry(&configs().join("tracks"))
        .unwrap();
    let mut cfg = lc.run_coupling().unwrap();
    cfg.mode = coupling::CouplingMode::Explicit;
    cfg.predictor = coupling::Predictor::Zero;
    let mut t = RigidTrack {
        track_hash: track_geometry::RailGeometry::digest(&geo),
        dt: cfg.time_step,
        windows: cfg.windows,
    };
    coupling::run_coupled(
        &cfg,
        &mut t,
        &mut v,
        &coupling::DriverOutputs::default(),
        &mut |_| {},
    )
    .unwrap();
    drop(v);
    assert!(
        std::fs::read(o1.join("vehicle.csv")).unwrap()
            == std::fs::read(o3.join("vehicle.csv")).unwrap(),
        "the one-way run's vehicle differs from the vehicle on rigid rails"
    );
}
