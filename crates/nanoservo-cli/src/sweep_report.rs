//! The report of `nanoservo sweep`, for a person: the text table with the stability
//! boundaries ([`render`]), and the `--out DIR` files ([`write_outputs`]: `sweep.csv`
//! ([`csv`]) and `sweep.svg` ([`svg`])). [`sim_harness::sweep`] computes the [`SweepReport`];
//! rendering it is this module's one job.

use report::svg::{Axis, Figure, Panel, Series};
use report::table::{num, Table};
use sim_harness::sweep::{Spacing, SweepReport, SweepRow, TOLERANCE_OF_STEP};
use std::path::Path;

/// Decimals that resolve `step` to about 3 significant digits.
fn decimals(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) {
        return 3;
    }
    (2.0 - step.log10().floor()).clamp(0.0, 12.0) as usize
}

fn opt(x: Option<f64>, prec: usize) -> String {
    x.map_or_else(|| "-".to_string(), |v| num(v, prec))
}

/// The human-readable table and boundaries.
pub fn render(r: &SweepReport) -> String {
    let step = r
        .values
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(f64::INFINITY, f64::min);
    let dv = decimals(step);
    let loop_text = match r.loop_name {
        "afc" => "with AFC (LTI equivalent)",
        _ => "base loop",
    };
    let mut t = Table::new([
        r.param.as_str(),
        "stable",
        "GM [dB]",
        "PM [deg]",
        "max|S| [dB]",
        "max |pole|",
        "error RMS",
        "error",
    ])
    .title(format!(
        "sweep of `{}` over {} values, loop: {loop_text}",
        r.param,
        r.values.len()
    ))
    .align(7, report::table::Align::Left);
    for row in &r.rows {
        t.row([
            num(row.value, dv),
            match row.stability {
                Some("stable") => "yes",
                Some("unstable") => "NO",
                Some("marginal") => "marginal",
                Some(_) => "UNRESOLVED",
                None => "-",
            }
            .to_string(),
            match (row.error.is_none(), row.gain_margin_db) {
                (true, None) => "inf".to_string(),
                (_, g) => opt(g, 2),
            },
            opt(row.phase_margin_deg, 2),
            opt(row.max_sensitivity_db, 2),
            opt(row.max_pole_magnitude, 7),
            opt(row.error_rms, 5),
            row.error
                .as_ref()
                .map_or(String::new(), |e| format!("design error: {e}")),
        ]);
    }
    let mut out = t.render();
    out.push('\n');
    if r.boundaries.is_empty() {
        out.push_str(
            "stability boundaries: none (no change of stability between neighbouring values)\n",
        );
    } else {
        out.push_str(&format!(
            "stability boundaries (bisection to {TOLERANCE_OF_STEP:e} of the grid step):\n"
        ));
        for b in &r.boundaries {
            let da = decimals(b.tolerance.max(f64::MIN_POSITIVE)).max(dv);
            out.push_str(&format!(
                "  between {} and {}: becomes {} at {} (± {})\n",
                num(b.from, dv),
                num(b.to, dv),
                b.becomes,
                num(b.at, da),
                num(0.5 * b.tolerance, da + 1)
            ));
        }
    }
    out
}

fn csv_cell(x: Option<f64>) -> String {
    x.map_or_else(String::new, |v| format!("{v}"))
}

/// `sweep.csv`: one line per row, `value,stable,gain_margin_db,phase_margin_deg,
/// max_sensitivity_db,max_pole_magnitude,error_rms,error` (empty cells for nulls; the
/// error message quoted).
pub fn csv(r: &SweepReport) -> String {
    let mut s = String::from(
        "value,stable,gain_margin_db,phase_margin_deg,max_sensitivity_db,max_pole_magnitude,error_rms,error\n",
    );
    for row in &r.rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{}\n",
            row.value,
            row.stable.map_or(String::new(), |b| b.to_string()),
            csv_cell(row.gain_margin_db),
            csv_cell(row.phase_margin_deg),
            csv_cell(row.max_sensitivity_db),
            csv_cell(row.max_pole_magnitude),
            csv_cell(row.error_rms),
            row.error
                .as_ref()
                .map_or(String::new(), |e| format!("\"{}\"", e.replace('"', "\"\""))),
        ));
    }
    s
}

/// `sweep.svg`: `max |S|` (dB) against the parameter, stable values as markers on the line,
/// each boundary as a dashed vertical line at `at`.
pub fn svg(r: &SweepReport, spacing: Spacing) -> String {
    let ok: Vec<&SweepRow> = r
        .rows
        .iter()
        .filter(|x| x.max_sensitivity_db.is_some_and(f64::is_finite))
        .collect();
    let xs: Vec<f64> = ok.iter().map(|x| x.value).collect();
    let ys: Vec<f64> = ok.iter().filter_map(|x| x.max_sensitivity_db).collect();
    let x_axis = match spacing {
        Spacing::Linear => Axis::linear(&r.param),
        Spacing::Log => Axis::log(&r.param),
    };
    let mut p = Panel::new(
        "max |S| over the analysis band",
        x_axis,
        Axis::linear("max |S| [dB]"),
    );
    p.push(Series::line("max |S|", xs.clone(), ys.clone()));
    let (sx, sy): (Vec<f64>, Vec<f64>) = ok
        .iter()
        .filter(|x| x.stable == Some(true))
        .filter_map(|x| x.max_sensitivity_db.map(|y| (x.value, y)))
        .unzip();
    p.push(Series::markers("stable", sx, sy));
    let (lo, hi) = ys
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &y| {
            (a.min(y), b.max(y))
        });
    if lo.is_finite() && hi.is_finite() {
        for b in &r.boundaries {
            p.push(Series::dashed(
                // short: the legend column is about 20 characters wide
                &format!(
                    "{} at {}",
                    b.becomes,
                    num(b.at, decimals(b.at.abs() * 1e-2))
                ),
                vec![b.at, b.at],
                vec![lo, hi],
            ));
        }
    }
    Figure::new(&format!("sweep of {}", r.param))
        .panel(p)
        .render()
}

/// Writes `sweep.csv` and `sweep.svg` into `dir`, all or nothing ([`report::staging`]).
pub fn write_outputs(
    r: &SweepReport,
    spacing: Spacing,
    dir: &Path,
) -> Result<(), report::staging::OutputError> {
    report::staging::write_staged(dir, |tmp| {
        for (name, text) in [("sweep.csv", csv(r)), ("sweep.svg", svg(r, spacing))] {
            std::fs::write(tmp.join(name), text).map_err(|source| {
                report::staging::OutputError::Write {
                    name: name.to_string(),
                    source,
                }
            })?;
        }
        Ok(())
    })
}
