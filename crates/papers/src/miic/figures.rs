//! `--out DIR` of `reproduce miic`: SVG analogues of Figs. 5–7 and 9–15 and the
//! per-iteration MIIC convergence data (CSV + SVG).

use super::{Case, Results};
use crate::ReproductionError;
use afc_core::FrequencyResponse;
use diso_plant::presets::miic::PartialFractionZoh;
use report::staging::OutputError;
use report::svg::{Axis, Figure, Panel, Series};
use sim_harness::stages::coupled::{fir_advanced_response, Config};
use std::fmt::Write as _;
use std::path::Path;

fn logspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| 10f64.powf(a.log10() + (b.log10() - a.log10()) * i as f64 / (n - 1) as f64))
        .collect()
}

fn db(h: afc_core::Complex<f64>) -> f64 {
    20.0 * h.norm().log10()
}

fn time_axis(n: usize, ts: f64) -> Vec<f64> {
    (0..n).map(|k| k as f64 * ts).collect()
}

fn error_panels(title: &str, case: &Case, axis: usize, configs: &[Config], ts: f64) -> Panel {
    let mut p = Panel::new(
        title,
        Axis::linear("time in last period [s]"),
        Axis::linear("error [nm]"),
    );
    for c in configs {
        if let Some(r) = case.run(*c) {
            let e: Vec<f64> = r.last.e[axis].iter().map(|v| v * 1e3).collect();
            p.push(Series::line(
                &c.key().to_uppercase(),
                time_axis(e.len(), ts),
                e,
            ));
        }
    }
    p
}

