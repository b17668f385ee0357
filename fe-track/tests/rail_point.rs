//! Rail-point search and interpolation (eqs. 3.27–3.34) on a curved, canted track, and the
//! consistent nodal loads.

use coupling::RailPoint;
use fe_track::GeometryConfig;
use fe_track::{locate, search};
use fe_track::{node_values, solve_static, PointLoad, StaticOptions};
use fe_track::{read_track_file, TrackModel};
use rand::{Rng, SeedableRng};
use std::path::PathBuf;

fn curved_model() -> TrackModel {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/tracks/annex-c-thesis-fit.toml");
    let mut cfg = read_track_file(&path).unwrap();
    let layout: track_geometry::LayoutConfig = toml::from_str(
        r#"
        rail_spacing_m = 1.7
        sample_spacing_m = 0.5
        [[elements]]
        type = "straight"
        length_m = 6.0
        [[elements]]
        type = "clothoid"
        length_m = 12.0
        curvature_end_per_m = -0.01
        cant_end_m = 0.12
        [[elements]]
        type = "circular"
        length_m = 12.0
        curvature_per_m = -0.01
        cant_m = 0.12
        "#,
    )
    .unwrap();
    cfg.geometry = GeometryConfig::Layout { layout };
    cfg.segments[0].length = 30.0;
    cfg.gravity.enabled = false;
    TrackModel::build(cfg, path.parent().unwrap(), "curved test track").unwrap()
}

fn random_state(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.gen_range(-1e-3..1e-3)).collect()
}

/// A point at a node interpolates to the nodal value (ξ ∈ {0, 1}; shape functions are
/// interpolating), to rounding.
#[test]
fn point_at_node_gives_nodal_value() {
    let m = curved_model();
    let d = random_state(m.system.n, 1);
    for rail in 0..2u32 {
        let line = &m.mesh.rails[rail as usize];
        for k in [0usize, 7, 100, line.nodes.len() / 2, line.nodes.len() - 1] {
            let p = RailPoint {
                rail,
                _pad: 0,
                s: line.s[k],
                offset: [0.0; 2],
            };
            let loc = locate(&m.mesh, &m.system, m.geometry.as_ref(), &p, 0).unwrap();
            let u = loc.interpolate(&d);
            let nodal = node_values(&m.system, &d, line.nodes[k] as usize);
            for c in 0..6 {
                assert!(
                    (u[c] - nodal[c]).abs() < 1e-12,
                    "rail {rail} node {k} comp {c}: {} vs {}",
                    u[c],
                    nodal[c]
                );
            }
        }
    }
}

/// Virtual work: f·u_c + m·θ_c = (Nᵀ[f; m])·d for any state, to rounding (1e-12 relative), at
/// points inside elements and off the beam axis (head offsets).
#[test]
fn consistent_loads_satisfy_virtual_work() {
    let m = curved_model();
    let d = random_state(m.system.n, 2);
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for _ in 0..50 {
        let rail = rng.gen_range(0..2u32);
        let s = rng.gen_range(0.0..30.0);
        let p = RailPoint {
            rail,
            _pad: 0,
            s,
            offset: [rng.gen_range(-0.04..0.04), rng.gen_range(-0.1..0.0)],
        };
        let f = [
            rng.gen_range(-1e4..1e4),
            rng.gen_range(-1e4..1e4),
            rng.gen_range(-1e5..1e5),
        ];
        let mo = [
            rng.gen_range(-1e3..1e3),
            rng.gen_range(-1e3..1e3),
            rng.gen_range(-1e3..1e3),
        ];
        let loc = locate(&m.mesh, &m.system, m.geometry.as_ref(), &p, 0).unwrap();
        let u = loc.interpolate(&d);
        let lhs =
            f[0] * u[0] + f[1] * u[1] + f[2] * u[2] + mo[0] * u[3] + mo[1] * u[4] + mo[2] * u[5];
        let mut g = vec![0.0; m.system.n];
        loc.add_load(&f, &mo, &mut g);
        let rhs: f64 = g.iter().zip(&d).map(|(a, b)| a * b).sum();
        let scale: f64 = f.iter().chain(&mo).map(|x| x.abs()).sum::<f64>() * 1e-3;
        assert!((lhs - rhs).abs() < 1e-12 * scale, "{lhs} vs {rhs}");
    }
}

