//! One column spec per table: each column's name, its type and how a row
//! gives its field. The same spec writes the table as CSV (the field's text)
//! and as Parquet (the field's typed value, through `output::parquet`), so
//! the two files can never disagree on a column, its type or its order, and
//! a column's type is the one its table declares, not guessed from its
//! name.
//!
//! Invariant: a Parquet value is the value its CSV text reads back as. A
//! float is written in shortest round-trip form, so it reads back as
//! itself; an f32 result ([`Field::Digits`] with f32) is written with an
//! f32's digits and stored as the f64 those digits read as; an empty CSV
//! field is a Parquet null.

use crate::ensemble::Precision;
use anyhow::Result;
use std::borrow::Cow;
use std::io::Write;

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

/// The type of a column.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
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

/// A table's columns and their types, in order.
pub type Schema = Vec<(String, ColumnType)>;

/// One field of a row.
#[derive(Debug, Clone, PartialEq)]
pub enum Field {
    /// No value: an empty CSV field, a Parquet null.
    Null,
    /// Text (empty text is a null, as in the CSV).
    Text(Cow<'static, str>),
    /// A flag.
    Bool(bool),
    /// A count or an index.
    Int(i64),
    /// A float, in shortest round-trip form.
    Float(f64),
    /// A value an engine of this precision computed, with its digits.
    Digits(f64, Precision),
}

impl Field {
    /// A float, or a null where there is none or it is not finite.
    pub fn opt(v: Option<f64>) -> Field {
        v.filter(|x| x.is_finite())
            .map_or(Field::Null, Field::Float)
    }

    /// A count: an integer, or (past i64) its text, which the CSV writes
    /// as it is and an integer column of a Parquet file refuses.
    pub fn count<N: TryInto<i64> + ToString + Copy>(n: N) -> Field {
        n.try_into()
            .map_or_else(|_| Field::text(n.to_string()), Field::Int)
    }

    /// Text owned by the row.
    pub fn text(s: impl Into<Cow<'static, str>>) -> Field {
        Field::Text(s.into())
    }

    /// The field's CSV text.
    pub fn csv(&self) -> Cow<'_, str> {
        match self {
            Field::Null => Cow::Borrowed(""),
            Field::Text(s) => Cow::Borrowed(s),
            Field::Bool(b) => Cow::Borrowed(if *b { "true" } else { "false" }),
            Field::Int(i) => Cow::Owned(i.to_string()),
            Field::Float(v) => Cow::Owned(super::csv::fmt_f64(*v)),
            Field::Digits(v, p) => Cow::Owned(super::csv::fmt_value(*v, *p)),
        }
    }

    /// The float a reader of the CSV text gets (see the module's invariant).
    pub fn float(&self) -> Option<f64> {
        match self {
            Field::Float(v) | Field::Digits(v, Precision::F64) => Some(canonical(*v)),
            Field::Digits(_, Precision::F32) => self.csv().parse().ok(),
            _ => None,
        }
    }
}

/// One NaN for every NaN: the CSV's "NaN" reads back as this one.
fn canonical(v: f64) -> f64 {
    if v.is_nan() {
        f64::NAN
    } else {
        v
    }
}

type Getter<'a, R> = Box<dyn Fn(&R) -> Field + 'a>;

/// A column: its name, its type, and its field of a row.
pub struct Column<'a, R> {
    name: String,
    ty: ColumnType,
    get: Getter<'a, R>,
}

/// A table of rows of type `R`: its columns in order.
pub struct Table<'a, R> {
    columns: Vec<Column<'a, R>>,
}

impl<'a, R> Default for Table<'a, R> {
    fn default() -> Self {
        Table {
            columns: Vec::new(),
        }
    }
}

impl<'a, R> Table<'a, R> {
    /// A table without columns.
    pub fn new() -> Self {
        Self::default()
    }

    /// The table with column `name` of type `ty` after its columns.
    pub fn col(
        mut self,
        name: impl Into<String>,
        ty: ColumnType,
        get: impl Fn(&R) -> Field + 'a,
    ) -> Self {
        self.columns.push(Column {
            name: name.into(),
            ty,
            get: Box::new(get),
        });
        self
    }

    /// The table with one column of type `ty` per name, column `i` from
    /// `get(row, i)`.
    pub fn cols<S: Into<String>>(
        mut self,
        names: impl IntoIterator<Item = S>,
        ty: ColumnType,
        get: impl Fn(&R, usize) -> Field + Clone + 'a,
    ) -> Self {
        for (i, name) in names.into_iter().enumerate() {
            let get = get.clone();
            self = self.col(name, ty, move |r| get(r, i));
        }
        self
    }

    /// The columns' names and types.
    pub fn schema(&self) -> Schema {
        self.columns
            .iter()
            .map(|c| (c.name.clone(), c.ty))
            .collect()
    }

    fn fields(&self, row: &R) -> Vec<Field> {
        self.columns.iter().map(|c| (c.get)(row)).collect()
    }

