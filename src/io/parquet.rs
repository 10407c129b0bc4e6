//! Parquet tables: the only module that names arrow and parquet.
//!
//! A table is a folder of Parquet files, `DIR/<table>/<part>.parquet`, that
//! DuckDB reads as one table (`select * from 'DIR/cases/*.parquet'`) and
//! pandas as one frame (`pd.read_parquet("DIR/cases")`). Every file carries
//! the run's scenario (JSON), the gearscan version, the git commit and the
//! lane width in its key-value metadata ([`Metadata`]), so a file explains
//! itself.
//!
//! Tables are built column by column ([`Column`]) from the records in the
//! order given, so row order is the caller's and deterministic. A file is
//! written under a hidden temporary name (`.<part>.parquet.<pid>@<host>.tmp`,
//! [`crate::io::temp`], which no `*.parquet` glob matches), synced, then renamed into place: a reader never
//! sees half a file.
//!
//! Which columns each table has is the business of its schema
//! ([`crate::io::schema`]); this module only writes and reads columns.
//!
//! [`read_table`] reads a table back (all its files, in name order) into the
//! same [`Column`]s, and [`read_metadata`] a file's key-value metadata, so
//! that readers (the plots) never name arrow either.

use std::fs::{self, File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::{
    ArrayRef, BooleanArray, Float64Array, Int64Array, RecordBatch, StringArray, UInt32Array,
    UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, ZstdLevel};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::WriterProperties;

use crate::error::{Error, Result};
use crate::io::table::{Column, Metadata, Values};

/// Write `columns` as `DIR/<table>/<part>.parquet` (ZSTD, `meta` in the
/// footer), creating the table folder if needed; returns the file's path.
///
/// The file is written under a temporary name ([`crate::io::temp`]) in the same folder, synced
/// and renamed into place, replacing an older file of the same name. Errors
/// if `part` is not a plain file name, the columns differ in length or share
/// a name, or the file cannot be written.
pub fn write_table(
    dir: &Path,
    table: &str,
    part: &str,
    columns: &[Column],
    meta: &Metadata,
) -> Result<PathBuf> {
    write_table_with(dir, table, part, columns, meta, &[])
}

/// [`write_table`] with `extra` key-value pairs in the footer after those
/// of `meta` (such as the `branches` table's `gearscan.parameter`). Errors,
/// besides those of [`write_table`], if a key appears twice.
pub fn write_table_with(
    dir: &Path,
    table: &str,
    part: &str,
    columns: &[Column],
    meta: &Metadata,
    extra: &[(&str, String)],
) -> Result<PathBuf> {
    let folder = dir.join(table);
    let path = folder.join(format!("{part}.parquet"));
    let fail = |why: String| Error::Write {
        path: path.clone(),
        why,
    };
    for name in [table, part] {
        // A leading dot would hide the file from readers, a separator would
        // put it outside its table.
        if name.is_empty() || name.starts_with('.') || name.contains(['/', '\\']) {
            return Err(fail(format!("`{name}` is not a plain file name")));
        }
    }
    let mut kv: Vec<(String, String)> = meta
        .key_values()
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
    for (k, v) in extra {
        if kv.iter().any(|(key, _)| key == k) {
            return Err(fail(format!("metadata key `{k}` appears twice")));
        }
        kv.push((k.to_string(), v.clone()));
    }
    let batch = record_batch(columns).map_err(fail)?;
    fs::create_dir_all(&folder).map_err(|e| fail(e.to_string()))?;
    let tmp = crate::io::temp::path_for(&path);
    let written = write_file(&tmp, batch, kv)
        .and_then(|()| fs::rename(&tmp, &path).map_err(|e| e.to_string()));
    if let Err(why) = written {
        let _ = fs::remove_file(&tmp);
        return Err(fail(why));
    }
    sync_dir(&folder);
    Ok(path)
}

/// The arrow type and array of a column's values.
fn to_arrow(values: &Values) -> (DataType, ArrayRef) {
    match values {
        Values::U32(v) => (DataType::UInt32, Arc::new(UInt32Array::from(v.clone()))),
        Values::U64(v) => (DataType::UInt64, Arc::new(UInt64Array::from(v.clone()))),
        Values::I64(v) => (DataType::Int64, Arc::new(Int64Array::from(v.clone()))),
        Values::F64(v) => (DataType::Float64, Arc::new(Float64Array::from(v.clone()))),
        Values::Str(v) => (DataType::Utf8, Arc::new(StringArray::from_iter_values(v))),
        Values::Bool(v) => (DataType::Boolean, Arc::new(BooleanArray::from(v.clone()))),
    }
}

/// The columns as one arrow batch, checking lengths and names.
fn record_batch(columns: &[Column]) -> std::result::Result<RecordBatch, String> {
    let rows = columns.first().map_or(0, |c| c.values.len());
    let mut fields = Vec::with_capacity(columns.len());
    let mut arrays = Vec::with_capacity(columns.len());
    for (i, c) in columns.iter().enumerate() {
        if c.values.len() != rows {
            return Err(format!(
                "column `{}` has {} rows, `{}` has {rows}",
                c.name,
                c.values.len(),
                columns[0].name
            ));
        }
        if columns[..i].iter().any(|d| d.name == c.name) {
            return Err(format!("column `{}` appears twice", c.name));
        }
        let (ty, array) = to_arrow(&c.values);
        // NaN, not null, marks a value that was not computed (see CaseRecord).
        fields.push(Field::new(&c.name, ty, false));
        arrays.push(array);
    }
    RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays).map_err(|e| e.to_string())
}

