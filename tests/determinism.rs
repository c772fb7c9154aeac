//! Determinism: the native trajectory checksum equals the golden value that the wasm build
//! (`wasm-pack test --node`) must also give.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::env::episodes::trajectory_checksum;
use walker_lab::env::EnvConfig;

include!("common/golden.rs");

#[test]
fn native_trajectory_checksum_matches_the_golden_value() {
    assert_eq!(trajectory_checksum(&EnvConfig::default(), 3, 3000), GOLDEN_CHECKSUM_NORMAL);
    assert_eq!(trajectory_checksum(&EnvConfig::hardcore(), 3, 1000), GOLDEN_CHECKSUM_HARDCORE);
}

#[test]
fn checksum_depends_on_the_seed() {
    assert_ne!(trajectory_checksum(&EnvConfig::default(), 3, 200), trajectory_checksum(&EnvConfig::default(), 4, 200));
}

#[test]
#[ignore = "prints the golden values; run by hand after an intended change"]
fn print_golden() {
    println!("normal {:#018x}", trajectory_checksum(&EnvConfig::default(), 3, 3000));
    println!("hardcore {:#018x}", trajectory_checksum(&EnvConfig::hardcore(), 3, 1000));
}
