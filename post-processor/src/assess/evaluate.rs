//! Characteristic values of one instance in one section (§4.3.2.4): classification over
//! distance, percentiles x(h), and the section's contributions to its zone after the grouping of
//! Tables 4.4, 4.5 and 5.1 (see the module docs of `assess`).

use super::catalogue::{BandSpec, CurveGrouping, QuantitySpec, Source, Stat, H0, H1};
use super::{Record, Section, SectionValue, Signals};
use crate::classify::{sliding, Classification};
use crate::config::{AssessmentConfig, CurveDirection};
use crate::error::{PostError, Result};
use crate::filter::Band;
use crate::limits::Standard;
use crate::stats::{self, PercentileDefinition};

/// A labelled instance (bogie, end, wheelset, bogie group) with its signals: one, or one per
/// wheel (left, right of each wheelset in turn) for per-wheel sources.
#[derive(Clone, Debug)]
pub(super) struct Instance {
    /// Instance label, e.g. `ay_bogie1`, `wheelset 1`, `bogie 1`.
    pub label: String,
    /// The signals.
    pub signals: Vec<Vec<f64>>,
    /// A label per signal: the wheel (`wheelset 1 left`) for per-wheel sources, else `label`.
    pub parts: Vec<String>,
}

impl Instance {
    fn single(label: String, signal: Vec<f64>) -> Self {
        Instance {
            parts: vec![label.clone()],
            label,
            signals: vec![signal],
        }
    }

    /// The same instance with other signals (e.g. filtered).
    pub(super) fn with_signals(&self, signals: Vec<Vec<f64>>) -> Self {
        Instance {
            label: self.label.clone(),
            signals,
            parts: self.parts.clone(),
        }
    }
}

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

