//! FNV-1a (64-bit): the crate's one non-cryptographic hash. It fingerprints trajectories and
//! training runs (the golden checksums), checks policy files, and keys the Q-table's hash map
//! (deterministic, unlike std's randomly seeded hasher).

use std::hash::Hasher;

const OFFSET_BASIS: u64 = 0xcbf2_9ce4_8422_2325;
const PRIME: u64 = 0x0000_0100_0000_01b3;

/// An FNV-1a hash in progress.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(OFFSET_BASIS)
    }
}

impl Fnv1a {
    pub fn new() -> Self {
        Self::default()
    }

    /// Feeds bytes, in order.
    pub fn eat(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ b as u64).wrapping_mul(PRIME);
        }
    }

    pub fn value(&self) -> u64 {
        self.0
    }

    /// The hash of `bytes` as 16 hex digits (policy files store it so).
    pub fn hex_of(bytes: &[u8]) -> String {
        let mut h = Self::new();
        h.eat(bytes);
        format!("{:016x}", h.value())
    }
}

impl Hasher for Fnv1a {
    fn finish(&self) -> u64 {
        self.0
    }

    fn write(&mut self, bytes: &[u8]) {
        self.eat(bytes);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_published_fnv1a_test_vectors() {
        // From the FNV reference (Fowler, Noll, Vo): "" and "a" and "foobar".
        assert_eq!(Fnv1a::new().value(), 0xcbf2_9ce4_8422_2325);
        assert_eq!(Fnv1a::hex_of(b"a"), "af63dc4c8601ec8c");
        assert_eq!(Fnv1a::hex_of(b"foobar"), "85944171f73967e8");
    }
}
