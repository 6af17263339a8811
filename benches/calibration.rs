//! Calibration benchmarks: a fit of 40 measured poses with everything free (centres,
//! ticks per 90°, geometry, measurement frame; target ≤ 50 ms), the k-fold held-out
//! error of that fit, and planning 40 poses; and the SO-101's worked example (30 poses,
//! zeros, lengths and frame free, every servo direction tried) and its plan.

use std::hint::black_box;

use arm::Arm;
use calibration::crossval::cross_validate;
use calibration::fit::{FitOptions, Loss, fit};
use calibration::params::Groups;
use calibration::plan::{PlanOptions, plan};
use calibration::synthetic::{measurements, perturbed_arm, turned_frame};
use criterion::{Criterion, criterion_group, criterion_main};

fn bench(c: &mut Criterion) {
    let nominal = Arm::nominal();
    let planned = plan(&nominal, &PlanOptions::default()).expect("plan");
    let data = measurements(
        &perturbed_arm(&nominal),
        &turned_frame(),
        &planned.poses,
        0.5e-3,
        &[5, 17, 31],
        20e-3,
        7,
    );
    let opts = FitOptions {
        groups: Groups {
            geometry: true,
            frame: true,
        },
        loss: Loss::Cauchy,
    };
    let f = fit(&nominal, &data, &opts).expect("fits");
    assert_eq!(f.outliers, vec![5, 17, 31]);
    c.bench_function("calibration fit, 40 poses, everything free", |b| {
        b.iter(|| fit(black_box(&nominal), black_box(&data), &opts))
    });
    c.bench_function("calibration 5-fold held-out error, 40 poses", |b| {
        b.iter(|| cross_validate(black_box(&nominal), black_box(&data), &opts, &f, 5))
    });
    c.bench_function("calibration plan, 40 poses from 3000 candidates", |b| {
        b.iter(|| plan(black_box(&nominal), &PlanOptions::default()))
    });
    chain(c);
}

/// The SO-101: its worked example's fit and its plan.
fn chain(c: &mut Criterion) {
    use calibration::chain::ChainGroups;
    use calibration::chain::fit::{ChainFitOptions, fit_chain};
    use calibration::chain::plan::plan_chain;
    let so101 = arm::chain::ChainArm::from_toml_str(
        include_str!("../programs/arms/so101.toml"),
        "so101.toml",
    )
    .expect("the shipped SO-101");
    let (_, text) =
        calibration::chain::synthetic::so101_worked_example(&so101).expect("the example");
    let names: [&str; 5] = std::array::from_fn(|j| so101.joints[j].name.as_str());
    let data = calibration::measurements::Measurements::<u16>::parse_columns(&text, "m", &names)
        .expect("reads");
    let groups = ChainGroups {
        geometry: true,
        frame: true,
    };
    let opts = ChainFitOptions {
        groups,
        ..ChainFitOptions::default()
    };
    let f = fit_chain(&so101, &data, &opts).expect("fits");
    assert_eq!(f.reversed, vec!["wrist_flex".to_string()]);
    c.bench_function(
        "SO-101 calibration fit, 30 poses, everything free, every direction",
        |b| b.iter(|| fit_chain(black_box(&so101), black_box(&data), &opts)),
    );
    let plan_opts = PlanOptions {
        poses: 30,
        ..PlanOptions::default()
    };
    c.bench_function(
        "SO-101 calibration plan, 30 poses from 3000 candidates",
        |b| b.iter(|| plan_chain(black_box(&so101), &plan_opts, groups)),
    );
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
