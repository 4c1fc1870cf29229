//! splitmix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators",
//! OOPSLA 2014): the one seeded generator of the workspace.
//!
//! Every random number in the toolchain (the sensor noise of the plant, the Monte Carlo's
//! drawn plants, the tuner's restart points, the verifier's sample points, the benchmarks' and
//! tests' states) comes from here, so a seed names the same numbers everywhere and the
//! constants are written once. `no_std` and dependency-free: the lowest crates (`plant`) can
//! depend on it without depending on each other. Not for cryptography.

#![no_std]
#![forbid(unsafe_code)]

/// splitmix64's increment, 2^64/φ rounded to odd (the golden-ratio Weyl sequence).
pub const GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// splitmix64's output function: a bijective mix of a 64-bit state into 64 random bits.
#[must_use]
pub const fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// One splitmix64 step of the state `z` as a hash, `mix(z + GAMMA)`: a counter-based
/// generator (each number a pure function of its counter, e.g. `(seed, channel, k)`).
#[must_use]
pub const fn hash(z: u64) -> u64 {
    mix(z.wrapping_add(GAMMA))
}

/// The top 53 bits of `bits` as a uniform number in [0, 1) (every value a multiple of 2^−53).
#[must_use]
pub fn unit_f64(bits: u64) -> f64 {
    (bits >> 11) as f64 / (1u64 << 53) as f64
}

/// The sequential generator: the state advances by [`GAMMA`] per number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The generator whose first number is `hash(seed)`.
    #[must_use]
    pub const fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(GAMMA);
        mix(self.0)
    }

    /// The next uniform number in [0, 1) ([`unit_f64`]).
    pub fn next_f64(&mut self) -> f64 {
        unit_f64(self.next_u64())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The first outputs of seed 1234567 in the authors' reference implementation
    /// (`SplittableRandom`'s `nextLong` after `new SplittableRandom(1234567)`, and Vigna's C
    /// `splitmix64.c` seeded the same): the constants are splitmix64's.
    #[test]
    fn matches_the_reference_sequence() {
        let mut r = SplitMix64::new(1_234_567);
        let want: [u64; 5] = [
            6_457_827_717_110_365_317,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        for w in want {
            assert_eq!(r.next_u64(), w);
        }
    }

    #[test]
    fn hash_is_one_step_and_units_are_in_range() {
        for seed in [0u64, 1, u64::MAX, GAMMA] {
            assert_eq!(hash(seed), SplitMix64::new(seed).next_u64());
        }
        assert_eq!(unit_f64(0), 0.0);
        assert!(unit_f64(u64::MAX) < 1.0);
        assert_eq!(unit_f64(u64::MAX), 1.0 - 2f64.powi(-53));
    }
}
