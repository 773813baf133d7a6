//! Warnings as values: a kind (its text with the numbers left out, and where it applies) and
//! the numbers it shows. A run's warnings are written as texts (`Display`); the warnings of many
//! runs (a Python array of 100,000 humidities) group by kind without writing or parsing a text,
//! each number kept as the range its runs span.

use std::fmt;

/// How a warning writes one of its numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Format {
    /// `{:.3e}`.
    Sci3,
    /// `{:.4e}`.
    Sci4,
    /// `{:.3}` ([`push_fixed3`]).
    Fixed3,
    /// `{:.4}`.
    Fixed4,
    /// `{:?}`: the shortest text that reads back to the same number.
    Debug,
}

impl Format {
    fn write(self, s: &mut String, v: f64) {
        use std::fmt::Write;
        // Writing into a String cannot fail.
        let _ = match self {
            Format::Sci3 => write!(s, "{v:.3e}"),
            Format::Sci4 => write!(s, "{v:.4e}"),
            Format::Fixed3 => {
                push_fixed3(s, v);
                Ok(())
            }
            Format::Fixed4 => write!(s, "{v:.4}"),
            Format::Debug => write!(s, "{v:?}"),
        };
    }
}

/// A piece of a warning's template.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Piece {
    /// Text as written.
    Text(&'static str),
    /// The warning's value of this index, in this format.
    Value(usize, Format),
    /// A number the library fixes, written as `{}` writes it.
    Number(f64),
    /// Where it applies: the two parts of the kind's place ("landmark " "C").
    At,
}

/// What a templated warning warns of and where: two warnings of one kind differ only in their
/// values.
#[derive(Clone, Debug)]
pub struct WarningKind(Repr);

#[derive(Clone, Debug)]
enum Repr {
    /// A text the library wrote once for all runs.
    Static(&'static str),
    /// One of the library's templates and the place it is filled with.
    Template {
        pieces: &'static [Piece],
        at: (&'static str, &'static str),
    },
}

/// Two kinds are one when they are the same template (each a `static`, so one address) at the
/// same place, or the same fixed text. (Compared for every warning of every element of an
/// array: the addresses first.)
impl PartialEq for WarningKind {
    fn eq(&self, other: &Self) -> bool {
        let same = |a: &str, b: &str| (a.as_ptr() == b.as_ptr() && a.len() == b.len()) || a == b;
        match (&self.0, &other.0) {
            (Repr::Static(a), Repr::Static(b)) => same(a, b),
            (Repr::Template { pieces, at }, Repr::Template { pieces: p, at: a }) => {
                std::ptr::eq(*pieces, *p) && same(at.0, a.0) && same(at.1, a.1)
            }
            _ => false,
        }
    }
}

/// A warning a run carries. Written by `Display`.
#[derive(Clone, Debug, PartialEq)]
pub enum Warning {
    /// A text of its own (its numbers, if any, are not kept apart).
    Text(String),
    /// A kind of the library's and, for each number its text shows (in order), the lowest and
    /// the highest value: equal for one run's warning, widened by a group of runs'. A number
    /// whose two ends write alike is written once, else as "lowest–highest". The slots past the
    /// kind's numbers are unused (zero).
    Values(WarningKind, [(f64, f64); 2]),
}

impl Warning {
    /// The warning of `pieces` at `at` with these values. `pieces` must be a `static` (one
    /// address: kinds compare their templates by address, see `WarningKind`'s `PartialEq`).
    pub(crate) fn of(
        pieces: &'static [Piece],
        at: (&'static str, &'static str),
        values: [f64; 2],
    ) -> Self {
        Warning::Values(
            WarningKind(Repr::Template { pieces, at }),
            values.map(|v| (v, v)),
        )
    }

    /// A warning of a text written once for every run.
    pub(crate) fn fixed(text: &'static str) -> Self {
        Warning::Values(WarningKind(Repr::Static(text)), [(0.0, 0.0); 2])
    }

