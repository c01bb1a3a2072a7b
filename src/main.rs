use clap::Parser;
use std::process::ExitCode;

/// mimalloc instead of the system allocator. A proposal allocates buffers of n² and n²·k
/// doubles that grow with every evaluation; glibc serves each above its (adaptive) mmap
/// threshold from fresh pages and returns them on free, so every fit paid ~11,000 page
/// faults over a 120-evaluation 10-D run; mimalloc keeps and reuses them (about 180).
/// Results do not depend on the allocator.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    spotlang::cli::output::guard(|| spotlang::cli::run(spotlang::cli::Cli::parse()))
}
