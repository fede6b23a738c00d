//! The reference signal `r(k)` of a scenario's `[reference]` table.

use crate::scenario_file::{self as sf, located, ReferenceKind, Scenario, ScenarioError};

/// A `[reference]` key that its `kind` does not use is an error at that key's value, never
/// ignored (`amplitude`, `frequency_hz`, `blend` count as given when not 0).
pub fn check_reference_keys(s: &Scenario, file: &str, src: &str) -> Result<(), ScenarioError> {
    let Some(spec) = &s.reference else {
        return Ok(());
    };
    let r = spec.get_ref();
    let given = [
        ("amplitude", r.amplitude != 0.0),
        ("frequency_hz", r.frequency_hz != 0.0),
        ("blend", r.blend != 0.0),
        ("hold_samples", r.hold_samples.is_some()),
        ("seed", r.seed.is_some()),
        ("path", r.path.is_some()),
        ("column", r.column.is_some()),
        ("period_s", r.period_s.is_some()),
        ("amplitude_x", r.amplitude_x.is_some()),
        ("lines", r.lines.is_some()),
        ("points", r.points.is_some()),
    ];
    let uses: &[&str] = match r.kind {
        ReferenceKind::Zero => &[],
        ReferenceKind::Square | ReferenceKind::Sine => &["amplitude", "frequency_hz"],
        ReferenceKind::Triangle => &["amplitude", "frequency_hz", "blend"],
        ReferenceKind::Prbs => &["amplitude", "hold_samples", "seed"],
        ReferenceKind::Csv => &["path", "column"],
        // 2-axis kinds: rejected with [[actuator]] by reference_samples
        ReferenceKind::Raster | ReferenceKind::Star => return Ok(()),
    };
    match given.iter().find(|(k, g)| *g && !uses.contains(k)) {
        Some((key, _)) => Err(located(
            file,
            src,
            sf::spans::SpanIndex::new(src)
                .value(&format!("reference.{key}"))
                .unwrap_or(spec.span()),
            format!(
                "reference of kind {:?}: `{key}` does not apply to it",
                format!("{:?}", r.kind).to_lowercase()
            ),
        )),
        None => Ok(()),
    }
}

/// The reference samples `r(0..n)`.
pub fn reference_samples(
    s: &Scenario,
    file: &str,
    src: &str,
    n: usize,
) -> Result<Vec<f64>, ScenarioError> {
    let Some(spec) = &s.reference else {
        return Ok(vec![0.0; n]);
    };
    let span = spec.span();
    let r = spec.get_ref();
    let fs = *s.sample_rate_hz.get_ref();
    let fail = |m: String| located(file, src, span.clone(), m);
    check_periodic_frequency(r, fs, fail)?;
    let phase = |k: usize| (k as f64 * r.frequency_hz / fs).fract();
    let out = match r.kind {
        ReferenceKind::Zero => vec![0.0; n],
        ReferenceKind::Square => (0..n)
            .map(|k| {
                if phase(k) < 0.5 {
                    r.amplitude
                } else {
                    -r.amplitude
                }
            })
            .collect(),
        ReferenceKind::Sine => (0..n)
            .map(|k| r.amplitude * (2.0 * std::f64::consts::PI * phase(k)).sin())
            .collect(),
        ReferenceKind::Triangle => {
            if !(0.0..1.0).contains(&r.blend) {
                return Err(fail(format!(
                    "reference: blend = {}: expected 0 ≤ blend < 1",
                    r.blend
                )));
            }
            (0..n)
                .map(|k| r.amplitude * blended_triangle(phase(k), r.blend))
                .collect()
        }
        ReferenceKind::Prbs => prbs(r, n),
        ReferenceKind::Raster | ReferenceKind::Star => {
            return Err(fail(
                "reference: kind = \"raster\" / \"star\" is a 2-axis (x, y) reference; \
                 expected a [coupled] stage (an [[actuator]] stage has one output)"
                    .into(),
            ))
        }
        ReferenceKind::Csv => csv_samples(s, r, n, fail)?,
    };
    Ok(out.into_iter().map(|x| x + r.offset).collect())
}

