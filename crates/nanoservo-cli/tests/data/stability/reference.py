#!/usr/bin/env python3
"""Independent reference for crates/nanoservo-cli/tests/it/stability_forms.rs (issue 14, item 1).

Usage:  python3 reference.py              # rewrite the stage files, print the reference values
        python3 reference.py --no-write   # print only
        python3 reference.py --write-only # rewrite the stage files only
Needs:  mpmath (pip install mpmath).  Python >= 3.11 (tomllib).

1. Writes the stage files `*.toml` of this folder: each stage's physics written in every plant
   form the schema has (`modal`, `tf`, `zpk`, `ss`; plus the mix of issue 14: a `tf` coarse and
   a `zpk` fine plant). The numbers are Python doubles (repr, exact round trip).
2. Reads each file back as text (tomllib) and computes, in 50-digit arithmetic (mpmath), what
   `nanoservo run` reports about stability, by its own algorithms and none of nanoservo's:
   - the plant **as written** (modal blocks `[[0, 1], [-w^2, -2 z w]]`, the controllable
     companion form of a `tf`, the polynomial expanded from a `zpk`, an `ss` as given), its ZOH
     by `mpmath.expm` of the augmented matrix;
   - the controller `num/den` in z^-1 with common roots (within 1e-9) cancelled, as the schema
     documents (`afc_core::Iir`), by `mpmath.polyroots`;
   - matched-z notches (`s = -z w ± j w sqrt(1 - z^2)` -> `e^{sT}`, DC gain 1);
   - AFC channels as their LTI equivalents, eq. (14) of the AFC-DISO paper,
     `lambda (cos t - cos(wT + t) z^-1) / (1 - 2 cos(wT) z^-1 + z^-2)`;
   - the loop `L = sum_i P_i N_i (C_i (1 + F_s) + F_i)` (shared bank at the controller inputs,
     an actuator's bank before its notches) assembled once per block, closed by unity
     negative feedback, and its eigenvalues by `mpmath.eig`;
   - the largest pole |z|, its frequency |arg z| fs / 2pi, and the verdict with the 1e-6 band
     (unstable: |z| > 1 + 1e-6; marginal: none beyond that but one >= 1 - 1e-6; else stable);
   - for the gain sweeps, the plant gain at which the largest pole reaches |z| = 1, by
     bisection on the 50-digit eigenvalues.
"""

import math
import pathlib
import sys
import tomllib

import mpmath as mp

mp.mp.dps = 50
HERE = pathlib.Path(__file__).resolve().parent
ROOT = HERE.parents[4]
TAU = 2 * math.pi
BAND = mp.mpf("1e-6")

# ----------------------------------------------------------------------------------------
# 1. the stages
# ----------------------------------------------------------------------------------------


def mode(f0, zeta, dc):
    """(f0_hz, zeta, alpha) of a mode with DC gain `dc` (alpha = dc w^2)."""
    return (f0, zeta, dc * (TAU * f0) ** 2)


def mp_poly_mul(p, q):
    out = [mp.mpf(0)] * (len(p) + len(q) - 1)
    for i, a in enumerate(p):
        for j, b in enumerate(q):
            out[i + j] += a * b
    return out


def mp_poly_add(p, q):  # descending, aligned at the constant term
    n = max(len(p), len(q))
    p = [mp.mpf(0)] * (n - len(p)) + list(p)
    q = [mp.mpf(0)] * (n - len(q)) + list(q)
    return [a + b for a, b in zip(p, q)]


def modes_tf(modes):
    """num, den (descending s) of sum alpha / (s^2 + 2 z w s + w^2), in mp."""
    num, den = [mp.mpf(0)], [mp.mpf(1)]
    for f0, z, a in modes:
        w = 2 * mp.pi * mp.mpf(f0)
        d = [mp.mpf(1), 2 * mp.mpf(z) * w, w * w]
        num = mp_poly_add(mp_poly_mul(num, d), [mp.mpf(a) * c for c in den])
        den = mp_poly_mul(den, d)
    while len(num) > 1 and num[0] == 0:
        num = num[1:]
    return num, den


