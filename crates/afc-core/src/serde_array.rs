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
