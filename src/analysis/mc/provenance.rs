//! Do stored cases come from the seed and design they claim? A checkpoint chunk or a shard's
//! `cases.parquet` holds each case's id and sampled inputs; the inputs of a few of its cases
//! (the first, the middle and the last row) are drawn again from the claimed design and seed
//! ([`crate::sampling::design`]: case `i`'s inputs depend only on `(seed, i)`) and compared bit for
//! bit. A file of another seed or design, however its records were edited, differs there.

use crate::io::{Column, Table};
use crate::sampling::design::Design;

/// `Err(what differs)` when a checked row of `t` is not the case `design` draws for its id.
pub fn check_inputs(t: &Table, design: &Design) -> Result<(), String> {
    let n = t.rows();
    if n == 0 {
        return Ok(());
    }
    let ids = match t.column("case_id") {
        Some(Column::U64(v)) => v,
        _ => return Err("it has no case_id column".into()),
    };
    let columns: Vec<&[f64]> = design
        .names
        .iter()
        .map(|name| match t.column(name) {
            Some(Column::F64(v)) => Ok(v.as_slice()),
            _ => Err(format!("it has no input column `{name}`")),
        })
        .collect::<Result<_, _>>()?;
    for row in [0, n / 2, n - 1] {
        let drawn = design.sample(ids[row]);
        for ((name, col), want) in design.names.iter().zip(&columns).zip(&drawn) {
            if col[row].to_bits() != want.to_bits() {
                return Err(format!(
                    "case {}'s `{name}` is {}, seed {} draws {want}: its cases are not this seed's or this design's",
                    ids[row],
                    col[row],
                    design.seed()
                ));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::dist::Dist;

    fn design(seed: u64) -> Design {
        let dists = vec![Dist::Uniform { min: 0.0, max: 1.0 }, Dist::Normal { mean: 5.0, sd: 1.0 }];
        Design::new(vec!["a".into(), "b".into()], dists, false, &[], seed, 10).unwrap()
    }

    fn table(d: &Design, ids: &[u64]) -> Table {
        let mut t = Table::default();
        t.push("case_id", Column::U64(ids.to_vec()));
        for (name, col) in d.names.iter().zip(d.columns(ids)) {
            t.push(name.clone(), Column::F64(col));
        }
        t
    }

    #[test]
    fn cases_of_the_claimed_seed_pass_and_of_another_seed_are_named() {
        let ids = [4, 5, 6, 7];
        assert_eq!(check_inputs(&table(&design(5), &ids), &design(5)), Ok(()));
        let e = check_inputs(&table(&design(6), &ids), &design(5)).unwrap_err();
        assert!(e.contains("case 4") && e.contains("seed 5"), "{e}");
        // The same seed with the rows' ids shifted by one is caught too.
        let mut shifted = table(&design(5), &[5, 6, 7, 8]);
        shifted.columns[0] = Column::U64(ids.to_vec());
        assert!(check_inputs(&shifted, &design(5)).is_err());
    }
}
