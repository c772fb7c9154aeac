//! Terrain generation: Gymnasium's state machine (spec §12) over a stream of [`Draws`].
//!
//! Normal terrain is endless grass: a damped random walk of the ground height. Hardcore terrain
//! alternates grass with stumps, stairs and pits. The generator is a pure function of the draws,
//! so feeding it the draws Gymnasium recorded reproduces Gymnasium's terrain exactly (tested
//! against `bipedal_fixtures.json`). Geometry is computed in f64, as Python does; Box2D then
//! stores it in f32, which is what the physics uses.

use super::rng::Draws;

/// Metres per Gymnasium "pixel".
pub const SCALE: f64 = 30.0;
pub const TERRAIN_STEP: f64 = 14.0 / SCALE;
pub const TERRAIN_LENGTH: usize = 200;
pub const TERRAIN_HEIGHT: f64 = 400.0 / SCALE / 4.0;
pub const TERRAIN_GRASS: i64 = 10;
pub const TERRAIN_STARTPAD: i64 = 20;
/// Friction of every terrain fixture.
pub const FRICTION: f32 = 2.5;

const CLOUD_COUNT: usize = TERRAIN_LENGTH / 20;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum State {
    Grass,
    Stump,
    Stairs,
    Pit,
}

impl State {
    fn from_index(i: i64) -> Self {
        match i {
            1 => State::Stump,
            2 => State::Stairs,
            3 => State::Pit,
            _ => State::Grass,
        }
    }
}

/// A convex quadrilateral obstacle, corners in the source's (clockwise) order.
pub type Quad = [[f64; 2]; 4];

/// A generated track: the ground polyline, the hardcore obstacles and the (visual) clouds.
#[derive(Clone, Debug, PartialEq)]
pub struct Terrain {
    /// Vertex x, `i · TERRAIN_STEP` for i = 0..200.
    pub x: Vec<f64>,
    /// Vertex y (ground height).
    pub y: Vec<f64>,
    /// Obstacle boxes in creation order (stumps, stair blocks, pit walls).
    pub obstacles: Vec<Quad>,
    /// Cloud polygons, 5 vertices each (rendering only; generated because they consume draws).
    pub clouds: Vec<[[f64; 2]; 5]>,
}

impl Terrain {
    /// Runs the terrain state machine, then draws the clouds, consuming draws in Gymnasium's order.
    pub fn generate(hardcore: bool, rng: &mut impl Draws) -> Self {
        let mut t = Terrain {
            x: Vec::with_capacity(TERRAIN_LENGTH),
            y: Vec::with_capacity(TERRAIN_LENGTH),
            obstacles: Vec::new(),
            clouds: Vec::with_capacity(CLOUD_COUNT),
        };
        t.generate_ground(hardcore, rng);
        t.generate_clouds(rng);
        t
    }

