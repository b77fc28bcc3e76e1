//! Design sweeps: a base scenario and axes of scenario keys, run point by point in
//! parallel, appended to `results.jsonl` one line per point as each finishes (so an
//! interrupted sweep resumes where it stopped), and joined into `results.csv`.
//!
//! A sweep file:
//!
//! ```toml
//! base = "my_scenario.toml"           # optional: the bundled default scenario
//! strategies = ["BL1", "OPTI1", "RT1"] # optional: the base's strategies.run
//! [axes]                               # full factorial over every scenario key named
//! "battery.capacity_ah" = [40, 70, 100]
//! "cycle.source" = ["artemis_rural_road", "wltc_class3b"]
//! ```
//!
//! or, instead of `[axes]`, an explicit list: `points = [{ "battery.capacity_ah" = 40 }, …]`
//! or `points_csv = "design.csv"` (the list as a CSV file, a column per key),
//! or a sampled design, `[design]` (Latin hypercube or Sobol over `[low, high]` ranges,
//! reproducible from its seed: [`crate::design`]), which becomes such a list.
//!
//! A results folder is bound to what produced it: `sweep.json` records a fingerprint
//! (SHA-256) of the emsopt version, the resolved base scenario (its strategies included),
//! every point and the contents of every data file they name, and the base's own
//! fingerprint (the version, the base, its data files). Every record carries its point's
//! fingerprint: the base's, the point's resolved scenario and the data files its values
//! name. A rerun of a sweep that grew (values, axes or design points added, some removed)
//! over the same base keeps each record whose point fingerprint is a point of the run's,
//! renumbered to that point, moves the others to `results_dropped.jsonl`, and runs only the
//! points left; a rerun over another base (or version, or base data file) is refused (or,
//! with `fresh`, starts afresh). A second sweep running into the same folder is refused by
//! an OS file lock on `.sweep.lock`, which the OS releases when the process ends, however it
//! ends.

pub mod analysis;
pub mod collate;
pub mod folder;
pub mod parquet;

pub use analysis::{
    robustness, savings, AxisValue, Digest, DigestRow, Field, Figures, Robustness, Saving,
    SweepSummary,
};
pub use collate::{collate_into, table_head, table_rows, Collated, Mode};
pub use folder::{
    binding_notes, default_out, merge_into, points_of, run_into, FolderMerge, FolderRun, Note,
};

mod dir;
mod file;
mod merge;
mod plan;
mod points;
mod run;
mod shard;

pub use dir::*;
pub use file::*;
pub use merge::*;
pub use plan::*;
use points::*;
pub use run::*;
pub use shard::*;

/// Most points one sweep may have.
pub const MAX_POINTS: usize = 1_000_000;

