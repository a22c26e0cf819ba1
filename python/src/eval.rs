//! Evaluating a table of cases from Python: the library's pipeline ([`evaluate_table`]) on the
//! whole table in one batch, on this process's pool, with the interpreter's lock released, while
//! the calling thread checks for signals (`crate::workflows::released`): a Ctrl-C sets the batch's
//! cancel flag, no further chunk of cases starts, and KeyboardInterrupt is raised once the
//! chunks running have ended (a chunk holds at most `railimpact::kernel::batch::MAX_CHUNK_CASES`
//! cases). One batch, not slices: the cases are sorted and chunked once, and the workers idle
//! only at the end of the table. A panic (a bug) becomes a RuntimeError, never an abort.

use crate::bad_arg;
use crate::PyStudy;
use pyo3::buffer::PyBuffer;
use pyo3::prelude::*;
use railimpact::analysis::{evaluate_table, Evaluated};
use railimpact::kernel::{CaseOutputs, Status};
use railimpact::study::CaseTable;

/// Evaluates every case of `table` in one cancellable batch, the lock released.
pub fn evaluate(py: Python<'_>, s: &PyStudy, table: &CaseTable, threads: Option<usize>) -> PyResult<Evaluated> {
    let opts = crate::pool::batch(threads)?;
    let (study, fit) = (&s.study, &s.fit);
    crate::workflows::released(py, &opts, || Ok(evaluate_table(study, fit, table, &opts, &|_| {})?))
}

/// The fast path: rows of `x` in, the chosen outputs and status codes out (see
/// `PyStudy::evaluate_into`).
#[allow(clippy::too_many_arguments)]
pub fn evaluate_into(
    py: Python<'_>,
    s: &PyStudy,
    x: &Bound<'_, PyAny>,
    inputs: Vec<String>,
    outputs: Vec<String>,
    out: &Bound<'_, PyAny>,
    status: &Bound<'_, PyAny>,
    threads: Option<usize>,
) -> PyResult<usize> {
    let xb = PyBuffer::<f64>::get(x).map_err(|_| bad_arg("x", "must be a float64 array (cases x inputs)"))?;
    let (n, d) = match xb.shape() {
        [n, d] => (*n, *d),
        other => return Err(bad_arg("x", &format!("must be 2-D (cases x inputs), not {}-D", other.len()))),
    };
    if d != inputs.len() {
        return Err(bad_arg("inputs", &format!("names {} columns, x has {d}", inputs.len())));
    }
    let topo = railimpact::study::topology(&s.study);
    let known = CaseOutputs::column_names(&topo);
    let picks = outputs
        .iter()
        .map(|o| {
            known.iter().position(|k| k == o).ok_or_else(|| {
                crate::input_err(railimpact::InputError::UnknownQuantity {
                    arg: "outputs".into(),
                    name: o.clone(),
                    study: s.study.file.clone(),
                    known: known.join(", "),
                })
            })
        })
        .collect::<PyResult<Vec<usize>>>()?;
    let ob = PyBuffer::<f64>::get(out).map_err(|_| bad_arg("out", "must be a float64 array"))?;
    let sb = PyBuffer::<u8>::get(status).map_err(|_| bad_arg("status", "must be a uint8 array"))?;
    if ob.readonly() || sb.readonly() {
        return Err(bad_arg("out", "out and status must be writable"));
    }
    if ob.item_count() != n * picks.len() || sb.item_count() != n {
        return Err(bad_arg("out", &format!("out must hold {n} x {} float64 and status {n} uint8", picks.len())));
    }
    let flat = xb.to_vec(py)?;
    let columns: Vec<Vec<f64>> = (0..d).map(|c| (0..n).map(|i| flat[i * d + c]).collect()).collect();
    let table = CaseTable::new(&s.study, inputs, columns, "x").map_err(crate::input_err)?;
    let ev = evaluate(py, s, &table, threads)?;
    let mut values = Vec::with_capacity(n * picks.len());
    let mut codes = Vec::with_capacity(n);
    let mut v = Vec::with_capacity(known.len());
    for o in &ev.outputs {
        v.clear();
        o.each_value(&topo, &mut |x| v.push(x));
        values.extend(picks.iter().map(|&c| v[c]));
        codes.push(Status::ALL.iter().position(|&x| x == o.status).unwrap_or(0) as u8);
    }
    ob.copy_from_slice(py, &values)?;
    sb.copy_from_slice(py, &codes)?;
    Ok(ev.outputs.iter().filter(|o| o.status != Status::Ok).count())
}
