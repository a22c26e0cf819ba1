//! Cases to evaluate: a study's nominal values with some parameters set per case.
//!
//! In: a validated [`Study`] and a table of values (one column per parameter name, one row per
//! case, file units). Out: a [`CaseTable`] checked once, every value against its parameter's range,
//! before any case runs; [`CaseTable::setup`] then builds case `i`'s kernel input. Every sampler
//! (an explicit table, distributions, Latin hypercube, Saltelli designs) produces such a table.

use super::{keys, setup, ParamId, Study};
use crate::error::InputError;
use crate::fit::GearFit;
use crate::kernel::Setup;

/// Per-case parameter values over a base study.
#[derive(Debug, Clone)]
pub struct CaseTable {
    pub names: Vec<String>,
    ids: Vec<ParamId>,
    /// `columns[c][i]`: parameter `c` of case `i`, in the parameter's file unit.
    pub columns: Vec<Vec<f64>>,
}

impl CaseTable {
    /// Checks names against the study and every value against its range; `file` names the
    /// table in errors, whose rows count from 1 after the header.
    pub fn new(study: &Study, names: Vec<String>, columns: Vec<Vec<f64>>, file: &str) -> Result<Self, InputError> {
        if names.is_empty() || columns.first().is_none_or(Vec::is_empty) {
            return Err(InputError::EmptyCases { file: file.to_string() });
        }
        CaseTable::sampled(study, names, columns, file)
    }

    /// Like [`CaseTable::new`], but a table of no rows is valid: the cases a sampler drew for an
    /// empty shard.
    pub fn sampled(study: &Study, names: Vec<String>, columns: Vec<Vec<f64>>, file: &str) -> Result<Self, InputError> {
        let rows = columns.first().map_or(0, Vec::len);
        let mut ids = Vec::with_capacity(names.len());
        for (c, name) in names.iter().enumerate() {
            let id = study.param_id(name).ok_or_else(|| InputError::UnknownColumn {
                file: file.to_string(),
                column: name.clone(),
                study: study.file.clone(),
            })?;
            if ids.contains(&id) || names[..c].contains(name) {
                return Err(InputError::DuplicateColumn { file: file.to_string(), column: name.clone() });
            }
            ids.push(id);
        }
        let mut probe = study.clone();
        for (c, col) in columns.iter().enumerate() {
            if col.len() != rows {
                return Err(InputError::RaggedColumn {
                    file: file.to_string(),
                    column: names[c].clone(),
                    rows: col.len(),
                    expected: rows,
                });
            }
            for (i, &v) in col.iter().enumerate() {
                probe.set_param(ids[c], v).map_err(|reason| InputError::BadRow {
                    file: file.to_string(),
                    row: i + 1,
                    column: names[c].clone(),
                    value: crate::text::compact(v),
                    reason,
                })?;
            }
        }
        // A case may take at most limits::MAX_STEPS RK4 steps (t_end_s / step_s).
        let at_in = |section, key: &str| {
            let id = ParamId::Key { row: keys::row(section, key), index: 0 };
            ids.iter().position(|&x| x == id)
        };
        let at = |key: &str| at_in(keys::SOLVER, key);
        let (step, t_end) = (at("step_s"), at("t_end_s"));
        if let Some(c) = step.or(t_end) {
            let value = |at: Option<usize>, nominal: f64, i: usize| at.map_or(nominal, |c| columns[c][i]);
            let too_many = (0..rows).find_map(|i| {
                let step_s = value(step, study.solver.step_s, i);
                let t_end_s = value(t_end, study.solver.t_end_s, i);
                crate::limits::check_step_count(step_s, t_end_s).map(|reason| (i, reason))
            });
            if let Some((i, reason)) = too_many {
                let (row, column, value) = (i + 1, names[c].clone(), crate::text::compact(columns[c][i]));
                return Err(InputError::BadRow { file: file.to_string(), row, column, value, reason });
            }
        }
        // A case's gear may not create energy up to its solid travel: the study's own was checked
        // (`kernel_setup::gear_fit`); a larger one in the table is checked at the largest.
        if let Some(c) = at_in(keys::DRAFT_GEAR, "solid_travel_mm") {
            let gear = &study.draft_gear;
            let largest = gear.loops.loops.iter().map(|l| l.peak_travel_m()).fold(0.0, f64::max);
            let checked = gear.solid_travel_m.unwrap_or(largest);
            let most = (0..rows).max_by(|&i, &j| columns[c][i].total_cmp(&columns[c][j]));
            if let Some(i) = most {
                probe.set_param(ids[c], columns[c][i]).expect("checked above");
                let solid = probe.draft_gear.solid_travel_m.unwrap_or(largest);
                if solid > checked {
                    let curves = gear.curves_path.display().to_string();
                    let fit = GearFit::fit(&gear.loops, &curves)?;
                    if let Some(crossing) = fit.crossing(&gear.loops, Some(solid), &gear.law) {
                        // The first case whose solid travel lies beyond the crossing.
                        let factor = solid / columns[c][i];
                        let first = (0..rows).find(|&r| columns[c][r] * factor >= crossing.travel_m).unwrap_or(i);
                        let v = columns[c][first];
                        let reason = match super::curves::check_energy(
                            &gear.loops,
                            &fit,
                            &curves,
                            Some(v * factor),
                            &gear.law,
                        ) {
                            Err(e) => e.to_string(),
                            Ok(()) => format!("{curves}: the gear's loops create energy before the gear is solid"),
                        };
                        let (row, column, value) = (first + 1, names[c].clone(), crate::text::compact(v));
                        return Err(InputError::BadRow { file: file.to_string(), row, column, value, reason });
                    }
                }
            }
        }
        Ok(CaseTable { names, ids, columns })
    }

    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The study of case `i`.
    pub fn study(&self, base: &Study, i: usize) -> Study {
        let mut s = base.clone();
        self.apply(&mut s, i);
        s
    }

    /// Sets case `i`'s values into `s`: the study of case `i` when `s` is the base study or the
    /// study of another case of this table (the same parameters are set for every case), without
    /// copying the study.
    pub fn apply(&self, s: &mut Study, i: usize) {
        for (c, &id) in self.ids.iter().enumerate() {
            s.set_param(id, self.columns[c][i]).expect("values were checked in CaseTable::new");
        }
    }

    /// The kernel input of case `i`.
    pub fn setup(&self, base: &Study, fit: &GearFit, i: usize) -> Setup {
        setup(&self.study(base, i), fit)
    }
}
