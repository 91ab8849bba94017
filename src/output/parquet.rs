//! The large tables (sweep, bifurcation, chaos map, basin, ride) as Parquet: the
//! CSV a writer of [`super::csv`] produced, column for column and row for
//! row, with each column's type fixed by its name (so every run of a
//! command has one schema, whatever its values): the text columns of
//! [`TEXT_COLUMNS`], the flags of [`BOOLEAN_COLUMNS`], the counts of
//! [`INTEGER_COLUMNS`], and every other column a 64-bit float. An empty
//! field is a null. Values are those of the CSV's text, so both files hold
//! the same numbers (a float read from its shortest round-trip text is the
//! float that was written). Snappy compression, which pandas, polars and
//! pyarrow read by default.
//!
//! Written with the parquet crate's own column writers (no Arrow arrays in
//! between: the Arrow stack took a third of the project's build time and
//! gave these tables nothing the column writers do not).

use anyhow::{anyhow, Context, Result};
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::column::writer::ColumnWriter;
use parquet::data_type::ByteArray;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::record::Field;
use parquet::schema::types::Type;
use std::io::Write;
use std::sync::Arc;

/// Columns holding words: directions, classes, signs, starts, statuses.
pub const TEXT_COLUMNS: [&str; 6] = [
    "direction",
    "class",
    "exponent_sign",
    "start",
    "status",
    "comfort",
];

/// Columns holding `true` or `false`.
pub const BOOLEAN_COLUMNS: [&str; 1] = ["converged"];

/// Columns holding counts and indices.
pub const INTEGER_COLUMNS: [&str; 8] = [
    "periods",
    "k",
    "attractor",
    "period",
    "realization",
    "seed",
    "steps",
    "members",
];

/// Rows per row group: a table of a million rows is 16 groups, each
/// converted from its CSV rows at once.
const GROUP_ROWS: usize = 65_536;

/// The table formats of `--format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TableFormat {
    /// Comma-separated text.
    Csv,
    /// Apache Parquet.
    Parquet,
}

impl TableFormat {
    /// The file extension of the format.
    pub fn extension(self) -> &'static str {
        match self {
            TableFormat::Csv => "csv",
            TableFormat::Parquet => "parquet",
        }
    }
}

/// Writes a table in `format`: `fill` writes its CSV, which is either
/// passed straight to `out` or converted to Parquet ([`csv_to_parquet`]).
pub fn write_table(
    format: TableFormat,
    out: &mut dyn Write,
    fill: impl FnOnce(&mut dyn Write) -> Result<()>,
) -> Result<()> {
    match format {
        TableFormat::Csv => fill(out),
        TableFormat::Parquet => {
            let mut csv = Vec::new();
            fill(&mut csv)?;
            csv_to_parquet(&csv, out)
        }
    }
}

/// The type of a Parquet column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnType {
    /// UTF-8 text.
    Text,
    /// A boolean.
    Boolean,
    /// A 64-bit signed integer.
    Integer,
    /// A 64-bit float.
    Float,
}

/// The type of a column named `name` (see the module's header).
pub fn column_type(name: &str) -> ColumnType {
    if TEXT_COLUMNS.contains(&name) {
        ColumnType::Text
    } else if BOOLEAN_COLUMNS.contains(&name) {
        ColumnType::Boolean
    } else if INTEGER_COLUMNS.contains(&name) {
        ColumnType::Integer
    } else {
        ColumnType::Float
    }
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

/// The CSV `csv` (a header row, then rows) as a Parquet file on `out`.
/// A field that does not read as its column's type is refused with its row
/// and column, never written as a null.
pub fn csv_to_parquet(csv: &[u8], out: &mut dyn Write) -> Result<()> {
    let mut reader = csv::Reader::from_reader(csv);
    let names: Vec<String> = reader.headers()?.iter().map(String::from).collect();
    let types: Vec<ColumnType> = names.iter().map(|n| column_type(n)).collect();
    let fields = names
        .iter()
        .zip(&types)
        .map(|(n, &t)| schema_field(n, t))
        .collect::<Result<Vec<_>>>()?;
    let schema = Arc::new(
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
    let mut bytes = Vec::new();
    let mut writer = SerializedFileWriter::new(&mut bytes, schema, Arc::new(props))?;
    let mut rows: Vec<csv::StringRecord> = Vec::new();
    let mut first_row = 1usize;
    let mut records = reader.records();
    loop {
        let record = records.next().transpose()?;
        let end = record.is_none();
        rows.extend(record);
        if rows.len() == GROUP_ROWS || (end && !rows.is_empty()) {
            let mut group = writer.next_row_group()?;
            let mut c = 0;
            while let Some(mut column) = group.next_column()? {
                let at = Cell {
                    rows: &rows,
                    c,
                    name: &names[c],
                    first_row,
                };
                write_column(column.untyped(), &at)?;
                column.close()?;
                c += 1;
            }
            group.close()?;
            first_row += rows.len();
            rows.clear();
        }
        if end {
            break;
        }
    }
    writer.close()?;
    out.write_all(&bytes)?;
    Ok(())
}

/// Column `c` of a row group's rows, for the writers and their refusals.
struct Cell<'a> {
    rows: &'a [csv::StringRecord],
    c: usize,
    name: &'a str,
    first_row: usize,
}

impl Cell<'_> {
    fn text(&self, i: usize) -> &str {
        self.rows[i].get(self.c).unwrap_or("")
    }

    /// The column's non-empty fields parsed by `parse` (refused as not
    /// `what`, by row and column) and the definition levels (0: null).
    fn values<T>(
        &self,
        what: &str,
        parse: impl Fn(&str) -> Option<T>,
    ) -> Result<(Vec<T>, Vec<i16>)> {
        let mut values = Vec::with_capacity(self.rows.len());
        let mut levels = Vec::with_capacity(self.rows.len());
        for i in 0..self.rows.len() {
            let s = self.text(i);
            if s.is_empty() {
                levels.push(0);
                continue;
            }
            let v = parse(s).ok_or_else(|| {
                anyhow!(
                    "row {}, column `{}`: {s:?} is not {what}",
                    self.first_row + i,
                    self.name
                )
            })?;
            values.push(v);
            levels.push(1);
        }
        Ok((values, levels))
    }
}

