//! `hysteresis::TABLE_I` (crates/hysteresis/src/table_i.rs) is generated from
//! `scenarios/hysteresis.toml`; this test fails when it is out of date
//! (`cargo run -p papers --bin sourcegen` rewrites it).

use papers::sourcegen::{self, hysteresis as gen};

#[test]
fn table_i_is_generated_from_the_scenario_file() {
    let text = gen::generate_table_i().unwrap();
    assert!(text.starts_with(sourcegen::HEADER));
    sourcegen::check(gen::TABLE_I_PATH, &text).unwrap();
}

/// The generated table is the file's sets, value for value, in file order (the compiled
/// `hysteresis::TABLE_I` is the checked-in copy).
#[test]
fn compiled_table_i_equals_the_file() {
    let setup = papers::hysteresis::paper_setup().unwrap();
    assert_eq!(hysteresis::TABLE_I.len(), setup.sets.len());
    for (row, set) in hysteresis::TABLE_I.iter().zip(&setup.sets) {
        assert_eq!(row.name, set.name);
        assert_eq!(row.theta, set.params.theta());
        assert_eq!(row.k, set.k);
        assert_eq!(row.params().unwrap(), set.params);
    }
}

/// An override of the file changes the generated text (the generator reads the file, it does
/// not print constants of its own).
#[test]
fn generated_table_follows_the_file() {
    let setup = papers::hysteresis::paper_setup_with(&[(
        "hysteresis.set[0].alpha".into(),
        toml::Value::Float(3.3e-2),
    )])
    .unwrap();
    let text = gen::table_i_source(&setup);
    assert!(text.contains("theta: [0.033, 0.136, 0.00596]"), "{text}");
    assert_ne!(text, gen::generate_table_i().unwrap());
}
