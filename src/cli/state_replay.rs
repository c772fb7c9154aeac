//! `wl replay --states`: the one-step replay against Box2D's recorded states
//! (`walker_lab::env::state_replay`), summarised by contact state and before falls, with the
//! worst steps.

use serde_json::json;
use walker_lab::env::physics::BOX2D_ANGULAR_SLOP;
use walker_lab::env::state_replay::{self, ErrorSummary, Recording, StepError};
use walker_lab::env::PhysicsSettings;

/// Steps before a fall that count as "before a fall" in the one-step replay's summary.
const BEFORE_FALL: usize = 25;

pub fn replay_states(
    physics: &PhysicsSettings,
    path: &str,
    floor: bool,
    worst: usize,
    json_out: bool,
) -> Result<(), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("--states {path}: {e}"))?;
    let mut rec = Recording::parse(&text).map_err(|e| format!("--states {path}: {e}"))?;
    if floor {
        for ep in &mut rec.episodes {
            *ep = state_replay::own_episode(physics, ep);
        }
    }
    // (episode index, error) for every step of every episode.
    let mut all: Vec<(usize, StepError)> = Vec::new();
    let mut before_fall: Vec<StepError> = Vec::new();
    for (i, ep) in rec.episodes.iter().enumerate() {
        let errors = state_replay::replay_episode(physics, ep);
        if ep.fell {
            before_fall.extend(errors[errors.len().saturating_sub(BEFORE_FALL)..].iter().cloned());
        }
        all.extend(errors.into_iter().map(|e| (i, e)));
    }
    let feet = |n: usize| move |e: &&&StepError| e.box2d_contacts.iter().filter(|&&c| c).count() == n;
    let errors: Vec<&StepError> = all.iter().map(|(_, e)| e).collect();
    let rows: Vec<(String, Option<ErrorSummary>)> = vec![
        ("all steps".into(), ErrorSummary::of(errors.iter().copied())),
        ("no foot down (Box2D)".into(), ErrorSummary::of(errors.iter().filter(feet(0)).copied())),
        ("one foot down".into(), ErrorSummary::of(errors.iter().filter(feet(1)).copied())),
        ("both feet down".into(), ErrorSummary::of(errors.iter().filter(feet(2)).copied())),
        (format!("last {BEFORE_FALL} steps before a fall"), ErrorSummary::of(&before_fall)),
    ];
    let mut ranked: Vec<&(usize, StepError)> = all.iter().collect();
    ranked.sort_by(|a, b| b.1.max_joint_speed().total_cmp(&a.1.max_joint_speed()));
    ranked.truncate(worst);
    let fell = rec.episodes.iter().filter(|e| e.fell).count();
    // Past the limit by more than twice the slop: beyond where Box2D's position correction holds a knee.
    let past = rec.episodes.iter().map(|e| e.knees_past_limit(2.0 * BOX2D_ANGULAR_SLOP)).sum::<usize>();
    if json_out {
        for (name, s) in &rows {
            println!("{}", json!({ "states": path, "steps": name, "error": s }));
        }
        for (i, e) in &ranked {
            let ep = &rec.episodes[*i];
            println!(
                "{}",
                json!({ "worst": { "seed": ep.seed, "t": e.t, "joint_speed": e.joint_speed, "hull_velocity": e.hull_velocity,
                "box2d_contacts": e.box2d_contacts, "our_contacts": e.our_contacts, "action": ep.steps[e.t].action } })
            );
        }
        println!(
            "{}",
            json!({ "summary": "replay_states", "states": path, "episodes": rec.episodes.len(), "fell": fell,
            "steps": all.len(), "knees_past_limit": past, "floor": floor, "physics": physics })
        );
        return Ok(());
    }
    println!(
        "{path}{}: {} episodes ({fell} fell in Box2D), {} steps, each from {} state; our |Δ| after one step:",
        if floor { " (--floor: our own episodes under its actions)" } else { "" },
        rec.episodes.len(),
        all.len(),
        if floor { "our own" } else { "Box2D's" }
    );
    println!(
        "knees more than twice Box2D's slop past their limit (foot strikes solved in a time-of-impact sub-step): {past} of {} knee-steps",
        2 * all.len()
    );
    println!(
        "{:<32} {:>6}  {:>15}  {:>15}  {:>15}  {:>17}  {:>9}  {:>8}",
        "steps", "n", "hull vx m/s", "hull vy m/s", "hull ω rad/s", "joint speed rad/s", "angle rad", "contacts"
    );
    println!(
        "{:<32} {:>6}  {:>15}  {:>15}  {:>15}  {:>17}  {:>9}  {:>8}",
        "", "", "mean / p95", "mean / p95", "mean / p95", "mean / p95", "mean", "differ"
    );
    for (name, s) in &rows {
        match s {
            Some(s) => println!(
                "{name:<32} {:>6}  {:>7.4} / {:<6.4}  {:>7.4} / {:<6.4}  {:>7.4} / {:<6.4}  {:>8.4} / {:<7.4}  {:>9.5}  {:>7.1}%",
                s.steps,
                s.hull_velocity_mean[0],
                s.hull_velocity_p95[0],
                s.hull_velocity_mean[1],
                s.hull_velocity_p95[1],
                s.hull_velocity_mean[2],
                s.hull_velocity_p95[2],
                s.joint_speed_mean,
                s.joint_speed_p95,
                s.joint_angle_mean,
                100.0 * s.contacts_disagree
            ),
            None => println!("{name:<32} {:>6}", 0),
        }
    }
    println!("the {} steps with the largest joint-speed error:", ranked.len());
    for (i, e) in &ranked {
        let ep = &rec.episodes[*i];
        let a = ep.steps[e.t].action;
        println!(
            "  seed {} t={:<5} joint speed |Δ| {:?}  hull |Δ| {:?}  feet Box2D {:?} ours {:?}  action [{:.2}, {:.2}, {:.2}, {:.2}]{}",
            ep.seed,
            e.t,
            e.joint_speed.map(|x| (x * 1000.0).round() / 1000.0),
            e.hull_velocity.map(|x| (x * 1000.0).round() / 1000.0),
            e.box2d_contacts.map(u8::from),
            e.our_contacts.map(u8::from),
            a[0],
            a[1],
            a[2],
            a[3],
            if ep.fell && e.t + BEFORE_FALL >= ep.steps.len() { "  (before the fall)" } else { "" }
        );
    }
    Ok(())
}
