"""nanoservo: precision motion control, the firmware's run-time blocks on numpy arrays,
design and analysis, and scenario runs (a PyO3 extension of the Rust library).

Conventions (the papers'):
- second-order sections `H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2)`, a1 and
  a2 *added* in the denominator, as in scipy.signal.lfilter;
- discrete transfer functions as `(num, den)` in **ascending powers of z^-1**;
- continuous transfer functions as `(num, den)` in descending powers of s (s in rad/s);
- frequencies in Hz, sample rates `fs_hz` in Hz, magnitudes in dB, phases in degrees;
- loops `L` are in negative feedback; S = 1 / (1 + L).

Errors are ValueError with the library's (or the command line's) one-line message;
RuntimeError for a scenario or reproduction that fails while running.
"""

from os import PathLike
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

_Array = npt.NDArray[np.float64]
_Signal = npt.ArrayLike
_DType = Union[None, str, type, np.dtype]
_Path = Union[str, PathLike]
_Overrides = Optional[Dict[str, Any]]
_Tf = Tuple[Sequence[float], Sequence[float]]
# a response: (num, den) in ascending powers of z^-1, or Σ_branches Π_factors with each
# factor (num, den) in z^-1 or ("s", num, den) in descending powers of s (at s = j2πf)
_Factor = Union[_Tf, Tuple[str, Sequence[float], Sequence[float]]]
_Loop = Union[_Tf, Sequence[Sequence[_Factor]]]

class Biquad:
    """One second-order section, afc_core's transposed direct form II.

    `b = [b0, b1, b2]`, `a = [a0, a1, a2]` (divided by a0; shorter lists padded with zeros),
    dimensionless. `dtype`: numpy.float32 (the firmware's arithmetic, coefficients rounded
    once to f32) or numpy.float64 (default). A NaN/inf sample counts as 0; an overflowing
    state is reset and outputs 0.
    """

    def __init__(self, b: Sequence[float], a: Sequence[float], dtype: _DType = None) -> None: ...
    def process(self, x: _Signal) -> np.ndarray:
        """Filters the 1-D signal `x` (converted to the block's dtype); `y` has the same
        length and the block's dtype; the state carries over between calls."""
    def reset(self) -> None:
        """State back at rest (zero)."""
    @property
    def b(self) -> _Array:
        """`[b0, b1, b2]` as run (after /a0, f32-rounded for float32), float64."""
    @property
    def a(self) -> _Array:
        """`[1, a1, a2]` as run, float64."""
    @property
    def dtype(self) -> np.dtype: ...

class SosCascade:
    """`H(z) = gain · Π H_i(z)`, afc_core's SosCascade; `sos` of shape (n, 6), rows
    `[b0, b1, b2, a0, a1, a2]` (scipy.signal.sosfilt's layout), n ≤ 32; the gain is folded
    into the first section."""

    def __init__(self, sos: npt.ArrayLike, dtype: _DType = None, gain: float = 1.0) -> None: ...
    def process(self, x: _Signal) -> np.ndarray: ...
    def reset(self) -> None: ...
    @property
    def sos(self) -> _Array:
        """The sections as run, shape (n, 6), rows `[b0, b1, b2, 1, a1, a2]`, float64."""
    @property
    def dtype(self) -> np.dtype: ...

