//! The `nanoservo` binary, run as a process.

use diso_plant::ContinuousResponse;
use std::path::Path;
use std::process::{Command, Output};

fn nanoservo(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(args)
        .output()
        .expect("the nanoservo binary runs")
}

fn stdout_json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "exit {:?}, stderr: {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("stdout is JSON")
}

fn f64s(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .expect("an array")
        .iter()
        .map(|x| x.as_f64().expect("a number"))
        .collect()
}

/// Table 3b row 1 (N_lp1): 0.878 -1.64 0.866 / 1 -1.65 0.755, to the printed rounding (0.005).
#[test]
fn design_notch_json_matches_table3b_row1() {
    let out = nanoservo(&[
        "design",
        "notch",
        "--fs",
        "2000",
        "--f0",
        "112",
        "--zeta-num",
        "0.02",
        "--zeta-den",
        "0.4",
        "--json",
    ]);
    let j = stdout_json(&out);
    let obj = j.as_object().unwrap();
    assert_eq!(obj.len(), 2, "exactly {{b, a}}: {j}");
    let (b, a) = (f64s(&j["b"]), f64s(&j["a"]));
    assert_eq!(a[0], 1.0);
    for (x, y) in b
        .iter()
        .chain(&a)
        .zip([0.878, -1.64, 0.866, 1.0, -1.65, 0.755])
    {
        assert!((x - y).abs() < 0.005, "{j}");
    }
}

#[test]
fn design_notch_table_output_is_human_readable() {
    let out = nanoservo(&[
        "design",
        "notch",
        "--fs=2000",
        "--f0=112",
        "--zeta-num=0.02",
        "--zeta-den=0.4",
    ]);
    assert!(out.status.success());
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(s.contains("b0") && s.contains("a2"), "{s}");
}

/// `--modal=-1e5:…` and `--modal -1e5:…` are the same (a value after a value-taking option is
/// its value even if it starts with '-'), for every method.
#[test]
fn analyze_c2d_accepts_negative_residues_in_both_forms() {
    for method in ["zoh", "matched", "tustin"] {
        let base = [
            "analyze",
            "c2d",
            "--fs",
            "2000",
            "--method",
            method,
            "--freqs",
            "10,100,300",
            "--json",
        ];
        let mut a: Vec<&str> = base.to_vec();
        a.push("--modal=-1e5:0.02:395,1500:0.015:112");
        let mut b: Vec<&str> = base.to_vec();
        b.extend(["--modal", "-1e5:0.02:395,1500:0.015:112"]);
        let (ja, jb) = (stdout_json(&nanoservo(&a)), stdout_json(&nanoservo(&b)));
        assert_eq!(ja, jb, "{method}");
        let n = f64s(&ja["freq_hz"]).len();
        assert_eq!(n, 3);
        assert_eq!(f64s(&ja["mag_db"]).len(), n);
        assert_eq!(f64s(&ja["phase_deg"]).len(), n);
    }
}

/// At 10 Hz (ω T = 0.031 rad) the ZOH equivalent is G(jω)·e^{-jωT/2} up to O((ωT)²) terms
/// and aliasing of modes at 112–467 Hz, both far below 0.1 dB / 0.1°: so the ZOH magnitude
/// agrees with the continuous one within 0.05 dB, and its phase lags by the half-sample
/// delay, 360°·10 Hz·T/2 = 0.9°, within 0.1°.
#[test]
fn zoh_response_agrees_with_continuous_at_10hz() {
    let modal = "1500:0.015:112,240000:0.025:387,-100000:0.05:425,150000:0.02:467";
    let j = stdout_json(&nanoservo(&[
        "analyze", "c2d", "--fs", "2000", "--method", "zoh", "--modal", modal, "--freqs", "10",
        "--json",
    ]));
    let g = diso_plant::presets::afc_diso::lower_piezo().response_hz(10.0);
    let mag_c = 20.0 * g.norm().log10();
    let ph_c = g.arg().to_degrees();
    let (mag, ph) = (f64s(&j["mag_db"])[0], f64s(&j["phase_deg"])[0]);
    assert!((mag - mag_c).abs() < 0.05, "{mag} vs {mag_c}");
    let half_sample_deg = 360.0 * 10.0 * 0.0005 / 2.0;
    assert!(
        (ph - (ph_c - half_sample_deg)).abs() < 0.1,
        "{ph} vs {ph_c}"
    );
}

