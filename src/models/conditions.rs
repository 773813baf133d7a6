//! Material, liquid and air: the inputs of every model, the quantities derived from them
//! (docs/physics.md, "Symbols and defaults") and the Maugis units the solver works in.

use std::f64::consts::PI;

use thiserror::Error;

/// Boltzmann constant (J/K, exact in SI 2019).
pub(crate) const BOLTZMANN: f64 = 1.380_649e-23;

/// An input outside its allowed range: names the field, the value and what is allowed.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{field} = {value} is out of range: allowed {allowed}")]
pub struct InputError {
    /// The field (JSON path or name).
    pub field: String,
    /// Its value, as given.
    pub value: String,
    /// What is allowed.
    pub allowed: String,
}

impl InputError {
    /// The error of `field` = `value`, with what is allowed.
    pub(crate) fn new(
        field: impl Into<String>,
        value: impl ToString,
        allowed: impl Into<String>,
    ) -> Self {
        Self {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}

/// The elastic sphere (the substrate is rigid).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sphere {
    /// R (m).
    pub radius: f64,
    /// E (Pa).
    pub youngs_modulus: f64,
    /// ν.
    pub poisson_ratio: f64,
}

/// The condensing liquid; [`Liquid::water`] gives the defaults of docs/physics.md.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Liquid {
    /// γ (N/m).
    pub surface_tension: f64,
    /// v_m (m³).
    pub molecular_volume: f64,
    /// θ (degrees).
    pub contact_angle_deg: f64,
}

impl Liquid {
    /// Water: γ = 0.072 N/m, v_m = 3.0e-29 m³, θ = 0.
    pub const fn water() -> Self {
        Self {
            surface_tension: 0.072,
            molecular_volume: 3.0e-29,
            contact_angle_deg: 0.0,
        }
    }
}

impl Default for Liquid {
    fn default() -> Self {
        Self::water()
    }
}

/// Default temperature (K).
pub(crate) const ROOM_TEMPERATURE: f64 = 300.0;

/// Everything a model needs to know about one sphere in one humidity.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditions {
    /// The elastic sphere: its radius, Young's modulus and Poisson ratio.
    pub sphere: Sphere,
    /// The condensing liquid: its surface tension, molecular volume and contact angle.
    pub liquid: Liquid,
    /// T (K).
    pub temperature: f64,
    /// RH, 0 < RH < 1.
    pub relative_humidity: f64,
}

/// Quantities derived from [`Conditions`], in SI, and the Maugis units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derived {
    /// R (m).
    pub radius: f64,
    /// E* = E / (1 − ν²).
    pub reduced_modulus: f64,
    /// K = 4E*/3.
    pub contact_modulus: f64,
    /// γ cos θ (N/m): the γ that appears in every force.
    pub effective_tension: f64,
    /// r_k = γ v_m / (k T ln(1/RH)).
    pub kelvin_radius: f64,
    /// p* = γ / r_k.
    pub laplace_pressure: f64,
    /// z* = 2 r_k cos θ.
    pub meniscus_height: f64,
    /// w = p* z* = 2γ cos θ.
    pub work_of_adhesion: f64,
    /// λ = 2 p* (R / (π w K²))^(1/3).
    pub lambda: f64,
    /// The Maugis units.
    pub units: MaugisUnits,
}

/// Maugis units: ℓ = (π w R² / K)^(1/3) for radii, ℓ²/R for approaches and gaps, π w R for
/// forces.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaugisUnits {
    /// ℓ (m): radii.
    pub length: f64,
    /// ℓ²/R (m): approaches and gaps.
    pub approach: f64,
    /// πwR (N): forces.
    pub force: f64,
    /// ℓ / R: how small the contact is against the sphere (the exact-sphere correction).
    pub slenderness: f64,
}

