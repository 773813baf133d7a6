//! The `pulloff` command: parses arguments and calls the library.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use pulloff::{report, scene};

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
    }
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
    let outcome = scene::execute(&scene, &mut || bar.inc(1));
    bar.finish_and_clear();
    match report::write_outputs(&dir, &scene, &outcome) {
        Ok(files) => {
            println!(
                "{}: {} runs, {} files in {}",
                scene.name,
                outcome.runs.len(),
                files.len(),
                dir.display()
            );
        }
        Err(e) => {
            eprintln!("error: writing outputs: {e}");
            return ExitCode::from(1);
        }
    }
    if outcome.failures > 0 {
        for r in outcome.runs.iter().filter_map(|r| r.error.as_ref()) {
            eprintln!("error: {r}");
        }
        eprintln!(
            "{} of {} runs failed (the others are written)",
            outcome.failures,
            outcome.runs.len()
        );
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}
