//! `P.c`: the tick, in the Rust `f32` controller's operation order.
//!
//! Written with `@` for the prefix (`@U` upper case); the helpers ([`super::helpers`]) are
//! emitted only when the module uses them (an unused `static` function is a warning).

use super::header::{About, SIGN_CONVENTION};
use super::helpers::{helpers, lit};
use super::model::{Bank, Chain, GapPhasor, Module, Section};
use afc_core::miso::Injection;
use std::fmt::Write as _;

/// A flat `static const` array with a comment.
fn array(o: &mut String, ty: &str, name: &str, values: &[String], comment: &str) {
    let _ = writeln!(o, "/* {comment} */");
    let _ = writeln!(o, "static const {ty} {name}[{}] = {{", values.len());
    for row in values.chunks(5) {
        let _ = writeln!(o, "    {},", row.join(", "));
    }
    let _ = writeln!(o, "}};");
}

fn section_values(sections: &[Section], cmsis: bool) -> Vec<String> {
    sections
        .iter()
        .flat_map(|s| {
            let [b0, b1, b2, a1, a2] = *s;
            if cmsis {
                [b0, b1, b2, -a1, -a2]
            } else {
                [b0, b1, b2, a1, a2]
            }
        })
        .map(lit)
        .collect()
}

/// The bank's constant tables and its `@_afc_bank` value `name`.
fn bank_data(o: &mut String, name: &str, b: &Bank, fs_hz: f64, what: &str) {
    let hz: Vec<String> = b
        .harmonics
        .iter()
        .map(|&h| format!("{}", fs_hz * f64::from(h) / f64::from(b.period)))
        .collect();
    let learning: Vec<String> = b.learning.iter().flatten().map(|&v| lit(v)).collect();
    array(
        o,
        "float",
        &format!("{name}_learning"),
        &learning,
        &format!(
            "{what}: {} channels at harmonics {:?} of M = {} samples ({} Hz); per channel\n \
             * {{lambda cos theta, lambda sin theta}} of eqs. (12)-(13)",
            b.learning.len(),
            b.harmonics,
            b.period,
            hz.join(", ")
        ),
    );
    let rotations: Vec<String> = b.rotations.iter().map(|r| format!("{r}u")).collect();
    array(
        o,
        "uint16_t",
        &format!("{name}_rotations"),
        &rotations,
        "gap-phasor rotations before each channel",
    );
    let gap_phasor = match b.gap_phasor {
        GapPhasor::Base => 0,
        GapPhasor::BaseSquared => 1,
        GapPhasor::Own => 2,
    };
    let _ = writeln!(
        o,
        "static const @_afc_bank {name} = {{\n    {name}_learning, {name}_rotations, {}u, {}u, {}u, {}u, {gap_phasor}, {}\n}};\n",
        b.learning.len(),
        b.period,
        b.base,
        b.gap,
        lit(b.rad_per_quarter_count)
    );
}

/// `x + (a + b)` of the addends present, as the Rust tick groups them (it adds `−0`, the
/// exact identity, for an absent one, so leaving it out changes nothing).
fn plus(x: &str, terms: &[&str]) -> String {
    match terms {
        [] => x.to_string(),
        [t] => format!("{x} + {t}"),
        _ => format!("{x} + ({})", terms.join(" + ")),
    }
}

fn bank_call(name: &str, state: &str, b: &Bank, learn: &str) -> String {
    let gap = if b.gap_phasor == GapPhasor::Own {
        format!("&{state}_gap_phase")
    } else {
        "0".to_string()
    };
    format!("@_afc_tick(&{name}, {state}, &{state}_phase, {gap}, e, {learn})")
}

