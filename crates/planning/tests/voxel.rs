//! The 3-D voxel grid used when box obstacles break the yaw symmetry.

#![allow(clippy::unwrap_used)] // test code: a panic is a test failure

use arm::Arm;
use planning::workspace::{
    BoxObstacle, Map, MapError, MapSpec, Obstacles, VoxelMap, fibonacci_sphere,
};

fn spec(res: f64, dirs: usize, boxes: Vec<BoxObstacle>) -> MapSpec {
    MapSpec {
        resolution_m: res,
        directions: dirs,
        pitch_step_rad: 5f64.to_radians(),
        obstacles: Obstacles {
            mounting_plane: true,
            boxes,
        },
    }
}

fn deck() -> BoxObstacle {
    // Faces off the 40 mm grid, so no voxel centre sits on a face.
    BoxObstacle {
        min: [-0.35, -0.21, -0.05],
        max: [-0.05, 0.19, 0.05],
    }
}

#[test]
fn no_reachable_voxel_lies_inside_a_box_and_every_reachable_one_has_a_clear_solution() {
    let arm = Arm::nominal();
    let s = spec(0.04, 24, vec![deck()]);
    let v = VoxelMap::compute(&arm, &s).unwrap();
    let dirs = fibonacci_sphere(24);
    let [nx, ny, nz] = v.dims;
    let mut reachable = 0;
    for iz in 0..nz {
        for iy in 0..ny {
            for ix in 0..nx {
                if v.at(ix, iy, iz) == 0.0 {
                    continue;
                }
                reachable += 1;
                let p = v.center(ix, iy, iz);
                let b = deck();
                let inside = (0..3).all(|i| p[i] >= b.min[i] && p[i] <= b.max[i]);
                assert!(
                    !inside,
                    "voxel at {p:?} inside the deck is marked reachable"
                );
                // An independent search: some direction gives a valid, clear solution
                // whose FK lands on the centre.
                let ok = dirs.iter().any(|a| {
                    arm.ik_approach(&p, a).valid().any(|sol| {
                        let (t, _) = arm.tool_point_and_approach(&sol.q);
                        (t - p).norm() < 1e-9 && s.obstacles.clear(&arm.joint_points(&sol.q))
                    })
                });
                assert!(ok, "voxel at {p:?} has no clear solution");
            }
        }
    }
    assert!(reachable > 100, "only {reachable} reachable voxels");
}

#[test]
fn the_box_only_removes_voxels_and_the_grid_is_deterministic() {
    let arm = Arm::nominal();
    let free = VoxelMap::compute(&arm, &spec(0.04, 16, vec![])).unwrap();
    let boxed = VoxelMap::compute(&arm, &spec(0.04, 16, vec![deck()])).unwrap();
    let mut removed = 0;
    for (f, b) in free.index.iter().zip(&boxed.index) {
        assert!(b <= f, "a box added reach");
        removed += usize::from(*f > 0.0 && *b == 0.0);
    }
    assert!(removed > 0, "the deck removed nothing");
    let pool = |n| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .unwrap()
    };
    let one = pool(1).install(|| VoxelMap::compute(&arm, &spec(0.04, 16, vec![deck()])).unwrap());
    let two = pool(2).install(|| VoxelMap::compute(&arm, &spec(0.04, 16, vec![deck()])).unwrap());
    assert!(one == two && one == boxed);
}

#[test]
fn without_boxes_the_voxel_volume_agrees_with_the_swept_plane_map() {
    let arm = Arm::nominal();
    let s = spec(0.02, 40, vec![]);
    let (v, _) = VoxelMap::compute(&arm, &s).unwrap().volume_and_mean_index();
    let m = Map::compute(&arm, &s).unwrap().summary().volume_m3;
    // Two discretisations of the same set: voxels at 20 mm against Pappus on 20 mm cells.
    assert!(
        (v - m).abs() / m < 0.12,
        "voxels {v:.4} m³ vs swept map {m:.4} m³"
    );
}

#[test]
fn bad_grids_are_errors() {
    let arm = Arm::nominal();
    for r in [0.0, -0.01, f64::NAN, 1e-6] {
        assert!(matches!(
            VoxelMap::compute(&arm, &spec(r, 10, vec![])),
            Err(MapError::BadResolution(_))
        ));
    }
    assert!(matches!(
        VoxelMap::compute(&arm, &spec(0.05, 0, vec![])),
        Err(MapError::NoDirections(0))
    ));
}

#[test]
fn a_map_with_boxes_gets_its_volume_on_a_coarser_grid_and_one_without_none() {
    let arm = Arm::nominal();
    assert_eq!(
        VoxelMap::for_map(&arm, &spec(0.03, 200, Vec::new())).unwrap(),
        None
    );
    let v = VoxelMap::for_map(&arm, &spec(0.03, 200, vec![deck()]))
        .unwrap()
        .unwrap();
    // The map's cells when coarse enough, at most 100 directions.
    assert_eq!(v.spec, spec(0.03, 100, vec![deck()]));
    assert_eq!(
        v,
        VoxelMap::compute(&arm, &spec(0.03, 100, vec![deck()])).unwrap()
    );
    // A finer map's voxels are 20 mm.
    let v = VoxelMap::for_map(&arm, &spec(0.01, 12, vec![deck()]))
        .unwrap()
        .unwrap();
    assert_eq!(v.spec, spec(0.02, 12, vec![deck()]));
}
