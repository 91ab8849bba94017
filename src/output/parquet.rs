//! The large tables (sweep, bifurcation, chaos map, basin, ride) as Parquet:
//! the rows of a [`super::table::Table`] with the types its columns declare
//! (so every run of a command has one schema, whatever its values), the
//! fields' values as the CSV's text reads back (the invariant of
//! [`super::table`]), a null where the CSV field is empty. Snappy
//! compression, which pandas, polars and pyarrow read by default; row groups
//! of [`GROUP_ROWS`] rows.
//!
//! Written with the parquet crate's own column writers (no Arrow arrays in
//! between: the Arrow stack took a third of the project's build time and
//! gave these tables nothing the column writers do not).

use super::table::Field;
pub use super::table::{ColumnType, Schema, TableFormat};
use anyhow::{anyhow, Context, Result};
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::column::writer::ColumnWriter;
use parquet::data_type::ByteArray;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field as Read;
use parquet::schema::types::Type;
use std::io::Write;
use std::sync::Arc;

/// Rows per row group: a table of a million rows is 16 groups.
pub const GROUP_ROWS: usize = 65_536;

/// Writes a table that exists only as CSV text (merged shards) in `format`:
/// as it is, or as Parquet with the types of `schema` (the columns the run
/// that wrote it declared), each field read as its column's type and
/// refused, by row and column, where it does not read as one.
pub fn write_text(
    format: TableFormat,
    out: &mut dyn Write,
    csv: &[u8],
    schema: Option<&Schema>,
) -> Result<()> {
    match format {
        TableFormat::Csv => Ok(out.write_all(csv)?),
        TableFormat::Parquet => {
            let schema = schema.ok_or_else(|| {
                anyhow!("the table's column types are not known (shards written by an older fullcar); merge them to CSV")
            })?;
            text_to_parquet(csv, schema, out)
        }
    }
}

/// The CSV `csv` as Parquet with the types of `schema`, whose names must be
/// the CSV's header.
pub fn text_to_parquet(csv: &[u8], schema: &Schema, out: &mut dyn Write) -> Result<()> {
    let mut reader = csv::Reader::from_reader(csv);
    let names: Vec<&str> = reader.headers()?.iter().collect::<Vec<_>>();
    let declared: Vec<&str> = schema.iter().map(|c| c.0.as_str()).collect();
    if names != declared {
        return Err(anyhow!(
            "the table's header ({}) is not its declared columns ({})",
            names.join(","),
            declared.join(",")
        ));
    }
    let mut sink = Sink::new(schema, out)?;
    for (i, record) in reader.records().enumerate() {
        let record = record?;
        let fields = schema
            .iter()
            .enumerate()
            .map(|(c, (name, ty))| {
                let s = record.get(c).unwrap_or("");
                read_field(s, *ty).ok_or_else(|| {
                    anyhow!("row {}, column `{name}`: {s:?} is not {}", i + 1, what(*ty))
                })
            })
            .collect::<Result<Vec<_>>>()?;
        sink.push(&fields)?;
    }
    sink.finish()
}

fn what(ty: ColumnType) -> &'static str {
    match ty {
        ColumnType::Text => "text",
        ColumnType::Boolean => "true or false",
        ColumnType::Integer => "an integer",
        ColumnType::Float => "a number",
    }
}

/// A CSV field read as a `ty` field (empty: a null).
fn read_field(s: &str, ty: ColumnType) -> Option<Field> {
    if s.is_empty() {
        return Some(Field::Null);
    }
    Some(match ty {
        ColumnType::Text => Field::text(s.to_string()),
        ColumnType::Boolean => Field::Bool(s.parse().ok()?),
        ColumnType::Integer => Field::Int(s.parse().ok()?),
        ColumnType::Float => Field::Float(s.parse().ok()?),
    })
}

/// The nullable Parquet column `name` of type `ty`.
fn schema_field(name: &str, ty: ColumnType) -> Result<Arc<Type>> {
    let (physical, logical) = match ty {
        ColumnType::Text => (Physical::BYTE_ARRAY, Some(LogicalType::String)),
        ColumnType::Boolean => (Physical::BOOLEAN, None),
        ColumnType::Integer => (Physical::INT64, None),
        ColumnType::Float => (Physical::DOUBLE, None),
    };
    Ok(Arc::new(
        Type::primitive_type_builder(name, physical)
            .with_logical_type(logical)
            .with_repetition(Repetition::OPTIONAL)
            .build()?,
    ))
}

