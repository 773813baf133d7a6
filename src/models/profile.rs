//! The deformed gap z(r) outside the contact at a given load (the paper's Fig. 4), in Maugis
//! units (r in ℓ, z in ℓ²/R).

use std::f64::consts::{FRAC_2_PI, PI};

use super::elliptic::{ellip_e, ellip_e_inc, ellip_f, ellip_k};
use super::gap::{hertz_gap, Shape};
use super::jkr::Jkr;
use super::maugis_dugdale::MaugisDugdale;
use super::meniscus::{FilmMode, Geometry, Meniscus, MeniscusOptions, MeniscusWithFilm};
use super::run::ModelSpec;
use super::{Derived, Model, ModelError, ModelKind};

/// How the gap outside the contact is computed.
#[derive(Clone, Copy, Debug, PartialEq)]
enum GapForm {
    /// Hertz, (3) (meniscus and DMT), plus the exact-sphere excess if asked.
    Hertz { shape: Shape },
    /// JKR: Hertz plus the flat-punch term of its tensile load.
    Jkr,
    /// Maugis–Dugdale with zone ratio m = c/a.
    Dugdale { lambda: f64, m: f64 },
    /// Bradley's rigid sphere at δ = 0.
    Rigid { shape: Shape },
}

/// An equilibrium at a given load and the gap around it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Equilibrium {
    pub kind: ModelKind,
    pub force: f64,
    pub contact_radius: f64,
    /// Outer edge of the meniscus (a₁) or of the Dugdale zone (c), where the model has one.
    pub zone_radius: Option<f64>,
    form: GapForm,
}

impl Equilibrium {
    /// Gap at radius ρ (Maugis units); 0 inside the contact.
    pub fn gap(&self, rho: f64) -> f64 {
        let a = self.contact_radius;
        if rho <= a && !matches!(self.form, GapForm::Rigid { .. }) {
            return 0.0;
        }
        let x = rho / a;
        match self.form {
            GapForm::Hertz { shape } => shape.contact_gap(a, (rho * rho - a * a).sqrt()).value / PI,
            GapForm::Jkr => jkr_gap(a, x),
            GapForm::Dugdale { lambda, m } => dugdale_gap(lambda, a, m, x),
            GapForm::Rigid { shape } => shape.height(rho * rho).0,
        }
    }
}

/// JKR gap at x = r/a ≥ 1: Hertz (3) plus the punch, (2/3)√(6A)(1 − (2/π) arcsin(1/x)).
pub fn jkr_gap(a: f64, x: f64) -> f64 {
    let hertz = hertz_gap(a, a * (x * x - 1.0).sqrt()).value / PI;
    hertz + 2.0 / 3.0 * (6.0 * a).sqrt() * (1.0 - FRAC_2_PI * (1.0 / x).asin())
}

/// Maugis–Dugdale gap at x = r/a ≥ 1 (PHYSICS.md):
/// h̄ = (A²/π)[√(x²−1) + (x²−2) arccos(1/x)] + (8λA/(3π))[s arccos(1/x) − I(x)].
pub fn dugdale_gap(lambda: f64, a: f64, m: f64, x: f64) -> f64 {
    let s = (m * m - 1.0).sqrt();
    let hertz = hertz_gap(a, a * (x * x - 1.0).sqrt()).value / PI;
    let integral = if x <= m {
        let k2 = (x / m).powi(2);
        m * (ellip_e(k2) - ellip_e_inc((1.0 / x).asin(), k2))
    } else {
        let k2 = (m / x).powi(2);
        let phi = (1.0 / m).asin();
        x * ((ellip_e(k2) - ellip_e_inc(phi, k2)) - (1.0 - k2) * (ellip_k(k2) - ellip_f(phi, k2)))
    };
    hertz + 8.0 * lambda * a / (3.0 * PI) * (s * (1.0 / x).acos() - integral)
}

