#![cfg(not(target_arch = "wasm32"))]
//! The algorithms against independent oracles and their contracts: GAE against a naive loop,
//! each whole loss's gradient against finite differences, the sparse Q-table against a dense
//! one, tiny runs of every algorithm × preset (finite, bit-identical per seed, resumable in
//! slices), policy files (round trip, corrupt files refused) and config validation.

use serde_json::json;
use walker_lab::algo::a2c::policy_gradient_loss;
use walker_lab::algo::nets::value_loss_parts;
use walker_lab::algo::policy_file::PolicyFile;
use walker_lab::algo::ppo::surrogate_loss;
use walker_lab::algo::q_learning::QTable;
use walker_lab::algo::rollout::{compute_gae, RolloutBuffer};
use walker_lab::algo::{evaluate, Algo, AlgoConfig, Preset, Trainer};
use walker_lab::env::{BipedalWalker, EnvConfig};
use walker_lab::random::Rng;

use walker_lab::nn::{init_mlp, GaussianPolicy, Init, LayerSpec, Mlp};

// ---------- GAE ----------

/// A_t = Σ_l (γλ)^l δ_{t+l} up to the end of the episode, written as the plain double loop.
fn naive_gae(buf: &RolloutBuffer, last: &[f32], gamma: f32, lambda: f32) -> Vec<f32> {
    let (n, envs) = (buf.len(), buf.envs);
    let steps = n / envs;
    let mut adv = vec![0.0f32; n];
    for e in 0..envs {
        for t in 0..steps {
            let mut sum = 0.0f64;
            let mut weight = 1.0f64;
            for u in t..steps {
                let i = u * envs + e;
                let v_next = if buf.terminated[i] {
                    0.0
                } else if buf.truncated[i] {
                    buf.truncation_values[i]
                } else if u + 1 < steps {
                    buf.values[(u + 1) * envs + e]
                } else {
                    last[e]
                };
                let delta = buf.rewards[i] as f64 + gamma as f64 * v_next as f64 - buf.values[i] as f64;
                sum += weight * delta;
                if buf.terminated[i] || buf.truncated[i] {
                    break;
                }
                weight *= (gamma * lambda) as f64;
            }
            adv[t * envs + e] = sum as f32;
        }
    }
    adv
}

fn random_buffer(envs: usize, steps: usize, seed: u64) -> RolloutBuffer {
    let mut rng = Rng::new(seed);
    let mut buf = RolloutBuffer::new(envs, 1, 1);
    for _ in 0..steps * envs {
        let u = rng.uniform01();
        let (term, trunc) = (u < 0.08, (0.08..0.14).contains(&u));
        buf.push(&[0.0], &[0.0], 0.0, rng.normal() as f32, rng.normal() as f32, term, trunc, rng.normal() as f32);
    }
    buf
}

#[test]
fn gae_matches_the_naive_loop_with_terminations_and_truncations() {
    for (envs, seed) in [(1, 1), (3, 2), (8, 3)] {
        let buf = random_buffer(envs, 50, seed);
        let last: Vec<f32> = (0..envs).map(|e| e as f32 * 0.3 - 0.5).collect();
        for (gamma, lambda) in [(0.99, 0.95), (0.999, 0.5), (0.9, 0.0), (0.99, 1.0)] {
            let (adv, returns) = compute_gae(&buf, &last, gamma, lambda, true);
            let want = naive_gae(&buf, &last, gamma, lambda);
            for i in 0..adv.len() {
                assert!(
                    (adv[i] - want[i]).abs() < 1e-4,
                    "envs {envs}, γ {gamma}, λ {lambda}, step {i}: {} vs {}",
                    adv[i],
                    want[i]
                );
                assert!((returns[i] - (adv[i] + buf.values[i])).abs() < 1e-6);
            }
        }
    }
}

#[test]
fn a_truncation_bootstraps_from_the_last_value_and_a_fall_does_not() {
    let mut buf = RolloutBuffer::new(1, 1, 1);
    // Two one-step episodes: reward 1, V(s) = 0; the first truncated with V(s_T) = 10, the
    // second a fall (its truncation value must be ignored).
    buf.push(&[0.0], &[0.0], 0.0, 1.0, 0.0, false, true, 10.0);
    buf.push(&[0.0], &[0.0], 0.0, 1.0, 0.0, true, false, 10.0);
    let (adv, _) = compute_gae(&buf, &[0.0], 0.9, 0.95, true);
    assert!((adv[0] - 10.0).abs() < 1e-6 && (adv[1] - 1.0).abs() < 1e-6, "{adv:?}");
    // The study's way: a truncation is a fall.
    let (adv, _) = compute_gae(&buf, &[0.0], 0.9, 0.95, false);
    assert!((adv[0] - 1.0).abs() < 1e-6, "{adv:?}");
}

