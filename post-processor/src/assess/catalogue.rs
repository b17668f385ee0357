//! The quantity catalogue of Tables 4.4 (normal method), 4.5 (simplified method) and 5.1 (ride
//! characteristics): one [`QuantitySpec`] row per assessed quantity, with its signal source,
//! filter band, classification, statistic, zone factor k and test zones.
//!
//! [`CATALOGUE`] lists every quantity railsim knows, in report order; [`quantity_specs`] keeps
//! the rows that apply to a config ([`Applies`]) and applies the `[k_factors]` and
//! `[classification]` overrides.

use crate::classify::Classification;
use crate::config::{AssessmentConfig, Method};
use serde::Serialize;

/// h1 = 0.15 % (Tables 4.4–4.5).
pub const H1: f64 = 0.0015;
/// h0 = 50 %, the median (Tables 4.4–4.5).
pub const H0: f64 = 0.5;
/// h2 = 99.85 %, the upper tail (Tables 4.4–4.5).
pub const H2: f64 = 0.9985;
/// The Y/Q recalculation percentile (§4.2.1.2, step 2).
pub const H_RECALC: f64 = 0.975;

/// Category of an assessment quantity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Category {
    /// Running safety (§4.2.1).
    Safety,
    /// Instability criterion (§4.2.1.7).
    Instability,
    /// Track loading (§4.2.2).
    TrackLoading,
    /// Ride characteristics (§4.2.2.5).
    Ride,
}

impl Category {
    /// Display name.
    pub fn name(self) -> &'static str {
        match self {
            Category::Safety => "Running safety",
            Category::Instability => "Instability",
            Category::TrackLoading => "Track loading",
            Category::Ride => "Ride characteristics",
        }
    }
}

/// Where a quantity's signal comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Source {
    /// ÿ+, bogie frame lateral acceleration, one per bogie.
    BogieLat,
    /// ÿ*, carbody lateral acceleration, one per end.
    BodyLat,
    /// z̈*, carbody vertical acceleration, one per end.
    BodyVert,
    /// ÿ, axle lateral acceleration.
    AxleLat,
    /// H, axle box lateral force per wheelset.
    AxleBoxH,
    /// η, overturning coefficient.
    Eta,
    /// ΣY = Y left + Y right per wheelset.
    SumY,
    /// Y/Q per wheel.
    YqWheel,
    /// Y per wheel.
    YWheel,
    /// Q per wheel.
    QWheel,
}

impl Source {
    /// One signal per wheel (left, right) rather than one per instance.
    pub(crate) fn per_wheel(self) -> bool {
        matches!(self, Source::YqWheel | Source::YWheel | Source::QWheel)
    }
}

/// The filter band of a quantity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum BandSpec {
    /// Low-pass with this cut-off [Hz].
    Low(f64),
    /// Band-pass between these cut-offs [Hz].
    Pass(f64, f64),
    /// Band-pass f0 ± `instability.half_band_hz`.
    AroundF0,
}

/// The characteristic value(s) a section contributes to its zone.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Stat {
    /// x(h1), x(h2) with the zone grouping.
    Tails,
    /// x(h0), curved zones.
    Median,
    /// x(h2) only (Qmax).
    Upper,
    /// RMS over the section (ride rms).
    SectionRms,
    /// Max of the sliding-RMS windows (instability).
    MaxWindow,
}

/// How the sections of curved zones (2–4) contribute, after "Grouping and Conversion" of Tables
/// 4.4, 4.5 and 5.1. Straight track (zone 1) always pools both tails of two-sided statistics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum CurveGrouping {
    /// One value per section, towards the outside of the curve: EN 14363 "x(h2) for left-hand,
    /// x(h1)·(−1) for right-hand curves", UIC 518 "x(h2) for right-hand, |x(h1)| for left-hand
    /// curves". Lateral signals are turned outward-positive and x(h2) (x(h0), for medians) is
    /// taken; under UIC 518 its absolute value in left-hand curves, as the table writes it.
    Outward,
    /// Outward-positive like [`CurveGrouping::Outward`], signed under both standards (ÿ*qst:
    /// "xj1(h0) for right-hand, xj2(h0) for left-hand curves", with no |·|).
    OutwardSigned,
    /// Both tails in every zone, without orientation ("xj(h2) and |xj(h1)|" / "xj(h2) and
    /// xj(h1)·(−1)" for all test zones: z̈*S, ÿ*q, z̈*q).
    BothTails,
    /// No direction: rms values (an rms has no sign), and the vertical Q and η.
    Undirected,
}