/// A square, triangle or sine reference needs `0 < frequency_hz < fs/2`.
fn check_periodic_frequency(
    r: &sf::Reference,
    fs: f64,
    fail: impl Fn(String) -> ScenarioError,
) -> Result<(), ScenarioError> {
    let periodic = matches!(
        r.kind,
        ReferenceKind::Square | ReferenceKind::Triangle | ReferenceKind::Sine
    );
    if periodic && !(r.frequency_hz > 0.0 && r.frequency_hz < fs / 2.0) {
        return Err(fail(format!(
            "reference: frequency_hz = {}: expected 0 < f < fs/2",
            r.frequency_hz
        )));
    }
    Ok(())
}

/// `n` samples of `±amplitude` from a 16-bit maximal-length LFSR (seed `seed`, default 1),
/// each level held `hold_samples` (default 1) samples.
fn prbs(r: &sf::Reference, n: usize) -> Vec<f64> {
    let hold = r.hold_samples.unwrap_or(1).max(1);
    let mut lfsr: u16 = r.seed.map_or(1, |s| (s as u16).max(1));
    let mut v = Vec::with_capacity(n);
    let mut level = r.amplitude;
    for k in 0..n {
        if k % hold == 0 {
            // x^16 + x^14 + x^13 + x^11 + 1 (maximal length, period 65535)
            let bit = (lfsr ^ (lfsr >> 2) ^ (lfsr >> 3) ^ (lfsr >> 5)) & 1;
            lfsr = (lfsr >> 1) | (bit << 15);
            level = if lfsr & 1 == 1 {
                r.amplitude
            } else {
                -r.amplitude
            };
        }
        v.push(level);
    }
    v
}

/// `n` samples of column `column` (default 0) of the CSV file `path` (relative to the
/// scenario file; a header line is skipped), the last value held to `n` samples; `fail`
/// locates an error.
fn csv_samples(
    s: &Scenario,
    r: &sf::Reference,
    n: usize,
    fail: impl Fn(String) -> ScenarioError,
) -> Result<Vec<f64>, ScenarioError> {
    let Some(p) = &r.path else {
        return Err(fail("reference: kind = \"csv\" needs `path`".into()));
    };
    let path = s.base_dir.join(p);
    let text = std::fs::read_to_string(&path)
        .map_err(|e| fail(format!("reference: cannot read {}: {e}", path.display())))?;
    let col = r.column.unwrap_or(0);
    let mut v = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let cell = line.split(',').nth(col).unwrap_or("").trim();
        match cell.parse::<f64>() {
            Ok(x) => v.push(x),
            Err(_) if i == 0 => {} // header
            Err(_) => {
                return Err(fail(format!(
                    "reference: {}:{}: column {col} is not a number",
                    path.display(),
                    i + 1
                )))
            }
        }
    }
    let last = v.last().copied().unwrap_or(0.0);
    v.resize(n.max(v.len()), last);
    v.truncate(n);
    Ok(v)
}

/// A unit triangle (`+1` at phase 0.25, `−1` at 0.75, 0 at 0) whose corners are parabolic
/// blends: the velocity ramps linearly over `blend` of each half period around each vertex
/// (trapezoidal velocity), then the result is scaled to peak 1.
pub fn blended_triangle(phase: f64, blend: f64) -> f64 {
    // velocity profile over one period; integrate analytically sampled at 4096 points
    let vel = |p: f64| {
        let w = blend * 0.5; // half-period fraction → period fraction
        let tri = |x: f64| {
            // signed distance to the vertex at 0.25 (+→−) and 0.75 (−→+)
            if w <= 0.0 {
                return if (0.25..0.75).contains(&x) { -1.0 } else { 1.0 };
            }
            let d1 = x - 0.25;
            let d2 = x - 0.75;
            if d1.abs() < w / 2.0 {
                -2.0 * d1 / w
            } else if d2.abs() < w / 2.0 {
                2.0 * d2 / w
            } else if !(0.25..0.75).contains(&x) {
                1.0
            } else {
                -1.0
            }
        };
        tri(p)
    };
    // numerical integral from 0 to phase (midpoint rule), normalized by the integral to 0.25
    let integ = |to: f64| {
        let m = 2048;
        let h = to / m as f64;
        (0..m).map(|i| vel((i as f64 + 0.5) * h)).sum::<f64>() * h
    };
    let peak = integ(0.25);
    if peak == 0.0 {
        0.0
    } else {
        integ(phase) / peak
    }
}