class Iir:
    """A general IIR filter/controller `num(z^-1)/den(z^-1)` (ascending powers of z^-1,
    den[0] ≠ 0, order ≤ 32; as scipy.signal.lfilter(num, den, x)), realized on the host by
    diso_plant::iir (roots, common pole/zero factors such as a shared (1 − z^-1) removed,
    sections paired like zpk2sos(pairing="nearest"), integrators exact [1, −1, 0]) and run by
    afc_core's Iir (= SosCascade; gain folded into the first section). dtype: numpy.float32
    (the firmware's arithmetic, sections rounded once) or numpy.float64."""

    def __init__(self, num: Sequence[float], den: Sequence[float], dtype: _DType = None) -> None: ...
    def process(self, x: _Signal) -> np.ndarray: ...
    def reset(self) -> None: ...
    @property
    def sos(self) -> _Array:
        """The sections as run, shape (n, 6), rows `[b0, b1, b2, 1, a1, a2]` (sosfilt layout)."""
    @property
    def gain(self) -> float:
        """num[first nonzero]/den[0], before it is folded into the first section."""
    @property
    def order(self) -> int:
        """Order after common factors were removed."""
    @property
    def cancelled(self) -> int:
        """Common pole/zero factors removed (a complex pair counts 2)."""
    @property
    def max_pole_magnitude(self) -> float: ...
    @property
    def dtype(self) -> np.dtype: ...

class Fir:
    """`H(z) = h0 + h1 z^-1 + … + h_{n-1} z^-(n-1)`, 1 to 1024 taps, `h0` first (as
    scipy.signal.lfilter(taps, 1, x)); afc_core's Fir."""

    def __init__(self, taps: Sequence[float], dtype: _DType = None) -> None: ...
    def process(self, x: _Signal) -> np.ndarray: ...
    def reset(self) -> None: ...
    @property
    def taps(self) -> _Array: ...
    @property
    def dtype(self) -> np.dtype: ...

class HysteresisCompensator:
    """Inverse Coleman-Hodgdon compensator (hysteresis paper, eqs. (14)/(17)): reference r
    (µm) in, command u_h = (r − ŵ_h)/c (V) out, ŵ_h integrated over each increment of r
    (RK3). (alpha [1/V], beta [µm/V], gamma [µm/V²]) with alpha > 0, beta > 0,
    beta < gamma/alpha <= 2 beta; r0 the starting reference (µm), at rest."""

    def __init__(
        self, alpha: float, beta: float, gamma: float, r0: float = 0.0, dtype: _DType = None
    ) -> None: ...
    def process(self, r: _Signal) -> np.ndarray:
        """One tick per sample of r (µm); returns u_h (V) in the block's dtype."""
    def tick(self, r: float) -> float: ...
    def reset(self) -> None:
        """ŵ_h = 0, previous reference r0, status "initial" (coefficients in use kept)."""
    def propose(self, alpha: float, beta: float, gamma: float) -> bool:
        """A new set between ticks: True if accepted, False if refused (last valid kept)."""
    @property
    def status(self) -> str:
        """"initial", "accepted" or "holding last valid: <rule>"."""
    @property
    def rejected_count(self) -> int: ...
    @property
    def w_h(self) -> float:
        """ŵ_h (µm) after the last tick."""
    @property
    def coefficients(self) -> Dict[str, float]:
        """{"a", "b", "c", "alpha", "beta", "gamma"} in use (eq. (4))."""
    @property
    def dtype(self) -> np.dtype: ...

class HysteresisIdentifier:
    """Online identification of the Coleman-Hodgdon θ = (α, β, γ) (hysteresis paper, Section
    III.B, Appendix A): filtered regressors (eqs. (18)–(20), low-pass at fc_hz) feeding the
    normalized least squares with forgetting factor lambda_ (1/s), covariance bound r0
    (Frobenius norm), forward Euler at the tick ts (s). theta0: initial (α̂ [1/V], β̂ [µm/V],
    γ̂ [µm/V²]); p0: the initial covariance's diagonal (> 0)."""

    def __init__(
        self,
        theta0: Tuple[float, float, float],
        p0: Tuple[float, float, float],
        lambda_: float,
        r0: float,
        ts: float,
        fc_hz: float = 2500.0,
        dtype: _DType = None,
    ) -> None: ...
    def process(self, u: _Signal, x: _Signal) -> np.ndarray:
        """One tick per pair: u[k] (V) applied over the last step, x[k] (µm) measured at its
        end; returns the normalized errors ε of eq. (A3) in the block's dtype."""
    def reset(self) -> None:
        """Back to theta0, diag(p0), filters at rest."""
    @property
    def theta(self) -> Tuple[float, float, float]:
        """(α̂, β̂, γ̂) in 1/V, µm/V, µm/V²."""
    @property
    def covariance(self) -> _Array:
        """P, 3×3."""
    @property
    def is_frozen(self) -> bool:
        """The covariance froze (‖P‖ > r0, eq. (A6))."""
    @property
    def dtype(self) -> np.dtype: ...

