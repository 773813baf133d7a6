//! The deformed gap z(r) outside the contact at a given load (the paper's Fig. 4): what a model's
//! [`Model::profile`](super::Model::profile) returns. Maugis units inside (r in ℓ, z in ℓ²/R).

use std::f64::consts::PI;

use super::gap::Shape;
use super::Derived;

/// An equilibrium at a given load and the gap around it.
pub struct Profile {
    /// The load (Maugis units).
    pub force: f64,
    /// The contact radius A (Maugis units).
    pub contact_radius: f64,
    /// Outer edge of the meniscus (a₁) or of the Dugdale zone (c), where the model has one.
    pub zone_radius: Option<f64>,
    /// The conditions' derived quantities (units).
    pub derived: Derived,
    /// Warnings (validity of the model at this equilibrium).
    pub warnings: Vec<String>,
    gap: Box<dyn Fn(f64) -> f64 + Send + Sync>,
}

impl std::fmt::Debug for Profile {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Profile")
            .field("force", &self.force)
            .field("contact_radius", &self.contact_radius)
            .field("zone_radius", &self.zone_radius)
            .finish_non_exhaustive()
    }
}

impl Profile {
    /// An equilibrium whose gap at radius ρ (Maugis units, ρ > contact radius) is `gap(ρ)`.
    pub(crate) fn new(
        derived: &Derived,
        force: f64,
        contact_radius: f64,
        zone_radius: Option<f64>,
        gap: impl Fn(f64) -> f64 + Send + Sync + 'static,
    ) -> Self {
        Self {
            force,
            contact_radius,
            zone_radius,
            derived: *derived,
            warnings: Vec::new(),
            gap: Box::new(gap),
        }
    }

    /// A Hertz contact of radius A (the meniscus model and DMT): the gap (3) outside it, with the
    /// exact-sphere excess where `shape` asks for it.
    pub(crate) fn hertz(
        derived: &Derived,
        force: f64,
        contact_radius: f64,
        zone_radius: Option<f64>,
        shape: Shape,
    ) -> Self {
        let a = contact_radius;
        Self::new(derived, force, a, zone_radius, move |rho| {
            shape.contact_gap(a, (rho * rho - a * a).sqrt()).value / PI
        })
    }

    /// Gap at radius ρ (Maugis units); 0 inside the contact.
    pub(crate) fn gap(&self, rho: f64) -> f64 {
        if rho <= self.contact_radius {
            return 0.0;
        }
        (self.gap)(rho)
    }

    /// Gap at radius `r` (m), in m.
    pub(crate) fn gap_si(&self, r: f64) -> f64 {
        let u = &self.derived.units;
        u.approach_si(self.gap(r / u.length))
    }
}