// ---------- whole losses against finite differences ----------

fn small_policy(seed: u64) -> GaussianPolicy {
    let layers = vec![
        LayerSpec::Linear { inputs: 24, outputs: 8 },
        LayerSpec::Tanh,
        LayerSpec::Linear { inputs: 8, outputs: 4 },
    ];
    let mut p = GaussianPolicy::new(24, layers, -0.5).unwrap();
    init_mlp(&mut p.net, Init::TorchDefault, 1.0, &mut Rng::new(seed));
    p
}

fn randoms(rng: &mut Rng, n: usize) -> Vec<f32> {
    (0..n).map(|_| rng.normal() as f32).collect()
}

/// Parameter k of a policy: its network's weights, then its log-std.
fn param(p: &mut GaussianPolicy, k: usize) -> &mut f32 {
    let n = p.net.params.len();
    if k < n {
        &mut p.net.params[k]
    } else {
        &mut p.log_std[k - n]
    }
}

/// Central differences of `loss` over every parameter (network weights, then log-std),
/// compared with the analytic gradient.
fn check(policy: &mut GaussianPolicy, mut loss: impl FnMut(&mut GaussianPolicy) -> f64, what: &str) {
    policy.zero_grad();
    loss(policy);
    let (gw, gs) = (policy.net.grads.clone(), policy.log_std_grad.clone());
    let eps = 1e-2f32;
    let mut fd = |p: &mut GaussianPolicy, k: usize| {
        let orig = *param(p, k);
        *param(p, k) = orig + eps;
        let up = loss(p);
        *param(p, k) = orig - eps;
        let down = loss(p);
        *param(p, k) = orig;
        (up - down) / (2.0 * eps as f64)
    };
    let n = policy.net.params.len();
    for k in 0..n + 4 {
        let numeric = fd(policy, k);
        let analytic = if k < n { gw[k] } else { gs[k - n] } as f64;
        assert!(
            (analytic - numeric).abs() <= 2e-3 + 2e-2 * numeric.abs(),
            "{what}, param {k}: backward {analytic}, finite difference {numeric}"
        );
    }
}

#[test]
fn ppo_surrogate_gradient_matches_finite_differences() {
    let mut policy = small_policy(1);
    let mut rng = Rng::new(2);
    let b = 6;
    let obs = randoms(&mut rng, b * 24);
    let means = policy.net.infer(&obs, b);
    // Actions near the means, and old log-probs that put some ratios well inside the clip range
    // and some well outside it (away from the kinks at 1 ± ε, where the loss is not smooth).
    let actions: Vec<f32> = means.iter().map(|m| m + 0.3 * (rng.normal() as f32)).collect();
    let current: Vec<f32> = (0..b)
        .map(|k| {
            walker_lab::nn::gaussian::log_prob(&means[k * 4..k * 4 + 4], &policy.log_std, &actions[k * 4..k * 4 + 4])
        })
        .collect();
    let shifts = [0.0f32, 0.05, -0.05, 0.8, -0.8, 0.02];
    let old: Vec<f32> = current.iter().zip(shifts).map(|(c, s)| c - s).collect();
    let adv = [1.0f32, -0.5, 0.7, 1.2, -1.1, -0.3];
    check(&mut policy, |p| surrogate_loss(p, &obs, &actions, &old, &adv, 0.2, 0.01).total, "PPO surrogate");
}

#[test]
fn a2c_policy_gradient_matches_finite_differences() {
    let mut policy = small_policy(3);
    let mut rng = Rng::new(4);
    let n = 7;
    let obs = randoms(&mut rng, n * 24);
    let actions = randoms(&mut rng, n * 4);
    let adv = randoms(&mut rng, n);
    check(&mut policy, |p| policy_gradient_loss(p, &obs, &actions, &adv, 0.01).1, "A2C policy gradient");
}

#[test]
fn critic_loss_with_l2_matches_finite_differences() {
    let mut critic = Mlp::new(
        24,
        vec![
            LayerSpec::Linear { inputs: 24, outputs: 8 },
            LayerSpec::Affine { features: 8 },
            LayerSpec::Tanh,
            LayerSpec::Linear { inputs: 8, outputs: 1 },
        ],
    )
    .unwrap();
    init_mlp(&mut critic, Init::Normal, 1.0, &mut Rng::new(5));
    let mut rng = Rng::new(6);
    let b = 5;
    let obs = randoms(&mut rng, b * 24);
    let returns = randoms(&mut rng, b);
    critic.zero_grad();
    value_loss_parts(&mut critic, &obs, &returns, 1e-3);
    let g = critic.grads.clone();
    let eps = 1e-2f32;
    for (k, &gk) in g.iter().enumerate() {
        let orig = critic.params[k];
        critic.params[k] = orig + eps;
        let up = value_loss_parts(&mut critic, &obs, &returns, 1e-3).1;
        critic.params[k] = orig - eps;
        let down = value_loss_parts(&mut critic, &obs, &returns, 1e-3).1;
        critic.params[k] = orig;
        let numeric = (up - down) / (2.0 * eps as f64);
        assert!((gk as f64 - numeric).abs() <= 2e-3 + 2e-2 * numeric.abs(), "param {k}: {gk} vs {numeric}");
    }
}

