//! Cumulative distributions, characteristic values x(h) (thesis §4.3.2.4), zone statistics
//! x̄ + k·s (§4.3.2.5) and Student's t quantile (recalculation rule of §4.2.1.2).

use serde::{Deserialize, Serialize};

/// The cumulative-distribution definition used for x(h).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PercentileDefinition {
    /// EN 14363 / UIC 518: percentiles of the frequency distribution of the *signed* values.
    /// x(h1) is the lower tail (negative for a zero-mean signal); the tables convert it with
    /// x(h1)·(−1) or |x(h1)|.
    ///
    /// Interpolation: sort the n values ascending, y₍₀₎ ≤ … ≤ y₍ₙ₋₁₎, put the rank p at the
    /// plotting position of [`PercentileInterpolation`] (default p = h·(n − 1), Hyndman–Fan type
    /// 7, numpy's default) and interpolate linearly between y₍⌊p⌋₎ and y₍⌊p⌋+1₎. The standards
    /// name the percentile, not the interpolation rule; on short sections the rule moves x(h1)
    /// and x(h2) noticeably, so it is an option and every report names it.
    #[default]
    Standard,
    /// Thesis §4.3.2.4 (Figs. 4.11–4.13): sort |y| ascending, normalise the running *sum* of |y|
    /// by the total, and read |y| where that amplitude-weighted curve reaches h (linear
    /// interpolation between the points (C_i, |y|₍ᵢ₎), with C₋₁ = 0 at |y|₍₀₎). Both x(h1) and x(h2)
    /// are then non-negative.
    Thesis,
}

impl PercentileDefinition {
    /// Text for reports, with the interpolation rule of the standard definition.
    pub fn describe(self, interp: PercentileInterpolation) -> String {
        match self {
            PercentileDefinition::Standard => format!("standard (EN 14363 / UIC 518): percentiles of the signed frequency distribution, {}", interp.describe()),
            PercentileDefinition::Thesis => "thesis §4.3.2.4: amplitude-weighted cumulative sum of |y| (not the standards' definition)".into(),
        }
    }
}

/// Where the rank of x(h) falls among the n sorted values, for the standard definition
/// (Hyndman & Fan 1996, types 4–9; the names are numpy's `method` names). With the plotting
/// position constants (α, β) the 0-based rank is p = h·(n + 1 − α − β) + α − 1, clamped to
/// [0, n − 1], and x(h) = y₍⌊p⌋₎ + (p − ⌊p⌋)·(y₍⌊p⌋+1₎ − y₍⌊p⌋₎).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum PercentileInterpolation {
    /// Type 7, α = β = 1: p = h·(n − 1). numpy's default; railsim's default.
    #[default]
    Linear,
    /// Type 4, α = 0, β = 1: p = h·n − 1 (linear interpolation of the empirical CDF).
    InterpolatedInvertedCdf,
    /// Type 5, α = β = 1/2: p = h·n − 1/2.
    Hazen,
    /// Type 6, α = β = 0: p = h·(n + 1) − 1 (the mean of the order statistic's distribution).
    Weibull,
    /// Type 8, α = β = 1/3: p = h·(n + 1/3) − 2/3 (approximately median-unbiased).
    MedianUnbiased,
    /// Type 9, α = β = 3/8: p = h·(n + 1/4) − 5/8 (approximately unbiased for normal data).
    NormalUnbiased,
}

impl PercentileInterpolation {
    /// The name used in the case file and the summary.
    pub fn name(self) -> &'static str {
        match self {
            PercentileInterpolation::Linear => "linear",
            PercentileInterpolation::InterpolatedInvertedCdf => "interpolated_inverted_cdf",
            PercentileInterpolation::Hazen => "hazen",
            PercentileInterpolation::Weibull => "weibull",
            PercentileInterpolation::MedianUnbiased => "median_unbiased",
            PercentileInterpolation::NormalUnbiased => "normal_unbiased",
        }
    }

    /// Text for reports.
    pub fn describe(self) -> &'static str {
        match self {
            PercentileInterpolation::Linear => "linear interpolation at rank h(n-1)",
            PercentileInterpolation::InterpolatedInvertedCdf => {
                "interpolated_inverted_cdf interpolation at rank hn-1 (Hyndman-Fan type 4)"
            }
            PercentileInterpolation::Hazen => {
                "hazen interpolation at rank hn-1/2 (Hyndman-Fan type 5)"
            }
            PercentileInterpolation::Weibull => {
                "weibull interpolation at rank h(n+1)-1 (Hyndman-Fan type 6)"
            }
            PercentileInterpolation::MedianUnbiased => {
                "median_unbiased interpolation at rank h(n+1/3)-2/3 (Hyndman-Fan type 8)"
            }
            PercentileInterpolation::NormalUnbiased => {
                "normal_unbiased interpolation at rank h(n+1/4)-5/8 (Hyndman-Fan type 9)"
            }
        }
    }

    /// The 0-based rank p of x(h) among n sorted values, in [0, n − 1].
    fn rank(self, h: f64, n: usize) -> f64 {
        let h = h.clamp(0.0, 1.0);
        let (alpha, beta) = match self {
            // Written as h·(n − 1) so that the default is the plain type-7 arithmetic.
            PercentileInterpolation::Linear => return h * (n - 1) as f64,
            PercentileInterpolation::InterpolatedInvertedCdf => (0.0, 1.0),
            PercentileInterpolation::Hazen => (0.5, 0.5),
            PercentileInterpolation::Weibull => (0.0, 0.0),
            PercentileInterpolation::MedianUnbiased => (1.0 / 3.0, 1.0 / 3.0),
            PercentileInterpolation::NormalUnbiased => (3.0 / 8.0, 3.0 / 8.0),
        };
        (h * (n as f64 + 1.0 - alpha - beta) + alpha - 1.0).clamp(0.0, (n - 1) as f64)
    }
}

