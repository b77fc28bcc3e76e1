//! One sweep point of {BL1, OPTI1, RT1} on the Artemis Rural Road: scenario, build, three
//! strategies, summary. Points per minute on one core = 60 s / this time. And the planning
//! of a shard of a 100 000-point explicit design over two continuous keys: parsing, the
//! duplicate check, the key check, and the value checks of the shard's own 100 points; the
//! point fingerprints a grown sweep matches its records by; and the streaming collation of
//! that design's 100 000 records (a merge).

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

/// Point `i` of a low-discrepancy lattice over 40-100 Ah and 500-1000 W.
fn lattice(i: usize) -> (f64, f64) {
    let a = (i as f64 * 0.618_033_988_749_895).fract();
    let b = (i as f64 * 0.754_877_666_246_693).fract();
    (40.0 + 60.0 * a, 500.0 + 500.0 * b)
}

/// A 100 000-point explicit design over two continuous keys (a low-discrepancy lattice, so
/// that no two points share a value), as a sweep file's text.
fn design(n: usize) -> String {
    let mut t = String::from("strategies = [\"BL1\"]\npoints = [\n");
    for i in 0..n {
        let (a, b) = lattice(i);
        t.push_str(&format!(
            "  {{ \"battery.capacity_ah\" = {a:.9}, \"loads.aux.power_w\" = {b:.9} }},\n"
        ));
    }
    t.push_str("]\n");
    t
}

fn planning(c: &mut Criterion) {
    let text = design(100_000);
    let mut g = c.benchmark_group("plan");
    g.sample_size(10);
    g.bench_function("100 000 explicit points, shard 1 of 1000", |b| {
        b.iter(|| {
            let sw = Sweep::parse("design", &text, Path::new(".")).expect("the design parses");
            let shard = sw.shard(1, 1000);
            sw.check_values(shard.iter().copied())
                .expect("its values build");
            shard.len()
        })
    });
    for sampler in ["latin_hypercube", "sobol"] {
        let text = format!(
            "strategies = [\"BL2\", \"OPTI2\", \"RT2\"]\n[design]\nsampler = \"{sampler}\"\ncount = 100000\nseed = 1\n[design.ranges]\n\"battery.capacity_ah\" = [40.0, 100.0]\n\"supercap.capacitance_f\" = [500.0, 1000.0]\n"
        );
        g.bench_function(
            format!("100 000-point {sampler} design, shard 1 of 1000"),
            |b| {
                b.iter(|| {
                    let sw =
                        Sweep::parse("design", &text, Path::new(".")).expect("the design parses");
                    let shard = sw.shard(1, 1000);
                    sw.check_values(shard.iter().copied())
                        .expect("its values build");
                    shard.len()
                })
            },
        );
    }
    // The same explicit design as a points CSV: streamed into the points.
    let dir = std::env::temp_dir().join(format!("emsopt-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    let mut csv = String::from("battery.capacity_ah,loads.aux.power_w\n");
    for i in 0..100_000 {
        let (a, b) = lattice(i);
        csv.push_str(&format!("{a:.9},{b:.9}\n"));
    }
    std::fs::write(dir.join("design.csv"), csv).expect("the design is written");
    g.bench_function("100 000 points from a CSV, shard 1 of 1000", |b| {
        b.iter(|| {
            let sw = Sweep::parse(
                "design",
                "strategies = [\"BL1\"]\npoints_csv = \"design.csv\"\n",
                &dir,
            )
            .expect("the design parses");
            let shard = sw.shard(1, 1000);
            sw.check_values(shard.iter().copied())
                .expect("its values build");
            shard.len()
        })
    });
    // A grown sweep binds each point of the run to its record by the point's fingerprint
    // (its resolved scenario hashed): the cost per point of growing a folder.
    let sw = Sweep::parse(
        "grow",
        "strategies = [\"BL1\"]\n[design]\nsampler = \"sobol\"\ncount = 1000\nseed = 1\n[design.ranges]\n\"battery.capacity_ah\" = [40.0, 100.0]\n\"loads.aux.power_w\" = [500.0, 1000.0]\n",
        Path::new("."),
    )
    .expect("the design parses");
    g.bench_function("point fingerprints of 1000 points", |b| {
        b.iter(|| {
            sw.points
                .iter()
                .map(|p| sw.point_fingerprint(p).expect("fingerprint").len())
                .sum::<usize>()
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

/// A merge of a 100 000-point design of {BL1, RT1}: the records are one real point's
/// summaries under every point's key and values (the collation reads, indexes and writes
/// them; their numbers do not change its cost), in one shard folder's `results.jsonl`.
fn merging(c: &mut Criterion) {
    use emsopt_io::sweep::{collate_into, Mode, Point};
    let dir = std::env::temp_dir().join(format!("emsopt-bench-merge-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("out")).expect("a temporary folder");
    let mut csv = String::from("battery.capacity_ah,loads.aux.power_w\n");
    for i in 0..100_000 {
        let (a, b) = lattice(i);
        csv.push_str(&format!("{a:.9},{b:.9}\n"));
    }
    std::fs::write(dir.join("design.csv"), csv).expect("the design is written");
    let sw = Sweep::parse(
        "merge",
        "strategies = [\"BL1\", \"RT1\"]\npoints_csv = \"design.csv\"\n",
        &dir,
    )
    .expect("the design parses");
    let one = sw.run_point(&sw.points[0]);
    let mut jsonl = String::new();
    for p in &sw.points {
        let mut r = one.clone();
        r.point_index = p.index;
        r.point = p.key.clone();
        r.params = p
            .params
            .iter()
            .map(|(k, v)| (k.clone(), serde_json::to_value(v).expect("a value")))
            .collect();
        jsonl.push_str(&serde_json::to_string(&r).expect("a record"));
        jsonl.push('\n');
    }
    let source = dir.join("results.jsonl");
    std::fs::write(&source, jsonl).expect("the records are written");
    let points: Vec<&Point> = sw.points.iter().collect();
    let mut g = c.benchmark_group("merge");
    g.sample_size(10);
    g.bench_function("100 000 points of {BL1, RT1}, streaming", |b| {
        b.iter(|| {
            let m = collate_into(
                &dir.join("out"),
                &sw,
                &points,
                std::slice::from_ref(&source),
                Mode::Merge,
            )
            .expect("the merge");
            assert!(m.is_complete());
            m.found
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(group, benches, planning, merging);
criterion_main!(group);
