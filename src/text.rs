//! Text shown to people: numbers in a compact form ([`compact`]: `1e308`, not 309 digits) and
//! user-given names made safe inside Markdown tables and headings ([`markdown`]).

/// The shortest representation of `x` that reads back to the same `f64`, in scientific notation
/// when `|x| >= 1e7` or `0 < |x| < 1e-4`: `0.25`, `1500000`, `1e308`, `2.5e-5`, `NaN`, `inf`.
pub fn compact(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() || (1e-4..1e7).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

/// `s` made safe as one Markdown table cell or heading, also inside a code span: `|` escaped
/// (GitHub tables honour `\|` in code spans too), line breaks and other control characters
/// replaced by spaces, backticks (which would end a code span) by `'`.
pub fn markdown(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '|' => out.push_str("\\|"),
            '`' => out.push('\''),
            c if c.is_control() => out.push(' '),
            c => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_numbers() {
        assert_eq!(compact(1e308), "1e308");
        assert_eq!(compact(-1e308), "-1e308");
        assert_eq!(compact(0.25), "0.25");
        assert_eq!(compact(1e-5), "1e-5");
        assert_eq!(compact(2.5e-5), "2.5e-5");
        assert_eq!(compact(1234567.0), "1234567");
        assert_eq!(compact(12345678.0), "1.2345678e7");
        assert_eq!(compact(0.0), "0");
        assert_eq!(compact(f64::NAN), "NaN");
        assert_eq!(compact(f64::INFINITY), "inf");
        assert_eq!(compact(5e-324), "5e-324");
        for x in [1e308, 0.1, 1.0 / 3.0, 6.02214076e23, 1e-300] {
            assert_eq!(compact(x).parse::<f64>().unwrap(), x);
        }
    }

    #[test]
    fn markdown_cells() {
        assert_eq!(markdown("a|b\nc"), "a\\|b c");
        assert_eq!(markdown("`x`"), "'x'");
    }
}
