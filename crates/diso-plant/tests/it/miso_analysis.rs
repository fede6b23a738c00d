//! `diso_plant::miso`: the assembled open-loop state space has exactly the frequency response
//! of the open-loop formula (every injection point, shared bank not duplicated), the
//! closed-loop poles are those of `1 + L`, and the AFC-DISO base loop's largest closed-loop
//! pole is the one the README reports; `diso_plant::afc::period_of` finds the harmonics.

use afc_core::miso::{ActuatorChain, Injection, MisoController};
use afc_core::{AfcBank, Biquad, FrequencyResponse, SosCascade};
use diso_plant::afc::{bank_hz, channel, period_of};
use diso_plant::iir::realize;
use diso_plant::miso::{
    characteristic, closed_loop_ss, closed_loop_stability, open_loop, open_loop_ss,
};
use diso_plant::notch::matched_notch;
use diso_plant::presets::afc_diso::*;
use diso_plant::stability::{zeros_outside, Stability, Verdict};
use diso_plant::DiscreteSs;

fn notches(t: &[(f64, f64, f64); 4]) -> SosCascade<f64, 4> {
    let s: Vec<_> = t
        .iter()
        .map(|&(f, zn, zd)| matched_notch(1.0 / TS, f, zn, zd).unwrap())
        .collect();
    SosCascade::from_sections(1.0, &s).unwrap()
}

fn bank<const N: usize>(t: &[(u32, f64)], lambda: f64) -> AfcBank<f64, N> {
    let ch: Vec<_> = t
        .iter()
        .map(|&(h, th)| channel(h, 200, lambda, th.to_radians()).unwrap())
        .collect();
    AfcBank::new(&ch).unwrap()
}

type Ctl = MisoController<f64, 3, 2, 4, 6, 11>;

fn chains(own_at: Injection) -> [ActuatorChain<f64, 2, 4, 6>; 2] {
    [
        ActuatorChain::new(
            realize(&C_MLP_NUM, &C_MLP_DEN).unwrap(),
            notches(&LOWER_NOTCHES_TABLE3A),
        )
        .with_bank(bank(&TABLE6_LOWER, LAMBDA_TABLE6_LOWER), own_at),
        ActuatorChain::new(
            realize(&C_MUP_NUM, &C_MUP_DEN).unwrap(),
            notches(&UPPER_NOTCHES_TABLE4A),
        )
        .with_bank(bank(&TABLE6_UPPER, LAMBDA_TABLE6_UPPER), own_at),
    ]
}

fn plants() -> Vec<DiscreteSs> {
    vec![lower_piezo_zoh(), upper_piezo_zoh()]
}

#[test]
fn open_loop_state_space_response_equals_the_formula_for_every_injection() {
    let p = plants();
    for (shared_at, own_at) in [
        (Injection::ControllerInput, Injection::BeforeNotch),
        (Injection::BeforeNotch, Injection::ControllerInput),
        (Injection::BeforeNotch, Injection::BeforeNotch),
    ] {
        let ctl = Ctl::new(&chains(own_at), bank(&TABLE5, LAMBDA_TABLE5), shared_at).unwrap();
        for with_afc in [false, true] {
            let ss = open_loop_ss(&ctl, &p, with_afc).unwrap();
            // states: 2 per AFC channel (shared once), controllers 2 + 3, notches 8 + 8, plants 8 + 10
            let afc_states = if with_afc { 2 * (11 + 6 + 5) } else { 0 };
            assert_eq!(ss.order(), afc_states + 2 + 3 + 16 + 18);
            for i in 1..200 {
                let w = 0.0157 * i as f64;
                let want = open_loop(&ctl, &p, with_afc, w);
                let got = ss.freq_response(w);
                assert!(
                    (got - want).norm() <= 1e-7 * want.norm().max(1e-3),
                    "{shared_at:?}/{own_at:?} afc {with_afc} w {w}: {got} vs {want}"
                );
            }
        }
    }
}

