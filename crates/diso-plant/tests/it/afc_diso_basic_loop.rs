//! Closed-loop stability of the AFC-DISO basic loop (Section III) from eigenvalues:
//! `L = P_lp C_lp + P_up C_up`, `C_lp = C_mlp N_lp`, `C_up = C_mup N_up`, unity feedback.
//!
//! Paper errata used (see `papers/README.md`): the notches are a cascade, not a sum;
//! eq. (6)'s last denominator term is `−0.33 z^-3`; eq. (4) has an exact cancellation at
//! `z = 1`, removed with `minreal` so no hidden mode sits on the unit circle.
#![allow(clippy::unwrap_used)]

use diso_plant::notch::matched_notch;
use diso_plant::presets::afc_diso::{
    lower_piezo, upper_piezo, C_MLP_DEN, C_MLP_NUM, C_MUP_DEN, C_MUP_NUM, LOWER_NOTCHES_TABLE3A,
    TS, UPPER_NOTCHES_TABLE4A,
};
use diso_plant::{DiscreteSs, DiscreteTf};

fn controller(main: DiscreteTf, notches: &[(f64, f64, f64); 4]) -> DiscreteSs {
    let mut c = DiscreteSs::from_tf(&main);
    for &(f0, zn, zd) in notches {
        let n = matched_notch(1.0 / TS, f0, zn, zd).unwrap();
        c = c.series(&DiscreteSs::from_biquad(&n, TS).unwrap()).unwrap();
    }
    c
}

#[test]
fn basic_loop_with_zoh_plants_is_closed_loop_stable() {
    let c_mlp = DiscreteTf::new(C_MLP_NUM.to_vec(), C_MLP_DEN.to_vec(), TS)
        .unwrap()
        .minreal()
        .unwrap();
    let c_mup = DiscreteTf::new(C_MUP_NUM.to_vec(), C_MUP_DEN.to_vec(), TS).unwrap();
    c_mup.check_stable().unwrap();
    let c_lp = controller(c_mlp, &LOWER_NOTCHES_TABLE3A);
    let c_up = controller(c_mup, &UPPER_NOTCHES_TABLE4A);
    let p_lp = lower_piezo().c2d_zoh(TS).unwrap();
    let p_up = upper_piezo().c2d_zoh(TS).unwrap();
    let l = c_lp
        .series(&p_lp)
        .unwrap()
        .parallel(&c_up.series(&p_up).unwrap())
        .unwrap();
    let t = l.unity_feedback().unwrap();
    let rho = t.max_pole_magnitude();
    println!("closed-loop spectral radius {rho:.6}, order {}", t.order());
    assert!(rho < 1.0, "closed-loop spectral radius {rho}");
    // the integrator of C_mlp (z = 1) is an open-loop pole; closing the loop moves it inside
    assert!(l.max_pole_magnitude() > 0.999_999);
}
