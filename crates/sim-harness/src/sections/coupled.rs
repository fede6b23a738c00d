//! `run` and `export` of a scenario with a `[coupled]` section: a coupled 2-axis stage with
//! per-axis feedback, the data-based FIR decoupler (DFDC) and MIIC (the MIIC paper;
//! `scenarios/miic.toml`).
//!
//! Both go through the stage's one design path, shared with `nanoservo reproduce miic`
//! ([`crate::stages::coupled`]: [`Setup`], [`design_dfdc`], [`run_config`]):
//!
//! * **design**: the feedback controller `C(z)` (the continuous `[coupled.controller]`
//!   discretized at the sample rate), per-axis bandwidth and margins of `P_ii C`, the DFDC from
//!   the simulated two-run PRBS experiment (Fig. 3) with its error against the true decoupler
//!   and the coupling it leaves (`20 log10 |1 − D̂/D|`, dB), and the closed-loop eigenvalues of
//!   the whole 2×2 loop (couplings included) with feedback only and with the causal DFDC in
//!   the loop. (The period-preview form is the same FIR behind a delay of `P − M/2` samples;
//!   its loop is not analysed by eigenvalues.)
//! * **simulation** (`duration_s > 0`): every configuration of `coupled.configs` on the
//!   file's `[reference]`, each trial settling for `duration_s` (whole periods) before two
//!   recorded periods; the learning configurations run `coupled.miic.iterations` MIIC
//!   updates. Reported per axis: error RMS/MAX (nm) over the last period of the last trial,
//!   the RMS history and the iteration of convergence.
//! * **`--out DIR`**: `trace.csv` (the last period of every configuration), `error.svg`,
//!   `xy.svg`, `convergence.svg` (learning configurations) and `report.json`.
//! * **export**: the controller (gain + sections), both FIR decouplers' taps, the
//!   period-preview delay of the file's reference, and the learned feed-forward (one period,
//!   µm, per learning configuration, when the file simulates), written by
//!   [`crate::export::render_tables`] / [`crate::export::render_json`] with the same headers
//!   and sign conventions as every export.

use super::SectionOutput;
use crate::export::{self as ex, Convention, Format};
use crate::progress::Progress;
use crate::scenario_file::coupled::CoupledSection;
use crate::scenario_file::{unlocated, Scenario, ScenarioError};
use crate::stages::coupled::{
    axis_loop_analysis, configs_of, design_dfdc, run_config, trajectory, trials_of, ConfigRun,
    DfdcResult, Setup, Trajectory,
};
use crate::stages::StageError;
use afc_core::Iir;
use diso_plant::{DiscreteSs, PlantError};
use nalgebra::DMatrix;
use report::svg::{Axis, Figure, Panel, Series};
use report::table::{num, Table};
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use std::fmt::Write as _;
use toml::Spanned;

/// Noise tag of the `run` trials (any fixed value: common random numbers across configs).
const RUN_TAG: u64 = 1;

/// Per-axis analysis of `P_ii C`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AxisAnalysis {
    /// Closed-loop −3 dB bandwidth, Hz.
    pub bandwidth_hz: f64,
    /// Phase margin, degrees.
    pub phase_margin_deg: f64,
    /// Gain margin, dB.
    pub gain_margin_db: f64,
}

/// The design of a `[coupled]` scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct CoupledDesign {
    /// The stage, controller and settings.
    pub setup: Setup,
    /// x and y loop analysis.
    pub axes: [AxisAnalysis; 2],
    /// Largest closed-loop pole magnitude of the 2×2 loop, feedback only.
    pub max_pole_feedback: f64,
    /// The same with the causal DFDC in the loop.
    pub max_pole_dfdc_causal: f64,
    /// The DFDC design and accuracy.
    pub dfdc: DfdcResult,
}

impl CoupledDesign {
    /// Both closed loops analysed have every pole inside the unit circle.
    pub fn stable(&self) -> bool {
        self.max_pole_feedback < 1.0 && self.max_pole_dfdc_causal < 1.0
    }
}

/// Rows of `m` as a state-coordinate map: `signal = row · x`.
type Row = DMatrix<f64>;

