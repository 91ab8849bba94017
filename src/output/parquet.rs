//! The large tables (sweep, bifurcation, chaos map, basin, ride) as Parquet: the
//! CSV a writer of [`super::csv`] produced, column for column and row for
//! row, with each column's type fixed by its name (so every run of a
//! command has one schema, whatever its values): the text columns of
//! [`TEXT_COLUMNS`], the counts of [`INTEGER_COLUMNS`], and every other
//! column a 64-bit float. An empty field is a null. Values are those of the
//! CSV's text, so both files hold the same numbers (a float read from its
//! shortest round-trip text is the float that was written). Snappy
//! compression, which pandas, polars and pyarrow read by default.

use anyhow::{anyhow, bail, Context, Result};
use arrow_array::{ArrayRef, Float64Array, Int64Array, RecordBatch, StringArray};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;
use std::io::Write;
use std::sync::Arc;

/// Columns holding words: directions, classes, signs, starts, statuses.
pub const TEXT_COLUMNS: [&str; 7] = [
    "direction",
    "class",
    "exponent_sign",
    "start",
    "status",
    "converged",
    "comfort",
];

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

/// Rows converted at a time (one record batch).
const BATCH_ROWS: usize = 65_536;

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

/// The type of a column named `name` (see the module's header).
pub fn column_type(name: &str) -> DataType {
    if TEXT_COLUMNS.contains(&name) {
        DataType::Utf8
    } else if INTEGER_COLUMNS.contains(&name) {
        DataType::Int64
    } else {
        DataType::Float64
    }
}

/// The CSV `csv` (a header row, then rows) as a Parquet file on `out`.
/// A field that does not read as its column's type is refused with its row
/// and column, never written as a null.
pub fn csv_to_parquet(csv: &[u8], out: &mut dyn Write) -> Result<()> {
    let mut reader = csv::Reader::from_reader(csv);
    let names: Vec<String> = reader.headers()?.iter().map(String::from).collect();
    let schema = Arc::new(Schema::new(
        names
            .iter()
            .map(|n| Field::new(n, column_type(n), true))
            .collect::<Vec<_>>(),
    ));
    let props = WriterProperties::builder()
        .set_compression(Compression::SNAPPY)
        .set_key_value_metadata(Some(vec![KeyValue::new(
            "fullcar.version".into(),
            env!("CARGO_PKG_VERSION").to_string(),
        )]))
        .build();
    let mut bytes = Vec::new();
    let mut writer = ArrowWriter::try_new(&mut bytes, schema.clone(), Some(props))?;
    let mut rows: Vec<csv::StringRecord> = Vec::with_capacity(BATCH_ROWS);
    let mut first_row = 1usize;
    for record in reader.records() {
        rows.push(record?);
        if rows.len() == BATCH_ROWS {
            writer.write(&batch(&schema, &rows, first_row)?)?;
            first_row += rows.len();
            rows.clear();
        }
    }
    if !rows.is_empty() || first_row == 1 {
        writer.write(&batch(&schema, &rows, first_row)?)?;
    }
    writer.close()?;
    out.write_all(&bytes)?;
    Ok(())
}

/// One record batch of `rows`, the first of which is data row `first_row`.
fn batch(
    schema: &Arc<Schema>,
    rows: &[csv::StringRecord],
    first_row: usize,
) -> Result<RecordBatch> {
    let columns = schema
        .fields()
        .iter()
        .enumerate()
        .map(|(c, field)| column(field, c, rows, first_row))
        .collect::<Result<Vec<ArrayRef>>>()?;
    Ok(RecordBatch::try_new(schema.clone(), columns)?)
}

/// Column `c` of `rows` as an array of `field`'s type.
fn column(
    field: &Field,
    c: usize,
    rows: &[csv::StringRecord],
    first_row: usize,
) -> Result<ArrayRef> {
    let cell = |i: usize| rows[i].get(c).unwrap_or("");
    let bad = |i: usize, what: &str| {
        anyhow!(
            "row {}, column `{}`: {:?} is not {what}",
            first_row + i,
            field.name(),
            cell(i)
        )
    };
    let n = rows.len();
    Ok(match field.data_type() {
        DataType::Utf8 => Arc::new(StringArray::from_iter(
            (0..n).map(|i| Some(cell(i)).filter(|s| !s.is_empty())),
        )),
        DataType::Int64 => {
            let values = (0..n)
                .map(|i| match cell(i) {
                    "" => Ok(None),
                    s => s.parse::<i64>().map(Some).map_err(|_| bad(i, "an integer")),
                })
                .collect::<Result<Vec<_>>>()?;
            Arc::new(Int64Array::from(values))
        }
        DataType::Float64 => {
            let values = (0..n)
                .map(|i| match cell(i) {
                    "" => Ok(None),
                    s => s.parse::<f64>().map(Some).map_err(|_| bad(i, "a number")),
                })
                .collect::<Result<Vec<_>>>()?;
            Arc::new(Float64Array::from(values))
        }
        other => bail!("no column of type {other}"),
    })
}

/// Reads a Parquet file written by [`csv_to_parquet`] back into CSV text
/// with the same header and fields (floats in shortest round-trip form, as
/// [`super::csv::fmt_f64`] writes them; nulls empty): what the tests
/// compare, and a check any reader can repeat.
pub fn parquet_to_csv(path: &std::path::Path) -> Result<String> {
    use arrow_array::Array;
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let file =
        std::fs::File::open(path).with_context(|| format!("cannot open {}", path.display()))?;
    let builder = ParquetRecordBatchReaderBuilder::try_new(file)?;
    let mut out = csv::Writer::from_writer(Vec::new());
    out.write_record(builder.schema().fields().iter().map(|f| f.name().as_str()))?;
    for batch in builder.build()? {
        let batch = batch?;
        for row in 0..batch.num_rows() {
            let fields = batch.columns().iter().map(|col| {
                if col.is_null(row) {
                    return Ok(String::new());
                }
                let any = col.as_any();
                if let Some(a) = any.downcast_ref::<StringArray>() {
                    Ok(a.value(row).to_string())
                } else if let Some(a) = any.downcast_ref::<Int64Array>() {
                    Ok(a.value(row).to_string())
                } else if let Some(a) = any.downcast_ref::<Float64Array>() {
                    Ok(super::csv::fmt_f64(a.value(row)))
                } else {
                    Err(anyhow!(
                        "a column of type {} in {}",
                        col.data_type(),
                        path.display()
                    ))
                }
            });
            out.write_record(fields.collect::<Result<Vec<_>>>()?)?;
        }
    }
    Ok(String::from_utf8(out.into_inner()?)?)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table with every column type, nulls, and more rows than one batch
    /// holds reads back as the CSV it came from, with the declared types.
    #[test]
    fn a_table_reads_back_as_its_csv() {
        let mut csv = String::from("direction,frequency,class,periods,max_z_s,status\n");
        for i in 0..(BATCH_ROWS + 10) {
            let f = super::super::csv::fmt_f64(0.01 + i as f64 * 1e-3);
            let max = if i % 7 == 0 {
                String::new()
            } else {
                super::super::csv::fmt_f64(1.0 / (i + 1) as f64)
            };
            csv += &format!("up,{f},period-1,{},{max},ok\n", i % 400);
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
        let file = std::fs::File::open(&path).unwrap();
        let builder =
            parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
        let types: Vec<DataType> = builder
            .schema()
            .fields()
            .iter()
            .map(|f| f.data_type().clone())
            .collect();
        use DataType::*;
        assert_eq!(types, [Utf8, Float64, Utf8, Int64, Float64, Utf8]);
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
