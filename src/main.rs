//! The `ridegen` command-line tool; all logic lives in the library (`ridegen::cli`).
//!
//! Besides the allocator, this file owns what must happen before any constructor runs
//! ([`before_constructors`]): a command should not pay for a huge page it never needed.

/// mimalloc instead of the system allocator: the symbolic engine allocates many small nodes,
/// which glibc's malloc serves markedly slower (README, "Speed"); the benchmarks use the
/// same allocator, so their figures are the tool's.
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// Runs before every constructor of the process: the dynamic loader calls the executable's
/// `.preinit_array` before the initialisers of its libraries and of the executable itself
/// (mimalloc's, Rust's runtime). Transparent huge pages are turned off before mimalloc's first
/// allocation, which would otherwise fault in (and have the kernel zero) a whole 2 MiB page for
/// the few bytes that Rust's runtime allocates before `main` (`cli::without_transparent_huge_pages`
/// says why the process runs without them at all).
#[cfg(target_os = "linux")]
extern "C" fn before_constructors() {
    ridegen::cli::without_transparent_huge_pages();
}

#[cfg(target_os = "linux")]
#[used]
#[unsafe(link_section = ".preinit_array")]
static BEFORE_CONSTRUCTORS: extern "C" fn() = before_constructors;

fn main() {
    std::process::exit(ridegen::cli::main());
}
