//! The `pulloff` command: parses arguments and calls the library.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use pulloff::{report, scene};

mod cli;

#[derive(Parser)]
#[command(
    name = "pulloff",
    version,
    about = "Equilibrium paths and pull-off of adhering elastic spheres in humid air"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scene: write results.json, one CSV per path and the SVG plots into the output folder.
    Run {
        scene: PathBuf,
        /// Output folder (default: output/<scene name>/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Validate a scene without running it.
    Check { scene: PathBuf },
    /// Print the JSON Schema of scenes.
    Schema,
    /// Measure speed against error: writes bench.md, bench.csv and work_precision.svg.
    Bench {
        /// A shorter ladder and fewer repetitions (under a minute).
        #[arg(long)]
        quick: bool,
        /// Output folder (default: output/bench/).
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Schema => {
            let schema = schemars::schema_for!(scene::file::SceneFile);
            match serde_json::to_string_pretty(&schema) {
                Ok(s) => {
                    println!("{s}");
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    ExitCode::from(1)
                }
            }
        }
        Command::Check { scene } => match scene::load(&scene) {
            Ok(s) => {
                println!(
                    "{}: valid ({} models, {} humidities, {} studies, {} plots)",
                    s.name,
                    s.models.len(),
                    s.humidities.len(),
                    s.studies.len(),
                    s.plots.len()
                );
                ExitCode::SUCCESS
            }
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Command::Run { scene, out } => run(&scene, out),
        Command::Bench { quick, out } => bench(quick, out),
    }
}

fn bench(quick: bool, out: Option<PathBuf>) -> ExitCode {
    let dir = out.unwrap_or_else(|| PathBuf::from("output").join("bench"));
    let started = std::time::Instant::now();
    let report = cli::bench::run(quick, |what| eprintln!("bench: {what}"));
    let header = format!(
        "Measured {} on {} ({} cores available), {}, `pulloff bench{}`, {:.0} s in all.",
        cli::bench::today(),
        cli::bench::machine(),
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        std::env::consts::ARCH,
        if quick { " --quick" } else { "" },
        started.elapsed().as_secs_f64()
    );
    let md = cli::bench::markdown(&report, &header);
    let svg = match pulloff::report::plot::render_svg(&cli::bench::figure(&report)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let write = || -> std::io::Result<()> {
        std::fs::create_dir_all(&dir)?;
        pulloff::report::write_atomic(&dir, "bench.md", md.as_bytes())?;
        let csv = cli::bench::table(&report).render();
        pulloff::report::write_atomic(&dir, "bench.csv", csv.as_bytes())?;
        pulloff::report::write_atomic(&dir, "work_precision.svg", svg.as_bytes())?;
        Ok(())
    };
    if let Err(e) = write() {
        eprintln!("error: writing {}: {e}", dir.display());
        return ExitCode::from(1);
    }
    println!("{md}");
    println!("written to {}", dir.display());
    ExitCode::SUCCESS
}

fn run(path: &std::path::Path, out: Option<PathBuf>) -> ExitCode {
    let scene = match scene::load(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let dir = out.unwrap_or_else(|| PathBuf::from("output").join(&scene.name));
    let bar = if std::io::stderr().is_terminal() {
        let bar = ProgressBar::new(scene::run_count(&scene) as u64);
        if let Ok(style) =
            ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} runs {elapsed}")
        {
            bar.set_style(style);
        }
        bar.set_message(scene.name.clone());
        bar
    } else {
        ProgressBar::hidden()
    };
    let records = report::collect(&scene, &mut || bar.inc(1));
    bar.finish_and_clear();
    let runs = records.iter().filter(|r| r.study.is_some()).count();
    match report::write_outputs(&dir, &scene, &records) {
        Ok(files) => {
            println!(
                "{}: {} runs, {} files in {}",
                scene.name,
                runs,
                files.len(),
                dir.display()
            );
        }
        Err(e) => {
            eprintln!("error: writing outputs: {e}");
            return ExitCode::from(1);
        }
    }
    let failures: Vec<&String> = records
        .iter()
        .filter_map(|r| r.result.as_ref().err())
        .collect();
    if !failures.is_empty() {
        for e in &failures {
            eprintln!("error: {e}");
        }
        eprintln!(
            "{} of {} runs failed (the others are written)",
            failures.len(),
            runs
        );
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}