/// A causal FIR `Σ h_i v(k − i)` as a state space with state `[v(k−1), …, v(k−M+1)]`.
fn fir_ss(h: &[f64], ts: f64) -> Result<DiscreteSs, PlantError> {
    let n = h.len().saturating_sub(1).max(1);
    let mut a = DMatrix::zeros(n, n);
    for i in 1..n {
        a[(i, i - 1)] = 1.0;
    }
    let mut b = DMatrix::zeros(n, 1);
    b[(0, 0)] = 1.0;
    let mut c = DMatrix::zeros(1, n);
    for i in 1..h.len() {
        c[(0, i - 1)] = h[i];
    }
    let d = DMatrix::from_element(1, 1, h.first().copied().unwrap_or(0.0));
    DiscreteSs::new(a, b, c, d, ts)
}

/// Largest closed-loop pole magnitude of the 2×2 loop `u = v − D_fir v_other`,
/// `v_i = C (−y_i)`, with the coupled stage (`taps = None`: no decoupler).
pub fn closed_loop_max_pole(
    setup: &Setup,
    taps: Option<(&[f64], &[f64])>,
) -> Result<f64, PlantError> {
    let ts = setup.ts;
    let st = &setup.stage;
    let plant = [
        st.xx.to_discrete_ss()?,
        st.xy.to_discrete_ss()?,
        st.yx.to_discrete_ss()?,
        st.yy.to_discrete_ss()?,
    ];
    let ctl = diso_plant::miso::cascade_ss(&setup.controller, ts)?;
    let firs = match taps {
        Some((hx, hy)) => Some([fir_ss(hx, ts)?, fir_ss(hy, ts)?]),
        None => None,
    };
    // state layout: plant xx, xy, yx, yy, controller x, y, FIR x, y
    let mut blocks: Vec<&DiscreteSs> = plant.iter().collect();
    blocks.push(&ctl);
    blocks.push(&ctl);
    if let Some(f) = &firs {
        blocks.extend(f.iter());
    }
    let mut off = Vec::with_capacity(blocks.len());
    let mut n = 0;
    for b in &blocks {
        off.push(n);
        n += b.order();
    }
    let place = |blk: usize, m: &DMatrix<f64>| -> Row {
        let mut r = DMatrix::zeros(1, n);
        for j in 0..m.ncols() {
            r[(0, off[blk] + j)] = m[(0, j)];
        }
        r
    };
    let y = [
        place(0, blocks[0].c()) + place(1, blocks[1].c()),
        place(3, blocks[3].c()) + place(2, blocks[2].c()),
    ];
    let err = [-&y[0], -&y[1]];
    let dc = ctl.d()[(0, 0)];
    let v = [
        place(4, ctl.c()) + &err[0] * dc,
        place(5, ctl.c()) + &err[1] * dc,
    ];
    let (dx, dy) = match &firs {
        Some([fx, fy]) => (
            place(6, fx.c()) + &v[1] * fx.d()[(0, 0)],
            place(7, fy.c()) + &v[0] * fy.d()[(0, 0)],
        ),
        None => (DMatrix::zeros(1, n), DMatrix::zeros(1, n)),
    };
    let u = [&v[0] - dx, &v[1] - dy];
    // block inputs: plant xx ← u_x, xy ← u_y, yx ← u_x, yy ← u_y, ctl ← e, FIR x ← v_y, y ← v_x
    let mut inputs: Vec<&Row> = vec![&u[0], &u[1], &u[0], &u[1], &err[0], &err[1]];
    if firs.is_some() {
        inputs.push(&v[1]);
        inputs.push(&v[0]);
    }
    let mut a = DMatrix::zeros(n, n);
    for (k, blk) in blocks.iter().enumerate() {
        let (ab, bb) = (blk.a(), blk.b());
        for i in 0..blk.order() {
            for j in 0..blk.order() {
                a[(off[k] + i, off[k] + j)] += ab[(i, j)];
            }
            for j in 0..n {
                a[(off[k] + i, j)] += bb[(i, 0)] * inputs[k][(0, j)];
            }
        }
    }
    let ss = DiscreteSs::new(
        a,
        DMatrix::zeros(n, 1),
        DMatrix::zeros(1, n),
        DMatrix::zeros(1, 1),
        ts,
    )?;
    Ok(ss.max_pole_magnitude())
}

