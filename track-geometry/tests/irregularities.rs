//! Irregularity spectra, synthesis and application to the rails.

use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use track_geometry::{
    GeometryError, Interpolation, Irregularities, IrregularityConfig, OreComponent, OreLevel,
    PsdConfig, Spectrum, SpectrumKind, SumOfCosines, TrackGeometry,
};

use std::f64::consts::PI;

/// ∫ G dΩ of the ORE B176 vertical/alignment form A Ωc²/((Ω²+Ωr²)(Ω²+Ωc²)) in closed form
/// (partial fractions: Ωc²/(Ωc²−Ωr²)·[1/(Ω²+Ωr²) − 1/(Ω²+Ωc²)]).
fn ore_vertical_integral(a: f64, oc: f64, or: f64, lo: f64, hi: f64) -> f64 {
    let prim = |o: f64| (o / or).atan() / or - (o / oc).atan() / oc;
    a * oc * oc / (oc * oc - or * or) * (prim(hi) - prim(lo))
}

/// ∫ of the FRA form 0.25 A Ωc²/(Ω²(Ω²+Ωc²)) = 0.25 A [1/Ω² − 1/(Ω²+Ωc²)] in closed form.
fn fra_integral(a: f64, oc: f64, lo: f64, hi: f64) -> f64 {
    let prim = |o: f64| -1.0 / o - (o / oc).atan() / oc;
    0.25 * a * (prim(hi) - prim(lo))
}

#[test]
fn ore_b176_vertical_sigma_matches_published_values() {
    // Standards notes: one-sided σ² = ∫S dΩ over 3–25 m wavelengths gives σ ≈ 0.98 mm (low)
    // and ≈ 1.61 mm (high). The published numbers have two decimals: tolerance 0.005 mm.
    let (lo, hi) = (2.0 * PI / 25.0, 2.0 * PI / 3.0);
    for (level, published_mm) in [(OreLevel::Low, 0.98), (OreLevel::High, 1.61)] {
        let sp = Spectrum::OreB176 {
            level,
            component: OreComponent::Vertical,
        };
        let simpson = sp.band_variance(3.0, 25.0, 2000);
        let c = level.coefficients();
        let exact = ore_vertical_integral(c.a_v, c.omega_c, c.omega_r, lo, hi);
        let sigma_mm = simpson.sqrt() * 1e3;
        println!(
            "ORE B176 {level:?}: σ = {sigma_mm:.5} mm (Simpson), {:.5} mm (closed form), published {published_mm}",
            exact.sqrt() * 1e3
        );
        // Simpson with 2000 panels on this smooth integrand: relative error ~ (h⁴/180)·
        // |G''''|/G ≈ 1e-12; 1e-9 is safe.
        assert!((simpson - exact).abs() < 1e-9 * exact);
        assert!(
            (sigma_mm - published_mm).abs() < 0.005,
            "{sigma_mm} vs {published_mm}"
        );
    }
}

#[test]
fn fra_band_variance_matches_closed_form() {
    let (lo, hi) = (2.0 * PI / 30.0, 2.0 * PI / 1.0);
    for class in 1..=6u8 {
        let sp = Spectrum::FraVertical { class };
        let a = track_geometry::FRA_VERTICAL_A_V_CM2[usize::from(class) - 1] * 1e-4;
        let exact = fra_integral(a, track_geometry::FRA_OMEGA_C, lo, hi);
        let simpson = sp.band_variance(1.0, 30.0, 4000);
        // The 1/Ω² growth at the band's low end makes G'''' large there; with 4000 panels
        // the Simpson error is still < 1e-8 relative.
        assert!(
            (simpson - exact).abs() < 1e-8 * exact,
            "class {class}: {simpson} vs {exact}"
        );
    }
}