/// The equilibrium of `spec` at force `force` (Maugis units) on its stable branch.
pub fn equilibrium(
    spec: &ModelSpec,
    derived: &Derived,
    force: f64,
) -> Result<Equilibrium, ModelError> {
    let shape = |g: Geometry| Shape {
        sphere_slenderness: match g {
            Geometry::Paraboloid => None,
            Geometry::Sphere => Some(derived.units.slenderness),
        },
    };
    let kind = spec.kind;
    match kind {
        ModelKind::Meniscus => {
            let shape = shape(spec.meniscus.geometry);
            // The deformed gap is Hertz's either way; the film, when excluded, changes the
            // equilibrium (less pull, a smaller contact) and so the profile.
            let (a, u) = match spec.meniscus.film {
                Some(film) if film.mode == FilmMode::Exclude => {
                    match MeniscusWithFilm::new(derived, spec.meniscus.geometry, film)? {
                        Some(m) => {
                            let x = m.start(force)?.point;
                            (x[1], x[3])
                        }
                        None => {
                            // No meniscus, no adhesion: a Hertz contact, which carries no
                            // tension.
                            if !(force >= 0.0) {
                                return Err(ModelError::Start {
                                    force,
                                    reason: "with the film excluded there is no meniscus at \
                                             this humidity, so no adhesion to hold a tension"
                                        .into(),
                                });
                            }
                            return Ok(Equilibrium {
                                kind,
                                force,
                                contact_radius: force.cbrt(),
                                zone_radius: None,
                                form: GapForm::Hertz { shape },
                            });
                        }
                    }
                }
                _ => {
                    let options = MeniscusOptions {
                        film: None,
                        ..spec.meniscus
                    };
                    let x = Meniscus::new(derived, options)?.start(force)?.point;
                    (x[1], x[3])
                }
            };
            Ok(Equilibrium {
                kind,
                force,
                contact_radius: a,
                zone_radius: Some(a.hypot(u)),
                form: GapForm::Hertz { shape },
            })
        }
        ModelKind::Dmt => {
            if !(force > -2.0) {
                return Err(ModelError::Start {
                    force,
                    reason: "DMT has no contact below P = -2".into(),
                });
            }
            Ok(Equilibrium {
                kind,
                force,
                contact_radius: (force + 2.0).cbrt(),
                zone_radius: None,
                form: GapForm::Hertz {
                    shape: Shape::PARABOLOID,
                },
            })
        }
        ModelKind::Jkr => {
            let b = Jkr::default().start(force)?.point[1];
            Ok(Equilibrium {
                kind,
                force,
                contact_radius: b * b,
                zone_radius: None,
                form: GapForm::Jkr,
            })
        }
        ModelKind::MaugisDugdale => {
            let model = MaugisDugdale::new(derived.lambda)?;
            let x = model.start(force)?.point;
            let (a, c) = (x[1], x[1].hypot(x[3]));
            Ok(Equilibrium {
                kind,
                force: x[0],
                contact_radius: a,
                zone_radius: Some(c),
                form: GapForm::Dugdale {
                    lambda: derived.lambda,
                    m: c / a,
                },
            })
        }
        ModelKind::Bradley => Ok(Equilibrium {
            kind,
            force,
            contact_radius: 0.0,
            zone_radius: None,
            form: GapForm::Rigid {
                shape: shape(spec.meniscus.geometry),
            },
        }),
        ModelKind::Grobelny => Err(ModelError::Unsupported(
            "grobelny is a pull-off value: it has no deformed profile".into(),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// PHYSICS.md's test values at λ = 1, P = 0.
    #[test]
    fn dugdale_gap_matches_the_reference_values() {
        let (lambda, a, m) = (1.0, 1.636090489609126, 1.225904473738384);
        for (x, h) in [
            (1.1, 0.1653516871658641),
            (1.2, 0.5024977088766067),
            (1.5, 1.811932087592937),
            (2.0, 4.201200592990093),
            (3.0, 10.90990673806091),
        ] {
            let got = dugdale_gap(lambda, a, m, x);
            assert!((got - h).abs() < 1e-12 * h, "x = {x}: {got} vs {h}");
        }
        // Zero at the contact edge, h₀ = 2/(πλ) exactly at the zone edge.
        assert!(dugdale_gap(lambda, a, m, 1.0).abs() < 1e-14);
        assert!((dugdale_gap(lambda, a, m, m) - 2.0 / PI).abs() < 1e-13);
    }

    #[test]
    fn model_equilibrium_puts_the_zone_edge_at_h0() {
        for lambda in [0.3, 1.0, 4.0] {
            let m = MaugisDugdale::new(lambda).unwrap();
            let x = m.start(0.0).unwrap().point;
            let (a, c) = (x[1], x[1].hypot(x[3]));
            let h = dugdale_gap(lambda, a, c / a, c / a);
            assert!(
                (h - 2.0 / (PI * lambda)).abs() < 1e-12,
                "lambda {lambda}: {h}"
            );
        }
    }

    #[test]
    fn large_lambda_dugdale_gap_tends_to_jkr() {
        let lambda = 1e3;
        let m = MaugisDugdale::new(lambda).unwrap();
        let x = m.start(0.0).unwrap().point;
        let (a, c) = (x[1], x[1].hypot(x[3]));
        let a_jkr = 6f64.cbrt();
        assert!((a - a_jkr).abs() < 1e-2);
        for ratio in [1.2, 2.0, 3.0] {
            let md = dugdale_gap(lambda, a, c / a, ratio);
            let jkr = jkr_gap(a_jkr, ratio);
            assert!((md - jkr).abs() < 2e-2 * jkr, "x {ratio}: {md} vs {jkr}");
        }
    }

    #[test]
    fn jkr_gap_closes_at_the_edge_and_matches_the_approach_far_away() {
        let a = 1.3;
        assert!(jkr_gap(a, 1.0).abs() < 1e-15);
        let x = 1e4;
        let far = x * x * a * a / 2.0 - Jkr::approach(a);
        assert!((jkr_gap(a, x) - far).abs() < 1e-8 * far);
    }
}
