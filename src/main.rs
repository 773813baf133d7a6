//! The `pulloff` command: parses arguments and calls the library.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use pulloff::report::{output_set, OutputError, OutputSet, WriteError};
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
    /// Synthetic measurements for a `fit` study: the scene's main model at its humidities, with
    /// the scene's own inputs as the truth, plus seeded Gaussian noise. Writes CSV (stdout by
    /// default).
    Synth {
        scene: PathBuf,
        /// Relative standard deviation of the noise (0.02 is 2 %); also written as each row's
        /// sigma. 0 gives exact values and no sigma column.
        #[arg(long, default_value_t = 0.02)]
        noise: f64,
        /// Seed of the noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// What is measured.
        #[arg(long, value_enum, default_value_t = cli::synth::ObservableArg::FixedLoad)]
        observable: cli::synth::ObservableArg,
        /// The cantilever (N/m) of a spring observable.
        #[arg(long)]
        stiffness: Option<f64>,
        /// Output file (written whole or not at all); stdout by default.
        #[arg(long)]
        out: Option<PathBuf>,
    },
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
        Command::Synth {
            scene,
            noise,
            seed,
            observable,
            stiffness,
            out,
        } => synth(&scene, noise, seed, observable, stiffness, out),
    }
}

fn synth(
    path: &std::path::Path,
    noise: f64,
    seed: u64,
    observable: cli::synth::ObservableArg,
    stiffness: Option<f64>,
    out: Option<PathBuf>,
) -> ExitCode {
    let scene = match scene::load(path) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
    };
    let text = match cli::synth::csv(&scene, observable, stiffness, noise, seed) {
        Ok(t) => t,
        Err(e) if e.starts_with("--") => {
            eprintln!("error: {e}");
            return ExitCode::from(2);
        }
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    match out {
        None => {
            print!("{text}");
            ExitCode::SUCCESS
        }
        Some(file) => {
            let dir = match file.parent() {
                Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
                _ => PathBuf::from("."),
            };
            let Some(name) = file.file_name().and_then(|n| n.to_str()) else {
                eprintln!("error: --out = {}: allowed a file name", file.display());
                return ExitCode::from(2);
            };
            match pulloff::report::write_atomic(&dir, name, text.as_bytes()) {
                Ok(_) => {
                    eprintln!("wrote {}", file.display());
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: writing {}: {e}", file.display());
                    ExitCode::from(1)
                }
            }
        }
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
    if let Err(e) = output_set::catch_interrupts() {
        eprintln!("warning: {e}");
    }
    // Before any computing: a folder that must not be replaced is refused at once.
    let staging = match OutputSet::begin(&dir) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return output_exit(&e);
        }
    };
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
    let mut staging = Some(staging);
    // The interruption check between runs: a signal ends the process after the run in progress.
    let records = report::collect(&scene, &mut || {
        bar.inc(1);
        if let Some(signal) = output_set::interrupted() {
            bar.finish_and_clear();
            // The staging folder goes now: `exit` runs no destructors.
            drop(staging.take());
            eprintln!("{}", interrupted_message(signal, &dir));
            std::process::exit(128 + signal);
        }
    });
    bar.finish_and_clear();
    let Some(staging) = staging else {
        return ExitCode::from(1);
    };
    let runs = records.iter().filter(|r| r.study.is_some()).count();
    let written = report::write_set(&staging, &scene, &records)
        .and_then(|()| staging.commit().map_err(WriteError::from));
    match written {
        Ok(set) => {
            println!(
                "{}: {} runs, {} files in {}",
                scene.name,
                runs,
                set.files.len(),
                set.dir.display()
            );
        }
        Err(WriteError::Output(OutputError::Interrupted { signal })) => {
            eprintln!("{}", interrupted_message(signal, &dir));
            return exit_code(128 + signal);
        }
        Err(WriteError::Output(e)) => {
            eprintln!("error: writing outputs: {e}");
            return output_exit(&e);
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

fn interrupted_message(signal: i32, dir: &std::path::Path) -> String {
    format!(
        "interrupted by signal {signal}: nothing written, {} left as it was",
        dir.display()
    )
}

fn exit_code(code: i32) -> ExitCode {
    ExitCode::from(u8::try_from(code).unwrap_or(1))
}

/// 2 for a folder that is not pulloff's (invalid input), 128 + the signal for an interruption,
/// else 1.
fn output_exit(e: &OutputError) -> ExitCode {
    match e {
        OutputError::Interrupted { signal } => exit_code(128 + signal),
        e if e.is_refusal() => ExitCode::from(2),
        _ => ExitCode::from(1),
    }
}
