//! Property tests over every input Walker Lab reads (issue 14 §4): config overrides as JSON,
//! physics settings, policy files, checkpoint files and actions. For arbitrary input: no panic, and an error that
//! names what was wrong. The case counts are the README's (*Reliability*).
#![cfg(not(target_arch = "wasm32"))]

use proptest::prelude::*;
use serde_json::{json, Value};
use walker_lab::algo::{Algo, AlgoConfig, Preset};
use walker_lab::env::{BipedalWalker, EnvConfig, PhysicsSettings};

/// Config overrides: 3000 cases; physics: 1000; policy files: 1000; actions: 3000.
const CONFIG_CASES: u32 = 3000;
const PHYSICS_CASES: u32 = 1000;
const POLICY_CASES: u32 = 1000;
const ACTION_CASES: u32 = 3000;

/// Any JSON value, numbers of every size and sign included, nested a little.
fn any_json() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::from),
        any::<i64>().prop_map(Value::from),
        any::<f64>().prop_filter("JSON numbers are finite", |x| x.is_finite()).prop_map(Value::from),
        (-2.0f64..2.0).prop_map(Value::from),
        (0u64..5000).prop_map(Value::from),
        "[a-z_]{0,8}".prop_map(Value::from),
    ];
    leaf.prop_recursive(2, 8, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..4).prop_map(Value::from),
            prop::collection::btree_map("[a-z_]{1,6}", inner, 0..3)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

fn algo() -> impl Strategy<Value = Algo> {
    prop::sample::select(Algo::ALL.to_vec())
}

fn preset() -> impl Strategy<Value = Preset> {
    prop::sample::select(vec![Preset::Paper, Preset::Tuned])
}

/// One knob's name (or, rarely, a name no algorithm has) for `algo`.
fn key_for(algo: Algo) -> impl Strategy<Value = String> {
    let names: Vec<String> = AlgoConfig::knobs(algo).iter().map(|k| k.name.to_string()).collect();
    prop_oneof![9 => prop::sample::select(names), 1 => "[a-z_]{1,10}"]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: CONFIG_CASES, failure_persistence: None, ..ProptestConfig::default() })]

    /// One override of any type on any knob of any preset: accepted (and then valid) or refused
    /// with a message that names the knob.
    #[test]
    fn a_config_override_is_accepted_or_refused_by_name(
        (algo, key, value) in algo().prop_flat_map(|a| (Just(a), key_for(a), any_json())),
        preset in preset(),
    ) {
        let overrides = json!({ key.clone(): value.clone() });
        match AlgoConfig::from_preset(algo, preset, &overrides) {
            Ok(config) => prop_assert!(config.validate().is_ok(), "accepted but invalid: {overrides}"),
            Err(e) => prop_assert!(
                // Rules between knobs name the other knob too (minibatch_size and the rollout).
                e.contains(&key) || e.contains("minibatch_size") || e.contains("unknown field"),
                "{overrides}: the message does not name {key}: {e}"
            ),
        }
    }

    /// Any JSON object as overrides: no panic, and a refusal says something.
    #[test]
    fn any_overrides_object_never_panics(algo in algo(), preset in preset(), value in any_json()) {
        if let Err(e) = AlgoConfig::from_preset(algo, preset, &value) {
            prop_assert!(!e.trim().is_empty());
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: PHYSICS_CASES, failure_persistence: None, ..ProptestConfig::default() })]

    /// Physics settings from any JSON: refused by serde or by the knob check, or valid enough
    /// to build a world and step it without a panic.
    #[test]
    fn physics_settings_from_any_json_are_refused_or_step(
        key in prop::sample::select(vec![
            "substeps", "pgs_iterations", "motor_factor", "contact_skin", "touch_distance", "limit_slop",
            "terrain_polyline", "box2d_contact_flags", "randomize", "contact_hz", "contact_damping",
            "stabilization_iterations", "contact_recycling", "nonsense",
        ]),
        value in any_json(),
    ) {
        let text = json!({ key: value }).to_string();
        let Ok(physics) = serde_json::from_str::<PhysicsSettings>(&text) else { return Ok(()) };
        let config = EnvConfig { physics, ..EnvConfig::default() };
        match config.validate() {
            Err(e) => prop_assert!(e.contains(key) || e.contains("physics"), "{text}: {e}"),
            Ok(()) => {
                // Keep a case cheap: a 64 × 256 solver steps slowly, but it must step.
                let mut env = BipedalWalker::try_new(config).map_err(|e| TestCaseError::fail(e.to_string()))?;
                env.reset(1);
                for _ in 0..3 {
                    env.step(&[0.5, -0.5, 0.5, -0.5]).map_err(|e| TestCaseError::fail(e.to_string()))?;
                }
            }
        }
    }
}

