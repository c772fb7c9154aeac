//! Checkpoints' foundations (issue 14): an env pool saved mid-episode comes back bit for bit,
//! and a snapshot that does not replay to its own observation is refused.
#![cfg(not(target_arch = "wasm32"))]

use walker_lab::algo::envs::{EnvPool, PoolState};
use walker_lab::env::EnvConfig;
use walker_lab::random::Rng;

/// Steps every env `steps` times with actions from `rng`; returns the bits of every
/// observation and reward, and the episodes that ended.
fn drive(pool: &mut EnvPool, rng: &mut Rng, steps: usize) -> (Vec<u32>, Vec<(u64, u64, u32)>) {
    let (mut bits, mut ended) = (Vec::new(), Vec::new());
    for _ in 0..steps {
        for e in 0..pool.len() {
            let a = [0; 4].map(|_| (rng.uniform01() * 2.0 - 1.0) as f32);
            let s = pool.step(e, &a, 0).expect("finite actions");
            bits.extend(s.next_obs.iter().map(|x| x.to_bits()));
            bits.push((s.step.reward as f32).to_bits());
            if let Some(r) = s.finished {
                ended.push((r.episode, r.global_step, r.episodic_length));
            }
        }
    }
    (bits, ended)
}

#[test]
fn a_pool_saved_mid_episode_continues_bit_for_bit_after_a_json_round_trip() {
    for config in [EnvConfig::default(), EnvConfig::hardcore()] {
        let mut pool = EnvPool::new(&config, 3, 42).unwrap();
        let mut rng = Rng::new(7);
        let (_, ended) = drive(&mut pool, &mut rng, 400);
        assert!(!ended.is_empty(), "random actions end episodes, so the snapshot crosses resets");
        let text = serde_json::to_string(&pool.snapshot()).unwrap();
        let state: PoolState = serde_json::from_str(&text).unwrap();
        assert!(state.envs.iter().any(|s| !s.actions.is_empty()), "mid-episode");
        let mut restored = EnvPool::restore(&config, &state).unwrap();
        assert_eq!(restored.snapshot(), pool.snapshot());
        let mut rng2 = rng.clone();
        let (a, ea) = drive(&mut pool, &mut rng, 300);
        let (b, eb) = drive(&mut restored, &mut rng2, 300);
        assert_eq!(a, b, "the same observations and rewards, bit for bit");
        assert_eq!(ea, eb, "the same episodes end at the same steps");
        assert_eq!(restored.global_step, pool.global_step);
    }
}

