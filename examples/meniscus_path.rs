//! The meniscus model's detachment path from Rust: R = 50 nm, E = 1 GPa, ν = 0.3, water at
//! 300 K and RH = 5 %; its landmarks and the two pull-offs in SI.
//!
//!     cargo run --release --example meniscus_path

use pulloff::models::meniscus::MeniscusModel;
use pulloff::models::{Conditions, Model, PathRequest};

pub fn main() -> Result<(), pulloff::models::ModelError> {
    let run =
        MeniscusModel::default().path(&Conditions::paper_sphere(0.05), &PathRequest::default())?;
    println!(
        "{} points, lambda = {:.4}",
        run.points.len(),
        run.derived.lambda
    );
    for l in &run.landmarks {
        let s = l.state;
        println!(
            "{:>2}: F = {:+.6e} N, a = {:.6e} m, delta = {:+.6e} m",
            l.label, s.force, s.contact_radius, s.approach
        );
    }
    if let Some(c) = run.pulloffs.fixed_load {
        println!(
            "fixed-load pull-off  F = {:.6e} N (4 pi R gamma = {:.6e} N)",
            c.force,
            run.derived.point_contact_force()
        );
    }
    if let Some(h) = run.pulloffs.fixed_grips {
        println!(
            "fixed-grips pull-off at delta = {:.6e} m (-z* = {:.6e} m)",
            h.approach, -run.derived.meniscus_height
        );
    }
    Ok(())
}