/// Designs a `[coupled]` scenario (no simulation of the reference).
pub fn design(
    s: &Scenario,
    section: &Spanned<CoupledSection>,
    file: &str,
    src: &str,
) -> Result<CoupledDesign, ScenarioError> {
    let setup = Setup::from_section(s, section, file, src)?;
    let fail = |e: StageError| unlocated(file, e.to_string());
    let mut axes = [AxisAnalysis {
        bandwidth_hz: 0.0,
        phase_margin_deg: 0.0,
        gain_margin_db: 0.0,
    }; 2];
    for (i, a) in axes.iter_mut().enumerate() {
        let (bandwidth_hz, phase_margin_deg, gain_margin_db) =
            axis_loop_analysis(&setup, i).map_err(fail)?;
        *a = AxisAnalysis {
            bandwidth_hz,
            phase_margin_deg,
            gain_margin_db,
        };
    }
    let dfdc = design_dfdc(&setup, setup.seed).map_err(fail)?;
    let max_pole_feedback =
        closed_loop_max_pole(&setup, None).map_err(|e| fail(StageError::Plant(e)))?;
    let max_pole_dfdc_causal =
        closed_loop_max_pole(&setup, Some((&dfdc.design.taps_x, &dfdc.design.taps_y)))
            .map_err(|e| fail(StageError::Plant(e)))?;
    Ok(CoupledDesign {
        setup,
        axes,
        max_pole_feedback,
        max_pole_dfdc_causal,
        dfdc,
    })
}

/// The simulation of a `[coupled]` scenario's reference.
#[derive(Clone, Debug, PartialEq)]
pub struct CoupledSim {
    /// One period of the reference.
    pub traj: Trajectory,
    /// One run per configuration of `coupled.configs`, in order.
    pub runs: Vec<ConfigRun>,
}

/// The file's reference as a trajectory (`None` without `[reference]`).
fn reference_trajectory(
    d: &CoupledDesign,
    s: &Scenario,
    section: &Spanned<CoupledSection>,
    file: &str,
    src: &str,
) -> Result<Option<Trajectory>, ScenarioError> {
    s.reference
        .as_ref()
        .map(|r| trajectory(&d.setup, r, None, section.get_ref().drive_axis, file, src))
        .transpose()
}

/// Simulates every configuration of `coupled.configs` on the file's reference (`None` when
/// `duration_s` is 0).
pub fn simulate(
    d: &CoupledDesign,
    s: &Scenario,
    section: &Spanned<CoupledSection>,
    file: &str,
    src: &str,
) -> Result<Option<CoupledSim>, ScenarioError> {
    if d.setup.settle_s <= 0.0 {
        return Ok(None);
    }
    let traj = reference_trajectory(d, s, section, file, src)?.ok_or_else(|| {
        unlocated(
            file,
            "duration_s > 0 needs a [reference] to simulate (raster, star, or a periodic \
             1-axis kind with coupled.drive_axis)",
        )
    })?;
    let configs = configs_of(section.get_ref().configs.get_ref());
    let total: usize = configs.iter().map(|&c| trials_of(&d.setup, c)).sum();
    let progress = Progress::new(total as u64, "MIIC trials");
    let mut runs = Vec::with_capacity(configs.len());
    for c in configs {
        runs.push(
            run_config(&d.setup, &traj, c, Some(&d.dfdc.design), RUN_TAG, &progress)
                .map_err(|e| unlocated(file, e.to_string()))?,
        );
    }
    progress.finish();
    Ok(Some(CoupledSim { traj, runs }))
}

fn axis_metrics(r: &ConfigRun, axis: usize) -> Value {
    json!({ "rms_nm": r.last.rms_nm(axis), "max_nm": r.last.max_nm(axis) })
}

fn to_json(d: &CoupledDesign, sim: Option<&CoupledSim>) -> Value {
    let st = &d.setup;
    let axis = |a: &AxisAnalysis| {
        json!({
            "bandwidth_hz": a.bandwidth_hz,
            "phase_margin_deg": a.phase_margin_deg,
            "gain_margin_db": a.gain_margin_db,
        })
    };
    let simulation = sim.map(|sm| {
        let mut cfgs = Map::new();
        for r in &sm.runs {
            cfgs.insert(
                r.config.key().into(),
                json!({
                    "x": axis_metrics(r, 0),
                    "y": axis_metrics(r, 1),
                    "trials": r.history.len(),
                    "converged_at": r.converged_at,
                    "rms_history_nm": r.history.iter().map(|h| [h[0].0, h[1].0]).collect::<Vec<_>>(),
                }),
            );
        }
        json!({
            "period_samples": sm.traj.period(),
            "settle_s": st.settle_s,
            "configs": cfgs,
        })
    });
    json!({
        "name": st.name,
        "sample_rate_hz": st.fs,
        "coupling": st.coupling_name,
        "axes": { "x": axis(&d.axes[0]), "y": axis(&d.axes[1]) },
        "closed_loop": {
            "max_pole_feedback": d.max_pole_feedback,
            "max_pole_dfdc_causal": d.max_pole_dfdc_causal,
            "stable": d.stable(),
        },
        "dfdc": {
            "taps": st.dfdc.taps,
            "max_error_db": d.dfdc.max_error_db,
            "max_phase_error_deg": d.dfdc.max_phase_error_deg,
            "coupling_residual_db": d.dfdc.coupling_residual_db,
        },
        "simulation": simulation,
    })
}

