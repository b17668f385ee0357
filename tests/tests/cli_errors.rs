//! End-to-end checks of the `railsim` binary's contract for bad input: exit code 2, and a
//! message that names the file and the field. Also: every shipped case validates.

use std::path::{Path, PathBuf};
use std::process::Command;

fn railsim() -> Command {
    Command::new(railsim_tests::bin("railsim"))
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// Copy `configs/` into a temporary folder so that a test can break one file.
fn configs_copy() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("temp dir");
    copy_tree(&repo().join("configs"), &dir.path().join("configs"));
    dir
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let p = e.path();
        if p.is_dir() {
            copy_tree(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

fn replace_in(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(
        text.contains(from),
        "{} does not contain {from:?}",
        path.display()
    );
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

/// Run `railsim validate CASE` and return (exit code, stderr).
fn validate(case: &Path) -> (i32, String) {
    let out = railsim()
        .arg("validate")
        .arg(case)
        .output()
        .expect("run railsim");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn every_shipped_case_validates() {
    let mut n = 0;
    for e in std::fs::read_dir(repo().join("configs/cases")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().and_then(|x| x.to_str()) != Some("toml") {
            continue;
        }
        // A replay case names the recording of an earlier run, which does not exist before
        // that run: its validation rightly fails here, so replay cases are checked elsewhere
        // (orchestrator/tests/cosim.rs runs the recording first).
        let text = std::fs::read_to_string(&p).unwrap();
        if text.contains("kind = \"replay\"") {
            continue;
        }
        let (code, err) = validate(&p);
        assert_eq!(code, 0, "{} does not validate: {err}", p.display());
        n += 1;
    }
    assert!(n >= 4, "expected the shipped cases, found {n}");
}

#[test]
fn missing_case_file_is_bad_input() {
    let (code, err) = validate(Path::new("no/such/case.toml"));
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no/such/case.toml"), "{err}");
}

#[test]
fn unknown_kind_is_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("c.toml");
    std::fs::write(&p, "[case]\nname = \"x\"\nkind = \"teleport\"\n").unwrap();
    let (code, err) = validate(&p);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("case.kind") && err.contains("teleport"),
        "{err}"
    );
}

#[test]
fn negative_pad_stiffness_names_file_and_field() {
    let dir = configs_copy();
    let track = dir.path().join("configs/tracks/annex-c-thesis-fit.toml");
    replace_in(&track, "vertical = 68e6", "vertical = -68e6");
    let case = dir
        .path()
        .join("configs/cases/annex-c-static-thesis-fit.toml");
    let (code, err) = validate(&case);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("annex-c-thesis-fit.toml"), "no file in: {err}");
    assert!(err.contains("pad"), "no field in: {err}");
}

#[test]
fn nan_density_is_bad_input() {
    let dir = configs_copy();
    let track = dir.path().join("configs/tracks/annex-c-thesis-fit.toml");
    replace_in(&track, "density = 7860.0", "density = nan");
    let case = dir
        .path()
        .join("configs/cases/annex-c-static-thesis-fit.toml");
    let (code, err) = validate(&case);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("density"), "no field in: {err}");
}

#[test]
fn unknown_key_is_bad_input() {
    let dir = configs_copy();
    let case = dir
        .path()
        .join("configs/cases/annex-c-static-thesis-fit.toml");
    replace_in(
        &case,
        "gravity = false",
        "gravity = false\ngravity_typo = 1",
    );
    let (code, err) = validate(&case);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("gravity_typo"), "no key in: {err}");
}

#[test]
fn contact_case_with_bad_friction_is_bad_input() {
    let dir = configs_copy();
    let case = dir.path().join("configs/cases/contact-s1002-uic60.toml");
    replace_in(&case, "coefficient = 0.3", "coefficient = -0.3");
    let (code, err) = validate(&case);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("friction"), "no field in: {err}");
}
