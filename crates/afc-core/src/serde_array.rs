//! `serde` support for const-generic arrays `[T; N]` (serde itself implements its traits only
//! for `N ≤ 32`, and not for a generic `N`).
//!
//! Use as `#[serde(with = "afc_core::serde_array")]` on a `[T; N]` field with `T: Copy`. An
//! array is written as a fixed-length sequence (a JSON/TOML array of `N` values); reading
//! checks the length exactly (an error names the expected length) and allocates nothing, so
//! it works in `no_std` builds.

use core::fmt;
use core::marker::PhantomData;
use serde::de::{self, Deserialize, Deserializer, SeqAccess, Visitor};
use serde::ser::{Serialize, SerializeTuple, Serializer};

/// Writes `[T; N]` as a sequence of `N` elements.
///
/// # Errors
/// Whatever the serializer reports for an element.
pub fn serialize<S: Serializer, T: Serialize, const N: usize>(
    array: &[T; N],
    serializer: S,
) -> Result<S::Ok, S::Error> {
    let mut tuple = serializer.serialize_tuple(N)?;
    for item in array {
        tuple.serialize_element(item)?;
    }
    tuple.end()
}

struct ArrayVisitor<T, const N: usize>(PhantomData<T>);

impl<'de, T: Copy + Deserialize<'de>, const N: usize> Visitor<'de> for ArrayVisitor<T, N> {
    type Value = [T; N];

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "an array of exactly {N} elements")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<[T; N], A::Error> {
        let Some(first) = seq.next_element::<T>()? else {
            // Empty input: only valid for N == 0.
            return <[T; N]>::try_from(&[][..]).map_err(|_| de::Error::invalid_length(0, &self));
        };
        if N == 0 {
            return Err(de::Error::invalid_length(1, &self));
        }
        let mut out = [first; N];
        for (i, slot) in out.iter_mut().enumerate().skip(1) {
            *slot = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(i, &self))?;
        }
        if seq.next_element::<de::IgnoredAny>()?.is_some() {
            return Err(de::Error::invalid_length(N + 1, &self));
        }
        Ok(out)
    }
}

/// Reads a sequence of exactly `N` elements into `[T; N]`.
///
/// # Errors
/// `invalid_length` when the sequence is shorter or longer than `N`, or an element's error.
pub fn deserialize<'de, D: Deserializer<'de>, T: Copy + Deserialize<'de>, const N: usize>(
    deserializer: D,
) -> Result<[T; N], D::Error> {
    deserializer.deserialize_tuple(N, ArrayVisitor::<T, N>(PhantomData))
}

/// Up to `N` values of a fixed-capacity array, `len` of them used: written as a sequence of
/// `len` elements, read from a sequence of at most `N` (an error names the capacity). The
/// unused slots hold `T::default()`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prefix<T, const N: usize> {
    /// storage; `items[..len]` are the values
    pub items: [T; N],
    /// number of values
    pub len: usize,
}

impl<T, const N: usize> Prefix<T, N> {
    /// The used values.
    pub fn as_slice(&self) -> &[T] {
        self.items.get(..self.len).unwrap_or(&[])
    }
}

impl<T: Serialize, const N: usize> Serialize for Prefix<T, N> {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut tuple = serializer.serialize_tuple(self.len)?;
        for item in self.as_slice() {
            tuple.serialize_element(item)?;
        }
        tuple.end()
    }
}

struct PrefixVisitor<T, const N: usize>(PhantomData<T>);

impl<'de, T: Copy + Default + Deserialize<'de>, const N: usize> Visitor<'de>
    for PrefixVisitor<T, N>
{
    type Value = Prefix<T, N>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "an array of at most {N} elements")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Prefix<T, N>, A::Error> {
        let mut out = Prefix {
            items: [T::default(); N],
            len: 0,
        };
        while let Some(v) = seq.next_element::<T>()? {
            let slot = out
                .items
                .get_mut(out.len)
                .ok_or_else(|| de::Error::invalid_length(N + 1, &self))?;
            *slot = v;
            out.len += 1;
        }
        Ok(out)
    }
}

impl<'de, T: Copy + Default + Deserialize<'de>, const N: usize> Deserialize<'de> for Prefix<T, N> {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_seq(PrefixVisitor::<T, N>(PhantomData))
    }
}

/// The serialized form of a [`crate::SosCascade`]: `{"sections": [...]}` (the designed
/// sections only, the gain folded into the first), validated by
/// [`crate::SosCascade::from_sections`] on the way in. An input may also give
/// `"gain": g` (default 1), folded on the way in.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
#[serde(bound(
    serialize = "F: crate::Sample + Serialize",
    deserialize = "F: crate::Sample + Deserialize<'de>"
))]
pub struct CascadeFields<F, const N: usize> {
    /// overall gain (dimensionless, input only)
    #[serde(default = "one", skip_serializing)]
    pub gain: F,
    /// the designed sections, in processing order
    pub sections: Prefix<crate::Biquad<F>, N>,
}

