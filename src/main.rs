//! The `ridegen` command-line tool; all logic lives in the library (`ridegen::cli`).
//!
//! Besides the allocator, this file owns what must happen before any constructor runs
//! ([`before_constructors`]): a command should not pay for a huge page it never needed, nor
//! for allocator bookkeeping sized for gigabytes or freeing its memory piece by piece at exit.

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
    allocator_defaults();
}

/// mimalloc's options that ridegen sets (`mi_option_e` in mimalloc's `mimalloc.h`, whose
/// numbers stay fixed: a retired option keeps its place as `deprecated_…`). `libmimalloc-sys`
/// exports no constants for these two, so they are written here, and the test
/// `cli::the_binary_sets_the_allocator_s_defaults` checks them by name: mimalloc's verbose
/// start lists each option's name and value, and a number that named another option would
/// leave these two at their own defaults.
#[cfg(target_os = "linux")]
const MI_OPTION_DESTROY_ON_EXIT: std::ffi::c_int = 22;
#[cfg(target_os = "linux")]
const MI_OPTION_ARENA_RESERVE: std::ffi::c_int = 23;

#[cfg(target_os = "linux")]
unsafe extern "C" {
    /// Sets an option's default: its `MIMALLOC_…` environment variable still overrides it.
    fn mi_option_set_default(option: std::ffi::c_int, value: std::ffi::c_long);
}

/// Defaults of mimalloc's options for a short process (README, "Speed", "Start-up"), set
/// before mimalloc reads them at its first allocation:
///
/// * `destroy_on_exit` 2: at exit mimalloc does not collect its heaps and return their
///   memory page run by page run (`madvise`), which the kernel's teardown of the process
///   does anyway;
/// * `arena_reserve` 64 MiB instead of 1 GiB: the first arena's bookkeeping, which is
///   zeroed when it is reserved, is sized by the arena (a process that needs more gets
///   further arenas, eight at a size before the size doubles).
#[cfg(target_os = "linux")]
fn allocator_defaults() {
    // SAFETY: mimalloc's documented API; it only stores the values, before any allocation.
    unsafe {
        mi_option_set_default(MI_OPTION_DESTROY_ON_EXIT, 2);
        mi_option_set_default(MI_OPTION_ARENA_RESERVE, 64 << 10); // in KiB
    }
}

#[cfg(target_os = "linux")]
#[used]
#[unsafe(link_section = ".preinit_array")]
static BEFORE_CONSTRUCTORS: extern "C" fn() = before_constructors;

fn main() {
    std::process::exit(ridegen::cli::main());
}