def fl(x):
    return repr(float(x))


def plant_toml(form, modes):
    if form == "modal":
        rows = "".join(
            f"  {{ f0_hz = {fl(f)}, zeta = {fl(z)}, alpha = {fl(a)} }},\n" for f, z, a in modes
        )
        return f'kind = "modal"\nmodes = [\n{rows}]\n'
    num, den = modes_tf(modes)
    if form == "tf":
        return (
            f'kind = "tf"\nnum = [{", ".join(fl(c) for c in num)}]\n'
            f'den = [{", ".join(fl(c) for c in den)}]\n'
        )
    if form == "zpk":
        zeros = mp.polyroots(num, maxsteps=200, extraprec=200) if len(num) > 1 else []
        poles = []
        for f, z, _ in modes:
            w = TAU * f
            poles += [(-z * w, w * math.sqrt(1 - z * z)), (-z * w, -w * math.sqrt(1 - z * z))]
        zs = ", ".join(f"[{fl(mp.re(r))}, {fl(mp.im(r))}]" for r in zeros)
        ps = ", ".join(f"[{fl(re)}, {fl(im)}]" for re, im in poles)
        return f'kind = "zpk"\nzeros = [{zs}]\npoles = [{ps}]\ngain = {fl(num[0])}\n'
    if form == "ss":  # the physical block form, one [[0, 1], [-w^2, -2 z w]] per mode
        n = 2 * len(modes)
        a = [[0.0] * n for _ in range(n)]
        b = [[0.0] for _ in range(n)]
        c = [0.0] * n
        for k, (f, z, al) in enumerate(modes):
            w = TAU * f
            a[2 * k][2 * k + 1] = 1.0
            a[2 * k + 1][2 * k] = -w * w
            a[2 * k + 1][2 * k + 1] = -2 * z * w
            b[2 * k + 1][0] = 1.0
            c[2 * k] = al
        rows = ",\n".join("  [" + ", ".join(fl(v) for v in r) + "]" for r in a)
        return (
            f'kind = "ss"\na = [\n{rows},\n]\nb = [{", ".join("[" + fl(r[0]) + "]" for r in b)}]\n'
            f'c = [[{", ".join(fl(v) for v in c)}]]\n'
        )
    raise ValueError(form)


def afc_toml(table, bank):
    if bank is None:
        return ""
    h, lam, theta = bank
    return (
        f"[{table}]\nharmonics_hz = [{', '.join(fl(x) for x in h)}]\nlambda = {fl(lam)}\n"
        f"theta_deg = [{', '.join(fl(x) for x in theta)}]\n"
    )


def stage_toml(name, fs, actuators, forms, shared=None, comment=""):
    out = f"# {comment}\n# Written by reference.py (do not edit; rerun it).\n"
    out += f'name = "{name}"\nsample_rate_hz = {fl(fs)}\nduration_s = 0.0\n'
    for a, form in zip(actuators, forms):
        out += f'\n[[actuator]]\nname = "{a["name"]}"\n\n[actuator.plant]\n'
        out += plant_toml(form, a["modes"])
        num, den = a["controller"]
        out += (
            f"\n[actuator.controller]\nnum = [{', '.join(fl(x) for x in num)}]\n"
            f"den = [{', '.join(fl(x) for x in den)}]\n"
        )
        for f0, zn, zd in a.get("notches", []):
            out += f"\n[[actuator.notch]]\nf0_hz = {fl(f0)}\nzeta_num = {fl(zn)}\nzeta_den = {fl(zd)}\n"
        if a.get("afc"):
            out += "\n" + afc_toml("actuator.afc", a["afc"])
    if shared:
        out += "\n" + afc_toml("afc", shared)
    return out


FORMS = ["modal", "tf", "zpk", "ss"]