/// The tick's code of chain `i`.
fn chain_tick(o: &mut String, i: usize, c: &Chain, m: &Module, cmsis: bool) {
    let f = &c.field;
    let st = format!("s->{f}");
    let (nc, nn) = (c.controller.len(), c.notch.len());
    let shared_at = m.shared.as_ref().map(|_| m.shared_injection);
    let own_at = c.bank.as_ref().map(|_| c.injection);
    let at = |inj: Injection| {
        let mut t = Vec::new();
        if shared_at == Some(inj) {
            t.push("a_s");
        }
        if own_at == Some(inj) {
            t.push("a");
        }
        t
    };
    let _ = writeln!(
        o,
        "    /* Actuator {i}, `{}` ([[actuator]] `{}`): x = e{}, v = N(C x{}), u = clamp(v) to {}. */\n    {{",
        c.name,
        c.name,
        at(Injection::ControllerInput)
            .iter()
            .map(|t| format!(" + {t}"))
            .collect::<String>(),
        at(Injection::BeforeNotch)
            .iter()
            .map(|t| format!(" + {t}"))
            .collect::<String>(),
        if c.limit.limited {
            format!("[{}, {}] V", c.limit.min, c.limit.max)
        } else {
            "+-FLT_MAX (no limit)".into()
        }
    );
    if let Some(b) = &c.bank {
        let _ = writeln!(
            o,
            "        const float a = {};",
            bank_call(
                &format!("@_{f}_afc"),
                &format!("{st}.afc"),
                b,
                &format!("!{st}.clipped")
            )
        );
    }
    let _ = writeln!(
        o,
        "        const float x = {};",
        plus("e", &at(Injection::ControllerInput))
    );
    let keep = if cmsis { "old" } else { "next" };
    if nc > 0 {
        let _ = writeln!(o, "        float {keep}[{}];", 2 * nc);
    }
    let _ = writeln!(o, "        float v = x;\n        int hit;");
    let bn = at(Injection::BeforeNotch);
    if cmsis {
        if nc > 0 {
            let _ = writeln!(
                o,
                "        @_copy(old, {st}.controller, {}u);\n        \
                 arm_biquad_cascade_df2T_f32(&{st}.controller_df2t, &x, &v, 1u);\n        \
                 sum = @_register_sum({st}.controller, {nc}u, sum);",
                2 * nc
            );
        }
        if nn > 0 {
            if !bn.is_empty() {
                let _ = writeln!(o, "        v = {};", plus("v", &bn));
            }
            let _ = writeln!(
                o,
                "        arm_biquad_cascade_df2T_f32(&{st}.notch_df2t, &v, &v, 1u);\n        \
                 sum = @_register_sum({st}.notch, {nn}u, sum);"
            );
        } else if !bn.is_empty() {
            let _ = writeln!(o, "        v = {};", plus("v", &bn));
        }
    } else {
        if nc > 0 {
            let _ = writeln!(
                o,
                "        @_copy(next, {st}.controller, {}u);\n        \
                 v = @_cascade(@_{f}_controller, next, {nc}u, v, &sum);",
                2 * nc
            );
        }
        if nn > 0 {
            let _ = writeln!(
                o,
                "        v = @_cascade(@_{f}_notch, {st}.notch, {nn}u, {}, &sum);",
                plus("v", &bn)
            );
        } else if !bn.is_empty() {
            let _ = writeln!(o, "        v = {};", plus("v", &bn));
        }
    }
    if nc + nn == 0 {
        // the Rust chain's identity sections: their registers are NaN iff the input is not
        // finite, ±0 otherwise
        let _ = writeln!(o, "        sum = sum + 0.0f * v;");
    }
    let (lo, hi, nv) = (lit(c.limit.min), lit(c.limit.max), lit(c.limit.nan_value));
    let _ = writeln!(o, "        hit = !(v >= {lo} && v <= {hi});");
    let _ = writeln!(
        o,
        "        if (hit) {{\n            command[{i}] = @_clamp(v, {lo}, {hi}, {nv});"
    );
    let words = 2 * nc;
    if nc > 0 {
        match (cmsis, c.anti_windup) {
            (false, true) => {
                let _ = writeln!(
                    o,
                    "            if (!@_winds_up(@_{f}_controller, next, {st}.controller, {nc}u, v - command[{i}])) {{\n                \
                     @_copy({st}.controller, next, {words}u);\n            }}"
                );
            }
            (false, false) => {
                let _ = writeln!(o, "            @_copy({st}.controller, next, {words}u);");
            }
            (true, true) => {
                let _ = writeln!(
                    o,
                    "            if (@_winds_up(@_{f}_controller, {st}.controller, old, {nc}u, v - command[{i}])) {{\n                \
                     @_copy({st}.controller, old, {words}u);\n            }}"
                );
            }
            (true, false) => {}
        }
    }
    let _ = writeln!(o, "        }} else {{");
    if nc > 0 && !cmsis {
        let _ = writeln!(o, "            @_copy({st}.controller, next, {words}u);");
    }
    let _ = writeln!(
        o,
        "            command[{i}] = v;\n        }}\n        {st}.clipped = hit;\n        any = any | hit;\n    }}"
    );
}

