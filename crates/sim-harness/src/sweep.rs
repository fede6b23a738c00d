//! `nanoservo sweep FILE.toml --param PATH --from A --to B --steps N`: one scenario value
//! swept over a grid, the design and stability analysis of `nanoservo run` at every value (in
//! parallel on all cores), and the stability boundaries refined by bisection.
//!
//! # What is computed per value
//! The value replaces `PATH` in the file's text ([`overrides::rewrite`], dotted paths such as
//! `actuator[1].plant.modes[1].f0_hz` or `actuator[0].afc.lambda`), the text is parsed and
//! designed ([`crate::run::design`]) and analysed with the loop report of `nanoservo run`
//! ([`crate::run::loop_report`] through [`crate::run::run_scenario`]). The row reports **the
//! loop that runs**: the loop with the AFC banks' LTI equivalents when the file has a bank,
//! else the base loop ([`SweepReport::loop_name`]). With `--simulate` the scenario's
//! simulation runs too and the row has its error RMS (over the file's evaluation window).
//! A value the design rejects (λ ≤ 0, a mode or notch above Nyquist, an unstable matched
//! pole, …) gives a row with `error` set and no numbers; the sweep goes on. The error names the
//! line of the user's file, or the override it is about (`--param 'PATH=VALUE': …`,
//! `--set 'PATH=VALUE': …`), never a line of the rewritten text.
//!
//! # Stability boundaries
//! Between two neighbouring grid values whose rows are both valid and differ in `stability`
//! (`run`'s verdict: `"stable"`, `"marginal"` — a pole within 1e-6 of the unit circle — or
//! `"unstable"`, agreed by both criteria of [`crate::run::StabilityCheck`]), the change is
//! located by bisection on whether the verdict is still the one at `from`, in the grid's own
//! coordinate (linear, or `log10` with `--log`), until the bracket is at most
//! [`TOLERANCE_OF_STEP`] × that grid step wide. `at` is the middle of the final bracket, so
//! the true change lies within `at ± tolerance/2`. `becomes` is the stability at `to` (going
//! from `from` to `to`). A neighbour that is an error row or `"unresolved"` breaks the pair
//! (no boundary is reported across it).
//!
//! # Parallelism
//! Every value (and every boundary's bisection) is independent; [`sweep`] with
//! `parallel = true` runs them on rayon's pool (all cores) and gives exactly the result of
//! the serial run (tested): no state is shared between values.
//!
//! The sweep returns data ([`SweepReport`]); its table, CSV and figure are written by
//! `sweep_report`.

use crate::progress::Progress;
use crate::run;
use crate::scenario_file::{self as sf, overrides, Scenario, ScenarioError};
use rayon::prelude::*;
use serde::Serialize;
use std::path::Path;
use toml::Value;

/// Bisection stops when the bracket is at most this fraction of the grid step.
pub const TOLERANCE_OF_STEP: f64 = 1e-3;

/// Grid spacing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spacing {
    /// `from + (to − from) i/(N − 1)`.
    Linear,
    /// `from (to/from)^(i/(N − 1))` (`from`, `to` > 0).
    Log,
}

/// What to sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSpec {
    /// Dotted path of the swept value (an existing number in the file).
    pub param: String,
    /// First value (parameter units).
    pub from: f64,
    /// Last value (parameter units).
    pub to: f64,
    /// Number of values (≥ 2).
    pub steps: usize,
    /// Linear or logarithmic spacing.
    pub spacing: Spacing,
    /// Also run the scenario's simulation at every value (error RMS).
    pub simulate: bool,
}

impl SweepSpec {
    /// The grid: `steps` values from `from` to `to` (both included exactly).
    pub fn values(&self) -> Vec<f64> {
        let n = self.steps.max(1);
        (0..n)
            .map(|i| {
                if i + 1 == n && n > 1 {
                    return self.to;
                }
                let t = if n > 1 {
                    i as f64 / (n - 1) as f64
                } else {
                    0.0
                };
                match self.spacing {
                    Spacing::Linear => self.from + (self.to - self.from) * t,
                    Spacing::Log => self.from * (self.to / self.from).powf(t),
                }
            })
            .collect()
    }
}

