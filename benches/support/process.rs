//! CPU time of whole `ridegen` processes, for the benchmarks that time the binary as a user
//! runs it (`build.rs`, `startup.rs`): on a machine shared with other jobs the wall clock
//! depends on their load, the CPU time much less.

use std::path::PathBuf;
use std::time::Duration;

/// User and system CPU time of the waited-for children of this process so far.
pub fn children_cpu() -> (Duration, Duration) {
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage writes a `rusage` into the pointer it is given.
    let usage = unsafe {
        assert_eq!(
            libc::getrusage(libc::RUSAGE_CHILDREN, usage.as_mut_ptr()),
            0
        );
        usage.assume_init()
    };
    let time = |t: libc::timeval| {
        Duration::from_secs(t.tv_sec as u64) + Duration::from_micros(t.tv_usec as u64)
    };
    (time(usage.ru_utime), time(usage.ru_stime))
}

/// The binary to measure: `RIDEGEN_BIN` (another build, for before/after figures), else this
/// package's.
pub fn ridegen_binary() -> PathBuf {
    std::env::var_os("RIDEGEN_BIN")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_ridegen")))
}
