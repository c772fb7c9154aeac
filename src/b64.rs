//! f32 arrays as base64 of their little-endian bits: exact, and about 40% of the size of JSON
//! numbers. Policy files and checkpoints store their weights, optimiser moments, rollouts and
//! env actions this way (`#[serde(with = "crate::b64::f32s")]`).

use base64::engine::general_purpose::STANDARD as B64;
use base64::Engine;
use serde::{Deserialize, Deserializer, Serializer};

/// The little-endian bytes of `v`.
pub fn f32_bytes(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// The f32 values of little-endian bytes; refused unless whole values.
pub fn bytes_f32(b: &[u8]) -> Result<Vec<f32>, String> {
    if b.len() % 4 != 0 {
        return Err(format!("{} bytes are not a whole number of f32 values (truncated?)", b.len()));
    }
    Ok(b.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes"))).collect())
}

pub fn encode(v: &[f32]) -> String {
    B64.encode(f32_bytes(v))
}

pub fn decode(s: &str) -> Result<Vec<f32>, String> {
    bytes_f32(&B64.decode(s).map_err(|e| format!("not valid base64 ({e})"))?)
}

/// `#[serde(with = "crate::b64::f32s")]` for a `Vec<f32>`.
pub mod f32s {
    use super::*;

    pub fn serialize<S: Serializer>(v: &[f32], s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&encode(v))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f32>, D::Error> {
        decode(&String::deserialize(d)?).map_err(serde::de::Error::custom)
    }
}

/// `#[serde(with = "crate::b64::rows")]` for a `Vec<[f32; N]>` (env actions), stored flat.
pub mod rows {
    use super::*;

    pub fn serialize<S: Serializer, const N: usize>(v: &[[f32; N]], s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&encode(v.as_flattened()))
    }

    pub fn deserialize<'de, D: Deserializer<'de>, const N: usize>(d: D) -> Result<Vec<[f32; N]>, D::Error> {
        let flat = decode(&String::deserialize(d)?).map_err(serde::de::Error::custom)?;
        if flat.len() % N != 0 {
            return Err(serde::de::Error::custom(format!("{} values are not whole rows of {N}", flat.len())));
        }
        Ok(flat.chunks_exact(N).map(|c| c.try_into().expect("N values")).collect())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn round_trips_every_bit_and_refuses_damage() {
        let v = [0.1f32, -0.0, f32::MIN_POSITIVE / 2.0, f32::MAX, 1e-30];
        let back = super::decode(&super::encode(&v)).unwrap();
        assert_eq!(
            back.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            v.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert!(super::decode("not base64!").unwrap_err().contains("base64"));
        assert!(super::decode("AAAA").unwrap_err().contains("whole number"));
    }
}
