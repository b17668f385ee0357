//! The one rail frame type, the one rail geometry trait both solvers use, the exact straight
//! track, and the geometry digest the co-simulation handshake compares.

use nalgebra::Vector3;
use sha2::{Digest, Sha256};

/// The pose of a rail (or of the centreline) at one cross-section: a row of thesis Annex A,
/// Table A.1.
///
/// Conventions (DESIGN.md §2): global frame right-handed with z up; `t` is the unit tangent of
/// the rail in the direction of increasing s, `n` the unit lateral vector pointing to the
/// **left**, `b = t × n` the unit "up" binormal, tilted by the cant. For a rail, `position` is the
/// rail reference point (rail axis at top-of-rail height) at the cross-section of centreline arc
/// length `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RailFrame {
    /// Centreline arc length of the cross-section \[m\].
    pub s: f64,
    /// Global position of the reference point \[m\].
    pub position: Vector3<f64>,
    /// Unit tangent (direction of increasing s).
    pub t: Vector3<f64>,
    /// Unit lateral vector, pointing left, orthogonal to `t`.
    pub n: Vector3<f64>,
    /// Unit binormal `t × n`, pointing up.
    pub b: Vector3<f64>,
}

/// Where the rails are: what the FE pre-processor meshes (thesis §3.3) and what the wheel-rail
/// contact search projects the wheels onto.
///
/// Implemented by the Table A.1 database [`TrackGeometry`](crate::TrackGeometry) and by the
/// exact [`StraightTrack`]. Rail 0 is the left rail and rail 1 the right one.
pub trait RailGeometry: std::fmt::Debug + Send + Sync {
    /// Centreline length \[m\].
    fn length(&self) -> f64;

    /// Distance between the two rail reference points \[m\].
    fn rail_spacing(&self) -> f64;

    /// Frame of rail `rail` (0 left, 1 right) at centreline arc length `s` \[m\].
    fn rail_frame(&self, rail: u32, s: f64) -> RailFrame;

    /// Frame of the track centreline at `s` \[m\].
    fn centreline_frame(&self, s: f64) -> RailFrame;

    /// The cross-section of rail `rail` whose normal plane contains the global point `p`, i.e.
    /// the frame at the root `s` of `(p − P(s))·t(s) = 0`, searching from the centreline arc
    /// length `s_hint`.
    fn section_near(&self, rail: u32, p: &Vector3<f64>, s_hint: f64) -> RailFrame;

    /// The geometry digest of `self` ([`geometry_digest`]).
    fn digest(&self) -> [u8; 32] {
        geometry_digest(self)
    }
}

/// Spacing of the canonical cross-sections of [`geometry_digest`] \[m\].
pub const DIGEST_SECTION_SPACING_M: f64 = 0.25;

/// Resolution of [`geometry_digest`]: lengths are rounded to this many metres (1 nm) and the
/// components of the unit vectors to this fraction.
pub const DIGEST_RESOLUTION: f64 = 1e-9;

/// SHA-256 digest of the rails of a geometry, as the co-simulation handshake compares them.
///
/// Hashed: a version tag, the length and the rail spacing, and at the canonical cross-sections
/// `s_k = min(k·Δ, length)` (Δ = [`DIGEST_SECTION_SPACING_M`], the last one at the track end)
/// the frame of each rail, [`RailGeometry::rail_frame`] (position, t, n, b): the very queries
/// the FE mesh and the contact search make. Every number is rounded to an integer multiple of
/// [`DIGEST_RESOLUTION`] (1 nm for lengths) first, so the digest describes the rails and not
/// their representation: the exact [`StraightTrack`] and the sampled
/// [`TrackGeometry::straight`](crate::TrackGeometry::straight) of the same length and spacing,
/// whose positions differ by rounding (~1e-14 m), have the same digest. Design values given in
/// decimal metres sit on whole nanometres, half a nanometre from a rounding boundary. Two
/// geometries whose rails differ by more than about a nanometre at a canonical section have
/// different digests.
pub fn geometry_digest<G: RailGeometry + ?Sized>(g: &G) -> [u8; 32] {
    // Saturating cast: non-finite values map to fixed integers, so the digest stays defined.
    fn q(x: f64) -> [u8; 8] {
        ((x / DIGEST_RESOLUTION).round() as i64).to_le_bytes()
    }
    let mut h = Sha256::new();
    h.update(b"railsim rail geometry digest v1\n");
    let length = g.length();
    h.update(q(length));
    h.update(q(g.rail_spacing()));
    let count = if length > 0.0 && length.is_finite() {
        (length / DIGEST_SECTION_SPACING_M).ceil() as u64
    } else {
        0
    };
    h.update(count.to_le_bytes());
    for k in 0..=count {
        let s = (k as f64 * DIGEST_SECTION_SPACING_M).min(length);
        for rail in 0..2 {
            let f = g.rail_frame(rail, s);
            for v in [f.position, f.t, f.n, f.b] {
                for x in v.iter() {
                    h.update(q(*x));
                }
            }
        }
    }
    h.finalize().into()
}

