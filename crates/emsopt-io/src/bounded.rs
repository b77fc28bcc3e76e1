//! Bounded reads of the files a user names, and clipped echoes of what they hold.
//!
//! Every user file (scenario, sweep and vehicle TOML, FASTSim YAML, data CSV, a sweep's
//! JSON lines) is read through [`read_text`] with its kind's [`Limit`]: at most
//! `max_bytes` (and, for line-oriented files, `max_line_bytes` in one line) are read before
//! the file is refused with an error that names it, whatever kind of file it is (regular,
//! FIFO, character device, a symlink to one). The size is checked while reading, not from
//! the file's metadata, which a stream does not have. On Unix the file is opened
//! non-blocking, so a FIFO without a writer is read as empty at once and a stream that
//! stops sending is refused after [`STALL`], never waited on without end.
//!
//! Messages never echo more than [`ECHO_CHARS`] characters of a user's value: [`clip`].

use crate::error::{Error, Result};
use std::io::Read;
use std::path::Path;
use std::time::{Duration, Instant};

/// What a kind of file may hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limit {
    /// The kind of file, for messages: "a scenario file".
    pub what: &'static str,
    /// Most bytes read.
    pub max_bytes: usize,
    /// Most bytes in one line (`None`: no line bound).
    pub max_line_bytes: Option<usize>,
}

/// A scenario or vehicle file (TOML or FASTSim YAML): 4 MB, some thousand times the bundled
/// scenario's size.
pub const SCENARIO: Limit = Limit {
    what: "a scenario or vehicle file",
    max_bytes: 4_000_000,
    max_line_bytes: None,
};

/// A sweep file: 64 MB, room for an explicit list of a million points.
pub const SWEEP: Limit = Limit {
    what: "a sweep file",
    max_bytes: 64_000_000,
    max_line_bytes: None,
};

/// A sweep's points CSV (`points_csv`): 128 MB, a million points of a few keys; a line at
/// most 1 MB.
pub const POINTS: Limit = Limit {
    what: "a points file",
    max_bytes: 128_000_000,
    max_line_bytes: Some(1_000_000),
};

/// A data CSV (cycle, map, table, load series): 48 MB, about 1.7 times a million-row cycle
/// with time, speed, gear and grade; a line at most 1 MB (a map's row is a few kB).
pub const DATA: Limit = Limit {
    what: "a data file",
    max_bytes: 48_000_000,
    max_line_bytes: Some(1_000_000),
};

/// A run's time-series CSV read back (`emsopt plot`): 512 MB, a million steps of every
/// column; a line at most 1 MB.
pub const TIMESERIES: Limit = Limit {
    what: "a time-series file",
    max_bytes: 512_000_000,
    max_line_bytes: Some(1_000_000),
};

/// A file a sweep's fingerprint hashes or an FMU packs (a data file named by a value): as
/// [`DATA`], any bytes.
pub const HASHED: Limit = Limit {
    what: "a data file",
    max_bytes: DATA.max_bytes,
    max_line_bytes: None,
};

/// A sweep's `sweep.json` manifest (it lists the sweep's data files): 16 MB.
pub const MANIFEST: Limit = Limit {
    what: "a sweep manifest",
    max_bytes: 16_000_000,
    max_line_bytes: None,
};

/// One line of a sweep's `results.jsonl` (a point's record is about 1 kB per strategy).
pub const RECORD_LINE_BYTES: usize = 1_000_000;

/// A stream that sends nothing for this long is refused.
pub const STALL: Duration = Duration::from_secs(10);

/// Most characters of a user's value a message echoes.
pub const ECHO_CHARS: usize = 120;

/// `text` as a message may echo it: at most [`ECHO_CHARS`] characters, the rest replaced by
/// a count of what was left out.
pub fn clip(text: &str) -> String {
    match text.char_indices().nth(ECHO_CHARS) {
        None => text.to_string(),
        Some((at, _)) => format!("{}… ({} more bytes)", &text[..at], text.len() - at),
    }
}

/// Most characters of one line of a parser's message (its own words, which may list the
/// keys expected).
pub const MESSAGE_CHARS: usize = 400;

/// A parser's message (a TOML value's error, which has no line to show) with each line cut
/// to [`MESSAGE_CHARS`].
pub fn clip_message(message: &str) -> String {
    let lines: Vec<String> = message
        .trim_end()
        .lines()
        .map(|l| clip_to(l, MESSAGE_CHARS))
        .collect();
    lines.join("\n")
}

/// `text` cut to `n` characters, the rest counted.
fn clip_to(text: &str, n: usize) -> String {
    match text.char_indices().nth(n) {
        None => text.to_string(),
        Some((at, _)) => format!("{}… ({} more bytes)", &text[..at], text.len() - at),
    }
}