/// Zeroes every register and learned `p`, `q` of the module (phases kept).
fn clear_all(o: &mut String, m: &Module) {
    if let Some(b) = &m.shared {
        let _ = writeln!(o, "    @_zero(s->shared_afc, {}u);", 2 * b.learning.len());
    }
    for c in &m.chains {
        let f = &c.field;
        for (name, n) in [
            ("controller", c.controller.len()),
            ("notch", c.notch.len()),
            ("afc", c.bank.as_ref().map_or(0, |b| b.learning.len())),
        ] {
            if n > 0 {
                let _ = writeln!(o, "    @_zero(s->{f}.{name}, {}u);", 2 * n);
            }
        }
    }
}

/// `P.c` of module `m`.
pub fn render(m: &Module, about: &About<'_>) -> String {
    let cmsis = about.cmsis;
    let mut body = String::new();
    // the data
    for c in &m.chains {
        let f = &c.field;
        if !c.controller.is_empty() {
            array(
                &mut body,
                "float",
                &format!("@_{f}_controller"),
                &section_values(&c.controller, cmsis),
                &format!(
                    "`{}`: main controller C(z) of [actuator.controller] (num/den), realized as {} sections\n \
                     * (diso_plant::iir, common factors removed), the gain folded into the first; {}",
                    c.name,
                    c.controller.len(),
                    if cmsis { "{b0, b1, b2, -a1, -a2} each (CMSIS-DSP's order)" } else { "{b0, b1, b2, a1, a2} each" }
                ),
            );
        }
        if !c.notch.is_empty() {
            array(
                &mut body,
                "float",
                &format!("@_{f}_notch"),
                &section_values(&c.notch, cmsis),
                &format!(
                    "`{}`: notch cascade N(z) of [[actuator.notch]] (a product, gain 1), {} sections",
                    c.name,
                    c.notch.len()
                ),
            );
        }
        if let Some(b) = &c.bank {
            let at = match c.injection {
                Injection::BeforeNotch => "after C, before the notches",
                Injection::ControllerInput => "at the controller input",
            };
            bank_data(
                &mut body,
                &format!("@_{f}_afc"),
                b,
                m.fs_hz,
                &format!("`{}`: AFC bank [actuator.afc], injected {at}", c.name),
            );
        }
    }
    if let Some(b) = &m.shared {
        bank_data(
            &mut body,
            "@_shared_afc",
            b,
            m.fs_hz,
            "shared AFC bank [afc], added to the error at every controller input",
        );
    }
    let data = std::mem::take(&mut body);
    // the recovery, init and tick
    let _ = writeln!(
        body,
        "/* An overflow this tick (afc_core::miso::MisoController's recovery): every register and\n \
         * learned p, q cleared (phases kept), every command the clamped 0. */\n\
         static void @_recover(@_state *s, float command[@U_ACTUATORS])\n{{"
    );
    clear_all(&mut body, m);
    let mut clipped = Vec::new();
    for (i, c) in m.chains.iter().enumerate() {
        let (lo, hi, nv) = (lit(c.limit.min), lit(c.limit.max), lit(c.limit.nan_value));
        let _ = writeln!(
            body,
            "    command[{i}] = @_clamp(0.0f, {lo}, {hi}, {nv});\n    s->{}.clipped = command[{i}] != 0.0f;",
            c.field
        );
        clipped.push(format!("s->{}.clipped", c.field));
    }
    let _ = writeln!(body, "    s->any_clipped = {};\n}}\n", clipped.join(" | "));
    let _ = writeln!(body, "void @_init(@_state *s)\n{{");
    clear_all(&mut body, m);
    for c in &m.chains {
        let f = &c.field;
        if let Some(b) = &c.bank {
            let _ = writeln!(body, "    s->{f}.afc_phase = 0u;");
            if b.gap_phasor == GapPhasor::Own {
                let _ = writeln!(body, "    s->{f}.afc_gap_phase = 0u;");
            }
        }
        if cmsis {
            for (name, n) in [("controller", c.controller.len()), ("notch", c.notch.len())] {
                if n > 0 {
                    let _ = writeln!(
                        body,
                        "    arm_biquad_cascade_df2T_init_f32(&s->{f}.{name}_df2t, {n}u, @_{f}_{name}, s->{f}.{name});"
                    );
                }
            }
        }
        let _ = writeln!(body, "    s->{f}.clipped = 0;");
    }
    if let Some(b) = &m.shared {
        let _ = writeln!(body, "    s->shared_afc_phase = 0u;");
        if b.gap_phasor == GapPhasor::Own {
            let _ = writeln!(body, "    s->shared_afc_gap_phase = 0u;");
        }
    }
    let _ = writeln!(body, "    s->any_clipped = 0;\n}}\n");
    let _ = writeln!(
        body,
        "void @_tick(@_state *s, float error, float command[@U_ACTUATORS])\n{{\n    \
         /* A NaN or infinite error counts as 0 (afc_core's non-finite policy). */\n    \
         const float e = @_finite(error) ? error : 0.0f;\n    float sum = 0.0f;\n    int any = 0;"
    );
    if let Some(b) = &m.shared {
        let _ = writeln!(
            body,
            "    /* shared bank, frozen while any command was clipped last tick */\n    const float a_s = {};",
            bank_call("@_shared_afc", "s->shared_afc", b, "!s->any_clipped")
        );
    }
    for (i, c) in m.chains.iter().enumerate() {
        chain_tick(&mut body, i, c, m, cmsis);
    }
    let _ = writeln!(
        body,
        "    s->any_clipped = any;\n    \
         /* One check for the tick: every bank output enters a section, and a non-finite input or\n     \
         * output of a section leaves a non-finite register. */\n    \
         if (!@_finite(sum)) {{\n        @_recover(s, command);\n    }}\n}}"
    );
    // the helpers this code uses (dependencies come first in the list)
    let all = helpers(cmsis);
    let mut used = vec![false; all.len()];
    let mut text = format!("{data}{body}");
    for (i, (token, h)) in all.iter().enumerate().rev() {
        if text.contains(token) {
            used[i] = true;
            text.push_str(h);
        }
    }
    let helper_text: String = all
        .iter()
        .zip(&used)
        .filter(|(_, &u)| u)
        .map(|((_, h), _)| format!("{h}\n"))
        .collect();
    let p = about.prefix;
    let mut o = format!(
        "/* {p}.c: the f32 controller of nanoservo scenario `{}`; generated by\n \
         * `{}`; do not edit.\n *\n \
         * Per actuator i (afc_core::miso): x_i = e + a_shared[controller input] + a_i[controller input],\n \
         * v_i = N_i(C_i x_i + a_i[before notch]), u_i = clamp_i(v_i); each AFC bank learns from e, then\n \
         * outputs (AFC-DISO paper, eqs. (11)-(14)), and is frozen in a tick after its actuator (the\n \
         * shared bank: any actuator) was clipped. Every value is the f32 one the Rust controller holds;\n \
         * every expression is the Rust f32 tick's, in its order (compile with -ffp-contract=off).\n *\n \
         * {SIGN_CONVENTION}",
        about.scenario, about.command
    );
    if cmsis {
        o.push_str(
            "\n * CMSIS-DSP's arm_biquad_cascade_df2T_f32 takes {b0, b1, b2, -a1, -a2} (feedback added): the\n \
             * arrays below are in that order.",
        );
    }
    let _ = write!(
        o,
        "\n */\n#include \"{p}.h\"\n\n{helper_text}{data}\n{body}\n"
    );
    o.replace("@U", &p.to_ascii_uppercase()).replace('@', p)
}