/// One column's values of the row group being gathered, and its
/// definition levels (0: null).
enum Values {
    Text(Vec<ByteArray>),
    Boolean(Vec<bool>),
    Integer(Vec<i64>),
    Float(Vec<f64>),
}

struct Buffer {
    name: String,
    ty: ColumnType,
    values: Values,
    levels: Vec<i16>,
}

impl Buffer {
    fn new(name: &str, ty: ColumnType) -> Self {
        let values = match ty {
            ColumnType::Text => Values::Text(Vec::new()),
            ColumnType::Boolean => Values::Boolean(Vec::new()),
            ColumnType::Integer => Values::Integer(Vec::new()),
            ColumnType::Float => Values::Float(Vec::new()),
        };
        Buffer {
            name: name.to_string(),
            ty,
            values,
            levels: Vec::new(),
        }
    }

    /// Adds `f`, refused where it is not of the column's type.
    fn push(&mut self, f: &Field, row: usize) -> Result<()> {
        let present = match (&mut self.values, f) {
            (_, Field::Null) => false,
            (Values::Text(v), Field::Text(s)) => {
                if !s.is_empty() {
                    v.push(ByteArray::from(s.as_ref()));
                }
                !s.is_empty()
            }
            (Values::Boolean(v), Field::Bool(b)) => {
                v.push(*b);
                true
            }
            (Values::Integer(v), Field::Int(i)) => {
                v.push(*i);
                true
            }
            (Values::Float(v), f @ (Field::Float(_) | Field::Digits(..))) => {
                v.push(f.float().unwrap_or(f64::NAN));
                true
            }
            (_, f) => {
                return Err(anyhow!(
                    "internal error: row {row}, column `{}` of type {:?} given {f:?}",
                    self.name,
                    self.ty
                ))
            }
        };
        self.levels.push(i16::from(present));
        Ok(())
    }

    fn write(&mut self, writer: &mut ColumnWriter<'_>) -> Result<()> {
        let l = Some(self.levels.as_slice());
        match (writer, &mut self.values) {
            (ColumnWriter::ByteArrayColumnWriter(w), Values::Text(v)) => {
                w.write_batch(v, l, None)?;
                v.clear();
            }
            (ColumnWriter::BoolColumnWriter(w), Values::Boolean(v)) => {
                w.write_batch(v, l, None)?;
                v.clear();
            }
            (ColumnWriter::Int64ColumnWriter(w), Values::Integer(v)) => {
                w.write_batch(v, l, None)?;
                v.clear();
            }
            (ColumnWriter::DoubleColumnWriter(w), Values::Float(v)) => {
                w.write_batch(v, l, None)?;
                v.clear();
            }
            _ => return Err(anyhow!("no writer for column `{}`", self.name)),
        }
        self.levels.clear();
        Ok(())
    }
}

/// A Parquet file being written row by row: rows are gathered by column
/// and written a row group at a time; [`Sink::finish`] writes the rest,
/// the footer, and the file's bytes onto `out`.
pub struct Sink<'w> {
    writer: SerializedFileWriter<Vec<u8>>,
    columns: Vec<Buffer>,
    rows: usize,
    written: usize,
    out: &'w mut dyn Write,
}

impl<'w> Sink<'w> {
    /// A file of the columns of `schema`.
    pub fn new(schema: &Schema, out: &'w mut dyn Write) -> Result<Self> {
        let fields = schema
            .iter()
            .map(|(n, t)| schema_field(n, *t))
            .collect::<Result<Vec<_>>>()?;
        let root = Arc::new(
            Type::group_type_builder("schema")
                .with_fields(fields)
                .build()?,
        );
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_key_value_metadata(Some(vec![KeyValue::new(
                "fullcar.version".into(),
                env!("CARGO_PKG_VERSION").to_string(),
            )]))
            .build();
        Ok(Sink {
            writer: SerializedFileWriter::new(Vec::new(), root, Arc::new(props))?,
            columns: schema.iter().map(|(n, t)| Buffer::new(n, *t)).collect(),
            rows: 0,
            written: 0,
            out,
        })
    }

