//! numpy-shaped random draws for the environment.
//!
//! Gymnasium draws terrain, clouds and the initial push from numpy's PCG64 `Generator`. We do not
//! reproduce numpy's bit streams; instead terrain generation is written against the small
//! [`Draws`] interface, with numpy's three methods (`uniform`, `integers`, `random`). The
//! environment draws them from the crate's [`Rng`] (`crate::random`). Tests and the replay use
//! [`RecordedDraws`], which plays back the values Gymnasium drew (`bipedal_fixtures.json`).

use crate::random::Rng;

/// numpy-shaped random draws, as `bipedal_walker.py` makes them.
pub trait Draws {
    /// A float in `[low, high)` (numpy `uniform`).
    fn uniform(&mut self, low: f64, high: f64) -> f64;
    /// An integer in `[low, high)` (numpy `integers`; the upper bound is exclusive).
    fn integers(&mut self, low: i64, high: i64) -> i64;
    /// A float in `[0, 1)` (numpy `random`).
    fn random(&mut self) -> f64;
}

impl Draws for Rng {
    fn uniform(&mut self, low: f64, high: f64) -> f64 {
        low + (high - low) * self.random()
    }

    fn integers(&mut self, low: i64, high: i64) -> i64 {
        assert!(high > low, "integers({low}, {high}): empty range");
        let span = (high - low) as u128;
        // Lemire's multiply-shift: unbiased enough for the tiny spans used here (≤ 5).
        low + ((self.next_u64() as u128 * span) >> 64) as i64
    }

    fn random(&mut self) -> f64 {
        self.uniform01()
    }
}

/// Plays back recorded draws in order, checking that each call is the one that was recorded.
#[derive(Clone, Debug)]
pub struct RecordedDraws {
    calls: Vec<RecordedCall>,
    next: usize,
}

/// One recorded call: numpy method name, its arguments, its result.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordedCall {
    pub method: String,
    pub args: Vec<f64>,
    pub result: f64,
}

impl RecordedDraws {
    pub fn new(calls: Vec<RecordedCall>) -> Self {
        Self { calls, next: 0 }
    }

    /// Parses the fixture's `rng_calls_in_order`: `[[method, [args...], result], ...]`.
    pub fn from_json(value: &serde_json::Value) -> Result<Self, String> {
        let list = value.as_array().ok_or("rng_calls_in_order is not a list")?;
        let mut calls = Vec::with_capacity(list.len());
        for (i, call) in list.iter().enumerate() {
            let bad = || format!("rng call {i} is not [method, [args], result]");
            let method = call.get(0).and_then(|m| m.as_str()).ok_or_else(bad)?;
            let args = call.get(1).and_then(|a| a.as_array()).ok_or_else(bad)?;
            let args = args.iter().map(|a| a.as_f64().ok_or_else(bad)).collect::<Result<_, _>>()?;
            let result = call.get(2).and_then(|r| r.as_f64()).ok_or_else(bad)?;
            calls.push(RecordedCall { method: method.to_string(), args, result });
        }
        Ok(Self::new(calls))
    }

    /// How many recorded calls have not been consumed.
    pub fn remaining(&self) -> usize {
        self.calls.len() - self.next
    }

    fn take(&mut self, method: &str, args: &[f64]) -> f64 {
        let call = self
            .calls
            .get(self.next)
            .unwrap_or_else(|| panic!("recorded draws exhausted at call {} ({method})", self.next));
        assert!(
            call.method == method && call.args == args,
            "draw {} out of order: env asked {method}{args:?}, Gymnasium recorded {}{:?}",
            self.next,
            call.method,
            call.args
        );
        self.next += 1;
        call.result
    }
}

impl Draws for RecordedDraws {
    fn uniform(&mut self, low: f64, high: f64) -> f64 {
        self.take("uniform", &[low, high])
    }
    fn integers(&mut self, low: i64, high: i64) -> i64 {
        self.take("integers", &[low as f64, high as f64]) as i64
    }
    fn random(&mut self) -> f64 {
        self.take("random", &[])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_ranges_hold() {
        let (mut a, mut b) = (Rng::new(7), Rng::new(7));
        for _ in 0..1000 {
            let u = a.uniform(-1.0, 1.0);
            assert_eq!(u, b.uniform(-1.0, 1.0));
            assert!((-1.0..1.0).contains(&u));
            let k = a.integers(3, 5);
            assert_eq!(k, b.integers(3, 5));
            assert!((3..5).contains(&k));
        }
    }

    #[test]
    fn integers_reach_every_value() {
        let mut r = Rng::new(0);
        let mut seen = [0; 5];
        for _ in 0..1000 {
            seen[(r.integers(5, 10) - 5) as usize] += 1;
        }
        assert!(seen.iter().all(|&n| n > 150), "{seen:?}");
    }
}
