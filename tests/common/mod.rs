//! Shared helpers for the integration tests: the Gymnasium fixtures, and (`cli`) running the
//! binary.
#![allow(dead_code)] // each test binary uses a different subset

pub mod cli;

use serde_json::Value;
use walker_lab::env::RecordedDraws;

pub const FIXTURES: &str = include_str!("../fixtures/bipedal_fixtures.json");

/// The two fixture entries: normal seed 0 and hardcore seed 3.
pub fn fixtures() -> Vec<Value> {
    serde_json::from_str::<Value>(FIXTURES).expect("fixture JSON parses").as_array().expect("a list").clone()
}

pub fn floats(v: &Value) -> Vec<f64> {
    v.as_array().expect("a list of numbers").iter().map(|x| x.as_f64().expect("a number")).collect()
}

pub fn draws(entry: &Value) -> RecordedDraws {
    RecordedDraws::from_json(&entry["rng_calls_in_order"]).expect("recorded draws parse")
}
