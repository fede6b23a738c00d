//! `nanoservo reproduce miic`: the MIIC paper (Feng, Ling, Ming, Xiao, 2017) — the coupled
//! parallel piezo stage of eq. (24) with the coupling preset `primary`, the baseline feedback
//! of eq. (25), the DFDC of eqs. (14)–(23) designed from a simulated two-run PRBS experiment
//! (Fig. 3), and MIIC (eq. 12) on the closed loop; the four configurations of Section
//! "Experimental results":
//!
//! * **C1** open loop: `u = r / P(0)` (DC-calibrated; eq. (24)'s DC gain 0.841 would
//!   otherwise dominate every C1 error by a 16 % scale error the paper's C1 rows do not show),
//! * **C2** feedback `C` per axis,
//! * **C3** feedback + MIIC (both axes),
//! * **C4** feedback + MIIC + DFDC, the decoupler run in the **period-preview** form
//!   ([`ilc::DecouplerForm::PeriodPreview`]); the causal form (`c4_causal`) is reported beside
//!   it for Table 1.
//!
//! **The whole setup is `scenarios/miic.toml`** (loaded through [`crate::paper_files`]): the
//! plant, the couplings, the controller, the DFDC experiment, the MIIC settings, the noise,
//! the trajectories and their periods. [`Setup::from_scenario`] builds the design from a
//! parsed `[coupled]` file — the same path `nanoservo run`/`export` use
//! ([`sim_harness::sections::coupled`]). Only the paper's *reported* numbers (`PAPER_*`) are here.
//!
//! Every run (values of the paper file): 10 kHz, exact ZOH plant, 2 nm rms Gaussian sensor
//! noise from a seeded generator on both measurements (fed back, learned from, and in the
//! reported error `r − y_measured`, as in an experiment). A trial starts from rest, runs
//! whole periods for at least `duration_s` (2 s), then records two periods; RMS and MAX are
//! over the last period. MIIC runs `coupled.miic.iterations` (10) updates (11 trials,
//! iteration 0 = the feedback-only loop); the tables report the last trial.
//!
//! Trajectories (the paper gives their ranges and periods, not their shapes; decisions):
//! * Table 1: `r_x = 0`, `r_y` a triangle of 20 µm peak-to-peak at 1, 25, 50 Hz;
//! * raster (Table 2, `kind = "raster"`): `x` a triangle of 27.75 µm p-p with one cycle per
//!   period (slow axis), `y` a triangle of 20 µm p-p with `lines` = 4 cycles per period (fast
//!   axis; the paper: "the input of y axis is a triangle signal that contains higher
//!   frequency components"). 4 is even: the y triangle's harmonics are then the *even*
//!   harmonics of the period, where the symmetric x triangle has no energy, so eq. (12) sets
//!   `u_ffx = 0` there and MIIC cannot act on the coupling — the mechanism the paper gives
//!   for C3's large x error. With an odd count the y harmonics fall on x's (nonzero) odd
//!   harmonics and, in this linear simulation, MIIC's x axis learns the coupling away as well
//!   (C3 ≈ C4; first run, 5 lines: 3.7 nm for both at 0.112 s); the override
//!   `reference.lines = 5` (the top-level raster, which Table 2's periods reuse) shows it (tested);
//! * star (Table 3, `kind = "star"`): a pentagram (five-pointed star polygon) of circumradius
//!   10 µm, traced at constant speed, one star per period; its x range is
//!   `2·10·sin 72° = 19.02 µm`, the paper's "x axis scan range 19.02 µm".

mod figures;

use super::{ReproductionError, ReproductionOutput};
use report::table::{num, Table};
use serde_json::{json, Map, Value};
use sim_harness::progress::Progress;
use sim_harness::scenario_file::coupled::PaperExperiments;
use sim_harness::scenario_file::{located, unlocated, Scenario, ScenarioError};
use sim_harness::stages::coupled::{
    bandwidth_and_margin, configs_of, design_dfdc, run_config, trajectory, trials_of, Config,
    ConfigRun, DfdcDesign, DfdcResult, Setup, Trajectory,
};
use sim_harness::stages::StageError;

