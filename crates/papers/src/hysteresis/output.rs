//! Files of `nanoservo reproduce hysteresis --out DIR`: CSV traces (header `t,r,u,x,e`; `x` is
//! the measured displacement at the end of the tick's command, `e = r − x` as recorded by the
//! controller, see the scenario docs) and SVG analogues of Figs. 3–5 plus the adaptive loop.

use super::figure_tag;
use crate::ReproductionError;
use report::staging::OutputError;
use report::svg::{Axis, Figure, Panel, Series};
use sim_harness::scenario_file::hysteresis::{SetReference, Setup};
use sim_harness::sim::Trace;
use sim_harness::stages::hysteresis::set_reference;
use sim_harness::stages::hysteresis::trace::{csv, last_period};

use std::path::Path;

fn by<'a>(traces: &'a [(String, Trace)], name: &str) -> Result<&'a Trace, ReproductionError> {
    traces
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, t)| t)
        .ok_or_else(|| ReproductionError::MissingTrace(name.to_string()))
}

/// Writes every file into `dir`; returns their names. `traces` are the `{tag}_linear` /
/// `{tag}_compensated` runs of the `figure_sets` of `setup` ([`super::table2`]): each is
/// written as CSV (its last reference period); the first triangle set gives the Fig. 3/4
/// analogues, every figure set a time-series figure; `adaptive` is the per-period error of
/// the adaptive loop.
pub fn write(
    dir: &Path,
    setup: &Setup,
    traces: &[(String, Trace)],
    adaptive: &[(f64, f64)],
) -> Result<Vec<String>, ReproductionError> {
    std::fs::create_dir_all(dir).map_err(|source| OutputError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut files = Vec::new();
    let mut put = |name: &str, body: &str| -> Result<(), OutputError> {
        let p = dir.join(name);
        std::fs::write(&p, body).map_err(|source| OutputError::Io {
            path: p.clone(),
            source,
        })?;
        files.push(name.to_string());
        Ok(())
    };
    // (tag, samples per period, set) of every figure set
    let mut figs = Vec::new();
    for &i in &setup.figure_sets {
        let set = setup
            .sets
            .get(i)
            .ok_or(ReproductionError::FigureSetOutOfRange)?;
        figs.push((figure_tag(set), set_reference(setup, i)?.len(), set));
    }
    for (name, tr) in traces {
        let n = figs
            .iter()
            .find(|(tag, _, _)| name.starts_with(&format!("{tag}_")))
            .map_or(tr.len(), |f| f.1);
        put(&format!("{name}.csv"), &csv(tr, n))?;
    }
    // Fig. 3 analogue: input-output loop, and Fig. 4(c)/(d): reference-to-displacement maps
    if let Some((tag, n, set)) = figs
        .iter()
        .find(|(_, _, s)| matches!(s.reference, SetReference::Triangle { .. }))
    {
        let (_, rl, ul, xl, _) = last_period(by(traces, &format!("{tag}_linear"))?, *n);
        let (_, rc, _, xc, _) = last_period(by(traces, &format!("{tag}_compensated"))?, *n);
        let fig3 = Figure::new(&format!(
            "Fig. 3/4(c,d) analogue: {} triangle, stationary loop",
            set.name
        ))
        .panel(
            Panel::new(
                "input-output map, linear feed-forward",
                Axis::linear("u [V]"),
                Axis::linear("x [um]"),
            )
            .with(Series::line("x(u)", ul, xl.clone())),
        )
        .panel(
            Panel::new(
                "reference-to-displacement map",
                Axis::linear("r [um]"),
                Axis::linear("x [um]"),
            )
            .with(Series::line("linear feed-forward", rl, xl))
            .with(Series::line("compensated (neighbouring set)", rc, xc)),
        );
        put("fig03_loop.svg", &fig3.render())?;
    }
    for (tag, n, set) in &figs {
        // the paper's figure number: 4 for a triangle set, 5 for the PRBS
        let (number, title) = match set.reference {
            SetReference::Triangle { .. } => {
                (4, format!("Fig. 4(a,b) analogue: {} triangle", set.name))
            }
            SetReference::Prbs => (5, format!("Fig. 5 analogue: {}", set.name)),
        };
        let mut fig = Figure::new(&title);
        for (mode, label) in [
            ("linear", "linear feed-forward"),
            ("compensated", "hysteresis compensation"),
        ] {
            let (t, r, _, x, e) = last_period(by(traces, &format!("{tag}_{mode}"))?, *n);
            fig = fig
                .panel(
                    Panel::new(label, Axis::linear("t [s]"), Axis::linear("[um]"))
                        .with(Series::dashed("r", t.clone(), r))
                        .with(Series::line("x", t.clone(), x)),
                )
                .panel(
                    Panel::new(
                        &format!("error, {label}"),
                        Axis::linear("t [s]"),
                        Axis::linear("e [um]"),
                    )
                    .with(Series::line("e = r - x", t, e)),
                );
        }
        put(&format!("fig{number:02}_{tag}_time.svg"), &fig.render())?;
    }
    let title = match &setup.adaptive {
        Some(a) => format!(
            "Adaptive loop: plant {} set -> {} set",
            setup.sets.get(a.plant).map_or("?", |s| s.name.as_str()),
            setup.sets.get(a.switch_to).map_or("?", |s| s.name.as_str())
        ),
        None => "Adaptive loop".to_string(),
    };
    let fig = Figure::new(&title).panel(
        Panel::new(
            "max |e| per period",
            Axis::linear("t [s]"),
            Axis::log("max |e| [um]"),
        )
        .with(Series::line(
            "max |e|",
            adaptive.iter().map(|p| p.0).collect(),
            adaptive.iter().map(|p| p.1.max(1e-12)).collect(),
        ))
        .hline(super::RECOVERY_UM, &format!("{} um", super::RECOVERY_UM)),
    );
    put("adaptive.svg", &fig.render())?;
    Ok(files)
}