    /// A writer of this table's rows in `format` onto `out`; the header (or
    /// schema) is written at once.
    pub fn writer<'t, 'w>(
        &'t self,
        format: TableFormat,
        out: &'w mut dyn Write,
    ) -> Result<TableWriter<'t, 'w, 'a, R>> {
        let sink = match format {
            TableFormat::Csv => {
                let mut w = csv::Writer::from_writer(out);
                w.write_record(self.columns.iter().map(|c| c.name.as_str()))?;
                Sink::Csv(w)
            }
            TableFormat::Parquet => Sink::parquet(&self.schema(), out)?,
        };
        Ok(TableWriter { table: self, sink })
    }

    /// Writes `rows` in `format` onto `out`.
    pub fn write<'r>(
        &self,
        format: TableFormat,
        out: &mut dyn Write,
        rows: impl IntoIterator<Item = &'r R>,
    ) -> Result<()>
    where
        R: 'r,
    {
        let mut w = self.writer(format, out)?;
        for r in rows {
            w.push(r)?;
        }
        w.finish()
    }

    /// Writes `rows` as CSV onto `out`.
    pub fn write_csv<'r>(
        &self,
        out: &mut dyn Write,
        rows: impl IntoIterator<Item = &'r R>,
    ) -> Result<()>
    where
        R: 'r,
    {
        self.write(TableFormat::Csv, out, rows)
    }
}

enum Sink<'w> {
    Csv(csv::Writer<&'w mut dyn Write>),
    #[cfg(feature = "parquet")]
    Parquet(super::parquet::Sink<'w>),
}

impl<'w> Sink<'w> {
    #[cfg(feature = "parquet")]
    fn parquet(schema: &Schema, out: &'w mut dyn Write) -> Result<Self> {
        Ok(Sink::Parquet(super::parquet::Sink::new(schema, out)?))
    }

    #[cfg(not(feature = "parquet"))]
    fn parquet(_: &Schema, _: &'w mut dyn Write) -> Result<Self> {
        anyhow::bail!("this fullcar was built without Parquet (the `parquet` feature)")
    }
}

/// Writes a table's rows one at a time (a table can be written as its
/// results arrive); [`TableWriter::finish`] ends the file.
pub struct TableWriter<'t, 'w, 'a, R> {
    table: &'t Table<'a, R>,
    sink: Sink<'w>,
}

impl<R> TableWriter<'_, '_, '_, R> {
    /// Writes one row.
    pub fn push(&mut self, row: &R) -> Result<()> {
        let fields = self.table.fields(row);
        match &mut self.sink {
            Sink::Csv(w) => w.write_record(fields.iter().map(|f| f.csv().into_owned()))?,
            #[cfg(feature = "parquet")]
            Sink::Parquet(p) => p.push(&fields)?,
        }
        Ok(())
    }

    /// Ends the table: flushes the CSV, or writes the Parquet row groups
    /// still held and the footer.
    pub fn finish(self) -> Result<()> {
        match self.sink {
            Sink::Csv(mut w) => w.flush()?,
            #[cfg(feature = "parquet")]
            Sink::Parquet(p) => p.finish()?,
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each field's CSV text, and the float a reader of that text gets.
    #[test]
    fn a_fields_text_and_its_value_agree() {
        let v = f64::from(0.1f32);
        assert_eq!(Field::Digits(v, Precision::F32).csv(), "0.1");
        assert_eq!(Field::Digits(v, Precision::F32).float(), Some(0.1));
        assert_eq!(Field::Digits(v, Precision::F64).float(), Some(v));
        assert_eq!(Field::Float(1e-7).csv(), "1e-7");
        assert_eq!(Field::opt(Some(f64::NAN)), Field::Null);
        assert_eq!(Field::opt(None).csv(), "");
        assert_eq!(Field::Float(f64::NAN).csv(), "NaN");
        assert!(Field::Float(-f64::NAN).float().unwrap().is_nan());
        assert_eq!(Field::Bool(true).csv(), "true");
        assert_eq!(Field::count(7usize), Field::Int(7));
        assert_eq!(Field::Text("".into()).float(), None);
    }

    /// A spec's header is its columns in order; rows follow it.
    #[test]
    fn a_table_writes_its_columns_in_order() {
        let t: Table<(f64, u32)> = Table::new()
            .col("x", ColumnType::Float, |r: &(f64, u32)| Field::Float(r.0))
            .cols(["a", "b"], ColumnType::Integer, |r: &(f64, u32), i| {
                Field::Int(i64::from(r.1) + i as i64)
            })
            .col("word", ColumnType::Text, |_| Field::text("p, q"));
        let mut out = Vec::new();
        t.write_csv(&mut out, &[(0.5, 3), (2.0, 1)]).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "x,a,b,word\n0.5,3,4,\"p, q\"\n2,1,2,\"p, q\"\n"
        );
        use ColumnType::*;
        let names: Vec<ColumnType> = t.schema().into_iter().map(|c| c.1).collect();
        assert_eq!(names, [Float, Integer, Integer, Text]);
    }
}
