//! The world's random stream: ChaCha12 keyed by a documented rule, with floats derived from the
//! raw u64 stream here (not through `rand` distributions, whose output may change between
//! versions). Its state is (key, stream, word position), stored in checkpoints and digests.
//!
//! Key rule: `key = blake3("grains/rng/v1" ‖ seed as u64 LE ‖ purpose as u64 LE)`; the stream
//! number is 0. A replica k of an ensemble uses `seed = replica_seed(ensemble_seed, k)`.

use rand_chacha::ChaCha12Rng;
use rand_core::{Rng as _, SeedableRng};
use serde::{Deserialize, Serialize};

/// The world's random stream: ChaCha12 with floats derived here (stable across `rand` versions).
#[derive(Clone, Debug)]
pub struct Rng {
    inner: ChaCha12Rng,
}

/// Serialisable state of an `Rng`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RngState {
    /// ChaCha12 key (from the key rule above).
    pub key: [u8; 32],
    /// ChaCha stream number (0 by the key rule).
    pub stream: u64,
    /// Position in the stream, in 32-bit words.
    pub word_pos: u128,
}

impl Rng {
    /// A stream for `seed`; `purpose` separates independent uses (0 = the world's own stream).
    pub fn new(seed: u64, purpose: u64) -> Rng {
        let mut h = blake3::Hasher::new();
        h.update(b"grains/rng/v1");
        h.update(&seed.to_le_bytes());
        h.update(&purpose.to_le_bytes());
        Rng {
            inner: ChaCha12Rng::from_seed(*h.finalize().as_bytes()),
        }
    }

    /// The state to store (restored exactly by `from_state`).
    pub fn state(&self) -> RngState {
        RngState {
            key: self.inner.get_seed(),
            stream: self.inner.get_stream(),
            word_pos: self.inner.get_word_pos(),
        }
    }

    /// The stream at a stored state: it continues exactly where `state()` was taken.
    pub fn from_state(s: &RngState) -> Rng {
        let mut inner = ChaCha12Rng::from_seed(s.key);
        inner.set_stream(s.stream);
        inner.set_word_pos(s.word_pos);
        Rng { inner }
    }

    /// The next raw 64-bit word of the stream.
    pub fn next_u64(&mut self) -> u64 {
        self.inner.next_u64()
    }

    /// Uniform in [0, 1) with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }
}

/// Seed of replica `k` of an ensemble with seed `ensemble_seed`: the first 8 bytes (LE) of
/// `blake3("grains/replica/v1" ‖ ensemble_seed LE ‖ k LE)`. Independent of shard and thread.
pub fn replica_seed(ensemble_seed: u64, k: u64) -> u64 {
    let mut h = blake3::Hasher::new();
    h.update(b"grains/replica/v1");
    h.update(&ensemble_seed.to_le_bytes());
    h.update(&k.to_le_bytes());
    let b = h.finalize();
    u64::from_le_bytes(b.as_bytes()[..8].try_into().expect("8 bytes"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn restored_stream_continues_exactly() {
        let mut a = Rng::new(7, 0);
        for _ in 0..13 {
            a.next_u64();
        }
        let mut b = Rng::from_state(&a.state());
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
    }

    #[test]
    fn uniform_is_in_unit_interval() {
        let mut r = Rng::new(1, 0);
        for _ in 0..10_000 {
            let u = r.uniform();
            assert!((0.0..1.0).contains(&u));
        }
    }
}
