//! Tables across the boundary: case columns in (numpy buffers, or any object with the Arrow
//! PyCapsule interface), result tables out (an Arrow stream over the Rust buffers, no copy).
//!
//! The capsules follow the Arrow PyCapsule interface
//! (<https://arrow.apache.org/docs/format/CDataInterface/PyCapsuleInterface.html>): a capsule
//! named `arrow_array_stream` holds an `ArrowArrayStream`, `arrow_schema` an `ArrowSchema`,
//! `arrow_array` an `ArrowArray`; a consumer moves the struct out and marks it released, and the
//! capsule's destructor releases whatever was not moved. The import and export follow
//! pyo3-arrow's (kylebarron/arro3, `pyo3-arrow/src/ffi/{from,to}_python/utils.rs`).

use crate::input_err;
use arrow_array::ffi::{from_ffi, FFI_ArrowArray, FFI_ArrowSchema};
use arrow_array::ffi_stream::{FFI_ArrowArrayStream, RecordBatchStreamReader};
use arrow_array::{Array, ArrayRef, Float64Array, RecordBatch, RecordBatchIterator, StringArray, UInt64Array};
use arrow_schema::{DataType, Field, Schema};
use pyo3::buffer::PyBuffer;
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use pyo3::types::{PyCapsule, PyTuple};
use railimpact::io::case_file::numeric_values;
use railimpact::io::{Column, Table};
use railimpact::InputError;
use std::sync::Arc;

/// An immutable table of result columns: Float64, UInt64 (`steps`) and Utf8 (`status`).
/// Exported as an Arrow stream of one batch, which shares the batch's buffers.
#[pyclass(module = "railimpact._native", name = "Table", frozen)]
pub struct PyTable {
    batch: RecordBatch,
}

impl PyTable {
    /// Moves the columns of `t` into Arrow arrays (the `f64`/`u64` vectors become the arrays'
    /// buffers without a copy).
    pub fn new(t: Table) -> PyResult<Self> {
        let mut fields = Vec::with_capacity(t.names.len());
        let mut arrays: Vec<ArrayRef> = Vec::with_capacity(t.names.len());
        for (name, col) in t.names.into_iter().zip(t.columns) {
            let (ty, array): (DataType, ArrayRef) = match col {
                Column::F64(v) => (DataType::Float64, Arc::new(Float64Array::from(v))),
                Column::U64(v) => (DataType::UInt64, Arc::new(UInt64Array::from(v))),
                Column::Str(v) => (DataType::Utf8, Arc::new(StringArray::from(v))),
            };
            fields.push(Field::new(name, ty, false));
            arrays.push(array);
        }
        let batch = RecordBatch::try_new(Arc::new(Schema::new(fields)), arrays)
            .map_err(|e| PyRuntimeError::new_err(format!("building the result table: {e}")))?;
        Ok(PyTable { batch })
    }
}

#[pymethods]
impl PyTable {
    /// Column names, in order.
    #[getter]
    fn column_names(&self) -> Vec<String> {
        self.batch.schema().fields().iter().map(|f| f.name().clone()).collect()
    }

    #[getter]
    fn num_rows(&self) -> usize {
        self.batch.num_rows()
    }

    fn __len__(&self) -> usize {
        self.batch.num_rows()
    }

    /// The Arrow PyCapsule interface: the schema.
    fn __arrow_c_schema__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyCapsule>> {
        let schema = FFI_ArrowSchema::try_from(self.batch.schema().as_ref())
            .map_err(|e| PyRuntimeError::new_err(format!("exporting the schema: {e}")))?;
        PyCapsule::new_with_value(py, schema, c"arrow_schema")
    }

    /// The Arrow PyCapsule interface: a stream of one record batch over the table's buffers.
    /// A `requested_schema` is ignored (the interface allows it): the columns are always
    /// Float64, UInt64 and Utf8.
    #[pyo3(signature = (requested_schema=None))]
    fn __arrow_c_stream__<'py>(
        &self,
        py: Python<'py>,
        requested_schema: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyCapsule>> {
        let _ = requested_schema;
        let reader =
            RecordBatchIterator::new([Ok::<_, arrow_schema::ArrowError>(self.batch.clone())], self.batch.schema());
        let stream = FFI_ArrowArrayStream::new(Box::new(reader));
        PyCapsule::new_with_value(py, stream, c"arrow_array_stream")
    }

    fn __repr__(&self) -> String {
        format!("railimpact.Table({} rows: {})", self.batch.num_rows(), self.column_names().join(", "))
    }
}

