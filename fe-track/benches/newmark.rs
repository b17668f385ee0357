//! Newmark benchmark on the Annex C 500 m track (thesis-fit reading): Δt = 1e-4 s, 8 moving wheel
//! loads at 20 m/s, 2000 steps. Reports mesh + assembly time, factorisation time, time per step,
//! the per-step time as a ratio to the memory-traffic floor (bytes of factor and matrices touched
//! per step ÷ copy bandwidth measured here by a large memcpy loop), and peak memory (VmHWM).
//!
//! Run: `cargo bench -p fe-track --bench newmark` (plain `main`, no criterion).

use fe_track::Mesh;
use fe_track::System;
use fe_track::{build_geometry, read_track_file, TrackModel};
use fe_track::{MovingLoad, MovingLoads};
use fe_track::{Newmark, NewmarkParams};
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

fn vm_hwm_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    s.lines()
        .find(|l| l.starts_with("VmHWM:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
}

/// Copy bandwidth [bytes/s], counting bytes read + bytes written, best of 5 copies of 256 MiB.
fn copy_bandwidth() -> f64 {
    let n = 32 << 20; // f64s = 256 MiB
    let src = vec![1.0f64; n];
    let mut dst = vec![0.0f64; n];
    let mut best = f64::MAX;
    for _ in 0..5 {
        let t = Instant::now();
        dst.copy_from_slice(black_box(&src));
        black_box(&mut dst);
        best = best.min(t.elapsed().as_secs_f64());
    }
    (2 * n * 8) as f64 / best
}

fn main() {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../configs/tracks/annex-c-thesis-fit.toml");
    let cfg = read_track_file(&path).expect("track config");
    cfg.validate("bench").expect("valid");
    let t = Instant::now();
    let geom = build_geometry(&cfg.geometry, path.parent().unwrap(), "bench").unwrap();
    let mesh = Mesh::build(&cfg, geom.as_ref(), "bench").unwrap();
    let t_mesh = t.elapsed().as_secs_f64();
    let t = Instant::now();
    let sys = System::assemble(&mesh);
    let t_asm = t.elapsed().as_secs_f64();
    drop((mesh, sys));
    let model = TrackModel::build(cfg, path.parent().unwrap(), "bench").unwrap();
    let n = model.dof_count();
    let nnz = model.system.nnz();
    let geometry = model.geometry.clone();
    let dt = 1e-4;
    let t = Instant::now();
    let mut nm = Newmark::new(model, NewmarkParams::trapezoidal(dt)).unwrap();
    let t_fact = t.elapsed().as_secs_f64();
    // 8 wheels: two 2-axle bogies, 2.5 m wheelbase, pivots 19 m apart, starting at s = 100 m.
    let axles = [0.0, 2.5, 19.0, 21.5];
    let loads: Vec<MovingLoad> = (0..8)
        .map(|i| MovingLoad {
            wheel: i as u32,
            rail: (i % 2) as u32,
            start_s: 140.0 - axles[i / 2],
            speed: 20.0,
            vertical: 80e3,
            lateral: 0.0,
            longitudinal: 0.0,
            offset: [0.0; 2],
        })
        .collect();
    let mut src = MovingLoads::new(loads, vec![], geometry);
    let steps = 2000;
    nm.advance(&mut src).unwrap(); // warm-up
    let t = Instant::now();
    for _ in 0..steps {
        nm.advance(&mut src).unwrap();
    }
    let per_step = t.elapsed().as_secs_f64() / steps as f64;
    // Bytes touched per step (one solve per step, the loads do not depend on the kinematics):
    // * the factor L: values (8 B) + row indices (4 B), read by the forward and the backward
    //   substitution;
    // * the compact upper M/C pattern of the fused SpMV: row index + two values per entry,
    //   plus column pointers;
    // * vector passes of n f64: forming x1, x2 (3 reads, 2 writes), the SpMV (gravity copy in,
    //   y read/write, x1/x2 by column and by row: 8), rhs = base (2), the solve's permutation in
    //   and out (4, plus two u32 index arrays ≈ 1) and the in-place substitutions on x (4), and
    //   the update of d, v, a with the divergence check (4 reads, 3 writes): 30 passes.
    let factor_bytes = nm.factor().solve_bytes();
    let mc_nnz = nm.mass_damping_nnz();
    let matrix_bytes = mc_nnz * (4 + 8 + 8) + (n + 1) * 4;
    let vector_bytes = 30 * n * 8;
    let bytes = factor_bytes + matrix_bytes + vector_bytes;
    // Peak memory of the solver, read before the 512 MiB copy-bandwidth buffers exist.
    let hwm_solver = vm_hwm_kib().unwrap_or(0);
    let bw = copy_bandwidth();
    let floor = bytes as f64 / bw;
    println!("fe-track Newmark benchmark (Annex C 500 m track, thesis-fit reading)");
    println!("  DOF count                 {n}");
    println!("  matrix nnz (full, M/C/K)  {nnz}; compact upper M/C used per step: {mc_nnz}");
    println!(
        "  factor nnz (L)            {} ({})",
        nm.factor().factor_nnz(),
        if nm.factor().is_supernodal() {
            "supernodal"
        } else {
            "simplicial"
        }
    );
    println!("  mesh build                {:.3} s", t_mesh);
    println!("  assembly (M, C, K)        {:.3} s", t_asm);
    println!("  factorisation of K̂        {:.3} s", t_fact);
    println!(
        "  time per step             {:.3} ms  ({} steps, Δt = {dt} s, 8 wheels at 20 m/s)",
        per_step * 1e3,
        steps
    );
    println!(
        "  bytes touched per step    {:.1} MB (factor {:.1}, matrices {:.1}, vectors {:.1})",
        bytes as f64 / 1e6,
        factor_bytes as f64 / 1e6,
        matrix_bytes as f64 / 1e6,
        vector_bytes as f64 / 1e6
    );
    println!(
        "  copy bandwidth            {:.2} GB/s (read + write)",
        bw / 1e9
    );
    println!("  memory-traffic floor      {:.3} ms", floor * 1e3);
    println!("  per-step / floor          {:.2}", per_step / floor);
    println!(
        "  peak memory (VmHWM)       {:.1} MiB before the copy test ({:.1} MiB after it)",
        hwm_solver as f64 / 1024.0,
        vm_hwm_kib().unwrap_or(0) as f64 / 1024.0
    );
    println!(
        "  final max |d_i|           {:.4e} (m or rad)",
        nm.displacement().iter().fold(0.0f64, |a, b| a.max(b.abs()))
    );
}
