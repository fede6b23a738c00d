//! `--out DIR` of `reproduce afc-diso`: CSV traces and the SVG analogues of Figs. 5, 6, 8, 10,
//! 11, 12 and 14 of the AFC-DISO paper.
//!
//! CSV: `none.csv`, `previous.csv`, `proposed.csv` (and `proposed_redesigned.csv`), header
//! exactly `t,r,e,y_lp,y_up,u_lp,u_up` (s, µm, µm, µm, µm, V, V), one row per tick (120 000).

use super::closed_loop::{self, ClosedLoopResults, PlantModel, Scheme};
use super::setup::Setup;
use crate::ReproductionError;
use afc_core::{Complex, FrequencyResponse};
use report::staging::OutputError;
use report::svg::{Axis, Figure, Panel, Series};
use sim_harness::metrics;
use sim_harness::sim::Trace;
use std::fmt::Write as _;
use std::path::Path;

/// The CSV header (a contract).
pub const CSV_HEADER: &str = "t,r,e,y_lp,y_up,u_lp,u_up";

/// One trace as CSV text (header + one row per tick).
pub fn csv(tr: &Trace) -> String {
    let mut s = String::with_capacity(tr.len() * 80);
    s.push_str(CSV_HEADER);
    s.push('\n');
    for k in 0..tr.len() {
        let _ = writeln!(
            s,
            "{:.4},{},{:.6},{:.6},{:.6},{:.6},{:.6}",
            tr.t(k),
            tr.r[0][k],
            tr.e[0][k],
            tr.y[0][k],
            tr.y[1][k],
            tr.u[0][k],
            tr.u[1][k]
        );
    }
    s
}

fn log_freqs(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo * (hi / lo).powf(i as f64 / (n - 1) as f64))
        .collect()
}

fn db(c: Complex<f64>) -> f64 {
    20.0 * c.norm().log10()
}

/// A named loop response `L(ωT)`.
type LoopFn<'a> = Box<dyn Fn(f64) -> Complex<f64> + 'a>;