/// Mean of z² over one exact period of a sum of cosines on a harmonic grid.
///
/// With λ = 3–25 m, Ωmin/ΔΩ = N·3/22, an integer for N a multiple of 22. The midpoints are then
/// odd multiples of δ = ΔΩ/2, so z is periodic with P = 2π/δ, and on M equally spaced samples
/// of one period the cross terms cos((m±m')δx) sum to exactly zero unless m ± m' ≡ 0 (mod M).
/// With M larger than twice the largest multiple, mean(z²) = Σ aₙ²/2 to rounding.
fn periodic_mean_square(
    p: &SumOfCosines,
    n: usize,
    m_samples: usize,
    f: impl Fn(f64) -> f64,
) -> f64 {
    let d_omega = (2.0 * PI / 3.0 - 2.0 * PI / 25.0) / n as f64;
    let period = 2.0 * PI / (0.5 * d_omega);
    let _ = p;
    let mut acc = 0.0;
    for j in 0..m_samples {
        let z = f(j as f64 * period / m_samples as f64);
        acc += z * z;
    }
    acc / m_samples as f64
}

#[test]
fn synthesised_sigma_matches_psd_integral() {
    let n = 2200; // Ωmin/ΔΩ = 300 (see periodic_mean_square)
    let (lo, hi) = (2.0 * PI / 25.0, 2.0 * PI / 3.0);
    let d_omega = (hi - lo) / n as f64;
    for (level, published_mm) in [(OreLevel::Low, 0.98), (OreLevel::High, 1.61)] {
        let sp = Spectrum::OreB176 {
            level,
            component: OreComponent::Vertical,
        };
        let mut rng = ChaCha20Rng::seed_from_u64(7);
        let p = SumOfCosines::synthesise(&sp, 3.0, 25.0, n, &mut rng).unwrap();
        // Largest multiple of δ: 2(300 + 2200) − 1 = 4999, sums up to 9998: M = 10007 > 9998.
        let ms = periodic_mean_square(&p, n, 10_007, |x| p.evaluate(x));
        let target = p.variance();
        // Exact orthogonality: only rounding of 10⁴ samples × 2200 terms remains (~1e-12 rel).
        assert!((ms - target).abs() < 1e-9 * target, "{ms} vs {target}");
        // Σ G(Ωₙ)ΔΩ is the midpoint rule: |error| ≤ (hi − lo) ΔΩ² max|G''| / 24.
        let c = level.coefficients();
        let exact = ore_vertical_integral(c.a_v, c.omega_c, c.omega_r, lo, hi);
        let mut g2max = 0.0_f64;
        let e = 1e-3;
        for k in 0..=1000 {
            let o = lo + (hi - lo) * k as f64 / 1000.0;
            let g2 = (sp.density(o + e) - 2.0 * sp.density(o) + sp.density(o - e)) / (e * e);
            g2max = g2max.max(g2.abs());
        }
        let bound = (hi - lo) * d_omega * d_omega * g2max / 24.0;
        println!(
            "ORE {level:?}: synthesised σ = {:.6} mm, ∫G σ = {:.6} mm, published {published_mm} mm; \
             midpoint error {:.2e} (bound {:.2e}), relative {:.2e}",
            ms.sqrt() * 1e3,
            exact.sqrt() * 1e3,
            (target - exact).abs(),
            bound,
            (target - exact).abs() / exact
        );
        assert!(
            (target - exact).abs() <= bound,
            "midpoint error above its bound"
        );
        assert!((ms.sqrt() * 1e3 - published_mm).abs() < 0.005);
    }
}

