//! The `pulloff` command line, as the binary runs it ([`main`]): argument parsing, progress,
//! exit codes, and the command's own tools (the bench, synthetic data, and the independent
//! references the bench and the tests measure against).

mod bench;
mod fit_bench;
mod reference;
mod serve;
mod synth;

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use std::ops::ControlFlow;

use pulloff::report::{output_set, OutputError, OutputSet, SetWriter, WriteError};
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
        /// Threads that compute the runs (default: every core; 1 runs them one after another).
        /// The files are the same whatever the number.
        #[arg(long, value_parser = clap::value_parser!(u16).range(1..=1024))]
        threads: Option<u16>,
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
        #[arg(long, value_enum, default_value_t = synth::ObservableArg::FixedLoad)]
        observable: synth::ObservableArg,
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
    /// Serve a folder of static files over HTTP (the explorer: build it with web/build.sh,
    /// then open the URL printed). Nothing outside the folder is served and folders are not
    /// listed; Ctrl-C stops.
    Serve {
        /// The folder (default: web/dist).
        dir: Option<PathBuf>,
        /// Port; 0 takes any free one.
        #[arg(long, default_value_t = 8080)]
        port: u16,
        /// Address to listen on (127.0.0.1: this machine only; 0.0.0.0: every interface).
        #[arg(long, default_value = "127.0.0.1")]
        host: String,
    },
}

/// The `pulloff` command: parses the process's arguments, runs the subcommand, and returns the
/// exit code (0 success, 1 a numerical failure, 2 invalid input).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Serve { dir, port, host } => serve::serve(
            &dir.unwrap_or_else(|| PathBuf::from("web/dist")),
            &host,
            port,
        ),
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
        Command::Run {
            scene,
            out,
            threads,
        } => {
            let threads = threads.map_or(0, usize::from);
            if let Err(e) = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build_global()
            {
                eprintln!("warning: the thread pool for the runs could not be set up: {e}");
            }
            run(&scene, out)
        }
        Command::Bench { quick, out } => bench_command(quick, out),
        Command::Synth {
            scene,
            noise,
            seed,
            observable,
            stiffness,
            out,
        } => synth_command(&scene, noise, seed, observable, stiffness, out),
    }
}

fn synth_command(
    path: &std::path::Path,
    noise: f64,
    seed: u64,
    observable: synth::ObservableArg,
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
    let text = match synth::csv(&scene, observable, stiffness, noise, seed) {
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
        Some(file) if file.is_dir() => {
            eprintln!(
                "error: --out = {}: a folder; allowed a file name (the CSV to write)",
                file.display()
            );
            ExitCode::from(2)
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

fn bench_command(quick: bool, out: Option<PathBuf>) -> ExitCode {
    let dir = out.unwrap_or_else(|| PathBuf::from("output").join("bench"));
    let started = std::time::Instant::now();
    let report = bench::run(quick, |what| eprintln!("bench: {what}"));
    let header = format!(
        "Measured {} on {} ({} cores available), {}, `pulloff bench{}`, {:.0} s in all.",
        bench::today(),
        bench::machine(),
        std::thread::available_parallelism().map_or(1, |n| n.get()),
        std::env::consts::ARCH,
        if quick { " --quick" } else { "" },
        started.elapsed().as_secs_f64()
    );
    let md = bench::markdown(&report, &header);
    let svg = match pulloff::report::plot::render_svg(&bench::figure(&report)) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {e}");
            return ExitCode::from(1);
        }
    };
    let write = || -> std::io::Result<()> {
        std::fs::create_dir_all(&dir)?;
        pulloff::report::write_atomic(&dir, "bench.md", md.as_bytes())?;
        let csv = bench::table(&report).render();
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

/// A progress bar on stderr when it is a terminal (hidden otherwise).
fn bar(len: Option<u64>, template: &str, message: String) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = match len {
        Some(n) => ProgressBar::new(n),
        None => {
            let b = ProgressBar::new_spinner();
            b.enable_steady_tick(std::time::Duration::from_millis(120));
            b
        }
    };
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    bar.set_message(message);
    bar
}

fn run(path: &std::path::Path, out: Option<PathBuf>) -> ExitCode {
    let checking = bar(
        None,
        "{spinner} {msg} {elapsed}",
        format!("validating {}", path.display()),
    );
    let loaded = scene::load(path);
    checking.finish_and_clear();
    let scene = match loaded {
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
    let progress = bar(
        Some(scene::run_count(&scene) as u64),
        "{msg} [{bar:40}] {pos}/{len} runs {elapsed}",
        scene.name.clone(),
    );
    // Each run is written as it comes; a signal or a failed write stops the runs.
    let mut done = 0usize;
    let written = (|| -> Result<report::Summary, WriteError> {
        let mut writer = SetWriter::new(&staging, &scene)?;
        let mut failed = None;
        let visible = !progress.is_hidden();
        // A fit or a locus, long in itself, also stops at a signal (it polls this check).
        let check = || output_set::interrupted().is_some();
        let flow = crate::models::while_checking(check, || {
            scene::run_each(&scene, &mut |record| {
                done += 1;
                if visible {
                    progress.inc(1);
                }
                if let Err(e) = writer.accept(record) {
                    failed = Some(e);
                    return ControlFlow::Break(());
                }
                match output_set::interrupted() {
                    Some(_) => ControlFlow::Break(()),
                    None => ControlFlow::Continue(()),
                }
            })
        });
        if let Some(e) = failed {
            return Err(e);
        }
        if let (ControlFlow::Break(()), Some(signal)) = (flow, output_set::interrupted()) {
            return Err(OutputError::Interrupted { signal }.into());
        }
        progress.set_message(format!("{}: drawing the plots", scene.name));
        writer.finish()
    })();
    progress.finish_and_clear();
    let committed = written.and_then(|summary| {
        let syncing = bar(
            Some(0),
            "{msg} [{bar:40}] {pos}/{len} files",
            format!("{}: syncing", scene.name),
        );
        let set = staging.commit_with(&mut |done, total| {
            syncing.set_length(total as u64);
            syncing.set_position(done as u64);
        });
        syncing.finish_and_clear();
        Ok((summary, set?))
    });
    let summary = match committed {
        Ok((summary, set)) => {
            println!(
                "{}",
                report::summary_line(&scene.name, &summary, set.files.len(), &set.dir)
            );
            summary
        }
        Err(WriteError::Output(OutputError::Interrupted { signal })) => {
            let total = scene::run_count(&scene);
            eprintln!("{}", interrupted_message(signal, done, total, &dir));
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
    };
    if summary.failed > 0 {
        for e in &summary.failures {
            eprintln!("error: {e}");
        }
        let more = summary.failed - summary.failures.len();
        if more > 0 {
            eprintln!("... and {more} more (each in results.json)");
        }
        eprintln!(
            "{} of {} runs failed (the others are written)",
            summary.failed, summary.runs
        );
        return ExitCode::from(1);
    }
    ExitCode::SUCCESS
}

/// What an interrupted run says: the signal, how many of the scene's runs were computed
/// before it stopped, and that the output folder is as it was.
fn interrupted_message(signal: i32, done: usize, total: usize, dir: &std::path::Path) -> String {
    format!(
        "interrupted by signal {signal} after {done} of {total} runs: nothing written, {} left \
         as it was",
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
