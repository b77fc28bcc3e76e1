//! A results folder: its manifest, the OS lock that keeps a second sweep out
//! ([`lock_dir`]), the binding of a folder to the sweep that writes it ([`BoundDir`]: kept,
//! grown or refused), and reading `results.jsonl` back.

use super::{
    bad, hex, to_json, Manifest, Point, PointRecord, Sweep, DROPPED_JSONL, LOCK_FILE,
    MANIFEST_JSON, MAX_POINTS, OUTPUTS, RESULTS_JSONL,
};
use crate::error::{Error, Result};
use crate::scenario::for_each_string;
use emsopt_core::strategy::Strategy;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The manifest of a sweep, and the digest of every data file named. The base fingerprint
/// hashes the version, the resolved base and the bytes of every file a string of the base
/// names; the fingerprint hashes the base fingerprint, every point's key and the bytes of
/// every other file a string of a point names.
pub(super) fn manifest(
    label: &str,
    base: &toml::Table,
    base_dir: &Path,
    points: &[Point],
    strategies: &[Strategy],
) -> Result<(Manifest, std::collections::HashMap<String, [u8; 32]>)> {
    use sha2::{Digest, Sha256};
    let version = env!("CARGO_PKG_VERSION");
    let text = toml::to_string(base)
        .map_err(|e| bad(label, format!("cannot represent the base scenario: {e}")))?;
    let strings = |v: &mut toml::Value| {
        let mut names = Vec::new();
        for_each_string(v, &mut |s| names.push(s.clone()));
        names
    };
    let mut base_names = strings(&mut toml::Value::Table(base.clone()));
    base_names.sort_unstable();
    base_names.dedup();
    let mut point_names = Vec::new();
    for p in points {
        for (_, v) in &p.params {
            point_names.extend(strings(&mut v.clone()));
        }
    }
    point_names.sort_unstable();
    point_names.dedup();
    point_names.retain(|n| base_names.binary_search(n).is_err());
    let mut digests = std::collections::HashMap::new();
    let mut data_files = Vec::new();
    let mut digest_files = |names: &[String], h: &mut Sha256| -> Result<()> {
        for n in names {
            let path = base_dir.join(n);
            if path.is_file() {
                let (bytes, _) = crate::bounded::read_bytes(
                    &path,
                    &crate::bounded::HASHED,
                    "cannot read a data file of the sweep",
                )?;
                let d: [u8; 32] = Sha256::digest(&bytes).into();
                h.update(format!("\nfile {n} "));
                h.update(d);
                digests.insert(n.clone(), d);
                data_files.push(n.clone());
            }
        }
        Ok(())
    };
    let mut hb = Sha256::new();
    hb.update(format!("emsopt {version}\n"));
    hb.update(&text);
    digest_files(&base_names, &mut hb)?;
    let base_fingerprint = hex(&hb.finalize());
    let mut h = Sha256::new();
    h.update(format!("emsopt sweep\n{base_fingerprint}"));
    for p in points {
        h.update(format!("\npoint {}", p.key));
    }
    digest_files(&point_names, &mut h)?;
    data_files.sort_unstable();
    let manifest = Manifest {
        fingerprint: hex(&h.finalize()),
        base_fingerprint,
        emsopt_version: version.into(),
        sweep: label.into(),
        strategies: strategies.to_vec(),
        points: points.len(),
        data_files,
    };
    Ok((manifest, digests))
}

/// Reads a folder's `sweep.json`, `None` when there is none.
pub fn read_manifest(dir: &Path) -> Result<Option<Manifest>> {
    let path = dir.join(MANIFEST_JSON);
    let text = match crate::bounded::read_text(
        &path,
        &crate::bounded::MANIFEST,
        "cannot read the sweep manifest",
    ) {
        Ok(t) => t,
        Err(Error::Io { cause, .. }) if cause.kind() == std::io::ErrorKind::NotFound => {
            return Ok(None)
        }
        Err(e) => return Err(e),
    };
    serde_json::from_str(&text)
        .map(Some)
        .map_err(|e| Error::Scenario {
            path: path.display().to_string(),
            problem: format!(
                "not a sweep manifest ({}); delete the folder's results to start afresh",
                crate::bounded::clip(&e.to_string())
            ),
        })
}

