#!/usr/bin/env python3
"""The README's Cortex-M4F tables, generated from one `run.sh` run.

Reads the counting run's output (``target/run.txt``: ``instr_per_tick``,
``instr_per_sample_block64``, ``ram_bytes``, ``size_of`` lines), the cycle estimate
(``target/cycles.txt``: ``cycles_per_tick`` / ``cycles_per_sample_block64`` lines of
``cycles.py``) and the image sizes (``target/sizes.txt``: ``image_text_bytes`` lines), and
writes the Markdown tables between ``<!-- perf:m4f:begin -->`` and ``<!-- perf:m4f:end -->`` of
the README:

    perf_tables.py --write README.md   # regenerate
    perf_tables.py --check README.md   # exit 1 (and print the difference) if stale

The budgets are the lean run-time issue's (issue 13); "met" / "missed" is computed here, never
typed by hand. Budgets are reported, not asserted: ``--check`` fails only when the README does
not show what this run measured.
"""

import argparse
import difflib
import os
import sys

BEGIN, END = "<!-- perf:m4f:begin -->", "<!-- perf:m4f:end -->"

# (line name, what it is, budget or None)
TICKS = [
    ("biquad", "one biquad, `Biquad::process` (checked, one notch section)", 14),
    ("biquad_section", "one DF2T section without a check of its own (`Biquad::process_unchecked`)", None),
    ("notch_cascade", "4-section notch cascade, `SosCascade::process` (checked once)", 60),
    ("c_m", "`C_mup` (eq. (6), 2 sections, checked)", None),
    ("afc_channel", "one AFC channel (Table 5, channel 1)", None),
    ("afc_bank11", "AFC bank, 11 channels (Table 5)", None),
    ("afc_diso_tick", "**AFC-DISO controller, previous scheme** (Table 5, whole `MisoController`)", 600),
    ("afc_diso_proposed_tick", "**AFC-DISO controller, proposed scheme** (Table 6, 6 + 5 channels)", 600),
    ("c_module_afc_diso_tick", "`scenarios/afc_diso.toml` (proposed scheme) as the `export --format c-module` C module (arm-none-eabi-gcc, `-ffp-contract=off`)", None),
    ("fir60", "60-tap FIR, `Fir::process`", 150),
    ("hysteresis_compensator", "hysteresis compensator (eqs. (14)/(17), RK3)", None),
    ("rls3", "RLS update, 3 parameters", None),
    ("hysteresis_regressor", "regressor filters (eqs. (18)–(20))", None),
    ("hysteresis_tick", "**hysteresis tick** (compensator + regressor filters + RLS, propose every 50th)", 400),
    ("hysteresis_tick_with_propose", "hysteresis tick proposing every tick (its worst tick)", None),
    ("ptos", "PTOS law (DCF paper)", None),
    ("dcf_tick", "**DCF 2-DOF tick** (`DsaController`, 12 states)", 800),
    ("miic_tick", "**MIIC tick**, both axes (playback, FIR decouplers, feedback)", 600),
    ("zoh_plant_upper", "ZOH plant, 5 modes (simulation side, not a controller)", None),
]
PEERS = [
    ("cmsis_biquad", "CMSIS-DSP `arm_biquad_cascade_df2T_f32`, 1 stage, one call per sample"),
    ("cmsis_biquad_cascade4", "CMSIS-DSP, 4 stages, one call per sample"),
    ("idsp_biquad", "idsp 0.23 `Biquad::process`, 1 section"),
    ("idsp_cascade4", "idsp 0.23, 4 sections"),
]
# (line name, paper's controller, tick rate in Hz)
RATES = [
    ("afc_diso_tick", "AFC-DISO, previous scheme (Table 5)", 2000),
    ("afc_diso_proposed_tick", "AFC-DISO, proposed scheme (Table 6)", 2000),
    ("hysteresis_tick", "hysteresis (compensator + regressor filters + RLS)", 50000),
    ("dcf_tick", "DCF 2-DOF", 5000),
    ("miic_tick", "MIIC, both axes", 10000),
]
CLOCK_HZ = 168_000_000

BLOCKS = [
    ("biquad", "one biquad, `Biquad::process_block`", "cmsis_biquad", 8.0),
    ("notch_cascade", "4-section cascade, `SosCascade::process_block`", "cmsis_biquad_cascade4", 31.2),
]


def parse(paths):
    """{(kind, name): (value, rest)} from ``kind name value [rest]`` lines."""
    out = {}
    for p in paths:
        with open(p) as f:
            for line in f:
                w = line.split()
                if len(w) >= 3 and w[0] in (
                    "instr_per_tick", "instr_per_sample_block64", "cycles_per_tick",
                    "cycles_per_sample_block64", "ram_bytes", "size_of", "image_text_bytes",
                ):
                    out[(w[0], w[1])] = (w[2], w[3:])
    return out


def need(d, kind, name):
    if (kind, name) not in d:
        sys.exit(f"perf_tables: no `{kind} {name}` line in the run's output")
    return d[(kind, name)]


def fmt_int(s):
    v = float(s)
    return f"{int(v):,}".replace(",", " ") if v == int(v) else s


def cycles(d, kind, name):
    v, rest = need(d, kind, name)
    extra = {k: x for k, x in (r.split("=", 1) for r in rest if "=" in r)}
    return v, extra.get("vdiv", "0"), extra.get("loads", "?")


def verdict(value, budget):
    if budget is None:
        return "", ""
    return f"≤ {fmt_int(str(budget))}", "met" if float(value) <= budget else "**missed**"