/// Bad arguments: exit code 2, exactly one line on stderr, nothing that looks like a panic.
#[test]
fn bad_arguments_exit_2_with_one_line() {
    let cases: &[&[&str]] = &[
        &[],
        &["frobnicate"],
        &["design", "notch", "--fs", "2000"],
        &[
            "design",
            "notch",
            "--fs",
            "x",
            "--f0",
            "1",
            "--zeta-num",
            "0",
            "--zeta-den",
            "1",
        ],
        &[
            "design",
            "notch",
            "--fs",
            "2000",
            "--f0",
            "1200",
            "--zeta-num",
            "0.1",
            "--zeta-den",
            "0.5",
        ],
        &[
            "design",
            "notch",
            "--fs",
            "2000",
            "--f0",
            "100",
            "--zeta-num",
            "0",
            "--zeta-den",
            "0.5",
        ],
        &[
            "analyze", "c2d", "--fs", "2000", "--method", "foh", "--modal", "1:0.1:10", "--freqs",
            "1",
        ],
        &[
            "analyze", "c2d", "--fs", "2000", "--method", "zoh", "--modal", "1:0.1", "--freqs", "1",
        ],
        &[
            "analyze", "c2d", "--fs", "2000", "--method", "zoh", "--modal", "1:0:10", "--freqs",
            "1",
        ],
        &[
            "analyze",
            "c2d",
            "--fs",
            "2000",
            "--method",
            "matched",
            "--modal",
            "1:0.1:1500",
            "--freqs",
            "1",
        ],
        &[
            "analyze", "c2d", "--fs", "2000", "--method", "zoh", "--modal",
        ],
        &["reproduce"],
        &["reproduce", "nonexistent-paper"],
        &["reproduce", "all", "--frob"],
    ];
    for args in cases {
        let out = nanoservo(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("nanoservo: error: "), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(out.stdout.is_empty(), "{args:?}");
    }
}

#[test]
fn help_exits_0() {
    let out = nanoservo(&["--help"]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("reproduce"));
}

/// `reproduce all --json` is one object keyed by reproduction name; afc-diso carries the
/// six contract keys as numbers and the paper values apart.
#[test]
fn reproduce_all_json_has_afc_diso_contract_keys() {
    let j = stdout_json(&nanoservo(&["reproduce", "all", "--json"]));
    let a = &j["afc-diso"];
    for k in crate::common::CONTRACT_KEYS {
        assert!(a[k].is_number(), "{k}: {a}");
    }
    assert!(a["paper"].is_object());
    assert_eq!(a["notches"].as_array().map(Vec::len), Some(8));
    // `reproduce afc-diso --json` prints the same object directly
    let single = stdout_json(&nanoservo(&["reproduce", "afc-diso", "--json"]));
    assert_eq!(&single, a);
}

#[test]
fn reproduce_all_table_names_paper_and_ours() {
    let out = nanoservo(&["reproduce", "all"]);
    assert!(out.status.success());
    // stderr is a pipe here: no progress bar, no escape code, nothing at all
    assert!(
        out.stderr.is_empty(),
        "{:?}",
        String::from_utf8_lossy(&out.stderr)
    );
    let s = String::from_utf8(out.stdout).unwrap();
    assert!(!s.contains('\x1b') && !s.contains('\r'));
    assert!(
        s.contains("gain margin") && s.contains("17.39") && s.contains("known paper typo"),
        "{s}"
    );
}

fn scenario(name: &str) -> String {
    format!("{}/../../scenarios/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// With stderr piped (not a terminal) the progress bars of `run` (simulation) and `sweep`
/// are completely silent: stderr is empty and no output holds an escape code or a carriage
/// return.
#[test]
fn no_progress_bar_when_stderr_is_not_a_terminal() {
    let f = scenario("piezo_two_mode.toml");
    let runs: [&[&str]; 3] = [
        &["run", &f],
        &["run", &f, "--json"],
        &[
            "sweep",
            &f,
            "--param",
            "actuator[0].afc.lambda",
            "--from",
            "0.1",
            "--to",
            "1",
            "--steps",
            "4",
            "--simulate",
            "--set",
            "duration_s=0.2",
        ],
    ];
    for args in runs {
        let out = nanoservo(args);
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(
            out.stderr.is_empty(),
            "{args:?}: {:?}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(!text.contains('\x1b') && !text.contains('\r'), "{args:?}");
    }
}

/// `run --set` and `export --set` apply the overrides before parsing (repeatable, in order;
/// both `--set P=V` and `--set=P=V`); the JSON shows the overridden values.
#[test]
fn set_overrides_values_for_run_and_export() {
    let f = scenario("piezo_two_mode.toml");
    let plain = stdout_json(&nanoservo(&["run", &f, "--json", "--set", "duration_s=0"]));
    assert!(plain["simulation"].is_null());
    let moved = stdout_json(&nanoservo(&[
        "run",
        &f,
        "--json",
        "--set",
        "duration_s=0",
        "--set=actuator[0].controller.num[0]=0.285",
    ]));
    // halving the loop gain adds 20 log10(2) = 6.02 dB of gain margin
    let gm = |j: &serde_json::Value| j["base_loop"]["gain_margin_db"].as_f64().unwrap();
    assert!(
        (gm(&moved) - gm(&plain) - 20.0 * 2f64.log10()).abs() < 0.05,
        "{} {}",
        gm(&moved),
        gm(&plain)
    );
    // later overrides win
    let twice = stdout_json(&nanoservo(&[
        "run",
        &f,
        "--json",
        "--set",
        "duration_s=0.1",
        "--set",
        "duration_s=0",
    ]));
    assert!(twice["simulation"].is_null());
    let ex = stdout_json(&nanoservo(&[
        "export",
        &f,
        "--format",
        "json",
        "--set",
        "actuator[0].afc.lambda=0.25",
    ]));
    // the exported channels carry λ cos θ, λ sin θ: |(λ cos θ, λ sin θ)| = λ = 0.25
    let channels = ex["actuators"][0]["afc"]["channels"].as_array().unwrap();
    assert!(!channels.is_empty());
    for ch in channels {
        let (c, s) = (
            ch["lambda_cos_theta"].as_f64().unwrap(),
            ch["lambda_sin_theta"].as_f64().unwrap(),
        );
        assert!((c.hypot(s) - 0.25).abs() < 1e-12, "{ch}");
    }
    let ex0 = stdout_json(&nanoservo(&["export", &f, "--format", "json"]));
    assert_ne!(ex, ex0);
    // a bad override is one line, exit 2
    let out = nanoservo(&[
        "export",
        &f,
        "--format",
        "json",
        "--set",
        "actuator[0].nokey.x=1",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(String::from_utf8_lossy(&out.stderr).lines().count(), 1);
}

/// `reproduce NAME --set PATH=VALUE` runs the reproduction on its paper file with the override:
/// halving the DCF paper's γ (`dual_stage.two_dof.gamma`) changes the computed J of every
/// Table 1 step while the paper column stays the paper's; the text says the setup was
/// overridden; `reproduce all --set` is a usage error (exit 2).
#[test]
fn reproduce_with_set_overrides_the_paper_file() {
    let json = |args: &[&str]| -> serde_json::Value {
        let o = nanoservo(args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let base = json(&["reproduce", "dcf", "--json"]);
    let changed = json(&[
        "reproduce",
        "dcf",
        "--set",
        "dual_stage.two_dof.gamma=0.25",
        "--json",
    ]);
    let steps = |v: &serde_json::Value| v["steps"].as_array().unwrap().clone();
    let (b, c) = (steps(&base), steps(&changed));
    assert_eq!(b.len(), c.len());
    for (rb, rc) in b.iter().zip(&c) {
        assert_ne!(rb["j"], rc["j"], "{rb} vs {rc}");
        assert_eq!(rb["paper_j"], rc["paper_j"]);
    }
    let o = nanoservo(&["reproduce", "dcf", "--set", "dual_stage.two_dof.gamma=0.25"]);
    assert!(
        String::from_utf8_lossy(&o.stdout).starts_with("NOTE: the paper's setup with overrides")
    );
    let o = nanoservo(&["reproduce", "all", "--set", "a=1"]);
    assert_eq!(o.status.code(), Some(2));
    // a typo in the path or a value of the wrong type: one located line, exit 2
    for bad in [
        "dual_stage.two_dof.gama=0.25",
        "dual_stage.two_dof.gamma=oops",
    ] {
        let o = nanoservo(&["reproduce", "dcf", "--set", bad]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{bad}: {err}");
        assert!(
            err.starts_with("nanoservo: error: scenarios/dcf.toml"),
            "{err}"
        );
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    }
}

/// On a terminal (a pseudo-terminal from util-linux `script`) `sweep` draws its progress bar on
/// stderr (`sweep [=>…] k/N`), and with `--json` it stays silent even there; stdout (sent to a
/// file) holds only the table / the JSON. Skips where `script` is not installed, except under
/// `CI` (then it fails).
#[test]
fn progress_bar_is_drawn_on_a_terminal_and_never_with_json() {
    if Command::new("script").arg("--version").output().is_err() {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI needs util-linux `script` for this test"
        );
        eprintln!("note: util-linux `script` not found; terminal test skipped");
        return;
    }
    let bin = env!("CARGO_BIN_EXE_nanoservo");
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/piezo_two_mode.toml");
    let dir = std::env::temp_dir().join(format!("nanoservo-pty-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let on_tty = |json: bool| -> (String, String) {
        let stdout = dir.join(if json { "out.json" } else { "out.txt" });
        let cmd = format!(
            "{bin} sweep {} --param 'actuator[0].afc.lambda' --from 0.5 --to 3 --steps 30{} > {}",
            file.display(),
            if json { " --json" } else { "" },
            stdout.display()
        );
        let o = Command::new("script")
            .args(["-qec", &cmd, "/dev/null"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        (
            String::from_utf8_lossy(&o.stdout).into_owned(),
            std::fs::read_to_string(stdout).unwrap(),
        )
    };
    let (terminal, table) = on_tty(false);
    assert!(
        terminal.contains("sweep [") && terminal.contains("/30"),
        "{terminal:?}"
    );
    assert!(
        !table.contains('\x1b') && table.contains("stability boundaries"),
        "{table}"
    );
    let (terminal, json) = on_tty(true);
    assert!(!terminal.contains("sweep ["), "{terminal:?}");
    serde_json::from_str::<serde_json::Value>(&json).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}

/// Issue 14 §3: a bad value given with `--set` is reported as the override itself, one line,
/// exit 2 — never at a line of the rewritten text (it was reported at a notch's line); the
/// same for a sweep's error rows (`--param`), and a mistake in the file itself stays at the
/// user's line whatever is overridden.
#[test]
fn bad_set_values_and_sweep_rows_name_the_override() {
    let f = scenario("afc_diso.toml");
    let out = nanoservo(&["run", &f, "--set", "actuator[0].plant.modes[0].zeta=-1"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        format!(
            "nanoservo: error: {f}: --set 'actuator[0].plant.modes[0].zeta=-1': plant: damping \
             ratio modes[0].zeta = -1 must be > 0"
        )
    );
    let out = nanoservo(&["run", &f, "--set", "actuator[0].afc.lambda=[1, \"x\"]"]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        format!(
            "nanoservo: error: {f}: --set 'actuator[0].afc.lambda=[1, \"x\"]': expected a number \
             (the same for every channel) or an array of numbers (one per harmonic)"
        )
    );
    let j = stdout_json(&nanoservo(&[
        "sweep",
        &f,
        "--param",
        "actuator[1].notch[0].zeta_den",
        "--from",
        "-0.5",
        "--to",
        "0.5",
        "--steps",
        "2",
        "--json",
        "--set",
        "duration_s=0",
    ]));
    assert_eq!(
        j["rows"][0]["error"].as_str(),
        Some(
            format!(
                "{f}: --param 'actuator[1].notch[0].zeta_den=-0.5': notch: damping ratio \
                 zeta_den = -0.5 must be > 0"
            )
            .as_str()
        )
    );
    assert!(j["rows"][1]["error"].is_null(), "{}", j["rows"][1]);
    // the file's own mistake, another value overridden: at the user's line of that value
    let src = std::fs::read_to_string(&f).unwrap();
    let (line, _) = src
        .lines()
        .enumerate()
        .find(|(_, l)| l.starts_with("zeta_den = 0.40"))
        .unwrap();
    let bad = std::env::temp_dir().join(format!("nanoservo-cli-{}-bad.toml", std::process::id()));
    std::fs::write(&bad, src.replacen("zeta_den = 0.40", "zeta_den = -0.40", 1)).unwrap();
    let b = bad.display().to_string();
    let out = nanoservo(&["run", &b, "--set", "duration_s=0"]);
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        format!(
            "nanoservo: error: {b}:{}:12: notch: damping ratio zeta_den = -0.4 must be > 0",
            line + 1
        )
    );
    let _ = std::fs::remove_file(&bad);
}

/// stderr as lines, the JSON on stdout, the exit code.
fn run_warned(args: &[&str]) -> (Vec<String>, serde_json::Value, Option<i32>) {
    let out = nanoservo(args);
    let err = String::from_utf8_lossy(&out.stderr)
        .lines()
        .map(str::to_string)
        .collect();
    let json = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    (err, json, out.status.code())
}

/// Issue 14 §3: warnings are `nanoservo: warning: …` lines on stderr and the same text in
/// the JSON's `warnings` array — an output beyond its stroke, a controller pole outside the
/// unit circle, two banks on one harmonic (the closed-loop pole at exactly 1: the file is
/// then "marginal" at one of those harmonics, exit 0), `analyze c2d --freqs` above Nyquist;
/// `run` exits with 3 when the loop that runs is unstable, the report printed all the same.
#[test]
fn warnings_on_stderr_and_in_json_and_exit_3_when_unstable() {
    let f = scenario("piezo_two_mode.toml");
    let expect = |args: &[&str], warnings: &[&str], code: i32| -> serde_json::Value {
        let (err, json, c) = run_warned(args);
        let lines: Vec<String> = warnings
            .iter()
            .map(|w| format!("nanoservo: warning: {w}"))
            .collect();
        assert_eq!(err, lines, "{args:?}");
        assert_eq!(json["warnings"], serde_json::json!(warnings), "{args:?}");
        assert_eq!(c, Some(code), "{args:?}");
        json
    };
    // the file as written: no warning, exit 0
    expect(&["run", &f, "--json", "--set", "duration_s=0"], &[], 0);
    // stroke 0.5 µm for a ±5 µm response
    let j = expect(
        &[
            "run",
            &f,
            "--json",
            "--set",
            "duration_s=0.2",
            "--set",
            "actuator[0].stroke=0.5",
        ],
        &["actuator `piezo`: simulated output reaches |y| = 5.077955, beyond ±stroke/2 of its stroke 0.5"],
        0,
    );
    assert_eq!(j["simulation"]["actuators"][0]["within_stroke"], false);
    // the stroke is the full travel: |y| = 5.08 is beyond a 10 µm stroke's ±5, within 10.2's
    let run = |stroke: &str| {
        let set = format!("actuator[0].stroke={stroke}");
        run_warned(&[
            "run",
            &f,
            "--json",
            "--set",
            "duration_s=0.2",
            "--set",
            &set,
        ])
        .1
    };
    assert_eq!(
        run("10.0")["simulation"]["actuators"][0]["within_stroke"],
        false
    );
    assert_eq!(
        run("10.2")["simulation"]["actuators"][0]["within_stroke"],
        true
    );
    // an integrator moved to z = 1.01: the controller alone is unstable, and so is the loop
    let j = expect(
        &[
            "run",
            &f,
            "--json",
            "--set",
            "duration_s=0",
            "--set",
            "actuator[0].controller.den=[1.0, -1.01]",
        ],
        &[
            "controller of `piezo` has a pole at |z| = 1.01 outside the unit circle (at 0 Hz): \
           the controller alone is unstable; the loop may still be stable, but it diverges if \
           the loop opens (saturation, a sensor fault)",
        ],
        3,
    );
    assert_eq!(j["afc_loop"]["stability"], "unstable");
    // 35 times the loop gain: unstable, exit 3, no warning (the controller is stable)
    let j = expect(
        &[
            "run",
            &f,
            "--json",
            "--set",
            "duration_s=0",
            "--set",
            "actuator[0].controller.num=[20.0]",
        ],
        &[],
        3,
    );
    assert_eq!(j["afc_loop"]["stability"], "unstable");
    // the AFC-DISO file with both schemes' banks: every harmonic twice
    let a = scenario("afc_diso.toml");
    let j = expect(
        &[
            "run",
            &a,
            "--json",
            "--set",
            "duration_s=0",
            "--set",
            "afc_scheme=all",
        ],
        &[
            "AFC banks `shared` and `lower` both learn 10, 30, 50, 70, 90, 210 Hz: two \
             integrators on one harmonic give the closed loop a pole at z = 1 (marginal; how \
             the correction splits between them is undetermined); keep each harmonic in one bank",
            "AFC banks `shared` and `upper` both learn 110, 130, 150, 170, 190 Hz: two \
             integrators on one harmonic give the closed loop a pole at z = 1 (marginal; how \
             the correction splits between them is undetermined); keep each harmonic in one bank",
        ],
        0,
    );
    assert_eq!(j["afc_loop"]["stability"], "marginal");
    assert!(
        (j["afc_loop"]["closed_loop_max_pole_magnitude"]
            .as_f64()
            .unwrap()
            - 1.0)
            .abs()
            < 1e-6
    );
    // analyze c2d: 1500 Hz at fs = 2000 Hz is the response at 500 Hz; Nyquist itself is fine
    let j = expect(
        &[
            "analyze",
            "c2d",
            "--fs",
            "2000",
            "--method",
            "zoh",
            "--modal",
            "1000:0.05:100",
            "--freqs",
            "500,1000,1500",
            "--json",
        ],
        &[
            "--freqs 1500 Hz is above the Nyquist frequency 1000 Hz: a sampled system's response \
           is periodic in f, this is its response at the alias 500 Hz",
        ],
        0,
    );
    let mag = f64s(&j["mag_db"]);
    assert!((mag[2] - mag[0]).abs() < 1e-9, "{mag:?}");
}

/// Issue 14 §2: one biquad shape in every JSON: `export --format json` writes a section as
/// `{"b": [b0, b1, b2], "a": [1, a1, a2]}`, exactly `design notch --json` of the same notch
/// (Table 3a row 1 of the AFC-DISO file), and reads that shape back (export_roundtrip).
#[test]
fn export_json_biquads_have_the_design_notch_shape() {
    let ex = stdout_json(&nanoservo(&[
        "export",
        &scenario("afc_diso.toml"),
        "--format",
        "json",
    ]));
    let n = stdout_json(&nanoservo(&[
        "design",
        "notch",
        "--fs",
        "2000",
        "--f0",
        "112",
        "--zeta-num",
        "0.02",
        "--zeta-den",
        "0.40",
        "--json",
    ]));
    let first = &ex["actuators"][0]["notches"][0];
    assert_eq!(f64s(&first["a"]).len(), 3);
    assert_eq!(f64s(&first["a"])[0], 1.0);
    assert_eq!(first, &n);
}

/// Issue 14 §2: `--json` prints JSON on every command that takes it — `reproduce list` too
/// (`[{name, reproduces, file}]`) — and `export`, whose output is chosen by `--format`,
/// refuses it (exit 2, one line).
#[test]
fn json_on_every_command_or_a_usage_error() {
    let list = stdout_json(&nanoservo(&["reproduce", "list", "--json"]));
    let names: Vec<&str> = list
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["name"].as_str().unwrap())
        .collect();
    assert!(names.contains(&"afc-diso") && names.len() >= 4, "{names:?}");
    for r in list.as_array().unwrap() {
        assert!(
            r["reproduces"].is_string() && r["file"].as_str().unwrap().starts_with("scenarios/")
        );
    }
    let out = nanoservo(&[
        "export",
        &scenario("afc_diso.toml"),
        "--format",
        "json",
        "--json",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(out.stdout.is_empty());
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim_end(),
        "nanoservo: error: --json does not apply to `export` (choose the output with --format \
         c|rust|json)"
    );
}
