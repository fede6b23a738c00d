//! Prints the matched-z notch coefficients of Tables 3a/4a (AFC-DISO paper) at Ts = 0.5 ms
//! beside the printed Tables 3b/4b.
//!
//! `cargo run -p diso-plant --example afc_diso_notch_table`

use diso_plant::notch::matched_notch;
use diso_plant::presets::afc_diso::{LOWER_NOTCHES_TABLE3A, TS, UPPER_NOTCHES_TABLE4A};

const TABLE3B: [[f64; 5]; 4] = [
    [0.878, -1.64, 0.866, -1.65, 0.755],
    [0.595, -0.404, 0.566, -0.539, 0.297],
    [0.544, -0.110, 0.513, -0.284, 0.231],
    [0.718, -1.07, 0.707, -1.13, 0.486],
];
const TABLE4B: [[f64; 5]; 4] = [
    [0.719, -1.09, 0.715, -1.15, 0.493],
    [0.600, -0.373, 0.554, -0.512, 0.289],
    [0.542, -0.099, 0.511, -0.275, 0.228],
    [0.826, -1.38, 0.747, -1.41, 0.605],
];

fn main() -> Result<(), diso_plant::PlantError> {
    println!("| notch | f0 [Hz] | ζn | ζd | coef | computed | paper | diff |");
    println!("|---|---|---|---|---|---|---|---|");
    let names = ["a", "b", "c", "d", "e"];
    for (label, table_a, table_b) in [
        ("N_lp", &LOWER_NOTCHES_TABLE3A, &TABLE3B),
        ("N_up", &UPPER_NOTCHES_TABLE4A, &TABLE4B),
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