class AdaptiveHysteresisCompensator:
    """The hysteresis paper's on-line scheme: every tick HysteresisIdentifier on (previous
    command, measured x), every propose_every-th tick θ̂ proposed to the inverse compensator
    (refused if inadmissible), then the command u = compensator(r). theta0 = (α, β, γ) is the
    first set and the RLS's initial estimate; other settings as HysteresisIdentifier's."""

    def __init__(
        self,
        theta0: Tuple[float, float, float],
        p0: Tuple[float, float, float],
        lambda_: float,
        r0: float,
        ts: float,
        fc_hz: float = 2500.0,
        propose_every: int = 50,
        r_start: float = 0.0,
        dtype: _DType = None,
    ) -> None: ...
    def tick(self, r: float, x: float) -> float:
        """Reference r (µm), displacement x (µm) measured after the previous command; u (V)."""
    def reset(self) -> None: ...
    @property
    def theta(self) -> Tuple[float, float, float]:
        """The identifier's estimate (α̂, β̂, γ̂)."""
    @property
    def theta_in_use(self) -> Tuple[float, float, float]:
        """The compensator's (α, β, γ)."""
    @property
    def status(self) -> str: ...
    @property
    def dtype(self) -> np.dtype: ...

class AfcBank:
    """AFC channels (AFC-DISO paper, eqs. (12)/(13)), one per frequency (Hz, whole harmonics
    of a common period at fs_hz, at most 32), step sizes lambdas (> 0), phases thetas_deg
    (degrees); leakage 0, no amplitude limit. LTI equivalent of channel i, eq. (14):
    λ (cos θ − cos(ωT + θ) z^-1) / (1 − 2 cos ωT z^-1 + z^-2)."""

    def __init__(
        self,
        freqs_hz: Sequence[float],
        fs_hz: float,
        lambdas: Sequence[float],
        thetas_deg: Sequence[float],
        dtype: _DType = None,
    ) -> None: ...
    @staticmethod
    def from_harmonics(
        harmonics: Sequence[int],
        period: int,
        lambdas: Sequence[float],
        thetas_deg: Sequence[float],
        dtype: _DType = None,
    ) -> "AfcBank":
        """Channels at harmonic h_i of the period M (samples; f_i = h_i·fs/M, ωT = 2π h_i/M),
        step sizes lambdas (> 0), phases thetas_deg (degrees)."""
    def process(self, e: _Signal) -> np.ndarray:
        """One tick per error sample; the bank's output u in the block's dtype."""
    def reset(self) -> None: ...
    @property
    def period(self) -> int:
        """The common period M, samples."""
    @property
    def harmonics(self) -> List[int]:
        """Each channel's harmonic h of the period (f = h·fs/M)."""
    @property
    def coefficients(self) -> Tuple[_Array, _Array]:
        """The learned (p, q) of every channel."""
    @property
    def dtype(self) -> np.dtype: ...

class AfcChannel:
    """One AFC channel (AFC-DISO paper, eqs. (12)/(13)) at freq_hz (Hz, a whole harmonic of
    a period at fs_hz), step size lambda_ (> 0), phase theta_deg (degrees); learn, then
    output. LTI equivalent, eq. (14): λ (cos θ − cos(ωT + θ) z^-1) / (1 − 2 cos ωT z^-1 + z^-2)."""

    def __init__(
        self, freq_hz: float, fs_hz: float, lambda_: float, theta_deg: float, dtype: _DType = None
    ) -> None: ...
    def process(self, e: _Signal) -> np.ndarray:
        """One tick per error sample; the channel's output u in the block's dtype."""
    def reset(self) -> None: ...
    @property
    def harmonic_of_period(self) -> Tuple[int, int]:
        """(h, M): the channel runs at h·fs/M Hz."""
    @property
    def dtype(self) -> np.dtype: ...