// ---------- the sparse Q-table ----------

#[test]
fn the_sparse_q_table_acts_exactly_like_a_dense_zero_initialised_one() {
    let actions = 81;
    let mut rng = Rng::new(7);
    let mut sparse = QTable::new(actions);
    let mut dense = vec![vec![0.0f32; actions]; 5];
    for step in 0..3000 {
        let s = (rng.uniform01() * 5.0) as usize;
        let a = (rng.uniform01() * actions as f64) as usize;
        // Mostly negative values (as in the env), sometimes exactly 0 or positive.
        let v = match step % 7 {
            0 => 0.0,
            1 => 0.5 * rng.uniform01() as f32,
            _ => -(rng.uniform01() as f32),
        };
        sparse.set(s as u128, a, v);
        dense[s][a] = v;
        for (st, row) in dense.iter().enumerate() {
            // numpy's argmax: the first maximum.
            let mut best = 0;
            for (i, &q) in row.iter().enumerate() {
                if q > row[best] {
                    best = i;
                }
            }
            assert_eq!(sparse.best(st as u128), (best, row[best]), "state {st} after {step} updates");
        }
    }
    assert_eq!(sparse.best(99), (0, 0.0), "an unseen state acts like a zero row");
}

// ---------- tiny runs ----------

fn all_configs() -> Vec<(Algo, Preset, AlgoConfig)> {
    let mut v = Vec::new();
    for algo in [Algo::QLearning, Algo::A2c, Algo::Ppo] {
        for preset in [Preset::Paper, Preset::Tuned] {
            // Small rollouts so a tiny budget spans several iterations.
            let o = match algo {
                Algo::QLearning => json!({}),
                Algo::Ppo => {
                    json!({ "rollout_steps": if preset == Preset::Paper { 300 } else { 16 }, "minibatch_size": 64, "epochs": 2 })
                }
                Algo::A2c => json!({ "rollout_steps": if preset == Preset::Paper { 300 } else { 8 } }),
            };
            v.push((algo, preset, AlgoConfig::from_preset(algo, preset, &o).unwrap()));
        }
    }
    v
}

fn run(config: &AlgoConfig, seed: u64, slices: &[u64]) -> (Vec<String>, String) {
    let mut t = Trainer::new(config, &EnvConfig::default(), seed).unwrap();
    let mut lines = Vec::new();
    for &s in slices {
        let r = t.train(s).unwrap();
        lines.extend(r.iterations.iter().map(|m| serde_json::to_string(m).unwrap()));
        lines.extend(r.episodes.iter().map(|e| serde_json::to_string(e).unwrap()));
    }
    let file = PolicyFile::from_trainer(&t, None, &EnvConfig::default(), seed).unwrap();
    (lines, file.to_json())
}

#[test]
fn every_algorithm_and_preset_runs_with_finite_metrics() {
    for (algo, preset, config) in all_configs() {
        let mut t = Trainer::new(&config, &EnvConfig::default(), 1).unwrap();
        // Whole-episode rollouts may need two 1600-step episodes before the first update.
        let r = t.train(3300).unwrap();
        assert!(r.env_steps >= 3300, "{algo:?} {preset:?}");
        assert!(!r.iterations.is_empty() && !r.episodes.is_empty(), "{algo:?} {preset:?}: no iteration in 3300 steps");
        for m in &r.iterations {
            for v in [m.policy_loss, m.value_loss, m.entropy, m.approx_kl, m.clipfrac, m.episodic_return_mean]
                .into_iter()
                .flatten()
            {
                assert!(v.is_finite(), "{algo:?} {preset:?}: {m:?}");
            }
            if algo != Algo::QLearning {
                assert!(m.policy_loss.is_some() && m.value_loss.is_some() && m.entropy.is_some(), "{m:?}");
            }
        }
        if algo == Algo::Ppo {
            assert!(r.iterations.iter().all(|m| m.approx_kl.is_some() && m.clipfrac.is_some()));
        }
    }
}

