//! `nanoservo export --format c-module`: the generated C module, compiled with the host's gcc
//! (`-ffp-contract=off`), replays the errors `e` of a `nanoservo run --float f32` simulation
//! and must give the simulated commands `u_<actuator>` exactly (the same `f32` values; a
//! signed zero is the one difference allowed, see `compare`), plain and with CMSIS-DSP's
//! DF2T cascade (compiled from its C sources), for every scenario file the module supports
//! and for generated stages with 1, 2 and 3 actuators, saturation active and inactive.
//!
//! The tests need `gcc` (and `g++`, `arm-none-eabi-gcc` for the compile-flag test; `python3
//! -m pip` or a cached `cmsisdsp` sdist for CMSIS-DSP). Without them a test says so on stderr
//! and passes, unless the `CI` environment variable is set: then it fails.

use sim_harness::export::c_module::{self, CModule};
use sim_harness::run::{self, FloatType, RunOutput};
use sim_harness::scenario_file as sf;
use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "../../../../firmware/cortex-m4/host/cmsis_sources.rs"]
mod cmsis_sources;

const WARNINGS: &[&str] = &[
    "-Wall",
    "-Wextra",
    "-pedantic",
    "-Werror",
    "-Wconversion",
    "-Wdouble-promotion",
    "-Wshadow",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("c_module")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `true` if `tool --version` runs; otherwise a note (a failure under `CI`).
fn have(tool: &str) -> bool {
    let ok = Command::new(tool)
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("CI").is_none(),
            "{tool} is missing: the c-module tests cannot run (CI is set, so this fails)"
        );
        eprintln!("{tool} not found: c-module test skipped");
    }
    ok
}