fn render(d: &CoupledDesign, sim: Option<&CoupledSim>) -> String {
    let st = &d.setup;
    let mut o = String::new();
    let mut t = Table::new(["quantity", "x", "y"]).title(format!(
        "{}: coupled stage at {} Hz, coupling `{}`",
        if st.name.is_empty() {
            "scenario"
        } else {
            &st.name
        },
        st.fs,
        st.coupling_name
    ));
    let [x, y] = d.axes;
    t.row([
        "closed-loop -3 dB bandwidth, Hz".to_string(),
        num(x.bandwidth_hz, 2),
        num(y.bandwidth_hz, 2),
    ]);
    t.row([
        "phase margin, deg".to_string(),
        num(x.phase_margin_deg, 1),
        num(y.phase_margin_deg, 1),
    ]);
    t.row([
        "gain margin, dB".to_string(),
        num(x.gain_margin_db, 2),
        num(y.gain_margin_db, 2),
    ]);
    let [lo, hi] = st.dfdc.check_band_hz;
    t.row([
        format!(
            "DFDC ({} taps) |error| vs true decoupler {lo}-{hi} Hz, dB",
            st.dfdc.taps
        ),
        num(d.dfdc.max_error_db[0], 2),
        num(d.dfdc.max_error_db[1], 2),
    ]);
    t.row([
        "DFDC phase error, deg".to_string(),
        num(d.dfdc.max_phase_error_deg[0], 1),
        num(d.dfdc.max_phase_error_deg[1], 1),
    ]);
    t.row([
        "coupling residual max 20log|1 - D_fir/D|, dB".to_string(),
        num(d.dfdc.coupling_residual_db[0], 1),
        num(d.dfdc.coupling_residual_db[1], 1),
    ]);
    o.push_str(&t.render());
    let _ = writeln!(
        o,
        "closed loop (2x2, couplings included): max |pole| {} feedback only, {} with the causal \
         DFDC -> {}",
        num(d.max_pole_feedback, 6),
        num(d.max_pole_dfdc_causal, 6),
        if d.stable() { "stable" } else { "UNSTABLE" }
    );
    match sim {
        None => o.push_str("no simulation (duration_s = 0)\n"),
        Some(sm) => {
            let mut t = Table::new([
                "config",
                "x RMS nm",
                "x MAX nm",
                "y RMS nm",
                "y MAX nm",
                "trials",
                "converged at",
            ])
            .title(format!(
                "simulation: period {} samples ({} s), last period of the last trial",
                sm.traj.period(),
                sm.traj.period() as f64 * st.ts
            ));
            for r in &sm.runs {
                t.row([
                    r.config.key().to_uppercase(),
                    num(r.last.rms_nm(0), 2),
                    num(r.last.max_nm(0), 2),
                    num(r.last.rms_nm(1), 2),
                    num(r.last.max_nm(1), 2),
                    r.history.len().to_string(),
                    r.converged_at.map_or("-".into(), |k| k.to_string()),
                ]);
            }
            o.push('\n');
            o.push_str(&t.render());
        }
    }
    o
}