    fn generate_ground(&mut self, hardcore: bool, rng: &mut impl Draws) {
        let step = TERRAIN_STEP;
        let mut state = State::Grass;
        let mut velocity = 0.0f64;
        let mut y = TERRAIN_HEIGHT;
        let mut counter = TERRAIN_STARTPAD;
        let mut oneshot = false;
        let (mut stair_steps, mut stair_width, mut stair_height) = (0i64, 0i64, 0i64);
        let mut original_y = 0.0f64;

        for i in 0..TERRAIN_LENGTH {
            let x = i as f64 * step;
            self.x.push(x);
            match (state, oneshot) {
                (State::Grass, false) => {
                    velocity = 0.8 * velocity + 0.01 * sign(TERRAIN_HEIGHT - y);
                    if i as i64 > TERRAIN_STARTPAD {
                        velocity += rng.uniform(-1.0, 1.0) / SCALE;
                    }
                    y += velocity;
                }
                (State::Pit, true) => {
                    let c = rng.integers(3, 5) as f64;
                    let wall = |x0: f64| -> Quad {
                        [[x0, y], [x0 + step, y], [x0 + step, y - 4.0 * step], [x0, y - 4.0 * step]]
                    };
                    self.obstacles.push(wall(x));
                    self.obstacles.push(wall(x + c * step));
                    counter = c as i64 + 2;
                    original_y = y;
                }
                (State::Pit, false) => {
                    y = original_y;
                    if counter > 1 {
                        y -= 4.0 * step;
                    }
                }
                (State::Stump, true) => {
                    let c = rng.integers(1, 3);
                    let s = c as f64 * step;
                    self.obstacles.push([[x, y], [x + s, y], [x + s, y + s], [x, y + s]]);
                    counter = c;
                }
                (State::Stairs, true) => {
                    stair_height = if rng.random() > 0.5 { 1 } else { -1 };
                    stair_width = rng.integers(4, 5);
                    stair_steps = rng.integers(3, 5);
                    original_y = y;
                    let (w, h) = (stair_width as f64, stair_height as f64);
                    for s in 0..stair_steps {
                        let s = s as f64;
                        let (x0, x1) = (x + s * w * step, x + (s + 1.0) * w * step);
                        let (y_bottom, y_top) = (y + (s * h - 1.0) * step, y + s * h * step);
                        self.obstacles.push([[x0, y_top], [x1, y_top], [x1, y_bottom], [x0, y_bottom]]);
                    }
                    counter = stair_steps * stair_width;
                }
                (State::Stairs, false) => {
                    // Python 3 float division: the edge under the stairs is a ramp, not steps.
                    let s = (stair_steps * stair_width - counter - stair_height) as f64;
                    let n = s / stair_width as f64;
                    y = original_y + n * stair_height as f64 * step;
                }
                (State::Stump, false) | (State::Grass, true) => {}
            }
            oneshot = false;
            self.y.push(y);
            counter -= 1;
            if counter == 0 {
                counter = rng.integers(TERRAIN_GRASS / 2, TERRAIN_GRASS);
                state = if state == State::Grass && hardcore {
                    State::from_index(rng.integers(1, 4))
                } else {
                    State::Grass
                };
                oneshot = true;
            }
        }
    }

    fn generate_clouds(&mut self, rng: &mut impl Draws) {
        let cy = 400.0 / SCALE * 3.0 / 4.0;
        for _ in 0..CLOUD_COUNT {
            let cx = rng.uniform(0.0, TERRAIN_LENGTH as f64) * TERRAIN_STEP;
            let mut poly = [[0.0; 2]; 5];
            for (a, v) in poly.iter_mut().enumerate() {
                // The source writes 3.14, not π; keep its clouds.
                #[allow(clippy::approx_constant)] // Gymnasium's literal, reproduced on purpose
                let phi = 3.14 * 2.0 * a as f64 / 5.0;
                let px = cx + 15.0 * TERRAIN_STEP * libm::sin(phi) + rng.uniform(0.0, 5.0 * TERRAIN_STEP);
                let py = cy + 5.0 * TERRAIN_STEP * libm::cos(phi) + rng.uniform(0.0, 5.0 * TERRAIN_STEP);
                *v = [px, py];
            }
            self.clouds.push(poly);
        }
    }

    /// Ground height under `x` (linear interpolation of the polyline; clamped at the ends).
    pub fn height_at(&self, x: f64) -> f64 {
        let k = (x / TERRAIN_STEP).floor();
        if k < 0.0 {
            return self.y[0];
        }
        let k = k as usize;
        if k + 1 >= self.x.len() {
            return *self.y.last().expect("terrain has vertices");
        }
        let t = (x - self.x[k]) / (self.x[k + 1] - self.x[k]);
        self.y[k] + t * (self.y[k + 1] - self.y[k])
    }
}

fn sign(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::random::Rng;

    #[test]
    fn start_pad_is_flat_and_first_random_vertex_is_21() {
        let t = Terrain::generate(false, &mut Rng::new(3));
        assert_eq!(t.x.len(), TERRAIN_LENGTH);
        assert!(t.y[..=20].iter().all(|&y| y == TERRAIN_HEIGHT));
        assert_ne!(t.y[21], TERRAIN_HEIGHT);
        assert!(t.obstacles.is_empty());
        assert_eq!(t.clouds.len(), 10);
    }

    #[test]
    fn hardcore_has_obstacles_from_vertex_20() {
        let t = Terrain::generate(true, &mut Rng::new(3));
        assert!(!t.obstacles.is_empty());
        let first_x = t.obstacles.iter().map(|q| q[0][0]).fold(f64::INFINITY, f64::min);
        assert!((first_x - 20.0 * TERRAIN_STEP).abs() < 1e-9, "{first_x}");
    }
}
