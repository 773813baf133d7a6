//! The `pulloff` command: everything is in [`pulloff::cli`].

fn main() -> std::process::ExitCode {
    pulloff::cli::main()
}