/// Write `batch` to a new file at `path`, `kv` in its footer, and sync it
/// to disk.
fn write_file(
    path: &Path,
    batch: RecordBatch,
    kv: Vec<(String, String)>,
) -> std::result::Result<(), String> {
    let file = OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .open(path)
        .map_err(|e| e.to_string())?;
    let mut file = encode(file, batch, kv)?;
    file.flush().map_err(|e| e.to_string())?;
    file.sync_all().map_err(|e| e.to_string())
}

/// Encode `batch` as one Parquet file (ZSTD, `kv` in its footer) into
/// `sink`, which is handed back after the footer: the one encoder of every
/// table file, and of [`encoded_len`].
fn encode<W: Write + Send>(
    sink: W,
    batch: RecordBatch,
    kv: Vec<(String, String)>,
) -> std::result::Result<W, String> {
    let mut writer = ArrowWriter::try_new(sink, batch.schema(), Some(properties(kv)))
        .map_err(|e| e.to_string())?;
    writer.write(&batch).map_err(|e| e.to_string())?;
    // into_inner writes the footer and hands the sink back.
    writer.into_inner().map_err(|e| e.to_string())
}

/// Rows per row group of a compacted file ([`concat()`]): DuckDB skips a row
/// group by its min/max statistics, so row groups of rows in scan order let
/// a filter on an axis read a few of them, not the table.
pub const ROW_GROUP_ROWS: usize = 64 * 1024;

/// How every table file is written: ZSTD, `kv` in the footer, row groups of
/// at most [`ROW_GROUP_ROWS`] rows (a chunk's file is one row group), no
/// dictionaries: most columns are floats that never repeat, where a
/// dictionary only adds its indices (without: `strobe` files 28 % and
/// `cases` files 16 % smaller; ZSTD still packs repeated values).
fn properties(kv: Vec<(String, String)>) -> WriterProperties {
    let kv = kv.into_iter().map(|(k, v)| KeyValue::new(k, v)).collect();
    WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::default()))
        .set_dictionary_enabled(false)
        .set_key_value_metadata(Some(kv))
        .set_max_row_group_row_count(Some(ROW_GROUP_ROWS))
        .set_created_by(format!("gearscan {}", env!("CARGO_PKG_VERSION")))
        .build()
}