/// Continuity across element boundaries: on a smooth (static) displacement field, the
/// interpolation from the two elements meeting at a node agrees. With points 1e-7 m either side
/// the field itself changes by ≈ |u'|·2e-7; we bound the jump by 1e-6 of max |u|.
#[test]
fn interpolation_continuous_across_elements() {
    let m = curved_model();
    let k = m.mesh.sleeper_nearest(15.0).unwrap();
    let s_load = m.mesh.sleepers[k].s + 0.05;
    let loads: Vec<PointLoad> = (0..2)
        .map(|rail| PointLoad {
            point: RailPoint {
                rail,
                _pad: 0,
                s: s_load,
                offset: [0.0, 0.0],
            },
            force: [1e3, 2e4, -1e5],
            moment: [0.0; 3],
        })
        .collect();
    let r = solve_static(&m, &loads, &StaticOptions::default()).unwrap();
    let umax = r.rail_max_abs.iter().cloned().fold(0.0, f64::max);
    for rail in 0..2u32 {
        let line = &m.mesh.rails[rail as usize];
        for kk in (5..line.nodes.len() - 5).step_by(7) {
            let s = line.s[kk];
            let a = locate(
                &m.mesh,
                &m.system,
                m.geometry.as_ref(),
                &RailPoint {
                    rail,
                    _pad: 0,
                    s: s - 1e-7,
                    offset: [0.0; 2],
                },
                0,
            )
            .unwrap();
            let b = locate(
                &m.mesh,
                &m.system,
                m.geometry.as_ref(),
                &RailPoint {
                    rail,
                    _pad: 0,
                    s: s + 1e-7,
                    offset: [0.0; 2],
                },
                0,
            )
            .unwrap();
            assert_eq!(a.element + 1, b.element, "points straddle node {kk}");
            let (ua, ub) = (a.interpolate(&r.d), b.interpolate(&r.d));
            for c in 0..3 {
                assert!(
                    (ua[c] - ub[c]).abs() < 1e-6 * umax,
                    "rail {rail} node {kk} comp {c}"
                );
            }
        }
    }
}

/// The search starts from a hint and walks to the right element from anywhere.
#[test]
fn search_walks_from_any_hint() {
    let m = curved_model();
    let p = RailPoint {
        rail: 1,
        _pad: 0,
        s: 21.234,
        offset: [0.0; 2],
    };
    let ne = m.mesh.rails[1].beams.len();
    let e0 = locate(&m.mesh, &m.system, m.geometry.as_ref(), &p, 0).unwrap();
    for hint in [0, ne / 3, ne - 1] {
        let e = locate(&m.mesh, &m.system, m.geometry.as_ref(), &p, hint).unwrap();
        assert_eq!(e.element, e0.element);
        assert!((e.xi - e0.xi).abs() < 1e-12);
    }
    let off = RailPoint {
        rail: 0,
        _pad: 0,
        s: 31.0,
        offset: [0.0; 2],
    };
    assert!(locate(&m.mesh, &m.system, m.geometry.as_ref(), &off, 0).is_err());
}

/// Regression (thesis §3.5.2 Case 2 on the curved track stopped at window 13 872 with "rail
/// point off the track: rail 1, s = 315.1 m"): a point offset to the OUTSIDE of a kink between
/// two chord elements projects past the end of one element and before the start of the next,
/// and the walk of eqs. (3.32)–(3.33) stepped back and forth until it gave up. It must land on
/// the joint node, from either side and from any hint.
#[test]
fn search_lands_on_the_joint_outside_a_kink() {
    let m = curved_model();
    for rail in 0..2u32 {
        let line = &m.mesh.rails[rail as usize];
        let ne = line.beams.len();
        let mut checked = 0;
        for k in 1..ne {
            let p = |i: usize| m.mesh.nodes[line.nodes[i] as usize].position;
            let (a, b, c) = (p(k - 1), p(k), p(k + 1));
            let t1 = (b - a).normalize();
            let t2 = (c - b).normalize();
            let bend = t2 - t1; // points to the inside of the kink
            if bend.norm() < 1e-6 {
                continue; // straight part: no kink (κ·L < 1e-6)
            }
            // 5 cm to the outside: the gap is 0.05 · |bend| ≈ 0.05 · κ L wide (> 1e-9 tol.)
            let rc = b - bend.normalize() * 0.05;
            // the old walk oscillated here: past the end of k − 1, before the start of k
            assert!(t1.dot(&(rc - a)) > (b - a).norm() + 1e-9);
            assert!(t2.dot(&(rc - b)) < -1e-9);
            for hint in [0, k - 1, k, ne - 1] {
                let (e, xi) = search(&m.mesh, rail, &rc, hint)
                    .unwrap_or_else(|| panic!("rail {rail} kink {k} hint {hint}: not found"));
                let at = m.mesh.nodes[line.nodes[e] as usize].position
                    + (m.mesh.nodes[line.nodes[e + 1] as usize].position
                        - m.mesh.nodes[line.nodes[e] as usize].position)
                        * xi;
                assert!(
                    (at - b).norm() < 1e-12,
                    "rail {rail} kink {k} hint {hint}: {e} {xi}"
                );
            }
            checked += 1;
        }
        assert!(checked > 100, "only {checked} kinks on rail {rail}");
    }
}