/// Writes every file; returns their paths.
pub fn write(dir: &Path, r: &Results) -> Result<Vec<String>, ReproductionError> {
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
    let setup = &r.setup;
    let (stage, fs, ts) = (&setup.stage, setup.fs, setup.ts);
    let taps = setup.dfdc.taps;
    let f = logspace(0.1, 0.9998 * fs / 2.0, 600);

    // Fig. 5: the model's magnitude responses.
    let mag = |g: &PartialFractionZoh| -> Vec<f64> {
        f.iter().map(|&fi| db(g.freq_response_hz(fi, fs))).collect()
    };
    let fig5 = Figure::new(&format!(
        "Fig. 5 analogue: stage model (ZOH {} kHz), {} coupling preset",
        fs / 1e3,
        setup.coupling_name
    ))
    .panel(
        Panel::new(
            "magnitude",
            Axis::log("frequency [Hz]"),
            Axis::linear("|P| [dB um/V]"),
        )
        .with(Series::line("P_xx (eq. 24)", f.clone(), mag(&stage.xx)))
        .with(Series::dashed("P_yy", f.clone(), mag(&stage.yy)))
        .with(Series::line("P_xy", f.clone(), mag(&stage.xy)))
        .with(Series::dashed("P_yx", f.clone(), mag(&stage.yx))),
    );
    put("fig05_plant.svg", &fig5.render())?;

    // Fig. 6: true decoupler vs DFDC.
    let [lo, hi] = setup.dfdc.check_band_hz;
    let fd = logspace(lo, hi, 300);
    let mut fig6 = Figure::new("Fig. 6 analogue: true decoupler D vs DFDC FIR (delay M/2 removed)");
    for (axis, name, fir) in [
        (0, "x: D_x = P_xy/P_xx", &r.dfdc.design.taps_x),
        (1, "y: D_y = P_yx/P_yy", &r.dfdc.design.taps_y),
    ] {
        let h: Vec<afc_core::Complex<f64>> = fd
            .iter()
            .map(|&fi| fir_advanced_response(fir, core::f64::consts::TAU * fi * ts))
            .collect();
        let d: Vec<afc_core::Complex<f64>> = fd
            .iter()
            .map(|&fi| setup.true_decoupler_jw(axis, core::f64::consts::TAU * fi))
            .collect();
        fig6 = fig6
            .panel(
                Panel::new(
                    &format!("{name}: magnitude"),
                    Axis::log("frequency [Hz]"),
                    Axis::linear("dB"),
                )
                .with(Series::line(
                    "true D",
                    fd.clone(),
                    d.iter().map(|v| db(*v)).collect(),
                ))
                .with(Series::dashed(
                    &format!("DFDC ({taps} taps)"),
                    fd.clone(),
                    h.iter().map(|v| db(*v)).collect(),
                )),
            )
            .panel(
                Panel::new(
                    &format!("{name}: phase"),
                    Axis::log("frequency [Hz]"),
                    Axis::linear("deg"),
                )
                .with(Series::line(
                    "true D",
                    fd.clone(),
                    d.iter().map(|v| v.arg().to_degrees()).collect(),
                ))
                .with(Series::dashed(
                    &format!("DFDC ({taps} taps)"),
                    fd.clone(),
                    h.iter().map(|v| v.arg().to_degrees()).collect(),
                )),
            );
    }
    put("fig06_dfdc.svg", &fig6.render())?;

    // Fig. 7: closed loop of one decoupled axis.
    let t = ilc::design::feedback::Complementary(afc_core::frequency::Series(
        &stage.xx,
        &setup.controller,
    ));
    let fig7 = Figure::new(&format!(
        "Fig. 7 analogue: closed loop T, bandwidth {:.2} Hz (paper 40.3 Hz)",
        r.bandwidth_hz
    ))
    .panel(
        Panel::new("|T|", Axis::log("frequency [Hz]"), Axis::linear("dB"))
            .with(Series::line(
                "T = PC/(1+PC)",
                f.clone(),
                f.iter().map(|&fi| db(t.freq_response_hz(fi, fs))).collect(),
            ))
            .hline(-3.0, "-3 dB"),
    );
    put("fig07_closed_loop.svg", &fig7.render())?;

    // Fig. 9: Table 1 errors.
    let t1c = super::configs_in(&r.table1);
    let ea = r.table1_error_axis;
    let mut fig9 = Figure::new(&format!(
        "Fig. 9 analogue: {}-axis cross-coupling error, triangle into {}",
        ["x", "y"][ea],
        ["x", "y"][1 - ea]
    ));
    for case in &r.table1 {
        fig9 = fig9.panel(error_panels(&case.key, case, ea, &t1c, ts));
    }
    put("fig09_table1_errors.svg", &fig9.render())?;

    // Figs. 10-15: raster and star.
    for (stem, name, cases, figs) in [
        ("raster", "raster", &r.raster, (10, 11, 12)),
        ("star", "XY star", &r.star, (13, 14, 15)),
    ] {
        let mut xy = Figure::new(&format!(
            "Fig. {} analogue: {name} in the XY plane (last period)",
            figs.0
        ));
        for case in cases.iter() {
            let mut p = Panel::new(
                &format!("period {} s", case.key),
                Axis::linear("x [um]"),
                Axis::linear("y [um]"),
            );
            p.push(Series::dashed(
                "reference",
                case.traj.x.clone(),
                case.traj.y.clone(),
            ));
            for cfg in [Config::C2, Config::C4] {
                if let Some(run) = case.run(cfg) {
                    let xs = case
                        .traj
                        .x
                        .iter()
                        .zip(&run.last.e[0])
                        .map(|(r, e)| r - e)
                        .collect();
                    let ys = case
                        .traj
                        .y
                        .iter()
                        .zip(&run.last.e[1])
                        .map(|(r, e)| r - e)
                        .collect();
                    p.push(Series::line(&cfg.key().to_uppercase(), xs, ys));
                }
            }
            xy = xy.panel(p);
        }
        put(&format!("fig{:02}_{stem}_xy.svg", figs.0), &xy.render())?;
        for (axis, fig) in [(0, figs.1), (1, figs.2)] {
            let mut e = Figure::new(&format!(
                "Fig. {fig} analogue: {name}, {} axis error",
                ["x", "y"][axis]
            ));
            for case in cases.iter() {
                e = e.panel(error_panels(
                    &format!("period {} s", case.key),
                    case,
                    axis,
                    &[Config::C2, Config::C3, Config::C4],
                    ts,
                ));
            }
            put(
                &format!("fig{fig:02}_{stem}_{}_error.svg", ["x", "y"][axis]),
                &e.render(),
            )?;
        }
    }

    // MIIC convergence: CSV of every learning run, SVG of RMS vs iteration.
    let mut csv = String::from("table,case,config,iteration,x_rms_nm,x_max_nm,y_rms_nm,y_max_nm\n");
    let mut conv = Figure::new(&format!(
        "MIIC convergence: RMS error vs iteration ({} nm noise)",
        1e3 * setup.noise_rms
    ));
    for (table, cases) in [
        ("table1", &r.table1),
        ("raster", &r.raster),
        ("star", &r.star),
    ] {
        let mut p = Panel::new(
            table,
            Axis::linear("iteration"),
            Axis::log("RMS error [nm] (axis x, y)"),
        );
        for case in cases.iter() {
            for run in case.runs.iter().filter(|r| r.config.learns()) {
                for (k, h) in run.history.iter().enumerate() {
                    let _ = writeln!(
                        csv,
                        "{table},{},{},{k},{},{},{},{}",
                        case.key,
                        run.config.key(),
                        h[0].0,
                        h[0].1,
                        h[1].0,
                        h[1].1
                    );
                }
                let it: Vec<f64> = (0..run.history.len()).map(|k| k as f64).collect();
                for axis in 0..2 {
                    if table == "table1" && axis != ea {
                        continue;
                    }
                    p.push(Series::line(
                        &format!("{} {} {}", case.key, run.config.key(), ["x", "y"][axis]),
                        it.clone(),
                        run.history.iter().map(|h| h[axis].0).collect(),
                    ));
                }
            }
        }
        conv = conv.panel(p);
    }
    put("convergence.csv", &csv)?;
    put("convergence.svg", &conv.render())?;
    Ok(written)
}