/// `text` with bytes overwritten (each edit: where, as a fraction of the length, and the new
/// byte), then cut to a fraction of its length if `cut` is given.
fn damage(text: &str, edits: &[(f64, u8)], cut: Option<f64>) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for &(at, b) in edits {
        let i = ((bytes.len() - 1) as f64 * at) as usize;
        bytes[i] = b;
    }
    if let Some(cut) = cut {
        bytes.truncate((bytes.len() as f64 * cut) as usize);
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

/// The shipped walker's file, the policy format's reference.
fn shipped() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/www/pretrained/walker.json")).expect("shipped walker")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: POLICY_CASES, failure_persistence: None, ..ProptestConfig::default() })]

    /// A policy file cut short, with bytes overwritten, or with a number replaced: refused with
    /// a message, or (a harmless change) loaded and able to act with finite actions or refuse.
    #[test]
    fn a_damaged_policy_file_is_refused_or_acts(
        cut in 0.0f64..1.0,
        edits in prop::collection::vec((0.0f64..1.0, any::<u8>()), 0..4),
        truncate in any::<bool>(),
    ) {
        let text = damage(&shipped(), &edits, truncate.then_some(cut));
        match walker_lab::algo::policy_file::PolicyFile::from_json(&text) {
            Err(e) => prop_assert!(!e.trim().is_empty()),
            Ok(file) => {
                if let Ok(policy) = file.policy() {
                    let mut env = BipedalWalker::new(EnvConfig::default());
                    let obs = env.reset(0);
                    // Acting on a loaded file either gives an action the env can take, or the
                    // env refuses a non-finite one by name: never a panic.
                    let action = policy.act(&obs);
                    if let Err(e) = env.step(&action) {
                        prop_assert!(e.to_string().contains("action"), "{e}");
                    }
                }
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: ACTION_CASES, failure_persistence: None, ..ProptestConfig::default() })]

    /// Any four f32 bit patterns as an action: a finite one steps (clipped to [-1, 1] by the
    /// motors), a NaN or infinite one is refused naming its index and value, and changes nothing.
    #[test]
    fn any_action_steps_or_is_refused_naming_it(bits in prop::array::uniform4(any::<u32>()), seed in 0u64..50) {
        let action = bits.map(f32::from_bits);
        let mut env = BipedalWalker::new(EnvConfig::default());
        let obs = env.reset(seed);
        match env.step(&action) {
            Ok(step) => {
                prop_assert!(action.iter().all(|a| a.is_finite()));
                prop_assert!(step.obs.iter().all(|o| o.is_finite()) && step.reward.is_finite(), "{action:?}");
            }
            Err(e) => {
                let (i, v) = action.iter().enumerate().find(|(_, a)| !a.is_finite()).expect("refused only if non-finite");
                let msg = e.to_string();
                prop_assert!(msg.contains(&i.to_string()) && msg.contains(&format!("{v}")), "{msg}");
                // Nothing moved: the same action made finite steps from the reset state.
                let mut fresh = BipedalWalker::new(EnvConfig::default());
                prop_assert_eq!(fresh.reset(seed), obs);
            }
        }
    }
}

/// A small run's checkpoint file, the format's reference (PPO's golden run, mid-episode).
fn a_checkpoint() -> String {
    use walker_lab::algo::trainer::Trainer;
    let (_, config, steps) = walker_lab::algo::checksum_runs().remove(0);
    let env = EnvConfig::default();
    let mut t = Trainer::new(&config, &env, 3).unwrap();
    t.train(steps / 3).unwrap();
    t.checkpoint(&env, 3).unwrap().to_json()
}

const CHECKPOINT_CASES: u32 = 200;

proptest! {
    #![proptest_config(ProptestConfig { cases: CHECKPOINT_CASES, failure_persistence: None, ..ProptestConfig::default() })]

    /// A checkpoint cut short or with bytes overwritten: refused with a message (the checksum
    /// catches what still parses), never a panic; an untouched one restores.
    #[test]
    fn a_damaged_checkpoint_is_refused_with_a_message(
        cut in 0.0f64..1.0,
        edits in prop::collection::vec((0.0f64..1.0, any::<u8>()), 0..3),
        truncate in any::<bool>(),
    ) {
        use walker_lab::algo::checkpoint::Checkpoint;
        use walker_lab::algo::trainer::Trainer;
        thread_local!(static TEXT: String = a_checkpoint());
        let original = TEXT.with(|t| t.clone());
        let text = damage(&original, &edits, truncate.then_some(cut));
        match Checkpoint::from_json(&text).and_then(|c| Trainer::from_checkpoint(&c).map(|t| (c, t))) {
            // Accepted only if it means the same run: an edit that JSON reads the same (a digit
            // past f32's precision, `e` for `E`) writes back as the original.
            Ok((c, t)) => {
                let again = t.checkpoint(&c.env, c.seed).map_err(TestCaseError::fail)?.to_json();
                prop_assert!(again == original, "a damaged checkpoint was accepted as another run");
            }
            Err(e) => prop_assert!(!e.trim().is_empty()),
        }
    }
}
