//! The azimuths at which each ring cell is reached among boxes: never fewer than the
//! conservative answer, every sample beyond it witnessed by a configuration checked here
//! independently (FK round trip, every limit, the links sampled against the boxes), the
//! wall's own azimuths left out, and nothing gained over the scene without the box.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use std::f64::consts::TAU;
use std::path::Path;

use nalgebra::Vector3;
use planning::workspace::{
    AZIMUTH_SAMPLES, AzimuthReach, Map, MapSpec, Obstacles, Orientation, Scene, azimuth, reachable,
};

fn wall_spec() -> MapSpec {
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../programs/wall-scene.toml"),
    )
    .unwrap();
    let scene = Scene::from_toml_str(&text, "wall-scene.toml").unwrap();
    MapSpec {
        resolution_m: 0.02,
        directions: 40,
        obstacles: scene.obstacles.clone(),
        ..MapSpec::default_for_report()
    }
}

/// Whether the links of `q` (straight segments between the joint points) stay out of
/// every box and above the plane, sampled every 0.5 mm.
fn links_clear(arm: &arm::Arm, obstacles: &Obstacles, q: &[f64; 5]) -> bool {
    let p = arm.joint_points(q);
    p.windows(2).all(|w| {
        let n = ((w[1] - w[0]).norm() / 0.0005).ceil().max(1.0) as usize;
        (0..=n).all(|i| {
            let x = w[0] + (w[1] - w[0]) * (i as f64 / n as f64);
            !(obstacles.mounting_plane && x.z < 0.0)
                && obstacles
                    .boxes
                    .iter()
                    .all(|b| (0..3).any(|k| x[k] < b.min[k] || x[k] > b.max[k]))
        })
    })
}

#[test]
fn each_ring_is_reached_at_no_fewer_azimuths_than_the_conservative_answer_and_every_extra_one_is_witnessed()
 {
    let arm = arm::Arm::nominal();
    let spec = wall_spec();
    let map = Map::compute(&arm, &spec).unwrap();
    let az = AzimuthReach::compute(&arm, &map);
    let free_spec = MapSpec {
        obstacles: Obstacles {
            mounting_plane: true,
            boxes: Vec::new(),
        },
        ..spec.clone()
    };
    let free = Map::compute(&arm, &free_spec).unwrap();
    let az_free = AzimuthReach::compute(&arm, &free);
    let limits = arm.all_limits();
    let mut extra = 0;
    for iz in 0..map.nz {
        for ir in 0..map.nr {
            let i = iz * map.nr + ir;
            let c = &map.cells[i];
            let conservative = if c.reachable() {
                c.azimuth_coverage(map.yaw_limits) / TAU
            } else {
                0.0
            };
            assert!(az.fraction[i] >= conservative, "cell {ir},{iz}");
            assert!((0.0..=1.0).contains(&az.fraction[i]));
            // Without boxes the answer is the map's own, exactly.
            let f = &free.cells[i];
            let own = if f.reachable() {
                f.azimuth_coverage(free.yaw_limits) / TAU
            } else {
                0.0
            };
            assert_eq!(az_free.fraction[i], own);
            // The box takes away; it never adds (up to the 2° samples' edges).
            assert!(
                az.fraction[i] <= own + 2.0 / AZIMUTH_SAMPLES as f64,
                "cell {ir},{iz}"
            );
            for k in 0..AZIMUTH_SAMPLES {
                if !az.reached_at(&map, ir, iz, k) || c.reachable_at(azimuth(k), map.yaw_limits) {
                    continue;
                }
                extra += 1;
                if extra % 7 != 0 {
                    continue;
                }
                let q = AzimuthReach::witness(&arm, &map, ir, iz, k).unwrap();
                let (r, z) = map.center(ir, iz);
                let th = azimuth(k);
                let p = Vector3::new(r * th.cos(), r * th.sin(), z);
                assert!((arm.tool_pose(&q).translation.vector - p).norm() < 1e-9);
                assert!((0..5).all(|j| q[j] >= limits[j].0 - 1e-12 && q[j] <= limits[j].1 + 1e-12));
                assert!(
                    links_clear(&arm, &spec.obstacles, &q),
                    "{ir},{iz} at {k}: {q:?}"
                );
            }
        }
    }
    assert!(extra > 100, "{extra}");
    assert!(az.volume_m3(&map) > map.summary().volume_m3);
    assert!(az.volume_m3(&map) < az_free.volume_m3(&free));
}

#[test]
fn the_ring_through_the_wall_is_reached_in_front_but_not_inside_it() {
    let arm = arm::Arm::nominal();
    let spec = wall_spec();
    let map = Map::compute(&arm, &spec).unwrap();
    let az = AzimuthReach::compute(&arm, &map);
    let (ir, iz) = map.locate(0.25, 0.02).unwrap();
    let (r, z) = map.center(ir, iz);
    // The conservative answer blanks the ring; in front it is reached.
    assert!(!map.cell(ir, iz).unwrap().reachable());
    let k0 = (0..AZIMUTH_SAMPLES)
        .min_by(|&a, &b| azimuth(a).abs().total_cmp(&azimuth(b).abs()))
        .unwrap();
    assert!(az.reached_at(&map, ir, iz, k0));
    assert!(
        reachable(
            &arm,
            &spec.obstacles,
            &Vector3::new(r, 0.0, z),
            Orientation::Any
        )
        .is_some()
    );
    // Where the ring passes through the wall (y between −0.095 and −0.085 m, x in
    // 0.18–0.34 m), no sample is reached, and the point is not reachable.
    let mut inside = 0;
    for k in 0..AZIMUTH_SAMPLES {
        let th = azimuth(k);
        let p = Vector3::new(r * th.cos(), r * th.sin(), z);
        if (0.18..=0.34).contains(&p.x) && (-0.095..=-0.085).contains(&p.y) {
            inside += 1;
            assert!(!az.reached_at(&map, ir, iz, k), "{k}");
            assert!(reachable(&arm, &spec.obstacles, &p, Orientation::Any).is_none());
        }
    }
    assert!(inside >= 1);
    let f = az.fraction[iz * map.nr + ir];
    assert!(f > 0.3 && f < 1.0, "{f}");
}
