//! The numeric parameters of a study, by dotted name: listing them with nominal value and unit,
//! and setting one on a validated [`Study`] with the same checks the file gets.
//!
//! Values are in the file's units (`mass_t` in tonnes, `speed_kmh` in km/h, …). Two tables say
//! what the parameters are: the study's own keys ([`super::keys::KEYS`], held in SI by the study)
//! and each element's parameter table in its model file (held in file units). This is what
//! `railimpact params` lists and what the columns of an `eval` case table name.

use super::keys::{self, Section, KEYS};
use super::Study;
use crate::model::param::Range;

/// Which value a parameter name refers to.
#[derive(Clone, Copy, PartialEq, Eq)]
pub enum ParamId {
    /// Row `row` of [`KEYS`], in named table `index` of its group (0 for a table of its own).
    Key { row: usize, index: usize },
    /// Parameter `param` (index into its kind's table) of element `element`.
    Element { element: usize, param: usize },
    /// Parameter `param` of a coupling kind's table, in `[coupler]` (`table` 0) or in
    /// `[coupling.NAME]` (`table` = its index + 1).
    Coupling { table: usize, param: usize },
}

/// Names a key by its row's section and key, not its row number, so that the study's digest
/// (which includes the random inputs' ids) does not move when a row is added to the table.
impl std::fmt::Debug for ParamId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            ParamId::Key { row, index } => {
                let k = &KEYS[row];
                write!(f, "Key({}.{}, {index})", k.section.name(), k.key)
            }
            ParamId::Element { element, param } => write!(f, "Element {{ element: {element}, param: {param} }}"),
            ParamId::Coupling { table, param } => write!(f, "Coupling {{ table: {table}, param: {param} }}"),
        }
    }
}

/// A parameter of a study: its dotted name, unit, and nominal value in that unit.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    pub name: String,
    pub id: ParamId,
    pub unit: &'static str,
    pub value: f64,
}

impl Study {
    /// The values parameter `id` may take.
    pub fn range(&self, id: ParamId) -> Range {
        match id {
            ParamId::Key { row, .. } => KEYS[row].range,
            ParamId::Element { element, param } => self.elements[element].kind.params()[param].range,
            ParamId::Coupling { table, param } => self.coupling_table_kind(table).params()[param].range,
        }
    }

    /// The kind whose parameters coupling table `table` holds (0: `[coupler]`).
    fn coupling_table_kind(&self, table: usize) -> crate::model::coupling::CouplingKind {
        match table {
            0 => self.coupler.kind,
            t => self.couplings[t - 1].kind.unwrap_or(self.coupler.kind),
        }
    }

    /// The values of coupling table `table` (0: `[coupler]`).
    fn coupling_values(&mut self, table: usize) -> &mut Vec<Option<f64>> {
        match table {
            0 => &mut self.coupler.values,
            t => &mut self.couplings[t - 1].values,
        }
    }

    /// Every numeric parameter, in file order of sections: the study's keys by their table, each
    /// lading's contact after the lading's mass, the other elements after the ladings.
    pub fn params(&self) -> Vec<Param> {
        let mut v = Vec::new();
        let keys_of = |v: &mut Vec<Param>, section: Section, index: usize, prefix: &str| {
            for (row, k) in keys::rows(section).filter(|(_, k)| k.is_listed_at(self, index)) {
                let (name, unit, value) = (format!("{prefix}.{}", k.key), k.unit.name, k.value(self, index));
                v.push(Param { name, id: ParamId::Key { row, index }, unit, value });
            }
        };
        let element = |v: &mut Vec<Param>, e: usize| {
            let el = &self.elements[e];
            for (param, (spec, value)) in el.kind.params().iter().zip(&el.values).enumerate() {
                if let Some(value) = value {
                    let name = format!("{}.{}", el.prefix, spec.key);
                    v.push(Param { name, id: ParamId::Element { element: e, param }, unit: spec.unit, value: *value });
                }
            }
        };
        let coupling = |v: &mut Vec<Param>, table: usize, prefix: &str| {
            let values = if table == 0 { &self.coupler.values } else { &self.couplings[table - 1].values };
            for (param, (spec, value)) in self.coupling_table_kind(table).params().iter().zip(values).enumerate() {
                if let Some(value) = value {
                    let name = format!("{prefix}.{}", spec.key);
                    v.push(Param { name, id: ParamId::Coupling { table, param }, unit: spec.unit, value: *value });
                }
            }
        };
        for section in keys::sections() {
            match section {
                Section::Table(name) => {
                    keys_of(&mut v, section, 0, name);
                    if section == keys::COUPLER {
                        coupling(&mut v, 0, name);
                    }
                }
                Section::Each(group) => {
                    for (index, name) in keys::instances(self, group).into_iter().enumerate() {
                        keys_of(&mut v, section, index, &format!("{group}.{name}"));
                        if section == keys::LADING {
                            element(&mut v, index);
                        }
                        if section == keys::COUPLING {
                            coupling(&mut v, index + 1, &format!("{group}.{name}"));
                        }
                    }
                }
            }
            if section == keys::LADING {
                for e in self.ladings.len()..self.elements.len() {
                    element(&mut v, e);
                }
            }
        }
        v
    }

    /// The parameter called `name`, if the study has it.
    pub fn param_id(&self, name: &str) -> Option<ParamId> {
        self.params().into_iter().find(|p| p.name == name).map(|p| p.id)
    }

    /// Sets parameter `id` to `value` (file units); on a value out of range returns the reason
    /// and leaves the study unchanged.
    pub fn set_param(&mut self, id: ParamId, value: f64) -> Result<(), String> {
        if !value.is_finite() {
            return Err("must be a finite number".into());
        }
        match id {
            ParamId::Key { row, index } => {
                let key = &KEYS[row];
                if !key.range.contains(value) {
                    return Err(key.reason());
                }
                key.set(self, index, value);
            }
            ParamId::Element { element, param } => {
                let range = self.range(id);
                if !range.contains(value) {
                    return Err(range.describe());
                }
                self.elements[element].values[param] = Some(value);
            }
            ParamId::Coupling { table, param } => {
                let range = self.range(id);
                if !range.contains(value) {
                    return Err(range.describe());
                }
                self.coupling_values(table)[param] = Some(value);
            }
        }
        Ok(())
    }
}
