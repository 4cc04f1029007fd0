//! Non-grey surfaces by spectral bands (`thermal::bands`), with known answers: the black
//! body's fraction against its tabulated values; one emissivity in every band is the grey
//! exchange; two infinite plates with band emissivities against the closed form summed over
//! the bands, for fixed temperatures and for a fixed flux (Newton); a re-radiating surface's
//! zero net flux and the energy balance; the scene's `thermal.bands` and emissivity lists, and
//! their bad values at their keys.

use radiosity::progress::Silent;
use radiosity::thermal::bands::{band_fractions, blackbody_fraction, SECOND_RADIATION_CONSTANT};
use radiosity::thermal::{script_f, Boundary, ThermalProblem, ThermalSurface, STEFAN_BOLTZMANN as SIGMA};
use radiosity::viewfactor::ViewFactorOptions;

fn surface(name: &str, area: f64, emissivity: f64, boundary: Boundary) -> ThermalSurface {
    ThermalSurface {
        name: name.into(),
        area,
        emissivity,
        boundary,
    }
}

/// The black body's power in each band at `t`, W/m².
fn band_power(edges: &[f64], t: f64) -> Vec<f64> {
    band_fractions(edges, t).iter().map(|f| f * SIGMA * t.powi(4)).collect()
}

/// Two infinite parallel plates (F = 1 each way, equal areas) at t1 and t2: the net flux from
/// 1 to 2, Σ_b (e_b(t1) − e_b(t2)) / (1/ε1_b + 1/ε2_b − 1).
fn plates(edges: &[f64], t1: f64, t2: f64, e1: &[f64], e2: &[f64]) -> f64 {
    let (p1, p2) = (band_power(edges, t1), band_power(edges, t2));
    (0..e1.len())
        .map(|b| (p1[b] - p2[b]) / (1.0 / e1[b] + 1.0 / e2[b] - 1.0))
        .sum()
}

fn plate_problem(b1: Boundary, b2: Boundary) -> ThermalProblem {
    let s = vec![surface("one", 1.0, 0.5, b1), surface("two", 1.0, 0.5, b2)];
    ThermalProblem::new(s, &[0.0, 1.0, 1.0, 0.0], None).unwrap()
}

/// F(λT) against Planck's law integrated by adaptive quadrature (QUADPACK's, through
/// scipy.integrate.quad, 15/π⁴ ∫_ζ^∞ x³/(eˣ − 1) dx with c₂ = 14387.768775 µm·K; Incropera &
/// DeWitt's table 12.2, made with c₂ = 14388, agrees within 5e-5), the two series meeting at
/// ζ = 1 (λT = c₂), and the bands summing to 1.
#[test]
fn the_black_bodys_fraction_matches_planck_integrated_and_the_bands_sum_to_one() {
    for (lt, f) in [
        (1000.0, 0.0003207697840448905),
        (2000.0, 0.06672994018138567),
        (2898.0, 0.25010629365729503),
        (5000.0, 0.6337258719159106),
        (10000.0, 0.9141569709280158),
        (20000.0, 0.9855538386660658),
        (50000.0, 0.9989038770546999),
    ] {
        let ours = blackbody_fraction(lt);
        assert!((ours - f).abs() < 1e-12, "F({lt}) = {ours}, Planck {f}");
    }
    let c2 = SECOND_RADIATION_CONSTANT;
    let (below, above) = (
        blackbody_fraction(c2 * (1.0 - 1e-12)),
        blackbody_fraction(c2 * (1.0 + 1e-12)),
    );
    assert!((below - above).abs() < 1e-12, "{below} vs {above} across ζ = 1");
    assert_eq!(blackbody_fraction(0.0), 0.0);
    assert_eq!(blackbody_fraction(f64::INFINITY), 1.0);
    let mut last = 0.0;
    for k in 1..400 {
        let f = blackbody_fraction(k as f64 * 100.0);
        assert!(f >= last, "not monotone at {}", k * 100);
        last = f;
    }
    for t in [50.0, 300.0, 1500.0, 5800.0] {
        let f = band_fractions(&[0.4, 0.7, 4.0, 12.0], t);
        assert!((f.iter().sum::<f64>() - 1.0).abs() < 1e-14 && f.iter().all(|x| *x >= 0.0));
    }
}