/// Write the rows of the Parquet files `inputs` (files of one table, in
/// the order given) as the one file `output`, with the first input's
/// columns and key-value metadata: what compaction turns many chunk files
/// into. Like [`write_table`], the file is written under a temporary name,
/// synced and renamed into place; returns its row count.
///
/// Errors ([`Error::Write`], naming the file) if there are no inputs, an
/// input cannot be read, or its columns or metadata differ from the
/// first's (files of runs on machines of different lane widths are not
/// merged: their metadata says which ran).
pub fn concat(inputs: &[PathBuf], output: &Path) -> Result<u64> {
    use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
    let fail = |why: String| Error::Write {
        path: output.into(),
        why,
    };
    let open = |p: &Path| {
        let file = File::open(p).map_err(|e| fail(format!("{}: {e}", p.display())))?;
        ParquetRecordBatchReaderBuilder::try_new(file)
            .map_err(|e| fail(format!("{} is not readable: {e}", p.display())))
    };
    let footer = |b: &ParquetRecordBatchReaderBuilder<File>| footer_of(b.metadata());
    let first = open(
        inputs
            .first()
            .ok_or_else(|| fail("no files to merge".into()))?,
    )?;
    let (schema, kv) = (first.schema().clone(), footer(&first));
    let folder = output.parent().unwrap_or(Path::new("."));
    let tmp = crate::io::temp::path_for(output);
    let written = (|| -> std::result::Result<u64, String> {
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(|e| e.to_string())?;
        let mut w = ArrowWriter::try_new(file, schema.clone(), Some(properties(kv.clone())))
            .map_err(|e| e.to_string())?;
        let mut rows = 0u64;
        for p in inputs {
            let b = open(p).map_err(|e| e.to_string())?;
            if b.schema().fields() != schema.fields() || footer(&b) != kv {
                return Err(format!(
                    "{} has other columns or metadata than {}",
                    p.display(),
                    inputs[0].display()
                ));
            }
            for batch in b.build().map_err(|e| e.to_string())? {
                let batch = batch.map_err(|e| format!("{}: {e}", p.display()))?;
                rows += batch.num_rows() as u64;
                w.write(&batch).map_err(|e| e.to_string())?;
            }
        }
        let mut file = w.into_inner().map_err(|e| e.to_string())?;
        file.flush().map_err(|e| e.to_string())?;
        file.sync_all().map_err(|e| e.to_string())?;
        fs::rename(&tmp, output).map_err(|e| e.to_string())?;
        Ok(rows)
    })();
    match written {
        Ok(rows) => {
            sync_dir(folder);
            Ok(rows)
        }
        Err(why) => {
            let _ = fs::remove_file(&tmp);
            Err(fail(why))
        }
    }
}

/// A file's own key-value metadata, without the schema entry the arrow
/// writer adds to every file.
fn footer_of(m: &parquet::file::metadata::ParquetMetaData) -> Vec<(String, String)> {
    m.file_metadata()
        .key_value_metadata()
        .map(|kv| {
            kv.iter()
                .filter(|e| e.key != "ARROW:schema")
                .map(|e| (e.key.clone(), e.value.clone().unwrap_or_default()))
                .collect()
        })
        .unwrap_or_default()
}

/// The key-value metadata in the footer of Parquet file `path` (what
/// [`Metadata::key_values`] wrote), read without its rows.
pub fn file_metadata(path: &Path) -> Result<Vec<(String, String)>> {
    Ok(footer_of(footer(path)?.as_ref()))
}

/// The footer of Parquet file `path` (a truncated or foreign file is an
/// error, [`Error::Parse`] naming it).
fn footer(path: &Path) -> Result<Arc<parquet::file::metadata::ParquetMetaData>> {
    let bad = |why: String| Error::Parse {
        name: "parquet".into(),
        text: path.display().to_string(),
        why,
    };
    let file = File::open(path).map_err(|e| bad(format!("cannot open: {e}")))?;
    let b = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| bad(e.to_string()))?;
    Ok(b.metadata().clone())
}

