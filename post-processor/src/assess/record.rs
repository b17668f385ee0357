//! The loaded record: time, distance, curvature and the signals by config role, in SI units.

use crate::config::AssessmentConfig;
use crate::data::{check_increasing, read_csv, sampling_rate, ChannelRequest, Dimension};
use crate::error::Result;

/// The loaded record in SI units.
#[derive(Clone, Debug)]
pub struct Record {
    /// Time [s].
    pub time: Vec<f64>,
    /// Distance [m].
    pub distance: Vec<f64>,
    /// Sampling rate [Hz].
    pub fs: f64,
    /// Curvature [1/m], if given.
    pub curvature: Option<Vec<f64>>,
    /// Signals by config role.
    pub signals: Signals,
}

/// The measured signals grouped by role. Labels are the CSV names.
#[derive(Clone, Debug, Default)]
pub struct Signals {
    /// ÿ+ per bogie.
    pub bogie_lat: Vec<(String, Vec<f64>)>,
    /// ÿ* per end.
    pub body_lat: Vec<(String, Vec<f64>)>,
    /// z̈* per end.
    pub body_vert: Vec<(String, Vec<f64>)>,
    /// Carbody longitudinal per end.
    pub body_long: Vec<(String, Vec<f64>)>,
    /// ÿ per axle.
    pub axle_lat: Vec<(String, Vec<f64>)>,
    /// H per wheelset.
    pub axle_box: Vec<(String, Vec<f64>)>,
    /// η.
    pub eta: Vec<(String, Vec<f64>)>,
    /// Per wheelset: (label, Y left, Y right, Q left, Q right).
    pub wheelsets: Vec<(String, [Vec<f64>; 4])>,
}

/// Read and check the CSV named by the config.
pub fn load_record(c: &AssessmentConfig) -> Result<Record> {
    let path = c.data_path();
    let d = &c.data;
    let mut req = vec![ChannelRequest {
        role: "data.time_channel".into(),
        name: d.time_channel.clone(),
        dimension: Dimension::Time,
    }];
    let mut push = |role: String, name: &str, dim| {
        req.push(ChannelRequest {
            role,
            name: name.to_string(),
            dimension: dim,
        })
    };
    if let Some(n) = &d.distance_channel {
        push("data.distance_channel".into(), n, Dimension::Length);
    } else if let Some(n) = &d.speed_channel {
        push("data.speed_channel".into(), n, Dimension::Speed);
    }
    if let Some(n) = &d.curvature_channel {
        push("data.curvature_channel".into(), n, Dimension::Curvature);
    }
    let ch = &c.channels;
    let lists: [(&str, &Vec<String>, Dimension); 7] = [
        (
            "bogie_lateral_acceleration",
            &ch.bogie_lateral_acceleration,
            Dimension::Acceleration,
        ),
        (
            "carbody_lateral_acceleration",
            &ch.carbody_lateral_acceleration,
            Dimension::Acceleration,
        ),
        (
            "carbody_vertical_acceleration",
            &ch.carbody_vertical_acceleration,
            Dimension::Acceleration,
        ),
        (
            "carbody_longitudinal_acceleration",
            &ch.carbody_longitudinal_acceleration,
            Dimension::Acceleration,
        ),
        (
            "axle_lateral_acceleration",
            &ch.axle_lateral_acceleration,
            Dimension::Acceleration,
        ),
        (
            "axle_box_lateral_force",
            &ch.axle_box_lateral_force,
            Dimension::Force,
        ),
        (
            "overturning_coefficient",
            &ch.overturning_coefficient,
            Dimension::Dimensionless,
        ),
    ];
    for (role, names, dim) in lists.iter() {
        for (i, n) in names.iter().enumerate() {
            push(format!("channels.{role}[{i}]"), n, *dim);
        }
    }
    for (i, w) in ch.wheelsets.iter().enumerate() {
        for (f, n) in [
            ("guiding_force_left", &w.guiding_force_left),
            ("guiding_force_right", &w.guiding_force_right),
            ("wheel_force_left", &w.wheel_force_left),
            ("wheel_force_right", &w.wheel_force_right),
        ] {
            push(format!("channels.wheelsets[{i}].{f}"), n, Dimension::Force);
        }
    }
    let table = read_csv(&path, &req, c.assessment.g_m_per_s2)?;
    let mut cols = table.columns.into_iter();
    let time = cols.next().unwrap_or_default();
    check_increasing(&path, &d.time_channel, &time, 2)?;
    let fs = sampling_rate(&path, &time)?;
    let distance = if let Some(n) = &d.distance_channel {
        let x = cols.next().unwrap_or_default();
        check_increasing(&path, n, &x, 2)?;
        x
    } else if let Some(n) = &d.speed_channel {
        let v = cols.next().unwrap_or_default();
        let mut x = Vec::with_capacity(v.len());
        x.push(0.0);
        for i in 1..v.len() {
            let xi = x[i - 1] + 0.5 * (v[i] + v[i - 1]) * (time[i] - time[i - 1]);
            x.push(xi);
        }
        check_increasing(&path, &format!("distance integrated from `{n}`"), &x, 2)?;
        x
    } else {
        let s = d.speed_m_per_s.unwrap_or(1.0);
        time.iter().map(|t| (t - time[0]) * s).collect()
    };
    let curvature = d
        .curvature_channel
        .as_ref()
        .map(|_| cols.next().unwrap_or_default());
    let mut signals = Signals::default();
    for (k, (_, names, _)) in lists.iter().enumerate() {
        for n in names.iter() {
            let v = cols.next().unwrap_or_default();
            let target = match k {
                0 => &mut signals.bogie_lat,
                1 => &mut signals.body_lat,
                2 => &mut signals.body_vert,
                3 => &mut signals.body_long,
                4 => &mut signals.axle_lat,
                5 => &mut signals.axle_box,
                _ => &mut signals.eta,
            };
            target.push((n.clone(), v));
        }
    }
    for (i, _) in ch.wheelsets.iter().enumerate() {
        let mut four: [Vec<f64>; 4] = Default::default();
        for slot in four.iter_mut() {
            *slot = cols.next().unwrap_or_default();
        }
        signals
            .wheelsets
            .push((format!("wheelset {}", i + 1), four));
    }
    Ok(Record {
        time,
        distance,
        fs,
        curvature,
        signals,
    })
}