/// One swept value (JSON contract: `value`, `stable`, `stability`, `gain_margin_db`,
/// `phase_margin_deg`, `max_sensitivity_db`, `max_pole_magnitude`, `error_rms`, `error`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepRow {
    /// The parameter value (parameter units).
    pub value: f64,
    /// Closed loop stable (`run`'s `stable`); `null` for an error row.
    pub stable: Option<bool>,
    /// `run`'s `stability`: `"stable"`, `"marginal"`, `"unstable"` or `"unresolved"`;
    /// `null` for an error row.
    pub stability: Option<&'static str>,
    /// Worst gain margin, dB (`null`: none, i.e. no phase crossover, or an error row).
    pub gain_margin_db: Option<f64>,
    /// Worst phase margin, degrees.
    pub phase_margin_deg: Option<f64>,
    /// `max |S|` over the analysis band, dB.
    pub max_sensitivity_db: Option<f64>,
    /// Largest closed-loop eigenvalue magnitude.
    pub max_pole_magnitude: Option<f64>,
    /// RMS of the simulated error over the evaluation window (output units); `null` without
    /// `--simulate` (or when the file simulates 0 s).
    pub error_rms: Option<f64>,
    /// Why the value could not be designed (one line); `null` for a valid row.
    pub error: Option<String>,
}

/// A change of stability between two neighbouring grid values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Boundary {
    /// Grid value before the change (parameter units).
    pub from: f64,
    /// Grid value after the change.
    pub to: f64,
    /// Bisection estimate of the change; the true change is within `at ± tolerance/2`
    /// ([`TOLERANCE_OF_STEP`]).
    pub at: f64,
    /// Width of the final bisection bracket (parameter units).
    pub tolerance: f64,
    /// `"stable"`, `"marginal"` or `"unstable"`: the stability at `to`.
    pub becomes: &'static str,
}

/// What `nanoservo sweep` reports (`--json` prints this object).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepReport {
    /// The swept path.
    pub param: String,
    /// `"afc"` (loop with the banks' LTI equivalents) or `"base"`: which loop the rows
    /// describe.
    #[serde(rename = "loop")]
    pub loop_name: &'static str,
    /// The grid.
    pub values: Vec<f64>,
    /// One row per grid value.
    pub rows: Vec<SweepRow>,
    /// Stability changes, in grid order.
    pub boundaries: Vec<Boundary>,
}

