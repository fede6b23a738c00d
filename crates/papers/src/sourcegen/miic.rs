//! Generated data of the MIIC paper (`diso_plant::presets::miic`), from its scenario file.
//!
//! `scenarios/miic.toml` is the single source of the paper's setup; `diso_plant::presets::miic`
//! keeps Rust constants of it (for its doc examples and tests, `ilc`'s tests and the firmware),
//! written here into [`PRESETS_DATA`], which `crates/diso-plant/src/presets/miic.rs`
//! `include!`s into a private `data` module and re-exports with its documentation:
//! the sample time (`1/sample_rate_hz`), eq. (24) (`[coupled.plant_xx]`: zeros, poles, gain
//! and its one right-half-plane zero), eq. (25) (`[coupled.controller]`), and the coupling
//! presets `PRIMARY`/`STRONG` (`[coupled.couplings.primary]` / `.strong`).

use super::{lit, SourcegenError, HEADER};
use crate::paper_files;
use sim_harness::scenario_file::coupled::{CouplingTerm, Discretization};
use sim_harness::scenario_file::PlantKind;
use std::fmt::Write as _;

/// The scenario file.
pub const FILE: &str = "miic.toml";
/// The generated part of `diso_plant::presets::miic` (workspace-relative path).
pub const PRESETS_DATA: &str = "crates/diso-plant/src/presets/miic_data.rs";

fn roots(name: &str, doc: &str, r: &[[f64; 2]]) -> String {
    let mut s = format!(
        "/// {doc}\npub const {name}: [(f64, f64); {}] = [\n",
        r.len()
    );
    for &[re, im] in r {
        let _ = writeln!(s, "    ({}, {}),", lit(re), lit(im));
    }
    s.push_str("];\n");
    s
}

fn poly(name: &str, doc: &str, c: &[f64]) -> String {
    let v: Vec<String> = c.iter().map(|&x| lit(x)).collect();
    format!(
        "/// {doc}\npub const {name}: [f64; {}] = [{}];\n",
        c.len(),
        v.join(", ")
    )
}

fn coupling(name: &str, doc: &str, t: &CouplingTerm) -> String {
    format!(
        "/// {doc}\npub const {name}: Coupling = Coupling {{\n    kappa: {},\n    f_zero_hz: {},\n    f_pole_hz: {},\n}};\n",
        lit(t.kappa),
        lit(t.f_zero_hz),
        lit(t.f_pole_hz)
    )
}

/// The text of [`PRESETS_DATA`], from `scenarios/miic.toml`.
///
/// Errors: the file does not parse, or does not have the preset's form (a ZPK `plant_xx`, no
/// `plant_yy` (eq. (24) is both axes), exactly one right-half-plane zero, a ZOH controller,
/// coupling sets `primary` and `strong`).
pub fn generate() -> Result<String, SourcegenError> {
    let form = |rule| SourcegenError::MiicPresetForm { rule };
    let (s, _src) = paper_files::load(FILE, &[])?;
    let c = s
        .coupled
        .as_ref()
        .ok_or(form("expected a [coupled] section"))?
        .get_ref();
    let p = c.plant_xx.get_ref();
    let (Some(zeros), Some(poles), Some(gain)) = (&p.zeros, &p.poles, p.gain) else {
        return Err(form("coupled.plant_xx: expected zeros, poles, gain"));
    };
    if p.kind != PlantKind::Zpk || c.plant_yy.is_some() {
        return Err(form(
            "the preset is eq. (24) on both axes: expected a zpk plant_xx and no plant_yy",
        ));
    }
    let rhp: Vec<f64> = zeros
        .iter()
        .filter(|z| z[0] > 0.0)
        .map(|z| {
            if z[1] == 0.0 {
                Ok(z[0])
            } else {
                Err(form("coupled.plant_xx: the preset's NMP zero must be real"))
            }
        })
        .collect::<Result<_, _>>()?;
    let [nmp] = rhp[..] else {
        return Err(form(
            "coupled.plant_xx: expected exactly one right-half-plane zero (NMP_ZERO)",
        ));
    };
    let ctl = c.controller.get_ref();
    if ctl.discretization != Discretization::Zoh {
        return Err(form(
            "coupled.controller: the preset's C(z) is the ZOH of eq. (25)",
        ));
    }
    let set = |name: &str| {
        c.couplings
            .get(name)
            .map(|s| *s.get_ref())
            .ok_or_else(|| SourcegenError::NoCoupling(name.to_string()))
    };
    let (primary, strong) = (set("primary")?, set("strong")?);
    let fs = *s.sample_rate_hz.get_ref();
    let mut o = String::from(HEADER);
    o.push_str("// Source: scenarios/miic.toml (the MIIC paper); included by presets/miic.rs.\n\n");
    let _ = writeln!(
        o,
        "/// `1 / sample_rate_hz`, s.\npub const TS: f64 = {};",
        lit(1.0 / fs)
    );
    let _ = writeln!(
        o,
        "/// `[coupled.plant_xx] gain`.\npub const K_EQ24: f64 = {};",
        lit(gain)
    );
    o.push_str(&roots(
        "ZEROS_EQ24",
        "`[coupled.plant_xx] zeros`, rad/s.",
        zeros,
    ));
    o.push_str(&roots(
        "POLES_EQ24",
        "`[coupled.plant_xx] poles`, rad/s.",
        poles,
    ));
    let _ = writeln!(
        o,
        "/// The right-half-plane zero of `[coupled.plant_xx]`, rad/s.\npub const NMP_ZERO: f64 = {};",
        lit(nmp)
    );
    o.push_str(&poly("C_NUM_EQ25", "`[coupled.controller] num`.", &ctl.num));
    o.push_str(&poly("C_DEN_EQ25", "`[coupled.controller] den`.", &ctl.den));
    o.push_str(&coupling(
        "PRIMARY_XY",
        "`[coupled.couplings.primary] xy`.",
        &primary.xy,
    ));
    o.push_str(&coupling(
        "PRIMARY_YX",
        "`[coupled.couplings.primary] yx`.",
        &primary.yx,
    ));
    o.push_str(&coupling(
        "STRONG_XY",
        "`[coupled.couplings.strong] xy`.",
        &strong.xy,
    ));
    o.push_str(&coupling(
        "STRONG_YX",
        "`[coupled.couplings.strong] yx`.",
        &strong.yx,
    ));
    Ok(o)
}

/// Every file this module generates: `(workspace-relative path, text)`.
pub fn generated_files() -> Result<Vec<(&'static str, String)>, SourcegenError> {
    Ok(vec![(PRESETS_DATA, generate()?)])
}