/// A TOML error in `text` as a message: the line and column, the parser's message, and at
/// most [`ECHO_CHARS`] characters of the line around the column (toml's own rendering echoes
/// the whole line, which may be the whole file).
pub fn toml_problem(text: &str, e: &toml::de::Error) -> String {
    let msg = clip_message(e.message());
    let Some(start) = e
        .span()
        .map(|s| s.start)
        .filter(|&s| text.is_char_boundary(s))
    else {
        return msg;
    };
    let before = &text[..start];
    let line = 1 + before.matches('\n').count();
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = 1 + text[line_start..start].chars().count();
    let line_end = text[start..].find('\n').map_or(text.len(), |i| start + i);
    let whole = text[line_start..line_end].trim_end_matches('\r');
    let half = ECHO_CHARS / 2;
    let shown: String = if whole.chars().count() <= ECHO_CHARS {
        whole.to_string()
    } else {
        let from = col.saturating_sub(half + 1);
        let piece: String = whole.chars().skip(from).take(ECHO_CHARS).collect();
        format!(
            "{}{piece}{}",
            if from > 0 { "…" } else { "" },
            if from + ECHO_CHARS < whole.chars().count() {
                "…"
            } else {
                ""
            }
        )
    };
    format!("line {line}, column {col}: {msg}\n  | {shown}")
}

/// A file opened for a bounded read: a reader that waits for a stream's data (at most
/// [`STALL`] between two pieces) and whether the file is a stream rather than a regular file.
pub struct Opened {
    /// The file's bytes.
    pub reader: Patient,
    /// Not a regular file: a FIFO, a device or a pipe.
    pub stream: bool,
}

/// Opens `path` for reading without waiting for a FIFO's writer; `action` says what could
/// not be done when it cannot be opened ("cannot read the scenario").
pub fn open(path: &Path, action: &'static str) -> Result<Opened> {
    let io = |cause: std::io::Error| Error::Io {
        path: path.display().to_string(),
        action,
        cause,
    };
    let mut o = std::fs::OpenOptions::new();
    o.read(true);
    #[cfg(unix)]
    {
        use std::os::unix::fs::OpenOptionsExt;
        o.custom_flags(libc::O_NONBLOCK);
    }
    let file = o.open(path).map_err(io)?;
    let meta = file.metadata().map_err(io)?;
    if meta.is_dir() {
        return Err(io(std::io::Error::other("it is a folder; give a file")));
    }
    Ok(Opened {
        stream: !meta.is_file(),
        reader: Patient {
            file,
            size_hint: meta.len(),
        },
    })
}

/// A file read as [`open`] opened it: a read that finds no data yet on a stream waits, and
/// fails with [`std::io::ErrorKind::TimedOut`] after [`STALL`] without data.
pub struct Patient {
    file: std::fs::File,
    /// The file's size by its metadata (0 for a stream).
    size_hint: u64,
}

impl Read for Patient {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let since = Instant::now();
        loop {
            match self.file.read(buf) {
                Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                    if since.elapsed() > STALL {
                        return Err(std::io::Error::new(
                            std::io::ErrorKind::TimedOut,
                            format!("no data arrived for {} s", STALL.as_secs()),
                        ));
                    }
                    std::thread::sleep(Duration::from_millis(5));
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                r => return r,
            }
        }
    }
}

/// The refusal of a file that passed a bound: `problem`, and for a stream what it is.
pub fn refuse(path: &Path, stream: bool, problem: String) -> Error {
    Error::Scenario {
        path: path.display().to_string(),
        problem: if stream {
            format!("{problem} (it is not a regular file but a stream: a FIFO, a device or a pipe)")
        } else {
            problem
        },
    }
}

/// The file at `path` as UTF-8 text, read within `limit`; `action` says what could not be
/// read when the file cannot be opened or read ("cannot read the scenario").
pub fn read_text(path: &Path, limit: &Limit, action: &'static str) -> Result<String> {
    let (buf, stream) = read_bytes(path, limit, action)?;
    String::from_utf8(buf).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = 1 + e.as_bytes()[..at].iter().filter(|&&b| b == b'\n').count();
        refuse(
            path,
            stream,
            format!(
                "line {line} (byte {at}) is not UTF-8 text: {} is text; save it as UTF-8",
                limit.what
            ),
        )
    })
}

