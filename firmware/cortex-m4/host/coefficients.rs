//! Host side (std): the firmware's [`LoopCoefficients`] from `diso_plant::presets::afc_diso`,
//! computed exactly as sim-harness's `scenarios::afc_diso::closed_loop::{controller, plant}`
//! do in `f64`, then rounded to `f32` where the run-time block is `f32`. Included (with
//! `#[path]`) by the firmware's `build.rs` and by `crates/sim-harness/tests/firmware_reference.rs`;
//! expects `closed_loop` (src/closed_loop.rs) to be a sibling module.

use super::closed_loop::{
    BankCoefficients, ChainCoefficients, LoopCoefficients, ZohBlock, ZohPlant, PERIOD,
};
use diso_plant::notch::matched_notch;
use diso_plant::presets::afc_diso as preset;
use diso_plant::{ModalSum, ModalZohPlant};

fn notches(table: &[(f64, f64, f64); 4]) -> Result<[[f32; 6]; 4], String> {
    let mut out = [[0.0; 6]; 4];
    for (o, &(f0, zn, zd)) in out.iter_mut().zip(table) {
        let s = matched_notch(1.0 / preset::TS, f0, zn, zd).map_err(|e| e.to_string())?;
        let (b, a) = (s.b(), s.a());
        *o = [b[0], b[1], b[2], a[0], a[1], a[2]].map(|v| v as f32);
    }
    Ok(out)
}

fn plant<const M: usize>(g: &ModalSum) -> Result<ZohPlant<M>, String> {
    let p = ModalZohPlant::<f32>::new(g, preset::TS).map_err(|e| e.to_string())?;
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

/// The coefficients of the firmware's loop (previous scheme, Table 5, nominal plants).
pub fn loop_coefficients() -> Result<LoopCoefficients, String> {
    let period = 1.0 / (preset::TS * preset::REFERENCE_HZ);
    if (period - f64::from(PERIOD)).abs() > 1e-9 {
        return Err(format!(
            "the firmware is built for {PERIOD} samples per reference period; \
             scenarios/afc_diso.toml gives {period}"
        ));
    }
    let (lp, up) = (preset::lower_piezo(), preset::upper_piezo());
    Ok(LoopCoefficients {
        lower: ChainCoefficients {
            c_num: preset::C_MLP_NUM,
            c_den: preset::C_MLP_DEN,
            notch: notches(&preset::LOWER_NOTCHES_TABLE3A)?,
            stroke_um: diso_plant::presets::afc_diso::LOWER_STROKE_UM as f32,
            dc_gain: lp.dc_gain() as f32,
        },
        upper: ChainCoefficients {
            c_num: preset::C_MUP_NUM,
            c_den: preset::C_MUP_DEN,
            notch: notches(&preset::UPPER_NOTCHES_TABLE4A)?,
            stroke_um: diso_plant::presets::afc_diso::UPPER_STROKE_UM as f32,
            dc_gain: up.dc_gain() as f32,
        },
        shared: BankCoefficients {
            harmonics: preset::TABLE5.map(|(h, _)| h),
            theta_rad: preset::TABLE5.map(|(_, deg)| deg.to_radians() as f32),
            lambda: preset::LAMBDA_TABLE5 as f32,
        },
        plant_lp: plant(&lp)?,
        plant_up: plant(&up)?,
        r_amplitude_um: preset::REFERENCE_AMPLITUDE_UM as f32,
    })
}
