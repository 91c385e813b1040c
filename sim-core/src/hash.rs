//! The state hash: a digest of every number that matters in the world, so two
//! runs can be compared with one string.

use sha2::{Digest, Sha256};

/// Feeds numbers into a SHA-256 digest by their exact bits.
pub(crate) struct StateHasher(Sha256);

impl StateHasher {
    pub(crate) fn new() -> Self {
        Self(Sha256::new())
    }

    pub(crate) fn f32(&mut self, value: f32) {
        self.0.update(value.to_bits().to_le_bytes());
    }

    pub(crate) fn f64(&mut self, value: f64) {
        self.0.update(value.to_bits().to_le_bytes());
    }

    pub(crate) fn u64(&mut self, value: u64) {
        self.0.update(value.to_le_bytes());
    }

    pub(crate) fn bytes(&mut self, value: &[u8]) {
        self.u64(value.len() as u64);
        self.0.update(value);
    }

    /// The first 8 bytes of the digest as 16 hex digits.
    pub(crate) fn finish(self) -> String {
        self.0.finalize()[..8].iter().map(|b| format!("{b:02x}")).collect()
    }
}
