//! The picture of an environment as plain data: filled polygons and lines in world metres, in
//! Gymnasium's colours and drawing order (`../shared/spec/bipedal_walker.md` §13: sky, clouds,
//! ground fill, lidar, terrain edges and obstacles, legs, hull, flag), with Gymnasium's camera
//! (the hull 4 m from the left of a 20 m × 13.3 m view). Two deliberate differences: all ten
//! lidar rays are drawn (Gymnasium sweeps one ray per frame), and feet touching the ground get
//! a marker. Pure Rust, tested on the CPU; a renderer only draws it (`Scene::pack` for a 2D
//! canvas, `Scene::triangles` for the GPU).

use crate::env::bipedal_walker::{BipedalWalker, VIEWPORT_H, VIEWPORT_W};
use crate::env::lidar::{ray_directions, LIDAR_RANGE};
use crate::env::physics::{BodyPose, HULL_POLY};
use crate::env::terrain::{SCALE, TERRAIN_HEIGHT, TERRAIN_STEP};

pub type Rgba = [f32; 4];

const fn rgb(r: u8, g: u8, b: u8) -> Rgba {
    [r as f32 / 255.0, g as f32 / 255.0, b as f32 / 255.0, 1.0]
}

pub const SKY: Rgba = rgb(215, 215, 255);
pub const CLOUD: Rgba = rgb(255, 255, 255);
/// The ground below the terrain line.
pub const GROUND: Rgba = rgb(102, 153, 76);
/// The terrain line's segments, alternating.
pub const EDGE_LIGHT: Rgba = rgb(76, 255, 76);
pub const EDGE_DARK: Rgba = rgb(76, 204, 76);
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

#[derive(Clone, Debug, PartialEq)]
pub enum Item {
    Poly(Poly),
    Line(Line),
}

/// Everything to draw, back to front.
#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub view: View,
    pub items: Vec<Item>,
}

/// What to draw besides the world.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SceneOptions {
    pub lidar: bool,
    pub contacts: bool,
    /// The hull's fill instead of Gymnasium's purple: the page paints a run's walker in the
    /// run's colour on the chart.
    pub hull: Option<Rgba>,
}

impl Default for SceneOptions {
    fn default() -> Self {
        Self { lidar: true, contacts: true, hull: None }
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
        let view = View { x0: (hull.x - width / 5.0).max(0.0), y0: 0.0, width, height };
        let (left, right) = (view.x0, view.x0 + width);
        let mut items = Vec::new();
        let poly = |points, fill, outline| Item::Poly(Poly { points, fill, outline });
        let line = |a, b, color| Item::Line(Line { a, b, color });
        items.push(poly(
            vec![[view.x0, 0.0], [view.x0 + width, 0.0], [view.x0 + width, height], [view.x0, height]],
            SKY,
            None,
        ));
        // Clouds scroll at half speed (parallax), as in Gymnasium.
        let terrain = env.terrain();
        for cloud in &terrain.clouds {
            let pts: Vec<[f32; 2]> = cloud.iter().map(|p| [p[0] as f32 + view.x0 / 2.0, p[1] as f32]).collect();
            if pts.iter().any(|p| p[0] > left - 3.0 && p[0] < right + 3.0) {
                items.push(poly(pts, CLOUD, None));
            }
        }
        // Ground: one fill polygon per terrain segment in view, down to y = 0.
        let segments: Vec<usize> = (0..terrain.x.len().saturating_sub(1))
            .filter(|&i| terrain.x[i + 1] as f32 >= left && (terrain.x[i] as f32) <= right)
            .collect();
        let vertex = |i: usize| [terrain.x[i] as f32, terrain.y[i] as f32];
        for &i in &segments {
            let (a, b) = (vertex(i), vertex(i + 1));
            items.push(poly(vec![a, b, [b[0], 0.0], [a[0], 0.0]], GROUND, None));
        }
        // Lidar: the ten rays to where they hit.
        if options.lidar {
            for (dir, &frac) in ray_directions().iter().zip(env.lidar()) {
                let d = frac * LIDAR_RANGE;
                items.push(line([hull.x, hull.y], [hull.x + dir[0] * d, hull.y + dir[1] * d], LIDAR));
            }
        }
        // Terrain bodies: the edges in alternating greens, then the obstacles.
        for &i in &segments {
            items.push(line(vertex(i), vertex(i + 1), if i % 2 == 0 { EDGE_LIGHT } else { EDGE_DARK }));
        }
        for q in &terrain.obstacles {
            let pts: Vec<[f32; 2]> = q.iter().map(|p| [p[0] as f32, p[1] as f32]).collect();
            if pts.iter().any(|p| p[0] > left - 1.0 && p[0] < right + 1.0) {
                items.push(poly(pts, OBSTACLE_FILL, Some(OBSTACLE_EDGE)));
            }
        }
        // Legs (thigh, shin; the −1 side first, behind), contact markers, then the hull.
        for (k, &h) in world.robot.legs.iter().enumerate() {
            let pose = world.body_pose(h);
            let [half_w, half_h] = world.leg_half_extents(k);
            let (fill, edge) = LEG_COLOURS[k / 2];
            items.push(poly(rect(&pose, half_w, half_h), fill, Some(edge)));
        }
        if options.contacts {
            for (side, &touching) in env.leg_contact().iter().enumerate() {
                if touching {
                    let shin = world.body_pose(world.robot.legs[2 * side + 1]);
                    let [x, y] = transform(&shin, [0.0, -world.leg_half_extents(1)[1]]);
                    let r = 0.15;
                    items.push(poly(vec![[x, y - r], [x + r, y], [x, y + r], [x - r, y]], CONTACT, Some(BLACK)));
                }
            }
        }
        let hull_points =
            HULL_POLY.iter().map(|p| transform(&hull, [p[0] / SCALE as f32, p[1] / SCALE as f32])).collect();
        items.push(poly(hull_points, options.hull.unwrap_or(HULL_FILL), Some(HULL_EDGE)));
        // The start flag: a black pole and a red pennant.
        let (fx, fy) = ((TERRAIN_STEP * 3.0) as f32, TERRAIN_HEIGHT as f32);
        let top = fy + 50.0 / SCALE as f32;
        items.push(line([fx, fy], [fx, top], BLACK));
        items.push(poly(
            vec![[fx, top], [fx, top - 10.0 / SCALE as f32], [fx + 25.0 / SCALE as f32, top - 5.0 / SCALE as f32]],
            FLAG,
            Some(BLACK),
        ));
        Scene { view, items }
    }

