//! Files of `nanoservo reproduce hysteresis --out DIR`: CSV traces (header `t,r,u,x,e`; `x` is
//! the measured displacement at the end of the tick's command, `e = r − x` as recorded by the
//! controller, see the scenario docs) and SVG analogues of Figs. 3–5 plus the adaptive loop.

use crate::sim::Trace;
use crate::svg::{Axis, Figure, Panel, Series};

/// Points per plotted series (below the SVG writer's decimation threshold, so loops drawn
/// against a non-monotone x stay in time order).
const MAX_POINTS: usize = 3000;
use std::fmt::Write as _;
use std::path::Path;

/// CSV of the last `n` ticks of a trace (the stationary period) with header `t,r,u,x,e` (s, µm,
/// V, µm, µm). Row `k` pairs `r(k)`, `u(k)` with the displacement `x(k+1)` they produced and its
/// error `e(k+1) = r(k) − x(k+1)`; `t` is the time of tick `k` from the start of the run.
pub fn csv(tr: &Trace, n: usize) -> String {
    let mut s = String::from("t,r,u,x,e\n");
    let end = tr.len().saturating_sub(1);
    for k in end.saturating_sub(n)..end {
        let _ = writeln!(
            s,
            "{:.6},{:.9},{:.9},{:.9},{:.9}",
            tr.t(k),
            tr.r[0][k],
            tr.u[0][k],
            tr.y[0][k + 1],
            tr.e[0][k + 1]
        );
    }
    s
}

/// Columns `(t, r, u, x, e)` of a plotted window.
type Window = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// The last `n` samples of `(r, u, x, e)` aligned as in [`csv`], with time from their start.
fn last_period(tr: &Trace, n: usize) -> Window {
    let len = tr.len();
    let start = len.saturating_sub(n + 1);
    let stride = (n / (MAX_POINTS / 2)).max(1);
    let ks: Vec<usize> = (start..len - 1).step_by(stride).collect();
    let t0 = tr.t(start);
    (
        ks.iter().map(|&k| tr.t(k) - t0).collect(),
        ks.iter().map(|&k| tr.r[0][k]).collect(),
        ks.iter().map(|&k| tr.u[0][k]).collect(),
        ks.iter().map(|&k| tr.y[0][k + 1]).collect(),
        ks.iter().map(|&k| tr.e[0][k + 1]).collect(),
    )
}

fn by<'a>(traces: &'a [(String, Trace)], name: &str) -> Result<&'a Trace, String> {
    traces
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, t)| t)
        .ok_or_else(|| format!("missing trace {name}"))
}

/// Writes every file into `dir`; returns their names.
pub fn write(
    dir: &Path,
    traces: &[(String, Trace)],
    adaptive: &[(f64, f64)],
) -> Result<Vec<String>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut files = Vec::new();
    let mut put = |name: &str, body: &str| -> Result<(), String> {
        let p = dir.join(name);
        std::fs::write(&p, body).map_err(|e| format!("{}: {e}", p.display()))?;
        files.push(name.to_string());
        Ok(())
    };
    let tri_n = 10_000; // one 5 Hz period at 50 kHz
    let prbs_n = 38_750;
    for (name, tr) in traces {
        let n = if name.starts_with("prbs") {
            prbs_n
        } else {
            tri_n
        };
        put(&format!("{name}.csv"), &csv(tr, n))?;
    }
    // Fig. 3 analogue: input-output loop, and Fig. 4(c)/(d): reference-to-displacement maps
    let (_, rl, ul, xl, _) = last_period(by(traces, "tri5um5hz_linear")?, tri_n);
    let (_, rc, _, xc, _) = last_period(by(traces, "tri5um5hz_compensated")?, tri_n);
    let fig3 = Figure::new("Fig. 3/4(c,d) analogue: 5 um @ 5 Hz triangle, stationary loop")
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
    put("fig3_loop.svg", &fig3.render())?;
    for (tag, n, title) in [
        (
            "tri5um5hz",
            tri_n,
            "Fig. 4(a,b) analogue: 5 um @ 5 Hz triangle",
        ),
        ("prbs", prbs_n, "Fig. 5 analogue: filtered PRBS"),
    ] {
        let mut fig = Figure::new(title);
        for (mode, label) in [
            ("linear", "linear feed-forward"),
            ("compensated", "hysteresis compensation"),
        ] {
            let (t, r, _, x, e) = last_period(by(traces, &format!("{tag}_{mode}"))?, n);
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
        put(&format!("fig_{tag}_time.svg"), &fig.render())?;
    }
    let fig = Figure::new("Adaptive loop: plant 2.5 um set -> 7.5 um set").panel(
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
        .hline(0.01, "0.01 um"),
    );
    put("fig_adaptive.svg", &fig.render())?;
    Ok(files)
}
