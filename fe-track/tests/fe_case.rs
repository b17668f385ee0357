//! The `fe` case: the shipped curved-track case validates (mesh on the 1100 m layout), and a
//! short moving-load run writes its run folder.

use fe_track::{load_fe_case, run_fe_case};
use std::path::PathBuf;

fn cases() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/cases")
}

#[test]
fn curved_case_validates() {
    let c = load_fe_case(&cases().join("curved-track-moving-loads.toml")).unwrap();
    assert_eq!(c.steps, 53_000);
    assert!(c.model.dof_count() > 200_000);
    assert_eq!(c.sleeper_nodes.len(), 8);
    assert!(c.file.body.solver.window.is_some());
}

#[test]
fn short_moving_load_run_writes_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let track =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/tracks/annex-c-thesis-fit.toml");
    // A 30 m copy of the Annex C track.
    let t = std::fs::read_to_string(&track)
        .unwrap()
        .replace("length = 500.0", "length = 30.0");
    std::fs::write(dir.path().join("short.toml"), t).unwrap();
    let case = dir.path().join("case.toml");
    std::fs::write(
        &case,
        r#"[case]
name = "short"
kind = "fe"
[track]
file = "short.toml"
[solver]
time_step = 1e-3
[run]
duration = 0.2
[[loads]]
rail = 0
start_s = 10.0
speed = 20.0
vertical = 1e5
lateral = 1e4
[output]
every = 2
vtk_every = 50
rail_points = [{ rail = 0, s = 12.0 }, { rail = 1, s = 12.0 }]
sleeper_points = [{ s = 12.0, node = 1 }]
"#,
    )
    .unwrap();
    let out = dir.path().join("out");
    let r = run_fe_case(&case, &out).unwrap();
    assert_eq!(r.steps, 200);
    let hist = std::fs::read_to_string(out.join("rail_history.csv")).unwrap();
    assert_eq!(hist.lines().count(), 1 + 1 + 100);
    assert!(hist
        .lines()
        .next()
        .unwrap()
        .starts_with("time_s,rail0_s12_ux_m"));
    let pvd = std::fs::read_to_string(out.join("track.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 4);
    for f in [
        "summary.json",
        "manifest.json",
        "loads.csv",
        "sleeper_history.csv",
        "mesh.json",
        "vtk/track_000200.vtu",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    // Order-of-magnitude check: one 100 kN wheel at 20 m/s (far below critical speed) deflects
    // the thesis-fit track by about the static amount, which the Winkler estimate of the
    // annex_c test puts near 3 mm for a wheelset of 112.5 kN wheels; accept 1.5–4 mm.
    assert!(
        r.rail_max_abs[2] > 1.5e-3 && r.rail_max_abs[2] < 4e-3,
        "{:?}",
        r.rail_max_abs
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["steps"], 200);
}
