//! Characteristic values of one instance in one section (§4.3.2.4): classification over
//! distance, percentiles x(h), and the section's contributions to its zone after the grouping of
//! Tables 4.4, 4.5 and 5.1 (see the module docs of `assess`).

use super::catalogue::{BandSpec, QuantitySpec, Source, Stat, H0, H1};
use super::{Record, Section, SectionValue, Signals};
use crate::classify::{sliding, Classification};
use crate::config::{AssessmentConfig, CurveDirection};
use crate::error::{PostError, Result};
use crate::filter::Band;
use crate::limits::Standard;
use crate::stats::{self, PercentileDefinition};

/// A labelled instance (bogie, end, wheelset) with one signal, or two (left, right wheel).
pub(super) type Instance = (String, Vec<Vec<f64>>);

/// What the per-section evaluation reads, and its reused buffers.
pub(super) struct Ctx<'a> {
    /// The config.
    pub c: &'a AssessmentConfig,
    /// The record.
    pub rec: &'a Record,
    /// All sections of the record.
    pub sections: &'a [Section],
    /// Sorting buffer of the percentiles.
    pub scratch: Vec<f64>,
    /// Sliding-window buffer of the classification.
    pub windows: Vec<(f64, f64)>,
}

/// Instance signals of a quantity: (label, one or two (left, right) signals, oriented for the
/// track: Y of the right wheel negated so that "outward of the track" is positive).
pub(super) fn instances(spec: &QuantitySpec, s: &Signals, lat_sign: f64) -> Vec<Instance> {
    let single = |v: &Vec<(String, Vec<f64>)>, sign: f64| -> Vec<Instance> {
        v.iter()
            .map(|(n, x)| (n.clone(), vec![x.iter().map(|a| a * sign).collect()]))
            .collect()
    };
    let mut out = match spec.source {
        Source::BogieLat => single(&s.bogie_lat, lat_sign),
        Source::BodyLat => single(&s.body_lat, lat_sign),
        Source::BodyVert => single(&s.body_vert, 1.0),
        Source::AxleLat => single(&s.axle_lat, lat_sign),
        Source::AxleBoxH => single(&s.axle_box, lat_sign),
        Source::Eta => single(&s.eta, 1.0),
        Source::SumY => s
            .wheelsets
            .iter()
            .map(|(n, w)| {
                (
                    format!("ΣY {n}"),
                    vec![w[0]
                        .iter()
                        .zip(&w[1])
                        .map(|(a, b)| (a + b) * lat_sign)
                        .collect()],
                )
            })
            .collect(),
        Source::YWheel | Source::YqWheel | Source::QWheel => s
            .wheelsets
            .iter()
            .map(|(n, w)| {
                let sig = match spec.source {
                    Source::QWheel => vec![w[2].clone(), w[3].clone()],
                    _ => vec![
                        w[0].iter().map(|v| v * lat_sign).collect(),
                        w[1].iter().map(|v| -v * lat_sign).collect(),
                    ],
                };
                (n.clone(), sig)
            })
            .collect(),
    };
    if spec.leading_only {
        out.truncate(1);
    }
    out
}

/// The filter band of a quantity; `None` for the f0 band when f0 = 0 (no instability).
pub(super) fn band_of(spec: &QuantitySpec, f0: f64, half: f64) -> Option<Band> {
    match spec.band {
        BandSpec::Low(f) => Some(Band::LowPass(f)),
        BandSpec::Pass(a, b) => Some(Band::BandPass(a, b)),
        BandSpec::AroundF0 => {
            if f0 > 0.0 {
                Some(Band::BandPass(f0 - half, f0 + half))
            } else {
                None
            }
        }
    }
}

/// Outward sign of a section for outward-positive lateral signals (+1 right-hand curve in the
/// railsim left-positive frame: the outside is to the left... see module docs). The instance
/// signals are already converted to left-positive; in a left-hand curve the outside is to the
/// right (negative), in a right-hand curve to the left (positive).
fn outward_sign(curve: CurveDirection) -> f64 {
    match curve {
        CurveDirection::Left => -1.0,
        _ => 1.0,
    }
}

