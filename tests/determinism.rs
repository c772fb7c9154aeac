//! Determinism: the native trajectory checksum equals the golden value that the wasm build
//! (`wasm-pack test --node`) must also give.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::algo::{checksum_runs, training_checksum};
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
fn native_training_checksums_match_the_golden_values() {
    for ((name, config, steps), want) in checksum_runs().into_iter().zip(GOLDEN_TRAINING) {
        assert_eq!(training_checksum(&config, 1, steps).unwrap(), want, "{name}");
    }
}

/// The CLI installs a matrix kernel built for wider vectors (AVX2 / AVX-512); it must give the
/// portable kernel's bits. (Installed for this test binary only; each test file is a process.)
#[test]
fn the_wide_native_kernel_gives_the_same_training_bits() {
    let kernel = walker_lab::native::install_fastest_kernel();
    for ((name, config, steps), want) in checksum_runs().into_iter().zip(GOLDEN_TRAINING) {
        assert_eq!(training_checksum(&config, 1, steps).unwrap(), want, "{name} with the {kernel} kernel");
    }
}

include!("common/gemm_oracle.rs");

/// The widest native kernels, on every shape class, against the naive loop and the definition
/// of a transpose.
#[test]
fn the_wide_native_kernel_sums_like_a_naive_loop_bit_for_bit() {
    walker_lab::native::install_fastest_kernel();
    check_gemm_against_naive_loop();
    check_transpose_against_definition();
}

#[test]
#[ignore = "prints the golden values; run by hand after an intended change"]
fn print_golden() {
    println!("normal {:#018x}", trajectory_checksum(&EnvConfig::default(), 3, 3000));
    println!("hardcore {:#018x}", trajectory_checksum(&EnvConfig::hardcore(), 3, 1000));
    for (name, config, steps) in checksum_runs() {
        println!("training {name} {:#018x}", training_checksum(&config, 1, steps).unwrap());
    }
}
