//! The picture of an environment as plain data: filled polygons and lines in world metres, in
//! Gymnasium's colours and drawing order (sky, clouds, ground strips, obstacles, lidar, legs,
//! hull, flag), with Gymnasium's camera (the hull one fifth from the left of a 20 m × 13.3 m
//! view). Pure Rust, tested on the CPU; a renderer only draws it (`Scene::pack` for a 2D
//! canvas, `Scene::triangles` for the GPU).

use crate::env::bipedal_walker::{BipedalWalker, VIEWPORT_H, VIEWPORT_W};
use crate::env::lidar::{ray_directions, LIDAR_RANGE};
use crate::env::physics::{BodyPose, HULL_POLY, LEG_H, LEG_W};
use crate::env::terrain::{SCALE, TERRAIN_HEIGHT, TERRAIN_STEP};

pub type Rgba = [f32; 4];

const fn rgb(r: u8, g: u8, b: u8) -> Rgba {
    [r as f32 / 255.0, g as f32 / 255.0, b as f32 / 255.0, 1.0]
}

pub const SKY: Rgba = rgb(215, 215, 255);
pub const CLOUD: Rgba = rgb(255, 255, 255);
pub const GRASS_LIGHT: Rgba = rgb(76, 255, 76);
pub const GRASS_DARK: Rgba = rgb(76, 204, 76);
pub const OBSTACLE_FILL: Rgba = rgb(255, 255, 255);
pub const OBSTACLE_EDGE: Rgba = rgb(153, 153, 153);
pub const HULL_FILL: Rgba = rgb(127, 51, 229);
pub const HULL_EDGE: Rgba = rgb(76, 76, 127);
/// Per leg (Gymnasium's i = −1, +1): fill and edge.
pub const LEG_COLOURS: [(Rgba, Rgba); 2] =
    [(rgb(178, 101, 152), rgb(127, 76, 101)), (rgb(128, 51, 102), rgb(77, 26, 51))];
pub const LIDAR: Rgba = [1.0, 0.0, 0.0, 0.6];
pub const CONTACT: Rgba = rgb(255, 200, 0);
pub const FLAG: Rgba = rgb(230, 51, 0);
pub const BLACK: Rgba = rgb(0, 0, 0);

/// The visible window in world metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    pub x0: f32,
    pub y0: f32,
    pub width: f32,
    pub height: f32,
}

/// A filled convex polygon with an optional outline.
#[derive(Clone, Debug, PartialEq)]
pub struct Poly {
    pub points: Vec<[f32; 2]>,
    pub fill: Rgba,
    pub outline: Option<Rgba>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Line {
    pub a: [f32; 2],
    pub b: [f32; 2],
    pub color: Rgba,
}

/// Everything to draw, back to front.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub view: View,
    pub polygons: Vec<Poly>,
    pub lines: Vec<Line>,
}

/// What to draw besides the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneOptions {
    pub lidar: bool,
    pub contacts: bool,
}

impl Default for SceneOptions {
    fn default() -> Self {
        Self { lidar: true, contacts: true }
    }
}

fn transform(pose: &BodyPose, p: [f32; 2]) -> [f32; 2] {
    let (s, c) = (libm::sinf(pose.angle), libm::cosf(pose.angle));
    [pose.x + c * p[0] - s * p[1], pose.y + s * p[0] + c * p[1]]
}

fn rect(pose: &BodyPose, half_w: f32, half_h: f32) -> Vec<[f32; 2]> {
    [[-half_w, -half_h], [half_w, -half_h], [half_w, half_h], [-half_w, half_h]]
        .iter()
        .map(|&p| transform(pose, p))
        .collect()
}