    /// Adds one row (a field per column).
    pub fn push(&mut self, fields: &[Field]) -> Result<()> {
        if fields.len() != self.columns.len() {
            return Err(anyhow!(
                "internal error: a row of {} fields for {} columns",
                fields.len(),
                self.columns.len()
            ));
        }
        let row = self.written + self.rows + 1;
        for (c, f) in self.columns.iter_mut().zip(fields) {
            c.push(f, row)?;
        }
        self.rows += 1;
        if self.rows == GROUP_ROWS {
            self.flush_group()?;
        }
        Ok(())
    }

    fn flush_group(&mut self) -> Result<()> {
        let mut group = self.writer.next_row_group()?;
        let mut c = 0;
        while let Some(mut column) = group.next_column()? {
            self.columns[c].write(column.untyped())?;
            column.close()?;
            c += 1;
        }
        group.close()?;
        self.written += self.rows;
        self.rows = 0;
        Ok(())
    }

    /// Writes the rows still held, the footer, and the file onto `out`.
    pub fn finish(mut self) -> Result<()> {
        if self.rows > 0 {
            self.flush_group()?;
        }
        let bytes = self.writer.into_inner()?;
        self.out.write_all(&bytes)?;
        Ok(())
    }
}

/// The columns of a Parquet file and their types, as its table declared
/// them (what the tests check).
pub fn parquet_columns(path: &std::path::Path) -> Result<Vec<(String, ColumnType)>> {
    let reader = open(path)?;
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    schema
        .columns()
        .iter()
        .map(|c| {
            let ty = match (c.physical_type(), c.logical_type_ref()) {
                (Physical::BYTE_ARRAY, Some(LogicalType::String)) => ColumnType::Text,
                (Physical::BOOLEAN, None) => ColumnType::Boolean,
                (Physical::INT64, None) => ColumnType::Integer,
                (Physical::DOUBLE, None) => ColumnType::Float,
                (p, l) => {
                    return Err(anyhow!(
                        "column `{}` of {} is of type {p}{}",
                        c.name(),
                        path.display(),
                        l.map(|l| format!(" ({l:?})")).unwrap_or_default()
                    ))
                }
            };
            Ok((c.name().to_string(), ty))
        })
        .collect()
}

fn open(path: &std::path::Path) -> Result<SerializedFileReader<std::fs::File>> {
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    SerializedFileReader::new(file).with_context(|| format!("cannot read {}", path.display()))
}

/// Reads a Parquet file written by [`Sink`] back into CSV text
/// with the same header and fields (floats in shortest round-trip form, as
/// [`super::csv::fmt_f64`] writes them; nulls empty): what the tests
/// compare, and a check any reader can repeat.
pub fn parquet_to_csv(path: &std::path::Path) -> Result<String> {
    let names: Vec<String> = parquet_columns(path)?.into_iter().map(|c| c.0).collect();
    let reader = open(path)?;
    let mut out = csv::Writer::from_writer(Vec::new());
    out.write_record(&names)?;
    for row in reader.get_row_iter(None)? {
        let row = row?;
        let fields = row.get_column_iter().map(|(name, field)| match field {
            Read::Null => Ok(String::new()),
            Read::Str(s) => Ok(s.clone()),
            Read::Bool(b) => Ok(b.to_string()),
            Read::Long(i) => Ok(i.to_string()),
            Read::Double(x) => Ok(super::csv::fmt_f64(*x)),
            other => Err(anyhow!(
                "column `{name}` of {} holds {other:?}",
                path.display()
            )),
        });
        out.write_record(fields.collect::<Result<Vec<_>>>()?)?;
    }
    Ok(String::from_utf8(out.into_inner()?)?)
}

#[cfg(test)]
mod tests {
    use super::super::table::Table;
    use super::*;
    use crate::ensemble::Precision;

    type Row = (usize, Option<f64>, Option<bool>);

