//! [`Exact`]: a TOML array of exactly `N` numbers. Serde's fixed-size arrays read the first
//! `N` elements and drop the rest without a word (`impedance = [1, 2, 3, 4]` ran as
//! `[1, 2, 3]`); this type rejects a longer or shorter array with the TOML parser's located
//! error (file, line, column, "invalid length 4, expected an array of exactly 3 numbers").

use std::fmt;

use serde::de::{self, Deserialize, Deserializer, IgnoredAny, SeqAccess, Visitor};

/// An array of exactly `N` numbers (integers are read as numbers too).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Exact<const N: usize>(pub [f64; N]);

impl<const N: usize> std::ops::Deref for Exact<N> {
    type Target = [f64; N];
    fn deref(&self) -> &[f64; N] {
        &self.0
    }
}

struct ExactVisitor<const N: usize>;

impl<'de, const N: usize> Visitor<'de> for ExactVisitor<N> {
    type Value = Exact<N>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "an array of exactly {N} numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Exact<N>, A::Error> {
        let mut out = [0.0; N];
        for (i, x) in out.iter_mut().enumerate() {
            *x = seq
                .next_element::<f64>()?
                .ok_or_else(|| de::Error::invalid_length(i, &self))?;
        }
        let mut extra = 0;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            extra += 1;
        }
        if extra > 0 {
            return Err(de::Error::invalid_length(N + extra, &self));
        }
        Ok(Exact(out))
    }
}

impl<'de, const N: usize> Deserialize<'de> for Exact<N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(ExactVisitor::<N>)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(serde::Deserialize)]
    struct T {
        x: Exact<3>,
    }

    #[test]
    fn exactly_n_elements_or_a_located_error() {
        let t: T = toml::from_str("x = [1, 2.5, 3]").unwrap();
        assert_eq!(t.x.0, [1.0, 2.5, 3.0]);
        for bad in [
            "x = [1, 2, 3, 4]",
            "x = [1, 2]",
            "x = []",
            "x = [1, 2, \"a\"]",
        ] {
            let e = toml::from_str::<T>(bad)
                .err()
                .unwrap_or_else(|| panic!("{bad}"));
            assert!(e.span().is_some(), "{bad}: {e}");
        }
        let e = toml::from_str::<T>("x = [1, 2, 3, 4]").err().unwrap();
        assert!(
            e.message()
                .contains("invalid length 4, expected an array of exactly 3 numbers"),
            "{e}"
        );
    }
}
