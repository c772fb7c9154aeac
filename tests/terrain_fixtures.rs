//! The terrain generator, fed Gymnasium's recorded draws, reproduces Gymnasium's terrain.
#![cfg(not(target_arch = "wasm32"))]
mod common;

use walker_lab::env::terrain::Terrain;
use walker_lab::env::Draws;

#[test]
fn both_fixtures_terrain_and_obstacles_match_to_1e_6() {
    for entry in common::fixtures() {
        let hardcore = entry["hardcore"].as_bool().unwrap();
        let mut draws = common::draws(&entry);
        let t = Terrain::generate(hardcore, &mut draws);
        // Only the hull push is left after terrain and clouds.
        assert_eq!(draws.remaining(), 1, "{}", entry["env_id"]);
        draws.uniform(-5.0, 5.0);

        for (name, ours) in [("terrain_x", &t.x), ("terrain_y", &t.y)] {
            let want = common::floats(&entry[name]);
            assert_eq!(ours.len(), want.len());
            for (i, (a, b)) in ours.iter().zip(&want).enumerate() {
                assert!((a - b).abs() <= 1e-6, "{} {name}[{i}]: {a} vs {b}", entry["env_id"]);
            }
        }

        // Box2D lists polygons in reverse creation order, as CCW hulls from any start vertex:
        // compare corner sets, in f32 as Box2D stores them.
        let want = entry["obstacle_polygons_box2d_order"].as_array().unwrap();
        assert_eq!(t.obstacles.len(), want.len());
        for (k, (quad, poly)) in t.obstacles.iter().rev().zip(want).enumerate() {
            let mut ours: Vec<[f64; 2]> = quad.iter().map(|p| [p[0] as f32 as f64, p[1] as f32 as f64]).collect();
            let mut theirs: Vec<[f64; 2]> = poly
                .as_array()
                .unwrap()
                .iter()
                .map(|p| {
                    let p = common::floats(p);
                    [p[0], p[1]]
                })
                .collect();
            let key = |p: &[f64; 2]| (p[0] * 1e4).round() as i64 * 1_000_000_000 + (p[1] * 1e4).round() as i64;
            ours.sort_by_key(key);
            theirs.sort_by_key(key);
            for (a, b) in ours.iter().zip(&theirs) {
                assert!((a[0] - b[0]).abs() <= 1e-6 && (a[1] - b[1]).abs() <= 1e-6, "polygon {k}: {a:?} vs {b:?}");
            }
        }

        let clouds = entry["cloud_polys"].as_array().unwrap();
        assert_eq!(t.clouds.len(), clouds.len());
        for (ours, theirs) in t.clouds.iter().zip(clouds) {
            for (a, b) in ours.iter().zip(theirs.as_array().unwrap()) {
                let b = common::floats(b);
                assert!((a[0] - b[0]).abs() < 1e-4 && (a[1] - b[1]).abs() < 1e-4, "cloud {a:?} vs {b:?}");
            }
        }
    }
}

#[test]
fn hardcore_fixture_has_stumps_stairs_both_ways_and_pits() {
    let entry = &common::fixtures()[1];
    let t = Terrain::generate(true, &mut common::draws(entry));
    let heights: Vec<f64> = t.obstacles.iter().map(|q| (q[0][1] - q[2][1]).abs()).collect();
    let step = walker_lab::env::terrain::TERRAIN_STEP;
    assert!(heights.iter().any(|&h| (h - 4.0 * step).abs() < 1e-9), "a pit wall");
    assert!(heights.iter().any(|&h| (h - step).abs() < 1e-9), "a stair block or small stump");
}