DUAL5K = dict(
    fs=5000.0,
    actuators=[
        dict(
            name="coarse",
            modes=[mode(8.0, 0.1, 20.0), mode(600.0, 0.02, 0.05)],
            controller=([0.02, -0.0196], [1.0, -1.0]),
            notches=[(600.0, 0.02, 0.4)],
        ),
        dict(
            name="fine",
            modes=[mode(1200.0, 0.03, 0.5)],
            controller=([0.6], [1.0, -0.98]),
            notches=[(1200.0, 0.03, 0.5)],
            afc=([50.0, 150.0, 250.0], 0.02, [59.2, 46.0, 26.3]),
        ),
    ],
    comment="Two actuators at 5 kHz (issue 14's symptom): a coarse stage with modes at 8 Hz "
    "and 600 Hz (as a tf: coefficients up to 7e11), a fine piezo mode at 1.2 kHz with a "
    "3-harmonic AFC bank.",
)

PIEZO3 = dict(
    fs=20000.0,
    actuators=[
        dict(
            name="piezo",
            modes=[mode(450.0, 0.015, 0.08), mode(1900.0, 0.01, 0.01), mode(5200.0, 0.02, 0.004)],
            controller=([0.3], [1.0, -1.0]),
            notches=[(450.0, 0.015, 0.4), (1900.0, 0.01, 0.4)],
            afc=([25.0, 75.0, 125.0, 175.0], 0.01, [-2.0, -6.0, -10.0, -14.0]),
        )
    ],
    comment="One piezo with three modes (450 Hz, 1.9 kHz, 5.2 kHz; as a tf: coefficients up "
    "to 1e24), an integral controller, two notches and a 4-harmonic AFC bank (issue 14's "
    "second symptom).",
)

SPAN = dict(
    fs=40000.0,
    actuators=[
        dict(
            name="stage",
            modes=[mode(50.0, 0.5, 1e-6), mode(6000.0, 0.02, 2e-8)],
            controller=([1570.0], [1.0, -1.0]),
            afc=([5.0, 15.0], 1000.0, [62.9, 22.8]),
        )
    ],
    comment="A plant in m/V (DC gain 1e-6) with modes at 50 Hz and 6 kHz (as a tf: "
    "coefficients from 1 to 1.4e14), an integral controller of gain 1570 and an AFC bank with "
    "lambda = 1000: blocks whose gains span 1e-8 ... 1e3.",
)

MARGINAL = dict(
    fs=10000.0,
    actuators=[
        dict(
            name="piezo",
            modes=[(800.0, 0.02, 2.5266e6), (2500.0, 0.01, 2.4674e6)],
            controller=([0.57], [1.0, -1.0]),
            notches=[(800.0, 0.02, 0.5), (2500.0, 0.01, 0.3)],
            afc=([20.0, 60.0, 100.0], 0.5, [78.2, 56.6, 38.8]),
        )
    ],
    shared=([60.0], 0.02, [-32.3]),
    comment="piezo_two_mode.toml with a shared bank at 60 Hz beside the actuator's own 60 Hz "
    "channel: two channels on one harmonic leave a closed-loop mode exactly on the unit "
    "circle, at 60 Hz (marginal).",
)

# files: name -> (stage, forms per actuator)
FILES = {
    "dual5k_issue": (DUAL5K, ["tf", "zpk"]),
    **{f"dual5k_{f}": (DUAL5K, [f, f]) for f in FORMS},
    **{f"piezo3_{f}": (PIEZO3, [f]) for f in FORMS},
    **{f"span_{f}": (SPAN, [f]) for f in FORMS},
    **{f"marginal_{f}": (MARGINAL, [f]) for f in FORMS},
}

# gain sweeps: file -> dotted path of the fine plant's gain (the same number in every form)
SWEEPS = {
    "dual5k_modal": "actuator[1].plant.modes[0].alpha",
    "dual5k_tf": "actuator[1].plant.num[0]",
    "dual5k_zpk": "actuator[1].plant.gain",
    "dual5k_ss": "actuator[1].plant.c[0][0]",
}

# ----------------------------------------------------------------------------------------
# 2. the reference: 50-digit state spaces (A n x n, B n, C n, D) as lists of mp numbers
# ----------------------------------------------------------------------------------------