fn bode_panels(fs_hz: f64, title: &str, loops: &[(&str, LoopFn<'_>)], with_s: bool) -> Vec<Panel> {
    let f = log_freqs(1.0, 999.0, 1500);
    let w: Vec<f64> = f
        .iter()
        .map(|v| core::f64::consts::TAU * v / fs_hz)
        .collect();
    let mut mag = Panel::new(
        &format!("{title}: open-loop gain"),
        Axis::log("frequency [Hz]"),
        Axis::linear("gain [dB]").range(-60.0, 80.0),
    );
    let mut ph = Panel::new(
        &format!("{title}: open-loop phase"),
        Axis::log("frequency [Hz]"),
        Axis::linear("phase [deg]").range(-180.0, 180.0),
    );
    let mut sens = Panel::new(
        &format!("{title}: sensitivity |1/(1+L)|"),
        Axis::log("frequency [Hz]"),
        Axis::linear("gain [dB]").range(-60.0, 20.0),
    );
    for (name, l) in loops {
        let h: Vec<Complex<f64>> = w.iter().map(|&x| l(x)).collect();
        mag.push(Series::line(
            name,
            f.clone(),
            h.iter().map(|&c| db(c)).collect(),
        ));
        ph.push(Series::line(
            name,
            f.clone(),
            h.iter().map(|c| c.arg().to_degrees()).collect(),
        ));
        if with_s {
            sens.push(Series::line(
                name,
                f.clone(),
                h.iter().map(|&c| db(1.0 / (1.0 + c))).collect(),
            ));
        }
    }
    if with_s {
        vec![mag, ph, sens.hline(6.0, "6 dB")]
    } else {
        vec![mag, ph]
    }
}

fn time_axis(tr: &Trace) -> Vec<f64> {
    (0..tr.len()).map(|k| tr.t(k)).collect()
}

fn spectrum_panel(setup: &Setup, title: &str, traces: &[(&str, &Trace)]) -> Panel {
    let mut p = Panel::new(
        title,
        Axis::linear("frequency [Hz]").range(0.0, 220.0),
        Axis::log("amplitude [µm]").range(1e-4, 10.0),
    )
    .hline(closed_loop::CRITERION_UM, "0.3 µm criterion");
    for (name, tr) in traces {
        let n = tr.len();
        let e = &tr.e[0][n - setup.evaluate_ticks.min(n)..];
        let a: Vec<f64> = setup
            .harmonics_hz
            .iter()
            .map(|&f| metrics::harmonic_amplitude(e, f, setup.fs_hz).max(1e-4))
            .collect();
        p.push(Series::markers(
            &format!("e, {name}"),
            setup.harmonics_hz.clone(),
            a,
        ));
    }
    p
}

/// Writes the CSV traces and the SVG figures of `c` (computed from `setup`) into `dir`
/// (created if missing).
pub fn write(
    dir: &Path,
    setup: &Setup,
    c: &ClosedLoopResults,
) -> Result<Vec<String>, ReproductionError> {
    let fs_hz = setup.fs_hz;
    std::fs::create_dir_all(dir).map_err(|source| OutputError::CreateOut {
        dir: dir.to_path_buf(),
        source,
    })?;
    let mut written = Vec::new();
    let mut put = |name: &str, text: &str| -> Result<(), OutputError> {
        let p = dir.join(name);
        std::fs::write(&p, text).map_err(|source| OutputError::Writing {
            path: p.clone(),
            source,
        })?;
        written.push(p.display().to_string());
        Ok(())
    };
    let by = |s: Scheme| {
        closed_loop::SCHEMES
            .iter()
            .position(|x| *x == s)
            .and_then(|i| c.traces.get(i))
            .ok_or_else(|| ReproductionError::MissingTrace(s.name().to_string()))
    };
    for s in closed_loop::SCHEMES {
        put(&format!("{}.csv", s.name()), &csv(by(s)?))?;
    }

    // Fig. 5: base loop.
    let none = setup.controller(Scheme::None)?;
    let prev = setup.controller(Scheme::Previous)?;
    let prop = setup.controller(Scheme::Proposed)?;
    let red = setup.controller(Scheme::ProposedRedesigned)?;
    let (pl, pu) = setup.plant_responses(PlantModel::Zoh, 0.0)?;
    let (c_lp, c_up) = match none.chains() {
        [a, b] => (*a, *b),
        _ => return Err(ReproductionError::NotTwoActuators),
    };
    let l_lp = |w: f64| pl(w) * c_lp.freq_response(w);
    let l_up = |w: f64| pu(w) * c_up.freq_response(w);
    let l_none = setup.open_loop(&none, PlantModel::Zoh, 0.0)?;
    let mut fig = Figure::new("Fig. 5 analogue: base loop L_lp, L_up, L_tp and S_tp (ZOH plants)");
    for p in bode_panels(
        fs_hz,
        "base loop",
        &[
            ("L_lp", Box::new(l_lp)),
            ("L_up", Box::new(l_up)),
            ("L_tp", Box::new(|w| l_none.freq_response(w))),
        ],
        true,
    ) {
        fig = fig.panel(p);
    }
    put("fig05_base_loop.svg", &fig.render())?;

    // Fig. 8 / 10: open loops with AFC.
    let l_prev = setup.open_loop(&prev, PlantModel::Zoh, 0.0)?;
    let mut fig =
        Figure::new("Fig. 8 analogue: previous scheme, L_tpa = (1 + ΣF_ai) L_tp (Table 5)");
    for p in bode_panels(
        fs_hz,
        "previous",
        &[
            ("L_tp", Box::new(|w| l_none.freq_response(w))),
            ("L_tpa", Box::new(|w| l_prev.freq_response(w))),
        ],
        true,
    ) {
        fig = fig.panel(p);
    }
    put("fig08_previous_open_loop.svg", &fig.render())?;
    let l_prop = setup.open_loop(&prop, PlantModel::Zoh, 0.0)?;
    let l_red = setup.open_loop(&red, PlantModel::Zoh, 0.0)?;
    let mut fig = Figure::new(
        "Fig. 10 analogue: proposed scheme (AFC before the notches), Table 6 and redesign",
    );
    for p in bode_panels(
        fs_hz,
        "proposed",
        &[
            ("L_tp", Box::new(|w| l_none.freq_response(w))),
            ("L, Table 6", Box::new(|w| l_prop.freq_response(w))),
            ("L, redesign", Box::new(|w| l_red.freq_response(w))),
        ],
        true,
    ) {
        fig = fig.panel(p);
    }
    put("fig10_proposed_open_loop.svg", &fig.render())?;

    // Fig. 6: time response and spectrum without AFC.
    let tr = by(Scheme::None)?;
    let t = time_axis(tr);
    // two reference periods at the start of the evaluation window
    let a = tr.len() - setup.evaluate_ticks.min(tr.len());
    let b = (a + 2 * setup.period).min(tr.len());
    let ytp: Vec<f64> = (0..tr.len()).map(|k| tr.y[0][k] + tr.y[1][k]).collect();
    let fig = Figure::new(&format!(
        "Fig. 6 analogue: no AFC, {} Hz square wave ±{} µm",
        setup.reference_hz, setup.reference_amplitude_um
    ))
    .panel(
        Panel::new(
            &format!(
                "r, y_p, e ({:.1}-{:.1} s)",
                a as f64 / fs_hz,
                b as f64 / fs_hz
            ),
            Axis::linear("time [s]"),
            Axis::linear("displacement [µm]"),
        )
        .with(Series::line("r", t[a..b].to_vec(), tr.r[0][a..b].to_vec()))
        .with(Series::line("y_p", t[a..b].to_vec(), ytp[a..b].to_vec()))
        .with(Series::line("e", t[a..b].to_vec(), tr.e[0][a..b].to_vec())),
    )
    .panel(spectrum_panel(
        setup,
        "amplitude spectrum of e, last 1 s",
        &[("no AFC", tr)],
    ));
    put("fig06_no_afc.svg", &fig.render())?;

    // Fig. 11: e over time and spectrum with AFC.
    let schemes = [
        ("previous", by(Scheme::Previous)?),
        ("proposed (Table 6)", by(Scheme::Proposed)?),
        ("proposed (redesign)", by(Scheme::ProposedRedesigned)?),
    ];
    let mut fig = Figure::new("Fig. 11 analogue: tracking error with AFC");
    for (name, tr) in &schemes {
        fig = fig.panel(
            Panel::new(
                &format!("e, {name}"),
                Axis::linear("time [s]"),
                Axis::linear("e [µm]"),
            )
            .with(Series::line("e", time_axis(tr), tr.e[0].clone())),
        );
    }
    fig = fig.panel(spectrum_panel(
        setup,
        "amplitude spectrum of e, last 1 s",
        &[
            ("no AFC", by(Scheme::None)?),
            (schemes[0].0, schemes[0].1),
            (schemes[1].0, schemes[1].1),
            (schemes[2].0, schemes[2].1),
        ],
    ));
    put("fig11_error.svg", &fig.render())?;

    // Fig. 12: actuator displacements (one reference period at the end).
    let mut fig = Figure::new("Fig. 12 analogue: actuator displacements, last 0.2 s");
    for (name, tr) in &schemes {
        let n = tr.len();
        let (a, b) = (n - 400, n);
        let t = time_axis(tr);
        let ytp: Vec<f64> = (a..b).map(|k| tr.y[0][k] + tr.y[1][k]).collect();
        fig = fig.panel(
            Panel::new(
                name,
                Axis::linear("time [s]"),
                Axis::linear("displacement [µm]"),
            )
            .with(Series::line(
                "y_lp",
                t[a..b].to_vec(),
                tr.y[0][a..b].to_vec(),
            ))
            .with(Series::line(
                "y_up",
                t[a..b].to_vec(),
                tr.y[1][a..b].to_vec(),
            ))
            .with(Series::line("y_tp", t[a..b].to_vec(), ytp)),
        );
    }
    put("fig12_displacements.svg", &fig.render())?;

    // Fig. 14: |S| vs added mass, per scheme; the sweep estimate on the nominal no-AFC panel.
    let f = log_freqs(5.0, 999.0, 1200);
    let mut fig = Figure::new("Fig. 14 analogue: |S| vs added-mass ratio μ (LTI-equivalent AFC)");
    for (name, ctl) in [
        ("no AFC", &none),
        ("previous", &prev),
        ("proposed (Table 6)", &prop),
        ("proposed (redesign)", &red),
    ] {
        let mut p = Panel::new(
            &format!("|S|, {name}"),
            Axis::log("frequency [Hz]"),
            Axis::linear("gain [dB]").range(-60.0, 25.0),
        );
        for mu in closed_loop::MU_TABLE8 {
            let l = setup.open_loop(ctl, PlantModel::Zoh, mu)?;
            let stable = setup.closed_loop_max_pole(ctl, mu)? < 1.0;
            let y: Vec<f64> = f
                .iter()
                .map(|&v| db(1.0 / (1.0 + l.freq_response(core::f64::consts::TAU * v / fs_hz))))
                .collect();
            let label = format!("μ = {mu}{}", if stable { "" } else { " (unstable)" });
            p.push(Series::line(&label, f.clone(), y));
        }
        if name == "no AFC" {
            p.push(Series::markers(
                "sine sweep, μ = 0",
                c.sweep.iter().map(|x| x.0).collect(),
                c.sweep.iter().map(|x| x.1).collect(),
            ));
        }
        fig = fig.panel(p);
    }
    put("fig14_sensitivity_vs_mass.svg", &fig.render())?;
    Ok(written)
}
