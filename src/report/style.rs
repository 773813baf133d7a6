//! How each model looks in plots: its colour, its legend label, and what the outer edge of its
//! zone is called on profile plots. Presentation lives here, not in the physics trait
//! [`Model`]; a model this table does not know (one defined outside the crate) is drawn in grey
//! and labelled with its name.

use crate::models::Model;

/// A colour for plots (sRGB).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Rgb(pub u8, pub u8, pub u8);

/// A model's look in plots.
pub(crate) trait Look {
    /// The colour of its curves.
    fn colour(&self) -> Rgb;
    /// Its name in legends.
    fn label(&self) -> String;
    /// What the outer edge of its zone is called ("a₁", the Dugdale zone's "c").
    fn zone_label(&self) -> &'static str;
}

impl<M: Model + ?Sized> Look for M {
    fn colour(&self) -> Rgb {
        match self.kind() {
            "meniscus" => Rgb(20, 20, 30),
            "jkr" => Rgb(30, 90, 220),
            "dmt" => Rgb(210, 40, 40),
            "bradley" => Rgb(20, 140, 60),
            "maugis_dugdale" => Rgb(130, 50, 170),
            "grobelny" => Rgb(230, 130, 20),
            "lennard_jones" => Rgb(140, 86, 75),
            _ => Rgb(110, 110, 110),
        }
    }
    fn label(&self) -> String {
        self.name()
    }
    fn zone_label(&self) -> &'static str {
        match self.kind() {
            "maugis_dugdale" => "c",
            _ => "a₁",
        }
    }
}