/// A straight, level track along global +x from the origin, evaluated exactly: rail 0 (left)
/// at `y = +rail_spacing/2`, rail 1 at `−rail_spacing/2`, rail tops at `z = 0`, `s = x`,
/// `t = x̂`, `n = ŷ`, `b = ẑ`. The frames extend beyond `[0, length]` along the same line.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StraightTrack {
    /// Centreline length \[m\], > 0.
    pub length: f64,
    /// Distance between the two rail reference points \[m\], > 0 (e.g. 1.5).
    pub rail_spacing: f64,
}

impl StraightTrack {
    fn frame(&self, s: f64, y: f64) -> RailFrame {
        RailFrame {
            s,
            position: Vector3::new(s, y, 0.0),
            t: Vector3::x(),
            n: Vector3::y(),
            b: Vector3::z(),
        }
    }

    fn rail_y(&self, rail: u32) -> f64 {
        let side = if rail == 0 { 0.5 } else { -0.5 };
        side * self.rail_spacing
    }
}

impl RailGeometry for StraightTrack {
    fn length(&self) -> f64 {
        self.length
    }

    fn rail_spacing(&self) -> f64 {
        self.rail_spacing
    }

    fn rail_frame(&self, rail: u32, s: f64) -> RailFrame {
        self.frame(s, self.rail_y(rail))
    }

    fn centreline_frame(&self, s: f64) -> RailFrame {
        self.frame(s, 0.0)
    }

    /// Exact: the section of `p` is at `s = p.x`.
    fn section_near(&self, rail: u32, p: &Vector3<f64>, _s_hint: f64) -> RailFrame {
        self.rail_frame(rail, p.x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::TrackGeometry;

    #[test]
    fn exact_and_sampled_straight_tracks_have_the_same_digest() {
        for (len, w) in [(60.0, 1.5), (60.0, 1.7), (123.4, 1.435), (0.3, 1.5)] {
            let exact = StraightTrack {
                length: len,
                rail_spacing: w,
            };
            let sampled = TrackGeometry::straight(len, w);
            assert_eq!(
                exact.digest(),
                sampled.digest(),
                "length {len}, spacing {w}"
            );
        }
    }

    #[test]
    fn other_rails_other_digest() {
        let a = StraightTrack {
            length: 60.0,
            rail_spacing: 1.5,
        };
        let longer = StraightTrack { length: 60.25, ..a };
        let wider = StraightTrack {
            rail_spacing: 1.500_000_01,
            ..a
        };
        assert_eq!(a.digest(), a.digest());
        assert_ne!(a.digest(), longer.digest());
        assert_ne!(a.digest(), wider.digest());
        let curved: crate::LayoutConfig = toml::from_str(
            r#"
            rail_spacing_m = 1.5
            elements = [
              { type = "straight", length_m = 30.0 },
              { type = "circular", length_m = 30.0, curvature_per_m = 1e-4 },
            ]
            "#,
        )
        .expect("layout");
        let curved = TrackGeometry::from_layout(&curved).expect("track");
        assert_ne!(a.digest(), curved.digest());
    }

    #[test]
    fn straight_track_section_is_exact() {
        let g = StraightTrack {
            length: 10.0,
            rail_spacing: 1.5,
        };
        let f = g.section_near(1, &Vector3::new(3.25, -0.7, 0.46), 0.0);
        assert_eq!(f.s, 3.25);
        assert_eq!(f.position, Vector3::new(3.25, -0.75, 0.0));
        assert_eq!(
            g.centreline_frame(2.0).position,
            Vector3::new(2.0, 0.0, 0.0)
        );
    }
}