/// Case column `name` of `label`, a 1-D float64 buffer (a numpy array), copied into a vector.
pub fn f64_buffer(py: Python<'_>, obj: &Bound<'_, PyAny>, label: &str, name: &str) -> PyResult<Vec<f64>> {
    let buf = PyBuffer::<f64>::get(obj)
        .map_err(|_| bad_table(label, &format!("column `{name}` must be a float64 array, expected a number")))?;
    if buf.dimensions() != 1 {
        return Err(bad_table(label, &format!("column `{name}` must be 1-D, not {}-D", buf.dimensions())));
    }
    buf.to_vec(py)
}

/// The columns of an object with the Arrow PyCapsule interface, each of an integer or
/// floating-point type, as `f64`.
pub fn import_columns(data: &Bound<'_, PyAny>, label: &str) -> PyResult<(Vec<String>, Vec<Vec<f64>>)> {
    let batches: Vec<RecordBatch> = if data.hasattr("__arrow_c_stream__")? {
        let capsule = data.call_method0("__arrow_c_stream__")?.cast_into::<PyCapsule>()?;
        let ptr = capsule.pointer_checked(Some(c"arrow_array_stream"))?.cast::<FFI_ArrowArrayStream>();
        // SAFETY: the capsule named `arrow_array_stream` holds an ArrowArrayStream (the
        // interface's contract); `from_raw` moves it out and leaves it marked released, so the
        // capsule's destructor will not release it again.
        let stream = unsafe { FFI_ArrowArrayStream::from_raw(ptr.as_ptr()) };
        let reader = RecordBatchStreamReader::try_new(stream).map_err(|e| arrow_err(label, e))?;
        reader.collect::<Result<_, _>>().map_err(|e| arrow_err(label, e))?
    } else if data.hasattr("__arrow_c_array__")? {
        let pair = data.call_method0("__arrow_c_array__")?.cast_into::<PyTuple>()?;
        let schema = pair.get_item(0)?.cast_into::<PyCapsule>()?;
        let array = pair.get_item(1)?.cast_into::<PyCapsule>()?;
        let sp = schema.pointer_checked(Some(c"arrow_schema"))?.cast::<FFI_ArrowSchema>();
        let ap = array.pointer_checked(Some(c"arrow_array"))?.cast::<FFI_ArrowArray>();
        // SAFETY: the capsules hold an ArrowSchema and an ArrowArray (the interface's contract);
        // the schema is borrowed while the capsule lives, the array is moved out (left released).
        let data =
            unsafe { from_ffi(FFI_ArrowArray::from_raw(ap.as_ptr()), sp.as_ref()) }.map_err(|e| arrow_err(label, e))?;
        let array = arrow_array::make_array(data);
        match array.as_any().downcast_ref::<arrow_array::StructArray>() {
            Some(s) => vec![RecordBatch::from(s.clone())],
            None => return Err(bad_table(label, "an Arrow array of cases must be a struct array (a record batch)")),
        }
    } else {
        return Err(bad_table(
            label,
            &format!(
                "type {} is not supported: give a 2-D numpy array with column names, a dict of arrays, \
                 or an object with __arrow_c_stream__ (pyarrow, polars, pandas >= 2.2)",
                data.get_type().name()?
            ),
        ));
    };
    let schema = match batches.first() {
        Some(b) => b.schema(),
        None => return Err(input_err(InputError::EmptyCases { file: label.to_string() })),
    };
    let names: Vec<String> = schema.fields().iter().map(|f| f.name().clone()).collect();
    let mut columns: Vec<Vec<f64>> = vec![Vec::new(); names.len()];
    for batch in &batches {
        for (c, name) in names.iter().enumerate() {
            let col = batch.column(c);
            if col.null_count() > 0 {
                let at = (0..col.len()).find(|&i| col.is_null(i)).unwrap_or(0);
                let row = columns[c].len() + at + 1;
                return Err(input_err(InputError::BadRow {
                    file: label.to_string(),
                    row,
                    column: name.clone(),
                    value: "null".into(),
                    reason: "must be a number".into(),
                }));
            }
            // Any integer or floating-point type, as a case file's Parquet column.
            let values = numeric_values(col.as_ref()).ok_or_else(|| {
                bad_table(label, &format!("column `{name}` has type {}, expected a number", col.data_type()))
            })?;
            columns[c].extend(values);
        }
    }
    Ok((names, columns))
}

fn bad_table(label: &str, reason: &str) -> PyErr {
    input_err(InputError::BadTable { file: label.to_string(), reason: reason.to_string() })
}

fn arrow_err(label: &str, e: arrow_schema::ArrowError) -> PyErr {
    bad_table(label, &format!("reading the Arrow data: {e}"))
}
