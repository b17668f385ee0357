//! Limit arithmetic of thesis §4.2 / §5.1.6 and the decisions of Tables 5.2–5.5 from the
//! thesis' printed characteristic values.

use post_processor::limit::*;
use post_processor::{Standard, VehicleType};

/// g used by the thesis (11.2 m/s² printed as 1.1417 g ⇒ g = 9.81).
const G: f64 = 9.81;

#[test]
fn bogie_limits_for_4_tonnes() {
    // Eq. (5.1): 12 − 4/5 = 11.2 m/s² = 1.1417 g; instability half of it, 5.6 m/s² = 0.5708 g.
    let l = bogie_lateral_acc_max(4000.0);
    assert!((l - 11.2).abs() < 1e-12);
    assert!((l / G - 1.1417).abs() < 5e-5, "printed to 4 decimals");
    let i = instability_rms_limit(l);
    assert!((i - 5.6).abs() < 1e-12);
    assert!((i / G - 0.5708).abs() < 5e-5);
}

#[test]
fn carbody_limits_by_zone_and_suspension() {
    // Table 4.1: ÿ*S 3, 2.8, 2.6 m/s² (zones 1–2, 3, 4) for a power car; printed 0.3058, 0.2854,
    // 0.2650 g. z̈*S: 5 (single level) and 3 m/s² (double), printed 0.5097 and 0.3058 g.
    let t = VehicleType::PowerCar;
    let by_zone: Vec<f64> = (1..=4)
        .map(|z| carbody_lateral_acc_max(t, z, true, 160e3))
        .collect();
    assert_eq!(by_zone, vec![3.0, 3.0, 2.8, 2.6]);
    for (v, g) in [(3.0, 0.3058), (2.8, 0.2854), (2.6, 0.2650)] {
        assert!((v / G - g).abs() < 5e-5);
    }
    assert_eq!(carbody_vertical_acc_max(t, 1), 5.0);
    assert_eq!(carbody_vertical_acc_max(t, 2), 3.0);
    assert!((5.0 / G - 0.5097).abs() < 5e-5);
    // Freight without bogies: continuous at the 60 kN and 200 kN corners (4.43 − 2Q0/140).
    let f = VehicleType::FreightWagonLoaded;
    assert_eq!(carbody_lateral_acc_max(f, 1, false, 50e3), 4.0);
    assert!((carbody_lateral_acc_max(f, 1, false, 140e3) - 3.43).abs() < 1e-12);
    assert_eq!(carbody_lateral_acc_max(f, 1, false, 250e3), 3.0);
    assert_eq!(carbody_lateral_acc_max(f, 1, true, 250e3), 3.0);
}

#[test]
fn ride_limits_for_a_power_car() {
    // Table 4.3 and §5.1.6.2: 1.5, 2.5, 2.5, 0.5, 1.0 m/s², printed 0.1529, 0.2548, 0.2548, 0.0510,
    // 0.1019 g.
    let r = ride_limits(VehicleType::PowerCar, true);
    assert_eq!(r, [1.5, 2.5, 2.5, 0.5, 1.0]);
    for (v, g) in r.iter().zip([0.1529, 0.2548, 0.2548, 0.0510, 0.1019]) {
        assert!((v / G - g).abs() < 5e-5, "{v} m/s² vs {g} g");
    }
    assert_eq!(ride_limits(VehicleType::PassengerCoach, true)[4], 0.75);
    assert_eq!(
        ride_limits(VehicleType::FreightWagonEmpty, false),
        [1.3, 4.0, 5.0, 1.5, 2.0]
    );
}