/// The size in bytes of the file [`write_table`] would write for `columns`
/// and `meta`, encoded in memory by the same writer (nothing touches the
/// disk): what `--dry-run` measures its size estimate with. Errors as
/// [`write_table`] does for columns of different lengths or names.
pub fn encoded_len(table: &str, columns: &[Column], meta: &Metadata) -> Result<usize> {
    let fail = |why: String| Error::Write {
        path: PathBuf::from(format!("{table} (in memory)")),
        why,
    };
    let kv = meta
        .key_values()
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
    let batch = record_batch(columns).map_err(fail)?;
    Ok(encode(Vec::new(), batch, kv).map_err(fail)?.len())
}

/// Make a rename durable by syncing its folder (best effort: not every
/// platform can open a directory).
fn sync_dir(folder: &Path) {
    if let Ok(d) = File::open(folder) {
        let _ = d.sync_all();
    }
}

/// Make `path` ready to receive a run's tables and hold it for the run:
/// create it (with parents) if missing, take its exclusive lock
/// ([`crate::io::lock`]) and check that it is empty. Keep the returned lock
/// until the last table is written.
///
/// Refuses ([`Error::OutputDir`]) a path that is not a directory, a
/// directory another run holds (naming it), a directory with any entry but
/// its lock file (so a run never mixes its files with another's, hidden
/// ones included), and a location where gearscan cannot create a file.
/// Locking before looking closes the race of two runs that both find the
/// directory empty: the second waits for nothing, it is refused.
pub fn prepare_output_dir(path: &Path) -> Result<crate::io::lock::DirLock> {
    let refuse = |why: String| Error::OutputDir {
        path: path.to_path_buf(),
        why,
    };
    match fs::metadata(path) {
        Ok(m) if !m.is_dir() => return Err(refuse("exists and is not a directory".into())),
        Ok(_) => {}
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            fs::create_dir_all(path).map_err(|e| refuse(format!("cannot be created: {e}")))?
        }
        Err(e) => return Err(refuse(format!("cannot be inspected: {e}"))),
    }
    // Any entry is refused before the lock file is made in it.
    let others = |path: &Path| -> Result<bool> {
        let entries = fs::read_dir(path).map_err(|e| refuse(format!("cannot be read: {e}")))?;
        Ok(entries
            .filter_map(|e| e.ok())
            .any(|e| e.file_name() != crate::io::lock::DIR_LOCK))
    };
    let not_empty = || refuse("exists and is not empty; choose a new --out or remove it".into());
    if others(path)? {
        return Err(not_empty());
    }
    // Creating the lock file also shows that files can be created here.
    let lock = crate::io::lock::lock(path, 0, 1).map_err(|e| match e {
        Error::OutputDir { why, .. } if why.starts_with("cannot hold") => {
            refuse(format!("is not writable: {why}"))
        }
        e => e,
    })?;
    if others(path)? {
        return Err(not_empty());
    }
    Ok(lock)
}

/// The Parquet files of table `table` in `dir` (`DIR/<table>/*.parquet`),
/// in name order; hidden files (a writer's temporary files) are skipped.
///
/// Returns an empty list when the table's folder does not exist, and an
/// error ([`Error::Parse`]) when it exists but cannot be listed.
pub fn table_files(dir: &Path, table: &str) -> Result<Vec<PathBuf>> {
    let folder = dir.join(table);
    if !folder.is_dir() {
        return Ok(Vec::new());
    }
    let bad = |why: String| Error::Parse {
        name: table.to_string(),
        text: folder.display().to_string(),
        why,
    };
    let mut files = Vec::new();
    for entry in fs::read_dir(&folder).map_err(|e| bad(format!("cannot list: {e}")))? {
        let path = entry.map_err(|e| bad(format!("cannot list: {e}")))?.path();
        let name = path
            .file_name()
            .map_or(String::new(), |n| n.to_string_lossy().into_owned());
        if name.ends_with(".parquet") && !name.starts_with('.') && path.is_file() {
            files.push(path);
        }
    }
    files.sort();
    Ok(files)
}

