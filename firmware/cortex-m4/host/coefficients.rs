//! Host side (std): the firmware's [`LoopCoefficients`] from the controller `nanoservo run`
//! designs for `scenarios/afc_diso.toml` (sim-harness's `run::design` through the AFC-DISO
//! reproduction's [`Setup`]): its f64 run-time blocks rounded once to `f32`, exactly as
//! `MisoController::cast::<f32>` rounds them (`nanoservo run --float f32`). Included (with
//! `#[path]`) by the firmware's `build.rs`, by `crates/nanoservo-cli/tests/it/firmware_reference.rs`
//! and by the simulation bench; expects `closed_loop` (src/closed_loop.rs) to be a sibling
//! module.

use super::closed_loop::{
    BankCoefficients, ChainCoefficients, LoopCoefficients, Section, ZohBlock, ZohPlant,
    CONTROLLER_SECTIONS, NOTCHES, PERIOD, SAMPLE_RATE_HZ,
};
use afc_core::{AfcBank, Biquad, SosCascade};
use diso_plant::{ModalSum, ModalZohPlant};
use papers::afc_diso::closed_loop::{PaperBanks, Scheme};
use papers::afc_diso::setup::Setup;
use sim_harness::run::SimChain;

fn section(s: &Biquad<f64>) -> Section {
    let (b, a) = (s.b(), s.a());
    [b[0], b[1], b[2], a[1], a[2]].map(|v| v as f32)
}

fn sections<const N: usize, const C: usize>(
    c: &SosCascade<f64, C>,
    what: &str,
) -> Result<[Section; N], String> {
    let v: Vec<Section> = c.sections().iter().map(section).collect();
    v.try_into().map_err(|v: Vec<Section>| {
        format!(
            "{what}: {} sections, the firmware is built for {N}",
            v.len()
        )
    })
}

fn chain(c: &SimChain<f64>, what: &str) -> Result<ChainCoefficients, String> {
    let (lo, hi) = c
        .limit()
        .map(|l| l.limits())
        .ok_or_else(|| format!("{what}: no command limit"))?;
    Ok(ChainCoefficients {
        controller: sections::<CONTROLLER_SECTIONS, _>(c.controller(), what)?,
        notch: sections::<NOTCHES, _>(c.notch(), what)?,
        limit: [lo as f32, hi as f32],
    })
}

/// A bank's tick constants rounded to `f32` (capacity `N` = its length).
pub fn bank<const N: usize, const C: usize>(
    b: &AfcBank<f64, C>,
    what: &str,
) -> Result<BankCoefficients<N>, String> {
    if b.len() != N {
        return Err(format!(
            "{what}: {} channels, the firmware is built for {N}",
            b.len()
        ));
    }
    let mut out = BankCoefficients {
        period: b.period(),
        harmonics: [0; N],
        lambda_cos_theta: [0.0; N],
        lambda_sin_theta: [0.0; N],
    };
    for (i, (h, l)) in b.harmonics().zip(b.channels_learning()).enumerate() {
        out.harmonics[i] = h;
        out.lambda_cos_theta[i] = l.lambda_cos_theta() as f32;
        out.lambda_sin_theta[i] = l.lambda_sin_theta() as f32;
    }
    Ok(out)
}

fn plant<const M: usize>(g: &ModalSum, ts: f64) -> Result<ZohPlant<M>, String> {
    let p = ModalZohPlant::<f32>::new(g, ts).map_err(|e| e.to_string())?;
    let blocks: Vec<ZohBlock> = p
        .blocks()
        .iter()
        .map(|b| ZohBlock {
            a: b.a,
            b: b.b,
            c: b.c,
        })
        .collect();
    Ok(ZohPlant {
        blocks: blocks
            .try_into()
            .map_err(|v: Vec<ZohBlock>| format!("expected {M} modes, got {}", v.len()))?,
    })
}

/// The coefficients of the firmware's loop: the previous scheme (Table 5) that `nanoservo run
/// scenarios/afc_diso.toml --set afc_scheme=shared` runs, nominal plants.
pub fn loop_coefficients() -> Result<LoopCoefficients, String> {
    let setup = Setup::paper().map_err(|e| e.to_string())?;
    if setup.period != PERIOD as usize {
        return Err(format!(
            "the firmware is built for {PERIOD} samples per reference period; \
             scenarios/afc_diso.toml gives {}",
            setup.period
        ));
    }
    if setup.fs_hz != f64::from(SAMPLE_RATE_HZ) {
        return Err(format!(
            "the firmware is built for a {SAMPLE_RATE_HZ} Hz loop; \
             scenarios/afc_diso.toml gives {} Hz",
            setup.fs_hz
        ));
    }
    let ctl = setup
        .controller(Scheme::Previous)
        .map_err(|e| e.to_string())?;
    let [lp, up] = ctl.chains() else {
        return Err("the AFC-DISO file must have two actuators".into());
    };
    Ok(LoopCoefficients {
        lower: chain(lp, "lower")?,
        upper: chain(up, "upper")?,
        shared: bank(ctl.shared_bank(), "Table 5")?,
        plant_lp: plant(&setup.lower.model, setup.ts)?,
        plant_up: plant(&setup.upper.model, setup.ts)?,
        r_amplitude_um: setup.reference_amplitude_um as f32,
        twiddle: core::array::from_fn(|n| {
            let (s, c) = (core::f64::consts::TAU * n as f64 / f64::from(PERIOD)).sin_cos();
            (c as f32, s as f32)
        }),
    })
}

/// Table 6's banks (the proposed scheme, timed by the firmware).
pub fn proposed_banks() -> Result<PaperBanks, String> {
    Setup::paper()
        .and_then(Setup::paper_banks)
        .map_err(|e| e.to_string())
}
