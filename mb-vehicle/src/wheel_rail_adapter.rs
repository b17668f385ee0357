//! The `wheel-rail` crate's online contact as the vehicle's [`ContactModel`].

use crate::contact::{ContactModel, ContactQuery, PatchOut, WheelsetContactOut};
use crate::error::VehicleError;
use std::path::Path;
use wheel_rail::{
    ContactError, ContactModelConfig, SectionHint, WheelsetContactModel, WheelsetContactResult,
};

/// [`WheelsetContactModel`] (S1002/UIC60 or file profiles, Hertz + Lankarani–Nikravesh,
/// Kalker / Shen–Hedrick–Elkins / Polach creep) behind the vehicle's contact interface.
#[derive(Debug, Clone)]
pub struct WheelRailContact {
    /// The model.
    pub model: WheelsetContactModel,
}

impl WheelRailContact {
    /// Build from a contact config; profile paths are relative to `base_dir`. The track's rail
    /// spacing must fit the contact's gauge (checked by the model's search at run time).
    pub fn new(cfg: &ContactModelConfig, base_dir: &Path) -> Result<Self, VehicleError> {
        let model = cfg.build(base_dir).map_err(|e| VehicleError::Input {
            path: base_dir.join("[contact]"),
            message: e.to_string(),
        })?;
        Ok(WheelRailContact { model })
    }

    /// Evaluate with (`Some`) or without per-wheel section hints, and reduce the result to the
    /// vehicle's [`WheelsetContactOut`].
    fn run(
        &self,
        q: &ContactQuery<'_>,
        hints: Option<&mut [SectionHint; 2]>,
        out: &mut WheelsetContactOut,
    ) -> Result<(), ContactError> {
        let mut r = WheelsetContactResult::empty(q.s_hint);
        match hints {
            Some(h) => self.model.evaluate_hinted(q, h, &mut r)?,
            None => self.model.evaluate_into(q, &mut r)?,
        }
        out.force = r.force;
        out.moment = r.moment;
        out.s = 0.5 * (r.section_s[0] + r.section_s[1]);
        out.count = 0;
        for p in r.patches.iter().flatten() {
            out.patches[out.count] = PatchOut {
                wheel: p.wheel,
                patch: p.patch,
                normal_force: p.normal_force,
                creepage: [p.creepage.longitudinal, p.creepage.lateral, p.creepage.spin],
                point: p.point,
                rail_lateral: p.rail_point.offset[0],
                load: p.load_on_rail,
            };
            out.count += 1;
        }
        Ok(())
    }
}

impl ContactModel for WheelRailContact {
    fn evaluate(
        &self,
        q: &ContactQuery<'_>,
        out: &mut WheelsetContactOut,
    ) -> Result<(), ContactError> {
        self.run(q, None, out)
    }

    /// Each wheel's section search starts from the section predicted from that wheel's own
    /// previous section ([`SectionHint::predict`]) instead of the wheelset's mean arc length.
    fn evaluate_hinted(
        &self,
        q: &ContactQuery<'_>,
        hints: &mut [SectionHint; 2],
        out: &mut WheelsetContactOut,
    ) -> Result<(), ContactError> {
        self.run(q, Some(hints), out)
    }

    fn nominal_rolling_radius(&self) -> f64 {
        self.model.params.nominal_radius
    }

    fn nominal_half_distance(&self) -> f64 {
        self.model.params.datum_half_distance
    }

