//! The C helpers of `P.c` (section, cascade, clamp, anti-windup, oscillator, bank tick), each
//! the C twin of one afc-core function, written once with `@` for the prefix.

use super::header::f32_lit;

/// A C `float` literal of `v`.
pub fn lit(v: f32) -> String {
    format!("{}f", f32_lit(v))
}

/// `afc_core::afc::Oscillator`'s `f32` kernel on `|x| ≤ π/4`: `sin x ≈ x + x u (S1 + u (S2 +
/// u S3))`, `cos x ≈ 1 + u (C1 + u (C2 + u (C3 + u C4)))`, `u = x²` (its minimax fit; each
/// constant rounded to `f32` as the Rust kernel does).
const SIN_COEFFS: [f64; 3] = [
    -0.166_666_546_095_485_1,
    0.008_332_160_761_855_693,
    -0.000_195_152_831_916_992_7,
];
/// See [`SIN_COEFFS`].
const COS_COEFFS: [f64; 4] = [
    -0.499_999_997_251_082_8,
    0.041_666_623_324_349_6,
    -0.001_388_676_379_449_875_5,
    2.439_045_071_297_451_3e-5,
];

/// `(token that shows a use, C text)` of every helper, dependencies first.
pub fn helpers(cmsis: bool) -> Vec<(&'static str, String)> {
    let section = if cmsis {
        "/* One section as arm_biquad_cascade_df2T_f32 computes it, k = {b0, b1, b2, -a1, -a2}: the\n \
         * values of afc_core::Biquad::process_unchecked (x + (-a) y is x - a y exactly). */\n\
         static float @_section(const float *k, float *r, float x)\n{\n    \
         const float y = k[0] * x + r[0];\n    \
         r[0] = (k[1] * x + r[1]) + k[3] * y;\n    \
         r[1] = k[2] * x + k[4] * y;\n    return y;\n}\n"
    } else {
        "/* One section, transposed direct form II (afc_core::Biquad::process_unchecked), k = {b0, b1, b2, a1, a2},\n \
         * r = {s1, s2}. */\n\
         static float @_section(const float *k, float *r, float x)\n{\n    \
         const float y = r[0] + k[0] * x;\n    \
         r[0] = (r[1] + k[1] * x) - k[3] * y;\n    \
         r[1] = k[2] * x - k[4] * y;\n    return y;\n}\n"
    };
    let [s1, s2, s3] = SIN_COEFFS.map(|v| lit(v as f32));
    let [c1, c2, c3, c4] = COS_COEFFS.map(|v| lit(v as f32));
    vec![
        (
            "@_finite(",
            "/* x is neither NaN nor infinite (no library call). */\n\
             static int @_finite(float x)\n{\n    return (x - x) == 0.0f;\n}\n"
                .into(),
        ),
        ("@_section(", section.into()),
        (
            "@_cascade(",
            "/* n sections in order (afc_core::SosCascade::process_unchecked_summing): x in, the last output out,\n \
             * each section's new s1 + s2 added to *sum (the tick's one finiteness check). */\n\
             static float @_cascade(const float *k, float *r, uint32_t n, float x, float *sum)\n{\n    \
             uint32_t i;\n    for (i = 0u; i < n; ++i) {\n        \
             x = @_section(k + 5u * i, r + 2u * i, x);\n        \
             *sum = *sum + (r[2u * i] + r[2u * i + 1u]);\n    }\n    return x;\n}\n"
                .into(),
        ),
        (
            "@_register_sum(",
            "/* sum + the s1 + s2 of each of n sections, in order (afc_core::SosCascade::process_unchecked_summing's\n \
             * sum: the tick's one finiteness check). */\n\
             static float @_register_sum(const float *r, uint32_t n, float sum)\n{\n    \
             uint32_t i;\n    for (i = 0u; i < n; ++i) {\n        \
             sum = sum + (r[2u * i] + r[2u * i + 1u]);\n    }\n    return sum;\n}\n"
                .into(),
        ),
        (
            "@_copy(",
            "static void @_copy(float *to, const float *from, uint32_t n)\n{\n    \
             uint32_t i;\n    for (i = 0u; i < n; ++i) {\n        to[i] = from[i];\n    }\n}\n"
                .into(),
        ),
        (
            "@_zero(",
            "static void @_zero(float *r, uint32_t n)\n{\n    \
             uint32_t i;\n    for (i = 0u; i < n; ++i) {\n        r[i] = 0.0f;\n    }\n}\n"
                .into(),
        ),
        (
            "@_clamp(",
            "/* afc_core::Saturation::process: a NaN gives nan_value, anything else is clamped to [lo, hi]. */\n\
             static float @_clamp(float v, float lo, float hi, float nan_value)\n{\n    \
             if (v != v) {\n        return nan_value;\n    }\n    \
             if (v < lo) {\n        return lo;\n    }\n    \
             if (v > hi) {\n        return hi;\n    }\n    return v;\n}\n"
                .into(),
        ),
        (
            "@_zero_input(",
            "/* The output of n sections for x = 0 from registers r, r unchanged\n \
             * (afc_core::SosCascade::zero_input_output). */\n\
             static float @_zero_input(const float *k, const float *r, uint32_t n)\n{\n    \
             float t[2];\n    float y = 0.0f;\n    uint32_t i;\n    \
             for (i = 0u; i < n; ++i) {\n        t[0] = r[2u * i];\n        t[1] = r[2u * i + 1u];\n        \
             y = @_section(k + 5u * i, t, y);\n    }\n    return y;\n}\n"
                .into(),
        ),
        (
            "@_winds_up(",
            "/* Conditional integration (afc_core::miso, anti-windup): in a clipped tick the controller\n \
             * keeps its old registers when the new ones would push the next command further past the\n \
             * violated limit (past = v - u > 0 above the maximum). */\n\
             static int @_winds_up(const float *k, const float *next, const float *old, uint32_t n, float past)\n{\n    \
             const float drift = @_zero_input(k, next, n) - @_zero_input(k, old, n);\n    \
             return drift * past > 0.0f;\n}\n"
                .into(),
        ),
        (
            "@_afc_bank ",
            "/* An AFC bank's constants (afc_core::afc::AfcBank): channels at harmonics h of a period of\n \
             * M samples, reached from the base phasor by rotations with the gap phasor. */\n\
             typedef struct {\n    \
             const float *learning;       /* {lambda cos theta, lambda sin theta} per channel */\n    \
             const uint16_t *rotations;   /* gap-phasor rotations before each channel */\n    \
             uint32_t channels;\n    \
             uint32_t period;             /* M, samples */\n    \
             uint32_t base_step;          /* harmonic of the base oscillator */\n    \
             uint32_t gap_step;           /* harmonic of the gap oscillator (gap_phasor 2) */\n    \
             int gap_phasor;              /* 0: the base phasor, 1: its square, 2: its own oscillator */\n    \
             float rad_per_quarter_count; /* pi/(2M), rad per 1/(4M) turn */\n} @_afc_bank;\n"
                .into(),
        ),
        (
            "@_advance(",
            "/* count <- (count + step) mod M, exact: the phase never drifts\n \
             * (afc_core::afc::Oscillator::advance). */\n\
             static uint32_t @_advance(uint32_t count, uint32_t step, uint32_t period)\n{\n    \
             const uint32_t next = count + step;\n    return next >= period ? next - period : next;\n}\n"
                .into(),
        ),
        (
            "@_phasor(",
            format!(
                "/* (cos, sin) of count/M turns (afc_core::afc::Oscillator::phasor): exact quadrant reduction\n \
                 * in integers, x = r pi/(2M) with |x| <= pi/4, minimax polynomials, quadrant rotation. */\n\
                 static void @_phasor(uint32_t count, uint32_t period, float rad_per_quarter_count, float *c, float *s)\n{{\n    \
                 const uint32_t q = ((count * 8u + period) >> 1) / period;\n    \
                 const uint32_t four_c = count * 4u;\n    \
                 const uint32_t qm = q * period;\n    \
                 const int32_t r = four_c >= qm ? (int32_t)(four_c - qm) : -(int32_t)(qm - four_c);\n    \
                 const float x = (float)r * rad_per_quarter_count;\n    \
                 const float u = x * x;\n    \
                 const float sx = x + x * u * ({s1} + u * ({s2} + u * {s3}));\n    \
                 const float cx = 1.0f + u * ({c1} + u * ({c2} + u * ({c3} + u * {c4})));\n    \
                 switch (q & 3u) {{\n    \
                 case 0u:\n        *c = cx;\n        *s = sx;\n        break;\n    \
                 case 1u:\n        *c = -sx;\n        *s = cx;\n        break;\n    \
                 case 2u:\n        *c = -cx;\n        *s = -sx;\n        break;\n    \
                 default:\n        *c = sx;\n        *s = -cx;\n        break;\n    }}\n}}\n"
            ),
        ),
        (
            "@_afc_tick(",
            "/* One tick of a bank (afc_core::afc::AfcBank::process_unchecked, every channel enabled): per\n \
             * channel, learn from e (eqs. (12)-(13), if learn) then output (eq. (11)); the outputs\n \
             * summed; the phases advanced. */\n\
             static float @_afc_tick(const @_afc_bank *b, float *pq, uint32_t *phase, uint32_t *gap_phase, float e, int learn)\n{\n    \
             float c, s, cg, sg;\n    float u = 0.0f;\n    uint32_t i, r;\n    \
             @_phasor(*phase, b->period, b->rad_per_quarter_count, &c, &s);\n    \
             if (b->gap_phasor == 0) {\n        cg = c;\n        sg = s;\n    \
             } else if (b->gap_phasor == 1) {\n        cg = c * c - s * s;\n        sg = (c + c) * s;\n    \
             } else {\n        @_phasor(*gap_phase, b->period, b->rad_per_quarter_count, &cg, &sg);\n    }\n    \
             for (i = 0u; i < b->channels; ++i) {\n        \
             for (r = 0u; r < b->rotations[i]; ++r) {\n            \
             const float rc = c * cg - s * sg;\n            s = s * cg + c * sg;\n            c = rc;\n        }\n        \
             if (learn) {\n            \
             const float lc = b->learning[2u * i];\n            \
             const float ls = b->learning[2u * i + 1u];\n            \
             pq[2u * i] = pq[2u * i] + e * (lc * c - ls * s);\n            \
             pq[2u * i + 1u] = pq[2u * i + 1u] + e * (lc * s + ls * c);\n        }\n        \
             u = u + pq[2u * i] * c + pq[2u * i + 1u] * s;\n    }\n    \
             *phase = @_advance(*phase, b->base_step, b->period);\n    \
             if (b->gap_phasor == 2) {\n        *gap_phase = @_advance(*gap_phase, b->gap_step, b->period);\n    }\n    \
             return u;\n}\n"
                .into(),
        ),
    ]
}