impl CurveGrouping {
    /// Lateral signals are turned outward-positive in curves before the statistic.
    pub(crate) fn oriented(self) -> bool {
        matches!(self, CurveGrouping::Outward | CurveGrouping::OutwardSigned)
    }
}

/// When a catalogue row applies to a config.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Applies {
    /// Normal method.
    Normal,
    /// Normal method, UIC category IV vehicle with an overturning channel.
    NormalCategoryIv,
    /// Simplified method with axle box force channels.
    SimplifiedAxleBox,
    /// Simplified method, no axle box force but bogie lateral acceleration channels.
    SimplifiedBogie,
    /// Simplified method, only axle lateral acceleration channels of these three.
    SimplifiedAxle,
    /// Simplified method with carbody lateral acceleration channels.
    SimplifiedBodyLat,
    /// Simplified method with carbody vertical acceleration channels.
    SimplifiedBodyVert,
    /// Either method, with carbody lateral acceleration channels.
    BodyLat,
    /// Either method, with carbody vertical acceleration channels.
    BodyVert,
}

impl Applies {
    fn holds(self, c: &AssessmentConfig) -> bool {
        let ch = &c.channels;
        let normal = c.assessment.method == Method::Normal;
        let simplified = c.assessment.method == Method::Simplified;
        match self {
            Applies::Normal => normal,
            Applies::NormalCategoryIv => {
                normal && c.vehicle.uic_category_iv && !ch.overturning_coefficient.is_empty()
            }
            Applies::SimplifiedAxleBox => simplified && !ch.axle_box_lateral_force.is_empty(),
            Applies::SimplifiedBogie => {
                simplified
                    && ch.axle_box_lateral_force.is_empty()
                    && !ch.bogie_lateral_acceleration.is_empty()
            }
            Applies::SimplifiedAxle => {
                simplified
                    && ch.axle_box_lateral_force.is_empty()
                    && ch.bogie_lateral_acceleration.is_empty()
                    && !ch.axle_lateral_acceleration.is_empty()
            }
            Applies::SimplifiedBodyLat => simplified && !ch.carbody_lateral_acceleration.is_empty(),
            Applies::SimplifiedBodyVert => {
                simplified && !ch.carbody_vertical_acceleration.is_empty()
            }
            Applies::BodyLat => !ch.carbody_lateral_acceleration.is_empty(),
            Applies::BodyVert => !ch.carbody_vertical_acceleration.is_empty(),
        }
    }
}

/// One assessed quantity: a row of Tables 4.4, 4.5 or 5.1.
#[derive(Clone, Debug)]
pub(crate) struct QuantitySpec {
    /// Id used in summary keys and in the `[k_factors]`, `[limits]`, `[classification]` tables.
    pub id: &'static str,
    /// Symbol as in the tables, e.g. ÿ+S.
    pub symbol: &'static str,
    /// Category.
    pub category: Category,
    /// Signal source.
    pub source: Source,
    /// Filter band.
    pub band: BandSpec,
    /// Classification over distance.
    pub class: Classification,
    /// Statistic per section.
    pub stat: Stat,
    /// Zone factor k of x̄ + k·s (§4.3.2.5).
    pub k: f64,
    /// Test zones the quantity is assessed in.
    pub zones: &'static [u8],
    /// Only the leading instance (wheelset) is assessed.
    pub leading_only: bool,
    /// How a curved section contributes to its zone.
    pub grouping: CurveGrouping,
    /// When the row applies.
    pub applies: Applies,
}

/// All test zones.
const ALL: &[u8] = &[1, 2, 3, 4];
/// Curved zones.
const CURVED: &[u8] = &[2, 3, 4];
/// Straight track and large-radius curves (instability, §5.1.5.1).
const STRAIGHT_LARGE: &[u8] = &[1, 2];
/// Small-radius curves (Bqst).
pub(crate) const SMALL_CURVES: &[u8] = &[3, 4];

/// Random sampling.
const RS: Classification = Classification::RandomSampling;
/// Sliding mean over 2 m, step 0.5 m.
const MEAN2: Classification = Classification::SlidingMean {
    window_m: 2.0,
    step_m: 0.5,
};
/// Sliding RMS over 100 m, step 10 m.
const RMS100: Classification = Classification::SlidingRms {
    window_m: 100.0,
    step_m: 10.0,
};