    /// A table with every column type, nulls, f32 digits and more rows than
    /// one row group holds.
    fn table() -> Table<'static, Row> {
        use ColumnType::*;
        Table::new()
            .col("direction", Text, |_| Field::text("up"))
            .col("frequency", Float, |r: &Row| {
                Field::Float(0.01 + r.0 as f64 * 1e-3)
            })
            .col("class", Text, |r: &Row| {
                Field::text(if r.0.is_multiple_of(5) {
                    ""
                } else {
                    "period-1"
                })
            })
            .col("periods", Integer, |r: &Row| Field::count(r.0 % 400))
            .col("max_z_s", Float, |r: &Row| Field::opt(r.1))
            .col("z_s", Float, |r: &Row| {
                Field::Digits(f64::from(1.0f32 / (r.0 + 3) as f32), Precision::F32)
            })
            .col("converged", Boolean, |r: &Row| {
                r.2.map_or(Field::Null, Field::Bool)
            })
    }

    fn rows() -> Vec<Row> {
        (0..GROUP_ROWS + 10)
            .map(|i| {
                let max = (i % 7 != 0).then(|| 1.0 / (i + 1) as f64);
                (i, max, [Some(true), Some(false), None][i % 3])
            })
            .collect()
    }

    /// The spec's Parquet reads back as the spec's CSV, with the declared
    /// types, and is byte for byte the file its CSV text gives under the
    /// same schema (the module's invariant: a value is what its text reads).
    #[test]
    fn a_table_reads_back_as_its_csv() {
        let (t, rows) = (table(), rows());
        let mut csv = Vec::new();
        t.write(TableFormat::Csv, &mut csv, &rows).unwrap();
        let mut bytes = Vec::new();
        t.write(TableFormat::Parquet, &mut bytes, &rows).unwrap();
        assert!(bytes.starts_with(b"PAR1") && bytes.ends_with(b"PAR1"));
        let mut from_text = Vec::new();
        write_text(
            TableFormat::Parquet,
            &mut from_text,
            &csv,
            Some(&t.schema()),
        )
        .unwrap();
        assert!(bytes == from_text, "the typed and the text path differ");
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(
            parquet_to_csv(&path).unwrap(),
            String::from_utf8(csv).unwrap()
        );
        assert_eq!(parquet_columns(&path).unwrap(), t.schema());
    }

    /// A field that is not its column's type is refused by row and column,
    /// and so is a header that is not the declared columns.
    #[test]
    fn a_field_of_the_wrong_type_is_refused() {
        let schema: Schema = vec![
            ("frequency".into(), ColumnType::Float),
            ("periods".into(), ColumnType::Integer),
        ];
        let parquet = |csv: &[u8]| text_to_parquet(csv, &schema, &mut Vec::new()).unwrap_err();
        let err = parquet(b"frequency,periods\n3.2,4\nx,5\n");
        assert!(
            err.to_string().contains("row 2, column `frequency`"),
            "{err}"
        );
        let err = parquet(b"frequency,periods\n3.2,4.5\n");
        assert!(err.to_string().contains("`periods`"), "{err}");
        let err = parquet(b"periods,frequency\n4,3.2\n");
        assert!(
            err.to_string().contains("not its declared columns"),
            "{err}"
        );
        let err = write_text(TableFormat::Parquet, &mut Vec::new(), b"a\n1\n", None).unwrap_err();
        assert!(err.to_string().contains("merge them to CSV"), "{err}");
        let typed: Table<()> = Table::new().col("n", ColumnType::Integer, |_| Field::Float(1.0));
        let err = typed
            .write(TableFormat::Parquet, &mut Vec::new(), &[()])
            .unwrap_err();
        assert!(err.to_string().contains("column `n`"), "{err}");
    }

    /// A header without rows is a table without rows, not an error.
    #[test]
    fn an_empty_table_keeps_its_columns() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.parquet");
        let mut bytes = Vec::new();
        let empty: Vec<Row> = Vec::new();
        table()
            .write(TableFormat::Parquet, &mut bytes, &empty)
            .unwrap();
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(
            parquet_to_csv(&path).unwrap(),
            "direction,frequency,class,periods,max_z_s,z_s,converged\n"
        );
    }
}