/// The swept key must exist in the file and hold a number: returns whether it is an
/// integer (the values are then written as integers, and a non-integral value is an error
/// row).
fn check_param(src: &str, file: &str, path: &str) -> Result<bool, ScenarioError> {
    let fail = |m: String| ScenarioError {
        file: file.to_string(),
        at: None,
        message: m,
    };
    let table: toml::Table = src.parse().map_err(|e: toml::de::Error| ScenarioError {
        file: file.to_string(),
        at: e.span().map(|r| sf::line_col(src, r.start)),
        message: e.message().to_string(),
    })?;
    let mut cur: Option<&Value> = None;
    for part in path.split('.') {
        let (key, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        let t = match cur {
            None => &table,
            Some(v) => v.as_table().ok_or_else(|| {
                fail(format!(
                    "--param `{path}`: `{key}` is below a value that is not a table"
                ))
            })?,
        };
        cur = Some(
            t.get(key)
                .ok_or_else(|| fail(format!("--param `{path}`: no key `{key}` in the file")))?,
        );
        while let Some(body) = rest.strip_prefix('[') {
            let close = body
                .find(']')
                .ok_or_else(|| fail(format!("--param `{path}`: expected `[index]`")))?;
            let i: usize = body[..close].parse().map_err(|_| {
                fail(format!(
                    "--param `{path}`: `{}` is not an index",
                    &body[..close]
                ))
            })?;
            let a = cur.and_then(Value::as_array).ok_or_else(|| {
                fail(format!(
                    "--param `{path}`: [{i}] of a value that is not an array"
                ))
            })?;
            cur = Some(a.get(i).ok_or_else(|| {
                fail(format!("--param `{path}`: index {i} out of 0..{}", a.len()))
            })?);
            rest = &body[close + 1..];
        }
        if !rest.is_empty() {
            return Err(fail(format!("--param `{path}`: expected `[index]`")));
        }
    }
    match cur {
        Some(Value::Float(_)) => Ok(false),
        Some(Value::Integer(_)) => Ok(true),
        Some(Value::Array(_)) => Err(fail(format!(
            "--param `{path}`: is an array, not a number (sweep one element, e.g. `{path}[0]`)"
        ))),
        Some(v) => Err(fail(format!(
            "--param `{path}`: is a {}, not a number",
            v.type_str()
        ))),
        None => Err(fail(format!("--param `{path}`: empty path"))),
    }
}

/// Why one value of the sweep has no result (its row's `error`, on one line).
#[derive(Debug, thiserror::Error)]
enum RowError {
    /// `--param` names an integer key and the value has a fraction (or is out of range).
    #[error("{param} is an integer; {value} is not")]
    NotAnInteger {
        /// The `--param` path.
        param: String,
        /// The grid value.
        value: f64,
    },
    /// The scenario at this value is invalid (located in the user's file or at the override).
    #[error(transparent)]
    Scenario(ScenarioError),
    /// The closed loop's state space could not be formed.
    #[error(transparent)]
    Plant(#[from] diso_plant::PlantError),
}

/// The prepared sweep: the file's text with the `--set` overrides applied.
struct Ctx<'a> {
    /// The file's text with the `--set` overrides applied ([`Ctx::at_user`]).
    text: overrides::Rewritten,
    src: String,
    file: &'a str,
    base_dir: &'a Path,
    param: &'a str,
    integer: bool,
}

impl Ctx<'_> {
    /// The scenario at `value`.
    fn scenario(&self, value: f64) -> Result<(Scenario, overrides::Rewritten), RowError> {
        let v = if self.integer {
            if value.fract() != 0.0 || !value.is_finite() || value.abs() > 9.0e15 {
                return Err(RowError::NotAnInteger {
                    param: self.param.to_string(),
                    value,
                });
            }
            Value::Integer(value as i64)
        } else {
            Value::Float(value)
        };
        let row = overrides::rewrite(
            &self.src,
            self.file,
            &[(self.param.to_string(), v)],
            "--param",
        )
        .map_err(|e| self.at_user(None, e))?;
        let s = sf::parse(&row.text, self.file, self.base_dir)
            .map_err(|e| self.at_user(Some(&row), e))?;
        Ok((s, row))
    }

    /// `e`, found in the text of one value (`row`, or the `--set` text), located in the
    /// user's file or at the `--param`/`--set` override it is about.
    fn at_user(&self, row: Option<&overrides::Rewritten>, e: ScenarioError) -> RowError {
        let e = match row {
            Some(r) => r.relocate(e),
            None => e,
        };
        RowError::Scenario(self.text.relocate(e))
    }

    fn row(&self, value: f64, simulate: bool) -> SweepRow {
        let mut row = SweepRow {
            value,
            stable: None,
            stability: None,
            gain_margin_db: None,
            phase_margin_deg: None,
            max_sensitivity_db: None,
            max_pole_magnitude: None,
            error_rms: None,
            error: None,
        };
        let out = self.scenario(value).and_then(|(mut s, row)| {
            if !simulate {
                s.duration_s = 0.0;
            }
            run::run_scenario(&s, self.file, &row.text, run::FloatType::F64)
                .map_err(|e| self.at_user(Some(&row), e))
        });
        match out {
            Err(e) => row.error = Some(e.to_string().replace('\n', " ")),
            Ok(o) => {
                let r = o.report;
                let l = r.afc_loop.as_ref().unwrap_or(&r.base_loop);
                row.stable = Some(l.stable);
                row.stability = Some(l.stability);
                row.gain_margin_db = Some(l.gain_margin_db).filter(|g| g.is_finite());
                row.phase_margin_deg = Some(l.phase_margin_deg).filter(|p| p.is_finite());
                row.max_sensitivity_db = Some(l.max_sensitivity_db);
                row.max_pole_magnitude = Some(l.closed_loop_max_pole_magnitude);
                row.error_rms = r.simulation.map(|s| s.error_rms);
            }
        }
        row
    }

    /// Stability at `value` only (the bisection): the design and the verdict that `run`
    /// decides stability with (`"stable"`, `"marginal"`, `"unstable"`, `"unresolved"`).
    fn stability(&self, value: f64) -> Result<&'static str, RowError> {
        let (s, row) = self.scenario(value)?;
        let d = run::design(&s, self.file, &row.text).map_err(|e| self.at_user(Some(&row), e))?;
        Ok(d.stability(d.has_afc())?.verdict().name())
    }
}

