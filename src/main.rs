use clap::Parser;

/// Big blocks on transparent huge pages (see `photonlab::huge_alloc` for why).
#[global_allocator]
static ALLOC: photonlab::huge_alloc::HugePageAlloc = photonlab::huge_alloc::HugePageAlloc;

fn main() {
    let cli = photonlab::cli::Cli::parse();
    if let Err(e) = photonlab::cli::commands::main_with(cli) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