/// The base loop of the AFC-DISO paper (Section III): stable, largest closed-loop pole
/// 0.99478 over 39 states (README); every closed-loop pole `z` makes `1 + L(z)` vanish, or is
/// an open-loop mode the loop cannot move (a notch zero exactly on a plant pole: the 467 Hz
/// mode of the lower piezo and its `ζ_n = 0.02` notch).
#[test]
fn afc_diso_base_loop_closed_loop_poles_are_the_roots_of_one_plus_l() {
    let ctl = Ctl::new(
        &chains(Injection::BeforeNotch),
        AfcBank::empty(),
        Injection::ControllerInput,
    )
    .unwrap();
    let p = plants();
    let cl = closed_loop_ss(&ctl, &p, false).unwrap();
    assert_eq!(cl.order(), 39);
    let m = cl.max_pole_magnitude();
    eprintln!("base loop: largest closed-loop pole {m:.5}");
    assert!((m - 0.99478).abs() < 5e-6, "{m}");
    // |1 + L| at the closed-loop poles is tiny compared with |L| there (1e-3: the eigenvalues
    // of this ill-scaled 39-state matrix carry errors of ~1e-9, which |dL/dz| ~ 1e4 turns into
    // |1 + L| ~ 1e-5)
    let ol = open_loop_ss(&ctl, &p, false).unwrap();
    let at = |z: afc_core::Complex<f64>| {
        use nalgebra::DMatrix;
        let c = |m: &DMatrix<f64>| m.map(|v| afc_core::Complex::new(v, 0.0));
        let n = ol.order();
        let zi = DMatrix::<afc_core::Complex<f64>>::identity(n, n) * z - c(ol.a());
        let x = zi.lu().solve(&c(ol.b())).unwrap();
        (c(ol.c()) * x)[(0, 0)] + ol.d()[(0, 0)]
    };
    let open = ol.eigenvalues();
    let mut hidden = 0;
    for z in cl.eigenvalues() {
        if open.iter().any(|p| (p - z).norm() < 1e-6) {
            hidden += 1;
            continue;
        }
        let r = at(z);
        assert!(
            (1.0 + r).norm() <= 1e-3 * r.norm().max(1.0),
            "z = {z}: L = {r}"
        );
    }
    assert!(hidden <= 4, "{hidden} hidden modes");
}

/// The argument principle on the characteristic function counts the same closed-loop poles
/// as the eigenvalues of the assembled (balanced) matrix, at radii from 0.99 to 1 + 1e-6,
/// for the AFC-DISO loops with two injection arrangements, with and without the banks (up
/// to 83 states, poles within 1e-6 of the circle beside unit-circle bank poles): two
/// computations that share only the blocks' coefficients. Each radius is at least 1e-8 from
/// every eigenvalue (the closest: a pole at `|z| = 1 + 0.975e-6`, 210 Hz).
///
/// The paper's arrangement (shared bank at the controller inputs, the actuators' before the
/// notches) is marginal with the banks: the shared and the actuators' banks share harmonics,
/// and two channels on one harmonic leave a mode exactly on the unit circle, at that
/// harmonic. With the injection points swapped (θ of Tables 5–6 no longer fit) it is
/// unstable (poles at 1.00047, 30.6 Hz).
#[test]
fn argument_principle_counts_the_eigenvalues_of_every_afc_diso_loop() {
    let p = plants();
    for (shared_at, own_at, with_banks) in [
        (
            Injection::ControllerInput,
            Injection::BeforeNotch,
            Stability::Marginal,
        ),
        (
            Injection::BeforeNotch,
            Injection::ControllerInput,
            Stability::Unstable,
        ),
    ] {
        let ctl = Ctl::new(&chains(own_at), bank(&TABLE5, LAMBDA_TABLE5), shared_at).unwrap();
        for with_afc in [false, true] {
            let eig = closed_loop_ss(&ctl, &p, with_afc).unwrap().eigenvalues();
            let chi = characteristic(&ctl, &p, with_afc).unwrap();
            for radius in [0.99, 0.995, 0.999, 0.9995, 0.9999, 1.0 - 1e-6, 1.0 + 1e-6] {
                let gap = eig
                    .iter()
                    .map(|z| (z.norm() - radius).abs())
                    .fold(f64::INFINITY, f64::min);
                assert!(gap > 1e-8, "radius {radius} too close to a pole ({gap})");
                let direct = eig.iter().filter(|z| z.norm() > radius).count();
                assert_eq!(
                    zeros_outside(&chi, radius),
                    Ok(direct),
                    "{shared_at:?}/{own_at:?} afc {with_afc} radius {radius}"
                );
            }
            let s = closed_loop_stability(&ctl, &p, &p, with_afc).unwrap();
            let want = if with_afc {
                with_banks
            } else {
                Stability::Stable
            };
            assert_eq!(
                s.verdict(),
                Verdict::Agreed(want),
                "{shared_at:?}/{own_at:?}"
            );
            if want == Stability::Marginal {
                assert!((s.max_pole_magnitude() - 1.0).abs() < 1e-9);
                let h = s.max_pole_angle() / (core::f64::consts::TAU * TS) / REFERENCE_HZ;
                let shared = |h: u32| {
                    TABLE5.iter().any(|t| t.0 == h)
                        && TABLE6_LOWER.iter().chain(&TABLE6_UPPER).any(|t| t.0 == h)
                };
                assert!(
                    (h - h.round()).abs() < 1e-6 && shared(h.round() as u32),
                    "h = {h}"
                );
            }
        }
    }
}

