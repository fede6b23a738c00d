//! The run-time `afc_core::miso::MisoController` (two chains, each two sections of controller
//! and notch, a 2-channel bank before the notches, a shared 2-channel bank, limits) built from
//! arbitrary coefficients through the validating constructors, then ticked with arbitrary
//! errors (NaN, ±inf, huge values included): never panics; commands finite and within their chain's limit, every state finite.
#![no_main]
use afc_core::afc::{AfcBank, AfcChannel};
use afc_core::miso::{ActuatorChain, Injection, MisoController};
use afc_core::{Biquad, Saturation, SosCascade};
use libfuzzer_sys::fuzz_target;

type Ctl = MisoController<f32, 2, 2, 2, 2, 2>;

fn section(c: &[f32]) -> Option<Biquad<f32>> {
    Biquad::new([c[0], c[1], c[2]], [1.0, c[3], c[4]]).ok()
}

fn bank(h: [u32; 2], m: u32, l: &[f32]) -> AfcBank<f32, 2> {
    let ch = |h, lc, ls| AfcChannel::from_period(h, m, lc, ls).ok();
    match (ch(h[0], l[0], l[1]), ch(h[1], l[2], l[3])) {
        (Some(a), Some(b)) => AfcBank::new(&[a, b]).unwrap_or_else(|_| AfcBank::empty()),
        _ => AfcBank::empty(),
    }
}

/// A chain and its command bound (`None`: unlimited).
fn chain(
    c: &[f32],
    h: [u32; 2],
    m: u32,
    at: bool,
) -> Option<(ActuatorChain<f32, 2, 2, 2>, Option<f32>)> {
    let sections = |o: usize| Some([section(&c[o..o + 5])?, section(&c[o + 5..o + 10])?]);
    let controller = SosCascade::new(c[20], sections(0)?).ok()?;
    let notch = SosCascade::new(1.0, sections(10)?).ok()?;
    let at = if at {
        Injection::BeforeNotch
    } else {
        Injection::ControllerInput
    };
    let limit = Saturation::new(-c[21].abs(), c[21].abs()).ok();
    let bound = limit.map(|_| c[21].abs());
    Some((
        ActuatorChain::new(controller, notch)
            .with_bank(bank(h, m, &c[22..26]), at)
            .with_limit(limit),
        bound,
    ))
}

/// Two chains' coefficients, the shared bank's `λ cos θ, λ sin θ`, harmonics and period,
/// injection flags, the error samples.
type Input = ([f32; 26], [f32; 26], [f32; 4], [u32; 5], u8, Vec<f32>);

fuzz_target!(|x: Input| {
    let (c0, c1, ls, hm, flags, es) = x;
    let (h, m) = ([hm[0] % 64, hm[1] % 64], hm[4] % 1000 + 3);
    let (Some((a, bound_a)), Some((b, bound_b))) = (
        chain(&c0, h, m, flags & 1 != 0),
        chain(&c1, [hm[2] % 64, hm[3] % 64], m, flags & 2 != 0),
    ) else {
        return;
    };
    let at = if flags & 4 != 0 {
        Injection::BeforeNotch
    } else {
        Injection::ControllerInput
    };
    let Ok(ctl) = Ctl::new(&[a, b], bank(h, m, &ls), at) else {
        return;
    };
    let mut s = ctl.new_state();
    for e in es.into_iter().take(512) {
        let out = ctl.process(&mut s, e);
        assert!(out.commands.iter().all(|u| u.is_finite()), "{out:?}");
        for (u, bound) in out.commands.iter().zip([bound_a, bound_b]) {
            assert!(
                bound.is_none_or(|l| u.abs() <= l),
                "{out:?} beyond ±{bound:?}"
            );
        }
        assert!(s.is_finite());
    }
});