/// Sample time of the paper file, s (generated: [`diso_plant::presets::miic::TS`]).
pub const TS: f64 = diso_plant::presets::miic::TS;

/// Row of the paper's tables (C1..C4), `None` for the causal form.
fn paper_row(c: Config) -> Option<usize> {
    match c {
        Config::C1 => Some(0),
        Config::C2 => Some(1),
        Config::C3 => Some(2),
        Config::C4 => Some(3),
        Config::C4Causal => None,
    }
}

/// One trajectory case with all its configuration runs.
#[derive(Clone, Debug, PartialEq)]
pub struct Case {
    /// Case label (`1hz`, `0.7`, …).
    pub key: String,
    /// The trajectory.
    pub traj: Trajectory,
    /// The runs, in the file's configuration order.
    pub runs: Vec<ConfigRun>,
}

impl Case {
    /// The run of `config`.
    pub fn run(&self, config: Config) -> Option<&ConfigRun> {
        self.runs.iter().find(|r| r.config == config)
    }
}

/// Everything the reproduction computes.
#[derive(Clone, Debug, PartialEq)]
pub struct Results {
    /// The design it ran (from `scenarios/miic.toml`).
    pub setup: Setup,
    /// Closed-loop −3 dB bandwidth, Hz.
    pub bandwidth_hz: f64,
    /// Phase margin of one axis, degrees.
    pub phase_margin_deg: f64,
    /// DFDC design and accuracy.
    pub dfdc: DfdcResult,
    /// Table 1 cases.
    pub table1: Vec<Case>,
    /// The axis whose (cross-coupling) error Table 1 reports: the one not driven.
    pub table1_error_axis: usize,
    /// Peak-to-peak amplitude of Table 1's reference, µm.
    pub table1_pp: f64,
    /// Raster cases.
    pub raster: Vec<Case>,
    /// Star cases.
    pub star: Vec<Case>,
}

impl Results {
    /// Largest iteration-to-convergence count over every learning run (`None` if one never
    /// converged within the file's iterations).
    pub fn miic_iterations(&self) -> Option<usize> {
        let mut worst = 0;
        for case in self.table1.iter().chain(&self.raster).chain(&self.star) {
            for r in case.runs.iter().filter(|r| r.config.learns()) {
                worst = worst.max(r.converged_at?);
            }
        }
        Some(worst)
    }
}

/// Runs `configs` on `traj`.
pub fn run_case(
    setup: &Setup,
    key: String,
    traj: Trajectory,
    configs: &[Config],
    dfdc: &DfdcDesign,
    tag: u64,
    progress: &Progress,
) -> Result<Case, StageError> {
    let runs = configs
        .iter()
        .map(|&c| run_config(setup, &traj, c, Some(dfdc), tag, progress))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Case { key, traj, runs })
}

/// Runs the whole reproduction from `scenarios/miic.toml` (a few seconds in release).
pub fn reproduce() -> Result<Results, ScenarioError> {
    reproduce_with(&[])
}

/// [`reproduce`] with `overrides` (dotted paths) applied to the file.
pub fn reproduce_with(overrides: &[(String, toml::Value)]) -> Result<Results, ScenarioError> {
    let (s, src) = crate::paper_files::load("miic.toml", overrides)?;
    reproduce_scenario(&s, "scenarios/miic.toml", &src)
}

