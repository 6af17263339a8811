//! Joint-limit tuning (`planning::limits`): the ten limit curves in one pass against one
//! what-if map of the same grid (`LimitMap::compute`, the limits a `--set` asks for) and
//! the workspace map (`Map::compute`, which also settles the edge). The target: the ten
//! curves in at most twice the time of one what-if map. Prints the medians and the ratio.

use std::hint::black_box;
use std::time::{Duration, Instant};

use arm::Arm;
use criterion::{Criterion, SamplingMode, criterion_group, criterion_main};
use planning::limits::{LimitMap, curves};
use planning::workspace::{Map, MapSpec};

/// The `limits` default grid: 10 mm cells, 500 directions, 2° pitch steps, the mounting
/// plane.
fn spec() -> MapSpec {
    MapSpec {
        resolution_m: 0.01,
        ..MapSpec::default_for_report()
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

/// Benchmarks `f` under `name`; returns the median of its runs \[s\].
fn timed<T>(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    name: &str,
    f: impl Fn() -> T,
) -> f64 {
    let mut seconds = Vec::new();
    g.bench_function(name, |b| {
        b.iter_custom(|iters| {
            let mut total = Duration::ZERO;
            for _ in 0..iters {
                let t0 = Instant::now();
                black_box(f());
                let dt = t0.elapsed();
                total += dt;
                seconds.push(dt.as_secs_f64());
            }
            total
        })
    });
    median(seconds)
}

fn bench(c: &mut Criterion) {
    let arm = Arm::nominal();
    let spec = spec();
    let mut g = c.benchmark_group("limits");
    g.sampling_mode(SamplingMode::Flat).sample_size(10);
    let one = timed(&mut g, "one what-if map, 10 mm x 500", || {
        LimitMap::compute(&arm, black_box(&spec), &|| {}).map(|m| m.summary())
    });
    let all = timed(&mut g, "ten curves, 10 mm x 500", || {
        curves(&arm, black_box(&spec), &|| {}).map(|c| c.evaluations)
    });
    let workspace = timed(&mut g, "workspace map, 10 mm x 500", || {
        Map::compute(&arm, black_box(&spec)).map(|m| m.summary())
    });
    g.finish();
    println!(
        "one what-if map {one:.3} s, ten curves {all:.3} s ({:.2}x), workspace map {workspace:.3} s (medians)",
        all / one
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);