/// The results file in an output folder.
pub const RESULTS_JSONL: &str = "results.jsonl";
/// The joined table.
pub const RESULTS_CSV: &str = "results.csv";
/// The joined table with typed columns ([`parquet`]).
pub const RESULTS_PARQUET: &str = "results.parquet";
/// What a results folder was produced by.
pub const MANIFEST_JSON: &str = "sweep.json";
/// The lock a running sweep holds on its folder.
pub const LOCK_FILE: &str = ".sweep.lock";
/// Records a grown sweep no longer has (appended to, never read back as results).
pub const DROPPED_JSONL: &str = "results_dropped.jsonl";
/// The files a sweep writes into its folder besides the manifest (removed by a fresh start).
pub const OUTPUTS: &[&str] = &[
    RESULTS_JSONL,
    RESULTS_CSV,
    RESULTS_PARQUET,
    "sweep_summary.json",
    DROPPED_JSONL,
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::Result;
    use emsopt_core::strategy::Strategy;
    use std::path::Path;

    #[test]
    fn shard_auto_reads_the_schedulers_index() {
        let env = |vars: &'static [(&'static str, &'static str)]| {
            move |name: &str| {
                vars.iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| v.to_string())
            }
        };
        let slurm = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(shard_from("auto", &slurm), Ok((3, 4)));
        assert_eq!(shard_from("auto/4", &slurm), Ok((3, 4)));
        assert!(shard_from("auto/8", &slurm)
            .unwrap_err()
            .contains("has 4 tasks, not 8"));
        let zero_based = env(&[
            ("SLURM_ARRAY_TASK_ID", "0"),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ]);
        assert_eq!(shard_from("auto", &zero_based), Ok((1, 4)));
        let stepped = env(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "7"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ]);
        assert!(shard_from("auto", &stepped)
            .unwrap_err()
            .contains("not one contiguous range"));
        let k8s = env(&[("JOB_COMPLETION_INDEX", "15")]);
        assert_eq!(shard_from("auto/16", &k8s), Ok((16, 16)));
        assert!(shard_from("auto", &k8s).unwrap_err().contains("auto/N"));
        assert!(shard_from("auto/15", &k8s)
            .unwrap_err()
            .contains("not below"));
        let none = env(&[]);
        let e = shard_from("auto", &none).unwrap_err();
        assert!(
            e.contains("SLURM_ARRAY_TASK_ID") && e.contains("--shard K/N"),
            "{e}"
        );
        assert!(shard_from("auto/0", &none).is_err());
        assert!(shard_from("auto", &env(&[("SLURM_ARRAY_TASK_ID", "x")]))
            .unwrap_err()
            .contains("'x'"));
        assert_eq!(shard_from("2/3", &none), Ok((2, 3)));
    }

    fn sweep(text: &str) -> Result<Sweep> {
        Sweep::parse("s.toml", text, Path::new("."))
    }

    #[test]
    fn full_factorial_varies_the_last_axis_fastest() {
        let s = sweep("[axes]\n\"battery.capacity_ah\" = [40, 70]\n\"loads.aux.current_a\" = [40.0, 50.0, 60.0]\n").unwrap();
        assert_eq!(s.points.len(), 6);
        assert_eq!(
            s.points[1].key,
            "battery.capacity_ah=40;loads.aux.current_a=50.0"
        );
        assert_eq!(
            s.points[3].key,
            "battery.capacity_ah=70;loads.aux.current_a=40.0"
        );
        let sc = s.scenario(&s.points[5]).unwrap();
        assert_eq!(sc.battery.capacity_ah, Some(70.0));
        assert_eq!(sc.loads.aux.current_a, Some(60.0));
        assert_eq!(
            sc.loads.aux.power_w, None,
            "a current replaces the base's power"
        );
    }

    #[test]
    fn shards_partition_the_points() {
        let s = sweep("[axes]\n\"battery.capacity_ah\" = [40, 50, 60, 70, 80, 90, 100]\n").unwrap();
        let mut all: Vec<usize> = (1..=3)
            .flat_map(|k| s.shard(k, 3))
            .map(|p| p.index)
            .collect();
        all.sort();
        assert_eq!(all, (0..7).collect::<Vec<_>>());
        assert_eq!(
            s.shard(2, 3).iter().map(|p| p.index).collect::<Vec<_>>(),
            [1, 4]
        );
        assert!(parse_shard("0/3").is_err() && parse_shard("4/3").is_err());
        assert_eq!(parse_shard("2/3"), Ok((2, 3)));
    }

    #[test]
    fn bad_keys_and_values_are_named_before_any_run() {
        let e = sweep("[axes]\n\"batery.capacity_ah\" = [40]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("batery") && e.contains("battery"), "{e}");
        let e = sweep("[axes]\n\"battery.capacity\" = [40]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("capacity"), "{e}");
        let e = sweep("[axes]\n\"battery.capacity_ah\" = \"big\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("non-empty list"), "{e}");
        let e = sweep("strategies = []\n[axes]\n\"battery.capacity_ah\" = [40]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least one strategy"), "{e}");
        assert!(sweep("").is_err());
    }

    #[test]
    fn a_point_fingerprint_is_its_resolved_scenario() {
        let two = sweep("[axes]\n\"battery.capacity_ah\" = [40, 70]\n").unwrap();
        let grown = sweep(
            "[axes]\n\"battery.capacity_ah\" = [40, 55, 70]\n\"loads.aux.power_w\" = [750.0, 900.0]\n",
        )
        .unwrap();
        let fp = |s: &Sweep| -> Vec<String> {
            s.points
                .iter()
                .map(|p| s.point_fingerprint(p).unwrap())
                .collect()
        };
        let (a, b) = (fp(&two), fp(&grown));
        // Adding an axis at the base's own value (750 W) leaves those points' scenarios, so
        // their fingerprints, as they were; the renumbering does not enter.
        assert_eq!(
            grown.points[0].key,
            "battery.capacity_ah=40;loads.aux.power_w=750.0"
        );
        assert_eq!(b[0], a[0]);
        assert_eq!(b[4], a[1]);
        assert_eq!(
            two.manifest.base_fingerprint,
            grown.manifest.base_fingerprint
        );
        assert_ne!(two.manifest.fingerprint, grown.manifest.fingerprint);
        // Every other point is another scenario; 40 and 40.0 are other values too.
        let distinct: std::collections::HashSet<&String> = b.iter().collect();
        assert_eq!(distinct.len(), 6);
        let float = sweep("[axes]\n\"battery.capacity_ah\" = [40.0]\n").unwrap();
        assert_ne!(fp(&float)[0], a[0]);
        // Another base changes every fingerprint.
        let other =
            sweep("strategies = [\"BL1\"]\n[axes]\n\"battery.capacity_ah\" = [40, 70]\n").unwrap();
        assert_ne!(
            other.manifest.base_fingerprint,
            two.manifest.base_fingerprint
        );
        assert_ne!(fp(&other)[0], a[0]);
    }

    #[test]
    fn a_csv_cell_reads_as_toml_writes_it() {
        use toml::Value as V;
        assert_eq!(cell_value("40"), V::Integer(40));
        assert_eq!(cell_value("-3"), V::Integer(-3));
        assert_eq!(cell_value("40.0"), V::Float(40.0));
        assert_eq!(cell_value("1e3"), V::Float(1000.0));
        assert_eq!(cell_value("true"), V::Boolean(true));
        assert_eq!(
            cell_value("artemis_urban"),
            V::String("artemis_urban".into())
        );
        // Words Rust's float parser would take stay text: a cycle named inf is a name.
        assert_eq!(cell_value("inf"), V::String("inf".into()));
        assert_eq!(cell_value("NaN"), V::String("NaN".into()));
        assert_eq!(cell_value("my.csv"), V::String("my.csv".into()));
    }

    #[test]
    fn a_task_asks_for_its_largest_strategys_measured_peak() {
        let (bl, dp) = (Strategy::BL1, Strategy::DP1);
        assert_eq!(task_memory_mb(&[bl], 1081.0), 64);
        // 91.2 MB × 1.5 = 136.8 → 160 MB; a cycle twice as long doubles DP's.
        assert_eq!(task_memory_mb(&[bl, dp], 1081.0), 160);
        assert_eq!(task_memory_mb(&[bl, dp], 2162.0), 288);
        assert_eq!(task_memory_mb(&[dp], 100.0), 160);
        let sw = sweep("strategies = [\"BL1\", \"DP1\"]\n[axes]\n\"cycle.source\" = [\"artemis_urban\", \"artemis_rural_road\"]\n").unwrap();
        let plan = sw.plan().unwrap();
        assert_eq!(plan.points, 2);
        assert!(plan.longest_cycle_s > 1000.0, "{plan:?}");
        assert_eq!(
            plan.task_memory_mb,
            task_memory_mb(&[bl, dp], plan.longest_cycle_s)
        );
        // 100 000 points of one strategy peaked at 119 MB merged, of two at 147 MB.
        assert_eq!(merge_memory_mb(100_000, 1), 192);
        assert_eq!(merge_memory_mb(100_000, 2), 256);
        assert_eq!(merge_memory_mb(2, 2), 128);
        assert_eq!(plan.merge_memory_mb, 128);
    }

    #[test]
    fn a_torn_last_line_is_dropped_and_cut() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join(RESULTS_JSONL);
        let rec = PointRecord {
            point_index: 0,
            point: "a=1".into(),
            params: Default::default(),
            strategies: vec![],
            error: None,
            fingerprint: Some("ab".into()),
        };
        let line = serde_json::to_string(&rec).unwrap();
        std::fs::write(&p, format!("{line}\n{}", &line[..10])).unwrap();
        let r = load_records(&p, true).unwrap();
        assert_eq!(r, vec![rec]);
        assert_eq!(std::fs::read_to_string(&p).unwrap(), format!("{line}\n"));
        std::fs::write(&p, format!("garbage\n{line}\n")).unwrap();
        let e = load_records(&p, false).unwrap_err().to_string();
        assert!(e.contains("results.jsonl:1"), "{e}");
    }

    #[test]
    fn records_round_trip_their_floats_exactly() {
        // serde_json's default float parser may land 1 ULP off; with `float_roundtrip`
        // a record read back and written again is the same bytes.
        let mut x = 0.123_456_789_f64;
        let values: Vec<serde_json::Value> = (0..5000)
            .map(|i| {
                x = (x * 3.987_654_321 + 0.1).fract() * 10f64.powi(i % 9 - 4);
                serde_json::json!(x)
            })
            .collect();
        let rec = PointRecord {
            point_index: 0,
            point: "k=1".into(),
            params: Default::default(),
            strategies: vec![serde_json::Value::Array(values.clone())],
            error: None,
            fingerprint: None,
        };
        let text = serde_json::to_string(&rec).unwrap();
        let back: PointRecord = serde_json::from_str(&text).unwrap();
        assert_eq!(back, rec);
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
    }
}