#[test]
fn rails_built_from_components_have_the_component_variances() {
    // N = 22 (Ωmin/ΔΩ = 3, period P = 150 m): profiles through the full pipeline (sampling,
    // cubic spline, per-rail assembly) on a 150 m track.
    let n = 22;
    let cfg = PsdConfig {
        spectrum: SpectrumKind::OreB176,
        level: Some(OreLevel::High),
        class: None,
        seed: 11,
        lambda_min_m: 3.0,
        lambda_max_m: 25.0,
        n_components: n,
        sample_spacing_m: None,
    };
    let d_omega = (2.0 * PI / 3.0 - 2.0 * PI / 25.0) / n as f64;
    let period = 2.0 * PI / (0.5 * d_omega);
    assert!((period - 150.0).abs() < 1e-9);
    let irr = Irregularities::synthesise(&cfg, period).unwrap();
    // The same four component syntheses, in the documented order.
    let mut rng = ChaCha20Rng::seed_from_u64(11);
    let mut var = Vec::new();
    for comp in [
        OreComponent::Vertical,
        OreComponent::Alignment,
        OreComponent::CrossLevel,
        OreComponent::Gauge,
    ] {
        let sp = Spectrum::OreB176 {
            level: OreLevel::High,
            component: comp,
        };
        let p = SumOfCosines::synthesise(&sp, 3.0, 25.0, n, &mut rng).unwrap();
        let scale = if comp == OreComponent::CrossLevel {
            2.0 * 0.75
        } else {
            1.0
        };
        var.push(p.variance() * scale * scale);
    }
    // Sample strictly inside [0, P) (the spline holds end values beyond it); the largest
    // multiple is 2(3 + 22) − 1 = 49, so M = 1009 > 98 samples.
    let m = 1009;
    let ms = |f: &dyn Fn(f64) -> f64| periodic_mean_square_plain(period, m, f);
    let measured = [
        ms(&|s| irr.mean_vertical(s)),
        ms(&|s| irr.alignment(s)),
        ms(&|s| irr.cross_level(s)),
        ms(&|s| irr.gauge_deviation(s)),
    ];
    for (k, name) in ["vertical", "alignment", "cross level", "gauge"]
        .iter()
        .enumerate()
    {
        let rel = (measured[k] - var[k]).abs() / var[k];
        println!(
            "{name}: σ = {:.4} mm, target {:.4} mm, relative variance error {rel:.2e}",
            measured[k].sqrt() * 1e3,
            var[k].sqrt() * 1e3
        );
        // Spline interpolation at h = 0.15 m of wavelengths ≥ 3 m: amplitude error
        // ≤ (5/384)(Ωh)⁴ ≈ 1.3e-4, variance error ≤ 2.6e-4; 1e-3 allows for it.
        assert!(rel < 1e-3, "{name}: {} vs {}", measured[k], var[k]);
    }
    // Per-rail assembly: v_L − v_R = c and l_L − l_R = g exactly; means likewise.
    for s in [1.0, 17.3, 99.9] {
        let c = irr.vertical(0, s) - irr.vertical(1, s);
        assert_eq!(c, irr.cross_level(s));
    }
}

fn periodic_mean_square_plain(period: f64, m: usize, f: &dyn Fn(f64) -> f64) -> f64 {
    (0..m)
        .map(|j| {
            let z = f(j as f64 * period / m as f64);
            z * z
        })
        .sum::<f64>()
        / m as f64
}

#[test]
fn synthesis_is_deterministic() {
    let cfg = PsdConfig {
        spectrum: SpectrumKind::Fra,
        level: None,
        class: Some(4),
        seed: 42,
        lambda_min_m: 1.0,
        lambda_max_m: 30.0,
        n_components: 200,
        sample_spacing_m: None,
    };
    let a = Irregularities::synthesise(&cfg, 200.0).unwrap();
    let b = Irregularities::synthesise(&cfg, 200.0).unwrap();
    let bits = |i: &Irregularities| -> Vec<u64> {
        i.sample_arc_lengths()
            .iter()
            .flat_map(|&s| [i.vertical(0, s).to_bits(), i.lateral(1, s).to_bits()])
            .collect()
    };
    assert_eq!(bits(&a), bits(&b));
    let c = Irregularities::synthesise(
        &PsdConfig {
            seed: 43,
            ..cfg.clone()
        },
        200.0,
    )
    .unwrap();
    assert_ne!(bits(&a), bits(&c));
    // FRA gives the vertical profile only, the same on both rails.
    assert_eq!(a.vertical(0, 50.3), a.vertical(1, 50.3));
    assert_eq!(a.lateral(0, 50.3), 0.0);
}