def ss_parallel(g, h):
    (a1, b1, c1, d1), (a2, b2, c2, d2) = g, h
    n1, n2 = len(b1), len(b2)
    a = [row + [mp.mpf(0)] * n2 for row in a1] + [[mp.mpf(0)] * n1 + row for row in a2]
    return a, b1 + b2, c1 + c2, d1 + d2


def companion(num, den):
    """Controllable canonical form of num/den, both descending, len(num) <= len(den)."""
    a0 = den[0]
    den = [x / a0 for x in den]
    num = [mp.mpf(0)] * (len(den) - len(num)) + [x / a0 for x in num]
    n = len(den) - 1
    b0 = num[0]
    a = [[mp.mpf(0)] * n for _ in range(n)]
    for j in range(n):
        a[0][j] = -den[j + 1]
    for i in range(1, n):
        a[i][i - 1] = mp.mpf(1)
    b = [mp.mpf(1)] + [mp.mpf(0)] * (n - 1)
    c = [num[j + 1] - b0 * den[j + 1] for j in range(n)]
    return a, b, c, b0


def plant_continuous(p):
    kind = p["kind"]
    if kind == "modal":
        g = None
        for m in p["modes"]:
            w = 2 * mp.pi * mp.mpf(m["f0_hz"])
            z, al = mp.mpf(m["zeta"]), mp.mpf(m["alpha"])
            blk = ([[mp.mpf(0), mp.mpf(1)], [-w * w, -2 * z * w]], [mp.mpf(0), mp.mpf(1)], [al, mp.mpf(0)], mp.mpf(0))
            g = blk if g is None else ss_parallel(g, blk)
        return g
    if kind == "tf":
        return companion([mp.mpf(x) for x in p["num"]], [mp.mpf(x) for x in p["den"]])
    if kind == "zpk":

        def expand(roots):
            q = [mp.mpc(1)]
            for re, im in roots:
                r = mp.mpc(re, im)
                q = [a - r * b for a, b in zip(q + [mp.mpc(0)], [mp.mpc(0)] + q)]
            return [mp.re(x) for x in q]

        num = [mp.mpf(p["gain"]) * x for x in expand(p.get("zeros", []))]
        return companion(num, expand(p["poles"]))
    if kind == "ss":
        a = [[mp.mpf(v) for v in row] for row in p["a"]]
        b = [mp.mpf(r[0]) for r in p["b"]]
        c = [mp.mpf(v) for v in p["c"][0]]
        d = mp.mpf(p["d"][0][0]) if "d" in p else mp.mpf(0)
        return a, b, c, d
    raise ValueError(kind)


def zoh(g, ts):
    a, b, c, d = g
    n = len(b)
    m = mp.matrix(n + 1, n + 1)
    for i in range(n):
        for j in range(n):
            m[i, j] = a[i][j] * ts
        m[i, n] = b[i] * ts
    e = mp.expm(m)
    return [[e[i, j] for j in range(n)] for i in range(n)], [e[i, n] for i in range(n)], list(c), d


def cancel(num, den):
    """Common roots (within 1e-9 relative) of num(w), den(w), w = z^-1, divided out."""

    def roots(p):  # roots in z of z^n p(1/z): descending = the ascending list
        q = list(p)
        while len(q) > 1 and q[-1] == 0:
            q = q[:-1]
        return (mp.polyroots(q, maxsteps=500, extraprec=300) if len(q) > 1 else []), q[0]

    (zn, kn), (zd, kd) = roots(num), roots(den)
    zd = list(zd)
    keep = []
    for r in zn:
        j = next((j for j, s in enumerate(zd) if abs(r - s) <= 1e-9 * max(1, abs(r))), None)
        if j is None:
            keep.append(r)
        else:
            zd.pop(j)

    def poly(rs, k):  # k * prod (1 - r w), ascending in w
        q = [mp.mpc(k)]
        for r in rs:
            q = [a - r * b for a, b in zip(q + [mp.mpc(0)], [mp.mpc(0)] + q)]
        return [mp.re(x) for x in q]

    return poly(keep, kn), poly(zd, kd)


