//! Maugis–Dugdale's whole force-curve cycle, with its branch out of contact (docs/physics.md,
//! "Maugis–Dugdale out of contact"): the snap-in at the gap h₀, the landings and the jumps'
//! energies against an independent solve written here: Maugis' own (A, m) form of the contact
//! branch by bisection, the branch out of contact in closed form, Gauss–Legendre quadrature.

use std::f64::consts::PI;

use pulloff::models::maugis_dugdale::MaugisDugdaleModel;
use pulloff::models::{Conditions, ForceCurve, LandingOn, Model, PathRequest, SiCycleJump};
use pulloff::scene::default_path_settings;

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn bisect(f: impl Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    let f_lo = f(lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (f(mid) > 0.0) == (f_lo > 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// m = c/a on the contact branch at A, from Maugis' zone equation
/// (λA²/2)[√(m²−1) + (m²−2) arccos(1/m)] + (4λ²A/3)[√(m²−1) arccos(1/m) − m + 1] = 1,
/// by bisection in ln m.
fn m_of(l: f64, a: f64) -> f64 {
    let zone = |ln_m: f64| {
        let m: f64 = ln_m.exp();
        let s = (m * m - 1.0).sqrt();
        let t = (1.0 / m).acos();
        0.5 * l * a * a * (s + (m * m - 2.0) * t) + 4.0 * l * l * a / 3.0 * (s * t - m + 1.0) - 1.0
    };
    bisect(zone, 0.0, 60.0).exp()
}

/// (P, Δ) on the contact branch at A: P = A³ − λA²[√(m²−1) + m² arccos(1/m)],
/// Δ = A² − (4/3)λA√(m²−1).
fn contact(l: f64, a: f64) -> (f64, f64) {
    let m = m_of(l, a);
    let s = (m * m - 1.0).sqrt();
    let t = (1.0 / m).acos();
    (
        a * a * a - l * a * a * (s + m * m * t),
        a * a - 4.0 / 3.0 * l * a * s,
    )
}

/// dΔ/dA on the contact branch, by a five-point central difference.
fn approach_rate(l: f64, a: f64) -> f64 {
    let h = 1e-4 * a;
    let d = |x: f64| contact(l, x).1;
    (d(a - 2.0 * h) - 8.0 * d(a - h) + 8.0 * d(a + h) - d(a + 2.0 * h)) / (12.0 * h)
}

/// Out of contact at zone radius c̄: (P, Δ) = (−(π/2)λc̄², c̄²/2 − (8/3π)λc̄ − 2/(πλ)).
fn bridge(l: f64, c: f64) -> (f64, f64) {
    (
        -0.5 * PI * l * c * c,
        0.5 * c * c - 8.0 * l * c / (3.0 * PI) - 2.0 / (PI * l),
    )
}

/// The zone radius where the contact branch reaches A = 0:
/// (πλ/4)c̄² + (4λ²/3)(π/2 − 1)c̄ = 1.
fn c_end(l: f64) -> f64 {
    let (qa, qb) = (0.25 * PI * l, 4.0 * l * l / 3.0 * (0.5 * PI - 1.0));
    (-qb + (qb * qb + 4.0 * qa).sqrt()) / (2.0 * qa)
}

/// ∫ f over [a, b] by composite 8-point Gauss–Legendre on `panels` panels.
fn gauss(f: impl Fn(f64) -> f64, a: f64, b: f64, panels: usize) -> f64 {
    const X: [f64; 4] = [
        0.183_434_642_495_649_8,
        0.525_532_409_916_329,
        0.796_666_477_413_626_7,
        0.960_289_856_497_536_3,
    ];
    const W: [f64; 4] = [
        0.362_683_783_378_362,
        0.313_706_645_877_887_3,
        0.222_381_034_453_374_5,
        0.101_228_536_290_376_3,
    ];
    let h = (b - a) / panels as f64;
    (0..panels)
        .map(|i| {
            let (lo, hi) = (a + i as f64 * h, a + (i + 1) as f64 * h);
            let (m, r) = (0.5 * (lo + hi), 0.5 * (hi - lo));
            X.iter()
                .zip(W)
                .map(|(&x, w)| w * r * (f(m - r * x) + f(m + r * x)))
                .sum::<f64>()
        })
        .sum()
}

fn cycles(c: &Conditions, springs: &[f64]) -> Vec<ForceCurve> {
    MaugisDugdaleModel
        .force_curve(c, springs, None, &default_path_settings())
        .unwrap()
        .force_curves
}

fn energy(j: &Option<SiCycleJump>) -> f64 {
    j.as_ref().map_or(0.0, |j| j.energy_dissipated)
}

/// ∮ F dZ over the cycle's points by the trapezoid rule, and its error estimated from every
/// other point.
fn trapezoid(f: &ForceCurve) -> (f64, f64) {
    let pts: Vec<(f64, f64)> = f
        .approach
        .iter()
        .chain(&f.retract)
        .map(|p| (p.piezo, p.state.force))
        .collect();
    let area = |p: &[(f64, f64)]| {
        p.windows(2)
            .map(|w| 0.5 * (w[0].1 + w[1].1) * (w[1].0 - w[0].0))
            .sum::<f64>()
    };
    let coarse: Vec<(f64, f64)> = pts
        .iter()
        .enumerate()
        .filter(|(i, p)| {
            let vertical = |j: usize| pts.get(j).is_some_and(|q| q.0 == p.0);
            i % 2 == 0 || *i + 1 == pts.len() || vertical(i + 1) || (*i > 0 && vertical(i - 1))
        })
        .map(|(_, p)| *p)
        .collect();
    let fine = area(&pts);
    (fine, (fine - area(&coarse)).abs())
}

#[test]
fn the_snap_in_at_h0_lands_on_the_contact_branch_where_an_independent_solve_puts_it() {
    // λ ≈ 1.7 at 30 % (above λ* = 0.938): the branch out of contact is unstable under every
    // spring, so the tip snaps in from the free state at δ = −h₀ onto the contact branch.
    let c = Conditions::paper_sphere(0.3);
    let d = c.derive().unwrap();
    let (u, l) = (d.units, d.lambda);
    assert!(l > 0.938, "lambda = {l}");
    let springs = [0.1, 10.0, 1000.0];
    let f_c = MaugisDugdaleModel
        .pulloff(&c, &PathRequest::default())
        .unwrap()
        .pulloffs
        .fixed_load
        .unwrap()
        .force;
    let (mut worst_landing, mut worst_energy) = (0f64, 0f64);
    for (curve, &k) in cycles(&c, &springs).iter().zip(&springs) {
        let kbar = k * u.approach / u.force;
        let j = curve.approach_jump.as_ref().expect("a snap-in");
        // The free state ends where the gap reaches h₀ = z*: the snap-in is there, force 0.
        assert!(rel(j.piezo, -d.meniscus_height) < 1e-13, "k = {k}");
        assert_eq!(j.state.force, 0.0);
        assert_eq!(j.landing_on, LandingOn::Contact);
        // The landing: the first root of g = P + k̄(Δ − Z̄) on the contact branch from A = 0,
        // Z̄ = −2/(πλ) (none out of contact: g < 0 there).
        let z = -2.0 / (PI * l);
        let g = |a: f64| {
            let (p, delta) = contact(l, a);
            p + kbar * (delta - z)
        };
        let grid: Vec<f64> = (1..=4000).map(|i| 1e-3 * i as f64).collect();
        let w = grid.windows(2).find(|w| g(w[0]) * g(w[1]) < 0.0).unwrap();
        let a_l = bisect(g, w[0], w[1]);
        let (p_l, delta_l) = contact(l, a_l);
        worst_landing = worst_landing
            .max(rel(j.landing.contact_radius, a_l * u.length))
            .max(rel(j.landing.force, p_l * u.force))
            .max(rel(j.landing.approach, delta_l * u.approach));
        // Its energy, −∫ g dΔ from the free end along the branch out of contact to A = 0,
        // then along the contact branch to the landing.
        let c0 = c_end(l);
        let out = gauss(
            |cc| {
                let (p, delta) = bridge(l, cc);
                (p + kbar * (delta - z)) * (cc - 8.0 * l / (3.0 * PI))
            },
            0.0,
            c0,
            64,
        );
        let on = gauss(|a| g(a) * approach_rate(l, a), 0.0, a_l, 64);
        // The two parts cancel (by 14× at k = 1000 N/m): the error is measured against their
        // gross size, which is what the quadrature's own error scales with.
        let e = -(out + on) * u.force * u.approach;
        let gross = (out.abs() + on.abs()) * u.force * u.approach;
        worst_energy = worst_energy.max((j.energy_dissipated - e).abs() / gross);
        // The loop closes: ∮ F dZ against the two jumps, and on the points.
        let sum = energy(&curve.approach_jump) + energy(&curve.retract_jump);
        // (Achieved 9e-11: each jump's energy is summed the way with the smaller gross
        // integrand, the loop as ∫P dΔ + ΔP²/2k̄.)
        let loop_error = rel(curve.hysteresis_energy.unwrap(), sum);
        assert!(loop_error < 2e-10, "k = {k}: {loop_error:e}");
        let (area, error) = trapezoid(curve);
        assert!(
            (area - sum).abs() <= error,
            "k = {k}: {area:e} ± {error:e} vs {sum:e}"
        );
        assert!(rel(curve.adhesion_force, f_c) < 1e-12, "k = {k}");
    }
    // Achieved: the landing 1e-12 (Newton-corrected points, Brent on Z̄), the energy 6e-10 of its
    // gross parts (the engine's 3-point Gauss on its steps; this test's own quadrature, with a
    // finite-difference dΔ/dA, agrees with itself on 4× the panels to 3e-11).
    assert!(worst_landing < 1e-11, "landing {worst_landing:e}");
    assert!(worst_energy < 1e-9, "snap-in energy {worst_energy:e}");
}

#[test]
fn at_small_lambda_the_tip_follows_the_branch_out_of_contact_and_leaves_it_where_z_folds() {
    // λ ≈ 0.2 at 90 %: stiff springs k̄ > πλ land out of contact on approach and snap off out
    // of contact on retract, both where the closed form of that branch puts them.
    small_lambda_case(&Conditions::paper_sphere(0.9), &[100.0, 1e4, 1e6]);
    // λ = 2.6e-4 (a 1 nm sphere of 100 GPa at 98 %): the landing 2c* = 4.6e-4 lies inside the
    // path's last step, next to the free end, and that step holds the fold c* too.
    let tiny = Conditions {
        sphere: pulloff::models::Sphere {
            radius: 1e-9,
            youngs_modulus: 1e11,
            poisson_ratio: 0.3,
        },
        ..Conditions::paper_sphere(0.98)
    };
    let d = tiny.derive().unwrap();
    let (u, l) = (d.units, d.lambda);
    let c_m = 8.0 * l / (3.0 * PI);
    let springs = [0.1, 1.0, 1e3];
    for (curve, &k) in cycles(&tiny, &springs).iter().zip(&springs) {
        let kbar = k * u.approach / u.force;
        let c_star = c_m * kbar / (kbar - PI * l);
        let j = curve.approach_jump.as_ref().unwrap();
        assert_eq!(j.landing_on, LandingOn::Bridge, "k = {k}");
        // The zone radius 2c* ≈ 4.5e-4 ℓ: Z̄ ≈ −h̄₀ = −2435 there carries rounding of ε h̄₀, and
        // dZ̄/dc̄ = c_m at the landing, so c̄ is determined to ε h̄₀ / c_m, relatively
        // ε h̄₀ / (c_m 2c*) ≈ 5e-6: the bound is twice that conditioning.
        let zone = j.landing.meniscus_radius.unwrap() / u.length;
        let conditioning = f64::EPSILON * (2.0 / (PI * l)) / (c_m * 2.0 * c_star);
        assert!(
            rel(zone, 2.0 * c_star) < 2.0 * conditioning,
            "k = {k}: {zone} vs {} (conditioning {conditioning:e})",
            2.0 * c_star
        );
        assert!(rel(j.piezo, -d.meniscus_height) < 1e-13);
        let off = curve.retract_jump.as_ref().unwrap();
        assert_eq!(off.landing_on, LandingOn::Free, "k = {k}");
        let (p_j, delta_j) = bridge(l, c_star);
        assert!(
            rel(off.piezo, (delta_j + p_j / kbar) * u.approach) < 1e-12,
            "k = {k}"
        );
    }
}

fn small_lambda_case(c: &Conditions, springs: &[f64]) {
    let d = c.derive().unwrap();
    let (u, l) = (d.units, d.lambda);
    assert!(l < 0.938, "lambda = {l}");
    let c0 = c_end(l);
    let c_m = 8.0 * l / (3.0 * PI);
    let (mut worst, mut worst_energy) = (0f64, 0f64);
    for (curve, &k) in cycles(c, springs).iter().zip(springs) {
        let kbar = k * u.approach / u.force;
        assert!(kbar > PI * l, "k = {k}");
        // Z̄ = Δ + P/k̄ along the branch out of contact folds at c* = c_m k̄/(k̄ − πλ); the
        // approach from the free state at Z̄ = −2/(πλ) lands at c_L = 2c*.
        let c_star = c_m * kbar / (kbar - PI * l);
        assert!(2.0 * c_star < c0, "k = {k}: the landing is out of contact");
        let j = curve.approach_jump.as_ref().unwrap();
        assert_eq!(j.landing_on, LandingOn::Bridge);
        assert_eq!(j.landing.contact_radius, 0.0);
        let (p_l, delta_l) = bridge(l, 2.0 * c_star);
        worst = worst
            .max(rel(j.landing.force, p_l * u.force))
            .max(rel(j.landing.approach, delta_l * u.approach));
        // −∫ g dΔ in closed form: g = P + k̄(Δ − Z̄), and ∫ k̄(Δ − Z̄) dΔ between two states of
        // the same Z̄ is (P₂² − P₁²)/2k̄; ∫ P dΔ = −(π/2)λ [c̄⁴/4 − c_m c̄³/3] along the branch.
        let p_dd = |cc: f64| -0.5 * PI * l * (cc.powi(4) / 4.0 - c_m * cc.powi(3) / 3.0);
        let e_in = (-p_dd(2.0 * c_star) - p_l * p_l / (2.0 * kbar)) * u.force * u.approach;
        worst_energy = worst_energy.max(rel(j.energy_dissipated, e_in));
        // The snap-off at c*, to the free state at the same Z̄.
        let off = curve.retract_jump.as_ref().unwrap();
        let (p_j, delta_j) = bridge(l, c_star);
        let z_off = delta_j + p_j / kbar;
        assert_eq!(off.landing_on, LandingOn::Free);
        worst = worst
            .max(rel(off.state.force, p_j * u.force))
            .max(rel(off.piezo, z_off * u.approach))
            .max(rel(off.landing.approach, z_off * u.approach));
        // From c* along the branch to its free end, then along F = 0 to Z̄ (no P dΔ there).
        let e_off = (p_dd(c_star) + p_j * p_j / (2.0 * kbar)) * u.force * u.approach;
        worst_energy = worst_energy.max(rel(off.energy_dissipated, e_off));
        let sum = energy(&curve.approach_jump) + energy(&curve.retract_jump);
        let loop_error = rel(curve.hysteresis_energy.unwrap(), sum);
        assert!(loop_error < 1e-14, "k = {k}: {loop_error:e}");
    }
    // Achieved: the states 5e-11 (the landing's Brent on Z̄), the energies 3e-10 (the engine's
    // Gauss quadrature on its steps, against the closed forms).
    assert!(worst < 2e-10, "states {worst:e}");
    assert!(worst_energy < 1e-9, "energies {worst_energy:e}");
}