/// Every quantity, in report order (Tables 4.4, 4.5 and 5.1).
pub(crate) const CATALOGUE: &[QuantitySpec] = &[
    // Table 4.4: normal method.
    QuantitySpec {
        id: "sum_guiding_force",
        symbol: "ΣYmax",
        category: Category::Safety,
        source: Source::SumY,
        band: BandSpec::Low(20.0),
        class: MEAN2,
        stat: Stat::Tails,
        k: 3.0,
        zones: ALL,
        leading_only: false,
        grouping: CurveGrouping::Outward,
        applies: Applies::Normal,
    },
    QuantitySpec {
        id: "y_over_q",
        symbol: "(Y/Q)max",
        category: Category::Safety,
        source: Source::YqWheel,
        band: BandSpec::Low(20.0),
        class: MEAN2,
        stat: Stat::Upper,
        k: 3.0,
        zones: ALL,
        leading_only: true,
        grouping: CurveGrouping::Outward,
        applies: Applies::Normal,
    },
    QuantitySpec {
        id: "overturning",
        symbol: "η",
        category: Category::Safety,
        source: Source::Eta,
        band: BandSpec::Low(1.5),
        class: RS,
        stat: Stat::Upper,
        k: 3.0,
        zones: CURVED,
        leading_only: false,
        grouping: CurveGrouping::Undirected,
        applies: Applies::NormalCategoryIv,
    },
    QuantitySpec {
        id: "sum_guiding_force_rms",
        symbol: "ΣYrms",
        category: Category::Instability,
        source: Source::SumY,
        band: BandSpec::AroundF0,
        class: RMS100,
        stat: Stat::MaxWindow,
        k: 0.0,
        zones: STRAIGHT_LARGE,
        leading_only: false,
        grouping: CurveGrouping::Undirected,
        applies: Applies::Normal,
    },
    QuantitySpec {
        id: "quasi_static_guiding_force",
        symbol: "Yqst",
        category: Category::TrackLoading,
        source: Source::YWheel,
        band: BandSpec::Low(20.0),
        class: RS,
        stat: Stat::Median,
        k: 0.0,
        zones: CURVED,
        leading_only: false,
        grouping: CurveGrouping::Outward,
        applies: Applies::Normal,
    },
    QuantitySpec {
        id: "quasi_static_wheel_force",
        symbol: "Qqst",
        category: Category::TrackLoading,
        source: Source::QWheel,
        band: BandSpec::Low(20.0),
        class: RS,
        stat: Stat::Median,
        k: 0.0,
        zones: CURVED,
        leading_only: false,
        grouping: CurveGrouping::Undirected,
        applies: Applies::Normal,
    },
    QuantitySpec {
        id: "max_wheel_force",
        symbol: "Qmax",
        category: Category::TrackLoading,
        source: Source::QWheel,
        band: BandSpec::Low(20.0),
        class: RS,
        stat: Stat::Upper,
        k: 3.0,
        zones: ALL,
        leading_only: false,
        grouping: CurveGrouping::Undirected,
        applies: Applies::Normal,
    },
    // Table 4.5: simplified method; the instability criterion from H, ÿ+ or ÿ (first available).
    QuantitySpec {
        id: "axle_box_force",
        symbol: "Hmax",
        category: Category::Safety,
        source: Source::AxleBoxH,
        band: BandSpec::Low(20.0),
        class: MEAN2,
        stat: Stat::Tails,
        k: 3.0,
        zones: ALL,
        leading_only: false,
        grouping: CurveGrouping::Outward,
        applies: Applies::SimplifiedAxleBox,
    },
    QuantitySpec {
        id: "axle_box_force_rms",
        symbol: "Hrms",
        category: Category::Instability,
        source: Source::AxleBoxH,
        band: BandSpec::AroundF0,
        class: RMS100,
        stat: Stat::MaxWindow,
        k: 0.0,
        zones: STRAIGHT_LARGE,
        leading_only: false,
        grouping: CurveGrouping::Undirected,
        applies: Applies::SimplifiedAxleBox,
    },
    QuantitySpec {
        id: "bogie_lateral_acc",
        symbol: "ÿ+S",
        category: Category::Safety,
        source: Source::BogieLat,
        band: BandSpec::Low(10.0),
        class: RS,
        stat: Stat::Tails,
        k: 3.0,
        zones: ALL,
        leading_only: false,
        grouping: CurveGrouping::Outward,
        applies: Applies::SimplifiedBogie,
    },
    QuantitySpec {
        id: "bogie_lateral_acc_rms",
        symbol: "Instability ÿ+S",
        category: Category::Instability,
        source: Source::BogieLat,
        band: BandSpec::AroundF0,
        class: RMS100,
        stat: Stat::MaxWindow,
        k: 0.0,
        zones: STRAIGHT_LARGE,
        leading_only: false,
        grouping: CurveGrouping::Undirected,
        applies: Applies::SimplifiedBogie,
    },
    QuantitySpec {
        id: "axle_lateral_acc_rms",
        symbol: "Instability ÿS",
        category: Category::Instability,
        source: Source::AxleLat,
        band: BandSpec::AroundF0,
        class: RMS100,
        stat: Stat::MaxWindow,
        k: 0.0,
        zones: STRAIGHT_LARGE,
        leading_only: false,
        grouping: CurveGrouping::Undirected,
        applies: Applies::SimplifiedAxle,
    },
    QuantitySpec {
        id: "carbody_lateral_acc",
        symbol: "ÿ*S",
        category: Category::Safety,
        source: Source::BodyLat,
        band: BandSpec::Low(6.0),
        class: RS,
        stat: Stat::Tails,
        k: 3.0,
        zones: ALL,
        leading_only: false,
        grouping: CurveGrouping::Outward,
        applies: Applies::SimplifiedBodyLat,
    },
    QuantitySpec {
        id: "carbody_vertical_acc",
        symbol: "z̈*S",
        category: Category::Safety,
        source: Source::BodyVert,
        band: BandSpec::Pass(0.4, 4.0),
        class: RS,
        stat: Stat::Tails,
        k: 3.0,
        zones: ALL,
        leading_only: false,
        grouping: CurveGrouping::BothTails,
        applies: Applies::SimplifiedBodyVert,
    },
    // Table 5.1: ride characteristics, both methods.
    QuantitySpec {
        id: "ride_lateral_quasi_static",
        symbol: "ÿ*qst",
        category: Category::Ride,
        source: Source::BodyLat,
        band: BandSpec::Low(20.0),
        class: RS,
        stat: Stat::Median,
        k: 0.0,
        zones: CURVED,
        leading_only: false,
        grouping: CurveGrouping::OutwardSigned,
        applies: Applies::BodyLat,
    },
    QuantitySpec {
        id: "ride_lateral_max",
        symbol: "ÿ*q",
        category: Category::Ride,
        source: Source::BodyLat,
        band: BandSpec::Pass(0.4, 10.0),
        class: RS,
        stat: Stat::Tails,
        k: 2.2,
        zones: ALL,
        leading_only: false,
        grouping: CurveGrouping::BothTails,
        applies: Applies::BodyLat,
    },
    QuantitySpec {
        id: "ride_lateral_rms",
        symbol: "sÿ*q",
        category: Category::Ride,
        source: Source::BodyLat,
        band: BandSpec::Pass(0.4, 10.0),
        class: RS,
        stat: Stat::SectionRms,
        k: 2.2,
        zones: ALL,
        leading_only: false,
        grouping: CurveGrouping::Undirected,
        applies: Applies::BodyLat,
    },
    QuantitySpec {
        id: "ride_vertical_max",
        symbol: "z̈*q",
        category: Category::Ride,
        source: Source::BodyVert,
        band: BandSpec::Pass(0.4, 10.0),
        class: RS,
        stat: Stat::Tails,
        k: 2.2,
        zones: ALL,
        leading_only: false,
        grouping: CurveGrouping::BothTails,
        applies: Applies::BodyVert,
    },
    QuantitySpec {
        id: "ride_vertical_rms",
        symbol: "sz̈*q",
        category: Category::Ride,
        source: Source::BodyVert,
        band: BandSpec::Pass(0.4, 10.0),
        class: RS,
        stat: Stat::SectionRms,
        k: 2.2,
        zones: ALL,
        leading_only: false,
        grouping: CurveGrouping::Undirected,
        applies: Applies::BodyVert,
    },
];

/// The quantities assessed for a config, in report order, with the config's `[k_factors]` and
/// `[classification]` overrides applied.
pub(crate) fn quantity_specs(c: &AssessmentConfig) -> Vec<QuantitySpec> {
    CATALOGUE
        .iter()
        .filter(|s| s.applies.holds(c))
        .cloned()
        .map(|mut s| {
            if let Some(k) = c.k_factors.get(s.id) {
                s.k = *k;
            }
            if let Some(cl) = c.classification.get(s.id) {
                s.class = *cl;
            }
            s
        })
        .collect()
}

/// Unit of a quantity's value and limit.
pub(crate) fn unit_of(src: Source, id: &str) -> &'static str {
    if id.starts_with("y_over_q") || id == "overturning" {
        return "-";
    }
    match src {
        Source::SumY | Source::YWheel | Source::QWheel | Source::AxleBoxH => "N",
        Source::YqWheel | Source::Eta => "-",
        _ => "m/s²",
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn catalogue_ids_are_unique() {
        let mut seen = HashSet::new();
        for s in CATALOGUE {
            assert!(seen.insert(s.id), "duplicate id {}", s.id);
        }
    }
}