class DcfDesign:
    """The DCF paper's 2-DOF design of the dual-stage actuator (Section III-B): plant
    G₁ = k₁/s² (LM), G₂ = k₂/(s² + a s + b) (PA), y = y₁ + y₂ (µm; inputs V); block
    state-feedback gains F₁, F₂ and observer gain L (eq. (20)), η (s), β, γ ∈ [0, 1]. Every
    default is the paper's value. Positive feedback u = K₁ r + K₂ y (eq. (8)); margins are of
    the negative-feedback loop −G K₂. Poles in rad/s, frequencies in Hz."""

    def __init__(
        self,
        k1: float = 1.5e7,
        k2: float = 3.0e6,
        a: float = 1810.0,
        b: float = 1.0e6,
        f1: Sequence[float] = (0.0024, 2.2e-5),
        f2: Sequence[float] = (-0.286, -0.00037),
        l: Sequence[float] = (3037.0, 3.8e6, 243.0, -3.6e5),
        eta: float = 6.4e-4,
        beta: float = 0.8,
        gamma: float = 0.5,
    ) -> None: ...
    def plant_state_space(self) -> Tuple[_Array, _Array, _Array, _Array]:
        """(A, B, C, D) of eq. (6), state [y₁, ẏ₁, y₂, ẏ₂], inputs [u₁, u₂], output y."""
    def state_feedback_poles(self) -> npt.NDArray[np.complex128]:
        """eig(A − BF), rad/s."""
    def observer_poles(self) -> npt.NDArray[np.complex128]:
        """eig(A − LC), rad/s."""
    def controller_state_space(self) -> Tuple[_Array, _Array, _Array, _Array]:
        """(A, B, C, D) of the 12-state controller; inputs [r, y, u₁ᵃ, u₂ᵃ] (applied
        inputs), outputs [u₁, u₂] (V)."""
    def runtime_coefficients(
        self, ts: float, u_max: Sequence[float] = (1.0, 5.0), ptos_h: Optional[Sequence[float]] = None
    ) -> Dict[str, _Array]:
        """Tustin at ts (s): {"phi", "gamma", "c", "e", "c_y", "u_max", "ptos"}."""
    def margins(self) -> Dict[str, Dict[str, Any]]:
        """{"dsa", "lm", "gamma"}: each a dict as margins() returns."""
    def tyr_peak(self) -> Tuple[float, float]:
        """‖T_yr‖∞ of eq. (35) and its frequency (Hz)."""
    def tyr(self, freqs_hz: Sequence[float]) -> npt.NDArray[np.complex128]:
        """T_yr(j 2π f) of eq. (35)."""
    def loops(self, freqs_hz: Sequence[float]) -> Dict[str, npt.NDArray[np.complex128]]:
        """{"ol", "ol1", "ol2", "gamma", "tyr", "tyd"} at freqs_hz (eqs. (13), (26), (27), (35))."""
    def gamma_search(self, tyr_max: float, u2_max: float, step_um: float = 15.0) -> Optional[float]:
        """Largest γ with ‖T_yr‖∞ ≤ tyr_max and peak |u₂| ≤ u2_max V for a step_um step."""
    def controller(
        self,
        ts: float,
        enter_um: float = 15.0,
        leave_um: float = 20.0,
        single_stage: bool = False,
        dtype: _DType = None,
    ) -> "DsaController":
        """The run-time controller of Fig. 7 (Tustin at ts, PTOS beyond the PA range, the mode
        switch at enter_um/leave_um µm) in float32 or float64."""
    @property
    def parameters(self) -> Tuple[float, float, float]:
        """(η, β, γ)."""
    @property
    def gains(self) -> Tuple[_Array, _Array]:
        """F = diag(F₁, F₂) (2×4) and L (4×1)."""

