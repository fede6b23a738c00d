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

class MisoController:
    """The N-actuator controller (afc_core's MisoController, as the firmware and `nanoservo
    run` run it) of an [[actuator]] scenario file, designed as `nanoservo run` designs it:
    one tick takes the error e = r − y (µm) and returns every actuator's command (V)."""

    @staticmethod
    def from_scenario(
        path: _Path, overrides: _Overrides = None, dtype: _DType = None
    ) -> "MisoController": ...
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