    /// Each wheel's rail section is found by the model's section search from the hint.
    fn finds_sections(&self) -> bool {
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use coupling::RigidRails;
    use nalgebra::Matrix3;
    use std::path::PathBuf;
    use track_geometry::{Interpolation, Irregularities, TrackGeometry};
    use wheel_rail::WheelsetState;

    /// A straight track with smooth rail irregularities: vertical 2 mm at 5 m and 1.5 mm at
    /// 7 m wavelength, lateral 1 mm at 11 m (larger slopes than the ORE B176 "low" case, so
    /// that the two rails' sections of a wheelset differ by a fraction of a millimetre).
    fn irregular_track() -> TrackGeometry {
        let s: Vec<f64> = (0..=2000).map(|i| i as f64 * 0.1).collect();
        let w = |a: f64, l: f64, ph: f64| -> Vec<f64> {
            s.iter()
                .map(|x| a * (2.0 * std::f64::consts::PI * x / l + ph).sin())
                .collect()
        };
        let irr = Irregularities::from_rail_profiles(
            s.clone(),
            w(2e-3, 5.0, 0.0),
            w(1e-3, 11.0, 0.3),
            w(1.5e-3, 7.0, 1.0),
            w(1e-3, 11.0, 0.5),
            Interpolation::Cubic,
        )
        .expect("irregularities");
        TrackGeometry::straight(200.0, 1.5).with_irregularities(irr)
    }

    /// The hinted evaluation (each wheel's section search started from its own previous
    /// section) gives the same contact as the plain one started from the wheelset's arc
    /// length, along a wheelset path of 300 evaluations 1.5 cm apart (the benchmark's step at
    /// 40 m/s) with small lateral and yaw motions.
    ///
    /// Tolerances: both searches stop at `|g| ≤ 1e-9 m`, so their sections differ by at most
    /// ~2e-9 m in s; the wheel-rail crate bounds the resulting gap change by 2.5e-12 m
    /// (`SECTION_TOL` docs), i.e. 3e-8 of a 0.08 mm Hertz approach, and `N ∝ δ^1.5` changes
    /// by 1.5 × that. 1e-6 of the wheel load (~0.1 N of 100 kN) is ample for the force and
    /// moment components, and 5e-9 m for the sections' arc lengths.
    #[test]
    fn hinted_sections_give_the_same_contact() {
        let track = irregular_track();
        let model = WheelRailContact::new(&ContactModelConfig::manchester(), &PathBuf::from("."))
            .expect("model");
        let mut hints = [SectionHint::NONE; 2];
        let (mut a, mut b) = (WheelsetContactOut::default(), WheelsetContactOut::default());
        let mut loaded = 0;
        for i in 0..300 {
            let x = 50.0 + 0.015 * i as f64;
            let f = track.centreline_frame(x);
            let y = 2e-3 * (0.05 * i as f64).sin();
            let yaw = 1e-3 * (0.03 * i as f64).cos();
            let rot = Matrix3::from_columns(&[f.t, f.n, f.b])
                * nalgebra::Rotation3::from_euler_angles(0.0, 0.0, yaw).into_inner();
            // Height: the mean rail height less 0.3 mm (a Hertz approach of order 0.1 mm
            // on both wheels for these small shifts).
            let zr = 0.5 * (track.rail_frame(0, x).position.z + track.rail_frame(1, x).position.z);
            let mut pos = f.position + f.n * y;
            pos.z = zr + 0.46 - 3e-4;
            let st = WheelsetState {
                position: pos,
                rotation: rot,
                velocity: f.t * 40.0,
                omega: f.n * (40.0 / 0.46),
            };
            let q = ContactQuery {
                track: &track,
                rails: &RigidRails,
                wheelset: 0,
                s_hint: x,
                state: &st,
                t: 0.0,
            };
            model.evaluate(&q, &mut a).expect("plain");
            model
                .evaluate_hinted(&q, &mut hints, &mut b)
                .expect("hinted");
            let scale = a.force.norm().max(1e3);
            if a.force.z > 1e4 {
                loaded += 1;
            }
            assert!(
                (a.force - b.force).norm() <= 1e-6 * scale,
                "step {i}: {} vs {}",
                a.force,
                b.force
            );
            assert!((a.moment - b.moment).norm() <= 1e-6 * scale);
            assert!((a.s - b.s).abs() <= 5e-9, "step {i}: s {} vs {}", a.s, b.s);
            assert_eq!(a.count, b.count);
            for side in 0..2 {
                assert!(hints[side].s.is_finite());
            }
        }
        // The pose keeps both wheels in contact (the comparison is not vacuous).
        assert!(loaded >= 290, "only {loaded} of 300 poses loaded");
    }
}
