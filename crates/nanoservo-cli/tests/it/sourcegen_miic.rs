//! The MIIC constants of `diso_plant::presets::miic` are generated from `scenarios/miic.toml`
//! (`papers::sourcegen::miic`): the checked-in file must be what the generator writes
//! now. `cargo run -p papers --bin sourcegen` rewrites it.

use diso_plant::presets::miic as p;
use diso_plant::ContinuousResponse;
use papers::paper_files;
use papers::sourcegen::{self, miic};
use sim_harness::stages::coupled::Setup;

#[test]
fn generated_miic_file_is_up_to_date() {
    for (path, text) in miic::generated_files().unwrap() {
        assert!(text.starts_with(sourcegen::HEADER), "{path}");
        sourcegen::check(path, &text).unwrap();
    }
}

/// The compiled-in constants are the parsed file's numbers (this checks the checked-in copy
/// against the file, not only against the generator's text), and the preset's stage and
/// controller equal the ones the scenario-file design path builds.
#[test]
fn generated_presets_equal_the_parsed_file() {
    let (s, src) = paper_files::load("miic.toml", &[]).unwrap();
    let c = s.coupled.as_ref().unwrap().get_ref();
    assert_eq!(p::TS, 1.0 / *s.sample_rate_hz.get_ref());
    let plant = c.plant_xx.get_ref();
    assert_eq!(plant.gain, Some(p::K_EQ24));
    let pairs = |v: &[(f64, f64)]| v.iter().map(|&(a, b)| [a, b]).collect::<Vec<_>>();
    assert_eq!(plant.zeros.as_deref(), Some(&pairs(&p::ZEROS_EQ24)[..]));
    assert_eq!(plant.poles.as_deref(), Some(&pairs(&p::POLES_EQ24)[..]));
    let ctl = c.controller.get_ref();
    assert_eq!(ctl.num, p::C_NUM_EQ25);
    assert_eq!(ctl.den, p::C_DEN_EQ25);
    for (name, preset) in [("primary", p::PRIMARY), ("strong", p::STRONG)] {
        let set = c.couplings[name].get_ref();
        for (t, k) in [(set.xy, preset.xy), (set.yx, preset.yx)] {
            assert_eq!(
                (t.kappa, t.f_zero_hz, t.f_pole_hz),
                (k.kappa, k.f_zero_hz, k.f_pole_hz),
                "{name}"
            );
        }
    }
    // the design path of `run`/`reproduce` builds exactly the preset's models
    let setup = Setup::from_scenario(&s, "scenarios/miic.toml", &src).unwrap();
    let preset = p::CoupledStage::new(p::PRIMARY, p::TS).unwrap();
    assert_eq!(
        (
            &setup.stage.xx,
            &setup.stage.xy,
            &setup.stage.yx,
            &setup.stage.yy
        ),
        (&preset.xx, &preset.xy, &preset.yx, &preset.yy)
    );
    assert_eq!(
        setup.controller,
        ilc::design::feedback::controller_iir::<f64>(p::TS).unwrap()
    );
    assert_eq!(setup.dc_inv[0], 1.0 / p::pxx().response_jw(0.0).re);
    // NMP_ZERO is the plant's right-half-plane zero
    assert_eq!(p::pxx().zeros().iter().filter(|z| z.re > 0.0).count(), 1);
    assert!(p::ZEROS_EQ24.contains(&(p::NMP_ZERO, 0.0)));
}