class DsaController:
    """The DCF paper's run-time dual-stage controller (Fig. 7), from DcfDesign.controller."""

    def tick(self, r: float, y: float) -> Tuple[float, float, str]:
        """Reference r and measured y = y₁ + y₂ (µm) → (u1, u2, mode): the applied inputs (V)
        and "ptos" or "two_dof"."""
    def reset(self) -> None: ...
    @property
    def mode(self) -> str: ...
    @property
    def dtype(self) -> np.dtype: ...

class Ptos:
    """PTOS of eqs. (38)–(41) of the DCF paper: u = sat_ū[h₂ (f(e) − v)], f(e) = (h₁/h₂) e for
    |e| ≤ y_l = ū/h₁, else sgn(e)(√(2 ū k₁ α |e|) − ū/h₂), α = 2 h₁/(k₁ h₂²). e (µm), v
    (µm/s), u, ū (V), k₁ (µm/(s²·V)), h₁ (V/µm), h₂ (V/(µm/s)). No state."""

    def __init__(self, h1: float, h2: float, k1: float, u_max: float, dtype: _DType = None) -> None: ...
    def output(self, e: _Signal, v: Union[float, _Signal]) -> np.ndarray:
        """u (V) for errors e (µm) and velocities v (µm/s), in the block's dtype."""
    def target_velocity(self, e: _Signal) -> np.ndarray:
        """f(e) of eq. (39), µm/s."""
    @property
    def linear_region(self) -> float:
        """y_l = ū/h₁, µm."""
    @property
    def alpha(self) -> float:
        """α = 2 h₁/(k₁ h₂²)."""
    @property
    def dtype(self) -> np.dtype: ...

class MisoController:
    """The N-actuator controller (afc_core's MisoController, as the firmware and `nanoservo
    run` run it) of an [[actuator]] scenario file, designed as `nanoservo run` designs it:
    one tick takes the error e = r − y (µm) and returns every actuator's command (V)."""

    @staticmethod
    def from_scenario(
        path: _Path, overrides: _Overrides = None, dtype: _DType = None
    ) -> "MisoController": ...
    @staticmethod
    def from_chains(
        chains: Sequence[Dict[str, Any]],
        fs_hz: Optional[float] = None,
        shared_bank: Optional[Dict[str, Sequence[float]]] = None,
        shared_injection: str = "controller_input",
        dtype: _DType = None,
    ) -> "MisoController":
        """From host-designed coefficients: per actuator (≤ 4) a dict with "controller"
        (num, den) in z^-1 (≤ 8 sections), optional "notches" [(b, a), ...] (≤ 8), "limit"
        (V), "bank" {"freqs_hz", "lambdas", "thetas_deg"} with "injection" ("before_notch" |
        "controller_input"), "anti_windup"; an optional shared bank; fs_hz for the banks."""
    def process(self, e: _Signal) -> np.ndarray:
        """One tick per sample of e; commands of shape (len(e), n_actuators)."""
    def tick(self, e: float) -> List[float]: ...
    def reset(self) -> None:
        """Filter registers and learned AFC coefficients back at rest."""
    @property
    def actuators(self) -> List[str]:
        """The actuators' names, in the order of the command columns."""
    @property
    def dtype(self) -> np.dtype: ...

def design_notch(fs_hz: float, f0_hz: float, zeta_num: float, zeta_den: float) -> Tuple[_Array, _Array]:
    """Matched-z notch `(s² + 2 ζn ω0 s + ω0²)/(s² + 2 ζd ω0 s + ω0²)`, ω0 = 2π f0, DC gain 1,
    at fs_hz: `(b, a)` with `a[0] = 1` (`nanoservo design notch --json`)."""

