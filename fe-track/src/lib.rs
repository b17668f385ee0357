//! fe-track: the flexible railway track of thesis chapter 3 (Annex A, Annex C) as linear finite
//! elements: pre-processor (mesh), elements, sparse assembly, static solve, Newmark time
//! integration, rail-point search and interpolation, moving loads, and the co-simulation hooks.
//!
//! Conventions (DESIGN.md §2): SI units; global frame right-handed with z up; nodes carry
//! `[ux, uy, uz, θx, θy, θz]` in the global frame; rail 0 is the left rail.
//!
//! Pipeline: [`config::TrackConfig`] (TOML, or [`annex_a`] text) → [`model::TrackModel::build`]
//! (geometry → [`mesh::Mesh`] → [`assembly::System`] with M, C, K) → [`statics::solve_static`]
//! or [`newmark::Newmark`], optionally on a moving active window around the loads
//! ([`window`], `[solver.window]` / `[track.cosim.window]`), with fixed-point histories written
//! by [`history`].
//!
//! Co-simulation hooks on [`newmark::Newmark`]: [`newmark::Newmark::step`] (exactly one Δt with
//! given contact loads), [`newmark::Newmark::checkpoint`] / [`newmark::Newmark::checkpoint_into`]
//! / [`newmark::Newmark::restore`] (state d, v, a and the step index),
//! [`newmark::Newmark::rail_kinematics`] (displacement, rotation, velocity at a rail point),
//! [`newmark::Newmark::initialise_static`], and the one load trait [`newmark::LoadSource`] that
//! moving loads ([`moving::MovingLoads`]), recordings and the co-simulation implement.
//!
//! Modelling choices stated once: rail ends are free by default (`rail_ends = "clamped"` fixes
//! the end nodes); the pads join coincident rail and rail-seat nodes, so a purely vertical load on
//! a straight symmetric track gives exactly zero lateral displacement (the thesis reports
//! 44.9 µm, which needs an offset between rail and sleeper axes that Annex A does not define);
//! Rayleigh damping is `C = αM + βK` (see [`element::rayleigh`]).

pub mod annex_a;
pub mod assembly;
pub mod case;
pub mod config;
pub mod cosim;
pub mod element;
pub mod error;
pub mod factor;
pub mod fe_case;
pub mod history;
pub mod mesh;
pub mod model;
pub mod moving;
pub mod newmark;
pub mod rail_point;
pub mod static_case;
pub mod statics;
pub mod vtk;
pub mod window;

pub use error::{FeError, Result};
