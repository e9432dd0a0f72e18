//! The `ridegen` command-line tool; all logic lives in the library (`ridegen::cli`).
//!
//! Besides the allocator, this file owns what must happen before any library's constructor
//! runs ([`before_constructors`]): a command that solves no LMI should not pay for OpenBLAS's
//! thread pool or for a huge page it never needed.

/// mimalloc instead of the system allocator: the symbolic engine allocates many small nodes,
/// and with glibc's malloc a fifth of the 8-DOF derivation went to `malloc`/`free` (the
/// benchmarks use the same allocator, so their figures are the tool's).
#[global_allocator]
static ALLOCATOR: mimalloc::MiMalloc = mimalloc::MiMalloc;

/// The cores this process may run on, as it was started; [`before_constructors`] pins it to
/// one of them until `main` gives them all back.
#[cfg(target_os = "linux")]
static STARTING_AFFINITY: std::sync::OnceLock<libc::cpu_set_t> = std::sync::OnceLock::new();

/// Runs before every constructor of the process: the dynamic loader calls the executable's
/// `.preinit_array` before the initialisers of its libraries (OpenBLAS's) and before the
/// executable's own (mimalloc's, Rust's runtime).
///
/// * OpenBLAS starts its thread pool in its constructor, one thread per core it may run on
///   (fewer with `OPENBLAS_NUM_THREADS`), and the idle threads spin on `sched_yield`: on the
///   8-DOF `derive`, an eighth of the process's CPU. ridegen runs OpenBLAS on one thread
///   anyway (`control::lmi::assemble`, before its first solve, for results that do not
///   depend on the core count), so the pool is never used. The process is pinned to one
///   core while the constructors run, so that OpenBLAS sees one and starts no thread; `main`
///   restores the starting cores. (Setting `OPENBLAS_NUM_THREADS` here has no effect: glibc
///   resets the environment to the one the process was started with when libc initialises.)
/// * Transparent huge pages are turned off before mimalloc's first allocation, which would
///   otherwise fault in (and have the kernel zero) a whole 2 MiB page for the few bytes that
///   Rust's runtime allocates before `main` (`cli::without_transparent_huge_pages` says why
///   the process runs without them at all).
#[cfg(target_os = "linux")]
extern "C" fn before_constructors() {
    ridegen::cli::without_transparent_huge_pages();
    // SAFETY: plain system calls on a `cpu_set_t` of this frame; nothing else runs yet.
    unsafe {
        let mut starting: libc::cpu_set_t = std::mem::zeroed();
        let size = std::mem::size_of::<libc::cpu_set_t>();
        if libc::sched_getaffinity(0, size, &mut starting) != 0 || libc::CPU_COUNT(&starting) < 2 {
            return;
        }
        let Some(first) =
            (0..libc::CPU_SETSIZE as usize).find(|&cpu| libc::CPU_ISSET(cpu, &starting))
        else {
            return;
        };
        let mut one: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(first, &mut one);
        if libc::sched_setaffinity(0, size, &one) == 0 {
            let _ = STARTING_AFFINITY.set(starting);
        }
    }
}

#[cfg(target_os = "linux")]
#[used]
#[unsafe(link_section = ".preinit_array")]
static BEFORE_CONSTRUCTORS: extern "C" fn() = before_constructors;

fn main() {
    #[cfg(target_os = "linux")]
    if let Some(starting) = STARTING_AFFINITY.get() {
        // SAFETY: a plain system call with a valid `cpu_set_t`. Every later thread (the
        // worker, the solvers') inherits the restored set.
        let restored =
            unsafe { libc::sched_setaffinity(0, std::mem::size_of::<libc::cpu_set_t>(), starting) };
        if restored != 0 {
            eprintln!(
                "error: internal error: cannot restore the process's CPU affinity: {}",
                std::io::Error::last_os_error()
            );
            std::process::exit(1);
        }
    }
    std::process::exit(ridegen::cli::main());
}
