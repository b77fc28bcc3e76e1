//! Reading numeric CSV files with errors that name the file, the line, the column and
//! the value.

use crate::error::{Error, Result};

/// A CSV file read into memory: headers and rows with their line numbers.
#[derive(Debug, Clone)]
pub struct CsvFile {
    /// Label used in errors (a path or `bundled:NAME`).
    pub label: String,
    headers: Vec<String>,
    rows: Vec<(u64, Vec<String>)>,
}

/// Largest data file read, bytes (256 MB): far above any cycle or map, checked before
/// reading.
pub const MAX_FILE_BYTES: u64 = 256_000_000;

impl CsvFile {
    /// Parses CSV text. Lines starting with `#` are comments.
    pub fn parse(label: &str, text: &str) -> Result<Self> {
        let mut rdr = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text.as_bytes());
        let bad = |line: u64, problem: String| Error::Csv {
            path: label.to_string(),
            line,
            problem,
        };
        let headers: Vec<String> = rdr
            .headers()
            .map_err(|e| bad(1, format!("cannot read the header: {e}")))?
            .iter()
            .map(|h| h.to_string())
            .collect();
        if headers.is_empty() || headers.iter().all(|h| h.is_empty()) {
            return Err(bad(1, "the file is empty: a header line is needed".into()));
        }
        let mut rows = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                bad(line, format!("malformed CSV: {e}"))
            })?;
            let line = rec.position().map_or(0, |p| p.line());
            if rec.iter().all(|f| f.is_empty()) {
                continue;
            }
            if rec.len() != headers.len() {
                return Err(bad(
                    line,
                    format!(
                        "{} fields but the header has {} ({})",
                        rec.len(),
                        headers.len(),
                        headers.join(",")
                    ),
                ));
            }
            rows.push((line, rec.iter().map(|f| f.to_string()).collect()));
        }
        if rows.is_empty() {
            return Err(bad(2, "no data rows".into()));
        }
        Ok(CsvFile {
            label: label.to_string(),
            headers,
            rows,
        })
    }

    /// Reads and parses a file.
    pub fn read(path: &std::path::Path) -> Result<Self> {
        let label = path.display().to_string();
        if let Ok(m) = std::fs::metadata(path) {
            if m.len() > MAX_FILE_BYTES {
                return Err(Error::Csv {
                    path: label,
                    line: 0,
                    problem: format!(
                        "the file has {:.0} MB; a data file may have at most {} MB (a million-row cycle takes about 20 MB)",
                        m.len() as f64 / 1e6,
                        MAX_FILE_BYTES / 1_000_000
                    ),
                });
            }
        }
        let text = std::fs::read_to_string(path).map_err(|cause| Error::Io {
            path: label.clone(),
            action: "cannot read",
            cause,
        })?;
        Self::parse(&label, &text)
    }

    /// The header's column names, in order.
    pub fn headers(&self) -> &[String] {
        &self.headers
    }

    /// Index of the first header equal (ignoring case) to one of `names`.
    pub fn column(&self, names: &[&str]) -> Option<usize> {
        names
            .iter()
            .find_map(|n| self.headers.iter().position(|h| h.eq_ignore_ascii_case(n)))
    }

    /// Index of the first header starting (ignoring case) with `prefix`.
    pub fn column_starting(&self, prefix: &str) -> Option<usize> {
        self.headers.iter().position(|h| {
            h.to_ascii_lowercase()
                .starts_with(&prefix.to_ascii_lowercase())
        })
    }

    /// Like [`CsvFile::column`] but an error naming the expected columns if absent.
    pub fn require(&self, names: &[&str]) -> Result<usize> {
        self.column(names).ok_or_else(|| Error::Csv {
            path: self.label.clone(),
            line: 1,
            problem: format!(
                "missing column {}; the header has: {}",
                names
                    .iter()
                    .map(|n| format!("'{n}'"))
                    .collect::<Vec<_>>()
                    .join(" or "),
                self.headers.join(",")
            ),
        })
    }

    /// Header of column `c`.
    pub fn header(&self, c: usize) -> &str {
        &self.headers[c]
    }

    /// Number of data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// True when there are no rows (never, after `parse`).
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Line number of row `r`.
    pub fn line(&self, r: usize) -> u64 {
        self.rows[r].0
    }

    /// Column `c` as finite numbers.
    pub fn numbers(&self, c: usize) -> Result<Vec<f64>> {
        self.rows
            .iter()
            .map(|(line, rec)| {
                let cell = &rec[c];
                match cell.parse::<f64>() {
                    Ok(v) if v.is_finite() => Ok(v),
                    _ => Err(Error::Csv {
                        path: self.label.clone(),
                        line: *line,
                        problem: format!(
                            "column '{}': '{}' is not a finite number",
                            self.headers[c], cell
                        ),
                    }),
                }
            })
            .collect()
    }

    /// The text of row `r`, column `c`.
    pub fn cell(&self, r: usize, c: usize) -> &str {
        &self.rows[r].1[c]
    }

    /// An error at row `r`.
    pub fn error_at(&self, r: usize, problem: String) -> Error {
        Error::Csv {
            path: self.label.clone(),
            line: self.line(r),
            problem,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_line_column_value() {
        let f = CsvFile::parse("x.csv", "a,b\n1,2\n3,zz\n").unwrap();
        let e = f.numbers(1).unwrap_err().to_string();
        assert_eq!(e, "x.csv:3: column 'b': 'zz' is not a finite number");
        let e = f.numbers(0).unwrap();
        assert_eq!(e, vec![1.0, 3.0]);
        let e = f
            .require(&["speed_kmh", "speed_mps"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("missing column 'speed_kmh' or 'speed_mps'"),
            "{e}"
        );
        let e = CsvFile::parse("y.csv", "a,b\n1\n").unwrap_err().to_string();
        assert!(e.starts_with("y.csv:2:"), "{e}");
        assert!(CsvFile::parse("z.csv", "").is_err());
        let e = CsvFile::parse("n.csv", "a\nNaN\n")
            .unwrap()
            .numbers(0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("'NaN' is not a finite number"), "{e}");
    }
}
