//! Prints the matched-z notch coefficients of Tables 3a/4a (AFC-DISO paper) at Ts = 0.5 ms
//! beside the printed Tables 3b/4b.
//!
//! `cargo run -p diso-plant --example afc_diso_notch_table`

use diso_plant::notch::matched_notch;
use diso_plant::presets::afc_diso::{
    LOWER_NOTCHES_TABLE3A, LOWER_NOTCHES_TABLE3B, TS, UPPER_NOTCHES_TABLE4A, UPPER_NOTCHES_TABLE4B,
};

fn main() -> Result<(), diso_plant::PlantError> {
    println!("| notch | f0 [Hz] | ζn | ζd | coef | computed | paper | diff |");
    println!("|---|---|---|---|---|---|---|---|");
    let names = ["a", "b", "c", "d", "e"];
    for (label, table_a, table_b) in [
        ("N_lp", &LOWER_NOTCHES_TABLE3A, &LOWER_NOTCHES_TABLE3B),
        ("N_up", &UPPER_NOTCHES_TABLE4A, &UPPER_NOTCHES_TABLE4B),
    ] {
        for (i, (&(f0, zn, zd), paper)) in table_a.iter().zip(table_b.iter()).enumerate() {
            let n = matched_notch(1.0 / TS, f0, zn, zd)?;
            let (b, a) = (n.b(), n.a());
            let got = [b[0], b[1], b[2], a[1], a[2]];
            for j in 0..5 {
                println!(
                    "| {label}{} | {f0} | {zn} | {zd} | n_{} | {:.4} | {} | {:+.4} |",
                    i + 1,
                    names[j],
                    got[j],
                    paper[j],
                    got[j] - paper[j]
                );
            }
        }
    }
    Ok(())
}