/// The grid coordinate of a value and back (identity, or `log10`).
fn to_coord(spacing: Spacing, v: f64) -> f64 {
    match spacing {
        Spacing::Linear => v,
        Spacing::Log => v.log10(),
    }
}
fn from_coord(spacing: Spacing, c: f64) -> f64 {
    match spacing {
        Spacing::Linear => c,
        Spacing::Log => 10f64.powf(c),
    }
}

/// Bisection between grid values `a` (stability `sa`) and `b` (`sb`) on "the stability is
/// still `sa`"; stops at a bracket of [`TOLERANCE_OF_STEP`] × `|b − a|` (in parameter
/// units), or where a value in between cannot be designed (the bracket so far is reported).
fn refine(
    ctx: &Ctx<'_>,
    spacing: Spacing,
    a: f64,
    b: f64,
    sa: &'static str,
    sb: &'static str,
) -> Boundary {
    let tol = TOLERANCE_OF_STEP * (b - a).abs();
    let (mut lo, mut hi) = (a, b);
    // at most 200 halvings (a zero-width or non-finite bracket stops at once)
    for _ in 0..200 {
        let width = (hi - lo).abs();
        if width <= tol || width.is_nan() {
            break;
        }
        let mid = from_coord(
            spacing,
            0.5 * (to_coord(spacing, lo) + to_coord(spacing, hi)),
        );
        if mid == lo || mid == hi {
            break;
        }
        match ctx.stability(mid) {
            Ok(s) if s == sa => lo = mid,
            Ok(_) => hi = mid,
            Err(_) => break,
        }
    }
    Boundary {
        from: a,
        to: b,
        at: 0.5 * (lo + hi),
        tolerance: (hi - lo).abs(),
        becomes: sb,
    }
}