fn one<F: crate::Sample>() -> F {
    F::one()
}

impl<F: crate::Sample, const N: usize> TryFrom<CascadeFields<F, N>> for crate::SosCascade<F, N> {
    type Error = crate::FilterError;
    fn try_from(f: CascadeFields<F, N>) -> Result<Self, crate::FilterError> {
        Self::from_sections(f.gain, f.sections.as_slice())
    }
}

impl<F: crate::Sample, const N: usize> From<crate::SosCascade<F, N>> for CascadeFields<F, N> {
    fn from(c: crate::SosCascade<F, N>) -> Self {
        let mut sections = Prefix {
            items: [crate::Biquad::identity(); N],
            len: c.len(),
        };
        for (d, s) in sections.items.iter_mut().zip(c.sections()) {
            *d = *s;
        }
        Self {
            gain: F::one(),
            sections,
        }
    }
}

/// The serialized form of a [`crate::Fir`]: `{"taps": [...]}`, validated by
/// [`crate::Fir::new`] on the way in.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
#[serde(bound(
    serialize = "F: crate::Sample + Serialize",
    deserialize = "F: crate::Sample + Deserialize<'de>"
))]
pub struct TapsFields<F, const N: usize> {
    /// `h_0 … h_{N-1}`
    #[serde(with = "self")]
    pub taps: [F; N],
}

impl<F: crate::Sample, const N: usize> TryFrom<TapsFields<F, N>> for crate::Fir<F, N> {
    type Error = crate::FilterError;
    fn try_from(f: TapsFields<F, N>) -> Result<Self, crate::FilterError> {
        Self::new(f.taps)
    }
}

impl<F: crate::Sample, const N: usize> From<crate::Fir<F, N>> for TapsFields<F, N> {
    fn from(f: crate::Fir<F, N>) -> Self {
        Self { taps: *f.taps() }
    }
}

/// The serialized form of a [`crate::Saturation`]: `{"min": …, "max": …}`, validated by
/// [`crate::Saturation::new`] on the way in.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct LimitFields<F> {
    /// lower limit
    pub min: F,
    /// upper limit
    pub max: F,
}

impl<F: crate::Sample> TryFrom<LimitFields<F>> for crate::Saturation<F> {
    type Error = crate::FilterError;
    fn try_from(f: LimitFields<F>) -> Result<Self, crate::FilterError> {
        Self::new(f.min, f.max)
    }
}

impl<F: crate::Sample> From<crate::Saturation<F>> for LimitFields<F> {
    fn from(s: crate::Saturation<F>) -> Self {
        let (min, max) = s.limits();
        Self { min, max }
    }
}

/// One channel's tick constants in a serialized AFC bank or channel: harmonic, `λ cos θ`,
/// `λ sin θ`, leakage `σ` and the optional amplitude limit.
#[derive(Clone, Copy, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ChannelFields<F> {
    /// harmonic `h` of the period (cycles per period)
    pub harmonic: u32,
    /// `λ cos θ`
    pub lambda_cos_theta: F,
    /// `λ sin θ`
    pub lambda_sin_theta: F,
    /// leakage `σ` (0 = none)
    pub leakage: F,
    /// amplitude limit of `√(p² + q²)` (`null`: none)
    pub max_amplitude: Option<F>,
}

impl<F: crate::Sample> ChannelFields<F> {
    fn of(harmonic: u32, l: &crate::AfcLearning<F>) -> Self {
        Self {
            harmonic,
            lambda_cos_theta: l.lambda_cos_theta(),
            lambda_sin_theta: l.lambda_sin_theta(),
            leakage: l.leakage(),
            max_amplitude: l.max_amplitude(),
        }
    }

    fn channel(&self, period: u32) -> Result<crate::AfcChannel<F>, crate::AfcError> {
        let mut l = crate::AfcLearning::new(self.lambda_cos_theta, self.lambda_sin_theta)?;
        if self.leakage != F::zero() {
            l = l.with_leakage(self.leakage)?;
        }
        if let Some(m) = self.max_amplitude {
            l = l.with_max_amplitude(m)?;
        }
        Ok(crate::AfcChannel::new(
            crate::afc::Oscillator::new(self.harmonic, period)?,
            l,
        ))
    }
}

