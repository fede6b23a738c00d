//! Margins of the continuous and sampled loops, `‖T_yr‖∞`, the `u₂` step peak and the γ search
//! of eqs. (36)–(37).

use afc_core::frequency::FnResponse;
use afc_core::Complex;
use diso_plant::analysis::{self, Margins};
use diso_plant::{c2d, StateSpace};
use nalgebra::DMatrix;

use super::{jw, DcfError, TwoDofDesign};

/// Sample rate of the virtual sampling through which continuous loops are handed to
/// [`diso_plant::analysis::margins`] (which is written for discrete loops): the response
/// `L(e^{jωT})` is defined as `L_c(j ω)` with `ω = ωT · fs_v`, an exact change of variable,
/// so the margins scan `LOW_FREQ_FRACTION · fs_v/2 = 1 Hz` to `fs_v/2 = 100 kHz`.
pub const VIRTUAL_FS_HZ: f64 = 200_000.0;

/// Margins of a continuous negative-feedback loop `l(s)` via [`VIRTUAL_FS_HZ`].
pub fn continuous_margins(l: impl Fn(Complex<f64>) -> Complex<f64>) -> Margins {
    let resp = FnResponse(move |wt: f64| l(Complex::new(0.0, wt * VIRTUAL_FS_HZ)));
    analysis::margins(&resp, VIRTUAL_FS_HZ)
}

impl TwoDofDesign {
    /// Margins of the DSA loop `L = −G K₂` (continuous design, eq. (26)).
    pub fn dsa_margins(&self) -> Margins {
        continuous_margins(|s| -self.loops(s).ol)
    }

    /// Margins of the LM-only loop `L = −G₁ K₂₁`.
    pub fn lm_margins(&self) -> Margins {
        continuous_margins(|s| -self.loops(s).ol1)
    }

    /// Margins of `Γ` (eq. (27)) read as a loop: the PQ-method phase margin
    /// `180° + ∠Γ` at `|Γ| = 1` (no sign change: `Γ` is a ratio of two loops of the same
    /// sign).
    pub fn gamma_margins(&self) -> Margins {
        continuous_margins(|s| self.loops(s).gamma)
    }

    /// `‖T_yr‖∞` over a log grid 0.1 Hz – 10 kHz (2000 points/decade) refined by a parabola
    /// through the largest point and its neighbours. `(peak, at_hz)`.
    pub fn tyr_peak(&self) -> (f64, f64) {
        peak_abs(|f| self.tyr_eq35(jw(f)), 0.1, 1.0e4, 2000)
    }

    /// Continuous state space of `u = D Q r` (2 outputs, V per µm of `r`): by eq. (29)
    /// `y_i = N_i Q_i r`, hence `u = D Q r`. States `[ξ (LM model, 2), η₁ (2), η₂ (2)]`.
    pub fn reference_to_input(&self) -> Result<StateSpace, DcfError> {
        let af = self.dcf.a_f();
        let (k1, k2) = (self.plant.k1, self.plant.k2);
        let f1 = [self.f_mat[(0, 0)], self.f_mat[(0, 1)]];
        let f2 = [self.f_mat[(1, 2)], self.f_mat[(1, 3)]];
        let q1 = self.q1_gain();
        let g2 = self.q2_gain();
        let a1 = af.view((0, 0), (2, 2)).into_owned();
        let a2 = af.view((2, 2), (2, 2)).into_owned();
        let mut a = DMatrix::zeros(6, 6);
        let mut b = DMatrix::zeros(6, 1);
        let mut c = DMatrix::zeros(2, 6);
        let mut d = DMatrix::zeros(2, 1);
        // ξ' = A1F ξ + B1 Q1 r ;  q2 = g2 (r − ξ_0)
        a.view_mut((0, 0), (2, 2)).copy_from(&a1);
        b[(1, 0)] = k1 * q1;
        // η1' = A1F η1 + B1 Q1 r ; u1 = Q1 r − F1 η1     (D1 Q1 r)
        a.view_mut((2, 2), (2, 2)).copy_from(&a1);
        b[(3, 0)] = k1 * q1;
        c[(0, 2)] = -f1[0];
        c[(0, 3)] = -f1[1];
        d[(0, 0)] = q1;
        // η2' = A2F η2 + B2 q2 ; u2 = q2 − F2 η2         (D2 Q2 r)
        a.view_mut((4, 4), (2, 2)).copy_from(&a2);
        b[(5, 0)] = k2 * g2;
        a[(5, 0)] = -k2 * g2;
        c[(1, 0)] = -g2;
        c[(1, 4)] = -f2[0];
        c[(1, 5)] = -f2[1];
        d[(1, 0)] = g2;
        Ok(StateSpace::new(a, b, c, d)?)
    }

    /// Peak `|u₂|` (V) of the ideal (unsaturated, LTI) response to a step of `step_um` µm,
    /// from the exact ZOH step response of [`Self::reference_to_input`] on a 2 µs grid over
    /// 0.1 s. With the biproper `D₂Q₂` the jump at `t = 0⁺` (`γ r/N₂(0)`) is included.
    pub fn u2_step_peak(&self, step_um: f64) -> Result<f64, DcfError> {
        let sys = self.reference_to_input()?;
        let dt = 2e-6;
        let gd = c2d::zoh(&sys, dt)?;
        let n = gd.order();
        let mut x = DMatrix::<f64>::zeros(n, 1);
        let mut peak: f64 = 0.0;
        let u = DMatrix::from_element(1, 1, step_um);
        for _ in 0..50_000 {
            let y = gd.c() * &x + gd.d() * &u;
            peak = peak.max(y[(1, 0)].abs());
            x = gd.a() * &x + gd.b() * &u;
        }
        Ok(peak)
    }