/// Writes one column of a row group with the writer of its type.
fn write_column(writer: &mut ColumnWriter<'_>, cell: &Cell) -> Result<()> {
    match writer {
        ColumnWriter::ByteArrayColumnWriter(w) => {
            let (v, l) = cell.values("text", |s| Some(ByteArray::from(s)))?;
            w.write_batch(&v, Some(&l), None)?;
        }
        ColumnWriter::BoolColumnWriter(w) => {
            let (v, l) = cell.values("true or false", |s| s.parse::<bool>().ok())?;
            w.write_batch(&v, Some(&l), None)?;
        }
        ColumnWriter::Int64ColumnWriter(w) => {
            let (v, l) = cell.values("an integer", |s| s.parse::<i64>().ok())?;
            w.write_batch(&v, Some(&l), None)?;
        }
        ColumnWriter::DoubleColumnWriter(w) => {
            let (v, l) = cell.values("a number", |s| s.parse::<f64>().ok())?;
            w.write_batch(&v, Some(&l), None)?;
        }
        _ => return Err(anyhow!("no writer for column `{}`", cell.name)),
    }
    Ok(())
}

/// The columns of a Parquet file and their types, as [`csv_to_parquet`]
/// declares them (what the tests check).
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

/// Reads a Parquet file written by [`csv_to_parquet`] back into CSV text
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
            Field::Null => Ok(String::new()),
            Field::Str(s) => Ok(s.clone()),
            Field::Bool(b) => Ok(b.to_string()),
            Field::Long(i) => Ok(i.to_string()),
            Field::Double(x) => Ok(super::csv::fmt_f64(*x)),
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
    use super::*;

    /// A table with every column type, nulls, and more rows than one row group
    /// holds reads back as the CSV it came from, with the declared types.
    #[test]
    fn a_table_reads_back_as_its_csv() {
        let mut csv = String::from("direction,frequency,class,periods,max_z_s,status,converged\n");
        for i in 0..(GROUP_ROWS + 10) {
            let f = super::super::csv::fmt_f64(0.01 + i as f64 * 1e-3);
            let max = if i % 7 == 0 {
                String::new()
            } else {
                super::super::csv::fmt_f64(1.0 / (i + 1) as f64)
            };
            let flag = ["true", "false", ""][i % 3];
            csv += &format!("up,{f},period-1,{},{max},ok,{flag}\n", i % 400);
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.parquet");
        let mut bytes = Vec::new();
        write_table(TableFormat::Parquet, &mut bytes, |w| {
            Ok(w.write_all(csv.as_bytes())?)
        })
        .unwrap();
        assert!(bytes.starts_with(b"PAR1") && bytes.ends_with(b"PAR1"));
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(parquet_to_csv(&path).unwrap(), csv);
        let types: Vec<ColumnType> = parquet_columns(&path)
            .unwrap()
            .into_iter()
            .map(|c| c.1)
            .collect();
        use ColumnType::*;
        assert_eq!(types, [Text, Float, Text, Integer, Float, Text, Boolean]);
    }

    /// A field that is not its column's type is refused by row and column.
    #[test]
    fn a_field_of_the_wrong_type_is_refused() {
        let err = csv_to_parquet(b"frequency,periods\n3.2,4\nx,5\n", &mut Vec::new()).unwrap_err();
        assert!(
            err.to_string().contains("row 2, column `frequency`"),
            "{err}"
        );
        let err = csv_to_parquet(b"frequency,periods\n3.2,4.5\n", &mut Vec::new()).unwrap_err();
        assert!(err.to_string().contains("`periods`"), "{err}");
    }

    /// A header without rows is a table without rows, not an error.
    #[test]
    fn an_empty_table_keeps_its_columns() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.parquet");
        let mut bytes = Vec::new();
        csv_to_parquet(b"frequency,class\n", &mut bytes).unwrap();
        std::fs::write(&path, &bytes).unwrap();
        assert_eq!(parquet_to_csv(&path).unwrap(), "frequency,class\n");
    }
}
