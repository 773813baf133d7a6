//! CSV tables: a header and rows of numbers, each finite (checked by the caller); a value that
//! does not exist (a pull-off beyond its fold's end) is an empty cell, never NaN.

/// A CSV table of named columns.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Table {
    /// Names of the number columns.
    pub columns: Vec<std::borrow::Cow<'static, str>>,
    /// A text column first (e.g. the chart), then the numbers.
    pub label: Option<&'static str>,
    /// Rows: the label and the numbers (`None`: an empty cell).
    pub rows: Vec<(String, Vec<Option<f64>>)>,
}

impl Table {
    /// The CSV text.
    pub(crate) fn render(&self) -> String {
        let mut out = Vec::new();
        self.render_into(&mut out);
        // Only ASCII goes in: labels are the program's own names, numbers digits.
        String::from_utf8(out).unwrap_or_default()
    }

    /// The CSV text, appended to `out`.
    pub(crate) fn render_into(&self, out: &mut Vec<u8>) {
        header(
            out,
            self.label
                .into_iter()
                .chain(self.columns.iter().map(|c| c.as_ref())),
        );
        let mut numbers = Numbers::default();
        for (label, row) in &self.rows {
            let mut first = true;
            if self.label.is_some() {
                out.extend_from_slice(label.as_bytes());
                first = false;
            }
            for v in row {
                if !first {
                    out.push(b',');
                }
                first = false;
                match v {
                    // Integers (flags, counts) as such; everything else shortest round-trip.
                    Some(v) if v.fract() == 0.0 && v.abs() < 1e15 => {
                        out.extend_from_slice((*v as i64).to_string().as_bytes());
                    }
                    Some(v) => numbers.push(out, *v),
                    None => {}
                }
            }
            out.push(b'\n');
        }
    }
}

/// A header line of column names.
pub(crate) fn header<'a>(out: &mut Vec<u8>, names: impl Iterator<Item = &'a str>) {
    for (i, name) in names.enumerate() {
        if i > 0 {
            out.push(b',');
        }
        out.extend_from_slice(name.as_bytes());
    }
    out.push(b'\n');
}

/// Numbers written as CSV cells: the shortest decimal that reads back to the same double
/// (zmij, as serde_json writes them), so that CSV and results.json agree digit for digit.
#[derive(Default)]
pub(crate) struct Numbers(zmij::Buffer);

impl Numbers {
    /// Appends `v` (finite; a non-finite value, which the runner never lets through, is
    /// written as an empty cell).
    pub(crate) fn push(&mut self, out: &mut Vec<u8>, v: f64) {
        if v.is_finite() {
            out.extend_from_slice(self.0.format_finite(v).as_bytes());
        }
    }

    /// Appends `,v` (an empty cell for `None`).
    pub(crate) fn cell(&mut self, out: &mut Vec<u8>, v: Option<f64>) {
        out.push(b',');
        if let Some(v) = v {
            self.push(out, v);
        }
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
        // Shortest round trip: every number reads back to itself.
        let v = [0.1 + 0.2, 1e-300, -5e-324, 1.7976931348623157e308, 123456.0];
        let t = Table {
            columns: vec!["x".into()],
            label: None,
            rows: v.iter().map(|&x| (String::new(), vec![Some(x)])).collect(),
        };
        let text = t.render();
        let back: Vec<f64> = text.lines().skip(1).map(|l| l.parse().unwrap()).collect();
        assert_eq!(back, v, "{text}");
    }
}
