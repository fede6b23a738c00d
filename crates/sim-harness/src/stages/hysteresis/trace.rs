//! A hysteresis trace as files: the CSV of its stationary period (header `t,r,u,x,e`; `x` is
//! the measured displacement at the end of the tick's command, `e = r − x` as recorded by the
//! controller, see [`super`]) and the aligned window that the figures plot.

use crate::sim::Trace;
use std::fmt::Write as _;

/// Points per plotted series (below the SVG writer's decimation threshold, so loops drawn
/// against a non-monotone x stay in time order).
const MAX_POINTS: usize = 3000;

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
pub type Window = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

/// The last `n` samples of `(r, u, x, e)` aligned as in [`csv`], with time from their start.
pub fn last_period(tr: &Trace, n: usize) -> Window {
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
