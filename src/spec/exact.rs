//! Fixed-size arrays read exactly: serde fills a `[f64; N]` from the first N elements of
//! a longer array and drops the rest silently (`center = [0, 0, 5]` read as [0, 0]). These
//! read the whole array and refuse one of the wrong length, which TOML then places at the
//! array's line and column.

use serde::de::{Deserialize, Deserializer, Error};

fn exactly<E: Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
    let len = v.len();
    v.try_into()
        .map_err(|_| E::invalid_length(len, &&*format!("exactly {N} numbers")))
}

/// `[f64; N]`, of exactly N numbers.
pub fn array<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<[f64; N], D::Error> {
    exactly(Vec::deserialize(d)?)
}

/// `Option<[f64; N]>`: use with `#[serde(default)]`.
pub fn option_array<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<[f64; N]>, D::Error> {
    Option::<Vec<f64>>::deserialize(d)?.map(exactly).transpose()
}

/// `Vec<[f64; N]>`, each of exactly N numbers.
pub fn arrays<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Vec<[f64; N]>, D::Error> {
    Vec::<Vec<f64>>::deserialize(d)?
        .into_iter()
        .map(exactly)
        .collect()
}

/// `Option<Vec<[f64; N]>>`: use with `#[serde(default)]`.
pub fn option_arrays<'de, D: Deserializer<'de>, const N: usize>(
    d: D,
) -> Result<Option<Vec<[f64; N]>>, D::Error> {
    Option::<Vec<Vec<f64>>>::deserialize(d)?
        .map(|rows| rows.into_iter().map(exactly).collect())
        .transpose()
}