/// Read every file of table `table` in `dir` ([`table_files`], in name
/// order) into one table of the crate's own column types: the rows of the
/// files one after the other, the columns in the first file's order.
///
/// UInt32, UInt64, Float64, Utf8 and Boolean columns come back as the
/// [`Values`] variants the writers use; Int64 and Int32 columns as `I64`,
/// Float32 columns (written by other tools) as `F64`. A null reads as NaN,
/// 0, "" or false (gearscan writes none). Returns [`Error::Parse`], naming
/// the file, for a table with no files, a file that is not Parquet, an
/// unsupported column type, or files whose columns differ.
pub fn read_table(dir: &Path, table: &str) -> Result<Vec<Column>> {
    let files = table_files(dir, table)?;
    if files.is_empty() {
        return Err(Error::Parse {
            name: table.to_string(),
            text: dir.join(table).display().to_string(),
            why: "no Parquet files".into(),
        });
    }
    let mut columns: Vec<Column> = Vec::new();
    for (i, path) in files.iter().enumerate() {
        let bad = |why: String| Error::Parse {
            name: table.to_string(),
            text: path.display().to_string(),
            why,
        };
        let file = File::open(path).map_err(|e| bad(format!("cannot open: {e}")))?;
        let builder = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
            .map_err(|e| bad(e.to_string()))?;
        let names: Vec<String> = builder
            .schema()
            .fields()
            .iter()
            .map(|f| f.name().clone())
            .collect();
        let types = builder
            .schema()
            .fields()
            .iter()
            .map(|f| {
                empty_values(f.data_type())
                    .map_err(|why| bad(format!("column `{}`: {why}", f.name())))
            })
            .collect::<Result<Vec<Values>>>()?;
        if i == 0 {
            columns = names
                .iter()
                .zip(types)
                .map(|(n, values)| Column {
                    name: n.clone(),
                    values,
                })
                .collect();
        } else if names.iter().ne(columns.iter().map(|c| &c.name))
            || types
                .iter()
                .zip(&columns)
                .any(|(t, c)| std::mem::discriminant(t) != std::mem::discriminant(&c.values))
        {
            return Err(bad(format!(
                "its columns differ from those of {}",
                files[0].display()
            )));
        }
        let reader = builder.build().map_err(|e| bad(e.to_string()))?;
        for batch in reader {
            let batch = batch.map_err(|e| bad(e.to_string()))?;
            for (c, array) in columns.iter_mut().zip(batch.columns()) {
                let v = values_of(array.as_ref())
                    .map_err(|why| bad(format!("column `{}`: {why}", c.name)))?;
                append(&mut c.values, v)
                    .map_err(|why| bad(format!("column `{}`: {why}", c.name)))?;
            }
        }
    }
    Ok(columns)
}

/// Empty [`Values`] of the variant an arrow column of type `t` reads as.
fn empty_values(t: &DataType) -> std::result::Result<Values, String> {
    Ok(match t {
        DataType::UInt32 => Values::U32(Vec::new()),
        DataType::UInt64 => Values::U64(Vec::new()),
        DataType::Utf8 | DataType::LargeUtf8 => Values::Str(Vec::new()),
        DataType::Int64 | DataType::Int32 => Values::I64(Vec::new()),
        DataType::Float64 | DataType::Float32 => Values::F64(Vec::new()),
        DataType::Boolean => Values::Bool(Vec::new()),
        t => return Err(format!("unsupported type {t}")),
    })
}

