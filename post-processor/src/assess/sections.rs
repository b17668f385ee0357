//! Track sections: an explicit `[[sections]]` list, or equal-length sections cut from runs of
//! constant direction and zone (`[sectioning]`, thesis §4.3.2.4).

use super::Record;
use crate::config::{AssessmentConfig, CurveDirection};
use crate::error::{PostError, Result};
use serde::Serialize;

/// A track section as assessed.
#[derive(Clone, Debug, Serialize)]
pub struct Section {
    /// 0-based index.
    pub index: usize,
    /// Start [m].
    pub start_m: f64,
    /// End [m].
    pub end_m: f64,
    /// Curve direction.
    pub curve: CurveDirection,
    /// Radius [m], if curved.
    pub radius_m: Option<f64>,
    /// Test zone 1–5 (5 is excluded from the assessment).
    pub zone: u8,
}

/// Build the sections from the config (explicit list or automatic).
pub fn build_sections(c: &AssessmentConfig, rec: &Record) -> Result<Vec<Section>> {
    let (x0, x1) = (rec.distance[0], rec.distance[rec.distance.len() - 1]);
    let mut out = Vec::new();
    if !c.sections.is_empty() {
        for (i, s) in c.sections.iter().enumerate() {
            if s.start_m < x0 - 1e-9 || s.end_m > x1 + 1e-9 {
                return Err(PostError::ConfigField {
                    path: c.path.clone(),
                    field: format!("sections[{i}]"),
                    expected: format!(
                        "a range inside the record's distance {x0} m to {x1} m, found {} m to {} m",
                        s.start_m, s.end_m
                    ),
                });
            }
            let zone = s
                .zone
                .unwrap_or_else(|| c.zones.zone_of(s.curve, s.radius_m));
            out.push(Section {
                index: i,
                start_m: s.start_m,
                end_m: s.end_m,
                curve: s.curve,
                radius_m: s.radius_m,
                zone,
            });
        }
        return Ok(out);
    }
    let Some(sc) = &c.sectioning else {
        return Ok(out);
    };
    let len = sc.length_m;
    // Runs of constant (direction, zone, radius) along the record.
    let mut runs: Vec<(f64, f64, CurveDirection, Option<f64>, u8)> = Vec::new();
    match &rec.curvature {
        None => {
            let zone = sc
                .zone
                .unwrap_or_else(|| c.zones.zone_of(sc.curve, sc.radius_m));
            runs.push((x0, x1, sc.curve, sc.radius_m, zone));
        }
        Some(k) => {
            let classify = |kv: f64| -> (CurveDirection, Option<f64>, u8) {
                if kv.abs() < 1.0 / 1e5 {
                    (CurveDirection::Straight, None, 1)
                } else {
                    let dir = if kv > 0.0 {
                        CurveDirection::Left
                    } else {
                        CurveDirection::Right
                    };
                    let r = 1.0 / kv.abs();
                    (dir, Some(r), c.zones.zone_of(dir, Some(r)))
                }
            };
            let mut start = 0usize;
            for i in 1..=k.len() {
                let boundary = i == k.len() || {
                    let (a, b) = (classify(k[start]), classify(k[i]));
                    a.0 != b.0 || a.2 != b.2
                };
                if boundary {
                    let (dir, _, zone) = classify(k[start]);
                    // Mean radius of the run.
                    let r = if dir == CurveDirection::Straight {
                        None
                    } else {
                        let m =
                            k[start..i].iter().map(|v| v.abs()).sum::<f64>() / (i - start) as f64;
                        Some(1.0 / m)
                    };
                    runs.push((rec.distance[start], rec.distance[i - 1], dir, r, zone));
                    start = i;
                }
            }
        }
    }
    for (a, b, dir, r, zone) in runs {
        let mut s = a;
        while s + len <= b + 1e-9 * len.max(1.0) {
            out.push(Section {
                index: out.len(),
                start_m: s,
                end_m: s + len,
                curve: dir,
                radius_m: r,
                zone,
            });
            s += len;
        }
        if b - s >= 0.5 * len && b > s {
            out.push(Section {
                index: out.len(),
                start_m: s,
                end_m: b,
                curve: dir,
                radius_m: r,
                zone,
            });
        }
    }
    Ok(out)
}
