use clap::Parser;
use std::process::ExitCode;

/// mimalloc instead of the system allocator. A proposal allocates buffers of n² and n²·k
/// doubles that grow with every evaluation; glibc serves each above its (adaptive) mmap
/// threshold from fresh pages and returns them on free, so every fit paid ~11,000 page
/// faults over a 120-evaluation 10-D run; mimalloc keeps and reuses them (about 180).
/// It is built without transparent huge pages (Cargo.toml): with them each fresh 2 MiB of an
/// arena is cleared, or compacted for, at its first touch, and the BBOB cases at D = 10 took
/// 9-20 % more tuner CPU per proposal on a Zen 5 EPYC whose kernel grants them on request.
/// Results do not depend on the allocator.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() -> ExitCode {
    spotlang::cli::output::guard(|| spotlang::cli::run(spotlang::cli::Cli::parse()))
}