#[test]
fn the_same_seed_gives_bit_identical_training_and_slicing_does_not_matter() {
    for (algo, preset, config) in all_configs() {
        let (a, pa) = run(&config, 3, &[1200]);
        let (b, pb) = run(&config, 3, &[1200]);
        assert_eq!(a, b, "{algo:?} {preset:?}: same seed, different metrics");
        assert_eq!(pa, pb, "{algo:?} {preset:?}: same seed, different weights");
        // The same run driven in small slices (as a browser worker does) ends identically.
        // Slice sizes are multiples of 16 so that 16 lock-step envs end each slice exactly.
        let (_, pc) = run(&config, 3, &[112, 496, 592]);
        assert_eq!(pa, pc, "{algo:?} {preset:?}: slicing changed the run");
        let (_, pd) = run(&config, 4, &[1200]);
        assert_ne!(pa, pd, "{algo:?} {preset:?}: the seed has no effect");
    }
}

// ---------- policy files ----------

fn trained_file(algo: Algo, preset: Preset) -> (Trainer, PolicyFile) {
    let config = all_configs().into_iter().find(|c| c.0 == algo && c.1 == preset).unwrap().2;
    let mut t = Trainer::new(&config, &EnvConfig::default(), 5).unwrap();
    t.train(700).unwrap();
    let f = PolicyFile::from_trainer(&t, Some(preset), &EnvConfig::default(), 5).unwrap();
    (t, f)
}

#[test]
fn a_saved_policy_loads_and_acts_identically() {
    for algo in [Algo::QLearning, Algo::A2c, Algo::Ppo] {
        let (t, f) = trained_file(algo, Preset::Paper);
        let loaded = PolicyFile::from_json(&f.to_json()).unwrap().policy().unwrap();
        let original = t.policy();
        let mut env = BipedalWalker::new(EnvConfig::default());
        let a = evaluate(&original, &mut env, 0..2).unwrap();
        let b = evaluate(&loaded, &mut env, 0..2).unwrap();
        assert_eq!(a, b, "{algo:?}");
        let mut obs = env.reset(9);
        for _ in 0..50 {
            assert_eq!(original.act(&obs), loaded.act(&obs), "{algo:?}");
            obs = env.step(&original.act(&obs)).unwrap().obs;
        }
    }
}

#[test]
fn corrupt_truncated_or_mismatched_policy_files_are_refused() {
    let (_, f) = trained_file(Algo::Ppo, Preset::Tuned);
    let text = f.to_json();
    let refused = |t: &str, why: &str| {
        let e = PolicyFile::from_json(t).expect_err(why);
        assert!(!e.is_empty(), "{why}");
        e
    };
    assert!(refused(&text[..text.len() / 2], "truncated").contains("invalid JSON"));
    assert!(refused("[1, 2]", "not an object").contains("not a policy file"));
    assert!(refused(&text.replace("walker-lab-policy", "other"), "format").contains("format"));
    assert!(refused(&text.replace("\"version\":1", "\"version\":99"), "version").contains("version 99"));
    // One weight changed: the checksum catches it.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let p = v["policy"]["params"].as_str().unwrap().to_string();
    let flipped = format!("{}{}{}", &p[..10], if &p[10..11] == "A" { "B" } else { "A" }, &p[11..]);
    v["policy"]["params"] = json!(flipped);
    assert!(refused(&v.to_string(), "flipped weight").contains("checksum"));
    let (_, q) = trained_file(Algo::QLearning, Preset::Tuned);
    let qt = q.to_json();
    // A Gaussian policy under a valid Q-learning header (algorithm and config): only the
    // policy's kind is wrong.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let qv: serde_json::Value = serde_json::from_str(&qt).unwrap();
    v["algo"] = qv["algo"].clone();
    v["config"] = qv["config"].clone();
    assert!(refused(&v.to_string(), "wrong kind").contains("does not match its algorithm (q-learning)"));
    // One more hidden unit in the layer list, consistently (so the layers build, and the
    // weights' checksum still holds): only the weight count is wrong.
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let layers = v["policy"]["layers"].as_array_mut().unwrap();
    let linear: Vec<usize> = (0..layers.len()).filter(|&i| layers[i]["type"] == "linear").collect();
    let h = layers[linear[0]]["outputs"].as_u64().unwrap();
    layers[linear[0]]["outputs"] = json!(h + 1);
    layers[linear[1]]["inputs"] = json!(h + 1);
    assert!(refused(&v.to_string(), "layers do not fit").contains("weights for a network that has"));
    let mut v: serde_json::Value = serde_json::from_str(&qt).unwrap();
    let t = v["policy"]["table"].as_str().unwrap().to_string();
    v["policy"]["table"] = json!(&t[..t.len() - 8]);
    refused(&v.to_string(), "truncated table");
}

