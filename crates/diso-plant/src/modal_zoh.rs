//! Fast, exact simulation form of a ZOH-discretized modal sum: one 2-state block per mode.
//!
//! `x_i[k+1] = A_i x_i[k] + B_i u[k]`, `y[k] = Σ_i C_i x_i[k]` with `(A_i, B_i)` the exact ZOH
//! of mode `i`'s scaled block (the same [`c2d`](crate::c2d) rule and code as
//! [`ModalSum::c2d_zoh`], so the model *is* that `DiscreteSs`, only stored as 2×2 blocks
//! instead of a dense `DMatrix`). A tick costs `~8·modes` multiply-adds and never allocates.
//!
//! **Timing.** A modal sum is strictly proper and ZOH keeps `D = 0`, so `y[k] = C x[k]`
//! depends on the inputs up to `u[k−1]` only: the hold's one-sample delay. In a sampled loop,
//! read `y[k]` with [`ModalZohPlant::output`], compute the controller's `u[k]` from it, then
//! call [`ModalZohPlant::step`]`(state, u[k])`, which returns the same `y[k]` and advances the
//! state to `x[k+1]`.

use crate::c2d::zoh_block;
use crate::error::{sample_time, PlantError};
use crate::modal::ModalSum;
use afc_core::{FilterError, FrequencyResponse};
use num_complex::Complex;

/// One mode's ZOH block: `x⁺ = a x + b u`, `y = c·x` (`a` row-major 2×2).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ModalZohBlock<F> {
    /// `A_d = e^{A T}`, row-major
    pub a: [[F; 2]; 2],
    /// `B_d = ∫_0^T e^{Aτ} dτ B`
    pub b: [F; 2],
    /// `C` (output row), output unit per state unit
    pub c: [F; 2],
}

/// A ZOH-discretized modal sum as a sum of 2-state blocks (module docs), coefficients in `F`
/// (computed in `f64`, then rounded to `F`: use `f32` to study single-precision runs).
#[derive(Clone, Debug, PartialEq)]
pub struct ModalZohPlant<F> {
    blocks: Vec<ModalZohBlock<F>>,
    ts: f64,
}

/// State of a [`ModalZohPlant`]: one `[x1, x2]` per mode. Create it with
/// [`ModalZohPlant::zero_state`] (its size must match the plant); reset by assigning a new
/// zero state or calling [`ModalZohState::reset`].
#[derive(Clone, Debug, PartialEq)]
pub struct ModalZohState<F> {
    x: Vec<[F; 2]>,
}

impl<F: afc_core::Sample> ModalZohState<F> {
    /// The per-mode states `[x1, x2]` (scaled as in [`ModalSum::to_state_space`]).
    pub fn blocks(&self) -> &[[F; 2]] {
        &self.x
    }

    /// Sets every state to zero (no allocation).
    pub fn reset(&mut self) {
        self.x.iter_mut().for_each(|x| *x = [F::zero(); 2]);
    }
}

fn cast<F: afc_core::Sample>(v: f64) -> Result<F, PlantError> {
    F::from(v)
        .filter(|x| x.is_finite())
        .ok_or(PlantError::Filter(FilterError::NotRepresentable {
            value: v,
        }))
}

impl<F: afc_core::Sample> ModalZohPlant<F> {
    /// Exact ZOH of `g` at sample time `ts` (s), mode by mode.
    ///
    /// Rejects `ts ≤ 0` or non-finite, and a coefficient not representable in `F`.
    ///
    /// ```
    /// use afc_core::FrequencyResponse;
    /// use diso_plant::{presets::afc_diso, ModalZohPlant};
    /// let g = afc_diso::upper_piezo().mass_loaded(0.2)?;
    /// let plant = ModalZohPlant::<f64>::new(&g, afc_diso::TS)?;
    /// let mut x = plant.zero_state();
    /// let y0 = plant.step(&mut x, 1.0); // y[0] = C x[0] = 0: the ZOH delay
    /// assert_eq!(y0, 0.0);
    /// assert!(plant.output(&x) > 0.0); // y[1] = C B_d u[0]
    /// assert!((plant.freq_response(0.0) - g.dc_gain()).norm() < 1e-12 * g.dc_gain());
    /// # Ok::<(), diso_plant::PlantError>(())
    /// ```
    pub fn new(g: &ModalSum, ts: f64) -> Result<Self, PlantError> {
        sample_time(ts)?;
        let blocks = g
            .modes()
            .iter()
            .map(|m| {
                let (ad, bd, c) = zoh_block(m, ts);
                Ok(ModalZohBlock {
                    a: [
                        [cast(ad[(0, 0)])?, cast(ad[(0, 1)])?],
                        [cast(ad[(1, 0)])?, cast(ad[(1, 1)])?],
                    ],
                    b: [cast(bd[(0, 0)])?, cast(bd[(1, 0)])?],
                    c: [cast(c[(0, 0)])?, cast(c[(0, 1)])?],
                })
            })
            .collect::<Result<Vec<_>, PlantError>>()?;
        Ok(Self { blocks, ts })
    }

    /// The per-mode blocks, in the order of [`ModalSum::modes`].
    pub fn blocks(&self) -> &[ModalZohBlock<F>] {
        &self.blocks
    }

    /// Sample time, s.
    pub fn ts(&self) -> f64 {
        self.ts
    }

    /// Number of states (2 per mode).
    pub fn order(&self) -> usize {
        2 * self.blocks.len()
    }

    /// A zero state sized for this plant.
    pub fn zero_state(&self) -> ModalZohState<F> {
        ModalZohState {
            x: vec![[F::zero(); 2]; self.blocks.len()],
        }
    }