impl Scene {
    /// The scene of `env` as it is now.
    pub fn of(env: &BipedalWalker, options: SceneOptions) -> Scene {
        let world = env.world();
        let hull = world.body_pose(world.robot.hull);
        let width = (VIEWPORT_W / SCALE) as f32;
        let height = (VIEWPORT_H / SCALE) as f32;
        let view = View { x0: hull.x - width / 5.0, y0: 0.0, width, height };
        let (left, right) = (view.x0 - 1.0, view.x0 + width + 1.0);
        let mut polygons = Vec::new();
        let mut lines = Vec::new();
        polygons.push(Poly {
            points: vec![[view.x0, 0.0], [view.x0 + width, 0.0], [view.x0 + width, height], [view.x0, height]],
            fill: SKY,
            outline: None,
        });
        // Clouds scroll at half speed (parallax), as in Gymnasium.
        let terrain = env.terrain();
        for cloud in &terrain.clouds {
            let pts: Vec<[f32; 2]> = cloud.iter().map(|p| [p[0] as f32 + view.x0 / 2.0, p[1] as f32]).collect();
            if pts.iter().any(|p| p[0] > left && p[0] < right) {
                polygons.push(Poly { points: pts, fill: CLOUD, outline: None });
            }
        }
        // Ground: one strip per terrain segment, alternating greens, down to y = 0.
        for i in 0..terrain.x.len().saturating_sub(1) {
            let (xa, xb) = (terrain.x[i] as f32, terrain.x[i + 1] as f32);
            if xb < left || xa > right {
                continue;
            }
            let (ya, yb) = (terrain.y[i] as f32, terrain.y[i + 1] as f32);
            polygons.push(Poly {
                points: vec![[xa, ya], [xb, yb], [xb, 0.0], [xa, 0.0]],
                fill: if i % 2 == 0 { GRASS_LIGHT } else { GRASS_DARK },
                outline: None,
            });
            lines.push(Line { a: [xa, ya], b: [xb, yb], color: OBSTACLE_FILL });
        }
        for q in &terrain.obstacles {
            let pts: Vec<[f32; 2]> = q.iter().map(|p| [p[0] as f32, p[1] as f32]).collect();
            if pts.iter().any(|p| p[0] > left && p[0] < right) {
                polygons.push(Poly { points: pts, fill: OBSTACLE_FILL, outline: Some(OBSTACLE_EDGE) });
            }
        }
        // Start flag.
        let (fx, fy) = ((TERRAIN_STEP * 3.0) as f32, TERRAIN_HEIGHT as f32);
        let top = fy + 50.0 / SCALE as f32;
        lines.push(Line { a: [fx, fy], b: [fx, top], color: BLACK });
        polygons.push(Poly {
            points: vec![
                [fx, top],
                [fx, top - 10.0 / SCALE as f32],
                [fx + 25.0 / SCALE as f32, top - 5.0 / SCALE as f32],
            ],
            fill: FLAG,
            outline: Some(BLACK),
        });
        // Lidar: the ten rays to where they hit.
        if options.lidar {
            for (dir, &frac) in ray_directions().iter().zip(env.lidar()) {
                let d = frac * LIDAR_RANGE;
                lines.push(Line { a: [hull.x, hull.y], b: [hull.x + dir[0] * d, hull.y + dir[1] * d], color: LIDAR });
            }
        }
        // Legs (thigh, shin per side), then the hull on top.
        for (k, &h) in world.robot.legs.iter().enumerate() {
            let pose = world.body_pose(h);
            let half_w = if k % 2 == 0 { LEG_W / 2.0 } else { 0.8 * LEG_W / 2.0 };
            let (fill, edge) = LEG_COLOURS[k / 2];
            polygons.push(Poly { points: rect(&pose, half_w, LEG_H / 2.0), fill, outline: Some(edge) });
        }
        if options.contacts {
            for (side, &touching) in env.leg_contact().iter().enumerate() {
                if touching {
                    let shin = world.body_pose(world.robot.legs[2 * side + 1]);
                    let foot = transform(&shin, [0.0, -LEG_H / 2.0]);
                    let r = 0.15;
                    polygons.push(Poly {
                        points: vec![
                            [foot[0], foot[1] - r],
                            [foot[0] + r, foot[1]],
                            [foot[0], foot[1] + r],
                            [foot[0] - r, foot[1]],
                        ],
                        fill: CONTACT,
                        outline: Some(BLACK),
                    });
                }
            }
        }
        let hull_points =
            HULL_POLY.iter().map(|p| transform(&hull, [p[0] / SCALE as f32, p[1] / SCALE as f32])).collect();
        polygons.push(Poly { points: hull_points, fill: HULL_FILL, outline: Some(HULL_EDGE) });
        Scene { view, polygons, lines }
    }

    /// Flat numbers for a 2D canvas: the view `[x0, y0, width, height]`, then per item
    /// `[kind, n, r, g, b, a, x0, y0, …, x(n−1), y(n−1)]` with kind 0 = filled polygon,
    /// 1 = polygon outline, 2 = line (n = 2), in drawing order.
    pub fn pack(&self) -> Vec<f32> {
        let mut out = vec![self.view.x0, self.view.y0, self.view.width, self.view.height];
        let mut item = |kind: f32, color: Rgba, pts: &[[f32; 2]]| {
            out.extend([kind, pts.len() as f32]);
            out.extend(color);
            out.extend(pts.iter().flatten());
        };
        for p in &self.polygons {
            item(0.0, p.fill, &p.points);
            if let Some(c) = p.outline {
                item(1.0, c, &p.points);
            }
        }
        for l in &self.lines {
            item(2.0, l.color, &[l.a, l.b]);
        }
        out
    }

    /// Triangles for the GPU, `[x, y, r, g, b, a]` per vertex in world metres: each convex
    /// polygon as a fan, each line as a quad `line_width` metres wide.
    pub fn triangles(&self, line_width: f32) -> Vec<[f32; 6]> {
        let mut v = Vec::new();
        let vertex = |p: [f32; 2], c: Rgba| [p[0], p[1], c[0], c[1], c[2], c[3]];
        for p in &self.polygons {
            for i in 1..p.points.len().saturating_sub(1) {
                v.extend([vertex(p.points[0], p.fill), vertex(p.points[i], p.fill), vertex(p.points[i + 1], p.fill)]);
            }
        }
        for l in &self.lines {
            let (dx, dy) = (l.b[0] - l.a[0], l.b[1] - l.a[1]);
            let len = (dx * dx + dy * dy).sqrt().max(1e-6);
            let (nx, ny) = (-dy / len * line_width / 2.0, dx / len * line_width / 2.0);
            let q = [
                [l.a[0] + nx, l.a[1] + ny],
                [l.a[0] - nx, l.a[1] - ny],
                [l.b[0] - nx, l.b[1] - ny],
                [l.b[0] + nx, l.b[1] + ny],
            ];
            v.extend([vertex(q[0], l.color), vertex(q[1], l.color), vertex(q[2], l.color)]);
            v.extend([vertex(q[0], l.color), vertex(q[2], l.color), vertex(q[3], l.color)]);
        }
        v
    }
}