#[test]
fn irregularities_move_the_rails() {
    let g = TrackGeometry::straight(100.0, 1.5);
    let n = 201;
    let s: Vec<f64> = (0..n).map(|i| i as f64 * 0.5).collect();
    let wave =
        |a: f64, l: f64| -> Vec<f64> { s.iter().map(|&x| a * (2.0 * PI * x / l).sin()).collect() };
    let irr = Irregularities::from_rail_profiles(
        s.clone(),
        wave(0.002, 20.0),
        wave(0.001, 25.0),
        wave(-0.001, 15.0),
        wave(0.0005, 30.0),
        Interpolation::Cubic,
    )
    .unwrap();
    let gi = g.clone().with_irregularities(irr.clone());
    for &x in &[10.25, 33.3, 71.9] {
        for rail in 0..2u32 {
            let d = g.rail_frame(rail, x);
            let f = gi.rail_frame(rail, x);
            let expected = d.position + d.n * irr.lateral(rail, x) + d.b * irr.vertical(rail, x);
            assert!((f.position - expected).norm() < 1e-15);
            assert_eq!(gi.design_rail_frame(rail, x), d);
            // The natural cubic spline reproduces the sampled sines: error
            // ≤ (5/384)(Ωh)⁴·a ≤ (5/384)(2π·0.5/15)⁴·2e-3 ≈ 1.0e-7 m (and end effects decay by
            // ~0.27 per sample, negligible ≥ 10 m from the ends).
            let exact = [
                [
                    0.002 * (2.0 * PI * x / 20.0).sin(),
                    0.001 * (2.0 * PI * x / 25.0).sin(),
                ],
                [
                    -0.001 * (2.0 * PI * x / 15.0).sin(),
                    0.0005 * (2.0 * PI * x / 30.0).sin(),
                ],
            ][rail as usize];
            assert!((irr.vertical(rail, x) - exact[0]).abs() < 1.5e-7);
            assert!((irr.lateral(rail, x) - exact[1]).abs() < 1.5e-7);
            // The tangent follows the slopes: on a straight t ∝ (1, l', v').
            let e = 1e-6;
            let lp = (irr.lateral(rail, x + e) - irr.lateral(rail, x - e)) / (2.0 * e);
            let vp = (irr.vertical(rail, x + e) - irr.vertical(rail, x - e)) / (2.0 * e);
            let t = nalgebra::Vector3::new(1.0, lp, vp).normalize();
            // Central difference error ~ e²|y'''| ~ 1e-12 · 6e-4: 1e-9 is safe.
            assert!((f.t - t).norm() < 1e-9);
            // Projection round trip on the irregular rail.
            let p = f.position + f.n * 0.1 + f.b * -0.05;
            let pr = gi.project_checked(rail, &p, x + 1.0).unwrap();
            // The Newton step tolerance is 1e-12 m; the Jacobian neglects second-order frame
            // terms, which slows convergence but not the fixed point: 1e-10 m.
            assert!(
                (pr.s - x).abs() < 1e-10
                    && (pr.lateral - 0.1).abs() < 1e-10
                    && (pr.vertical + 0.05).abs() < 1e-10
            );
        }
    }
    // Cross level at the rails equals the derived quantity (straight track, b = z).
    let x = 40.0;
    let dz = gi.rail_frame(0, x).position.z - gi.rail_frame(1, x).position.z;
    assert!((dz - irr.cross_level(x)).abs() < 1e-15);
}

