use clap::Parser;

fn main() -> std::process::ExitCode {
    let cli = babble::cli::Cli::parse();
    match babble::cli::main(cli) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("babble: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
