//! The weld solver on a 500-point seam: all three stages (the sweep, the branch choice
//! and the Clarabel fit), and the fit alone; and the three stages with a 5° cone around the
//! torch (the fit then also optimises the wire tilt). Then a whole plan of a 100 mm line
//! seam (the stages, the path search on the tick lattice, the approach and the retreat,
//! the verdict) with a 5° cone and without, and the seam's path search alone. Targets:
//! ≤ 50 ms for the three stages; ≤ 1 s for the plan of the 100 mm seam with the cone.

use std::hint::black_box;

use arm::Arm;
use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Unit, Vector3};
use planning::weld::fit::{Fit, FitNode, FitSettings};
use planning::weld::pose::WeldPoint;
use planning::weld::solve::{SolveSettings, chosen_nodes, solve};

/// 500 points along a 100 mm line across the arm's front, torch tilted.
fn seam() -> Vec<WeldPoint> {
    let torch = Unit::new_normalize(Vector3::new(0.3, 0.4, -1.0));
    (0..500)
        .map(|k| {
            let f = f64::from(k) / 499.0;
            WeldPoint {
                s_m: 0.1 * f,
                tip: Vector3::new(0.40, -0.05 + 0.1 * f, 0.02),
                torch,
            }
        })
        .collect()
}

fn weld(c: &mut Criterion) {
    let arm = Arm::nominal();
    let points = seam();
    let settings = SolveSettings {
        stick_out_m: 0.03,
        cone_rad: 0.0,
        sweep_step_rad: 1f64.to_radians(),
    };
    let solved = solve(&arm, &points, &settings);
    assert_eq!(
        solved.fitted.iter().filter(|f| f.is_some()).count(),
        points.len(),
        "the bench seam must be reachable"
    );
    let mut g = c.benchmark_group("weld_500_points");
    g.sample_size(20);
    g.bench_function("three_stages", |b| {
        b.iter(|| black_box(solve(&arm, black_box(&points), &settings)))
    });
    // The fit alone, from stage 1's chosen roots.
    let start: Vec<FitNode> = chosen_nodes(&points, &solved.stage1, &solved.chosen)
        .into_iter()
        .flatten()
        .collect();
    let cone = SolveSettings {
        cone_rad: 5f64.to_radians(),
        ..settings
    };
    g.bench_function("three_stages_cone_5deg", |b| {
        b.iter(|| black_box(solve(&arm, black_box(&points), &cone)))
    });
    let job = |cone_deg: f64| {
        planning::weld::WeldJob::from_toml_str(
            &format!(
                "name = \"bench\"\n[seam]\nkind = \"line\"\nfrom = [0.40, -0.05, 0.02]\nto = [0.40, 0.05, 0.02]\n[wire]\nstick_out_m = 0.03\n[torch]\ndirection = [0.3, 0.4, -1.0]\ncone_deg = {cone_deg}\n"
            ),
            "bench.toml",
        )
        .expect("the bench job is valid")
    };
    let passes = solved.passes.clone();
    let fit_settings = FitSettings {
        stick_out_m: 0.03,
        cone_rad: 0.0,
    };
    g.bench_function("fit", |b| {
        b.iter(|| {
            let mut nodes = start.clone();
            black_box(Fit::new(&arm, fit_settings, &passes).run(&mut nodes))
        })
    });
    g.finish();
    // The whole plan of a 100 mm seam, and its path search alone.
    let mut g = c.benchmark_group("weld_100mm_seam");
    g.sample_size(10);
    for cone_deg in [5.0, 0.0] {
        let j = job(cone_deg);
        g.bench_function(format!("plan_cone_{cone_deg}deg"), |b| {
            b.iter(|| {
                black_box(
                    planning::weld::plan::plan(&arm, black_box(&j), &Default::default(), "bench")
                        .expect("the bench job plans"),
                )
            })
        });
    }
    let j = job(5.0);
    let planned = planning::weld::plan::plan(&arm, &j, &Default::default(), "bench")
        .expect("the bench job plans");
    let fk = arm::ticks::TickFk::new(&arm);
    let first = planned.path.states[0].ticks;
    let seeds = [[first[0], first[1], first[2], first[3], first[4]]];
    g.bench_function("path_search_cone_5deg", |b| {
        b.iter(|| {
            black_box(planning::weld::path::seam_path(
                &fk,
                &j,
                0.0,
                j.seam.length(),
                black_box(&seeds),
            ))
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = weld
}
criterion_main!(benches);
