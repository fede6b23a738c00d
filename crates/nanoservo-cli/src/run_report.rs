//! The report of `nanoservo run` for an `[[actuator]]` scenario, for a person: the text
//! summary ([`render`]: loop table, AFC banks, simulation), the stability cell and note of a
//! loop, and the `--out DIR` files ([`write_outputs`]: `trace.csv`, `report.json` and the
//! sensitivity, error and output figures). [`sim_harness::run`] designs, analyses and simulates and
//! returns data ([`RunReport`], [`RunOutput`]); rendering it is this module's one job.

use afc_core::Complex;
use report::staging::OutputError;
use report::svg::{Axis, Figure, Panel, Series};
use report::table::{num, opt_num, Table};
use sim_harness::run::{LoopReport, PoleCounts, RunOutput, RunReport};
use sim_harness::sections::SectionOutput;
use std::path::Path;

/// The `stable` cell of the loop table: `yes`, `NO`, `marginal (F Hz)` or `UNRESOLVED`.
pub fn stability_cell(l: &LoopReport) -> String {
    match l.stability {
        "stable" => "yes".to_string(),
        "unstable" => "NO".to_string(),
        "marginal" => format!("marginal ({} Hz)", num(l.closed_loop_max_pole_hz, 1)),
        _ => "UNRESOLVED".to_string(),
    }
}

/// A line explaining a marginal or unresolved verdict (`None` for stable/unstable).
pub fn stability_note(l: &LoopReport) -> Option<String> {
    let c = &l.stability_check;
    let counts = |p: &PoleCounts| {
        format!(
            "{} ({} poles beyond |z| = 1 - {band:e}, {} beyond 1 + {band:e})",
            p.stability,
            p.beyond_inner,
            p.beyond_outer,
            band = c.marginal_band
        )
    };
    match l.stability {
        "marginal" => Some(format!(
            "marginal: a closed-loop pole within {:e} of the unit circle, |z| = {:.9} at {} Hz: \
             a mode that barely decays (e.g. an AFC channel with a tiny path gain at its \
             harmonic) or lies on the circle (e.g. two AFC channels on one harmonic)",
            c.marginal_band,
            l.closed_loop_max_pole_magnitude,
            num(l.closed_loop_max_pole_hz, 3)
        )),
        "unresolved" => Some(format!(
            "WARNING: stability unresolved: the eigenvalues say {}, the argument principle says {}",
            counts(&c.eigenvalues),
            match (&c.argument_principle, &c.argument_principle_error) {
                (Some(p), _) => counts(p),
                (None, Some(e)) => format!("nothing ({e})"),
                (None, None) => "nothing".to_string(),
            }
        )),
        _ => None,
    }
}

/// The human-readable summary.
pub fn render(r: &RunReport) -> String {
    let mut t = Table::new([
        "",
        "GM [dB]",
        "at [Hz]",
        "PM [deg]",
        "at [Hz]",
        "max|S| [dB]",
        "at [Hz]",
        "max |pole|",
        "stable",
    ])
    .title(format!(
        "scenario `{}` at {} Hz: loop analysis",
        r.name, r.sample_rate_hz
    ));
    let mut row = |name: &str, l: &LoopReport| {
        t.row([
            name.to_string(),
            num(l.gain_margin_db, 2),
            opt_num(l.phase_crossover_hz, 1),
            num(l.phase_margin_deg, 2),
            opt_num(l.gain_crossover_hz, 1),
            num(l.max_sensitivity_db, 2),
            num(l.max_sensitivity_at_hz, 1),
            num(l.closed_loop_max_pole_magnitude, 5),
            stability_cell(l),
        ]);
    };
    row("base loop", &r.base_loop);
    if let Some(a) = &r.afc_loop {
        row("with AFC (LTI equivalent)", a);
    }
    let mut out = t.render();
    let loops = std::iter::once(("base loop", &r.base_loop))
        .chain(r.afc_loop.as_ref().map(|a| ("with AFC", a)));
    for (name, l) in loops {
        if let Some(note) = stability_note(l) {
            out.push_str(&format!("{name}: {note}\n"));
        }
    }
    for b in &r.afc_banks {
        let mut t = Table::new(["harmonic [Hz]", "lambda", "theta [deg]"])
            .title(format!("AFC bank `{}` (theta {})", b.bank, b.theta_source));
        for ((f, l), th) in b.harmonics_hz.iter().zip(&b.lambda).zip(&b.theta_deg) {
            t.row([num(*f, 2), num(*l, 4), num(*th, 2)]);
        }
        out.push('\n');
        out.push_str(&t.render());
    }
    if let Some(s) = &r.simulation {
        let mut t = Table::new(["quantity", "value"]).title(format!(
            "simulation: {} s, evaluated over [{}, {}] s, controller in {}",
            s.duration_s,
            s.evaluated_from_s,
            s.duration_s,
            s.controller_float.name()
        ));
        t.row(["error RMS".to_string(), num(s.error_rms, 5)]);
        t.row(["error MAX".to_string(), num(s.error_max, 5)]);
        for [f, a] in &s.harmonic_residuals {
            t.row([format!("residual at {} Hz", num(*f, 2)), num(*a, 5)]);
        }
        for a in &s.actuators {
            t.row([
                format!("{}: max |y| (stroke)", a.name),
                format!("{} ({})", num(a.max_abs_output, 4), opt_num(a.stroke, 4)),
            ]);
            t.row([
                format!("{}: max |u| (limit), saturated", a.name),
                format!(
                    "{} ({}), {:.2} %",
                    num(a.max_abs_command, 4),
                    a.command_limit
                        .map_or("-".to_string(), |l| format!("{}..{}", l[0], l[1])),
                    100.0 * a.saturated_fraction
                ),
            ]);
        }
        out.push('\n');
        out.push_str(&t.render());
    }
    out
}