/// The reproduction of a `[coupled]` scenario with a `[coupled.paper]` section.
pub fn reproduce_scenario(s: &Scenario, file: &str, src: &str) -> Result<Results, ScenarioError> {
    let setup = Setup::from_scenario(s, file, src)?;
    let paper = paper_experiments(s, file, src)?;
    if setup.settle_s <= 0.0 {
        return Err(unlocated(
            file,
            "duration_s = 0: the reproduction simulates; expected the settling time (s)",
        ));
    }
    let fail = |e: StageError| unlocated(file, e.to_string());
    let (bandwidth_hz, phase_margin_deg) = bandwidth_and_margin(&setup).map_err(fail)?;
    let dfdc = design_dfdc(&setup, setup.seed).map_err(fail)?;
    let t1 = paper.table1.get_ref();
    // every trajectory first (errors before the long part), then the runs
    let plan = plan_cases(s, &setup, paper, file, src)?;
    let [table1, raster, star] = run_cases(&setup, plan, &dfdc.design, file)?;
    Ok(Results {
        setup,
        bandwidth_hz,
        phase_margin_deg,
        dfdc,
        table1,
        table1_error_axis: 1 - t1.drive_axis.index(),
        table1_pp: 2.0 * t1.reference.get_ref().amplitude,
        raster,
        star,
    })
}

/// The `[coupled.paper]` section of a `[coupled]` scenario.
fn paper_experiments<'s>(
    s: &'s Scenario,
    file: &str,
    src: &str,
) -> Result<&'s PaperExperiments, ScenarioError> {
    let section = s
        .coupled
        .as_ref()
        .ok_or_else(|| unlocated(file, "expected a [coupled] section"))?;
    let paper = section.get_ref().paper.as_ref().ok_or_else(|| {
        located(
            file,
            src,
            section.span(),
            "reproduce needs [coupled.paper] (table1, raster, star)",
        )
    })?;
    Ok(paper.get_ref())
}

/// One case to run: its table (0 = Table 1, 1 = raster, 2 = star), key, trajectory,
/// configurations and seed tag.
type PlannedCase = (usize, String, Trajectory, Vec<Config>, u64);

/// Every case of Tables 1–3 with its trajectory, in table order.
fn plan_cases(
    s: &Scenario,
    setup: &Setup,
    paper: &PaperExperiments,
    file: &str,
    src: &str,
) -> Result<Vec<PlannedCase>, ScenarioError> {
    let t1 = paper.table1.get_ref();
    let sweeps = [paper.raster.get_ref(), paper.star.get_ref()];
    let mut plan: Vec<PlannedCase> = Vec::new();
    for (i, f) in t1.frequencies_hz.iter().enumerate() {
        let traj = trajectory(
            setup,
            &t1.reference,
            Some(1.0 / f),
            Some(t1.drive_axis),
            file,
            src,
        )?;
        plan.push((
            0,
            format!("{f}hz"),
            traj,
            configs_of(&t1.configs),
            100 + i as u64,
        ));
    }
    for (table, sw) in sweeps.iter().enumerate() {
        let template =
            match (&sw.reference, &s.reference) {
                (Some(r), _) | (None, Some(r)) => r,
                (None, None) => return Err(unlocated(
                    file,
                    "coupled.paper.raster/star: expected a `reference` template or a top-level \
                     [reference]",
                )),
            };
        for (i, t) in sw.periods_s.iter().enumerate() {
            let traj = trajectory(setup, template, Some(*t), None, file, src)?;
            let tag = 100 * (table as u64 + 2) + i as u64;
            plan.push((
                table + 1,
                format!("{t}"),
                traj,
                configs_of(&sw.configs),
                tag,
            ));
        }
    }
    Ok(plan)
}

/// Runs the planned cases (one progress bar over every trial), grouped by table.
fn run_cases(
    setup: &Setup,
    plan: Vec<PlannedCase>,
    dfdc: &DfdcDesign,
    file: &str,
) -> Result<[Vec<Case>; 3], ScenarioError> {
    let total: usize = plan
        .iter()
        .map(|(_, _, _, cs, _)| cs.iter().map(|&c| trials_of(setup, c)).sum::<usize>())
        .sum();
    let progress = Progress::new(total as u64, "reproduce miic: MIIC trials");
    let mut tables: [Vec<Case>; 3] = Default::default();
    for (table, key, traj, configs, tag) in plan {
        tables[table].push(
            run_case(setup, key, traj, &configs, dfdc, tag, &progress)
                .map_err(|e| unlocated(file, e.to_string()))?,
        );
    }
    progress.finish();
    Ok(tables)
}