    /// `y[k] = C x[k]` (no feedthrough; see the module docs on timing).
    #[inline]
    pub fn output(&self, state: &ModalZohState<F>) -> F {
        self.blocks
            .iter()
            .zip(&state.x)
            .fold(F::zero(), |y, (blk, x)| {
                y + blk.c[0] * x[0] + blk.c[1] * x[1]
            })
    }

    /// One tick: returns `y[k] = C x[k]`, then sets `x[k+1] = A x[k] + B u[k]`. No allocation.
    /// `state` must come from [`zero_state`](Self::zero_state) of this plant (a state with
    /// fewer blocks leaves the missing modes out).
    #[inline]
    pub fn step(&self, state: &mut ModalZohState<F>, u: F) -> F {
        let mut y = F::zero();
        for (blk, x) in self.blocks.iter().zip(state.x.iter_mut()) {
            let [x0, x1] = *x;
            y = y + blk.c[0] * x0 + blk.c[1] * x1;
            *x = [
                blk.a[0][0] * x0 + blk.a[0][1] * x1 + blk.b[0] * u,
                blk.a[1][0] * x0 + blk.a[1][1] * x1 + blk.b[1] * u,
            ];
        }
        y
    }
}

impl<F: afc_core::Sample> FrequencyResponse<F> for ModalZohPlant<F> {
    /// `Σ_i C_i (zI − A_i)^-1 B_i` at `z = e^{jωT}` (closed-form 2×2 inverse per mode).
    fn freq_response(&self, omega_t: F) -> Complex<F> {
        let z = Complex::from_polar(F::one(), omega_t);
        let re = |v: F| Complex::new(v, F::zero());
        self.blocks
            .iter()
            .fold(Complex::new(F::zero(), F::zero()), |acc, blk| {
                let [[a00, a01], [a10, a11]] = blk.a;
                let [b0, b1] = blk.b;
                let det = (z - re(a00)) * (z - re(a11)) - re(a01 * a10);
                let v0 = (z - re(a11)) * b0 + re(a01 * b1);
                let v1 = re(a10 * b0) + (z - re(a00)) * b1;
                acc + (v0 * blk.c[0] + v1 * blk.c[1]) / det
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::presets::afc_diso;
    use nalgebra::DMatrix;

    /// The step response equals the ZOH of the whole modal sum (one 10×10 matrix exponential
    /// of `[[A, B], [0, 0]]T`, simulated with dense matrices) to 1e-12 over 2000 samples.
    #[test]
    fn step_response_equals_dense_zoh_of_the_whole_modal_sum() {
        for g in [
            afc_diso::lower_piezo(),
            afc_diso::upper_piezo(),
            afc_diso::upper_piezo().mass_loaded(0.5).unwrap(),
        ] {
            let dense = crate::c2d::zoh(&g.to_state_space(), afc_diso::TS).unwrap();
            let plant = ModalZohPlant::<f64>::new(&g, afc_diso::TS).unwrap();
            let mut s = plant.zero_state();
            let mut x = DMatrix::<f64>::zeros(dense.order(), 1);
            let (mut max_err, mut max_y) = (0.0_f64, 0.0_f64);
            for _ in 0..2000 {
                let y_ref = (dense.c() * &x)[(0, 0)];
                x = dense.a() * &x + dense.b() * 1.0;
                let y = plant.step(&mut s, 1.0);
                max_err = max_err.max((y - y_ref).abs());
                max_y = max_y.max(y_ref.abs());
            }
            println!("max |y - y_dense| = {max_err:e} (max |y| = {max_y:e})");
            assert!(max_err <= 1e-12 * max_y, "{max_err} vs {max_y}");
        }
    }

    /// The frequency response equals the continuous model's ZOH discretization
    /// ([`ModalSum::c2d_zoh`], evaluated by the resolvent) to 1e-12, and the f32 plant's to
    /// 1e-4 (relative).
    #[test]
    fn frequency_response_equals_c2d_zoh() {
        let g = afc_diso::upper_piezo();
        let plant = ModalZohPlant::<f64>::new(&g, afc_diso::TS).unwrap();
        let p32 = ModalZohPlant::<f32>::new(&g, afc_diso::TS).unwrap();
        let pd = g.c2d_zoh(afc_diso::TS).unwrap();
        for i in 0..=400 {
            let wt = core::f64::consts::PI * i as f64 / 400.0;
            let (a, b) = (pd.freq_response(wt), plant.freq_response(wt));
            assert!((a - b).norm() <= 1e-12 * a.norm(), "{wt}: {a} vs {b}");
            let c = p32.freq_response(wt as f32);
            let c = Complex::new(f64::from(c.re), f64::from(c.im));
            assert!((a - c).norm() <= 1e-4 * a.norm(), "f32 {wt}: {a} vs {c}");
        }
    }

    /// output() is y[k] before the update; step returns the same value; reset zeroes the state.
    #[test]
    fn output_step_and_reset_agree_on_timing() {
        let plant = ModalZohPlant::<f32>::new(&afc_diso::lower_piezo(), afc_diso::TS).unwrap();
        let mut s = plant.zero_state();
        assert_eq!(plant.order(), 8);
        for k in 0..50 {
            let u = (k as f32 * 0.3).sin();
            let y = plant.output(&s);
            assert_eq!(plant.step(&mut s, u), y);
        }
        s.reset();
        assert_eq!(s, plant.zero_state());
        assert!(matches!(
            ModalZohPlant::<f64>::new(&afc_diso::lower_piezo(), 0.0),
            Err(PlantError::NonPositiveSampleTime { .. })
        ));
    }
}