def c2d(
    num: Sequence[float],
    den: Sequence[float],
    fs_hz: float,
    method: str = "zoh",
    prewarp_hz: Optional[float] = None,
) -> Tuple[_Array, _Array]:
    """Continuous `num(s)/den(s)` (descending powers of s) to discrete `(num_d, den_d)`
    (ascending powers of z^-1, den_d[0] = 1); method "zoh", "matched" or "tustin"
    (optionally pre-warped at prewarp_hz)."""

def freqresp(
    num: Sequence[float], den: Sequence[float], fs_hz: float, freqs_hz: Sequence[float]
) -> Tuple[_Array, _Array]:
    """`(mag_db, phase_deg)` of the discrete `num(z^-1)/den(z^-1)` at freqs_hz (Hz), the phase
    unwrapped from 0 Hz."""

def nyquist(
    num: Sequence[float], den: Sequence[float], fs_hz: float, freqs_hz: Sequence[float]
) -> npt.NDArray[np.complex128]:
    """`H(e^{j 2π f / fs})` at freqs_hz, complex."""

def margins(num: Sequence[float], den: Sequence[float], fs_hz: float) -> Dict[str, Any]:
    """Margins of the negative-feedback loop L(z) = num(z^-1)/den(z^-1): keys
    `gain_margin_db` (inf if no phase crossover), `phase_crossover_hz` (None if none),
    `phase_margin_deg` (in (−180, 180], inf if no gain crossover), `gain_crossover_hz`,
    `phase_crossovers` and `gain_crossovers` (lists of `(freq_hz, margin)`)."""

def sensitivity_peak(
    num: Sequence[float],
    den: Sequence[float],
    fs_hz: float,
    f_lo_hz: float = 1.0,
    f_hi_hz: Optional[float] = None,
) -> Tuple[float, float]:
    """`(peak_db, at_hz)` of |S| = |1/(1 + L)| over [f_lo_hz, f_hi_hz] (default 1 Hz to
    0.99·fs/2)."""

def analyze_c2d(
    fs_hz: float, method: str, modes: Sequence[Tuple[float, float, float]], freqs_hz: Sequence[float]
) -> Dict[str, List[float]]:
    """`nanoservo analyze c2d --json` of the modal sum Σ α/(s² + 2ζω0 s + ω0²), modes
    `(alpha, zeta, f0_hz)`: `{"freq_hz", "mag_db", "phase_deg"}`."""

def closed_loop_stability(num: Sequence[float], den: Sequence[float], fs_hz: float) -> Dict[str, Any]:
    """Stability of the negative-feedback loop L(z) = num(z^-1)/den(z^-1) by two criteria
    (closed-loop eigenvalues; argument principle on den + num): keys `verdict` ("stable",
    "marginal" (a pole within 1e-6 of |z| = 1), "unstable", "unresolved"), `max_pole`
    (complex z), `max_pole_magnitude`, `max_pole_hz`, `eigenvalues`, `eigenvalue_counts`,
    `argument_principle_counts` ((beyond 1 − 1e-6, beyond 1 + 1e-6) or None),
    `argument_principle_error` (str or None)."""

def afc_theta_eq15(l_tp: _Loop, fs_hz: float, freqs_hz: Sequence[float]) -> _Array:
    """Eq. (15) as printed: θ = −∠[L_tp/(1 + L_tp)](e^{−jωT}) = ∠T(e^{jωT}), degrees, one per
    frequency; L_tp the total open loop, `(num, den)` (ascending powers of z^-1) or branches
    of factors `[[factor, ...], ...]` (Σ of products, evaluated factor by factor), a factor
    `(num, den)` in z^-1 or `("s", num, den)` continuous (descending powers of s, rad/s)."""

def afc_theta_eq20(plant: _Loop, l_own: _Loop, fs_hz: float, freqs_hz: Sequence[float]) -> _Array:
    """Eqs. (20)/(21) as printed: θ = −∠[P_d/(1 + L_own)](e^{−jωT}), degrees."""

def afc_theta_for_path(path: _Loop, fs_hz: float, freqs_hz: Sequence[float]) -> _Array:
    """The optimal θ = ∠G(e^{jωT}) (degrees) for a channel whose output reaches −e through G."""