/// Holds `dir`'s sweep lock while alive; the OS releases it when the process ends.
#[derive(Debug)]
pub struct DirLock {
    _file: std::fs::File,
    /// False where the file system has no locks (some network file systems): the sweep
    /// then runs unlocked, and says so.
    pub held: bool,
}

/// Takes `dir`'s sweep lock, or says that another sweep holds it.
pub fn lock_dir(dir: &Path) -> Result<DirLock> {
    let path = dir.join(LOCK_FILE);
    let file = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|cause| Error::Io {
            path: path.display().to_string(),
            action: "cannot create the sweep lock",
            cause,
        })?;
    match file.try_lock() {
        Ok(()) => Ok(DirLock {
            _file: file,
            held: true,
        }),
        // ENOLCK, ENOSYS, EOPNOTSUPP: a file system without locks (NFS without lockd,
        // Lustre without flock). Refusing would make sweeps impossible there.
        Err(std::fs::TryLockError::Error(e))
            if e.kind() == std::io::ErrorKind::Unsupported
                || matches!(e.raw_os_error(), Some(37 | 38 | 95)) =>
        {
            Ok(DirLock {
                _file: file,
                held: false,
            })
        }
        Err(std::fs::TryLockError::WouldBlock) => Err(Error::Scenario {
            path: dir.display().to_string(),
            problem: format!(
                "another emsopt sweep is running into this folder (it holds {LOCK_FILE}); wait for it to finish or give another --out"
            ),
        }),
        Err(std::fs::TryLockError::Error(cause)) => Err(Error::Io {
            path: path.display().to_string(),
            action: "cannot lock the sweep folder",
            cause,
        }),
    }
}

/// A results folder locked for this process and bound to one sweep: what [`run`](fn@super::run) and
/// the merged outputs write into. Keep it alive until the last file is written.
#[derive(Debug)]
pub struct BoundDir {
    dir: PathBuf,
    lock: DirLock,
    grown: Option<Grown>,
}

/// What binding a folder of an earlier sweep over the same base did with its records.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Grown {
    /// Records kept: their point fingerprint is a point of this run's.
    pub kept: usize,
    /// Records moved to [`DROPPED_JSONL`]: no point of this run's has their fingerprint (a
    /// value removed, a data file a point names changed, a point now in another shard).
    pub dropped: usize,
}

