//! What a contact evaluation is asked: the wheelset, its state, the rails, the time.

use coupling::RailDeformation;
use nalgebra::{Matrix3, Vector3};

/// The kinematic state of a wheelset (global frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelsetState {
    /// Position of the wheelset centre (middle of the axle) [m].
    pub position: Vector3<f64>,
    /// Rotation body → global (body x forward, y left, z up; the axle along body y).
    pub rotation: Matrix3<f64>,
    /// Velocity of the centre [m/s].
    pub velocity: Vector3<f64>,
    /// Total angular velocity (including the spin), global [rad/s].
    pub omega: Vector3<f64>,
}

/// One contact query: which wheelset, in which state, on which rails, at what time.
///
/// `G` is the undeformed rail geometry (a [`track_geometry::RailGeometry`]:
/// `track_geometry::TrackGeometry` or the exact `track_geometry::StraightTrack`).
pub struct ContactQuery<'a, G: ?Sized> {
    /// The undeformed rails.
    pub track: &'a G,
    /// The rail deformation: the rails' motion at a rail point and time.
    pub rails: &'a dyn RailDeformation,
    /// Wheelset index: its wheels are `2·wheelset` (left, rail 0) and `2·wheelset + 1`
    /// (right, rail 1).
    pub wheelset: u32,
    /// Centreline arc length near the wheelset, where each wheel's section search starts [m].
    pub s_hint: f64,
    /// The wheelset's pose and velocities.
    pub state: &'a WheelsetState,
    /// Time at which the rail deformation is taken [s].
    pub t: f64,
}

impl<G: ?Sized> Clone for ContactQuery<'_, G> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<G: ?Sized> Copy for ContactQuery<'_, G> {}

impl<G: ?Sized> std::fmt::Debug for ContactQuery<'_, G> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ContactQuery")
            .field("wheelset", &self.wheelset)
            .field("s_hint", &self.s_hint)
            .field("state", self.state)
            .field("t", &self.t)
            .finish_non_exhaustive()
    }
}

/// The rail section a wheel's section search found at the previous evaluation: the section's
/// arc length `s` [m], the searched point `p` (global) [m] and the rail's unit tangent `t`
/// there. For a point moved to `p′` the section is predicted, to first order, at
/// `s + (p′ − p)·t` (the section plane moves along the rail with the point; the error is of
/// second order, `|p − P|·κ·|Δs|` for a rail of curvature κ).
///
/// [`WheelsetContactModel::evaluate_hinted`](super::WheelsetContactModel::evaluate_hinted)
/// starts each wheel's search from the section predicted from that wheel's own previous
/// section instead of the wheelset's `s_hint`: the two rails' sections of a wheelset differ by
/// up to ~1 mm (yaw × e0, and the vertical irregularities' slope × the wheel radius), which
/// costs the search extra rail-frame evaluations per wheel that the prediction saves. The
/// section found is the same to the search tolerance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SectionHint {
    /// Arc length of the section found [m]; NaN (the default) when there is none yet.
    pub s: f64,
    /// The point whose section it is (global) [m].
    pub p: Vector3<f64>,
    /// Unit tangent of the rail at the section (global).
    pub t: Vector3<f64>,
}

impl SectionHint {
    /// No section known yet.
    pub const NONE: SectionHint = SectionHint {
        s: f64::NAN,
        p: Vector3::new(0.0, 0.0, 0.0),
        t: Vector3::new(0.0, 0.0, 0.0),
    };

    /// The predicted section arc length for the point `p` [m], or `fallback` when no section
    /// is known or the prediction is not finite.
    pub fn predict(&self, p: &Vector3<f64>, fallback: f64) -> f64 {
        let s = self.s + (p - self.p).dot(&self.t);
        if s.is_finite() {
            s
        } else {
            fallback
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn section_hint_predicts_along_the_tangent() {
        // Exact for a straight rail: the section of p′ is s + (p′ − p)·t.
        let h = SectionHint {
            s: 10.0,
            p: Vector3::new(10.0, 0.75, 0.46),
            t: Vector3::x(),
        };
        let s = h.predict(&Vector3::new(10.0123, 0.70, 0.45), 3.0);
        assert!((s - 10.0123).abs() < 1e-12);
        // No section yet: the fallback.
        assert_eq!(SectionHint::NONE.predict(&Vector3::zeros(), 3.0), 3.0);
    }
}