#[test]
fn plant_count_must_match_the_chains() {
    let ctl = Ctl::new(
        &chains(Injection::BeforeNotch),
        AfcBank::empty(),
        Injection::ControllerInput,
    )
    .unwrap();
    assert!(open_loop_ss(&ctl, &plants()[..1], false).is_err());
    let int = Biquad::first_order([1.0, 0.0], [1.0, -1.0]).unwrap();
    let c = SosCascade::<f64, 2>::from_sections(1.0, &[int]).unwrap();
    let one = MisoController::<f64, 1, 2, 2, 0, 0>::new(
        &[ActuatorChain::new(c, SosCascade::identity())],
        AfcBank::empty(),
        Injection::ControllerInput,
    )
    .unwrap();
    // an integrator on z^-1/(1 − 0.5 z^-1): a stable loop, poles inside the unit circle
    let one_x = |v: f64| nalgebra::DMatrix::from_element(1, 1, v);
    let g = DiscreteSs::new(one_x(0.5), one_x(1.0), one_x(0.2), one_x(0.0), 0.001).unwrap();
    assert!(
        closed_loop_ss(&one, &[g], false)
            .unwrap()
            .max_pole_magnitude()
            < 1.0
    );
}

#[test]
fn period_of_finds_the_smallest_common_period_and_refuses_the_rest() {
    assert_eq!(
        period_of(&[10.0, 30.0, 210.0], 2000.0).unwrap(),
        (200, vec![1, 3, 21])
    );
    assert_eq!(
        period_of(&[10.0, 17.3], 2000.0).unwrap(),
        (20_000, vec![100, 173])
    );
    assert_eq!(period_of(&[1000.0 / 3.0], 1000.0).unwrap(), (3, vec![1]));
    // √2 Hz alone is a harmonic of some period within 1e-9; √2 and √3 Hz share none ≤ 2^28
    let (m, h) = period_of(&[2f64.sqrt()], 2000.0).unwrap();
    let f = 2000.0 * f64::from(h[0]) / f64::from(m);
    assert!((f / 2f64.sqrt() - 1.0).abs() <= 1e-9, "{m} {h:?}");
    assert!(period_of(&[2f64.sqrt(), 3f64.sqrt()], 2000.0).is_err());
    assert!(period_of(&[0.0], 2000.0).is_err());
    assert!(period_of(&[10.0], -1.0).is_err());
    let b = bank_hz::<3>(&[20.0, 60.0, 100.0], 10_000.0, &[1e-3; 3], &[0.1; 3]).unwrap();
    assert_eq!(b.harmonics().collect::<Vec<_>>(), vec![1, 3, 5]);
}