#[test]
fn irregularity_table_round_trip_and_errors() {
    let dir = tempfile::tempdir().unwrap();
    let s: Vec<f64> = (0..50).map(|i| i as f64 * 0.25).collect();
    let y: Vec<f64> = s.iter().map(|x| 1e-3 * (x * 0.7).sin()).collect();
    let irr = Irregularities::from_rail_profiles(
        s.clone(),
        y.clone(),
        y.clone(),
        y.clone(),
        y,
        Interpolation::Linear,
    )
    .unwrap();
    let path = dir.path().join("irr.csv");
    irr.write_table(&path).unwrap();
    let back = Irregularities::read_table(&path, Interpolation::Linear).unwrap();
    assert_eq!(irr, back);
    // A bad cell.
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replacen("0.25,", "0.25x,", 1);
    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, text).unwrap();
    match Irregularities::read_table(&bad, Interpolation::Cubic) {
        Err(GeometryError::Parse {
            line,
            column,
            column_name,
            ..
        }) => {
            // Two comment lines and the header precede the rows: s = 0.25 is on line 5.
            assert_eq!((line, column, column_name.as_str()), (5, 1, "s_m"));
        }
        other => panic!("{other:?}"),
    }
    // Non-increasing s.
    let bad2 = dir.path().join("bad2.csv");
    std::fs::write(&bad2, "s_m,left_vertical_m,left_lateral_m,right_vertical_m,right_lateral_m\n0,0,0,0,0\n0,0,0,0,0\n").unwrap();
    let e = Irregularities::read_table(&bad2, Interpolation::Cubic)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("bad2.csv") && e.contains("line 3") && e.contains("does not increase"),
        "{e}"
    );
}

#[test]
fn irregularity_config_toml() {
    let c: IrregularityConfig = toml::from_str(
        "source = \"psd\"\nspectrum = \"ore-b176\"\nlevel = \"low\"\nseed = 1\nlambda_min_m = 3.0\nlambda_max_m = 25.0\n",
    )
    .unwrap();
    c.validate().unwrap();
    let IrregularityConfig::Psd(p) = &c else {
        panic!()
    };
    assert_eq!(p.n_components, 1000);
    let c: IrregularityConfig = toml::from_str("source = \"table\"\npath = \"a.csv\"\n").unwrap();
    assert!(matches!(
        c,
        IrregularityConfig::Table {
            interpolation: Interpolation::Cubic,
            ..
        }
    ));
    let c: IrregularityConfig = toml::from_str("source = \"none\"").unwrap();
    assert_eq!(c, IrregularityConfig::None);
    // Unknown key.
    let e = toml::from_str::<IrregularityConfig>(
        "source = \"psd\"\nspectrum = \"fra\"\nclass = 2\nseed = 1\nlambda_min_m = 3.0\nlambda_max_m = 25.0\nwavelength = 3\n",
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("wavelength"), "{e}");
    // FRA class out of range; ORE without level; band reversed.
    for bad in [
        "source = \"psd\"\nspectrum = \"fra\"\nclass = 7\nseed = 1\nlambda_min_m = 3.0\nlambda_max_m = 25.0\n",
        "source = \"psd\"\nspectrum = \"ore-b176\"\nseed = 1\nlambda_min_m = 3.0\nlambda_max_m = 25.0\n",
        "source = \"psd\"\nspectrum = \"ore-b176\"\nlevel = \"high\"\nseed = 1\nlambda_min_m = 30.0\nlambda_max_m = 25.0\n",
    ] {
        let c: IrregularityConfig = toml::from_str(bad).unwrap();
        assert!(c.validate().is_err(), "{bad}");
    }
    // Through the geometry: a PSD config applied to a straight track.
    let c: IrregularityConfig = toml::from_str(
        "source = \"psd\"\nspectrum = \"ore-b176\"\nlevel = \"high\"\nseed = 3\nlambda_min_m = 3.0\nlambda_max_m = 25.0\nn_components = 50\n",
    )
    .unwrap();
    let g = TrackGeometry::straight(60.0, 1.5)
        .with_irregularity_config(&c, std::path::Path::new("."))
        .unwrap();
    let irr = g.irregularities().unwrap();
    assert_eq!(*irr.sample_arc_lengths().last().unwrap(), 60.0);
    assert!((g.rail_frame(0, 30.0).position.z - irr.vertical(0, 30.0)).abs() < 1e-15);
    // A missing table file names the path.
    let c = IrregularityConfig::Table {
        path: "missing.csv".into(),
        interpolation: Interpolation::Cubic,
    };
    let e = Irregularities::from_config(&c, std::path::Path::new("/nonexistent"), 100.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("/nonexistent/missing.csv"), "{e}");
}