/// The serialized form of a [`crate::AfcChannel`]: its period and [`ChannelFields`], validated
/// by the constructors on the way in.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
pub struct AfcChannelFields<F> {
    /// period `M`, samples
    pub period: u32,
    /// the channel (harmonic, learning constants, leakage, limit)
    pub channel: ChannelFields<F>,
}

impl<F: crate::Sample> TryFrom<AfcChannelFields<F>> for crate::AfcChannel<F> {
    type Error = crate::AfcError;
    fn try_from(f: AfcChannelFields<F>) -> Result<Self, crate::AfcError> {
        f.channel.channel(f.period)
    }
}

impl<F: crate::Sample> From<crate::AfcChannel<F>> for AfcChannelFields<F> {
    fn from(c: crate::AfcChannel<F>) -> Self {
        Self {
            period: c.oscillator().period(),
            channel: ChannelFields::of(c.oscillator().harmonic(), c.learning()),
        }
    }
}

/// The serialized form of a [`crate::AfcBank`]: `{"period": M, "channels": [...]}` (an empty
/// bank has no channels), validated by [`crate::AfcBank::new`] on the way in.
#[derive(Clone, Copy, Debug, serde::Serialize, serde::Deserialize)]
#[serde(bound(
    serialize = "F: crate::Sample + Serialize",
    deserialize = "F: crate::Sample + Default + Deserialize<'de>"
))]
pub struct AfcBankFields<F, const N: usize> {
    /// period `M`, samples
    pub period: u32,
    /// the channels, ascending harmonics
    pub channels: Prefix<ChannelFields<F>, N>,
}

impl<F: crate::Sample, const N: usize> TryFrom<AfcBankFields<F, N>> for crate::AfcBank<F, N> {
    type Error = crate::AfcError;
    fn try_from(f: AfcBankFields<F, N>) -> Result<Self, crate::AfcError> {
        let mut channels = [crate::AfcChannel::new(
            crate::afc::Oscillator::new(1, 3)?,
            crate::AfcLearning::new(F::one(), F::zero())?,
        ); N];
        for (slot, c) in channels.iter_mut().zip(f.channels.as_slice()) {
            *slot = c.channel(f.period)?;
        }
        Self::new(channels.get(..f.channels.len).unwrap_or(&[]))
    }
}

impl<F: crate::Sample, const N: usize> From<crate::AfcBank<F, N>> for AfcBankFields<F, N> {
    fn from(b: crate::AfcBank<F, N>) -> Self {
        let mut channels = Prefix {
            items: [ChannelFields {
                harmonic: 0,
                lambda_cos_theta: F::zero(),
                lambda_sin_theta: F::zero(),
                leakage: F::zero(),
                max_amplitude: None,
            }; N],
            len: b.len(),
        };
        for (d, (h, l)) in channels
            .items
            .iter_mut()
            .zip(b.harmonics().zip(b.channels_learning()))
        {
            *d = ChannelFields::of(h, l);
        }
        Self {
            period: b.period(),
            channels,
        }
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    extern crate std;
    use crate::{Biquad, Fir, SosCascade};
    use std::string::ToString;

    /// A 40-tap FIR (N > 32, which serde's own array impls do not cover) and a 3-section
    /// cascade survive JSON exactly (`PartialEq` on every coefficient).
    #[test]
    fn fir_with_more_than_32_taps_and_sos_cascade_round_trip_exactly() {
        let mut taps = [0.0_f64; 40];
        for (i, t) in taps.iter_mut().enumerate() {
            *t = 1.0 / (i as f64 + 3.0);
        }
        let fir = Fir::new(taps).unwrap();
        let back: Fir<f64, 40> =
            serde_json::from_str(&serde_json::to_string(&fir).unwrap()).unwrap();
        assert_eq!(back, fir);
        let bq = Biquad::new([0.5, 0.25, 0.125], [1.0, -0.5, 0.25]).unwrap();
        let sos = SosCascade::new(2.0, [bq; 3]).unwrap();
        let back: SosCascade<f64, 3> =
            serde_json::from_str(&serde_json::to_string(&sos).unwrap()).unwrap();
        assert_eq!(back, sos);
    }

    /// A sequence of the wrong length is an error naming the expected length, never a panic.
    #[test]
    fn wrong_array_length_is_an_error() {
        let short = r#"{"taps":[1.0,2.0]}"#;
        let e = serde_json::from_str::<Fir<f64, 40>>(short)
            .unwrap_err()
            .to_string();
        assert!(e.contains("exactly 40"), "{e}");
        let long = r#"{"taps":[1.0,2.0,3.0]}"#;
        assert!(serde_json::from_str::<Fir<f64, 2>>(long).is_err());
        let empty = r#"{"taps":[]}"#;
        assert!(serde_json::from_str::<Fir<f64, 0>>(empty).is_ok());
    }
}