/// Paper Table 1 (x-axis cross-coupling error, nm): `[config][freq] = (rms, max)`.
pub const PAPER_TABLE1: [[(f64, f64); 3]; 4] = [
    [(6.156, 19.7762), (39.479, 80.539), (50.024, 108.179)],
    [(2.204, 8.067), (22.545, 50.812), (37.725, 72.789)],
    [(2.238, 7.973), (30.895, 80.101), (51.952, 108.129)],
    [(2.052, 8.089), (8.915, 18.452), (16.741, 29.685)],
];
/// Paper Table 2 (raster, nm): `[axis][config][period] = (rms, max)`.
pub const PAPER_TABLE2: [[[(f64, f64); 4]; 4]; 2] = [
    [
        [
            (498.28, 820.65),
            (886.00, 1499.30),
            (1409.50, 2416.61),
            (1649.95, 2886.92),
        ],
        [
            (197.83, 327.68),
            (486.34, 760.16),
            (893.44, 1517.12),
            (1095.40, 1899.12),
        ],
        [
            (13.69, 49.53),
            (30.74, 107.60),
            (52.79, 158.32),
            (229.66, 428.01),
        ],
        [
            (11.23, 35.55),
            (17.46, 100.49),
            (25.32, 209.55),
            (29.35, 243.65),
        ],
    ],
    [
        [
            (1424.1, 2357.12),
            (3209.41, 4859.92),
            (5496.82, 8853.21),
            (6409.44, 11140.10),
        ],
        [
            (1182.91, 1493.12),
            (2789.01, 3712.32),
            (4927.02, 7270.04),
            (5812.52, 9269.71),
        ],
        [
            (12.02, 38.08),
            (11.7034, 36.28),
            (25.28, 49.58),
            (23.40, 55.24),
        ],
        [
            (11.94, 37.64),
            (10.33, 24.08),
            (21.31, 49.40),
            (23.14, 56.16),
        ],
    ],
];
/// Paper Table 3 (star, nm): `[axis][config][period] = (rms, max)`.
pub const PAPER_TABLE3: [[[(f64, f64); 4]; 4]; 2] = [
    [
        [
            (377.67, 785.32),
            (2329.12, 4317.91),
            (4416.31, 8106.52),
            (5360.21, 9251.12),
        ],
        [
            (186.05, 310.60),
            (1639.41, 2643.72),
            (3236.51, 5842.41),
            (4113.83, 7438.43),
        ],
        [
            (11.36, 36.56),
            (16.38, 37.93),
            (72.99, 168.40),
            (109.81, 172.42),
        ],
        [
            (10.32, 28.97),
            (16.24, 27.78),
            (27.79, 70.93),
            (24.89, 41.05),
        ],
    ],
    [
        [
            (397.20, 1034.81),
            (2459.21, 5823.83),
            (5179.94, 13298.01),
            (6596.81, 15884.11),
        ],
        [
            (186.51, 389.67),
            (1695.21, 3656.41),
            (3733.24, 9204.51),
            (4745.51, 11351.11),
        ],
        [
            (13.79, 40.17),
            (26.65, 66.56),
            (89.71, 203.96),
            (104.16, 169.10),
        ],
        [
            (11.32, 37.78),
            (25.56, 54.13),
            (38.82, 134.08),
            (39.03, 89.70),
        ],
    ],
];
/// Paper Fig. 7: closed-loop bandwidth, Hz.
pub const PAPER_BANDWIDTH_HZ: f64 = 40.3;

fn metric(rms: f64, max: f64) -> Value {
    json!({ "rms_nm": rms, "max_nm": max })
}

fn axis_json(case: &Case, axis: usize) -> Value {
    let mut m = Map::new();
    for r in &case.runs {
        m.insert(
            r.config.key().into(),
            metric(r.last.rms_nm(axis), r.last.max_nm(axis)),
        );
    }
    Value::Object(m)
}