/// x(h) of `values` for each `h` in `hs` (fractions, 0…1). `interp` applies to the standard
/// definition only. `scratch` is reused for sorting. Returns `None` when `values` is empty.
pub fn characteristic_values(
    values: &[f64],
    hs: &[f64],
    def: PercentileDefinition,
    interp: PercentileInterpolation,
    scratch: &mut Vec<f64>,
) -> Option<Vec<f64>> {
    if values.is_empty() {
        return None;
    }
    scratch.clear();
    match def {
        PercentileDefinition::Standard => {
            // Order statistics by selection (O(n) each) instead of a full sort: the values are
            // the same as those of the sorted array.
            scratch.extend_from_slice(values);
            let n = scratch.len();
            Some(
                hs.iter()
                    .map(|&h| {
                        let p = interp.rank(h, n);
                        let i = (p.floor() as usize).min(n - 1);
                        let (_, xi, right) = scratch.select_nth_unstable_by(i, f64::total_cmp);
                        let xi = *xi;
                        let xj = right.iter().copied().fold(f64::INFINITY, f64::min);
                        let xj = if xj.is_finite() { xj } else { xi };
                        xi + (p - i as f64) * (xj - xi)
                    })
                    .collect(),
            )
        }
        PercentileDefinition::Thesis => {
            scratch.extend(values.iter().map(|v| v.abs()));
            scratch.sort_unstable_by(f64::total_cmp);
            let total: f64 = scratch.iter().sum();
            if total <= 0.0 {
                return Some(vec![0.0; hs.len()]);
            }
            Some(
                hs.iter()
                    .map(|&h| {
                        let target = h.clamp(0.0, 1.0) * total;
                        // Running sum up to and including i; find the first i with C_i ≥ target.
                        let mut c_prev = 0.0;
                        let mut y_prev = scratch[0];
                        let mut acc = 0.0;
                        for &y in scratch.iter() {
                            acc += y;
                            if acc >= target {
                                let span = acc - c_prev;
                                return if span > 0.0 {
                                    y_prev + (target - c_prev) / span * (y - y_prev)
                                } else {
                                    y
                                };
                            }
                            c_prev = acc;
                            y_prev = y;
                        }
                        scratch[scratch.len() - 1]
                    })
                    .collect(),
            )
        }
    }
}

/// Arithmetic mean and sample standard deviation (n − 1 in the denominator; 0 for n = 1).
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len();
    if n == 0 {
        return (0.0, 0.0);
    }
    let m = v.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (m, 0.0);
    }
    let ss: f64 = v.iter().map(|x| (x - m) * (x - m)).sum();
    (m, (ss / (n - 1) as f64).sqrt())
}

/// Root mean square.
pub fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// ln Γ(x) for x > 0 (Lanczos, g = 7, 9 terms; relative error < 1e-13).
fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Regularised incomplete beta I_x(a, b) by Lentz's continued fraction.
fn inc_beta(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    let ln_front = ln_gamma(a + b) - ln_gamma(a) - ln_gamma(b) + a * x.ln() + b * (1.0 - x).ln();
    if x > (a + 1.0) / (a + b + 2.0) {
        return 1.0 - inc_beta(1.0 - x, b, a);
    }
    let tiny = 1e-300;
    let mut f = 1.0;
    let mut c = 1.0;
    let mut d = 0.0;
    for i in 0..400 {
        let m = (i / 2) as f64;
        let num = if i == 0 {
            1.0
        } else if i % 2 == 0 {
            m * (b - m) * x / ((a + 2.0 * m - 1.0) * (a + 2.0 * m))
        } else {
            -((a + m) * (a + b + m) * x) / ((a + 2.0 * m) * (a + 2.0 * m + 1.0))
        };
        d = 1.0 + num * d;
        if d.abs() < tiny {
            d = tiny;
        }
        d = 1.0 / d;
        c = 1.0 + num / c;
        if c.abs() < tiny {
            c = tiny;
        }
        let cd = c * d;
        f *= cd;
        if (1.0 - cd).abs() < 1e-15 {
            break;
        }
    }
    ln_front.exp() * (f - 1.0) / a
}

/// CDF of Student's t distribution with `nu` degrees of freedom.
pub fn student_t_cdf(t: f64, nu: f64) -> f64 {
    let x = nu / (nu + t * t);
    let tail = 0.5 * inc_beta(x, nu / 2.0, 0.5);
    if t >= 0.0 {
        1.0 - tail
    } else {
        tail
    }
}

/// One-sided quantile t(ν; p) of Student's t distribution (bisection on the CDF to 1e-12),
/// e.g. t(10; 95 %) = 1.8125. `p` in (0.5, 1), `nu` ≥ 1.
pub fn student_t_quantile(nu: f64, p: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 1.0);
    while student_t_cdf(hi, nu) < p && hi < 1e8 {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if student_t_cdf(mid, nu) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-12 {
            break;
        }
    }
    0.5 * (lo + hi)
}
