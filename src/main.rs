use std::process::ExitCode;

use nalgebra::vector;
use pulloff::continuation::{continuation, Heading, Settings, Start};
use pulloff::demo::SCurve;

fn main() -> ExitCode {
    let start = Start {
        chart: 0,
        point: vector![-1.5, -1.875],
        fixed: 1,
        heading: Heading::increasing(0),
    };
    let settings = Settings {
        max_arclength: 8.0,
        ..Settings::default()
    };
    match continuation(&SCurve::default(), &start, &settings) {
        Ok(branch) => {
            println!("S-curve x^3 - x - lambda = 0, traced from x = -1.5:");
            for e in &branch.events {
                println!(
                    "  {} at x = {:+.15}, lambda = {:+.15} (arclength {:.6})",
                    e.name, e.x[0], e.x[1], e.arclength
                );
            }
            println!(
                "  exact: x = -+1/sqrt(3), lambda = +-2/(3 sqrt(3)) = {:.15}",
                2.0 / (3.0 * 3f64.sqrt())
            );
            println!("  {:?}", branch.stats);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
