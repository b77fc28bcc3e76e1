//! One sweep point of {BL1, OPTI1, RT1} on the Artemis Rural Road: scenario, build, three
//! strategies, summary. Points per minute on one core = 60 s / this time.

use criterion::{criterion_group, criterion_main, Criterion};
use emsopt_io::sweep::Sweep;
use std::path::Path;

fn benches(c: &mut Criterion) {
    let sw = Sweep::parse(
        "bench",
        "strategies = [\"BL1\", \"OPTI1\", \"RT1\"]\n[axes]\n\"battery.capacity_ah\" = [40, 70, 100]\n",
        Path::new("."),
    )
    .expect("the sweep parses");
    let p = &sw.points[1];
    c.bench_function("sweep point {BL1, OPTI1, RT1}, artemis_rural_road", |b| {
        b.iter(|| sw.run_point(p))
    });
    let s = sw.scenario(p).expect("scenario");
    c.bench_function("scenario build (cycle, maps, drive)", |b| {
        b.iter(|| s.build("bench", Path::new(".")))
    });
}

criterion_group!(group, benches);
criterion_main!(group);
