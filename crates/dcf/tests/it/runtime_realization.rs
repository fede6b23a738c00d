//! The sparse run-time realization (`dcf::runtime`, "Sparse realization") against the dense
//! split form it replaces: every tick of closed-loop runs through both modes, the hand-over
//! and both saturations gives the dense recursion's next pre-state bit for bit, in `f32` and
//! `f64`, and the outputs are the dense formulas' values; the exported coefficients follow
//! the block structure exactly; the run-time struct holds only the structural entries.
#![allow(clippy::unwrap_used, clippy::indexing_slicing)]

use dcf::design::{DisoPlant, ExactPlant, TwoDofDesign};
use dcf::runtime::{gamma_entry_allowed, phi_entry_allowed, INPUTS, STATES};
use dcf::{DsaController, DsaState, Mode, RawCoefficients};

const TS: f64 = 2e-4;

fn raw() -> RawCoefficients {
    TwoDofDesign::paper()
        .unwrap()
        .runtime_coefficients(TS)
        .unwrap()
}

/// `Σ aᵢ bᵢ` from 0, left to right (the dense products of the reference).
fn dot<F: afc_core::Sample>(a: impl Iterator<Item = F>, b: &[F]) -> F {
    a.zip(b).fold(F::zero(), |acc, (p, &q)| acc + p * q)
}

/// The dense split form of the module docs: `x = s + Γ w` (with `ξ := x̂_LM` in mode a),
/// `s' = Φ x + Γ w`, every product over all 12 (or 4) columns.
fn dense_next<F: afc_core::Sample>(
    raw: &RawCoefficients,
    s: &[F],
    w: [F; 4],
    ptos: bool,
) -> (Vec<F>, F) {
    let f = |v: f64| F::from(v).unwrap();
    let g: Vec<F> = raw
        .gamma
        .iter()
        .map(|row| dot(row.iter().map(|&v| f(v)), &w))
        .collect();
    let mut x: Vec<F> = s.iter().zip(&g).map(|(&a, &b)| a + b).collect();
    if ptos {
        x[4] = x[0];
        x[5] = x[1];
    }
    let next = raw
        .phi
        .iter()
        .zip(&g)
        .map(|(row, &gi)| dot(row.iter().map(|&v| f(v)), &x) + gi)
        .collect();
    (next, x[1])
}

/// Runs `ticks` ticks of a step `step` (µm) on the exact plant and checks each one against
/// the dense reference. Returns the modes seen and whether each input saturated.
fn check_against_dense<F: afc_core::Sample + std::fmt::Debug>(
    ctl: &DsaController<F>,
    raw: &RawCoefficients,
    step: f64,
    ticks: usize,
) -> (bool, bool, [bool; 2]) {
    let f = |v: f64| F::from(v).unwrap();
    let mut plant = ExactPlant::new(&DisoPlant::paper(), TS, 20).unwrap();
    let mut st = DsaState::<F>::default();
    let (mut saw_ptos, mut saw_two_dof, mut sat) = (false, false, [false; 2]);
    let ptos = *ctl.ptos();
    for k in 0..ticks {
        let [y1, y2] = plant.output();
        let (r, y) = (f(step), f(y1 + y2));
        let s = *st.pre_state();
        let o = ctl.process(&mut st, (r, y));
        let is_ptos = o.mode == Mode::Ptos;
        let (next, v) = dense_next(raw, &s, [r, y, o.u1, o.u2], is_ptos);
        assert_eq!(st.pre_state().as_slice(), next.as_slice(), "tick {k}");
        assert_eq!(o.lm_velocity, v, "tick {k}");
        if is_ptos {
            // u₁ from eq. (38) with the observer velocity v = s[1] + Γ[1][y] y + Γ[1][u₁] u₁
            let v0 = s[1] + f(raw.gamma[1][1]) * y;
            let u1 = ptos.output_with_feedthrough(r - y, v0, f(raw.gamma[1][2]));
            assert_eq!((o.u1, o.u2), (u1, F::zero()), "tick {k}");
            saw_ptos = true;
        } else {
            // u = sat(C s + E w): the applied input is the fixed point (the solver's rounding)
            let u = [o.u1, o.u2];
            for i in 0..2 {
                let c = dot(raw.c[i].iter().map(|&v| f(v)), &s)
                    + f(raw.e[i][0]) * r
                    + f(raw.e[i][1]) * y
                    + f(raw.e[i][2]) * u[0]
                    + f(raw.e[i][3]) * u[1];
                let lim = f(raw.u_max[i]);
                let tol = F::epsilon() * f(64.0) * (F::one() + c.abs());
                assert!((c.max(-lim).min(lim) - u[i]).abs() <= tol, "tick {k}");
                sat[i] |= u[i].abs() == lim;
            }
            saw_two_dof = true;
        }
        let u = [o.u1.to_f64().unwrap(), o.u2.to_f64().unwrap()];
        plant.update(u, |_| 0.0);
    }
    (saw_ptos, saw_two_dof, sat)
}