    /// The warning's text (what `Display` writes), appended to `s`.
    pub(crate) fn write_into(&self, s: &mut String) {
        let (kind, values) = match self {
            Warning::Text(t) => return s.push_str(t),
            Warning::Values(kind, values) => (kind, values),
        };
        let (pieces, at) = match &kind.0 {
            Repr::Static(t) => return s.push_str(t),
            Repr::Template { pieces, at } => (pieces, at),
        };
        for piece in pieces.iter() {
            match *piece {
                Piece::Text(t) => s.push_str(t),
                Piece::Number(v) => {
                    use std::fmt::Write;
                    let _ = write!(s, "{v}");
                }
                Piece::At => {
                    s.push_str(at.0);
                    s.push_str(at.1);
                }
                Piece::Value(i, format) => {
                    let (lo, hi) = values[i];
                    let start = s.len();
                    format.write(s, lo);
                    if hi != lo {
                        let low = s[start..].to_string();
                        let mut high = String::new();
                        format.write(&mut high, hi);
                        if high != low {
                            s.push('\u{2013}');
                            s.push_str(&high);
                        }
                    }
                }
            }
        }
    }
}

/// A text's warning: a kind of its own.
impl From<String> for Warning {
    fn from(text: String) -> Self {
        Warning::Text(text)
    }
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::new();
        self.write_into(&mut s);
        f.write_str(&s)
    }
}

/// `v` with three decimals pushed onto `s`, as `{:.3}` writes it: for 0 <= v < 1e6 by integer
/// arithmetic (a fifth of the cost: these warnings are written for many runs), except within
/// 1e-6 of a tie of the thousandths, where 1000 v (rounded) may fall on the other side of the
/// tie than v itself and `{:.3}` decides.
pub(crate) fn push_fixed3(s: &mut String, v: f64) {
    let x = v * 1000.0;
    if !(0.0..1e6).contains(&v) || (x - x.floor() - 0.5).abs() < 1e-6 {
        s.push_str(&format!("{v:.3}"));
        return;
    }
    let thousandths = x.round() as u64;
    let mut digits = [0u8; 12];
    let mut n = thousandths;
    let mut i = digits.len();
    loop {
        i -= 1;
        digits[i] = b'0' + (n % 10) as u8;
        n /= 10;
        if n == 0 && i <= digits.len() - 4 {
            break;
        }
    }
    for (k, &d) in digits[i..].iter().enumerate() {
        if k == digits.len() - i - 3 {
            s.push('.');
        }
        s.push(char::from(d));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    static T: [Piece; 6] = [
        Piece::Text("a/R = "),
        Piece::Value(0, Format::Fixed3),
        Piece::Text(" at "),
        Piece::At,
        Piece::Text(", z = "),
        Piece::Value(1, Format::Sci3),
    ];

    #[test]
    fn a_warning_writes_its_values_and_a_group_its_ranges() {
        let w = Warning::of(&T, ("landmark ", "C"), [0.12345, 2.5e-9]);
        assert_eq!(w.to_string(), "a/R = 0.123 at landmark C, z = 2.500e-9");
        let Warning::Values(kind, mut values) = w.clone() else {
            panic!("{w:?}")
        };
        values[0].1 = 0.31;
        // Ends that write alike are written once.
        values[1].1 = 2.5001e-9;
        let g = Warning::Values(kind.clone(), values);
        assert_eq!(
            g.to_string(),
            "a/R = 0.123\u{2013}0.310 at landmark C, z = 2.500e-9"
        );
        let Warning::Values(other, _) = Warning::of(&T, ("landmark ", "H"), [0.0; 2]) else {
            panic!()
        };
        assert_ne!(other, kind);
        assert_eq!(Warning::from("x = 1".to_string()).to_string(), "x = 1");
        assert_eq!(Warning::fixed("y").to_string(), "y");
    }
}
