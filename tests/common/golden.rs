// Golden checksums, asserted natively (tests/determinism.rs) and in wasm (tests/wasm.rs):
// trajectories (`trajectory_checksum(config, 3, steps)` with the tuned heuristic) and three
// short training runs (`algo::checksum_runs`). They pin the exact bits of the env and of the
// learners, the same in every build.
//
// When regenerating them is legitimate: only for a change that is MEANT to change results, and
// named as such in its commit — the physics or the tuned heuristic's constants (trajectories),
// a learner's arithmetic or random draws, a preset, or the policy-file format (training runs).
// A refactor, a speed-up or a new platform must leave every value as it is; if one changes,
// find out why (a reordered sum, a fused multiply-add, a draw taken in a different order)
// instead of regenerating. Regenerate with
// `cargo test --test determinism -- --ignored --nocapture print_golden`.
#[allow(dead_code)]
const GOLDEN_CHECKSUM_NORMAL: u64 = 0xd97e_1a55_1bbb_b216;
#[allow(dead_code)]
const GOLDEN_CHECKSUM_HARDCORE: u64 = 0x268d_f819_2fc6_94f4;
/// A seed on which the tuned heuristic reaches the finish line.
#[allow(dead_code)]
const WALK_SEED: u64 = 0;
/// `training_checksum(config, 1, steps)` for each of `algo::checksum_runs()`, in order.
#[allow(dead_code)]
const GOLDEN_TRAINING: [u64; 3] = [0xbe15_0fa0_f282_f9bd, 0xac58_56fa_449c_dc2c, 0xc6ec_2653_8c41_7189];
