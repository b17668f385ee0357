//! CSV time histories.
//!
//! # Header convention
//! The first line names the columns as `name [unit]`, e.g. `time [s]`, `distance [m]`,
//! `ay_bogie1 [m/s2]`, `Y_axle1_left [kN]`. The name is what `[channels]` refers to; the unit is
//! converted to SI on reading. Accepted units:
//!
//! | dimension | units |
//! |---|---|
//! | time | `s`, `ms` |
//! | length | `m`, `km`, `mm` |
//! | speed | `m/s`, `km/h` |
//! | acceleration | `m/s2`, `m/s^2`, `m/s²`, `g` (× `assessment.g_m_per_s2`) |
//! | force | `N`, `kN` |
//! | dimensionless | `-`, `1` (or no bracket) |
//! | curvature | `1/m` |
//!
//! Every value must be a finite number; time and distance must increase strictly, and the time
//! step must be uniform within 1 % (the filters assume a constant sampling rate).

use crate::error::{PostError, Result};
use std::path::Path;

/// Physical dimension of a channel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dimension {
    /// s.
    Time,
    /// m.
    Length,
    /// m/s.
    Speed,
    /// m/s².
    Acceleration,
    /// N.
    Force,
    /// 1.
    Dimensionless,
    /// 1/m.
    Curvature,
}

impl Dimension {
    /// Units that fit, for messages.
    pub fn expected(self) -> &'static str {
        match self {
            Dimension::Time => "a time unit (s, ms)",
            Dimension::Length => "a length unit (m, km, mm)",
            Dimension::Speed => "a speed unit (m/s, km/h)",
            Dimension::Acceleration => "an acceleration unit (m/s2, m/s^2, g)",
            Dimension::Force => "a force unit (N, kN)",
            Dimension::Dimensionless => "no unit (-, 1)",
            Dimension::Curvature => "a curvature unit (1/m)",
        }
    }
}

/// Parse a unit: its dimension and the factor to SI.
pub fn parse_unit(u: &str, g: f64) -> Option<(Dimension, f64)> {
    Some(match u.trim() {
        "s" => (Dimension::Time, 1.0),
        "ms" => (Dimension::Time, 1e-3),
        "m" => (Dimension::Length, 1.0),
        "km" => (Dimension::Length, 1e3),
        "mm" => (Dimension::Length, 1e-3),
        "m/s" => (Dimension::Speed, 1.0),
        "km/h" => (Dimension::Speed, 1.0 / 3.6),
        "m/s2" | "m/s^2" | "m/s²" => (Dimension::Acceleration, 1.0),
        "g" => (Dimension::Acceleration, g),
        "N" => (Dimension::Force, 1.0),
        "kN" => (Dimension::Force, 1e3),
        "" | "-" | "1" => (Dimension::Dimensionless, 1.0),
        "1/m" => (Dimension::Curvature, 1.0),
        _ => return None,
    })
}

/// Split `name [unit]` into (name, unit). No bracket means no unit.
pub fn split_header(h: &str) -> (String, String) {
    let h = h.trim();
    if let (Some(a), true) = (h.rfind('['), h.ends_with(']')) {
        (
            h[..a].trim().to_string(),
            h[a + 1..h.len() - 1].trim().to_string(),
        )
    } else {
        (h.to_string(), String::new())
    }
}

/// A channel request: its config role, CSV name and required dimension.
#[derive(Clone, Debug)]
pub struct ChannelRequest {
    /// Config role for messages, e.g. `channels.bogie_lateral_acceleration[0]`.
    pub role: String,
    /// Name in the CSV header.
    pub name: String,
    /// Required dimension.
    pub dimension: Dimension,
}

/// Channels read from a CSV file, in SI units.
#[derive(Clone, Debug)]
pub struct Table {
    /// Values per requested channel, in request order.
    pub columns: Vec<Vec<f64>>,
}

/// Read the requested channels of a CSV file, checking names, units and finiteness.
pub fn read_csv(path: &Path, requests: &[ChannelRequest], g: f64) -> Result<Table> {
    let file = std::fs::File::open(path).map_err(|source| PostError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(std::io::BufReader::new(file));
    let headers = rdr
        .headers()
        .map_err(|e| PostError::Csv {
            path: path.to_path_buf(),
            line: 1,
            message: e.to_string(),
        })?
        .clone();
    let parsed: Vec<(String, String)> = headers.iter().map(split_header).collect();
    let names: Vec<String> = parsed.iter().map(|p| p.0.clone()).collect();
    let mut idx = Vec::with_capacity(requests.len());
    let mut factors = Vec::with_capacity(requests.len());
    for r in requests {
        let Some(i) = names.iter().position(|n| *n == r.name) else {
            return Err(PostError::MissingChannel {
                path: path.to_path_buf(),
                channel: r.name.clone(),
                role: r.role.clone(),
                available: names.join(", "),
            });
        };
        let unit = &parsed[i].1;
        match parse_unit(unit, g) {
            Some((d, f)) if d == r.dimension => {
                idx.push(i);
                factors.push(f);
            }
            _ => {
                return Err(PostError::UnitMismatch {
                    path: path.to_path_buf(),
                    channel: r.name.clone(),
                    unit: unit.clone(),
                    role: r.role.clone(),
                    expected: r.dimension.expected().into(),
                })
            }
        }
    }
    let mut columns = vec![Vec::new(); requests.len()];
    let mut rec = csv::StringRecord::new();
    let mut line = 1usize;
    loop {
        match rdr.read_record(&mut rec) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                return Err(PostError::Csv {
                    path: path.to_path_buf(),
                    line: line + 1,
                    message: e.to_string(),
                })
            }
        }
        line += 1;
        for (k, &i) in idx.iter().enumerate() {
            let txt = rec.get(i).unwrap_or("");
            let v: f64 = txt.parse().map_err(|_| PostError::Csv {
                path: path.to_path_buf(),
                line,
                message: format!("column `{}`: `{txt}` is not a number", names[i]),
            })?;
            if !v.is_finite() {
                return Err(PostError::NotFinite {
                    path: path.to_path_buf(),
                    channel: names[i].clone(),
                    line,
                    value: txt.to_string(),
                });
            }
            columns[k].push(v * factors[k]);
        }
    }
    if line < 3 {
        return Err(PostError::Csv {
            path: path.to_path_buf(),
            line,
            message: "fewer than two data rows".into(),
        });
    }
    Ok(Table { columns })
}

/// Check strict increase; `line_offset` maps index 0 to its file line (2 for a CSV with header).
pub fn check_increasing(path: &Path, channel: &str, v: &[f64], line_offset: usize) -> Result<()> {
    for i in 1..v.len() {
        if v[i] <= v[i - 1] {
            return Err(PostError::NonMonotonic {
                path: path.to_path_buf(),
                channel: channel.into(),
                line: i + line_offset,
                previous: v[i - 1],
                value: v[i],
            });
        }
    }
    Ok(())
}

/// The sampling rate of a uniformly sampled time vector; errors if a step deviates by > 1 %.
pub fn sampling_rate(path: &Path, time: &[f64]) -> Result<f64> {
    let n = time.len();
    let dt = (time[n - 1] - time[0]) / (n - 1) as f64;
    for i in 1..n {
        let d = time[i] - time[i - 1];
        if (d - dt).abs() > 0.01 * dt {
            return Err(PostError::Csv { path: path.to_path_buf(), line: i + 2, message: format!("time step {d} s differs from the mean step {dt} s by more than 1 %; resample to a uniform rate first") });
        }
    }
    Ok(1.0 / dt)
}
