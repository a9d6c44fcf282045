use clap::Parser;

fn main() {
    let cli = photonlab::cli::Cli::parse();
    if let Err(e) = photonlab::cli::commands::main_with(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
