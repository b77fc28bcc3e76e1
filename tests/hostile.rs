//! Hostile inputs through the binary, under a memory limit: a YAML of nested aliases, files
//! that stream without end (a device, a FIFO fed forever, a symlink to one), a TOML nested
//! deep on one line, a cycle of millions of rows. Each must end in a named error, exit 2,
//! within the address-space limit (`ulimit -v`, [`LIMIT_KB`]) and well before the guard
//! time, echoing little of what it read.

#![cfg(unix)]

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// The address space the binary may use, KiB (`ulimit -v`): 100 MB. `emsopt energy` on a
/// bundled cycle needs under 50 MB of it.
const LIMIT_KB: u64 = 100_000;

/// A run that takes longer than this is taken for a hang (each case takes milliseconds).
const GUARD: Duration = Duration::from_secs(20);

/// Most bytes of an error message: the message names the file and says why, it does not
/// echo the input.
const MAX_MESSAGE: usize = 700;

/// Runs emsopt under `ulimit -v LIMIT_KB` in `dir`; returns its exit code and stderr.
fn limited(args: &[&str], dir: &Path) -> (Option<i32>, String) {
    let exe = env!("CARGO_BIN_EXE_emsopt");
    let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
    let script = format!("ulimit -v {LIMIT_KB} && exec '{exe}' {}", quoted.join(" "));
    let start = Instant::now();
    let mut child = Command::new("sh")
        .arg("-c")
        .arg(&script)
        .current_dir(dir)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sh runs");
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            use std::io::Read;
            child
                .stderr
                .take()
                .unwrap()
                .read_to_string(&mut err)
                .unwrap();
            return (status.code(), err);
        }
        if start.elapsed() > GUARD {
            let _ = child.kill();
            panic!("{args:?} still running after {} s", GUARD.as_secs());
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Expects a named error: exit 2, no panic or abort, the message short and holding `parts`.
fn refused(args: &[&str], dir: &Path, parts: &[&str]) -> String {
    let (code, err) = limited(args, dir);
    assert_eq!(code, Some(2), "{args:?}: exit {code:?}, stderr: {err}");
    assert!(err.starts_with("error: "), "{args:?}: {err}");
    assert!(
        !err.contains("panicked") && !err.contains("memory allocation"),
        "{err}"
    );
    assert!(
        err.len() <= MAX_MESSAGE,
        "{args:?}: a {}-byte message: {}",
        err.len(),
        &err[..MAX_MESSAGE]
    );
    for p in parts {
        assert!(err.contains(p), "{args:?}: '{p}' missing from: {err}");
    }
    err
}

/// `levels` levels of nine aliases of the level below: 9^levels nodes once expanded.
fn billion_laughs(levels: usize) -> String {
    let mut t = String::from("a0: &a0 [\"lol\"]\n");
    for i in 1..=levels {
        let refs = vec![format!("*a{}", i - 1); 9].join(", ");
        t.push_str(&format!("a{i}: &a{i} [{refs}]\n"));
    }
    t
}

#[test]
fn the_binary_runs_within_the_limit() {
    // The limit itself leaves room for ordinary work: else every case below would "pass".
    let d = tempfile::tempdir().unwrap();
    let (code, err) = limited(&["energy", "--cycle", "artemis_rural_road"], d.path());
    assert_eq!(code, Some(0), "{err}");
}

#[test]
fn a_yaml_of_nested_aliases_is_refused_before_it_is_built() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("bomb.yaml"), billion_laughs(9)).unwrap();
    refused(
        &["energy", "--cycle", "nedc", "--vehicle", "bomb.yaml"],
        d.path(),
        &["bomb.yaml", "more than 100000 nodes"],
    );
    std::fs::write(d.path().join("s.toml"), "vehicle_file = \"bomb.yaml\"\n").unwrap();
    refused(&["run", "s.toml"], d.path(), &["bomb.yaml", "aliases"]);
    let deep = format!("{}{}\n", "[".repeat(100_000), "]".repeat(100_000));
    std::fs::write(d.path().join("deep.yml"), deep).unwrap();
    refused(
        &["energy", "--cycle", "nedc", "--vehicle", "deep.yml"],
        d.path(),
        &["deep.yml", "line 1", "not YAML"],
    );
}