fn run_ok(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed:\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The scenario files under `scenarios/` and `tests/data/c_module/`, sorted.
fn toml_files(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

fn generated_stages() -> Vec<PathBuf> {
    toml_files(&Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/c_module"))
}

/// The scenario files c-module supports (the others are checked to be refused in
/// `scenario_files_replay_bit_identical`).
fn supported(path: &Path) -> bool {
    let (s, _) = sf::parse_file(path).unwrap();
    c_module::check_supported(&s, "f").is_ok()
}

/// `nanoservo run FILE --float f32` as a library call: the design and the trace.
fn simulate_f32(path: &Path) -> RunOutput {
    let (s, src) = sf::parse_file(path).unwrap();
    run::run_scenario(&s, &path.display().to_string(), &src, FloatType::F32).unwrap()
}

fn module(out: &RunOutput, prefix: &str, cmsis: bool) -> CModule {
    c_module::render(&out.design, &out.report.name, "FILE.toml", prefix, cmsis).unwrap()
}

fn write_module(dir: &Path, prefix: &str, m: &CModule) {
    std::fs::write(dir.join(format!("{prefix}.h")), &m.header).unwrap();
    std::fs::write(dir.join(format!("{prefix}.c")), &m.source).unwrap();
}

/// A driver reading `e` as hex `f32` bits, one per line, printing each tick's commands as
/// hex bits, for the modules `prefixes` (ticked one after the other on the same `e`).
fn driver(prefixes: &[&str]) -> String {
    let mut s = String::from("#include <stdio.h>\n#include <string.h>\n#include <stdint.h>\n");
    for p in prefixes {
        s += &format!("#include \"{p}.h\"\n");
    }
    s += "static void print_bits(const float *u, int n)\n{\n    int i;\n    \
          for (i = 0; i < n; ++i) {\n        uint32_t b;\n        memcpy(&b, &u[i], sizeof b);\n        \
          printf(\" %08lx\", (unsigned long)b);\n    }\n}\n";
    s += "int main(void)\n{\n    unsigned long bits;\n";
    for p in prefixes {
        s += &format!("    static {p}_state s_{p};\n");
    }
    for p in prefixes {
        s += &format!("    {p}_init(&s_{p});\n");
    }
    s += "    while (scanf(\"%lx\", &bits) == 1) {\n        uint32_t b = (uint32_t)bits;\n        \
          float e;\n        memcpy(&e, &b, sizeof e);\n";
    for p in prefixes {
        let pu = p.to_ascii_uppercase();
        s += &format!(
            "        {{\n            float u[{pu}_ACTUATORS];\n            {p}_tick(&s_{p}, e, u);\n            \
             print_bits(u, {pu}_ACTUATORS);\n        }}\n"
        );
    }
    s += "        printf(\"\\n\");\n    }\n    return 0;\n}\n";
    s
}

/// The CMSIS-DSP sources (`cmsisdsp` sdist of PyPI, fetched as the firmware's build script
/// does, [`cmsis_sources::unpacked`]), cached under `target/cmsis-dsp` (seeded from the
/// firmware's copy if it has one); `None` (with a note) if they cannot be had, a failure when
/// `CI` is set.
fn cmsis_sources() -> Option<PathBuf> {
    let seed = root().join(format!(
        "firmware/cortex-m4/target/cmsis-dsp/cmsisdsp-{}.tar.gz",
        cmsis_sources::VERSION
    ));
    match cmsis_sources::unpacked(&root().join("target/cmsis-dsp"), Some(&seed)) {
        Ok(tree) => Some(tree),
        Err(e) => {
            assert!(std::env::var_os("CI").is_none(), "{e} (CI is set)");
            eprintln!("{e}: CMSIS test skipped");
            None
        }
    }
}

/// Compiler flags that make the CMSIS-DSP headers usable without CMSIS-Core (as the
/// firmware's build does).
fn cmsis_includes(tree: &Path) -> Vec<String> {
    vec![
        "-D__GNUC_PYTHON__".into(),
        format!("-isystem{}", tree.join("Include").display()),
        format!("-isystem{}", tree.join("PrivateInclude").display()),
    ]
}

/// Compiles the modules `prefixes` in `dir` (strict warnings, `-ffp-contract=off`) with a
/// driver into `dir/driver`; CMSIS-DSP's DF2T sources with them if `cmsis` is given.
fn build(dir: &Path, prefixes: &[&str], cmsis: Option<&Path>) -> PathBuf {
    std::fs::write(dir.join("driver.c"), driver(prefixes)).unwrap();
    let mut objects = Vec::new();
    let inc = cmsis.map(cmsis_includes).unwrap_or_default();
    for p in prefixes {
        let o = dir.join(format!("{p}.o"));
        run_ok(
            Command::new("gcc")
                .args(["-std=c99", "-O2", "-ffp-contract=off", "-c"])
                .args(WARNINGS)
                .args(&inc)
                .arg(dir.join(format!("{p}.c")))
                .arg("-o")
                .arg(&o),
        );
        objects.push(o);
    }
    if let Some(tree) = cmsis {
        for f in [
            "arm_biquad_cascade_df2T_f32.c",
            "arm_biquad_cascade_df2T_init_f32.c",
        ] {
            let o = dir.join(f.replace(".c", ".o"));
            run_ok(
                Command::new("gcc")
                    .args(["-O2", "-ffp-contract=off", "-DARM_MATH_LOOPUNROLL", "-c"])
                    .args(&inc)
                    .arg(tree.join("Source/FilteringFunctions").join(f))
                    .arg("-o")
                    .arg(&o),
            );
            objects.push(o);
        }
    }
    let exe = dir.join("driver");
    run_ok(
        Command::new("gcc")
            .args(["-std=c99", "-O2", "-Wall"])
            .args(&inc)
            .arg("-I")
            .arg(dir)
            .arg(dir.join("driver.c"))
            .args(&objects)
            .arg("-o")
            .arg(&exe),
    );
    exe
}

/// Runs the driver on `e`; each tick's commands (all modules', in order).
fn replay(exe: &Path, e: &[f32]) -> Vec<Vec<f32>> {
    let input = exe.with_extension("in");
    let text: String = e.iter().map(|v| format!("{:08x}\n", v.to_bits())).collect();
    std::fs::write(&input, text).unwrap();
    let out = run_ok(Command::new(exe).stdin(std::fs::File::open(&input).unwrap()));
    out.lines()
        .map(|l| {
            l.split_whitespace()
                .map(|h| f32::from_bits(u32::from_str_radix(h, 16).unwrap()))
                .collect()
        })
        .collect()
}

/// Compares the C commands with the Rust ones (`rust[actuator][tick]`): every value equal
/// (`==`: `+0` and `−0` are equal; the Rust cascades' unused identity sections may turn a
/// `−0` into `+0`, which changes no other value). Prints the counts and the largest
/// deviation relative to the command range; returns the number of bit-exact values.
fn compare(case: &str, rust: &[Vec<f32>], c: &[Vec<f32>]) -> usize {
    let ticks = rust.first().map_or(0, Vec::len);
    assert_eq!(c.len(), ticks, "{case}: ticks replayed");
    let (mut equal, mut bits, mut max_dev, mut range) = (0usize, 0usize, 0.0f64, 0.0f64);
    let mut first_bad = None;
    for (i, r) in rust.iter().enumerate() {
        let (lo, hi) = r.iter().fold((f64::MAX, f64::MIN), |(lo, hi), &v| {
            (lo.min(f64::from(v)), hi.max(f64::from(v)))
        });
        range = range.max(hi - lo);
        for (k, &rv) in r.iter().enumerate() {
            let cv = c[k][i];
            if cv == rv || (cv.is_nan() && rv.is_nan()) {
                equal += 1;
            } else if first_bad.is_none() {
                first_bad = Some((i, k, rv, cv));
            }
            bits += usize::from(cv.to_bits() == rv.to_bits());
            max_dev = max_dev.max((f64::from(cv) - f64::from(rv)).abs());
        }
    }
    let n = ticks * rust.len();
    eprintln!(
        "{case}: {ticks} ticks x {} actuators: {equal}/{n} commands equal, {bits}/{n} bit-identical, max |C - Rust| = {max_dev:e} ({:e} of the command range {range:e})",
        rust.len(),
        if range > 0.0 { max_dev / range } else { 0.0 }
    );
    assert_eq!(
        equal, n,
        "{case}: first difference (actuator, tick, Rust, C) = {first_bad:?}; max deviation {max_dev:e} of range {range:e}"
    );
    bits
}

/// `u[actuator][tick]` and `e[tick]` of a trace, as the `f32` values the controller used.
fn trace_f32(out: &RunOutput) -> (Vec<f32>, Vec<Vec<f32>>) {
    let tr = out.trace.as_ref().expect("a simulated scenario");
    let e = tr.e[0].iter().map(|&v| v as f32).collect();
    let u =
        tr.u.iter()
            .map(|u| u.iter().map(|&v| v as f32).collect())
            .collect();
    (e, u)
}

/// The module of `out`'s design replays its trace exactly (plain C, or CMSIS with `tree`).
fn replay_matches(case: &str, out: &RunOutput, tree: Option<&Path>) {
    let prefix = "ctl";
    let case = format!("{case}{}", if tree.is_some() { " (cmsis)" } else { "" });
    let dir = tmp(&case.replace(' ', "-").replace(['(', ')'], ""));
    write_module(&dir, prefix, &module(out, prefix, tree.is_some()));
    let exe = build(&dir, &[prefix], tree);
    let (e, u) = trace_f32(out);
    compare(&case, &u, &replay(&exe, &e));
}

fn nanoservo(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_nanoservo"))
        .args(args)
        .output()
        .unwrap()
}

/// `trace.csv`'s `e` column and `u_<name>` columns (`f32` values printed as `f64`).
fn read_trace(path: &Path, names: &[String]) -> (Vec<f32>, Vec<Vec<f32>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    let ie = col("e");
    let iu: Vec<usize> = names.iter().map(|n| col(&format!("u_{n}"))).collect();
    let (mut e, mut u) = (Vec::new(), vec![Vec::new(); names.len()]);
    for l in lines {
        let f: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        e.push(f[ie] as f32);
        for (j, &i) in iu.iter().enumerate() {
            u[j].push(f[i] as f32);
        }
    }
    (e, u)
}

/// `nanoservo export FILE --format c-module` and `nanoservo run FILE --float f32 --out` with
/// the overrides `sets`, then the module replays `trace.csv`'s `e` and must give its `u_*`.
fn cli_replay(case: &str, path: &Path, sets: &[&str]) {
    let dir = tmp(&format!("file-{case}"));
    let p = path.to_str().unwrap();
    let set_args: Vec<&str> = sets.iter().flat_map(|s| ["--set", *s]).collect();
    let d = dir.to_str().unwrap();
    let mut export = vec![
        "export", p, "--format", "c-module", "--prefix", "ctl", "--out", d,
    ];
    export.extend(&set_args);
    let o = nanoservo(&export);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let run_dir = dir.join("run");
    let mut run = vec![
        "run",
        p,
        "--float",
        "f32",
        "--out",
        run_dir.to_str().unwrap(),
    ];
    run.extend(&set_args);
    let r = nanoservo(&run);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let (s, _) = sf::parse_file(path).unwrap();
    let names: Vec<String> = s
        .actuator
        .unwrap()
        .into_inner()
        .into_iter()
        .map(|a| a.name)
        .collect();
    let (e, u) = read_trace(&run_dir.join("trace.csv"), &names);
    let exe = build(&dir, &["ctl"], None);
    compare(case, &u, &replay(&exe, &e));
}

/// Every file under `scenarios/`: the ones c-module supports are exported and run through
/// the command line and their `trace.csv` replayed (the AFC-DISO file also in its previous
/// scheme, the shared 11-channel bank at the controller inputs: `--set afc_scheme=shared`);
/// the others are refused with a message naming what is supported.
#[test]
fn scenario_files_replay_bit_identical() {
    if !have("gcc") {
        return;
    }
    let mut replayed = 0;
    for path in toml_files(&root().join("scenarios")) {
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        if !supported(&path) {
            let dir = tmp(&format!("file-{stem}"));
            let export = nanoservo(&[
                "export",
                path.to_str().unwrap(),
                "--format",
                "c-module",
                "--prefix",
                "ctl",
                "--out",
                dir.to_str().unwrap(),
            ]);
            let err = String::from_utf8_lossy(&export.stderr);
            assert_eq!(export.status.code(), Some(2), "{stem}: {err}");
            assert!(
                err.contains("c-module exports the [[actuator]] stage") && err.lines().count() == 1,
                "{stem}: {err}"
            );
            continue;
        }
        cli_replay(&stem, &path, &[]);
        replayed += 1;
    }
    // afc_diso.toml and piezo_two_mode.toml
    assert!(replayed >= 2, "{replayed} scenario files replayed");
    let afc_diso = root().join("scenarios/afc_diso.toml");
    cli_replay(
        "afc_diso-previous-scheme",
        &afc_diso,
        &["afc_scheme=shared"],
    );
}

/// Generated stages with 1, 2 and 3 actuators; saturation inactive (1), active (2, 3).
#[test]
fn generated_stages_replay_bit_identical() {
    if !have("gcc") {
        return;
    }
    let stages = generated_stages();
    assert_eq!(stages.len(), 3);
    for path in stages {
        let out = simulate_f32(&path);
        let sim = out.report.simulation.as_ref().unwrap();
        let saturated: Vec<f64> = sim.actuators.iter().map(|a| a.saturated_fraction).collect();
        let case = path.file_stem().unwrap().to_string_lossy().into_owned();
        // the case each file stands for
        match case.as_str() {
            "one_actuator" => assert!(saturated == [0.0]),
            "two_saturated" => assert!(saturated.iter().all(|&f| f > 0.05), "{saturated:?}"),
            "three_actuators" => assert!(saturated.len() == 3 && saturated[1] > 0.05),
            other => panic!("unexpected stage {other}"),
        }
        replay_matches(&case, &out, None);
    }
}

/// `--cmsis`: the same replays with the cascades run by CMSIS-DSP's own C code.
#[test]
fn cmsis_module_replays_bit_identical() {
    if !have("gcc") {
        return;
    }
    let Some(tree) = cmsis_sources() else {
        return;
    };
    let files = toml_files(&root().join("scenarios"))
        .into_iter()
        .filter(|p| supported(p))
        .chain(generated_stages());
    for path in files {
        let out = simulate_f32(&path);
        let case = path.file_stem().unwrap().to_string_lossy().into_owned();
        replay_matches(&case, &out, Some(&tree));
    }
}

/// The errors of `out`'s trace with NaN, ±inf, an overflowing burst and a deeply saturating
/// stretch put in: the C module (plain and CMSIS) against the Rust `f32` controller ticked
/// directly.
fn non_finite_case(case: &str, out: &RunOutput) {
    let (trace_e, _) = trace_f32(out);
    let mut e: Vec<f32> = trace_e[..6000].to_vec();
    e[100] = f32::NAN;
    e[200] = f32::INFINITY;
    e[250] = f32::NEG_INFINITY;
    for v in &mut e[300..305] {
        *v = 3e38; // the controllers' registers overflow: recovery
    }
    e[400] = -f32::MAX;
    for v in &mut e[2000..2600] {
        *v *= 40.0; // deep saturation: anti-windup and frozen banks
    }
    let ctl = c_module::f32_controller(&out.design).unwrap();
    let mut st = ctl.new_state();
    let n = ctl.chains().len();
    let mut rust = vec![Vec::new(); n];
    let mut recovered = 0;
    for &x in &e {
        let o = ctl.process(&mut st, x);
        for (r, &u) in rust.iter_mut().zip(&o.commands) {
            r.push(u);
        }
        // a recovery leaves every register at rest
        let rest = st
            .chain(0)
            .unwrap()
            .notch()
            .sections()
            .iter()
            .chain(st.chain(0).unwrap().controller().sections());
        recovered += usize::from(x.abs() > 1e37 && rest.clone().all(|s| s.registers() == [0.0; 2]));
    }
    assert!(
        recovered >= 1,
        "{case}: the burst made the Rust controller recover ({recovered} ticks)"
    );
    let tree = cmsis_sources();
    for cmsis in [None, tree.as_deref()] {
        let case = format!("{case}{}", if cmsis.is_some() { "-cmsis" } else { "" });
        let dir = tmp(&case);
        write_module(&dir, "ctl", &module(out, "ctl", cmsis.is_some()));
        let exe = build(&dir, &["ctl"], cmsis);
        compare(&case, &rust, &replay(&exe, &e));
    }
}

/// NaN, ±inf and overflowing errors (the non-finite policy and the overflow recovery), on the
/// AFC-DISO file and on the two-actuator stage with a limit that excludes 0 (a recovered
/// command is then the limit, and clipped).
#[test]
fn non_finite_errors_and_overflow_match_the_rust_controller() {
    if !have("gcc") {
        return;
    }
    non_finite_case(
        "non-finite-afc_diso",
        &simulate_f32(&root().join("scenarios/afc_diso.toml")),
    );
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/c_module/two_saturated.toml");
    let src = std::fs::read_to_string(&path)
        .unwrap()
        .replace("command_limit = [-0.8, 1.5]", "command_limit = [0.1, 1.5]");
    assert!(src.contains("[0.1, 1.5]"));
    let s = sf::parse(&src, "two_saturated_offset_limit", path.parent().unwrap()).unwrap();
    let out = run::run_scenario(&s, "two_saturated_offset_limit", &src, FloatType::F32).unwrap();
    non_finite_case("non-finite-offset-limit", &out);
}

/// Two modules with different prefixes link into one program and each gives its own
/// controller's commands.
#[test]
fn two_prefixes_link_into_one_program() {
    if !have("gcc") {
        return;
    }
    let a = simulate_f32(&root().join("scenarios/afc_diso.toml"));
    let b = simulate_f32(&root().join("scenarios/piezo_two_mode.toml"));
    let dir = tmp("two-prefixes");
    write_module(&dir, "afc_diso", &module(&a, "afc_diso", false));
    write_module(&dir, "piezo", &module(&b, "piezo", false));
    let exe = build(&dir, &["afc_diso", "piezo"], None);
    let (e, ua) = trace_f32(&a);
    let e = &e[..20_000];
    let both = replay(&exe, e);
    let split = |from: usize, to: usize| -> Vec<Vec<f32>> {
        both.iter().map(|t| t[from..to].to_vec()).collect()
    };
    let ua: Vec<Vec<f32>> = ua.iter().map(|u| u[..e.len()].to_vec()).collect();
    compare("two-prefixes afc_diso", &ua, &split(0, 2));
    // the piezo module on the same (foreign) errors, against its Rust f32 controller
    let ctl = c_module::f32_controller(&b.design).unwrap();
    let mut st = ctl.new_state();
    let up: Vec<f32> = e
        .iter()
        .map(|&x| ctl.process(&mut st, x).commands[0])
        .collect();
    compare("two-prefixes piezo", &[up], &split(2, 3));
}

/// Every supported module (plain and CMSIS) compiles warning-free as C99, as C++ and for the
/// Cortex-M4F; a bad prefix is a one-line usage error.
#[test]
fn compiles_warning_free_as_c_cpp_and_for_cortex_m4() {
    let bad = nanoservo(&[
        "export",
        "scenarios/afc_diso.toml",
        "--format",
        "c-module",
        "--prefix",
        "9lives",
        "--out",
        "x",
    ]);
    let err = String::from_utf8_lossy(&bad.stderr);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        err.contains("is not a C identifier") && err.lines().count() == 1,
        "{err}"
    );
    if !(have("gcc") && have("g++") && have("arm-none-eabi-gcc")) {
        return;
    }
    let tree = cmsis_sources();
    let files = toml_files(&root().join("scenarios"))
        .into_iter()
        .filter(|p| supported(p))
        .chain(generated_stages());
    for path in files {
        let (s, src) = sf::parse_file(&path).unwrap();
        let d = run::design(&s, "f", &src).unwrap();
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        for cmsis in [None, tree.as_deref()] {
            let m = c_module::render(&d, &s.name, "f", "ctl", cmsis.is_some()).unwrap();
            let dir = tmp(&format!(
                "flags-{stem}{}",
                if cmsis.is_some() { "-cmsis" } else { "" }
            ));
            write_module(&dir, "ctl", &m);
            let inc = cmsis.map(cmsis_includes).unwrap_or_default();
            let c = dir.join("ctl.c");
            let compile = |cc: &str, extra: &[&str]| {
                run_ok(
                    Command::new(cc)
                        .args(extra)
                        .args(WARNINGS)
                        .args(&inc)
                        .args(["-O2", "-ffp-contract=off", "-c"])
                        .arg(&c)
                        .arg("-o")
                        .arg(dir.join(format!("{cc}.o"))),
                );
            };
            compile("gcc", &["-std=c99"]);
            compile("g++", &["-x", "c++", "-std=c++11"]);
            compile(
                "arm-none-eabi-gcc",
                &[
                    "-std=c99",
                    "-mcpu=cortex-m4",
                    "-mthumb",
                    "-mfpu=fpv4-sp-d16",
                    "-mfloat-abi=hard",
                ],
            );
        }
    }
}

/// The flags: `export --help` lists the format, `--cmsis` and `--prefix`/`--out` are checked.
#[test]
fn command_line_flags_are_listed_and_checked() {
    let help = nanoservo(&["export", "--help"]);
    let text = String::from_utf8_lossy(&help.stdout);
    assert!(
        text.contains("--format c-module --prefix P --out DIR [--cmsis]"),
        "{text}"
    );
    let f = "scenarios/afc_diso.toml";
    for (args, msg) in [
        // `run` has no --cmsis: clap's one line, pointing at run's own help
        (
            &["run", f, "--cmsis"][..],
            "unexpected argument '--cmsis' (try 'nanoservo run --help')",
        ),
        (
            &["export", f, "--format", "c", "--cmsis"][..],
            "--cmsis only applies",
        ),
        (
            &["export", f, "--format", "c-module", "--out", "x"][..],
            "needs --prefix",
        ),
        (
            &["export", f, "--format", "c-module", "--prefix", "p"][..],
            "needs --out DIR",
        ),
        (
            &[
                "export", f, "--format", "c-module", "--prefix", "int", "--out", "x",
            ][..],
            "is a C/C++ keyword",
        ),
    ] {
        let o = nanoservo(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(msg) && err.lines().count() == 1,
            "{args:?}: {err}"
        );
    }
}