impl MaugisUnits {
    /// P → F (N).
    pub(crate) fn force_si(&self, p: f64) -> f64 {
        p * self.force
    }
    /// A → a (m).
    pub(crate) fn length_si(&self, a: f64) -> f64 {
        a * self.length
    }
    /// Δ → δ (m).
    pub(crate) fn approach_si(&self, d: f64) -> f64 {
        d * self.approach
    }
}

fn positive(field: &str, v: f64) -> Result<(), InputError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(InputError::new(field, format!("{v:?}"), "finite and > 0"))
    }
}

impl Conditions {
    /// The sphere pulloff draws the paper's figures for (R = 50 nm, E = 1 GPa, ν = 0.3: the paper
    /// states no R or ν), in water at 300 K, at humidity `rh`.
    pub fn paper_sphere(rh: f64) -> Self {
        Self {
            sphere: Sphere {
                radius: 50e-9,
                youngs_modulus: 1e9,
                poisson_ratio: 0.3,
            },
            liquid: Liquid::water(),
            temperature: ROOM_TEMPERATURE,
            relative_humidity: rh,
        }
    }

    /// Checks every input and derives r_k, p*, z*, w, λ and the units.
    pub fn derive(&self) -> Result<Derived, InputError> {
        let s = &self.sphere;
        let l = &self.liquid;
        positive("sphere.radius", s.radius)?;
        positive("sphere.youngs_modulus", s.youngs_modulus)?;
        if !(s.poisson_ratio > -1.0 && s.poisson_ratio <= 0.5) {
            return Err(InputError::new(
                "sphere.poisson_ratio",
                format!("{:?}", s.poisson_ratio),
                "-1 < poisson_ratio <= 0.5",
            ));
        }
        positive("liquid.surface_tension", l.surface_tension)?;
        positive("liquid.molecular_volume", l.molecular_volume)?;
        if !(l.contact_angle_deg >= 0.0 && l.contact_angle_deg < 90.0) {
            return Err(InputError::new(
                "liquid.contact_angle_deg",
                format!("{:?}", l.contact_angle_deg),
                "0 <= contact_angle_deg < 90",
            ));
        }
        positive("temperature", self.temperature)?;
        let e_star = s.youngs_modulus / (1.0 - s.poisson_ratio * s.poisson_ratio);
        let k = 4.0 * e_star / 3.0;
        let cos = l.contact_angle_deg.to_radians().cos();
        let gamma = l.surface_tension;
        let w = 2.0 * gamma * cos;
        let r = s.radius;
        let length = (PI * w * r * r / k).cbrt();
        let dry = Derived {
            radius: r,
            reduced_modulus: e_star,
            contact_modulus: k,
            effective_tension: gamma * cos,
            kelvin_radius: f64::NAN,
            laplace_pressure: f64::NAN,
            meniscus_height: f64::NAN,
            work_of_adhesion: w,
            lambda: f64::NAN,
            units: MaugisUnits {
                length,
                approach: length * length / r,
                force: PI * w * r,
                slenderness: length / r,
            },
        };
        dry.humid(self, cos)
    }
}

impl Derived {
    /// The derived quantities at `conditions`, computed from these of the same sphere, liquid
    /// and temperature at another humidity: only r_k, p*, z* and λ change, so this costs a
    /// logarithm, a cosine and a cube root where [`Conditions::derive`] costs its every input
    /// checked and two cube roots more. Equal to `conditions.derive()` to the last bit (a test holds it), the same
    /// errors for a humidity out of range or overflowing; `self` must be of `conditions`' sphere,
    /// liquid and temperature (what changes is not checked).
    pub fn with_humidity(&self, conditions: &Conditions) -> Result<Derived, InputError> {
        let cos = conditions.liquid.contact_angle_deg.to_radians().cos();
        self.humid(conditions, cos)
    }