    /// γ search of eqs. (36)–(37): the largest `γ ∈ [0, 1]` with `‖T_yr‖∞ ≤ tyr_max` and
    /// peak `|u₂| ≤ u2_max` V for a step of `step_um` µm (the PA range, 15 µm). Scans γ in
    /// steps of 0.02 and bisects the first infeasible cell to 1e-4. `None` if even γ = 0
    /// is infeasible.
    pub fn gamma_search(
        &self,
        tyr_max: f64,
        u2_max: f64,
        step_um: f64,
    ) -> Result<Option<f64>, DcfError> {
        let feasible = |g: f64| self.gamma_feasible(g, tyr_max, u2_max, step_um);
        if !feasible(0.0)? {
            return Ok(None);
        }
        let mut lo = 0.0;
        for i in 1..=50 {
            let g = f64::from(i) * 0.02;
            if feasible(g)? {
                lo = g;
            } else {
                return last_feasible(lo, g, feasible).map(Some);
            }
        }
        Ok(Some(lo))
    }

    /// Whether `γ = g` meets eq. (36) (`‖T_yr‖∞ ≤ tyr_max`) and eq. (37) (peak `|u₂| ≤
    /// u2_max` V for a step of `step_um` µm).
    fn gamma_feasible(
        &self,
        g: f64,
        tyr_max: f64,
        u2_max: f64,
        step_um: f64,
    ) -> Result<bool, DcfError> {
        let d = self.with_gamma(g)?;
        Ok(d.tyr_peak().0 <= tyr_max && d.u2_step_peak(step_um)? <= u2_max)
    }

    /// Discrete loop `L_d = −G_zoh(e^{jωT}) K₂(j (2/T) tan(ωT/2))` at `f_hz`: the plant by
    /// exact ZOH at `ts`, the controller by Tustin (what the run-time controller implements).
    pub fn discrete_loop(&self, f_hz: f64, ts: f64, gz: &diso_plant::DiscreteSs) -> Complex<f64> {
        let wt = core::f64::consts::TAU * f_hz * ts;
        let s = Complex::new(0.0, 2.0 / ts * (0.5 * wt).tan());
        let k2 = self.loops(s).k2;
        let g = gz.response_matrix(wt);
        -(g[(0, 0)] * k2[(0, 0)] + g[(0, 1)] * k2[(1, 0)])
    }

    /// Margins of the sampled loop (ZOH plant, Tustin controller) at `ts`.
    pub fn discrete_margins(&self, ts: f64) -> Result<Margins, DcfError> {
        let gz = c2d::zoh(&self.plant.state_space()?, ts)?;
        let resp =
            FnResponse(|wt: f64| self.discrete_loop(wt / (core::f64::consts::TAU * ts), ts, &gz));
        Ok(analysis::margins(&resp, 1.0 / ts))
    }
}

/// `max |h(f)|` over a log grid `[lo, hi]` Hz (`per_decade` points per decade), refined by a
/// parabola in log f through the best point and its neighbours. `(peak, at_hz)`.
pub fn peak_abs(
    h: impl Fn(f64) -> Complex<f64>,
    lo: f64,
    hi: f64,
    per_decade: usize,
) -> (f64, f64) {
    let decades = (hi / lo).log10();
    let n = ((decades * per_decade as f64).ceil() as usize).max(2);
    let f = |i: usize| lo * 10f64.powf(decades * i as f64 / n as f64);
    let (bi, bv) = grid_max(&h, f, n);
    if bi == 0 || bi == n {
        return (bv, f(bi));
    }
    let off = parabola_vertex_offset(h(f(bi - 1)).norm(), bv, h(f(bi + 1)).norm());
    let fx = lo * 10f64.powf(decades * (bi as f64 + off) / n as f64);
    let vx = h(fx).norm();
    if vx > bv {
        (vx, fx)
    } else {
        (bv, f(bi))
    }
}

/// Bisects `[lo, hi]` (`lo` feasible, `hi` not) to a width of 1e-4: the largest feasible
/// point found.
fn last_feasible(
    mut lo: f64,
    mut hi: f64,
    feasible: impl Fn(f64) -> Result<bool, DcfError>,
) -> Result<f64, DcfError> {
    while hi - lo > 1e-4 {
        let mid = 0.5 * (lo + hi);
        if feasible(mid)? {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(lo)
}

/// The index `i ∈ 0..=n` of the largest `|h(f(i))|` (the first one on ties) and that value.
fn grid_max(h: impl Fn(f64) -> Complex<f64>, f: impl Fn(usize) -> f64, n: usize) -> (usize, f64) {
    let (mut bi, mut bv) = (0, f64::NEG_INFINITY);
    for i in 0..=n {
        let v = h(f(i)).norm();
        if v > bv {
            bv = v;
            bi = i;
        }
    }
    (bi, bv)
}

/// The vertex of the parabola through `(−1, y0)`, `(0, y1)`, `(1, y2)` as an offset from 0, in
/// grid steps (0 if the parabola does not open downwards).
fn parabola_vertex_offset(y0: f64, y1: f64, y2: f64) -> f64 {
    let den = y0 - 2.0 * y1 + y2;
    if den < 0.0 {
        0.5 * (y0 - y2) / den
    } else {
        0.0
    }
}
