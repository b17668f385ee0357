//! The results of an assessment: per section, per zone, per quantity, and the whole.

use super::{Category, Section};
use crate::config::Method;
use crate::limits::Standard;
use crate::stats::PercentileDefinition;
use serde::Serialize;

/// One section's characteristic values of one instance.
#[derive(Clone, Debug, Serialize)]
pub struct SectionValue {
    /// Section index.
    pub section: usize,
    /// Instance label (bogie, end, wheelset).
    pub instance: String,
    /// x(h1) (or None if not computed).
    pub x_h1: Option<f64>,
    /// x(h0).
    pub x_h0: Option<f64>,
    /// x(h2).
    pub x_h2: Option<f64>,
    /// Section rms / max window rms.
    pub rms: Option<f64>,
    /// The value(s) this section contributes to its zone, after grouping and conversion.
    pub contributions: Vec<f64>,
}

/// One zone's result of one quantity.
#[derive(Clone, Debug, Serialize)]
pub struct ZoneResult {
    /// Zone 1–4.
    pub zone: u8,
    /// Number of sections.
    pub sections: usize,
    /// The governing instance.
    pub instance: String,
    /// Mean of the contributions.
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
    /// k.
    pub k: f64,
    /// Estimated maximum x̄ + k·s (or max, for the instability rms) [SI].
    pub value: f64,
    /// Limit [SI].
    pub limit: f64,
    /// value/limit.
    pub ratio: f64,
    /// Approved / Not Approved.
    pub decision: String,
    /// Colour band of §5.3.
    pub band: String,
}

/// One quantity's results.
#[derive(Clone, Debug, Serialize)]
pub struct QuantityResult {
    /// Id used in summary keys.
    pub id: String,
    /// Symbol, e.g. ÿ+S.
    pub symbol: String,
    /// Category.
    pub category: Category,
    /// Unit of value/limit (m/s², N, -).
    pub unit: String,
    /// Filter used.
    pub filter: String,
    /// Classification used.
    pub classification: String,
    /// Per zone.
    pub zones: Vec<ZoneResult>,
    /// Per section and instance.
    pub sections: Vec<SectionValue>,
    /// Remarks (recalculations, reduced limits, skipped zones).
    pub notes: Vec<String>,
}

impl QuantityResult {
    /// The governing zone (highest ratio).
    pub fn governing(&self) -> Option<&ZoneResult> {
        self.zones.iter().max_by(|a, b| a.ratio.total_cmp(&b.ratio))
    }
}

/// Comfort results.
#[derive(Clone, Debug, Serialize, Default)]
pub struct ComfortResult {
    /// Sperling Wz per carbody channel (label, direction, Wz).
    pub sperling: Vec<(String, String, f64)>,
    /// N_MV per end: (end label, values per 5-min block).
    pub n_mv: Vec<(String, Vec<f64>)>,
    /// Remarks.
    pub notes: Vec<String>,
}

/// A plotted signal (decimated) for the report.
#[derive(Clone, Debug)]
pub struct PlotSeries {
    /// Title.
    pub title: String,
    /// Unit.
    pub unit: String,
    /// Distance [m].
    pub x: Vec<f64>,
    /// Raw.
    pub raw: Vec<f64>,
    /// Filtered.
    pub filtered: Vec<f64>,
}

/// The whole assessment.
#[derive(Clone, Debug)]
pub struct Assessment {
    /// Standard.
    pub standard: Standard,
    /// Method.
    pub method: Method,
    /// Percentile definition.
    pub percentile: PercentileDefinition,
    /// Filter phase text.
    pub filter_phase: String,
    /// f0 used [Hz] and how it was found.
    pub f0_hz: f64,
    /// How f0 was obtained.
    pub f0_source: String,
    /// Sampling rate [Hz].
    pub fs: f64,
    /// Sections.
    pub sections: Vec<Section>,
    /// Quantities.
    pub quantities: Vec<QuantityResult>,
    /// Comfort.
    pub comfort: ComfortResult,
    /// Plot data.
    pub plots: Vec<PlotSeries>,
    /// General notes.
    pub notes: Vec<String>,
    /// g used for the g columns.
    pub g: f64,
}

impl Assessment {
    /// Overall decision of one category (None if no quantity in it).
    pub fn category_decision(&self, cat: Category) -> Option<bool> {
        // A quantity with a `<id>_recalculated` companion (§4.2.1.2, §4.2.2.1) is decided by the
        // recalculated result; both stay in the reports.
        let has_recalc = |id: &str| {
            self.quantities
                .iter()
                .any(|r| r.id == format!("{id}_recalculated") && !r.zones.is_empty())
        };
        let qs: Vec<&QuantityResult> = self
            .quantities
            .iter()
            .filter(|q| q.category == cat && !q.zones.is_empty() && !has_recalc(&q.id))
            .collect();
        if qs.is_empty() {
            return None;
        }
        Some(qs.iter().all(|q| quantity_approved(q)))
    }
    /// Overall decision: all categories approved.
    pub fn approved(&self) -> bool {
        [
            Category::Safety,
            Category::Instability,
            Category::TrackLoading,
            Category::Ride,
        ]
        .iter()
        .all(|c| self.category_decision(*c).unwrap_or(true))
    }
}

/// A quantity passes when every zone passes.
fn quantity_approved(q: &QuantityResult) -> bool {
    q.zones.iter().all(|z| z.value <= z.limit)
}