fn files(d: &CoupledDesign, sim: Option<&CoupledSim>, json: &Value) -> Vec<(String, Vec<u8>)> {
    let mut out = Vec::new();
    if let Some(sm) = sim {
        let p = sm.traj.period();
        let ts = d.setup.ts;
        let t: Vec<f64> = (0..p).map(|k| k as f64 * ts).collect();
        let mut csv = String::from("t_s,r_x,r_y");
        for r in &sm.runs {
            let k = r.config.key();
            let _ = write!(csv, ",{k}_y_x,{k}_y_y,{k}_e_x,{k}_e_y,{k}_u_x,{k}_u_y");
        }
        csv.push('\n');
        for i in 0..p {
            let _ = write!(csv, "{},{},{}", t[i], sm.traj.x[i], sm.traj.y[i]);
            for r in &sm.runs {
                let e = &r.last.e;
                let _ = write!(
                    csv,
                    ",{},{},{},{},{},{}",
                    sm.traj.x[i] - e[0][i],
                    sm.traj.y[i] - e[1][i],
                    e[0][i],
                    e[1][i],
                    r.last.u[0][i],
                    r.last.u[1][i]
                );
            }
            csv.push('\n');
        }
        out.push(("trace.csv".to_string(), csv.into_bytes()));
        let mut fig = Figure::new("error over the last period");
        for (axis, name) in [(0, "x"), (1, "y")] {
            let mut panel = Panel::new(
                &format!("{name} axis"),
                Axis::linear("time in last period [s]"),
                Axis::linear("error [nm]"),
            );
            for r in &sm.runs {
                let e: Vec<f64> = r.last.e[axis].iter().map(|v| v * 1e3).collect();
                panel.push(Series::line(&r.config.key().to_uppercase(), t.clone(), e));
            }
            fig = fig.panel(panel);
        }
        out.push(("error.svg".to_string(), fig.render().into_bytes()));
        let mut xy = Panel::new("XY", Axis::linear("x [um]"), Axis::linear("y [um]"));
        xy.push(Series::dashed(
            "reference",
            sm.traj.x.clone(),
            sm.traj.y.clone(),
        ));
        for r in &sm.runs {
            let e = &r.last.e;
            let xs = sm.traj.x.iter().zip(&e[0]).map(|(a, b)| a - b).collect();
            let ys = sm.traj.y.iter().zip(&e[1]).map(|(a, b)| a - b).collect();
            xy.push(Series::line(&r.config.key().to_uppercase(), xs, ys));
        }
        out.push((
            "xy.svg".to_string(),
            Figure::new("measured path, last period")
                .panel(xy)
                .render()
                .into_bytes(),
        ));
        let learning: Vec<&ConfigRun> = sm.runs.iter().filter(|r| r.config.learns()).collect();
        if !learning.is_empty() {
            let mut p = Panel::new(
                "RMS error vs iteration",
                Axis::linear("iteration"),
                Axis::log("RMS error [nm]"),
            );
            for r in learning {
                let it: Vec<f64> = (0..r.history.len()).map(|k| k as f64).collect();
                for (axis, name) in [(0, "x"), (1, "y")] {
                    p.push(Series::line(
                        &format!("{} {name}", r.config.key()),
                        it.clone(),
                        r.history.iter().map(|h| h[axis].0).collect(),
                    ));
                }
            }
            out.push((
                "convergence.svg".to_string(),
                Figure::new("MIIC convergence")
                    .panel(p)
                    .render()
                    .into_bytes(),
            ));
        }
    }
    let report = serde_json::to_string_pretty(json).unwrap_or_default() + "\n";
    out.push(("report.json".to_string(), report.into_bytes()));
    out
}

/// Designs, analyses and simulates a `[coupled]` scenario.
pub fn run(
    s: &Scenario,
    section: &Spanned<CoupledSection>,
    file: &str,
    src: &str,
) -> Result<SectionOutput, ScenarioError> {
    let d = design(s, section, file, src)?;
    let sim = simulate(&d, s, section, file, src)?;
    let json = to_json(&d, sim.as_ref());
    let text = render(&d, sim.as_ref());
    let files = files(&d, sim.as_ref(), &json);
    Ok(SectionOutput { json, text, files })
}

/// One FIR decoupler of the export.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExportedDecoupler {
    /// `h_0 … h_{M−1}` (`u_df(k) = Σ h_i v_other(k − delay − i)`, V per V), ≈ `z^{−M/2} D`.
    pub taps: Vec<f64>,
    /// Delay line in front of the FIR for the period-preview form, samples (`P − M/2`
    /// for the file's reference period `P`; `None` without a reference: run it causally, or
    /// set the delay for your period).
    pub preview_delay_samples: Option<usize>,
}