impl BoundDir {
    /// Locks `dir` (`lock_dir`) and binds it to `sweep`, to run `points` (`bind_dir`).
    pub fn open(sweep: &Sweep, points: &[&Point], dir: &Path, fresh: bool) -> Result<BoundDir> {
        let lock = lock_dir(dir)?;
        let grown = bind_dir(sweep, points, dir, fresh)?;
        Ok(BoundDir {
            dir: dir.to_path_buf(),
            lock,
            grown,
        })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Whether the folder is locked (false on a file system without locks).
    pub fn locked(&self) -> bool {
        self.lock.held
    }

    /// Set when the folder held an earlier sweep over the same base, which this one grew
    /// from.
    pub fn grown(&self) -> Option<Grown> {
        self.grown
    }
}

/// Binds `dir` to `sweep`, to run `points`. A folder of the same sweep is taken as it is.
/// A folder of an earlier sweep over the same base (same version, base scenario,
/// strategies and base data files) grows: its records whose point fingerprint is one of
/// `points`' are renumbered to that point and kept, the others appended to
/// [`DROPPED_JSONL`], and the folder is rebound. A folder of another base is refused unless
/// `fresh`, which removes its results. The manifest is written last (a crash in between
/// leaves a folder that grows again, to the same records). Call with the lock held.
pub(super) fn bind_dir(
    sweep: &Sweep,
    points: &[&Point],
    dir: &Path,
    fresh: bool,
) -> Result<Option<Grown>> {
    let mine = &sweep.manifest;
    let found = read_manifest(dir)?;
    let has_results = OUTPUTS.iter().any(|f| dir.join(f).exists());
    let grows = matches!(&found, Some(m) if m.fingerprint != mine.fingerprint
        && !m.base_fingerprint.is_empty()
        && m.base_fingerprint == mine.base_fingerprint);
    let conflict = match &found {
        Some(m) if m.fingerprint == mine.fingerprint || grows => None,
        Some(m) => Some(format!(
            "it holds the results of another sweep ({} by emsopt {}, base fingerprint {}…; this one's is {}…): the base scenario, the strategies, a data file the base names or the emsopt version differ",
            m.sweep,
            m.emsopt_version,
            m.base_fingerprint.chars().take(12).collect::<String>(),
            &mine.base_fingerprint[..12]
        )),
        None if has_results => Some(format!(
            "it holds sweep results without a {MANIFEST_JSON}, so what produced them is unknown"
        )),
        None => None,
    };
    if let Some(why) = &conflict {
        if !fresh {
            return Err(Error::Scenario {
                path: dir.display().to_string(),
                problem: format!(
                    "{why}. Rerun with --fresh to discard them and start afresh, or give another --out"
                ),
            });
        }
    }
    // `fresh` on a folder of another base, or of an earlier sweep over this base (which would
    // otherwise grow): its results go, and every point runs.
    if fresh && (conflict.is_some() || grows) {
        for f in OUTPUTS.iter().chain([&MANIFEST_JSON]) {
            match std::fs::remove_file(dir.join(f)) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(Error::Io {
                        path: dir.join(f).display().to_string(),
                        action: "cannot remove the previous sweep's results",
                        cause: e,
                    })
                }
                _ => {}
            }
        }
    }
    let grown = if grows && !fresh {
        Some(grow(sweep, points, dir)?)
    } else {
        None
    };
    if found.as_ref().map(|m| &m.fingerprint) != Some(&mine.fingerprint) {
        let text = serde_json::to_string_pretty(mine).unwrap_or_default() + "\n";
        crate::output::write_atomic(&dir.join(MANIFEST_JSON), text.as_bytes())?;
    }
    Ok(grown)
}

/// The records of `dir` renumbered to `points` by their point fingerprints: the kept ones
/// rewrite `results.jsonl` (atomically, in point order), the rest are appended to
/// [`DROPPED_JSONL`] first, so no record is lost however the process ends.
pub(super) fn grow(sweep: &Sweep, points: &[&Point], dir: &Path) -> Result<Grown> {
    let path = dir.join(RESULTS_JSONL);
    let records = load_records(&path, true)?;
    let mut by_fingerprint = std::collections::HashMap::with_capacity(points.len());
    for p in points {
        by_fingerprint
            .entry(sweep.point_fingerprint(p)?)
            .or_insert(*p);
    }
    let mut kept: Vec<PointRecord> = Vec::new();
    let mut taken = std::collections::HashSet::new();
    let mut dropped = String::new();
    let mut n_dropped = 0;
    for mut r in records {
        let point = r
            .fingerprint
            .as_deref()
            .and_then(|f| by_fingerprint.get(f))
            .filter(|p| taken.insert(p.index));
        match point {
            Some(p) => {
                r.point_index = p.index;
                r.point.clone_from(&p.key);
                r.params = p
                    .params
                    .iter()
                    .map(|(k, v)| (k.clone(), to_json(v)))
                    .collect();
                kept.push(r);
            }
            None => {
                dropped.push_str(&serde_json::to_string(&r).unwrap_or_default());
                dropped.push('\n');
                n_dropped += 1;
            }
        }
    }
    if n_dropped > 0 {
        let to = dir.join(DROPPED_JSONL);
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&to)
            .and_then(|mut f| f.write_all(dropped.as_bytes()).and_then(|_| f.sync_data()))
            .map_err(|cause| Error::Io {
                path: to.display().to_string(),
                action: "cannot keep the records the grown sweep no longer has",
                cause,
            })?;
    }
    kept.sort_by_key(|r| r.point_index);
    let mut text = String::new();
    for r in &kept {
        text.push_str(&serde_json::to_string(r).unwrap_or_default());
        text.push('\n');
    }
    crate::output::write_atomic(&path, text.as_bytes())?;
    Ok(Grown {
        kept: kept.len(),
        dropped: n_dropped,
    })
}

