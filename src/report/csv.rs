//! CSV tables: a header and rows of numbers, each finite (checked by the caller); a value that
//! does not exist (a pull-off beyond its fold's end) is an empty cell, never NaN.

use std::fmt::Write;

/// A CSV table of named columns.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Names of the number columns.
    pub columns: Vec<std::borrow::Cow<'static, str>>,
    /// A text column first (e.g. the chart), then the numbers.
    pub label: Option<&'static str>,
    /// Rows: the label and the numbers (`None`: an empty cell).
    pub rows: Vec<(String, Vec<Option<f64>>)>,
}

impl Table {
    /// Every number finite?
    pub fn is_finite(&self) -> bool {
        self.rows
            .iter()
            .all(|(_, r)| r.iter().flatten().all(|v| v.is_finite()))
    }

    /// The CSV text.
    pub fn render(&self) -> String {
        let mut out = String::new();
        let mut header: Vec<&str> = self.label.into_iter().collect();
        header.extend(self.columns.iter().map(|c| c.as_ref()));
        out.push_str(&header.join(","));
        out.push('\n');
        for (label, row) in &self.rows {
            let mut first = true;
            if self.label.is_some() {
                out.push_str(label);
                first = false;
            }
            for v in row {
                if !first {
                    out.push(',');
                }
                first = false;
                match v {
                    // Integers (flags, counts) as such; everything else in exponent form.
                    Some(v) if v.fract() == 0.0 && v.abs() < 1e15 => {
                        let _ = write!(out, "{}", *v as i64);
                    }
                    Some(v) => {
                        let _ = write!(out, "{v:e}");
                    }
                    None => {}
                }
            }
            out.push('\n');
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renders_header_and_rows() {
        let t = Table {
            columns: vec!["force_N".into(), "approach_m".into()],
            label: Some("chart"),
            rows: vec![
                ("contact".into(), vec![Some(-1.5e-8), Some(2e-10)]),
                ("bridge".into(), vec![None, Some(-1e-9)]),
            ],
        };
        assert_eq!(
            t.render(),
            "chart,force_N,approach_m\ncontact,-1.5e-8,2e-10\nbridge,,-1e-9\n"
        );
        assert!(t.is_finite());
    }
}
