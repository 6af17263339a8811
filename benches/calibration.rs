//! Calibration benchmarks: a fit of 40 measured poses with everything free (centres,
//! ticks per 90°, geometry, measurement frame; target ≤ 50 ms), the k-fold held-out
//! error of that fit, and planning 40 poses.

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
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench
}
criterion_main!(benches);