/// Reads `results.jsonl`; a last line cut short by an interruption is dropped and, with
/// `repair`, cut off the file so that appending continues on a clean line.
pub fn load_records(path: &Path, repair: bool) -> Result<Vec<PointRecord>> {
    let mut out = Vec::new();
    visit_records(path, repair, |_, _, r| {
        out.push(r);
        Ok(())
    })?;
    Ok(out)
}

/// [`load_records`] one record at a time: `visit(offset, length, record)` with the byte
/// range of the record's line (its line end excluded) in the file. A missing file has none.
pub fn visit_records(
    path: &Path,
    repair: bool,
    mut visit: impl FnMut(u64, usize, PointRecord) -> Result<()>,
) -> Result<()> {
    use std::io::{BufRead, Read};
    let action = "cannot read the sweep results";
    let opened = match crate::bounded::open(path, action) {
        Ok(o) => o,
        Err(Error::Io { cause, .. }) if cause.kind() == std::io::ErrorKind::NotFound => {
            return Ok(())
        }
        Err(e) => return Err(e),
    };
    let stream = opened.stream;
    let refuse = |problem: String| crate::bounded::refuse(path, stream, problem);
    let mut reader = std::io::BufReader::new(opened.reader);
    let max_line = crate::bounded::RECORD_LINE_BYTES;
    let mut count = 0usize;
    let (mut good_len, mut total) = (0usize, 0usize);
    let mut line = Vec::new();
    let mut torn: Option<(u64, String)> = None;
    for i in 1u64.. {
        line.clear();
        let n = (&mut reader)
            .take(max_line as u64 + 1)
            .read_until(b'\n', &mut line)
            .map_err(|cause| Error::Io {
                path: path.display().to_string(),
                action,
                cause,
            })?;
        if n == 0 {
            break;
        }
        if let Some((at, e)) = torn.take() {
            // A bad line that is not the last: not a torn append.
            return Err(Error::Csv {
                path: path.display().to_string(),
                line: at,
                problem: format!(
                    "not a sweep record ({e}); delete the line or the file to rerun those points"
                ),
            });
        }
        if line.len() > max_line {
            return Err(refuse(format!(
                "line {i} is longer than {} MB: a sweep record is a few kB; is it a sweep's results.jsonl?",
                max_line / 1_000_000
            )));
        }
        if count == MAX_POINTS {
            return Err(refuse(format!(
                "more than {MAX_POINTS} records: a sweep has at most {MAX_POINTS} points"
            )));
        }
        let offset = total as u64;
        total += n;
        let complete = line.ends_with(b"\n");
        let text = line.trim_ascii_end();
        match serde_json::from_slice::<PointRecord>(text) {
            Ok(r) if complete => {
                count += 1;
                good_len = total;
                visit(offset, text.len(), r)?;
            }
            // Perhaps the torn last line of an interrupted append: an error if a line follows.
            Ok(_) => torn = Some((i, "no line end".into())),
            Err(e) => torn = Some((i, crate::bounded::clip(&e.to_string()))),
        }
    }
    let text_len = total;
    if repair && good_len < text_len {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .and_then(|f| f.set_len(good_len as u64).map(|_| f));
        f.map_err(|cause| Error::Io {
            path: path.display().to_string(),
            action: "cannot cut the interrupted last line",
            cause,
        })?;
    }
    Ok(())
}