#[test]
fn files_that_stream_without_end_are_refused_at_their_bound() {
    let d = tempfile::tempdir().unwrap();
    refused(
        &["energy", "--cycle", "/dev/zero"],
        d.path(),
        &["/dev/zero", "longer than 1 MB", "not a regular file"],
    );
    std::os::unix::fs::symlink("/dev/zero", d.path().join("zero.toml")).unwrap();
    refused(
        &["run", "zero.toml"],
        d.path(),
        &["zero.toml", "more than 4 MB"],
    );
    std::os::unix::fs::symlink("/dev/zero", d.path().join("zero.yaml")).unwrap();
    refused(
        &["energy", "--cycle", "nedc", "--vehicle", "zero.yaml"],
        d.path(),
        &["zero.yaml", "more than 4 MB"],
    );
    refused(
        &["sweep", "zero.toml"],
        d.path(),
        &["zero.toml", "more than 64 MB"],
    );
}

#[test]
fn a_fifo_fed_forever_and_one_without_a_writer_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let fifo = d.path().join("log.csv");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    // Without a writer: read as empty at once, not waited on.
    refused(
        &["energy", "--cycle", "./log.csv"],
        d.path(),
        &["log.csv", "empty"],
    );
    // A writer that never stops: valid rows until the reader goes. The FIFO is held open for
    // reading and writing here first, so that emsopt finds a writer however late the thread
    // starts (else, on a loaded machine, it may open the FIFO before the thread does and read
    // it as empty); the hold is dropped once emsopt has gone, which ends the writer (EPIPE).
    let hold = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(&fifo)
        .expect("a FIFO opens for reading and writing on Linux");
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            use std::io::Write;
            let Ok(mut f) = std::fs::OpenOptions::new().write(true).open(&fifo) else {
                return;
            };
            let _ = f.write_all(b"time_s,speed_kmh\n");
            let block = "0,1\n".repeat(4096);
            while f.write_all(block.as_bytes()).is_ok() {}
        })
    };
    refused(
        &["energy", "--cycle", "./log.csv"],
        d.path(),
        &["log.csv", "more than 48 MB", "not a regular file"],
    );
    drop(hold);
    writer.join().unwrap();
}

#[test]
fn deep_toml_on_one_line_is_refused_with_a_short_message() {
    let d = tempfile::tempdir().unwrap();
    let text = format!("name = {}\n", "[".repeat(300_000));
    std::fs::write(d.path().join("nest.toml"), text).unwrap();
    refused(
        &["run", "nest.toml"],
        d.path(),
        &["nest.toml", "line 1, column"],
    );
    std::fs::write(
        d.path().join("nest.toml"),
        format!("[strategies]\nrun = [\"{}\"]\n", "x".repeat(300_000)),
    )
    .unwrap();
    refused(&["run", "nest.toml"], d.path(), &["nest.toml"]);
}

#[test]
fn a_cycle_of_millions_of_rows_is_refused_at_the_row_bound() {
    let d = tempfile::tempdir().unwrap();
    let mut text = String::from("time_s,speed_kmh\n");
    for i in 0..4_000_000u32 {
        text.push_str(&i.to_string());
        text.push_str(",0\n");
    }
    std::fs::write(d.path().join("long.csv"), text).unwrap();
    refused(
        &["energy", "--cycle", "long.csv"],
        d.path(),
        &["long.csv:1000002", "more than 1000000 data rows"],
    );
}

#[test]
fn a_sweeps_results_that_stream_are_refused() {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(
        d.path().join("sw.toml"),
        "strategies = [\"BL1\"]\n[axes]\n\"battery.capacity_ah\" = [40, 70]\n",
    )
    .unwrap();
    let (code, err) = limited(&["sweep", "sw.toml", "--out", "shard"], d.path());
    assert_eq!(code, Some(0), "{err}");
    let shard = d.path().join("shard");
    std::fs::remove_file(shard.join("results.jsonl")).unwrap();
    std::os::unix::fs::symlink("/dev/zero", shard.join("results.jsonl")).unwrap();
    refused(
        &["sweep", "sw.toml", "--out", "shard"],
        d.path(),
        &["results.jsonl", "longer than 1 MB"],
    );
    refused(
        &["sweep", "merge", "sw.toml", "shard", "--out", "merged"],
        d.path(),
        &["results.jsonl", "longer than 1 MB"],
    );
}