/// One arrow array as [`Values`] (see [`read_table`] for the types).
fn values_of(a: &dyn arrow_array::Array) -> std::result::Result<Values, String> {
    use arrow_array::cast::AsArray;
    use arrow_array::types::{Float32Type, Int32Type, Int64Type};
    let n = a.len();
    let valid = |i: usize| a.is_valid(i);
    Ok(match a.data_type() {
        DataType::UInt32 => {
            let p = a
                .as_any()
                .downcast_ref::<UInt32Array>()
                .ok_or("not UInt32")?;
            Values::U32(
                (0..n)
                    .map(|i| if valid(i) { p.value(i) } else { 0 })
                    .collect(),
            )
        }
        DataType::UInt64 => {
            let p = a
                .as_any()
                .downcast_ref::<UInt64Array>()
                .ok_or("not UInt64")?;
            Values::U64(
                (0..n)
                    .map(|i| if valid(i) { p.value(i) } else { 0 })
                    .collect(),
            )
        }
        DataType::Float64 => {
            let p = a
                .as_any()
                .downcast_ref::<Float64Array>()
                .ok_or("not Float64")?;
            Values::F64(
                (0..n)
                    .map(|i| if valid(i) { p.value(i) } else { f64::NAN })
                    .collect(),
            )
        }
        DataType::Float32 => {
            let p = a.as_primitive::<Float32Type>();
            Values::F64(
                (0..n)
                    .map(|i| {
                        if valid(i) {
                            f64::from(p.value(i))
                        } else {
                            f64::NAN
                        }
                    })
                    .collect(),
            )
        }
        DataType::Int64 => {
            let p = a.as_primitive::<Int64Type>();
            Values::I64(
                (0..n)
                    .map(|i| if valid(i) { p.value(i) } else { 0 })
                    .collect(),
            )
        }
        DataType::Int32 => {
            let p = a.as_primitive::<Int32Type>();
            Values::I64(
                (0..n)
                    .map(|i| if valid(i) { i64::from(p.value(i)) } else { 0 })
                    .collect(),
            )
        }
        DataType::Utf8 => {
            let p = a.as_string::<i32>();
            Values::Str(
                (0..n)
                    .map(|i| {
                        if valid(i) {
                            p.value(i).to_string()
                        } else {
                            String::new()
                        }
                    })
                    .collect(),
            )
        }
        DataType::Boolean => {
            let p = a.as_boolean();
            Values::Bool((0..n).map(|i| valid(i) && p.value(i)).collect())
        }
        DataType::LargeUtf8 => {
            let p = a.as_string::<i64>();
            Values::Str(
                (0..n)
                    .map(|i| {
                        if valid(i) {
                            p.value(i).to_string()
                        } else {
                            String::new()
                        }
                    })
                    .collect(),
            )
        }
        t => return Err(format!("unsupported type {t}")),
    })
}

/// Append `more` to `to` (both of one variant).
fn append(to: &mut Values, more: Values) -> std::result::Result<(), String> {
    match (to, more) {
        (Values::U32(a), Values::U32(b)) => a.extend(b),
        (Values::U64(a), Values::U64(b)) => a.extend(b),
        (Values::I64(a), Values::I64(b)) => a.extend(b),
        (Values::F64(a), Values::F64(b)) => a.extend(b),
        (Values::Str(a), Values::Str(b)) => a.extend(b),
        (Values::Bool(a), Values::Bool(b)) => a.extend(b),
        _ => return Err("its type differs between files".into()),
    }
    Ok(())
}

/// The number of rows Parquet file `path` says it holds (from its footer:
/// a truncated or foreign file is an error).
pub fn row_count(path: &Path) -> Result<u64> {
    Ok(footer(path)?.file_metadata().num_rows().max(0) as u64)
}

/// The key-value metadata of the first file of table `table` in `dir` (such
/// as `gearscan.scenario`, see [`Metadata::key_values`]), in file order.
///
/// Returns [`Error::Parse`] for a table with no files or a first file that
/// is not Parquet.
pub fn read_metadata(dir: &Path, table: &str) -> Result<Vec<(String, String)>> {
    let files = table_files(dir, table)?;
    let first = files.first().ok_or_else(|| Error::Parse {
        name: table.to_string(),
        text: dir.join(table).display().to_string(),
        why: "no Parquet files".into(),
    })?;
    let bad = |why: String| Error::Parse {
        name: table.to_string(),
        text: first.display().to_string(),
        why,
    };
    let file = File::open(first).map_err(|e| bad(format!("cannot open: {e}")))?;
    let b = parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder::try_new(file)
        .map_err(|e| bad(e.to_string()))?;
    let kv = b
        .metadata()
        .file_metadata()
        .key_value_metadata()
        .cloned()
        .unwrap_or_default();
    Ok(kv
        .into_iter()
        .map(|e| (e.key, e.value.unwrap_or_default()))
        .collect())
}