/// The JSON object (keys of issue 6).
pub fn to_json(r: &Results) -> Value {
    let t1: Map<String, Value> = r
        .table1
        .iter()
        .map(|c| (c.key.clone(), axis_json(c, r.table1_error_axis)))
        .collect();
    let both = |cases: &[Case]| -> Value {
        cases
            .iter()
            .map(|c| {
                (
                    c.key.clone(),
                    json!({ "x": axis_json(c, 0), "y": axis_json(c, 1) }),
                )
            })
            .collect::<Map<String, Value>>()
            .into()
    };
    json!({
        "bandwidth_hz": r.bandwidth_hz,
        "phase_margin_deg": r.phase_margin_deg,
        "dfdc_max_error_db": r.dfdc.max_error_db[0].max(r.dfdc.max_error_db[1]),
        "dfdc_max_phase_error_deg": r.dfdc.max_phase_error_deg[0].max(r.dfdc.max_phase_error_deg[1]),
        "table1": t1,
        "raster": both(&r.raster),
        "star": both(&r.star),
        "miic_iterations": r.miic_iterations(),
    })
}

/// The configurations run in `cases`, in the order of the first case that has each.
fn configs_in(cases: &[Case]) -> Vec<Config> {
    let mut v: Vec<Config> = Vec::new();
    for c in cases {
        for r in &c.runs {
            if !v.contains(&r.config) {
                v.push(r.config);
            }
        }
    }
    v
}

fn paper_ours_table(
    title: &str,
    cases: &[Case],
    axis: usize,
    paper: &[[(f64, f64); 4]; 4],
) -> String {
    let mut headers = vec!["config".to_string()];
    for c in cases {
        headers.push(format!("{} s RMS paper/ours", c.key));
        headers.push("MAX paper/ours".into());
    }
    let mut t = Table::new(headers).title(title);
    for cfg in configs_in(cases) {
        let mut row = vec![cfg.key().to_uppercase()];
        for (pi, c) in cases.iter().enumerate() {
            let p = paper_row(cfg)
                .and_then(|ci| paper.get(ci))
                .and_then(|row| row.get(pi));
            let (prms, pmax) = p.map_or(("-".to_string(), "-".to_string()), |(a, b)| {
                (num(*a, 1), num(*b, 1))
            });
            let (rms, max) = c.run(cfg).map_or((f64::NAN, f64::NAN), |r| {
                (r.last.rms_nm(axis), r.last.max_nm(axis))
            });
            row.push(format!("{prms} / {}", num(rms, 1)));
            row.push(format!("{pmax} / {}", num(max, 1)));
        }
        t.row(row);
    }
    t.render()
}

/// The human-readable report: the loop and DFDC table, Tables 1–3 (paper / ours) and the
/// notes.
pub fn render(r: &Results) -> String {
    let mut s = String::new();
    for table in [loop_and_dfdc_table(r), table1(r)] {
        s.push_str(&table);
        s.push('\n');
    }
    let sweeps = [
        ("Table 2: raster", &r.raster, &PAPER_TABLE2),
        ("Table 3: XY star", &r.star, &PAPER_TABLE3),
    ];
    for (title, cases, paper) in sweeps {
        for (axis, name) in [(0, "x"), (1, "y")] {
            s.push_str(&paper_ours_table(
                &format!("{title}, {name} axis error, nm"),
                cases,
                axis,
                &paper[axis],
            ));
            s.push('\n');
        }
    }
    s.push_str(&notes(r));
    s
}

