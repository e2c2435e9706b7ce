//! What the robot tests share: the stdlib THBIP-II description and a seeded random source.
#![allow(dead_code)]

pub const URDF: &str = include_str!("../../../stdlib/robots/thbip2/thbip2.urdf");
pub const TOML: &str = include_str!("../../../stdlib/robots/thbip2/thbip2.toml");

/// xorshift64*: deterministic, no dependency.
pub struct Rng(pub u64);

impl Rng {
    /// Uniform in [0, 1).
    pub fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}