#[test]
fn a_snapshot_that_does_not_replay_to_its_observation_is_refused() {
    let config = EnvConfig::default();
    let mut pool = EnvPool::new(&config, 2, 1).unwrap();
    let mut rng = Rng::new(3);
    drive(&mut pool, &mut rng, 30);
    let good = pool.snapshot();
    let e = good.envs.iter().position(|s| s.actions.len() > 2).expect("an env mid-episode");

    let mut tampered = good.clone();
    tampered.envs[e].actions[1][0] += 0.25;
    let err = EnvPool::restore(&config, &tampered).err().expect("refused");
    assert!(err.contains(&format!("env {e}")) && err.contains("does not give the checkpoint's observation"), "{err}");

    // Another env config (the run's physics changed): the same refusal.
    let other = EnvConfig { physics: serde_json::from_str(r#"{"substeps": 2}"#).unwrap(), ..EnvConfig::default() };
    assert!(EnvPool::restore(&other, &good).is_err());

    let mut short = good.clone();
    short.envs[e].actions.pop();
    let err = EnvPool::restore(&config, &short).err().expect("refused");
    assert!(err.contains("not a consistent env pool"), "{err}");

    let mut none = good;
    none.envs.clear();
    assert!(EnvPool::restore(&config, &none).err().unwrap().contains("no environments"));
}

/// Trains `first` env steps, takes the state through JSON, restores it into a new learner and
/// trains on to `total`; the same run straight through must give the same bits.
fn resume_matches<C: walker_lab::algo::actor_critic::ActorCriticConfig>(config: C, first: u64, total: u64) {
    use walker_lab::algo::actor_critic::{CoreState, Learner};
    let env = EnvConfig::default();
    let returns = |r: &walker_lab::algo::TrainReport| -> Vec<u64> {
        r.episodes.iter().map(|e| e.episodic_return.to_bits()).collect()
    };
    let mut straight = Learner::new(config.clone(), &env, 5).unwrap();
    let all = straight.train_until(total, u64::MAX).unwrap();

    let mut before = Learner::new(config.clone(), &env, 5).unwrap();
    let part1 = before.train_until(first, u64::MAX).unwrap();
    let text = serde_json::to_string(&before.state()).unwrap();
    drop(before);
    let state: CoreState = serde_json::from_str(&text).unwrap();
    assert!(!state.buffer.obs.is_empty() || state.pool.envs.iter().any(|s| !s.actions.is_empty()), "mid-rollout");
    let mut after = Learner::restore(config, &env, &state).unwrap();
    let part2 = after.train_until(all.env_steps - part1.env_steps, u64::MAX).unwrap();

    assert_eq!(after.global_step(), straight.global_step());
    assert_eq!(after.iteration(), straight.iteration());
    assert!(straight.iteration() >= 3, "the resumed stretch spans updates");
    let (mut a, b) = (returns(&part1), returns(&all));
    a.extend(returns(&part2));
    assert_eq!(a, b, "the same episodes, bit for bit");
    // As JSON: the rollout's value placeholders are NaN, which never equal themselves.
    let (x, y) = (serde_json::to_string(&after.state()).unwrap(), serde_json::to_string(&straight.state()).unwrap());
    assert!(x == y, "the same networks, optimisers, normalisers, envs, rollout and streams");
}

#[test]
fn a2c_and_ppo_resume_mid_rollout_bit_for_bit() {
    use serde_json::json;
    use walker_lab::algo::{Algo, AlgoConfig, Preset};
    let with = |algo, preset, overrides| AlgoConfig::from_preset(algo, preset, &overrides).unwrap();
    match with(Algo::Ppo, Preset::Tuned, json!({ "rollout_steps": 16 })) {
        AlgoConfig::Ppo(c) => resume_matches(c, 700, 1500),
        _ => unreachable!(),
    }
    match with(Algo::A2c, Preset::Paper, json!({ "rollout_steps": 300 })) {
        AlgoConfig::A2c(c) => resume_matches(c, 650, 1500),
        _ => unreachable!(),
    }
    match with(Algo::A2c, Preset::Tuned, json!({})) {
        AlgoConfig::A2c(c) => resume_matches(c, 1000, 3000),
        _ => unreachable!(),
    }
}

#[test]
fn a_state_that_does_not_fit_the_config_is_refused() {
    use serde_json::json;
    use walker_lab::algo::actor_critic::Learner;
    use walker_lab::algo::{Algo, AlgoConfig, Preset};
    let env = EnvConfig::default();
    let AlgoConfig::Ppo(c) = AlgoConfig::from_preset(Algo::Ppo, Preset::Tuned, &json!({})).unwrap() else {
        unreachable!()
    };
    let mut l = Learner::new(c.clone(), &env, 1).unwrap();
    l.train_until(64, u64::MAX).unwrap();
    let state = l.state();
    let AlgoConfig::Ppo(narrow) =
        AlgoConfig::from_preset(Algo::Ppo, Preset::Tuned, &json!({ "actor": { "hidden": [32, 32] } })).unwrap()
    else {
        unreachable!()
    };
    let err = Learner::restore(narrow, &env, &state).err().expect("refused");
    assert!(err.contains("actor has"), "{err}");
    let AlgoConfig::Ppo(fewer) = AlgoConfig::from_preset(Algo::Ppo, Preset::Tuned, &json!({ "num_envs": 8 })).unwrap()
    else {
        unreachable!()
    };
    assert!(Learner::restore(fewer, &env, &state).err().unwrap().contains("num_envs"));
}

/// A whole run, each algorithm: train, write a checkpoint file, read it back into a new
/// trainer, train on; the same bits as straight through (the training checksum's ingredients:
/// the policy file and the episodes' returns).
#[test]
fn every_algorithm_resumes_from_a_checkpoint_file_bit_for_bit() {
    use walker_lab::algo::checkpoint::Checkpoint;
    use walker_lab::algo::policy_file::PolicyFile;
    use walker_lab::algo::trainer::Trainer;
    let env = EnvConfig::default();
    for (name, config, steps) in walker_lab::algo::checksum_runs() {
        let returns = |r: &walker_lab::algo::TrainReport| -> Vec<u64> {
            r.episodes.iter().map(|e| e.episodic_return.to_bits()).collect()
        };
        let mut straight = Trainer::new(&config, &env, 9).unwrap();
        let all = straight.train(2 * steps).unwrap();
        let mut first = Trainer::new(&config, &env, 9).unwrap();
        let part1 = first.train(steps).unwrap();
        let text = first.checkpoint(&env, 9).unwrap().to_json();
        let mut resumed = Trainer::from_checkpoint(&Checkpoint::from_json(&text).unwrap()).unwrap();
        let part2 = resumed.train(2 * steps - part1.env_steps).unwrap();
        let mut a = returns(&part1);
        a.extend(returns(&part2));
        assert_eq!(a, returns(&all), "{name}: the same episodes");
        let policy = |t: &Trainer| PolicyFile::from_trainer(t, None, &env, 9).unwrap().to_json();
        assert!(policy(&resumed) == policy(&straight), "{name}: the same policy, bit for bit");
        assert_eq!(resumed.milestones(), straight.milestones(), "{name}");
    }
}

#[test]
fn a_corrupt_truncated_foreign_or_mismatched_checkpoint_is_refused_saying_which() {
    use serde_json::{json, Value};
    use walker_lab::algo::checkpoint::Checkpoint;
    use walker_lab::algo::trainer::Trainer;
    let env = EnvConfig::default();
    let (_, config, steps) = walker_lab::algo::checksum_runs().remove(0);
    let mut t = Trainer::new(&config, &env, 2).unwrap();
    t.train(steps).unwrap();
    let text = t.checkpoint(&env, 2).unwrap().to_json();
    assert!(Checkpoint::from_json(&text).is_ok());

    let refused = |text: &str, needle: &str| {
        let e = Checkpoint::from_json(text).and_then(|c| Trainer::from_checkpoint(&c).map(|_| ())).err();
        let e = e.unwrap_or_else(|| panic!("accepted; expected {needle:?}"));
        assert!(e.contains(needle), "{e} (expected {needle:?})");
    };
    refused(&text[..text.len() / 2], "truncated");
    refused("{}", "not a checkpoint");
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["version"] = json!(99);
    refused(&v.to_string(), "version 99 is not supported");
    // One parameter changed by a bit: the checksum catches it.
    let mut v: Value = serde_json::from_str(&text).unwrap();
    let mut params = walker_lab::b64::decode(v["state"]["actor_params"].as_str().unwrap()).unwrap();
    params[0] = f32::from_bits(params[0].to_bits() ^ 1);
    v["state"]["actor_params"] = json!(walker_lab::b64::encode(&params));
    refused(&v.to_string(), "checkpoint is corrupt");
    // A file of version 1 (floats as JSON numbers) is named as such.
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["version"] = json!(1);
    refused(&v.to_string(), "version 1 is not supported");
    // Damaged base64 is named too.
    let mut v: Value = serde_json::from_str(&text).unwrap();
    v["state"]["actor_params"] = json!("@@@@");
    refused(&v.to_string(), "base64");
    // A consistent file whose config does not fit its state (resealed, as a writer that got
    // it wrong would have): refused by the restore, not by the checksum.
    let mut c = Checkpoint::from_json(&text).unwrap();
    c.config["actor"]["hidden"] = json!([32, 32]);
    let resealed = walker_lab::algo::checkpoint::Checkpoint::reseal(c);
    refused(&resealed.to_json(), "the checkpoint's actor has");
}