/// Instance signals of a quantity, oriented for the track: lateral signals left-positive, Y of
/// the right wheel negated so that "outward of the track" is positive. Wheel forces Q are grouped
/// per bogie (Tables 4.4, 4.5: Qqst and Qmax "per bogie group"), `bogies` giving the bogie of
/// each wheelset.
pub(super) fn instances(
    spec: &QuantitySpec,
    s: &Signals,
    lat_sign: f64,
    bogies: &[usize],
) -> Vec<Instance> {
    let single = |v: &Vec<(String, Vec<f64>)>, sign: f64| -> Vec<Instance> {
        v.iter()
            .map(|(n, x)| Instance::single(n.clone(), x.iter().map(|a| a * sign).collect()))
            .collect()
    };
    let wheels = |n: &str| vec![format!("{n} left"), format!("{n} right")];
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
                Instance::single(
                    format!("ΣY {n}"),
                    w[0].iter()
                        .zip(&w[1])
                        .map(|(a, b)| (a + b) * lat_sign)
                        .collect(),
                )
            })
            .collect(),
        Source::YWheel | Source::YqWheel => s
            .wheelsets
            .iter()
            .map(|(n, w)| Instance {
                label: n.clone(),
                signals: vec![
                    w[0].iter().map(|v| v * lat_sign).collect(),
                    w[1].iter().map(|v| -v * lat_sign).collect(),
                ],
                parts: wheels(n),
            })
            .collect(),
        Source::QWheel => {
            // A record with more wheelsets than `bogies` names: the default pairs for the rest.
            let bogie_of = |i: usize| bogies.get(i).copied().unwrap_or(i / 2 + 1);
            let nb = (0..s.wheelsets.len()).map(bogie_of).max().unwrap_or(0);
            (1..=nb)
                .map(|b| {
                    let members = s
                        .wheelsets
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| bogie_of(*i) == b)
                        .map(|(_, w)| w);
                    let mut inst = Instance {
                        label: format!("bogie {b}"),
                        signals: Vec::new(),
                        parts: Vec::new(),
                    };
                    for (n, w) in members {
                        inst.signals.push(w[2].clone());
                        inst.signals.push(w[3].clone());
                        inst.parts.extend(wheels(n));
                    }
                    inst
                })
                .filter(|i| !i.signals.is_empty())
                .collect()
        }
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
        Ok(stats::characteristic_values(
            v,
            hs,
            self.c.assessment.percentile,
            self.c.assessment.percentile_interpolation,
            &mut self.scratch,
        )
        .unwrap_or_default())
    }

    /// Characteristic values of one instance in one section: one [`SectionValue`] per signal
    /// used, each with its zone contributions. Per-wheel sources use the outer wheel of each
    /// wheelset in curves (left-hand curve → right wheel) and every wheel on straight track
    /// (Table 4.4 "xjk(h2)").
    pub(super) fn section_values(
        &mut self,
        spec: &QuantitySpec,
        inst: &Instance,
        sec: &Section,
        h2: f64,
    ) -> Result<Vec<SectionValue>> {
        let curved = sec.zone >= 2;
        let sel: Vec<usize> = if spec.source.per_wheel() {
            let outer = usize::from(sec.curve == CurveDirection::Left);
            (0..inst.signals.len())
                .filter(|i| !curved || i % 2 == outer)
                .collect()
        } else {
            vec![0]
        };
        let mut out = Vec::with_capacity(sel.len());
        for w in sel {
            out.push(self.section_value(spec, &inst.parts[w], &inst.signals[w], sec, h2)?);
        }
        Ok(out)
    }

    /// Characteristic values of one signal in one section, and its zone contributions.
    fn section_value(
        &mut self,
        spec: &QuantitySpec,
        label: &str,
        y: &[f64],
        sec: &Section,
        h2: f64,
    ) -> Result<SectionValue> {
        let curved = sec.zone >= 2;
        let thesis = self.c.assessment.percentile == PercentileDefinition::Thesis;
        let uic = self.c.assessment.standard == Standard::Uic518;
        let mut sv = SectionValue {
            section: sec.index,
            instance: label.to_string(),
            x_h1: None,
            x_h0: None,
            x_h2: None,
            rms: None,
            contributions: Vec::new(),
        };
        let vals = self.classified(spec, y, sec)?;
        // Directed lateral single signals in curves: orient outward-positive. (Per-wheel Y is
        // already outward of the track, which is outward of the curve for the outer wheel.)
        let one_tail = curved && spec.grouping.oriented();
        let vals: Vec<f64> =
            if one_tail && !spec.source.per_wheel() && outward_sign(sec.curve) < 0.0 {
                vals.iter().map(|v| -v).collect()
            } else {
                vals
            };
        // UIC 518 writes the left-hand-curve entry as |xj(h1)| (|xj2(h0)| for Yqst, Table
        // 4.5): the absolute value of the outward-oriented x(h2) (x(h0)). EN 14363 (Table 4.4)
        // keeps the sign.
        let abs_left = curved
            && spec.grouping == CurveGrouping::Outward
            && uic
            && sec.curve == CurveDirection::Left;
        let tail = |v: f64| if abs_left { v.abs() } else { v };
        match spec.stat {
            Stat::Tails => {
                let r = self.pct(&vals, &[H1, h2], spec, sec)?;
                sv.x_h1 = Some(r[0]);
                sv.x_h2 = Some(r[1]);
                if one_tail {
                    sv.contributions.push(tail(r[1]));
                } else {
                    // EN 14363: x(h1)·(−1); UIC 518 and the thesis definition: |x(h1)|.
                    let low = if thesis || uic { r[0].abs() } else { -r[0] };
                    sv.contributions.push(r[1]);
                    sv.contributions.push(low);
                }
            }
            Stat::Upper => {
                let r = self.pct(&vals, &[h2], spec, sec)?;
                sv.x_h2 = Some(r[0]);
                sv.contributions.push(tail(r[0]));
            }
            Stat::Median => {
                let r = self.pct(&vals, &[H0], spec, sec)?;
                sv.x_h0 = Some(r[0]);
                sv.contributions.push(tail(r[0]));
            }
            Stat::SectionRms => {
                let r = stats::rms(&vals);
                sv.rms = Some(r);
                sv.contributions.push(r);
            }
            Stat::MaxWindow => {
                // Window rms values are non-negative and undirected (Tables 4.4, 4.5).
                let m = vals.iter().cloned().fold(0.0, f64::max);
                sv.rms = Some(m);
                sv.contributions.push(m);
            }
        }
        Ok(sv)
    }
}
