//! Golden digests: SHA-256 of every reproducible output of the shipped use cases.
//!
//! Recorded before the issue-11 restructuring, so that every move of code between crates is
//! shown to leave the tool's outputs byte-identical. Covered: the quickstart co-simulation (two
//! processes over iceoryx2 and in one process), a replay of its recording through the FE track,
//! a static case, the contact tool, a rigid-track vehicle run, a standalone moving-load FE run
//! and an assessment. `manifest.json` (wall times, absolute paths) and solver logs are left out,
//! and so are the wall-time columns of `coupling.csv` (`railsim_tests::deterministic_bytes`).
//!
//! A change that must alter an output re-records the digests with `RAILSIM_BLESS_GOLDEN=1` in a
//! commit whose message names the output and the reason.

use railsim_tests::{check_golden, digest_dir, railsim_ok, repo};
use std::path::Path;
use std::time::Duration;

/// Generous deadline for one run of a shipped case (the slowest takes about 10 s in release).
const DEADLINE: Duration = Duration::from_secs(600);

fn case(rel: &str) -> String {
    repo().join(rel).to_string_lossy().into_owned()
}

fn out_arg(dir: &Path) -> &str {
    dir.to_str().expect("UTF-8 temp path")
}

#[test]
fn quickstart_two_process_in_process_and_replay() {
    let tmp = tempdir("golden-quickstart");
    let two = tmp.join("two-process");
    let one = tmp.join("in-process");
    let qs = case("configs/cases/quickstart.toml");
    railsim_ok(&["run", &qs, "--out", out_arg(&two)], DEADLINE);
    railsim_ok(
        &["run", &qs, "--in-process", "--out", out_arg(&one)],
        DEADLINE,
    );

    // The replay case is written here because it names the recording just made.
    let replay_case = tmp.join("replay.toml");
    let track = case("configs/tracks/quickstart-60m.toml");
    std::fs::write(
        &replay_case,
        format!(
            "[case]\nname = \"golden-replay\"\nkind = \"replay\"\n\n[track]\nsolver = \"fe-track\"\n\
             config = {track:?}\n\n[replay]\nrecording = {:?}\n",
            two.join("recording.rsrec").to_string_lossy()
        ),
    )
    .unwrap();
    let rep = tmp.join("replay");
    railsim_ok(
        &["replay", out_arg(&replay_case), "--out", out_arg(&rep)],
        DEADLINE,
    );

    let a = digest_dir(&two, "quickstart");
    let b = digest_dir(&one, "quickstart");
    assert_eq!(a, b, "two-process and in-process outputs differ");
    let mut all = a;
    all.extend(digest_dir(&rep, "replay"));
    check_golden("quickstart", &all);
    let _ = std::fs::remove_dir_all(&tmp);
}

/// One single-case golden check: run `railsim SUB CASE --out TMP`, digest, compare.
fn single(name: &str, sub: &str, rel_case: &str) {
    let tmp = tempdir(&format!("golden-{name}"));
    let out = tmp.join("out");
    railsim_ok(&[sub, &case(rel_case), "--out", out_arg(&out)], DEADLINE);
    check_golden(name, &digest_dir(&out, name));
    let _ = std::fs::remove_dir_all(&tmp);
}

#[test]
fn static_case() {
    single(
        "static",
        "static",
        "configs/cases/annex-c-static-thesis-fit.toml",
    );
}

#[test]
fn contact_tool() {
    single(
        "contact",
        "contact",
        "configs/cases/contact-s1002-uic60.toml",
    );
}

#[test]
fn vehicle_run() {
    single(
        "vehicle",
        "vehicle",
        "configs/cases/vehicle-mbv1-straight.toml",
    );
}

#[test]
fn moving_load_fe_run() {
    single("moving-load", "fe", "tests/cases/moving-load-60m.toml");
}

#[test]
fn assessment() {
    single("assess", "assess", "configs/cases/assess-example.toml");
}

/// A fresh, empty folder under the system temp dir, unique to this process and name.
fn tempdir(name: &str) -> std::path::PathBuf {
    let d = std::env::temp_dir().join(format!("railsim-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
