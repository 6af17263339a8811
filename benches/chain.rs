//! A URDF chain arm (the SO-101, programs/arms/so101.toml): FK and the closed-form
//! pitch–roll IK (every branch, with its Newton step on the exact chain), over 1 000
//! configurations drawn inside the limits (criterion reports time per batch; the
//! `Throughput` line gives the time per call); the links' boxes at one configuration; and
//! its two planners end to end: the stacking of programs/so101-pick-place.toml (with the
//! program check) and the weld of programs/so101-weld.toml.

use std::hint::black_box;

use arm::chain::{ApproachTarget, ChainArm, ChainIkSolutions};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng, rngs::StdRng};

const BATCH: usize = 1_000;

fn so101() -> ChainArm {
    let text = include_str!("../programs/arms/so101.toml");
    ChainArm::from_toml_str(text, "programs/arms/so101.toml").expect("the shipped SO-101")
}

fn chain(c: &mut Criterion) {
    let arm = so101();
    let mut rng = StdRng::seed_from_u64(2026);
    let configs: Vec<[f64; 5]> = (0..BATCH)
        .map(|_| {
            std::array::from_fn(|i| {
                let (lo, hi) = arm.limits()[i];
                rng.random_range(lo..=hi)
            })
        })
        .collect();
    let targets: Vec<_> = configs
        .iter()
        .map(|q| {
            let (p, _) = arm.tool_point_and_approach(q);
            (p, arm.approach_pitch(q), q[4])
        })
        .collect();
    let mut g = c.benchmark_group("chain_so101");
    g.throughput(Throughput::Elements(BATCH as u64));
    g.bench_function("fk_tool_pose", |b| {
        b.iter(|| {
            for q in &configs {
                black_box(arm.tool_pose(black_box(q)));
            }
        })
    });
    g.bench_function("ik_pitch_roll_all_branches_into", |b| {
        let mut out = ChainIkSolutions::default();
        b.iter(|| {
            for (p, pitch, roll) in &targets {
                arm.ik_into(
                    black_box(p),
                    ApproachTarget::Pitch(black_box(*pitch)),
                    black_box(*roll),
                    &mut out,
                );
                black_box(&out);
            }
        })
    });
    g.finish();
}

fn planners(c: &mut Criterion) {
    let arm = so101();
    let solids_q = arm.home_angles();
    c.bench_function("so101_link_boxes", |b| {
        b.iter(|| black_box(collision::chain_solids(&arm, black_box(&solids_q), 0.3)))
    });
    let task = planning::pick_place::Task::from_toml_str(
        include_str!("../programs/so101-pick-place.toml"),
        "so101-pick-place.toml",
    )
    .expect("the shipped task");
    let env = collision::Environment {
        mounting_plane: true,
        fixed: Vec::new(),
    };
    let mut g = c.benchmark_group("so101_planners");
    g.sample_size(20);
    g.bench_function("pick_place_stacking", |b| {
        b.iter(|| {
            black_box(
                planning::chain_pick_place::plan_chain(&arm, &task, &env, "t").expect("it plans"),
            )
        })
    });
    let job = planning::weld::WeldJob::from_toml_str(
        include_str!("../programs/so101-weld.toml"),
        "so101-weld.toml",
    )
    .expect("the shipped job");
    g.bench_function("weld_line", |b| {
        b.iter(|| {
            black_box(planning::chain_weld::plan_chain_weld(&arm, &job, "t").expect("it plans"))
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = chain, planners
}
criterion_main!(benches);