/// One emissivity in every band is the grey exchange, to 1e-10, with fixed temperatures, a
/// fixed flux and a re-radiating surface in one enclosure.
#[test]
fn the_same_emissivity_in_every_band_is_the_grey_exchange() {
    // three surfaces of a closed enclosure: F from reciprocity and closure
    let area = [1.0, 2.0, 1.5];
    let f = [
        0.0,
        0.6,
        0.4,
        0.3,
        0.2,
        0.5,
        0.4 / 1.5,
        0.5 * 2.0 / 1.5,
        1.0 - 0.4 / 1.5 - 1.0 / 1.5,
    ];
    let eps = [0.3, 0.7, 0.9];
    let make = |b: [Boundary; 3]| {
        let s = (0..3)
            .map(|i| surface(&format!("s{i}"), area[i], eps[i], b[i]))
            .collect();
        ThermalProblem::new(s, &f, None).unwrap()
    };
    let b = [
        Boundary::Temperature(900.0),
        Boundary::HeatFlux(-2000.0),
        Boundary::Adiabatic,
    ];
    let grey = make(b).solve().unwrap();
    let edges = [1.0, 3.0, 8.0];
    let banded = make(b)
        .with_bands(&edges, eps.iter().map(|e| vec![*e; 4]).collect())
        .unwrap()
        .solve()
        .unwrap();
    for i in 0..3 {
        let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(1.0);
        assert!(rel(banded.temperature[i], grey.temperature[i]) < 1e-10, "T{i}");
        assert!(
            rel(banded.flux[i], grey.flux[i]) < 1e-10,
            "q{i}: {} vs {}",
            banded.flux[i],
            grey.flux[i]
        );
        assert!(rel(banded.radiosity[i], grey.radiosity[i]) < 1e-10, "J{i}");
    }
    assert!(banded.flux[2].abs() < 1e-8 && banded.balance < 1e-12);
}

/// Two infinite plates, solar-absorbing and long-wave-emitting coatings (bands cut at 4 µm):
/// fixed temperatures give the closed form summed over the bands, and a fixed flux gives back
/// the temperature that closed form needs.
#[test]
fn two_plates_with_band_emissivities_match_the_closed_form_per_band() {
    let edges = [4.0];
    let (e1, e2) = ([0.9, 0.1], [0.2, 0.85]);
    let (t1, t2) = (1200.0, 400.0);
    let p = plate_problem(Boundary::Temperature(t1), Boundary::Temperature(t2))
        .with_bands(&edges, vec![e1.to_vec(), e2.to_vec()])
        .unwrap();
    let s = p.solve().unwrap();
    let expected = plates(&edges, t1, t2, &e1, &e2);
    println!("plates in bands: q {:.9} (closed form {expected:.9})", s.flux[0]);
    assert!(
        (s.flux[0] - expected).abs() < 1e-9 * expected,
        "{} vs {expected}",
        s.flux[0]
    );
    assert!((s.flux[0] + s.flux[1]).abs() < 1e-9 * expected && s.balance < 1e-12);
    // grey at the mean emissivities would be far off: the bands matter here
    let grey = plate_problem(Boundary::Temperature(t1), Boundary::Temperature(t2))
        .solve()
        .unwrap();
    assert!((grey.flux[0] - expected).abs() > 0.1 * expected);
    // plate two takes the heat away at the same rate: Newton finds t2 again
    let p = plate_problem(Boundary::Temperature(t1), Boundary::HeatFlux(-expected))
        .with_bands(&edges, vec![e1.to_vec(), e2.to_vec()])
        .unwrap();
    let s = p.solve().unwrap();
    println!(
        "plate two at a fixed flux: T {:.9} K (closed form {t2})",
        s.temperature[1]
    );
    assert!((s.temperature[1] - t2).abs() < 1e-7, "T2 = {}", s.temperature[1]);
    // the totals reported are the band emissivities at each plate's own temperature
    let g = s.surfaces(&p);
    let at = |e: &[f64; 2], t: f64| band_fractions(&edges, t).iter().zip(e).map(|(f, e)| f * e).sum::<f64>();
    assert!(
        (g[0].emissivity - at(&e1, t1)).abs() < 1e-12 && (g[1].emissivity - at(&e2, s.temperature[1])).abs() < 1e-9
    );
    // script-F is for grey surfaces
    let e = script_f(&p).unwrap_err().to_string();
    assert!(e.contains("script-F") && e.contains("2 spectral bands"), "{e}");
}