    pub fn polygons(&self) -> impl Iterator<Item = &Poly> {
        self.items.iter().filter_map(|i| if let Item::Poly(p) = i { Some(p) } else { None })
    }

    pub fn lines(&self) -> impl Iterator<Item = &Line> {
        self.items.iter().filter_map(|i| if let Item::Line(l) = i { Some(l) } else { None })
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
        for it in &self.items {
            match it {
                Item::Poly(p) => {
                    item(0.0, p.fill, &p.points);
                    if let Some(c) = p.outline {
                        item(1.0, c, &p.points);
                    }
                }
                Item::Line(l) => item(2.0, l.color, &[l.a, l.b]),
            }
        }
        out
    }

    /// Triangles for the GPU, `[x, y, r, g, b, a]` per vertex in world metres, in drawing
    /// order: each convex polygon as a fan (then its outline), each line as a quad
    /// `line_width` metres wide.
    pub fn triangles(&self, line_width: f32) -> Vec<[f32; 6]> {
        let mut v = Vec::new();
        let vertex = |p: [f32; 2], c: Rgba| [p[0], p[1], c[0], c[1], c[2], c[3]];
        let quad = |v: &mut Vec<[f32; 6]>, a: [f32; 2], b: [f32; 2], c: Rgba| {
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let len = (dx * dx + dy * dy).sqrt().max(1e-6);
            let (nx, ny) = (-dy / len * line_width / 2.0, dx / len * line_width / 2.0);
            let q = [[a[0] + nx, a[1] + ny], [a[0] - nx, a[1] - ny], [b[0] - nx, b[1] - ny], [b[0] + nx, b[1] + ny]];
            v.extend([vertex(q[0], c), vertex(q[1], c), vertex(q[2], c)]);
            v.extend([vertex(q[0], c), vertex(q[2], c), vertex(q[3], c)]);
        };
        for it in &self.items {
            match it {
                Item::Poly(p) => {
                    for i in 1..p.points.len().saturating_sub(1) {
                        v.extend([
                            vertex(p.points[0], p.fill),
                            vertex(p.points[i], p.fill),
                            vertex(p.points[i + 1], p.fill),
                        ]);
                    }
                    if let Some(c) = p.outline {
                        for (i, &a) in p.points.iter().enumerate() {
                            quad(&mut v, a, p.points[(i + 1) % p.points.len()], c);
                        }
                    }
                }
                Item::Line(l) => quad(&mut v, l.a, l.b, l.color),
            }
        }
        v
    }
}
