//! The numeric parameters of a model element, declared once, in the element's own file.
//!
//! A [`ParamSpec`] says how a parameter is written in a study file (its key, which carries the
//! unit), the factor that converts that unit to SI, the values it may take and its default. The
//! study layer reads these tables to parse an element's keys, to list them (`railimpact params`),
//! to set them (`--set`, case tables), to check a distribution's support against them, and to word
//! its error messages: one table per element, not three places.

/// The values a parameter may take: `lo` to `hi`, each end open or closed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    pub lo: f64,
    pub lo_open: bool,
    pub hi: f64,
    pub hi_open: bool,
}

impl Range {
    /// `[0, ∞)`
    pub const NON_NEGATIVE: Range = Range { lo: 0.0, lo_open: false, hi: f64::INFINITY, hi_open: true };
    /// `(0, ∞)`
    pub const POSITIVE: Range = Range { lo: 0.0, lo_open: true, hi: f64::INFINITY, hi_open: true };
    /// `(−∞, ∞)`
    pub const ANY: Range = Range { lo: f64::NEG_INFINITY, lo_open: true, hi: f64::INFINITY, hi_open: true };
    /// `[lo, hi]`
    pub const fn closed(lo: f64, hi: f64) -> Range {
        Range { lo, lo_open: false, hi, hi_open: false }
    }
    /// `(lo, hi]`
    pub const fn left_open(lo: f64, hi: f64) -> Range {
        Range { lo, lo_open: true, hi, hi_open: false }
    }

    /// Whether `v` lies in the range (a non-finite value never does).
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && (if self.lo_open { v > self.lo } else { v >= self.lo })
            && (if self.hi_open { v < self.hi } else { v <= self.hi })
    }

    /// The range as a condition, for error messages: `must be > 0`, `must lie in (0, 90]`.
    pub fn describe(&self) -> String {
        let lo = if self.lo_open { "(" } else { "[" };
        let hi = if self.hi_open { ")" } else { "]" };
        match (self.lo.is_finite(), self.hi.is_finite()) {
            (true, false) => format!("must be {} {}", if self.lo_open { ">" } else { ">=" }, self.lo),
            (false, true) => format!("must be {} {}", if self.hi_open { "<" } else { "<=" }, self.hi),
            (false, false) => "must be a finite number".into(),
            (true, true) => format!("must lie in {lo}{}, {}{hi}", self.lo, self.hi),
        }
    }
}

/// One numeric parameter of an element.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamSpec {
    /// Key in the element's table; its suffix names the unit (`k_n_per_m`, `angle_deg`).
    pub key: &'static str,
    /// The unit as `railimpact params` prints it.
    pub unit: &'static str,
    /// File unit to SI: `value_si = value * to_si`.
    pub to_si: f64,
    pub range: Range,
    /// Value when the key is absent; `None`: the key is required.
    pub default: Option<f64>,
    /// When set, the parameter is absent (not in the element's values) unless the key is given.
    /// Used for a breaking load, whose absence means "does not break".
    pub optional: bool,
}

impl ParamSpec {
    /// A required parameter.
    pub const fn required(key: &'static str, unit: &'static str, to_si: f64, range: Range) -> ParamSpec {
        ParamSpec { key, unit, to_si, range, default: None, optional: false }
    }
    /// A parameter with a default.
    pub const fn with_default(
        key: &'static str,
        unit: &'static str,
        to_si: f64,
        range: Range,
        default: f64,
    ) -> ParamSpec {
        ParamSpec { key, unit, to_si, range, default: Some(default), optional: false }
    }
    /// A parameter that may be left out altogether (its value is then `f64::INFINITY` in SI).
    pub const fn optional(key: &'static str, unit: &'static str, to_si: f64, range: Range) -> ParamSpec {
        ParamSpec { key, unit, to_si, range, default: None, optional: true }
    }
}

/// Index of `key` in `params`. Panics on a key the table does not have: element code asks only
/// for its own keys.
pub const fn index_of(params: &[ParamSpec], key: &str) -> usize {
    let mut i = 0;
    while i < params.len() {
        if const_eq(params[i].key, key) {
            return i;
        }
        i += 1;
    }
    panic!("no such parameter key");
}

const fn const_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}