    /// These quantities with r_k, p*, z* and λ of `c`'s humidity (`cos` = cos θ), checked.
    fn humid(mut self, c: &Conditions, cos: f64) -> Result<Derived, InputError> {
        let rh = c.relative_humidity;
        if !(rh > 0.0 && rh < 1.0) {
            return Err(InputError::new(
                "relative_humidity",
                format!("{rh:?}"),
                "0 < RH < 1",
            ));
        }
        let gamma = c.liquid.surface_tension;
        // ln(1/RH) = −ln RH, kept accurate near RH = 1 by ln_1p (RH − 1 is exact from 0.5 up);
        // below, ln RH itself (RH − 1 would round to −1 for tiny RH).
        let log_inverse = if rh >= 0.5 {
            -(rh - 1.0).ln_1p()
        } else {
            -rh.ln()
        };
        let kelvin = gamma * c.liquid.molecular_volume / (BOLTZMANN * c.temperature * log_inverse);
        let p_star = gamma / kelvin;
        let (w, k) = (self.work_of_adhesion, self.contact_modulus);
        let lambda = 2.0 * p_star * (self.radius / (PI * w * k * k)).cbrt();
        self.kelvin_radius = kelvin;
        self.laplace_pressure = p_star;
        self.meniscus_height = 2.0 * kelvin * cos;
        self.lambda = lambda;
        let all_finite = [
            lambda,
            self.units.length,
            kelvin,
            p_star,
            self.reduced_modulus,
        ]
        .iter()
        .all(|v| v.is_finite() && *v > 0.0);
        if !all_finite {
            return Err(InputError::new(
                "relative_humidity",
                format!("{rh:?}"),
                "a value whose Kelvin radius and Maugis parameter are finite (the inputs overflow)",
            ));
        }
        Ok(self)
    }

    /// z* in Maugis units: z* R / ℓ² = 2 / (π λ).
    pub fn meniscus_height_maugis(&self) -> f64 {
        self.meniscus_height / self.units.approach
    }

    /// 4πRγ cos θ: the meniscus force at a point contact (N).
    pub fn point_contact_force(&self) -> f64 {
        4.0 * PI * self.radius * self.effective_tension
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn conditions(rh: f64) -> Conditions {
        Conditions::paper_sphere(rh)
    }

    #[test]
    fn kelvin_radius_matches_the_physics_check_values() {
        // docs/physics.md, "Symbols and defaults": γ v_m/(kT) = 0.5215 nm; 2 r_k = 0.866 nm (30 %), 1.51 nm (50 %), 9.9 nm (90 %).
        let g = 0.072 * 3.0e-29 / (BOLTZMANN * 300.0);
        assert!((g - 0.5215e-9).abs() < 0.0001e-9);
        for (rh, two_rk) in [(0.3, 0.866e-9), (0.5, 1.51e-9), (0.9, 9.9e-9)] {
            let d = conditions(rh).derive().unwrap();
            assert!(
                (2.0 * d.kelvin_radius - two_rk).abs() < 0.006 * two_rk,
                "{rh}"
            );
        }
    }

    #[test]
    fn maugis_units_are_consistent() {
        for rh in [0.01, 0.3, 0.95] {
            let d = conditions(rh).derive().unwrap();
            // z* in Maugis units is 2/(πλ), and w = p* z*.
            let zbar = d.meniscus_height_maugis();
            assert!((zbar - 2.0 / (PI * d.lambda)).abs() < 1e-13 * zbar);
            let w = d.laplace_pressure * d.meniscus_height;
            assert!((w - d.work_of_adhesion).abs() < 1e-14 * w);
        }
    }

    #[test]
    fn bad_inputs_name_the_field() {
        let mut c = conditions(0.3);
        c.relative_humidity = 1.2;
        let e = c.derive().unwrap_err();
        assert_eq!(e.field, "relative_humidity");
        assert!(e.to_string().contains("1.2") && e.to_string().contains("0 < RH < 1"));
        let mut c = conditions(0.3);
        c.sphere.youngs_modulus = -1.0;
        assert_eq!(c.derive().unwrap_err().field, "sphere.youngs_modulus");
        let mut c = conditions(0.3);
        c.sphere.radius = f64::NAN;
        assert_eq!(c.derive().unwrap_err().field, "sphere.radius");
    }
}