def discrete_tf_ss(num, den):
    """SS of num(w)/den(w), ascending in w = z^-1: H(z) = z^n num(1/z) / z^n den(1/z)."""
    n = max(len(num), len(den))
    num = list(num) + [mp.mpf(0)] * (n - len(num))
    den = list(den) + [mp.mpf(0)] * (n - len(den))
    return companion(num, den)


def matched_notch(fs, f0, zn, zd):
    ts = 1 / mp.mpf(fs)
    w = 2 * mp.pi * mp.mpf(f0)

    def quad(zeta):
        zeta = mp.mpf(zeta)
        if zeta < 1:
            s = mp.mpc(-zeta * w, w * mp.sqrt(1 - zeta * zeta))
            z = mp.exp(s * ts)
            return [mp.mpf(1), -2 * mp.re(z), abs(z) ** 2]
        r1, r2 = [mp.exp((-zeta * w + sg * w * mp.sqrt(zeta * zeta - 1)) * ts) for sg in (1, -1)]
        return [mp.mpf(1), -(r1 + r2), r1 * r2]

    n, a = quad(zn), quad(zd)
    k = sum(a) / sum(n)
    return [k * x for x in n], a


def afc_channels(fs, bank):
    h = bank["harmonics_hz"]
    lam = bank["lambda"]
    lam = lam if isinstance(lam, list) else [lam] * len(h)
    th = bank["theta_deg"]
    out = []
    for f, l, t in zip(h, lam, th):
        wt = 2 * mp.pi * mp.mpf(f) / mp.mpf(fs)
        t = mp.radians(mp.mpf(t))
        l = mp.mpf(l)
        out.append(([l * mp.cos(t), -l * mp.cos(wt + t)], [mp.mpf(1), -2 * mp.cos(wt), mp.mpf(1)]))
    return out


class Assembly:
    """x+ = A x + B e; each block reads a signal (c over the states, d on e), writes one."""

    def __init__(self, n):
        self.a = [[mp.mpf(0)] * n for _ in range(n)]
        self.b = [mp.mpf(0)] * n
        self.n, self.at = n, 0

    def signal(self, d):
        return [mp.mpf(0)] * self.n, mp.mpf(d)

    def block(self, g, sig):
        a, b, c, d = g
        k, at = len(b), self.at
        self.at += k
        sc, sd = sig
        for i in range(k):
            for j in range(k):
                self.a[at + i][at + j] += a[i][j]
            for j in range(self.n):
                self.a[at + i][j] += b[i] * sc[j]
            self.b[at + i] += b[i] * sd
        oc = [x * d for x in sc]
        for j in range(k):
            oc[at + j] += c[j]
        return oc, d * sd


def add(x, y):
    return [p + q for p, q in zip(x[0], y[0])], x[1] + y[1]


def closed_loop(doc):
    """The closed-loop state matrix of a scenario file (with the banks and without)."""
    fs = doc["sample_rate_hz"]
    ts = 1 / mp.mpf(fs)
    scheme = doc.get("afc_scheme", "all")
    use_shared = scheme in ("all", "shared")
    use_own = scheme in ("all", "per_actuator")
    chains = []
    for act in doc["actuator"]:
        p = zoh(plant_continuous(act["plant"]), ts)
        ctl = act.get("controller", {"num": [1.0], "den": [1.0]})
        cn, cd = cancel([mp.mpf(x) for x in ctl["num"]], [mp.mpf(x) for x in ctl["den"]])
        notches = [
            discrete_tf_ss(*matched_notch(fs, n["f0_hz"], n["zeta_num"], n["zeta_den"]))
            for n in act.get("notch", [])
        ]
        own = afc_channels(fs, act["afc"]) if ("afc" in act and use_own) else []
        chains.append((p, discrete_tf_ss(cn, cd), notches, [discrete_tf_ss(*ch) for ch in own]))
    shared = [discrete_tf_ss(*ch) for ch in afc_channels(fs, doc["afc"])] if ("afc" in doc and use_shared) else []

    def build(with_afc):
        blocks = [g for ch in chains for g in ([ch[0], ch[1]] + ch[2] + (ch[3] if with_afc else []))]
        blocks += shared if with_afc else []
        n = sum(len(g[1]) for g in blocks)
        asm = Assembly(n)
        e = asm.signal(1)
        s_out = asm.signal(0)
        for f in shared if with_afc else []:
            s_out = add(s_out, asm.block(f, e))
        y = asm.signal(0)
        for p, c, notches, own in chains:
            v = asm.block(c, add(e, s_out))
            for f in own if with_afc else []:
                v = add(v, asm.block(f, e))
            for nt in notches:
                v = asm.block(nt, v)
            y = add(y, asm.block(p, v))
        cy, dy = y
        k = 1 / (1 + dy)
        return [[asm.a[i][j] - asm.b[i] * cy[j] * k for j in range(n)] for i in range(n)]

    has_bank = bool(shared) or any(ch[3] for ch in chains)
    return build(False), (build(True) if has_bank else None)