impl<'a> Ctx<'a> {
    /// Classified values of `y` in a section.
    fn classified(&mut self, spec: &QuantitySpec, y: &[f64], sec: &Section) -> Result<Vec<f64>> {
        let x = &self.rec.distance;
        match spec.class {
            Classification::RandomSampling => {
                if self.rec.fs < 200.0 * (1.0 - 1e-6) {
                    return Err(PostError::SamplingRate {
                        rate_hz: self.rec.fs,
                        why: format!(
                            "random sampling of `{}` needs at least 200 Hz (Table 4.5 note)",
                            spec.id
                        ),
                    });
                }
                let i0 = x.partition_point(|&v| v < sec.start_m);
                let i1 = x.partition_point(|&v| v < sec.end_m);
                Ok(y[i0..i1].to_vec())
            }
            Classification::SlidingMean { window_m, step_m }
            | Classification::SlidingRms { window_m, step_m } => {
                let len = sec.end_m - sec.start_m;
                if len + 1e-9 < window_m {
                    return Err(PostError::SectionTooShort {
                        section: sec.index,
                        start_m: sec.start_m,
                        end_m: sec.end_m,
                        length_m: len,
                        window_m,
                        method: spec.class.describe(),
                        quantity: spec.id.into(),
                    });
                }
                let rms = matches!(spec.class, Classification::SlidingRms { .. });
                sliding(
                    x,
                    y,
                    sec.start_m,
                    sec.end_m,
                    window_m,
                    step_m,
                    rms,
                    &mut self.windows,
                );
                Ok(self.windows.iter().map(|w| w.1).collect())
            }
        }
    }

    fn pct(
        &mut self,
        v: &[f64],
        hs: &[f64],
        spec: &QuantitySpec,
        sec: &Section,
    ) -> Result<Vec<f64>> {
        let needed = 2;
        if v.len() < needed {
            return Err(PostError::TooFewSamples {
                section: sec.index,
                start_m: sec.start_m,
                end_m: sec.end_m,
                samples: v.len(),
                needed,
                quantity: spec.id.into(),
            });
        }
        Ok(
            stats::characteristic_values(v, hs, self.c.assessment.percentile, &mut self.scratch)
                .unwrap_or_default(),
        )
    }

    /// Characteristic values of one instance in one section, and its zone contributions.
    pub(super) fn section_value(
        &mut self,
        spec: &QuantitySpec,
        label: &str,
        sigs: &[Vec<f64>],
        sec: &Section,
        h2: f64,
    ) -> Result<SectionValue> {
        let curved = sec.zone >= 2;
        let thesis = self.c.assessment.percentile == PercentileDefinition::Thesis;
        let mut sv = SectionValue {
            section: sec.index,
            instance: label.to_string(),
            x_h1: None,
            x_h0: None,
            x_h2: None,
            rms: None,
            contributions: Vec::new(),
        };
        // Per-wheel: pick the outer wheel in curves (left curve → right wheel, index 1).
        let wheel_sel: Vec<usize> = if spec.source.per_wheel() {
            if curved {
                vec![if sec.curve == CurveDirection::Left {
                    1
                } else {
                    0
                }]
            } else {
                vec![0, 1]
            }
        } else {
            vec![0]
        };
        for &w in &wheel_sel {
            let y = &sigs[w];
            let vals = self.classified(spec, y, sec)?;
            // Lateral single signals in curves: orient outward-positive. (Per-wheel Y is already
            // outward of the track, which is outward of the curve for the outer wheel.)
            let orient = if curved && spec.source.lateral() && !spec.source.per_wheel() {
                outward_sign(sec.curve)
            } else {
                1.0
            };
            let vals: Vec<f64> = if orient < 0.0 {
                vals.iter().map(|v| -v).collect()
            } else {
                vals
            };
            match spec.stat {
                Stat::Tails => {
                    let r = self.pct(&vals, &[H1, h2], spec, sec)?;
                    sv.x_h1 = Some(r[0]);
                    sv.x_h2 = Some(r[1]);
                    // EN 14363: x(h1)·(−1); UIC 518 and the thesis definition: |x(h1)|.
                    let low = if thesis || self.c.assessment.standard == Standard::Uic518 {
                        r[0].abs()
                    } else {
                        -r[0]
                    };
                    if !curved || !spec.source.lateral() {
                        sv.contributions.push(r[1]);
                        sv.contributions.push(low);
                    } else {
                        sv.contributions.push(r[1]);
                    }
                }
                Stat::Upper => {
                    let r = self.pct(&vals, &[h2], spec, sec)?;
                    sv.x_h2 = Some(r[0]);
                    sv.contributions.push(r[0]);
                }
                Stat::Median => {
                    let r = self.pct(&vals, &[H0], spec, sec)?;
                    sv.x_h0 = Some(r[0]);
                    sv.contributions.push(r[0]);
                }
                Stat::SectionRms => {
                    let r = stats::rms(&vals);
                    sv.rms = Some(r);
                    sv.contributions.push(r);
                }
                Stat::MaxWindow => {
                    let m = vals.iter().cloned().fold(0.0, f64::max);
                    sv.rms = Some(m);
                    sv.contributions.push(m);
                }
            }
        }
        Ok(sv)
    }
}
