#![cfg(not(target_arch = "wasm32"))]
//! The pure scene against the physics it pictures: the hull and legs are drawn where the bodies
//! are, the camera follows the hull as Gymnasium's does, the ground covers the view, obstacles
//! and contact markers appear when they should, and the packed and triangle forms agree.

use walker_lab::env::{BipedalWalker, EnvConfig, Heuristic, HeuristicParams};
use walker_lab::render::scene::{CONTACT, HULL_FILL, LEG_COLOURS, LIDAR, OBSTACLE_EDGE, OBSTACLE_FILL, SKY};
use walker_lab::render::{Scene, SceneOptions};

fn centroid(points: &[[f32; 2]]) -> [f32; 2] {
    let n = points.len() as f32;
    [points.iter().map(|p| p[0]).sum::<f32>() / n, points.iter().map(|p| p[1]).sum::<f32>() / n]
}

#[test]
fn the_walker_is_drawn_where_the_physics_puts_it() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    env.reset(3);
    let mut h = Heuristic::new(HeuristicParams::tuned());
    let mut obs = env.reset(3);
    for _ in 0..200 {
        obs = env.step(&h.act(&obs)).unwrap().obs;
    }
    let scene = Scene::of(&env, SceneOptions::default());
    let [hx, hy] = env.hull_position();
    let hull = scene.polygons.iter().rev().find(|p| p.fill == HULL_FILL).expect("hull drawn");
    assert_eq!(hull.points.len(), 5);
    // The pentagon's vertex centroid sits within its 1.1 m × 0.6 m extent of the body origin.
    let c = centroid(&hull.points);
    assert!((c[0] - hx).abs() < 0.6 && (c[1] - hy).abs() < 0.3, "hull centroid {c:?} vs body {hx},{hy}");
    // Drawn last (on top), legs just before it, and the camera keeps the hull 1/5 from the left.
    assert_eq!(scene.polygons.last().unwrap().fill, HULL_FILL);
    assert!((hx - scene.view.x0 - scene.view.width / 5.0).abs() < 1e-4);
    let legs = scene.polygons.iter().filter(|p| LEG_COLOURS.iter().any(|c| c.0 == p.fill)).count();
    assert_eq!(legs, 4);
    // Everything finite; the sky first, covering the view.
    assert_eq!(scene.polygons[0].fill, SKY);
    assert!(scene.polygons.iter().flat_map(|p| &p.points).all(|p| p[0].is_finite() && p[1].is_finite()));
    // Lidar: ten rays from the hull.
    let rays: Vec<_> = scene.lines.iter().filter(|l| l.color == LIDAR).collect();
    assert_eq!(rays.len(), 10);
    assert!(rays.iter().all(|l| l.a == [hx, hy]));
}

#[test]
fn the_ground_covers_the_view_and_hardcore_obstacles_appear() {
    let mut env = BipedalWalker::new(EnvConfig::hardcore());
    env.reset(3);
    let scene = Scene::of(&env, SceneOptions::default());
    let v = scene.view;
    let ground_x: Vec<f32> = scene
        .polygons
        .iter()
        .filter(|p| p.points.len() == 4 && p.points[3][1] == 0.0)
        .map(|p| p.points[0][0])
        .collect();
    assert!(ground_x.iter().any(|&x| x <= v.x0.max(0.0) + 0.5), "ground starts at the view's left");
    assert!(ground_x.iter().any(|&x| x >= v.x0 + v.width - 1.0), "ground reaches the view's right");
    // Every obstacle with a vertex in the view is drawn, in the obstacle colours; over a few
    // seeds some are in view at the start.
    let mut seen = 0;
    for seed in 0..20 {
        env.reset(seed);
        let scene = Scene::of(&env, SceneOptions::default());
        let v = scene.view;
        let want = env
            .terrain()
            .obstacles
            .iter()
            .filter(|q| q.iter().any(|p| (p[0] as f32) > v.x0 - 1.0 && (p[0] as f32) < v.x0 + v.width + 1.0))
            .count();
        let drawn =
            scene.polygons.iter().filter(|p| p.fill == OBSTACLE_FILL && p.outline == Some(OBSTACLE_EDGE)).count();
        assert_eq!(drawn, want, "seed {seed}");
        seen += drawn;
    }
    assert!(seen > 0, "some hardcore obstacle is in view at the start of some seed");
}

#[test]
fn contact_markers_follow_the_leg_contact_flags() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    let mut obs = env.reset(0);
    let mut h = Heuristic::new(HeuristicParams::tuned());
    let mut checked = 0;
    for _ in 0..300 {
        obs = env.step(&h.act(&obs)).unwrap().obs;
        let markers = Scene::of(&env, SceneOptions::default()).polygons.iter().filter(|p| p.fill == CONTACT).count();
        let flags = env.leg_contact().iter().filter(|&&c| c).count();
        assert_eq!(markers, flags);
        checked += flags;
        let off = Scene::of(&env, SceneOptions { lidar: false, contacts: false });
        assert!(off.polygons.iter().all(|p| p.fill != CONTACT) && off.lines.iter().all(|l| l.color != LIDAR));
    }
    assert!(checked > 0, "the walker touched the ground");
}

#[test]
fn packed_and_triangle_forms_carry_every_polygon() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    env.reset(1);
    let scene = Scene::of(&env, SceneOptions::default());
    let packed = scene.pack();
    assert_eq!(&packed[..4], &[scene.view.x0, scene.view.y0, scene.view.width, scene.view.height]);
    // Walk the packed items and count them.
    let (mut i, mut items) = (4, 0);
    while i < packed.len() {
        let n = packed[i + 1] as usize;
        i += 6 + 2 * n;
        items += 1;
    }
    assert_eq!(i, packed.len());
    let outlines = scene.polygons.iter().filter(|p| p.outline.is_some()).count();
    assert_eq!(items, scene.polygons.len() + outlines + scene.lines.len());
    let tris = scene.triangles(0.03);
    let want: usize = scene.polygons.iter().map(|p| 3 * (p.points.len() - 2)).sum::<usize>() + 6 * scene.lines.len();
    assert_eq!(tris.len(), want);
}