// ---------- config validation ----------

#[test]
fn invalid_configs_are_refused_with_the_fields_name() {
    let bad = [
        (Algo::Ppo, json!({ "lambda": 1.5 }), "lambda"),
        (Algo::Ppo, json!({ "lambda": -0.1 }), "lambda"),
        (Algo::A2c, json!({ "gamma": 0.0 }), "gamma"),
        (Algo::A2c, json!({ "gamma": 1.01 }), "gamma"),
        (Algo::Ppo, json!({ "actor_lr": 0.0 }), "actor_lr"),
        (Algo::Ppo, json!({ "critic_lr": -1e-3 }), "critic_lr"),
        (Algo::Ppo, json!({ "minibatch_size": 0 }), "minibatch_size"),
        (Algo::A2c, json!({ "rollout_steps": 0 }), "rollout_steps"),
        (Algo::Ppo, json!({ "num_envs": 0 }), "num_envs"),
        (Algo::Ppo, json!({ "whole_episodes": true, "num_envs": 4 }), "num_envs"),
        (Algo::Ppo, json!({ "actor": { "hidden": [] } }), "hidden"),
        (Algo::Ppo, json!({ "no_such_knob": 1 }), "no_such_knob"),
        (Algo::Ppo, json!({ "lambda": "high" }), "lambda"),
        (Algo::QLearning, json!({ "alpha": 0.0 }), "alpha"),
        (Algo::QLearning, json!({ "alpha": 2.0 }), "alpha"),
        (Algo::QLearning, json!({ "levels": 1 }), "levels"),
        (Algo::QLearning, json!({ "features": [{ "index": 30, "low": 0.0, "high": 1.0, "bins": 3 }] }), "index"),
    ];
    for (algo, o, field) in bad {
        let e = AlgoConfig::from_preset(algo, Preset::Tuned, &o).expect_err(&o.to_string());
        assert!(e.contains(field), "{o}: error {e:?} does not name {field}");
    }
    // A NaN learning rate cannot be written in JSON, but a trainer's set_config gets values
    // from the UI as numbers: check the range check itself refuses NaN.
    let mut c = walker_lab::algo::PpoConfig::tuned();
    c.actor_lr = f32::NAN;
    assert!(c.validate().unwrap_err().contains("actor_lr"));
}

#[test]
fn knobs_change_mid_run_and_a_bad_value_changes_nothing() {
    let config = AlgoConfig::from_preset(Algo::Ppo, Preset::Tuned, &json!({ "rollout_steps": 16 })).unwrap();
    let mut t = Trainer::new(&config, &EnvConfig::default(), 1).unwrap();
    t.train(600).unwrap();
    let lowered = config.with_overrides(&json!({ "lambda": 0.5, "actor_lr": 1e-4 })).unwrap();
    t.set_config(&lowered).unwrap();
    assert_eq!(t.config(), lowered);
    let mut broken = lowered.clone();
    if let AlgoConfig::Ppo(c) = &mut broken {
        c.lambda = 2.0;
    }
    assert!(t.set_config(&broken).is_err());
    assert_eq!(t.config(), lowered, "a refused change must leave the run as it was");
    let reshaped = config.with_overrides(&json!({ "actor": { "hidden": [32] } })).unwrap();
    assert!(t.set_config(&reshaped).unwrap_err().contains("restart"));
    t.train(600).unwrap();
}

