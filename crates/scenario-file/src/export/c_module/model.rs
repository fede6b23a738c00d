//! What the C module is made of, read off the run-time `f32` controller: every number is the
//! `f32` value the Rust tick reads, every plan (rotations, phase steps) the one it follows.

use super::super::ExportError;
use afc_core::miso::{ActuatorChain, Injection, MisoController};
use afc_core::{AfcBank, SosCascade};

/// One second-order section `{b0, b1, b2, a1, a2}` in the papers' convention
/// (`H(z) = (b0 + b1 z^-1 + b2 z^-2)/(1 + a1 z^-1 + a2 z^-2)`), as `afc_core::Biquad` holds it.
pub type Section = [f32; 5];

pub use afc_core::afc::GapPhasor;

/// An AFC bank (eqs. (11)–(13) per channel, learn then output; channels at harmonics of one
/// period, reached from one or two exact oscillators by complex rotation).
#[derive(Clone, Debug, PartialEq)]
pub struct Bank {
    /// period `M`, samples
    pub period: u32,
    /// per channel `{λ cos θ, λ sin θ}` (dimensionless ratio of output to error units)
    pub learning: Vec<[f32; 2]>,
    /// per channel its harmonic `h` of the period (`ωT = 2π h / M`)
    pub harmonics: Vec<u32>,
    /// per channel the gap-phasor rotations applied before it
    pub rotations: Vec<u16>,
    /// harmonic of the base oscillator (its phase step per tick, in `1/M` turns)
    pub base: u32,
    /// harmonic of the gap (the step between rotated channels)
    pub gap: u32,
    /// how the gap phasor is made
    pub gap_phasor: GapPhasor,
    /// `π/(2M)` rounded as the Rust `f32` oscillator computes it (`f32(π/2) / f32(M)`)
    pub rad_per_quarter_count: f32,
}

/// A command limit `[min, max]` (V) and the command a NaN maps to; unlimited chains have
/// `±f32::MAX` (the Rust controller's own clamp for them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limit {
    /// lower limit
    pub min: f32,
    /// upper limit
    pub max: f32,
    /// the command for a NaN (`0` clamped into the range)
    pub nan_value: f32,
    /// whether the scenario gave a limit
    pub limited: bool,
}

/// One actuator's chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    /// the actuator's name in the scenario (safe in a C comment)
    pub name: String,
    /// its C field name (a C identifier, unique in the module)
    pub field: String,
    /// main controller `C` sections, the gain folded into the first
    pub controller: Vec<Section>,
    /// notch cascade `N` sections (a product)
    pub notch: Vec<Section>,
    /// the actuator's own bank, if any
    pub bank: Option<Bank>,
    /// where its bank enters
    pub injection: Injection,
    /// the command limit
    pub limit: Limit,
    /// conditional integration of the controller when clipped
    pub anti_windup: bool,
}

/// The whole controller.
#[derive(Clone, Debug, PartialEq)]
pub struct Module {
    /// sample rate, Hz
    pub fs_hz: f64,
    /// the actuators, in the scenario's order
    pub chains: Vec<Chain>,
    /// the shared bank, if any
    pub shared: Option<Bank>,
    /// where the shared bank enters every chain
    pub shared_injection: Injection,
}

impl Module {
    /// The module of the `f32` controller `ctl` whose actuators are called `names`.
    ///
    /// Errors: a bank channel with leakage or an amplitude limit (the scenario files never
    /// design one; the module implements the plain learning step only).
    pub fn of<const A: usize, const C: usize, const NN: usize, const B: usize, const S: usize>(
        ctl: &MisoController<f32, A, C, NN, B, S>,
        names: &[&str],
        fs_hz: f64,
    ) -> Result<Self, ExportError> {
        let mut fields: Vec<String> = Vec::new();
        let mut chains = Vec::new();
        for (i, ch) in ctl.chains().iter().enumerate() {
            let name = names.get(i).copied().unwrap_or("actuator");
            let mut field = super::field_name(name);
            if fields.contains(&field) {
                field = format!("{field}_{i}");
            }
            fields.push(field.clone());
            chains.push(chain(ch, name, field)?);
        }
        Ok(Self {
            fs_hz,
            chains,
            shared: bank(ctl.shared_bank(), "the shared bank")?,
            shared_injection: ctl.shared_injection(),
        })
    }

    /// Whether any bank is present.
    pub fn has_banks(&self) -> bool {
        self.shared.is_some() || self.chains.iter().any(|c| c.bank.is_some())
    }
}

fn sections<const N: usize>(c: &SosCascade<f32, N>) -> Vec<Section> {
    c.sections()
        .iter()
        .map(|s| {
            let (b, a) = (s.b(), s.a());
            [b[0], b[1], b[2], a[1], a[2]]
        })
        .collect()
}

fn chain<const C: usize, const NN: usize, const B: usize>(
    ch: &ActuatorChain<f32, C, NN, B>,
    name: &str,
    field: String,
) -> Result<Chain, ExportError> {
    let limit = match ch.limit() {
        Some(l) => {
            let (min, max) = l.limits();
            Limit {
                min,
                max,
                nan_value: 0.0f32.max(min).min(max),
                limited: true,
            }
        }
        None => Limit {
            min: -f32::MAX,
            max: f32::MAX,
            nan_value: 0.0,
            limited: false,
        },
    };
    Ok(Chain {
        name: super::comment_safe(name),
        field,
        controller: sections(ch.controller()),
        notch: sections(ch.notch()),
        bank: bank(ch.bank(), &format!("the bank of `{name}`"))?,
        injection: ch.injection(),
        limit,
        anti_windup: ch.anti_windup(),
    })
}

fn bank<const N: usize>(b: &AfcBank<f32, N>, what: &str) -> Result<Option<Bank>, ExportError> {
    if b.is_empty() {
        return Ok(None);
    }
    if let Some(i) = b.channels_learning().iter().position(|l| !l.is_plain()) {
        return Err(ExportError::NotPlainLearning {
            bank: what.to_string(),
            channel: i,
        });
    }
    let plan = b.rotation_plan();
    let period = b.period();
    Ok(Some(Bank {
        period,
        learning: b
            .channels_learning()
            .iter()
            .map(|l| [l.lambda_cos_theta(), l.lambda_sin_theta()])
            .collect(),
        harmonics: b.harmonics().collect(),
        rotations: plan.rotations.to_vec(),
        base: plan.base,
        gap: plan.gap,
        gap_phasor: plan.gap_phasor,
        rad_per_quarter_count: (std::f64::consts::FRAC_PI_2 as f32) / (period as f32),
    }))
}