/// A re-radiating (adiabatic) plate between a hot and a cold one, in bands: its net flux is 0,
/// the energy balances, and its temperature lies between theirs.
#[test]
fn a_re_radiating_surface_in_bands_has_no_net_flux_and_the_energy_balances() {
    // three-surface enclosure: two plates that each see the middle one and each other
    let area = [1.0, 1.0, 1.0];
    let f = [0.0, 0.5, 0.5, 0.5, 0.0, 0.5, 0.5, 0.5, 0.0];
    let s = vec![
        surface("hot", area[0], 0.5, Boundary::Temperature(1000.0)),
        surface("cold", area[1], 0.5, Boundary::Temperature(300.0)),
        surface("shield", area[2], 0.5, Boundary::Adiabatic),
    ];
    let p = ThermalProblem::new(s, &f, None)
        .unwrap()
        .with_bands(
            &[2.0, 6.0],
            vec![vec![0.8, 0.6, 0.9], vec![0.3, 0.9, 0.95], vec![0.05, 0.2, 0.7]],
        )
        .unwrap();
    let r = p.solve().unwrap();
    let scale = r.flux[0].abs();
    println!(
        "shield in bands: q {:.3e} of {:.3}, T {:.6} K, balance {:.1e}",
        r.flux[2], r.flux[0], r.temperature[2], r.balance
    );
    assert!(r.flux[2].abs() < 1e-10 * scale, "shield q = {}", r.flux[2]);
    assert!((r.heat[0] + r.heat[1]).abs() < 1e-9 * scale && r.balance < 1e-9);
    assert!(
        r.temperature[2] > 300.0 && r.temperature[2] < 1000.0,
        "{}",
        r.temperature[2]
    );
}

/// The grey room of the `thermal` tests (a ball in a box room) with bands cut at 4 µm, the
/// walls (0.3, 0.9) about them, the room at 300 K and the ball at 1500 K.
fn room() -> String {
    crate::thermal::ROOM
        .replacen(
            "[materials]\nwall = { reflectance = 0.5, emissivity = 0.5 }",
            "[thermal]\nbands = [4.0]\n\n[materials]\nwall = { reflectance = 0.5, emissivity = [0.3, 0.9] }",
            1,
        )
        .replacen("temperature_c = 26.85", "temperature = 300", 1)
        .replacen("temperature = 600", "temperature = 1500", 1)
}

/// A scene's `thermal.bands` and band emissivities reach the problem (a grey material in every
/// band), and the ball in the room balances.
#[test]
fn a_scenes_bands_and_emissivity_lists_reach_the_problem() {
    let scene = radiosity::scene::parse_str(&room(), "room.toml", None).unwrap();
    let (p, _) = radiosity::pipeline::thermal_problem(&scene, &ViewFactorOptions::default(), &Silent).unwrap();
    let b = p.bands().expect("bands");
    assert_eq!(b.edges, [4.0]);
    let names = p.surfaces.iter().map(|s| s.name.clone()).collect::<Vec<_>>();
    let k = names.iter().position(|n| n.starts_with("ball")).unwrap();
    assert_eq!(b.emissivity[k], [0.8, 0.8]);
    assert_eq!(b.emissivity[0], [0.3, 0.9]);
    let s = p.solve().unwrap();
    assert!(s.balance < 1e-9, "{}", s.balance);
    let g = s.groups(&p);
    assert!((g[0].heat + g[1].heat).abs() < 1e-9 * g[1].heat.abs());
}

/// Bad bands and emissivity lists are refused at their keys with a hint.
#[test]
fn bad_bands_and_emissivity_lists_are_refused_at_their_keys() {
    let err = |text: String| radiosity::scene::parse_str(&text, "room.toml", None).unwrap_err();
    let cases = [
        (
            room().replacen("bands = [4.0]", "bands = [4.0, 2.0]", 1),
            9,
            "not increasing",
        ),
        (
            room().replacen("bands = [4.0]", "bands = [0.0]", 1),
            9,
            "not a wavelength above 0",
        ),
        (
            room().replacen("[0.3, 0.9]", "[0.3, 0.9, 0.5]", 1),
            12,
            "3 emissivities for the 2 bands",
        ),
        (room().replacen("[0.3, 0.9]", "[0.3, 1.5]", 1), 12, "outside (0, 1]"),
        (room().replacen("bands = [4.0]\n", "", 1), 11, "no spectral bands"),
    ];
    for (text, line, words) in cases {
        let e = err(text);
        assert!(
            e.line == line && e.message.contains(words) && e.hint.is_some(),
            "{words}: line {} {}",
            e.line,
            e.message
        );
    }
}