#[test]
fn force_limits() {
    // Eq. (4.1): 2Q0 = 180 kN → ΣY = 10 + 60 = 70 kN (k1 = 1), 59.5 kN (k1 = 0.85).
    assert!((sum_guiding_force_max(180e3, VehicleType::PassengerCoach) - 70e3).abs() < 1e-6);
    assert!((sum_guiding_force_max(180e3, VehicleType::FreightWagonLoaded) - 59.5e3).abs() < 1e-6);
    // Eq. (4.4): k2 0.9/0.75/0.8.
    assert!(
        (axle_box_force_max(180e3, VehicleType::Locomotive, Standard::En14363) - 63e3).abs() < 1e-6
    );
    assert!(
        (axle_box_force_max(180e3, VehicleType::FreightWagonEmpty, Standard::Uic518) - 52.5e3)
            .abs()
            < 1e-6
    );
    // Eq. (4.13): R = 350 m → 30 + 30 = 60 kN; EN constant 60 kN.
    assert!((quasi_static_guiding_force(Standard::Uic518, 350.0) - 60e3).abs() < 1e-6);
    assert_eq!(quasi_static_guiding_force(Standard::En14363, 350.0), 60e3);
    // Recalculation: (Y/Q)ir = 0.5 → minus 5 kN.
    assert!((yqst_recalculated(70e3, 0.5) - 65e3).abs() < 1e-6);
    assert_eq!(yqst_recalculated(70e3, 0.3), 70e3);
    // Eqs. (4.14)–(4.16) and Table 4.2: Q0 = 80 kN → 170 kN (below all caps up to 250 km/h);
    // Q0 = 125 kN → 215 capped at 200 (≤ 160 km/h), 190, 180, 170, 160; UIC freight 210.
    let c = VehicleType::PassengerCoach;
    assert!((max_wheel_force(Standard::En14363, c, 80e3, 200.0 / 3.6) - 170e3).abs() < 1e-6);
    let caps: Vec<f64> = [150.0, 180.0, 220.0, 280.0, 320.0]
        .iter()
        .map(|v| max_wheel_force(Standard::En14363, c, 125e3, v / 3.6) / 1e3)
        .collect();
    assert_eq!(caps, vec![200.0, 190.0, 180.0, 170.0, 160.0]);
    assert!(
        (max_wheel_force(
            Standard::Uic518,
            VehicleType::FreightWagonLoaded,
            125e3,
            90.0 / 3.6
        ) - 210e3)
            .abs()
            < 1e-6
    );
    assert_eq!(
        quasi_static_wheel_force(
            Standard::Uic518,
            VehicleType::FreightWagonLoaded,
            125e3,
            90.0 / 3.6
        ),
        155e3
    );
    assert_eq!(
        quasi_static_wheel_force(
            Standard::En14363,
            VehicleType::FreightWagonLoaded,
            125e3,
            90.0 / 3.6
        ),
        145e3
    );
    // Eqs. (4.6)–(4.7): ŷ = 8, lim = 11 → 9.
    assert!((reduced_limit(11.0, 8.0) - 9.0).abs() < 1e-12);
}

/// Decide one row from the thesis' printed characteristic value [g] with our limit [m/s²].
fn decide(value_g: f64, limit_m_s2: f64) -> &'static str {
    decision(value_g * G, limit_m_s2)
}

#[test]
fn thesis_tables_5_2_to_5_5_decisions() {
    let t = VehicleType::PowerCar;
    let ypl = bogie_lateral_acc_max(4000.0);
    // ÿ*S: the thesis compares with the smallest (zone 4) limit, 2.6 m/s² = 0.2650 g.
    let ysl = carbody_lateral_acc_max(t, 4, true, 160e3);
    let zsl = carbody_vertical_acc_max(t, 2);
    let inst = instability_rms_limit(ypl);
    // Table 5.2 (case 1, safety).
    let case1 = [
        (2.5313, ypl, "Not Approved"),
        (0.1664, ysl, "Approved"),
        (0.1883, zsl, "Approved"),
        (0.6475, inst, "Not Approved"),
    ];
    for (v, l, d) in case1 {
        assert_eq!(decide(v, l), d, "case 1 safety {v} g vs {l} m/s²");
    }
    // Table 5.3 (case 1, ride): ÿ*qst, ÿ*q, z̈*q, sÿ*q, sz̈*q.
    let r = ride_limits(t, true);
    let case1r = [
        (0.7312, r[0], "Not Approved"),
        (0.0849, r[1], "Approved"),
        (0.2182, r[2], "Approved"),
        (0.0405, r[3], "Approved"),
        (0.1254, r[4], "Not Approved"),
    ];
    for (v, l, d) in case1r {
        assert_eq!(decide(v, l), d, "case 1 ride {v} g vs {l} m/s²");
    }
    // Table 5.4 (case 2, safety). The thesis states m+ = 4.3 t but computes with 4 t (eq. 5.2);
    // both give Approved for 1.0437 g (11.14 m/s² = 1.1356 g with 4.3 t).
    for m in [4000.0, 4300.0] {
        assert_eq!(decide(1.0437, bogie_lateral_acc_max(m)), "Approved");
    }
    let case2 = [
        (0.1494, ysl, "Approved"),
        (0.0751, zsl, "Approved"),
        (0.0, inst, "Approved"),
    ];
    for (v, l, d) in case2 {
        assert_eq!(decide(v, l), d);
    }
    // Table 5.5 (case 2, ride): all approved.
    for (v, l) in [
        (0.0137, r[0]),
        (0.0620, r[1]),
        (0.1341, r[2]),
        (0.0220, r[3]),
        (0.0396, r[4]),
    ] {
        assert_eq!(decide(v, l), "Approved");
    }
    // §5.3 colour bands of Table 5.6: 2.5313/1.1417 → red; 0.1664/0.2650 = 63 % → yellow;
    // 0.0405/0.0510 = 79 % → orange; 0.0620/0.2548 = 24 % → white; 0.1341/0.2548 = 53 % → yellow.
    assert_eq!(colour_band(2.5313 * G / ypl), "red");
    assert_eq!(colour_band(0.1664 * G / ysl), "yellow");
    assert_eq!(colour_band(0.0405 * G / r[3]), "orange");
    assert_eq!(colour_band(0.0620 * G / r[1]), "white");
    assert_eq!(colour_band(0.1341 * G / r[2]), "yellow");
    assert_eq!(colour_band(0.1494 * G / ysl), "yellow");
    assert_eq!(colour_band(0.0751 * G / zsl), "white");
    assert_eq!(colour_band(0.0396 * G / r[4]), "green");
}
