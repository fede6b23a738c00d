//! Progress bars for the long `nanoservo` commands (`run` simulations, `sweep`,
//! `reproduce all`), drawn with `indicatif` on **stderr**, so stdout (tables, `--json`) stays
//! clean.
//!
//! A bar is drawn only when all of these hold, and is otherwise completely silent (no byte
//! written, no escape code):
//! - stderr is a terminal ([`std::io::IsTerminal`]): piped or redirected stderr (scripts, CI,
//!   the tests) gets nothing;
//! - progress is not switched off by [`set_enabled`]`(false)`: `nanoservo … --json` does so
//!   (JSON is for scripts; a script that leaves stderr on the terminal still sees only its
//!   JSON and errors);
//! - no other bar is active: the first bar claims the terminal and bars created while it runs
//!   (a simulation inside a `sweep` value or inside a `reproduce all` step) are hidden, so
//!   nested work never draws over the outer bar.
//!
//! ```
//! use sim_harness::progress::Progress;
//! let p = Progress::new(3, "demo"); // hidden here: doctest stderr is not a terminal
//! for _ in 0..3 {
//!     p.inc(1);
//! }
//! p.finish();
//! ```

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};

/// Global switch (default on); see the module docs.
static ENABLED: AtomicBool = AtomicBool::new(true);
/// A visible bar exists (the terminal is claimed).
static ACTIVE: AtomicBool = AtomicBool::new(false);

/// Switches progress bars on or off for the process (`false` for `--json`). Bars already
/// created keep their state.
pub fn set_enabled(on: bool) {
    ENABLED.store(on, Ordering::Relaxed);
}

/// Whether a new [`Progress`] would be drawn now (stderr is a terminal, bars are enabled and
/// no other bar is active).
pub fn would_draw() -> bool {
    ENABLED.load(Ordering::Relaxed)
        && !ACTIVE.load(Ordering::Relaxed)
        && std::io::stderr().is_terminal()
}

/// A progress bar of `total` steps; a no-op when hidden (module docs).
#[derive(Debug)]
pub struct Progress {
    /// `Some` only for a visible bar, which also holds [`ACTIVE`].
    bar: Option<ProgressBar>,
}

impl Progress {
    /// A bar of `total` steps labelled `label` (e.g. `"simulate"`), visible only under the
    /// conditions of the module docs.
    pub fn new(total: u64, label: &str) -> Self {
        let visible = ENABLED.load(Ordering::Relaxed)
            && std::io::stderr().is_terminal()
            && ACTIVE
                .compare_exchange(false, true, Ordering::AcqRel, Ordering::Relaxed)
                .is_ok();
        if !visible {
            return Self { bar: None };
        }
        let style = ProgressStyle::with_template(
            "{prefix} [{bar:40}] {pos}/{len} ({elapsed_precise}, eta {eta})",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> ");
        // at most 10 redraws per second: the cost of `inc` stays one atomic add
        let bar =
            ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr_with_hz(10))
                .with_style(style)
                .with_prefix(label.to_string());
        Self { bar: Some(bar) }
    }

    /// A bar that never draws (for callers that have nothing to report).
    pub fn hidden() -> Self {
        Self { bar: None }
    }

    /// Whether this bar draws.
    pub fn is_visible(&self) -> bool {
        self.bar.is_some()
    }

    /// Advances by `steps`.
    pub fn inc(&self, steps: u64) {
        if let Some(b) = &self.bar {
            b.inc(steps);
        }
    }

    /// Removes the bar from the terminal and releases it for the next bar (also done on
    /// drop, e.g. when the command fails part-way).
    pub fn finish(self) {
        drop(self);
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
            ACTIVE.store(false, Ordering::Release);
        }
    }
}

/// Number of simulation ticks between two [`Progress::inc`] calls of [`ticking`].
pub const TICKS_PER_UPDATE: usize = 1024;

/// A loop controller for [`simulate`](crate::sim::simulate) that forwards to `inner` and advances `progress`
/// by one step every [`TICKS_PER_UPDATE`] ticks: a counter and a compare per tick, and at most
/// 10 redraws per second (after indicatif's initial burst of about 20). Measured on `nanoservo
/// run scenarios/afc_diso.toml --set duration_s=600` (1.2 M ticks, release, best of 6): 0.82 s
/// with the bar drawn on a terminal, 0.81 s with it hidden, 0.76 s with stderr piped (no
/// pseudo-terminal), i.e. within the run-to-run noise of the machine. The bar's total should
/// be `ceil(n_ticks / TICKS_PER_UPDATE)` ([`sim_steps`]).
pub fn ticking<'a>(
    progress: &'a Progress,
    mut inner: impl FnMut(&[f64], &[f64], &mut [f64], &mut [f64]) + 'a,
) -> impl FnMut(&[f64], &[f64], &mut [f64], &mut [f64]) + 'a {
    let mut count = 0;
    move |r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]| {
        inner(r, y, e, u);
        count += 1;
        if count == TICKS_PER_UPDATE {
            count = 0;
            progress.inc(1);
        }
    }
}

/// The number of [`ticking`] steps of an `n_ticks` simulation.
pub fn sim_steps(n_ticks: usize) -> u64 {
    n_ticks.div_ceil(TICKS_PER_UPDATE) as u64
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim;

    /// Under `cargo test` stderr is captured (not a terminal): every bar is hidden, and the
    /// wrapper changes nothing in the loop.
    #[test]
    fn hidden_off_terminal_and_the_wrapper_is_transparent() {
        let p = Progress::new(10, "t");
        if !std::io::stderr().is_terminal() {
            assert!(!p.is_visible());
        }
        let mut calls = 0;
        let echo = |r: &[f64], y: &[f64], e: &mut [f64], u: &mut [f64]| {
            calls += 1;
            e[0] = r[0] - y[0];
            u[0] = e[0];
        };
        let mut plant = sim::Diagonal(vec![Box::new(crate::run::SsPlant::new(
            &diso_plant::DiscreteSs::static_gain(0.5, 1e-3).unwrap(),
        )) as Box<dyn sim::Plant>]);
        let n = 3 * TICKS_PER_UPDATE + 5;
        let tr = sim::simulate(
            &mut plant,
            1,
            ticking(&p, echo),
            1,
            |_, r| r[0] = 1.0,
            n,
            1e-3,
        );
        assert_eq!(calls, n);
        assert_eq!(tr.len(), n);
        assert_eq!(sim_steps(n), 4);
        assert_eq!(sim_steps(TICKS_PER_UPDATE), 1);
        p.finish();
    }
}
