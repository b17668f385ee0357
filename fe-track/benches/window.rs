//! Moving window vs full domain on the 1100 m curved track of thesis §3.5.2
//! (`configs/tracks/curved-thesis-approx.toml`, ≈ 209k DOF): the Case 1 run
//! (`configs/cases/curved-track-moving-loads.toml`: 8 wheels of 70 kN at 20 m/s, Δt = 1 ms,
//! static start) stepped with and without its `[solver.window]`. Reports set-up time, time per
//! step of each (the windowed one over a stretch that includes shifts, so their cost is
//! amortised in), and the ratio.
//!
//! Run: `cargo bench -p fe-track --bench window` (plain `main`, no criterion). Environment:
//! `FULL_STEPS` (default 40) and `WINDOW_STEPS` (default 3000).

use coupling::ContactLoad;
use fe_track::load_fe_case;
use fe_track::MovingLoads;
use fe_track::{Newmark, NewmarkParams};
use std::path::PathBuf;
use std::time::Instant;

fn steps_from_env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// What one configuration measured.
struct Measured {
    setup: f64,
    per_step: f64,
    active: usize,
    shifts: u64,
    /// Time of one co-simulation re-iteration (restore + step with the same loads) [s].
    per_reiteration: f64,
    /// Stored entries of the compact upper M/C pattern and of the factor L.
    mc_nnz: usize,
    factor_nnz: usize,
}

/// Build, initialise and step the case.
fn measure(window: bool, steps: u64) -> Measured {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../configs/cases/curved-track-moving-loads.toml");
    let case = load_fe_case(&path).expect("case");
    let body = case.file.body.clone();
    let params = NewmarkParams {
        window: if window { body.solver.window } else { None },
        ..body.solver
    };
    assert!(
        !window || params.window.is_some(),
        "the case has no [solver.window]"
    );
    let geometry = case.model.geometry.clone();
    let t = Instant::now();
    let mut nm = Newmark::new(case.model, params).expect("solver");
    let mut src = MovingLoads::new(body.loads.clone(), vec![], geometry);
    let l0: Vec<ContactLoad> = (0..src.loads.len()).map(|i| src.load_at(i, 0.0)).collect();
    nm.initialise_static(&l0).expect("static start");
    nm.advance(&mut src).expect("warm-up");
    let setup = t.elapsed().as_secs_f64();
    let t = Instant::now();
    for _ in 0..steps {
        nm.advance(&mut src).expect("step");
    }
    let per_step = t.elapsed().as_secs_f64() / steps as f64;
    let shifts = nm.window_stats().map_or(0, |w| w.shifts);
    // Co-simulation re-iterations: roll back to the checkpoint and redo the step.
    let t1 = nm.time() + nm.params().time_step;
    let loads: Vec<ContactLoad> = (0..src.loads.len()).map(|i| src.load_at(i, t1)).collect();
    nm.ensure_window_for_loads(&loads).expect("window");
    let cp = nm.checkpoint();
    let reps = (steps / 4).max(5);
    let t = Instant::now();
    for _ in 0..reps {
        nm.restore(&cp).expect("restore");
        nm.step(&loads).expect("step");
    }
    let per_reiteration = t.elapsed().as_secs_f64() / reps as f64;
    Measured {
        setup,
        per_step,
        active: nm.active_dof_count(),
        shifts,
        per_reiteration,
        mc_nnz: nm.mass_damping_nnz(),
        factor_nnz: nm.factor().factor_nnz(),
    }
}

fn main() {
    let (fs, ws) = (
        steps_from_env("FULL_STEPS", 40),
        steps_from_env("WINDOW_STEPS", 3000),
    );
    let w = measure(true, ws);
    let f = measure(false, fs);
    println!("fe-track moving-window benchmark (1100 m curved track, Case 1 loads, Δt = 1 ms)");
    for (name, m, n) in [("full domain  ", &f, fs), ("moving window", &w, ws)] {
        println!(
            "  {name}  {} DOF integrated; set-up {:.2} s; {:.3} ms per step ({n} steps, {} shifts); co-simulation re-iteration (restore + step) {:.3} ms; M/C upper nnz {}, factor nnz {}",
            m.active,
            m.setup,
            m.per_step * 1e3,
            m.shifts,
            m.per_reiteration * 1e3,
            m.mc_nnz,
            m.factor_nnz
        );
    }
    println!(
        "  ratio full / windowed per step  {:.1}",
        f.per_step / w.per_step
    );
}
