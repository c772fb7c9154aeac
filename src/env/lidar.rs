//! The 10-ray lidar (spec §9), cast against the terrain geometry directly.
//!
//! Rays start at the hull origin (the hull's rotation is not applied) and point down and
//! forward at 0, 0.15, …, 1.35 rad from straight down. v3 semantics: the closest terrain hit
//! wins. As in Box2D, segments are hit from either side, a polygon containing the ray origin is
//! ignored, and skins are not part of ray casts. Casting against the known polyline and quads
//! is exact and needs no broad phase: only the ~12 ground segments under a ray are visited.

use super::terrain::{Terrain, TERRAIN_STEP};

pub const LIDAR_RAYS: usize = 10;
pub const LIDAR_RANGE: f32 = 160.0 / 30.0;

/// Unit ray directions (sin φ, −cos φ), computed once with libm so wasm and native agree.
pub fn ray_directions() -> [[f32; 2]; LIDAR_RAYS] {
    let mut d = [[0.0; 2]; LIDAR_RAYS];
    for (i, v) in d.iter_mut().enumerate() {
        let phi = 1.5 * i as f32 / 10.0;
        *v = [libm::sinf(phi), -libm::cosf(phi)];
    }
    d
}

/// Terrain geometry in f32, as Box2D stores it, for ray casts.
#[derive(Clone, Debug)]
pub struct LidarScene {
    ground: Vec<[f32; 2]>,
    obstacles: Vec<[[f32; 2]; 4]>,
    dirs: [[f32; 2]; LIDAR_RAYS],
}

impl LidarScene {
    pub fn new(terrain: &Terrain) -> Self {
        let ground = terrain.x.iter().zip(&terrain.y).map(|(&x, &y)| [x as f32, y as f32]).collect();
        let obstacles = terrain.obstacles.iter().map(|q| q.map(|p| [p[0] as f32, p[1] as f32])).collect();
        Self { ground, obstacles, dirs: ray_directions() }
    }

    /// Fractions in [0, 1] along each ray of the closest terrain hit (1.0 = nothing in range).
    pub fn scan(&self, origin: [f32; 2]) -> [f32; LIDAR_RAYS] {
        let mut out = [1.0f32; LIDAR_RAYS];
        for (frac, dir) in out.iter_mut().zip(&self.dirs) {
            let d = [dir[0] * LIDAR_RANGE, dir[1] * LIDAR_RANGE];
            *frac = self.cast(origin, d);
        }
        out
    }

    /// Closest hit fraction of the ray `p1 → p1 + d`.
    pub fn cast(&self, p1: [f32; 2], d: [f32; 2]) -> f32 {
        let mut best = 1.0f32;
        // Ground segments whose x-range can meet the ray's x-range.
        let (x0, x1) = if d[0] >= 0.0 { (p1[0], p1[0] + d[0]) } else { (p1[0] + d[0], p1[0]) };
        let step = TERRAIN_STEP as f32;
        let n = self.ground.len();
        let first = ((x0 / step).floor() as isize - 1).clamp(0, n as isize - 1) as usize;
        let last = ((x1 / step).ceil() as isize + 1).clamp(0, n as isize - 1) as usize;
        for k in first..last {
            if let Some(t) = ray_segment(p1, d, self.ground[k], self.ground[k + 1]) {
                best = best.min(t);
            }
        }
        for quad in &self.obstacles {
            if contains(quad, p1) {
                continue;
            }
            for e in 0..4 {
                if let Some(t) = ray_segment(p1, d, quad[e], quad[(e + 1) % 4]) {
                    best = best.min(t);
                }
            }
        }
        best
    }
}

/// Fraction t ∈ [0, 1] where `p + t·d` crosses segment `a–b`, from either side.
fn ray_segment(p: [f32; 2], d: [f32; 2], a: [f32; 2], b: [f32; 2]) -> Option<f32> {
    let e = [b[0] - a[0], b[1] - a[1]];
    let denom = d[0] * e[1] - d[1] * e[0];
    if denom == 0.0 {
        return None;
    }
    let ap = [a[0] - p[0], a[1] - p[1]];
    let t = (ap[0] * e[1] - ap[1] * e[0]) / denom;
    let s = (ap[0] * d[1] - ap[1] * d[0]) / denom;
    ((0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&s)).then_some(t)
}

/// Is `p` strictly inside the convex quad (either winding)?
fn contains(quad: &[[f32; 2]; 4], p: [f32; 2]) -> bool {
    let mut sign = 0.0f32;
    for e in 0..4 {
        let (a, b) = (quad[e], quad[(e + 1) % 4]);
        let cross = (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0]);
        if cross == 0.0 || (sign != 0.0 && cross.signum() != sign) {
            return false;
        }
        sign = cross.signum();
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::terrain::{Terrain, TERRAIN_HEIGHT};

    fn flat() -> Terrain {
        let x: Vec<f64> = (0..200).map(|i| i as f64 * TERRAIN_STEP).collect();
        Terrain { y: vec![TERRAIN_HEIGHT; 200], x, obstacles: vec![], clouds: vec![] }
    }

    #[test]
    fn flat_ground_fraction_is_h_over_range_cos() {
        let scene = LidarScene::new(&flat());
        for h in [0.5f32, 2.351, 4.0, 6.0] {
            let fr = scene.scan([20.0, TERRAIN_HEIGHT as f32 + h]);
            for (i, f) in fr.iter().enumerate() {
                let want = (h / (LIDAR_RANGE * (0.15 * i as f32).cos())).min(1.0);
                assert!((f - want).abs() < 1e-5, "h={h} ray {i}: {f} vs {want}");
            }
        }
    }

    #[test]
    fn closest_hit_wins_and_origin_inside_polygon_is_ignored() {
        let mut t = flat();
        let g = TERRAIN_HEIGHT;
        // A box 1 m below the origin, then the ground 2 m below.
        t.obstacles.push([[19.0, g + 1.0], [21.0, g + 1.0], [21.0, g], [19.0, g]]);
        let scene = LidarScene::new(&t);
        let f = scene.scan([20.0, g as f32 + 2.0])[0];
        assert!((f - 1.0 / LIDAR_RANGE).abs() < 1e-5, "{f}");
        // From inside the box the box is ignored and the ground (0.5 m below) is hit.
        let f = scene.scan([20.0, g as f32 + 0.5])[0];
        assert!((f - 0.5 / LIDAR_RANGE).abs() < 1e-5, "{f}");
    }
}