/// Writes `trace.csv`, `error.svg`, `outputs.svg` and `sensitivity.svg` of a run into `dir`
/// (created). The files are first written into a temporary sibling directory, then renamed,
/// so `dir` never holds a half-written set.
pub fn write_outputs(out: &RunOutput, dir: &Path) -> Result<(), OutputError> {
    report::staging::write_staged(dir, |tmp| write_into(out, tmp))
}

fn write_into(out: &RunOutput, dir: &Path) -> Result<(), OutputError> {
    let w = |name: &str, text: &str| {
        std::fs::write(dir.join(name), text).map_err(|source| OutputError::Write {
            name: name.to_string(),
            source,
        })
    };
    let fs = out.design.fs_hz;
    let freqs: Vec<f64> = (0..600)
        .map(|i| 10f64.powf(0.0 + (fs / 2.0 * 0.99).log10() * i as f64 / 599.0))
        .collect();
    let s_db = |l: &dyn Fn(f64) -> Complex<f64>| -> Vec<f64> {
        freqs
            .iter()
            .map(|f| {
                let w = 2.0 * std::f64::consts::PI * f / fs;
                -20.0 * (Complex::new(1.0, 0.0) + l(w)).norm().log10()
            })
            .collect()
    };
    let mut p = Panel::new(
        "|S| = |1/(1+L)|",
        Axis::log("frequency [Hz]"),
        Axis::linear("gain [dB]"),
    );
    p.push(Series::line(
        "base loop",
        freqs.clone(),
        s_db(&|w| out.design.base_loop(w)),
    ));
    if out.design.has_afc() {
        p.push(Series::line(
            "with AFC",
            freqs.clone(),
            s_db(&|w| out.design.afc_loop(w)),
        ));
    }
    w(
        "sensitivity.svg",
        &Figure::new("sensitivity").panel(p).render(),
    )?;
    if let Some(tr) = &out.trace {
        let t: Vec<f64> = (0..tr.len()).map(|k| tr.t(k)).collect();
        let e = tr.e.first().cloned().unwrap_or_default();
        let pe = Panel::new(
            "error e = r - y",
            Axis::linear("time [s]"),
            Axis::linear("error"),
        )
        .with(Series::line("e", t.clone(), e));
        w(
            "error.svg",
            &Figure::new(&format!("{}: error", out.report.name))
                .panel(pe)
                .render(),
        )?;
        let mut py = Panel::new(
            "outputs",
            Axis::linear("time [s]"),
            Axis::linear("displacement"),
        );
        if let Some(r) = tr.r.first() {
            py.push(Series::dashed("r", t.clone(), r.clone()));
        }
        for (a, y) in out.design.actuators.iter().zip(&tr.y) {
            py.push(Series::line(&format!("y {}", a.name), t.clone(), y.clone()));
        }
        w(
            "outputs.svg",
            &Figure::new(&format!("{}: outputs", out.report.name))
                .panel(py)
                .render(),
        )?;
        let mut csv = String::from("t_s,r,e");
        for a in &out.design.actuators {
            csv.push_str(&format!(",y_{0},u_{0}", a.name));
        }
        csv.push('\n');
        for k in 0..tr.len() {
            csv.push_str(&format!("{},{},{}", tr.t(k), tr.r[0][k], tr.e[0][k]));
            for (y, u) in tr.y.iter().zip(&tr.u) {
                csv.push_str(&format!(",{},{}", y[k], u[k]));
            }
            csv.push('\n');
        }
        w("trace.csv", &csv)?;
    }
    let json = serde_json::to_string_pretty(&out.report)?;
    w("report.json", &(json + "\n"))
}

/// Writes a section scenario's files ([`SectionOutput::files`]) into `dir`, all or nothing
/// ([`report::staging`]).
pub fn write_section_files(out: &SectionOutput, dir: &Path) -> Result<(), OutputError> {
    report::staging::write_staged(dir, |tmp| {
        for (name, bytes) in &out.files {
            std::fs::write(tmp.join(name), bytes).map_err(|source| OutputError::Write {
                name: name.clone(),
                source,
            })?;
        }
        Ok(())
    })
}
