//! The project's seeded random stream: `rand_xoshiro`'s xoshiro256++ (seeded through
//! SplitMix64) behind a thin newtype, with `rand`'s and `rand_distr`'s distributions.
//!
//! The newtype exists for three reasons: its whole state is four words ([`Rng::state`],
//! [`Rng::from_state`]), so a simulator snapshot stores and restores it bit-exactly; its
//! helpers never panic on the ranges that come from user configuration (an empty or reversed
//! range is not an error here, unlike `rand::RngExt::random_range`); and the generator is
//! chosen in one place. It implements `rand::Rng`, so any `rand` distribution works on it
//! (`rng.sample(..)`, `rng.random_range(..)` through `rand::RngExt`).

use rand::distr::{Distribution, Uniform};
use rand::{RngExt, SeedableRng, TryRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use std::convert::Infallible;

/// The seeded generator (xoshiro256++).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rng(Xoshiro256PlusPlus);

impl Rng {
    /// A generator seeded from one 64-bit seed (SplitMix64 expands it to the state).
    pub fn seed_from_u64(seed: u64) -> Self {
        Rng(Xoshiro256PlusPlus::seed_from_u64(seed))
    }

    /// The raw state (for snapshots): the generator's four state words.
    pub fn state(&self) -> [u64; 4] {
        let bytes = self.0.state();
        std::array::from_fn(|k| u64::from_le_bytes(std::array::from_fn(|b| bytes[8 * k + b])))
    }

    /// Restores a raw state of [`Rng::state`]; the all-zero state (invalid for xoshiro, never
    /// produced by a seeded generator) is replaced by the generator's fixed fallback seed.
    pub fn from_state(words: [u64; 4]) -> Self {
        let mut seed = [0u8; 32];
        for (chunk, word) in seed.chunks_exact_mut(8).zip(words) {
            chunk.copy_from_slice(&word.to_le_bytes());
        }
        Rng(Xoshiro256PlusPlus::from_seed(seed))
    }

    /// Uniform in `[0, 1)` with 53 random bits.
    pub fn uniform(&mut self) -> f64 {
        self.0.random()
    }

    /// Uniform in `[lo, hi)` (either order of the bounds). `lo == hi` gives `lo`; a bound that is
    /// not finite gives NaN (callers validate their configuration).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        match Uniform::new(lo.min(hi), lo.max(hi)) {
            Ok(uniform) => uniform.sample(&mut self.0),
            Err(_) if lo == hi => lo,
            Err(_) => f64::NAN,
        }
    }

    /// Uniform integer in `0..n`, without bias; `n = 0` gives 0.
    pub fn below(&mut self, n: u64) -> u64 {
        if n == 0 {
            0
        } else {
            self.0.random_range(0..n)
        }
    }

    /// Standard normal (`rand_distr`'s ziggurat sampler).
    pub fn normal(&mut self) -> f64 {
        self.0.sample(StandardNormal)
    }
}

/// `rand`'s core trait (and so `rand::Rng` and `rand::RngExt`), by delegation.
impl TryRng for Rng {
    type Error = Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        self.0.try_next_u32()
    }

    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        self.0.try_next_u64()
    }

    fn try_fill_bytes(&mut self, dest: &mut [u8]) -> Result<(), Infallible> {
        self.0.try_fill_bytes(dest)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng as _;

    /// The first outputs of xoshiro256++ seeded by SplitMix64 from 42, computed by an
    /// independent transcription of the published algorithms (`splitmix64.c`, then
    /// `xoshiro256plusplus.c`); the project's hand-written generator before `rand` produced
    /// the same words, so only the distributions on top of the stream changed.
    #[test]
    fn the_stream_is_xoshiro256plusplus_seeded_by_splitmix64() {
        let mut r = Rng::seed_from_u64(42);
        let first: Vec<u64> = (0..3).map(|_| r.next_u64()).collect();
        assert_eq!(first, REFERENCE_42);
        // The state words are SplitMix64's first four outputs of 42.
        assert_eq!(Rng::seed_from_u64(42).state()[0], SPLITMIX_42_FIRST);
    }

    const SPLITMIX_42_FIRST: u64 = 0xBDD7_3226_2FEB_6E95;
    const REFERENCE_42: [u64; 3] = [0xD076_4D4F_4476_689F, 0x519E_4174_576F_3791, 0xFBE0_7CFB_0C24_ED8C];

    #[test]
    fn seeding_is_deterministic_and_state_round_trips() {
        let mut a = Rng::seed_from_u64(42);
        let mut b = Rng::seed_from_u64(42);
        for _ in 0..10 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        let snap = a.state();
        let x = (a.uniform(), a.range(-1.0, 3.0), a.below(7), a.normal());
        let mut c = Rng::from_state(snap);
        assert_eq!((c.uniform(), c.range(-1.0, 3.0), c.below(7), c.normal()), x);
        assert_eq!(c, a, "the restored generator continues the same stream");
        assert_ne!(Rng::seed_from_u64(1).next_u64(), Rng::seed_from_u64(2).next_u64());
        // The all-zero state would output zeros forever; it is replaced.
        let mut z = Rng::from_state([0; 4]);
        assert!((0..4).any(|_| z.next_u64() != 0));
    }

    #[test]
    fn degenerate_ranges_do_not_panic() {
        let mut r = Rng::seed_from_u64(3);
        assert_eq!(r.range(2.5, 2.5), 2.5);
        assert!((0..100).map(|_| r.range(3.0, 1.0)).all(|v| (1.0..3.0).contains(&v)));
        assert!(r.range(f64::NAN, 1.0).is_nan() && r.range(0.0, f64::INFINITY).is_nan());
        assert_eq!(r.below(0), 0);
        assert_eq!(r.below(1), 0);
    }

    #[test]
    fn uniform_and_normal_have_the_right_moments() {
        let mut r = Rng::seed_from_u64(7);
        let n = 200_000;
        let (mut m, mut v) = (0.0, 0.0);
        for _ in 0..n {
            let x = r.normal();
            m += x;
            v += x * x;
        }
        m /= n as f64;
        v = v / n as f64 - m * m;
        assert!(m.abs() < 0.01 && (v - 1.0).abs() < 0.02, "mean {m} var {v}");
        let mean_u: f64 = (0..n).map(|_| r.uniform()).sum::<f64>() / n as f64;
        assert!((mean_u - 0.5).abs() < 0.005);
        let mut counts = [0usize; 7];
        for _ in 0..70_000 {
            counts[r.below(7) as usize] += 1;
        }
        assert!(counts.iter().all(|&c| (9_400..10_600).contains(&c)), "{counts:?}");
        let xs: Vec<f64> = (0..n).map(|_| r.range(-2.0, 6.0)).collect();
        assert!(xs.iter().all(|x| (-2.0..6.0).contains(x)));
        assert!((xs.iter().sum::<f64>() / n as f64 - 2.0).abs() < 0.02);
    }
}