/// The 1000 µm step (PTOS with u₁ saturated, hand-over, 2-DOF) and a 60 µm step forced into
/// the 2-DOF mode (u₂ saturated), in f64 and f32: every tick's next pre-state and velocity
/// equal the dense split form's bit for bit (the zeros skipped are exact, the rows are
/// summed in the same order), the PTOS command equals eq. (38) on the dense velocity, and
/// the 2-DOF command is the fixed point `u = sat(C s + E w)` to the solver's rounding.
#[test]
fn tick_equals_the_dense_split_form_bit_for_bit() {
    let raw = raw();
    let long64 = DsaController::<f64>::new(&raw, 15.0, 20.0).unwrap();
    let forced64 = DsaController::<f64>::new(&raw, 1000.0, 1000.0).unwrap();
    let long32 = DsaController::<f32>::new(&raw, 15.0, 20.0).unwrap();
    let forced32 = DsaController::<f32>::new(&raw, 1000.0, 1000.0).unwrap();
    for (ptos, two_dof, _) in [
        check_against_dense(&long64, &raw, 1000.0, 600),
        check_against_dense(&long32, &raw, 1000.0, 600),
    ] {
        assert!(ptos && two_dof, "both modes and the hand-over");
    }
    for sat in [
        check_against_dense(&forced64, &raw, 60.0, 400).2,
        check_against_dense(&forced32, &raw, 60.0, 400).2,
    ] {
        assert!(sat[1], "u2 never saturated in the forced 2-DOF run");
    }
}

/// The design exports `Φ` and `Γ` with exact zeros outside the block structure, and every
/// structural entry of the paper's design is non-zero: the pattern is exactly the design's
/// sparsity (63 of 144, 32 of 48).
#[test]
fn exported_coefficients_follow_the_block_structure_exactly() {
    let raw = raw();
    let mut nz = (0, 0);
    for i in 0..STATES {
        for j in 0..STATES {
            assert_eq!(
                raw.phi[i][j] != 0.0,
                phi_entry_allowed(i, j),
                "phi[{i}][{j}]"
            );
            nz.0 += usize::from(raw.phi[i][j] != 0.0);
        }
        for j in 0..INPUTS {
            assert_eq!(
                raw.gamma[i][j] != 0.0,
                gamma_entry_allowed(i, j),
                "gamma[{i}][{j}]"
            );
            nz.1 += usize::from(raw.gamma[i][j] != 0.0);
        }
    }
    assert_eq!(nz, (63, 32));
}

/// The run-time struct holds the tick's coefficients only: Φ's 63 structural entries (one
/// of the lags' 2×2 is the zero above the diagonal, not stored: 16 + 4 + 24 + 8 + 8 + 3),
/// Γ's 32, C (24), E (8), the observer output row and its Γ product (4 + 3), the limits
/// (2), the PTOS's six tick constants, the two thresholds, and a flag: 144 floats + 4 B.
#[test]
fn runtime_struct_holds_only_the_tick_coefficients() {
    let floats = (16 + 4 + 24 + 8 + 8 + 3) + 32 + 24 + 8 + (4 + 3) + 2 + 6 + 2;
    assert_eq!(floats, 144);
    assert_eq!(std::mem::size_of::<DsaController<f32>>(), 4 * floats + 4);
    assert_eq!(std::mem::size_of::<DsaController<f64>>(), 8 * floats + 8);
}
