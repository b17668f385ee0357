//! # wheel-rail: wheel–rail contact for railsim
//!
//! - [`profile`]: S1002 (analytic), UIC60 (fitted circles), SIMPACK `.prw`/`.prr` and y–z table
//!   readers; C2 spline profiles with rail inclination.
//! - [`model`]: the online contact search for a wheelset on the rails of a
//!   [`track_geometry::RailGeometry`] (offset by a [`coupling::RailDeformation`]), up to two
//!   contacts per wheel; normal forces (Hertz + Lankarani–Nikravesh) and creep forces;
//!   [`WheelsetContactModel::evaluate`] of a [`ContactQuery`] is the API used by `mb-vehicle`.
//! - [`hertz`]: Hertz with exact elliptic integrals (AGM); [`creep`]: Kalker linear,
//!   Shen–Hedrick–Elkins, Polach 1999/2005.
//! - [`config`]: the serde `[contact]` configuration; [`tool`]: the `railsim contact` contact
//!   geometry pre-processor (Δr, equivalent conicity per EN 15302).
//!
//! Units are SI throughout (profile files in mm are converted on reading).

// Range checks are written `!(x > lo)` on purpose: they also reject NaN.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod config;
pub mod creep;
pub mod error;
pub mod hertz;
pub mod model;
pub mod profile;
pub mod spline;
pub mod tool;

pub use config::ContactModelConfig;
pub use creep::{CreepForces, CreepModel, Creepage, KalkerCoefficients, KalkerTable};
pub use error::ContactError;
pub use hertz::HertzShape;
pub use model::{
    ContactGeometry, ContactParams, ContactQuery, PatchResult, SectionHint, WheelGeometry,
    WheelsetContactModel, WheelsetContactResult, WheelsetState, MIN_CURVATURE_RATIO,
};
pub use profile::{RailProfile, WheelProfile};

/// `x^1.5` for `x ≥ 0` as `x·√x` (a square root instead of `powf`; within an ulp or two of it).
#[inline]
pub(crate) fn pow_1_5(x: f64) -> f64 {
    x * x.sqrt()
}

/// `√(x² + y²)` without `hypot`'s overflow guard (creepages and forces here are far from
/// 1e±150; a square root instead of a libm call).
#[inline]
pub(crate) fn norm2(x: f64, y: f64) -> f64 {
    (x * x + y * y).sqrt()
}
