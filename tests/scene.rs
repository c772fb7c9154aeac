#![cfg(not(target_arch = "wasm32"))]
//! The pure scene against the physics it pictures: the hull and legs are drawn where the bodies
//! are, the camera follows the hull as Gymnasium's does, the ground covers the view, obstacles
//! and contact markers appear when they should, and the packed and triangle forms agree.

use walker_lab::env::{BipedalWalker, EnvConfig, Heuristic, HeuristicParams};
use walker_lab::render::scene::{
    Item, BLACK, CONTACT, EDGE_DARK, EDGE_LIGHT, FLAG, GROUND, HULL_FILL, LEG_COLOURS, LIDAR, OBSTACLE_EDGE,
    OBSTACLE_FILL, SKY,
};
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
    let hull = scene.polygons().find(|p| p.fill == HULL_FILL).expect("hull drawn");
    assert_eq!(hull.points.len(), 5);
    // The pentagon's vertex centroid sits within its 1.1 m × 0.6 m extent of the body origin.
    let c = centroid(&hull.points);
    assert!((c[0] - hx).abs() < 0.6 && (c[1] - hy).abs() < 0.3, "hull centroid {c:?} vs body {hx},{hy}");
    // The camera keeps the hull 4 m (one fifth of the view) from the left.
    assert!((hx - scene.view.x0 - scene.view.width / 5.0).abs() < 1e-4);
    let legs = scene.polygons().filter(|p| LEG_COLOURS.iter().any(|c| c.0 == p.fill)).count();
    assert_eq!(legs, 4);
    // Everything finite; the sky first, covering the view.
    assert_eq!(scene.polygons().next().unwrap().fill, SKY);
    assert!(scene.polygons().flat_map(|p| &p.points).all(|p| p[0].is_finite() && p[1].is_finite()));
    // Lidar: ten rays from the hull.
    let rays: Vec<_> = scene.lines().filter(|l| l.color == LIDAR).collect();
    assert_eq!(rays.len(), 10);
    assert!(rays.iter().all(|l| l.a == [hx, hy]));
}

#[test]
fn the_ground_covers_the_view_and_hardcore_obstacles_appear() {
    let mut env = BipedalWalker::new(EnvConfig::hardcore());
    env.reset(3);
    let scene = Scene::of(&env, SceneOptions::default());
    let v = scene.view;
    let ground_x: Vec<f32> =
        scene.polygons().filter(|p| p.points.len() == 4 && p.points[3][1] == 0.0).map(|p| p.points[0][0]).collect();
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
        let drawn = scene.polygons().filter(|p| p.fill == OBSTACLE_FILL && p.outline == Some(OBSTACLE_EDGE)).count();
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
        let markers = Scene::of(&env, SceneOptions::default()).polygons().filter(|p| p.fill == CONTACT).count();
        let flags = env.leg_contact().iter().filter(|&&c| c).count();
        assert_eq!(markers, flags);
        checked += flags;
        let off = Scene::of(&env, SceneOptions { lidar: false, contacts: false, ..SceneOptions::default() });
        assert!(off.polygons().all(|p| p.fill != CONTACT) && off.lines().all(|l| l.color != LIDAR));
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
    let outlines = scene.polygons().filter(|p| p.outline.is_some()).count();
    assert_eq!(items, scene.polygons().count() + outlines + scene.lines().count());
    // Triangles: a fan per polygon, a quad per outline edge and per line.
    let tris = scene.triangles(0.03);
    let want: usize = scene
        .polygons()
        .map(|p| 3 * (p.points.len() - 2) + if p.outline.is_some() { 6 * p.points.len() } else { 0 })
        .sum::<usize>()
        + 6 * scene.lines().count();
    assert_eq!(tris.len(), want);
}

#[test]
fn drawing_order_and_colours_follow_gymnasium() {
    // Spec §13: sky, clouds, ground fill, lidar, terrain edges and obstacles, legs (the −1 side
    // first), hull, flag. Each kind's first and last position in the draw list must be in order.
    let mut env = BipedalWalker::new(EnvConfig::hardcore());
    env.reset(3);
    let scene = Scene::of(&env, SceneOptions::default());
    let kind = |it: &Item| -> usize {
        match it {
            Item::Poly(p) if p.fill == SKY => 0,
            Item::Poly(p) if p.fill == [1.0, 1.0, 1.0, 1.0] && p.outline.is_none() => 1, // clouds
            Item::Poly(p) if p.fill == GROUND => 2,
            Item::Line(l) if l.color == LIDAR => 3,
            Item::Line(l) if l.color == EDGE_LIGHT || l.color == EDGE_DARK => 4,
            Item::Poly(p) if p.fill == OBSTACLE_FILL => 4,
            Item::Poly(p) if p.fill == LEG_COLOURS[0].0 => 5,
            Item::Poly(p) if p.fill == LEG_COLOURS[1].0 => 6,
            Item::Poly(p) if p.fill == CONTACT => 7,
            Item::Poly(p) if p.fill == HULL_FILL => 8,
            Item::Line(l) if l.color == BLACK => 9,
            Item::Poly(p) if p.fill == FLAG => 9,
            other => panic!("an item of no known kind: {other:?}"),
        }
    };
    let kinds: Vec<usize> = scene.items.iter().map(kind).collect();
    assert!(kinds.windows(2).all(|w| w[0] <= w[1]), "draw order {kinds:?}");
    for k in [0, 2, 3, 4, 5, 6, 8, 9] {
        assert!(kinds.contains(&k), "kind {k} drawn");
    }
    // The terrain line alternates its two greens.
    let edges: Vec<_> = scene.lines().filter(|l| l.color == EDGE_LIGHT || l.color == EDGE_DARK).collect();
    assert!(edges.windows(2).all(|w| w[0].color != w[1].color));
}

#[test]
fn the_camera_stops_at_the_start_of_the_world() {
    // Walking backwards past x = 4 m the view stays at [0, 20] m, as Gymnasium's max(0, scroll).
    let mut env = BipedalWalker::new(EnvConfig::default());
    env.reset(0);
    let mut min_x0 = f32::MAX;
    for _ in 0..400 {
        let s = env.step(&[-1.0, 0.5, -1.0, 0.5]).unwrap();
        let scene = Scene::of(&env, SceneOptions::default());
        assert!(scene.view.x0 >= 0.0);
        let hx = env.hull_position()[0];
        assert_eq!(scene.view.x0, (hx - 4.0).max(0.0));
        min_x0 = min_x0.min(scene.view.x0);
        if s.terminated {
            break;
        }
    }
    assert!(min_x0 < 0.67, "the walker moved back (view x0 down to {min_x0})");
}

#[test]
fn a_hull_colour_paints_the_hull_and_nothing_else() {
    let mut env = BipedalWalker::new(EnvConfig::default());
    env.reset(1);
    let teal = [0.1, 0.5, 0.6, 1.0];
    let plain = Scene::of(&env, SceneOptions::default());
    let painted = Scene::of(&env, SceneOptions { hull: Some(teal), ..SceneOptions::default() });
    assert_eq!(painted.polygons().filter(|p| p.fill == teal).count(), 1, "one hull, painted");
    assert!(painted.polygons().all(|p| p.fill != HULL_FILL), "no purple left");
    // Everything else is the same scene.
    let others = |s: &Scene| s.polygons().filter(|p| p.fill != teal && p.fill != HULL_FILL).count();
    assert_eq!(others(&plain), others(&painted));
}