/// The learned feed-forward of one configuration.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExportedFeedForward {
    /// Configuration key (`c3`, `c4`, `c4_causal`).
    pub config: String,
    /// The loop reference `u_ff` of the x axis, one period, µm (played back cyclically).
    pub x: Vec<f64>,
    /// The same for y.
    pub y: Vec<f64>,
}

/// Everything `export --format json` writes for a `[coupled]` scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExportedCoupled {
    /// The sign convention, in words.
    pub sign_convention: String,
    /// Sample rate, Hz.
    pub sample_rate_hz: f64,
    /// Feedback controller `C(z)` of both axes (V/µm, gain + sections).
    pub controller: Iir<f64, 2>,
    /// `D_x,fir`: fed by the y command, subtracted from the x command.
    pub decoupler_x: ExportedDecoupler,
    /// `D_y,fir`: fed by the x command, subtracted from the y command.
    pub decoupler_y: ExportedDecoupler,
    /// Learned feed-forward per learning configuration (empty without simulation).
    pub feed_forward: Vec<ExportedFeedForward>,
}

impl ExportedCoupled {
    /// The export of a design and (optionally) its simulation.
    pub fn new(d: &CoupledDesign, sim: Option<&CoupledSim>, period: Option<usize>) -> Self {
        let delay = period.map(|p| p - d.setup.dfdc.taps / 2);
        Self {
            sign_convention: ex::PAPERS_CONVENTION.to_string(),
            sample_rate_hz: d.setup.fs,
            controller: d.setup.controller,
            decoupler_x: ExportedDecoupler {
                taps: d.dfdc.design.taps_x.clone(),
                preview_delay_samples: delay,
            },
            decoupler_y: ExportedDecoupler {
                taps: d.dfdc.design.taps_y.clone(),
                preview_delay_samples: delay,
            },
            feed_forward: sim
                .map(|sm| {
                    sm.runs
                        .iter()
                        .filter(|r| r.config.learns())
                        .map(|r| ExportedFeedForward {
                            config: r.config.key().to_string(),
                            x: r.u_ff[0].clone(),
                            y: r.u_ff[1].clone(),
                        })
                        .collect()
                })
                .unwrap_or_default(),
        }
    }

    /// The C/Rust tables.
    pub fn tables(&self, c: Convention) -> Vec<ex::ExportTable> {
        let mut t = vec![
            (
                "controller_sos".to_string(),
                self.controller
                    .sections()
                    .iter()
                    .map(|s| ex::section_row(s, c).to_vec())
                    .collect(),
                "feedback controller C(z) of both axes (V/um): sections (cascade, its gain in the first)"
                    .to_string(),
            ),
            (
                "dfdc_taps".to_string(),
                vec![self.decoupler_x.taps.clone(), self.decoupler_y.taps.clone()],
                "FIR decouplers {h0 .. h(M-1)}: row 0 D_x (input v_y, subtracted from u_x), row 1 D_y (input v_x, subtracted from u_y)".to_string(),
            ),
        ];
        if let Some(dl) = self.decoupler_x.preview_delay_samples {
            t.push((
                "dfdc_preview_delay_samples".to_string(),
                vec![vec![dl as f64]],
                "period-preview delay P - M/2 in front of both FIRs, samples".to_string(),
            ));
        }
        for f in &self.feed_forward {
            t.push((
                format!("u_ff_{}", f.config),
                vec![f.x.clone(), f.y.clone()],
                format!(
                    "learned feed-forward of {} (um, one period, row 0 x, row 1 y; the loop reference)",
                    f.config
                ),
            ));
        }
        t
    }
}

/// Every designed coefficient of a `[coupled]` scenario in `format`.
pub fn export(
    s: &Scenario,
    section: &Spanned<CoupledSection>,
    file: &str,
    src: &str,
    format: Format,
    convention: Convention,
) -> Result<String, ScenarioError> {
    let d = design(s, section, file, src)?;
    let period = reference_trajectory(&d, s, section, file, src)?.map(|t| t.period());
    let sim = simulate(&d, s, section, file, src)?;
    let e = ExportedCoupled::new(&d, sim.as_ref(), period);
    let name = if s.name.is_empty() {
        "coupled"
    } else {
        &s.name
    };
    match format {
        Format::Json => ex::render_json(&e, convention),
        _ => ex::render_tables(
            name,
            e.sample_rate_hz,
            &e.tables(convention),
            format,
            convention,
        ),
    }
    .map_err(|e| unlocated(file, e.to_string()))
}