/// The loop (bandwidth, phase margin), the DFDC fit and MIIC's convergence, paper beside ours.
fn loop_and_dfdc_table(r: &Results) -> String {
    let mut t = Table::new(["quantity", "paper", "ours"]).title(format!(
        "MIIC paper: loop and DFDC ({} coupling preset)",
        r.setup.coupling_name
    ));
    t.row([
        "closed-loop bandwidth (Fig. 7), Hz".to_string(),
        num(PAPER_BANDWIDTH_HZ, 1),
        num(r.bandwidth_hz, 2),
    ]);
    t.row([
        "phase margin, deg".to_string(),
        "-".into(),
        num(r.phase_margin_deg, 1),
    ]);
    t.row([
        format!(
            "DFDC |H_fir z^(M/2)| vs |D| max error {}-{} Hz, dB (x / y)",
            r.setup.dfdc.check_band_hz[0], r.setup.dfdc.check_band_hz[1]
        ),
        "- (Fig. 6: 'captures well')".into(),
        format!(
            "{} / {}",
            num(r.dfdc.max_error_db[0], 2),
            num(r.dfdc.max_error_db[1], 2)
        ),
    ]);
    t.row([
        format!(
            "DFDC phase error {}-{} Hz, deg (x / y)",
            r.setup.dfdc.check_band_hz[0], r.setup.dfdc.check_band_hz[1]
        ),
        "-".into(),
        format!(
            "{} / {}",
            num(r.dfdc.max_phase_error_deg[0], 1),
            num(r.dfdc.max_phase_error_deg[1], 1)
        ),
    ]);
    t.row([
        format!(
            "MIIC iterations to converge (<{} % RMS change), worst run",
            100.0 * r.setup.converged_rel_change
        ),
        "-".into(),
        r.miic_iterations().map_or_else(
            || format!("not within {}", r.setup.iterations),
            |n| n.to_string(),
        ),
    ]);
    t.render()
}

/// Table 1: the cross-coupling error on the undriven axis, paper / ours per frequency.
fn table1(r: &Results) -> String {
    let mut headers = vec!["config".to_string()];
    for c in &r.table1 {
        headers.push(format!("{} RMS paper/ours", c.key));
        headers.push("MAX paper/ours".into());
    }
    let names = ["x", "y"];
    let ea = r.table1_error_axis;
    let mut t = Table::new(headers).title(format!(
        "Table 1: {}-axis cross-coupling error, nm ({} um p-p triangle into {})",
        names[ea],
        r.table1_pp,
        names[1 - ea]
    ));
    for cfg in configs_in(&r.table1) {
        let mut row = vec![cfg.key().to_uppercase()];
        for (fi, c) in r.table1.iter().enumerate() {
            let p = paper_row(cfg)
                .and_then(|ci| PAPER_TABLE1.get(ci))
                .and_then(|row| row.get(fi).copied());
            let (rms, max) = c.run(cfg).map_or((f64::NAN, f64::NAN), |x| {
                (x.last.rms_nm(ea), x.last.max_nm(ea))
            });
            let (prms, pmax) = p.map_or(("-".to_string(), "-".to_string()), |(a, b)| {
                (num(a, 1), num(b, 1))
            });
            row.push(format!("{prms} / {}", num(rms, 1)));
            row.push(format!("{pmax} / {}", num(max, 1)));
        }
        t.row(row);
    }
    t.render()
}

/// The notes below the tables (the model, the coupling preset, the noise), wrapped to
/// [`report::table::TEXT_WIDTH`].
fn notes(r: &Results) -> String {
    report::table::wrap(
        &format!(
        "Notes: simulated linear plant of eqs. (24)-(25) (no hysteresis), coupling preset '{}' \
             (the paper gives no P_xy, P_yx), {} nm rms sensor noise. C1 is DC-calibrated open \
             loop. An independent simulation also finds the feedback-only loop (C2) 1.4-3x worse \
             than the paper's measured C2; C2 < C1 need not hold here.\n",
        r.setup.coupling_name,
        1e3 * r.setup.noise_rms
        ),
        report::table::TEXT_WIDTH,
        "",
    )
}

/// `reproduce miic`: runs, renders, and with `out` writes figures and convergence data.
pub fn run(
    overrides: &[(String, toml::Value)],
    out: Option<&std::path::Path>,
) -> Result<ReproductionOutput, ReproductionError> {
    let r = reproduce_with(overrides)?;
    let json = to_json(&r);
    let mut text = render(&r);
    if let Some(dir) = out {
        let files = figures::write(dir, &r)?;
        text.push_str(&format!(
            "wrote {} files to {}\n",
            files.len(),
            dir.display()
        ));
    }
    Ok(ReproductionOutput { json, text })
}
