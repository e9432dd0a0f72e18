//! The `ridegen` command-line tool; all logic lives in the library (`ridegen::cli`).

/// mimalloc instead of the system allocator: the symbolic engine allocates many small nodes,
/// and with glibc's malloc a fifth of the 8-DOF derivation went to `malloc`/`free` (the
/// benchmarks use the same allocator, so their figures are the tool's).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    std::process::exit(ridegen::cli::main());
}