/// Runs the sweep on scenario text `src` (`file` for messages, `base_dir` for CSV
/// references) after applying `sets` (`--set`), serially or on all cores.
///
/// Errors (exit code 2 on the command line): the file does not parse, uses a paper section
/// instead of `[[actuator]]`, the path is not a number in the file, or the grid is invalid.
pub fn sweep(
    src: &str,
    file: &str,
    base_dir: &Path,
    sets: &[(String, Value)],
    spec: &SweepSpec,
    parallel: bool,
) -> Result<SweepReport, ScenarioError> {
    let fail = |m: String| ScenarioError {
        file: file.to_string(),
        at: None,
        message: m,
    };
    if spec.steps < 2 {
        return Err(fail(format!("--steps must be >= 2, got {}", spec.steps)));
    }
    if !(spec.from.is_finite() && spec.to.is_finite()) || spec.from == spec.to {
        return Err(fail(format!(
            "--from {} --to {}: expected two different finite values",
            spec.from, spec.to
        )));
    }
    if spec.spacing == Spacing::Log && !(spec.from > 0.0 && spec.to > 0.0) {
        return Err(fail("--log needs --from and --to > 0".to_string()));
    }
    let text = overrides::rewrite(src, file, sets, "--set")?;
    let src = text.text.clone();
    let s0 = sf::parse(&src, file, base_dir).map_err(|e| text.relocate(e))?;
    for (present, section) in [
        (s0.hysteresis.is_some(), "[hysteresis]"),
        (s0.dual_stage.is_some(), "[dual_stage]"),
        (s0.coupled.is_some(), "[coupled]"),
    ] {
        if present {
            return Err(fail(format!(
                "sweep supports [[actuator]] scenario files; this file describes its stage with {section}"
            )));
        }
    }
    let integer = check_param(&src, file, &spec.param)?;
    let ctx = Ctx {
        text,
        src,
        file,
        base_dir,
        param: &spec.param,
        integer,
    };
    let values = spec.values();
    let bar = Progress::new(values.len() as u64, "sweep");
    let eval = |v: &f64| {
        let r = ctx.row(*v, spec.simulate);
        bar.inc(1);
        r
    };
    let rows: Vec<SweepRow> = if parallel {
        values.par_iter().map(eval).collect()
    } else {
        values.iter().map(eval).collect()
    };
    bar.finish();
    let resolved = |s: Option<&'static str>| s.filter(|&s| s != "unresolved");
    let pairs: Vec<(f64, f64, &'static str, &'static str)> = rows
        .windows(2)
        .filter_map(
            |w| match (resolved(w[0].stability), resolved(w[1].stability)) {
                (Some(a), Some(b)) if a != b => Some((w[0].value, w[1].value, a, b)),
                _ => None,
            },
        )
        .collect();
    let bisect =
        |p: &(f64, f64, &'static str, &'static str)| refine(&ctx, spec.spacing, p.0, p.1, p.2, p.3);
    let boundaries = if parallel {
        pairs.par_iter().map(bisect).collect()
    } else {
        pairs.iter().map(bisect).collect()
    };
    // which loop: the nominal design's (banks present, as `run` decides); if the nominal
    // file itself does not design, the file's structure
    let has_bank = match run::design(&s0, file, &ctx.src) {
        Ok(d) => d.has_afc(),
        Err(_) => {
            s0.afc.is_some()
                || s0
                    .actuator
                    .as_ref()
                    .is_some_and(|a| a.get_ref().iter().any(|x| x.afc.is_some()))
        }
    };
    let loop_name = if has_bank { "afc" } else { "base" };
    Ok(SweepReport {
        param: spec.param.clone(),
        loop_name,
        values,
        rows,
        boundaries,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grids_include_both_ends() {
        let mut s = SweepSpec {
            param: "x".into(),
            from: 0.1,
            to: 0.3,
            steps: 3,
            spacing: Spacing::Linear,
            simulate: false,
        };
        assert_eq!(s.values(), vec![0.1, 0.2, 0.3]);
        s.spacing = Spacing::Log;
        s.from = 1.0;
        s.to = 100.0;
        let v = s.values();
        assert_eq!((v[0], v[2]), (1.0, 100.0));
        assert!((v[1] - 10.0).abs() < 1e-12);
    }

    #[test]
    fn param_must_be_an_existing_number() {
        let src = "a = 1.0\nn = 3\nv = [1.0, 2.0]\n[t]\nx = \"s\"\n";
        assert_eq!(check_param(src, "f", "a"), Ok(false));
        assert_eq!(check_param(src, "f", "n"), Ok(true));
        assert_eq!(check_param(src, "f", "v[1]"), Ok(false));
        for bad in ["b", "v", "v[2]", "t.x", "t.y", "a.b", "v[x]", "v[0]x"] {
            let e = check_param(src, "f", bad).unwrap_err();
            assert!(e.message.contains("--param"), "{bad}: {e}");
        }
    }
}