/// The policy's log-std after `steps` of `algo` `tuned` with `overrides` (a fast actor, so it
/// moves far in a short run).
fn log_std_after(algo: Algo, overrides: serde_json::Value, steps: u64) -> Vec<f64> {
    let config = AlgoConfig::from_preset(algo, Preset::Tuned, &overrides).unwrap();
    let mut t = Trainer::new(&config, &EnvConfig::default(), 7).unwrap();
    t.train(steps).unwrap();
    let file: serde_json::Value =
        serde_json::from_str(&PolicyFile::from_trainer(&t, None, &EnvConfig::default(), 7).unwrap().to_json()).unwrap();
    file["policy"]["log_std"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect()
}

#[test]
fn a_log_std_floor_holds_the_policy_as_wide_as_it_says_and_no_floor_lets_it_narrow() {
    for (algo, fast) in [
        (Algo::A2c, json!({ "actor_lr": 0.02 })),
        // PPO's preset as it was before 2026-12-24 (128-128, no hip cost), on which a fast
        // actor's log-std falls in 4096 steps; on today's 64-64 it climbs on some joints first.
        (
            Algo::Ppo,
            json!({ "actor_lr": 0.02, "rollout_steps": 16, "minibatch_size": 64, "epochs": 2,
                    "actor": { "hidden": [128, 128] }, "critic": { "hidden": [128, 128] }, "hip_limit_penalty": null }),
        ),
    ] {
        let free = log_std_after(algo, fast.clone(), 4096);
        let lowest = free.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(lowest < -1.05, "{algo:?}: without a floor the log-std should fall below −1 here: {free:?}");
        let mut floored = fast.clone();
        floored["min_log_std"] = json!(-1.0);
        let held = log_std_after(algo, floored, 4096);
        assert!(held.iter().all(|&l| l >= -1.0), "{algo:?}: the floor −1 did not hold: {held:?} (free: {free:?})");
    }
    // Absent from a config's JSON when there is none, so older files read and hash the same.
    let plain = serde_json::to_string(&AlgoConfig::preset(Algo::A2c, Preset::Tuned)).unwrap();
    assert!(!plain.contains("min_log_std"), "{plain}");
    let e = AlgoConfig::from_preset(Algo::A2c, Preset::Tuned, &json!({ "min_log_std": -0.5 })).unwrap_err();
    assert!(e.contains("min_log_std") && e.contains("init_log_std"), "{e}");
}

/// `speed_cap` takes from each step's learnt reward what the shaping paid for the hull's speed
/// above the cap, and nothing from the returns: a cap no walker reaches changes no bit, and
/// lowering the cap by 0.1 m/s takes exactly `progress_reward(0.1)` more from every step that
/// was already over the higher one.
#[test]
fn the_speed_cap_takes_the_shaping_paid_for_the_speed_above_it_from_what_the_learner_sees() {
    use walker_lab::env::bipedal_walker::progress_reward;
    for algo in [Algo::A2c, Algo::Ppo] {
        let (plain, plain_episodes) = first_rollout(algo, "speed_cap", None);
        assert_eq!(first_rollout(algo, "speed_cap", Some(100.0)), (plain.clone(), plain_episodes.clone()), "{algo:?}");
        let (high, high_episodes) = first_rollout(algo, "speed_cap", Some(0.2));
        let (low, _) = first_rollout(algo, "speed_cap", Some(0.1));
        assert_eq!(high_episodes, plain_episodes, "{algo:?}");
        let step = progress_reward(0.1);
        let mut over = 0;
        for (i, ((&p, &h), &l)) in plain.iter().zip(&high).zip(&low).enumerate() {
            let (p, h, l) = (p as f64, h as f64, l as f64);
            let tol = 1e-5 * (1.0 + p.abs());
            let (taken_high, taken_low) = (p - h, p - l);
            assert!(taken_high > -tol && taken_low > taken_high - tol, "{algo:?} step {i}: {p}, {h}, {l}");
            if taken_high > tol {
                assert!((taken_low - taken_high - step).abs() < tol, "{algo:?} step {i}: {p}, {h}, {l}");
                over += 1;
            }
        }
        assert!(over > 0 && over < plain.len(), "{algo:?}: {over} of {} steps over 0.2 m/s", plain.len());
    }
    in_no_preset_and_refused_out_of_range("speed_cap", -1.0);
}

/// An optional knob that no preset sets: absent from every actor-critic preset's JSON (so older
/// files read and hash the same), and refused by name when `bad`.
fn in_no_preset_and_refused_out_of_range(knob: &str, bad: f64) {
    for algo in [Algo::A2c, Algo::Ppo] {
        for preset in [Preset::Tuned, Preset::Paper] {
            let plain = serde_json::to_string(&AlgoConfig::preset(algo, preset)).unwrap();
            assert!(!plain.contains(knob), "{plain}");
        }
    }
    let mut set = json!({});
    set[knob] = json!(bad);
    let e = AlgoConfig::from_preset(Algo::A2c, Preset::Tuned, &set).unwrap_err();
    assert!(e.contains(knob) && e.contains(&bad.to_string()), "{e}");
}

/// `obs_noise` adds a normal draw of that std to each entry of the observation the learner acts on
/// and learns from, after normalisation, and to nothing else: 0 changes no bit; a noisy run's
/// first observations are the plain run's plus draws of about that std; its normaliser and its
/// policy (what evaluations play) are the plain run's.
#[test]
fn obs_noise_perturbs_only_the_observations_the_learner_sees() {
    use walker_lab::algo::checkpoint::LearnerState;
    use walker_lab::env::episodes::try_run_episode;
    let start = |noise: Option<f32>| {
        let config = AlgoConfig::from_preset(Algo::A2c, Preset::Tuned, &json!({ "obs_noise": noise })).unwrap();
        let t = Trainer::new(&config, &EnvConfig::default(), 3).unwrap();
        let LearnerState::ActorCritic(core) = t.checkpoint(&EnvConfig::default(), 3).unwrap().state else {
            panic!("A2C has an actor-critic state")
        };
        (t, core)
    };
    let (plain, plain_core) = start(None);
    assert_eq!(start(Some(0.0)).1, plain_core, "obs_noise 0 changed the run");
    let (noisy, noisy_core) = start(Some(0.5));
    assert_eq!(noisy_core.obs_norm, plain_core.obs_norm, "the normaliser saw the noise");
    let d: Vec<f64> = noisy_core.obs.iter().zip(&plain_core.obs).map(|(&n, &p)| (n - p) as f64 / 0.5).collect();
    let mean = d.iter().sum::<f64>() / d.len() as f64;
    let sd = (d.iter().map(|x| (x - mean) * (x - mean)).sum::<f64>() / (d.len() - 1) as f64).sqrt();
    assert!(
        d.len() >= 16 * 24 && mean.abs() < 0.1 && (0.9..1.1).contains(&sd),
        "{} entries: mean {mean}, sd {sd}",
        d.len()
    );
    // The policies act alike: evaluations see no noise.
    let mut env = walker_lab::env::BipedalWalker::new(EnvConfig::default());
    let (p, n) = (plain.policy(), noisy.policy());
    let a = try_run_episode(&mut env, 7, |o| p.act(o)).unwrap();
    let b = try_run_episode(&mut env, 7, |o| n.act(o)).unwrap();
    assert_eq!((a.ret, a.length), (b.ret, b.length));
    in_no_preset_and_refused_out_of_range("obs_noise", -0.1);
}

/// The first rollout of a run with the learner-side cost `knob` (`hip_limit_penalty`,
/// `knee_limit_penalty` or `speed_cap`) set to c and no other, with the policy's actions wide enough to swing the
/// joints onto their stops: its rewards and the run's episodes.
fn first_rollout(algo: Algo, knob: &str, penalty: Option<f32>) -> (Vec<f32>, Vec<(f64, u32)>) {
    let mut set = json!({ "normalize_reward": false, "init_log_std": 1.0, "num_envs": 4, "rollout_steps": 256,
                      "hip_limit_penalty": null, "knee_limit_penalty": null });
    set[knob] = json!(penalty);
    if algo == Algo::Ppo {
        set["minibatch_size"] = json!(256);
    }
    let config = AlgoConfig::from_preset(algo, Preset::Tuned, &set).unwrap();
    let mut t = Trainer::new(&config, &EnvConfig::default(), 3).unwrap();
    t.keep_gae_batch(true);
    let report = t.train_until(1 << 40, 1).unwrap();
    let episodes = report.episodes.iter().map(|e| (e.episodic_return, e.episodic_length)).collect();
    (t.gae_batch().unwrap().rewards.clone(), episodes)
}

#[test]
fn the_limit_penalties_take_c_per_hip_or_knee_at_a_limit_from_what_the_learner_sees_and_not_from_the_returns() {
    for (algo, knob) in
        [Algo::A2c, Algo::Ppo].into_iter().flat_map(|a| [(a, "hip_limit_penalty"), (a, "knee_limit_penalty")])
    {
        let (plain, plain_episodes) = first_rollout(algo, knob, None);
        assert!(!plain_episodes.is_empty(), "{algo:?}: no episode ended in the first rollout");
        // c = 0 changes no bit.
        assert_eq!(first_rollout(algo, knob, Some(0.0)), (plain.clone(), plain_episodes.clone()), "{algo:?} {knob}");
        let (half, half_episodes) = first_rollout(algo, knob, Some(0.5));
        let (one, _) = first_rollout(algo, knob, Some(1.0));
        // The episodes (the env's returns) are the same: the first rollout's actions do not
        // depend on the penalty, and the penalty is not in the returns.
        assert_eq!(half_episodes, plain_episodes, "{algo:?} {knob}");
        // Each step loses c times the joints at a limit: 0, 1 or 2, the same count for every c.
        let mut hips = [0usize; 3];
        for (i, ((&p, &h), &o)) in plain.iter().zip(&half).zip(&one).enumerate() {
            let k = ((p - h) / 0.5).round();
            assert!((0.0..=2.0).contains(&k), "{algo:?} {knob} step {i}: {p} − {h} is not 0.5 × 0, 1 or 2 joints");
            // Within the f32 rounding of the buffer (a fall's step is worth about −100).
            let tol = 1e-5 * (1.0 + p.abs() as f64);
            assert!(((p as f64 - 0.5 * k as f64) - h as f64).abs() < tol, "{algo:?} {knob} step {i}: {p} against {h}");
            assert!(
                ((p as f64 - k as f64) - o as f64).abs() < tol,
                "{algo:?} {knob} step {i}: {p} against {o} at c = 1"
            );
            hips[k as usize] += 1;
        }
        assert!(
            hips[1] + hips[2] > 0 && hips[0] > 0,
            "{algo:?} {knob}: the rollout should have steps with and without a joint at a limit: {hips:?}"
        );
    }
    // Absent from a config's JSON when there is none (the paper presets), so their older files
    // read and hash the same; both tuned presets have the hip cost alone (since 2026-12-24 PPO's
    // too, from their shared base); refused, by name, out of their range.
    for algo in [Algo::Ppo, Algo::A2c] {
        let plain = serde_json::to_string(&AlgoConfig::preset(algo, Preset::Paper)).unwrap();
        assert!(!plain.contains("hip_limit_penalty") && !plain.contains("knee_limit_penalty"), "{plain}");
    }
    let ppo: serde_json::Value =
        serde_json::from_str(&serde_json::to_string(&AlgoConfig::preset(Algo::Ppo, Preset::Tuned)).unwrap()).unwrap();
    assert_eq!(ppo["config"]["hip_limit_penalty"], json!(0.05), "{ppo}");
    assert!(ppo["config"].get("knee_limit_penalty").is_none(), "{ppo}");
    let tuned: serde_json::Value =
        serde_json::from_str(&serde_json::to_string(&AlgoConfig::preset(Algo::A2c, Preset::Tuned)).unwrap()).unwrap();
    assert_eq!(tuned["config"]["hip_limit_penalty"], json!(0.05), "{tuned}");
    let e = AlgoConfig::from_preset(Algo::A2c, Preset::Tuned, &json!({ "hip_limit_penalty": -0.1 })).unwrap_err();
    assert!(e.contains("hip_limit_penalty") && e.contains("-0.1"), "{e}");
    // The knee cost was in tuned A2C from 2026-12-23 to 2026-12-24 (docs/solve/README.md, *The
    // knee cost again*); it is in no preset now, so the preset's JSON is the hip-cost preset's.
    assert!(tuned["config"].get("knee_limit_penalty").is_none(), "{tuned}");
    let e = AlgoConfig::from_preset(Algo::A2c, Preset::Tuned, &json!({ "knee_limit_penalty": 11.0 })).unwrap_err();
    assert!(e.contains("knee_limit_penalty") && e.contains("11"), "{e}");
}

// ---------- a learning check (slow: run by `scripts/test.sh --slow`) ----------

/// The tuned PPO preset learns: within 400,000 env steps (about 30 s natively) the mean of the
/// last 20 training episodes is above 0, where uniform random actions score about −106.
#[test]
#[ignore = "a slow learning check (about 30 s): run by scripts/test.sh --slow"]
fn tuned_ppo_lifts_the_return_well_above_random_within_400k_steps() {
    let config = AlgoConfig::preset(Algo::Ppo, Preset::Tuned);
    let mut t = Trainer::new(&config, &EnvConfig::default(), 1).unwrap();
    let r = t.train(400_000).unwrap();
    let last: Vec<f64> = r.episodes.iter().rev().take(20).map(|e| e.episodic_return).collect();
    let mean = last.iter().sum::<f64>() / last.len() as f64;
    assert!(mean > 0.0, "mean of the last 20 episodes {mean:.1}");
}

#[test]
fn the_shipped_walker_loads_and_walks() {
    // www/pretrained/ is what the page plays first: a valid, current policy file that finishes
    // the course. Its full evaluation (100 held-out seeds) is in the README; here, five of them.
    let text = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/www/pretrained/walker.json"))
        .expect("the shipped policy file");
    let file = walker_lab::algo::policy_file::PolicyFile::from_json(&text).expect("a valid policy file");
    // PPO `tuned` trained across two solvers, fresh seed 102's best policy: it solves both our
    // port and Gymnasium's env on the test blocks, chosen by docs/pretrained/rule.txt.
    assert_eq!(file.algo, walker_lab::algo::Algo::Ppo);
    assert_eq!(file.seed, 102);
    let policy = file.policy().expect("a policy");
    let mut env = walker_lab::env::BipedalWalker::new(walker_lab::env::EnvConfig::default());
    let reports = walker_lab::algo::evaluate(&policy, &mut env, 0..5).expect("evaluation");
    let mean = reports.iter().map(|r| r.ret).sum::<f64>() / 5.0;
    assert!(mean > 280.0, "the shipped walker averages {mean:.1} on seeds 0–4");
    // Walking to the finish, it stays under the bound by which an evaluation stops early.
    for r in &reports {
        assert!(r.ret < walker_lab::env::bipedal_walker::MAX_RETURN - 20.0, "{} against the bound", r.ret);
    }
}