/// The bytes of the file at `path`, read within `limit`, and whether it is a stream.
pub fn read_bytes(path: &Path, limit: &Limit, action: &'static str) -> Result<(Vec<u8>, bool)> {
    let Opened { mut reader, stream } = open(path, action)?;
    let refuse = |problem: String| refuse(path, stream, problem);
    let too_large = || {
        refuse(format!(
            "more than {} MB: {} may have at most {} MB; is it the right file?",
            limit.max_bytes / 1_000_000,
            limit.what,
            limit.max_bytes / 1_000_000
        ))
    };
    if reader.size_hint > limit.max_bytes as u64 {
        return Err(too_large());
    }
    let mut buf = Vec::with_capacity((reader.size_hint as usize).min(limit.max_bytes) + 1);
    let mut chunk = vec![0u8; 64 * 1024];
    let (mut line, mut line_bytes) = (1u64, 0usize);
    loop {
        let n = match reader.read(&mut chunk) {
            Ok(0) => break,
            Ok(n) => n,
            Err(cause) => {
                return Err(Error::Io {
                    path: path.display().to_string(),
                    action,
                    cause,
                })
            }
        };
        if buf.len() + n > limit.max_bytes {
            return Err(too_large());
        }
        let part = &chunk[..n];
        if let Some(max_line) = limit.max_line_bytes {
            for piece in part.split_inclusive(|&b| b == b'\n') {
                line_bytes += piece.len();
                if line_bytes > max_line + 1 {
                    return Err(refuse(format!(
                        "line {line} is longer than {} MB: the lines of {} hold a few numbers; is it the right file?",
                        max_line / 1_000_000,
                        limit.what
                    )));
                }
                if piece.last() == Some(&b'\n') {
                    line += 1;
                    line_bytes = 0;
                }
            }
        }
        buf.extend_from_slice(part);
    }
    Ok((buf, stream))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn limit(max_bytes: usize, max_line_bytes: Option<usize>) -> Limit {
        Limit {
            what: "a test file",
            max_bytes,
            max_line_bytes,
        }
    }

    #[test]
    fn reads_within_the_bounds_and_refuses_beyond() {
        let d = tempfile::tempdir().unwrap();
        let p = d.path().join("a.csv");
        std::fs::write(&p, "a,b\n1,2\n").unwrap();
        assert_eq!(
            read_text(&p, &limit(8, Some(4)), "x").unwrap(),
            "a,b\n1,2\n"
        );
        let e = read_text(&p, &limit(7, None), "x").unwrap_err().to_string();
        assert!(e.contains("a.csv") && e.contains("more than 0 MB"), "{e}");
        assert!(!e.contains("stream"), "{e}");
        let e = read_text(&p, &limit(100, Some(2)), "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1 is longer"), "{e}");
        std::fs::write(&p, "ab\ncde\n").unwrap();
        let e = read_text(&p, &limit(100, Some(2)), "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2 is longer"), "{e}");
        std::fs::write(&p, b"ab\n\xff\n").unwrap();
        let e = read_text(&p, &limit(100, None), "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2 (byte 3) is not UTF-8"), "{e}");
        let e = read_text(d.path(), &limit(100, None), "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("folder"), "{e}");
    }

    #[cfg(unix)]
    #[test]
    fn a_device_streaming_without_end_is_refused_at_the_bound() {
        let e = read_text(Path::new("/dev/zero"), &DATA, "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("/dev/zero: line 1 is longer than 1 MB"), "{e}");
        assert!(e.contains("not a regular file"), "{e}");
        let e = read_text(Path::new("/dev/zero"), &SCENARIO, "x")
            .unwrap_err()
            .to_string();
        assert!(e.contains("more than 4 MB"), "{e}");
    }

    #[test]
    fn toml_errors_name_line_and_column_and_echo_little() {
        let text = format!("a = 1\nb = {}\n", "[".repeat(100_000));
        let e = toml::from_str::<toml::Table>(&text).unwrap_err();
        let m = toml_problem(&text, &e);
        assert!(m.starts_with("line 2, column "), "{m}");
        assert!(m.len() < 1_000, "{} bytes: {}", m.len(), &m[..200]);
        let e = toml::from_str::<toml::Table>("x = = 1").unwrap_err();
        let m = toml_problem("x = = 1", &e);
        assert!(m.starts_with("line 1, column 5: "), "{m}");
        assert!(m.ends_with("| x = = 1"), "{m}");
    }

    #[test]
    fn clip_keeps_short_text_and_counts_what_it_leaves_out() {
        assert_eq!(clip("abc"), "abc");
        let long = "é".repeat(200);
        let c = clip(&long);
        assert!(c.starts_with(&"é".repeat(ECHO_CHARS)), "{c}");
        assert!(
            c.ends_with(&format!("({} more bytes)", 2 * (200 - ECHO_CHARS))),
            "{c}"
        );
    }
}
