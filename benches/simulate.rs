//! Simulating long programs: 100 000 keyframes at 10 ms and at 1 s spacing, sampled at
//! `simulate`'s default 100 Hz and checked against their `[line]` and `[above Z]` tags.
//! Target: linear in keyframes plus samples, ≤ 1 s for 100 000 rows at any spacing (the
//! trace is capped at `program::MAX_GRID_SAMPLES` grid samples, so long programs are
//! sampled at a lower rate).

use std::hint::black_box;

use arm::{Arm, Ticks};
use criterion::{Criterion, criterion_group, criterion_main};
use program::{Checks, Keyframe, Program, Trace};

/// `n` keyframes `spacing_ms` apart: the base steps back and forth by one tick, every
/// third move tagged `[line]` and every fifth `[above 0.01]`.
fn long_program(n: usize, spacing_ms: u64) -> Program {
    let keyframes = (0..n)
        .map(|i| {
            let mut ticks: Ticks = [127; 6];
            ticks[0] = 127 + (i % 2) as u8;
            let label = match i % 15 {
                0 => String::new(),
                x if x % 3 == 0 => "along [line]".to_string(),
                x if x % 5 == 0 => "over [above 0.01]".to_string(),
                _ => format!("k{i}"),
            };
            Keyframe {
                time_s: (i as u64 * spacing_ms) as f64 / 1000.0,
                ticks,
                label,
            }
        })
        .collect();
    Program {
        keyframes,
        ..Program::default()
    }
}

fn long_programs(c: &mut Criterion) {
    let arm = Arm::nominal();
    let mut g = c.benchmark_group("simulate_100k_rows");
    g.sample_size(10);
    for (name, spacing_ms) in [("10ms_spacing", 10), ("1s_spacing", 1000)] {
        let program = long_program(100_000, spacing_ms);
        assert!(
            program.validate(&arm).is_empty(),
            "the bench program is valid"
        );
        g.bench_function(name, |b| {
            b.iter(|| {
                let trace = Trace::sample(black_box(&program), &arm, 100.0);
                black_box(Checks::measure(&program, &trace))
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = long_programs
}
criterion_main!(benches);
