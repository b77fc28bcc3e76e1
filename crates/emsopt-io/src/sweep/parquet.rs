//! `results.parquet`: the joined table of `results.csv` as typed columns, written one row
//! group at a time (the `parquet` crate of Apache Arrow's Rust implementation, without
//! Arrow: its column writers take plain vectors, and the crate builds in about 40 s
//! where Arrow's would add several minutes to every build).
//!
//! A column's type is what its values are over the whole table ([`Kind::join`]): all
//! booleans `BOOLEAN`, all integers `INT64`, numbers `DOUBLE`, anything else (a string, a
//! mix, a list) UTF-8 text, as the CSV writes it. `point_index` and `point` are required;
//! every other column is optional, null where the CSV cell is empty. Snappy-compressed,
//! dictionary-encoded where it pays.

use crate::error::{Error, Result};
use parquet::basic::{Compression, ConvertedType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use serde_json::Value;
use std::sync::Arc;

/// Rows a row group holds: buffered in memory (about 1 kB a row) before it is written.
pub const ROW_GROUP_ROWS: usize = 8192;

/// What the values of a column are.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Kind {
    /// No value seen (every cell empty): written as an optional text column of nulls.
    #[default]
    Null,
    /// `true` or `false`.
    Bool,
    /// Integers that fit `i64`.
    Int,
    /// Numbers (integers among them).
    Float,
    /// Text: strings, lists, objects, or a mix of kinds, as the CSV cell.
    Text,
}

impl Kind {
    /// The kind of one value.
    pub fn of(v: &Value) -> Kind {
        match v {
            Value::Null => Kind::Null,
            Value::Bool(_) => Kind::Bool,
            Value::Number(n) if n.is_i64() => Kind::Int,
            Value::Number(n) if n.is_f64() => Kind::Float,
            _ => Kind::Text,
        }
    }

    /// The kind of a column holding values of both kinds.
    pub fn join(self, other: Kind) -> Kind {
        use Kind::*;
        match (self, other) {
            (a, b) if a == b => a,
            (Null, k) | (k, Null) => k,
            (Int, Float) | (Float, Int) => Float,
            _ => Text,
        }
    }
}

/// A CSV cell of `results.csv`: empty for null, a string as it is, anything else as JSON.
pub fn cell_text(v: &Value) -> String {
    match v {
        Value::Null => String::new(),
        Value::String(s) => s.clone(),
        v => v.to_string(),
    }
}

enum Values {
    Bool(Vec<bool>),
    Int(Vec<i64>),
    Float(Vec<f64>),
    Text(Vec<ByteArray>),
}

struct Column {
    required: bool,
    values: Values,
    /// Definition levels (1 a value, 0 a null) of an optional column.
    defs: Vec<i16>,
}

/// A Parquet file being written, row by row.
pub struct ParquetTable<W: std::io::Write + Send> {
    writer: SerializedFileWriter<W>,
    columns: Vec<Column>,
    rows: usize,
    label: String,
}

fn fail(label: &str) -> impl Fn(parquet::errors::ParquetError) -> Error + '_ {
    move |e| Error::Scenario {
        path: label.to_string(),
        problem: format!("cannot write the Parquet file: {e}"),
    }
}

impl<W: std::io::Write + Send> ParquetTable<W> {
    /// A table of the columns `head` of `kinds` into `out`; the first `required` columns
    /// have a value in every row. `label` names the file in errors.
    pub fn new(
        out: W,
        head: &[String],
        kinds: &[Kind],
        required: usize,
        label: &str,
    ) -> Result<Self> {
        let err = fail(label);
        let mut fields = Vec::with_capacity(head.len());
        let mut columns = Vec::with_capacity(head.len());
        for (i, (name, &kind)) in head.iter().zip(kinds).enumerate() {
            let req = i < required;
            let (physical, converted, values) = match kind {
                Kind::Bool => (Physical::BOOLEAN, ConvertedType::NONE, Values::Bool(vec![])),
                Kind::Int => (Physical::INT64, ConvertedType::NONE, Values::Int(vec![])),
                Kind::Float => (Physical::DOUBLE, ConvertedType::NONE, Values::Float(vec![])),
                Kind::Null | Kind::Text => (
                    Physical::BYTE_ARRAY,
                    ConvertedType::UTF8,
                    Values::Text(vec![]),
                ),
            };
            let field = Type::primitive_type_builder(name, physical)
                .with_repetition(if req {
                    Repetition::REQUIRED
                } else {
                    Repetition::OPTIONAL
                })
                .with_converted_type(converted)
                .build()
                .map_err(&err)?;
            fields.push(Arc::new(field));
            columns.push(Column {
                required: req,
                values,
                defs: Vec::new(),
            });
        }
        let schema = Type::group_type_builder("sweep_results")
            .with_fields(fields)
            .build()
            .map_err(&err)?;
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_created_by(format!("emsopt {}", env!("CARGO_PKG_VERSION")))
            .build();
        let writer =
            SerializedFileWriter::new(out, Arc::new(schema), Arc::new(props)).map_err(&err)?;
        Ok(ParquetTable {
            writer,
            columns,
            rows: 0,
            label: label.to_string(),
        })
    }

    /// Adds a row: one value per column, of the column's kind or null.
    pub fn push(&mut self, row: &[Value]) -> Result<()> {
        for (c, v) in self.columns.iter_mut().zip(row) {
            let pushed = match (&mut c.values, v) {
                (_, Value::Null) => false,
                (Values::Bool(x), v) => v.as_bool().map(|b| x.push(b)).is_some(),
                (Values::Int(x), v) => v.as_i64().map(|i| x.push(i)).is_some(),
                (Values::Float(x), v) => v.as_f64().map(|f| x.push(f)).is_some(),
                (Values::Text(x), v) => {
                    x.push(ByteArray::from(cell_text(v).into_bytes()));
                    true
                }
            };
            if c.required && !pushed {
                return Err(Error::Scenario {
                    path: self.label.clone(),
                    problem: format!("a required column has no value in row {}", self.rows),
                });
            }
            if !c.required {
                c.defs.push(i16::from(pushed));
            }
        }
        self.rows += 1;
        if self.rows.is_multiple_of(ROW_GROUP_ROWS) {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<()> {
        let err = fail(&self.label);
        let mut group = self.writer.next_row_group().map_err(&err)?;
        for c in &mut self.columns {
            let Some(mut w) = group.next_column().map_err(&err)? else {
                break;
            };
            let defs = (!c.required).then_some(c.defs.as_slice());
            match &mut c.values {
                Values::Bool(x) => w.typed::<BoolType>().write_batch(x, defs, None),
                Values::Int(x) => w.typed::<Int64Type>().write_batch(x, defs, None),
                Values::Float(x) => w.typed::<DoubleType>().write_batch(x, defs, None),
                Values::Text(x) => w.typed::<ByteArrayType>().write_batch(x, defs, None),
            }
            .map_err(&err)?;
            w.close().map_err(&err)?;
            match &mut c.values {
                Values::Bool(x) => x.clear(),
                Values::Int(x) => x.clear(),
                Values::Float(x) => x.clear(),
                Values::Text(x) => x.clear(),
            }
            c.defs.clear();
        }
        group.close().map_err(&err)?;
        Ok(())
    }

    /// Writes the last row group and the footer, and gives the writer back.
    pub fn finish(mut self) -> Result<W> {
        // A table of no rows is a file of no row groups.
        if !self.rows.is_multiple_of(ROW_GROUP_ROWS) {
            self.flush()?;
        }
        let err = fail(&self.label);
        self.writer.into_inner().map_err(&err)
    }
}