def tables(d):
    rows = ["| `instr_per_tick` line | block | instructions | cycles (estimate) | vdiv | loads | budget | |",
            "|---|---|---|---|---|---|---|---|"]
    for name, what, budget in TICKS:
        v, _ = need(d, "instr_per_tick", name)
        c, vdiv, loads = cycles(d, "cycles_per_tick", name)
        b, ok = verdict(v, budget)
        rows.append(f"| `{name}` | {what} | {fmt_int(v)} | {c} | {vdiv} | {loads} | {b} | {ok} |")
    rows += ["", "Peers in the same run, same coefficients (the notch cascade's), same harness:", "",
             "| `instr_per_tick` line | peer | instructions | cycles (estimate) | ours, same block |",
             "|---|---|---|---|---|"]
    ours = {"cmsis_biquad": "biquad", "idsp_biquad": "biquad",
            "cmsis_biquad_cascade4": "notch_cascade", "idsp_cascade4": "notch_cascade"}
    for name, what in PEERS:
        v, _ = need(d, "instr_per_tick", name)
        c, _, _ = cycles(d, "cycles_per_tick", name)
        o = ours[name]
        ov, _ = need(d, "instr_per_tick", o)
        oc, _, _ = cycles(d, "cycles_per_tick", o)
        rows.append(f"| `{name}` | {what} | {fmt_int(v)} | {c} | {fmt_int(ov)} instr., {oc} cycles (`{o}`, checked) |")
    rows += ["", "Per sample in blocks of 64 (`process_block`, the DMA-buffer case):", "",
             "| `instr_per_sample_block64` line | ours | cycles | CMSIS-DSP | cycles | budget (≤ CMSIS) | |",
             "|---|---|---|---|---|---|---|"]
    for name, what, peer, budget in BLOCKS:
        v, _ = need(d, "instr_per_sample_block64", name)
        c, _, _ = cycles(d, "cycles_per_sample_block64", name)
        pv, _ = need(d, "instr_per_sample_block64", peer)
        pc, _, _ = cycles(d, "cycles_per_sample_block64", peer)
        b, ok = verdict(v, budget)
        rows.append(f"| `{name}`: {what} | {v} | {c} | {pv} | {pc} | {b} | {ok} |")
    rows += ["", f"Share of the tick period of a {CLOCK_HZ // 1_000_000} MHz Cortex-M4F (cycles from the estimate above):", "",
             "| paper's controller | rate | cycles per period | instructions | cycles (estimate) | share |",
             "|---|---|---|---|---|---|"]
    for name, what, rate in RATES:
        v, _ = need(d, "instr_per_tick", name)
        c, _, _ = cycles(d, "cycles_per_tick", name)
        period = CLOCK_HZ // rate
        rows.append(f"| {what} | {rate // 1000} kHz | {fmt_int(str(period))} | {fmt_int(v)} | {c} "
                    f"| {100.0 * float(c) / period:.1f} % |")
    ram, _ = need(d, "ram_bytes", "afc_diso_controller")
    ctl, _ = need(d, "size_of", "Ctl")
    st, _ = need(d, "size_of", "CtlState")
    text, _ = need(d, "image_text_bytes", "control")
    main, _ = need(d, "image_text_bytes", "main")
    rows += ["", "| memory | bytes | budget | |", "|---|---|---|---|"]
    b, ok = verdict(ram, 1024)
    rows.append(f"| `ram_bytes afc_diso_controller` (previous scheme, `f32`: {ctl} B coefficients + {st} B state) | {fmt_int(ram)} | {b} | {ok} |")
    b, ok = verdict(text, 48 * 1024)
    rows.append(f"| `image_text_bytes control` (control-only image: the AFC-DISO loop in its SysTick tick) | {fmt_int(text)} | {b} | {ok} |")
    rows.append(f"| `image_text_bytes main` (the benchmark image: every block, peers, harness, float printing) | {fmt_int(main)} | — | |")
    sizes = [k[1] for k in d if k[0] == "size_of"]
    rows += ["", "`size_of` (bytes, `f32`): " + ", ".join(
        f"`{n}` {need(d, 'size_of', n)[0]}" for n in sizes) + "."]
    return "\n".join(rows) + "\n"


def splice(text, body):
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < i:
        sys.exit(f"perf_tables: markers {BEGIN} … {END} not found")
    return text[: i + len(BEGIN)] + "\n" + body + text[j:]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    g = ap.add_mutually_exclusive_group(required=True)
    g.add_argument("--write", metavar="README")
    g.add_argument("--check", metavar="README")
    ap.add_argument("outputs", nargs="+", help="run.txt, cycles.txt, sizes.txt")
    args = ap.parse_args()
    body = tables(parse(args.outputs))
    path = args.write or args.check
    with open(path) as f:
        old = f.read()
    new = splice(old, body)
    if args.write:
        if new != old:
            tmp = path + ".tmp"
            with open(tmp, "w") as f:
                f.write(new)
            os.replace(tmp, path)
        print(f"perf_tables: {path} written")
    elif new != old:
        sys.stdout.writelines(difflib.unified_diff(
            old.splitlines(True), new.splitlines(True), path, "this run"))
        sys.exit(f"perf_tables: {path} does not show this run's figures: "
                 "run `firmware/cortex-m4/run.sh --write-readme`")
    else:
        print(f"perf_tables: {path} shows this run's figures")


if __name__ == "__main__":
    main()