def eigen(a):
    return mp.eig(mp.matrix(a), left=False, right=False)


def verdict(eig):
    if any(abs(z) > 1 + BAND for z in eig):
        return "unstable"
    if any(abs(z) >= 1 - BAND for z in eig):
        return "marginal"
    return "stable"


def largest(eig, fs):
    z = max(eig, key=lambda z: (abs(z), mp.im(z)))
    return abs(z), abs(mp.arg(z)) * fs / (2 * mp.pi)


def set_path(doc, path, value):
    cur, keys = doc, []
    for part in path.split("."):
        name, *idx = part.replace("]", "").split("[")
        keys.append(name)
        keys += [int(i) for i in idx]
    for k in keys[:-1]:
        cur = cur[k]
    cur[keys[-1]] = value


def boundary(doc, path, lo, hi):
    """Plant gain at which the largest closed-loop pole (with the banks) reaches |z| = 1."""
    import copy

    fs = doc["sample_rate_hz"]

    def excess(k):
        d = copy.deepcopy(doc)
        set_path(d, path, k)
        base, afc = closed_loop(d)
        return largest(eigen(afc if afc is not None else base), fs)[0] - 1

    flo, fhi = excess(lo), excess(hi)
    assert flo < 0 < fhi, (flo, fhi)
    for _ in range(40):  # log-bisection to 2^-40 of the decade ratio
        mid = mp.sqrt(lo * hi)
        if excess(mid) < 0:
            lo = mid
        else:
            hi = mid
    return mp.sqrt(lo * hi)


def main():
    write = "--no-write" not in sys.argv
    if write:
        for name, (stage, forms) in FILES.items():
            text = stage_toml(name, stage["fs"], stage["actuators"], forms, stage.get("shared"), stage["comment"])
            (HERE / f"{name}.toml").write_text(text)
    if "--write-only" in sys.argv:
        return
    mp.mp.dps = 50
    print("file                     loop  largest |z|                 at [Hz]          verdict")
    targets = [(n, HERE / f"{n}.toml") for n in FILES] + [("afc_diso (scenarios/)", ROOT / "scenarios" / "afc_diso.toml")]
    for name, path in targets:
        doc = tomllib.loads(path.read_text())
        fs = doc["sample_rate_hz"]
        base, afc = closed_loop(doc)
        for loop, a in (("base", base), ("afc", afc)):
            if a is None:
                continue
            e = eigen(a)
            m, f = largest(e, fs)
            print(f"{name:24} {loop:5} {mp.nstr(m, 17):27} {mp.nstr(f, 12):16} {verdict(e)}")
    mp.mp.dps = 30
    for name, path in SWEEPS.items():
        doc = tomllib.loads((HERE / f"{name}.toml").read_text())
        k = boundary(doc, path, mp.mpf("1e7"), mp.mpf("1e9"))
        print(f"boundary {name:16} {path:36} {mp.nstr(k, 12)}")


if __name__ == "__main__":
    main()
