//! Helpers shared by the orchestrator's process-level tests: run `railsim` to its end under a
//! deadline (killed and reaped on any exit path), paths.
#![allow(dead_code)] // each test crate uses its own subset

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

pub const RAILSIM: &str = env!("CARGO_BIN_EXE_railsim");

/// Kills and reaps the child on drop.
pub struct Guard(pub Option<Child>);

impl Drop for Guard {
    fn drop(&mut self) {
        if let Some(c) = self.0.as_mut() {
            let _ = c.kill();
            let _ = c.wait();
        }
    }
}

/// Run `railsim ARGS` to its end; panics if it runs longer than `deadline`.
pub fn run_to_end(args: &[&str], deadline: Duration) -> Output {
    let c = Command::new(RAILSIM)
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn railsim");
    let mut g = Guard(Some(c));
    let t0 = Instant::now();
    loop {
        if let Ok(Some(_)) = g.0.as_mut().unwrap().try_wait() {
            break;
        }
        assert!(
            t0.elapsed() < deadline,
            "railsim did not exit within {deadline:?}"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    g.0.take().unwrap().wait_with_output().expect("output")
}

/// A path as `&str`.
pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The repository's `configs/` folder.
pub fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs")
}