def afc_phase_mismatch(
    path: _Loop, fs_hz: float, freqs_hz: Sequence[float], thetas_deg: Sequence[float]
) -> _Array:
    """θ − ∠G(e^{jωT}) wrapped to [−180, 180) degrees; converges iff |mismatch| < 90°."""

def afc_period(freqs_hz: Sequence[float], fs_hz: float) -> Tuple[int, List[int]]:
    """(M, [h_i]): the common period (samples) with f_i = h_i·fs/M."""

def ch_stationary_loop(
    alpha: float, beta: float, gamma: float, u_amp: float, u: _Signal
) -> Dict[str, Any]:
    """Closed form of the Coleman-Hodgdon stationary loop for |u| ≤ u_amp (V):
    {"ascending", "descending"} (µm arrays at u), "peak" W = cU − (b/a) tanh(aU) (µm),
    "half_width_at_zero" (b/a)(1 − sech aU) (µm); a = α, b = (γ − αβ)/α, c = γ/α."""

def ch_extremal_gain(alpha: float, beta: float, gamma: float, amplitude: float) -> float:
    """K = A/U (µm/V) with W(U) = A (amplitude A in µm)."""

def ch_linear_ff_max_error(alpha: float, beta: float, gamma: float, k: float, u_amp: float) -> float:
    """max |K u − w(u)| (µm) of linear feed-forward with gain k over the loop of amplitude u_amp."""

def etfe(out: _Signal, input: _Signal) -> npt.NDArray[np.complex128]:
    """P̂(k) = DFT(out)(k)/DFT(input)(k), k = 0 … N−1 (eqs. (14)–(15) of the MIIC paper)."""

def decoupler_etfe(
    direct_out: _Signal, direct_in: _Signal, cross_out: _Signal, cross_in: _Signal
) -> npt.NDArray[np.complex128]:
    """D̂(k) = P̂_cross(k)/P̂_direct(k) (eq. (16))."""

def decoupler_fir(d_hat: npt.ArrayLike, m: int = 60) -> _Array:
    """The m-tap DFDC of eqs. (19)–(23): periodic-Hann-windowed IDFT of d_hat delayed by m/2."""

def synchronous_average(record: _Signal, period: int, skip: int, periods: int) -> _Array:
    """Mean of `periods` periods of `record` after skipping `skip` periods."""

def prbs(bits: int, amplitude: float = 1.0) -> _Array:
    """One period (2^bits − 1 samples) of a ±amplitude maximal-length sequence (bits 8, 10,
    12, 14 or 16): flat magnitude at every nonzero DFT bin."""

def miic_update(
    r: _Signal,
    u_prev: _Signal,
    out_prev: _Signal,
    fs_hz: float,
    noise_rms: float = 0.0,
    alpha: float = 1.0,
    f_max_hz: float = 1000.0,
    nsr_limit: float = 0.29289321881345254,
) -> Dict[str, Any]:
    """One MIIC iteration (eqs. (12)–(13)): r one period (P samples), u_prev/out_prev the last
    two periods (2P); {"u": next input (P), "bins_updated", "bins_total"}."""

def run_scenario(path: _Path, overrides: _Overrides = None, float: str = "f64") -> Dict[str, Any]:
    """`nanoservo run FILE --json --float F --set PATH=VALUE...` as Python objects; float is
    "f64" or "f32" (the firmware's arithmetic for the controller; plants in f64)."""

def reproduce(name: str, overrides: _Overrides = None) -> Dict[str, Any]:
    """`nanoservo reproduce NAME --json` (names: reproduction_names(), or "all")."""

def reproduction_names() -> List[str]:
    """The reproductions, in the CLI's order."""

def export(
    path: _Path, format: str = "json", convention: str = "papers", overrides: _Overrides = None
) -> str:
    """`nanoservo export FILE --format json|c|rust --convention papers|cmsis` (cmsis: c and
    rust only)."""
