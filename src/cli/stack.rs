//! The stack a command runs on: 256 MiB of its own on the main thread (`stacker`), for the
//! symbolic engine's walks, which recurse once per level of an expression (defence in depth
//! behind the spec's limits on nesting and the engine's depth budget). A second thread would
//! cost its creation, its exit and, while both live, an interrupt of the other core at every
//! unmapping (README, "Speed", "Start-up").
//!
//! Rust's runtime reports the overflow of the stacks it made (the main thread's, each
//! thread's) and knows nothing of this one. So on Unix a handler of SIGSEGV and SIGBUS that
//! knows this stack's guard page reports its overflow as an internal error, exit code 1, as a
//! panic is reported; every other fault goes to the handler installed before it (the
//! runtime's).

use std::sync::atomic::{AtomicUsize, Ordering};

/// The stack's size: at most `expr::budget::MAX_DEPTH` levels of a few hundred bytes to a few
/// kilobytes each. Only the pages a command touches are ever backed by memory.
const COMMAND_STACK_BYTES: usize = 256 << 20;

/// The guard page below the command's stack, `[start, end)`; empty while no command runs.
static GUARD_START: AtomicUsize = AtomicUsize::new(0);
static GUARD_END: AtomicUsize = AtomicUsize::new(0);

/// Runs `command` on the command stack and returns its result.
pub(super) fn on_command_stack<R>(command: impl FnOnce() -> R) -> R {
    stacker::grow(COMMAND_STACK_BYTES, || {
        let _guarded = guard_overflow().then_some(ForgetGuardOnDrop);
        command()
    })
}

/// Forgets the guard page when the command returns or unwinds: once `stacker` frees the
/// stack, a fault at that address is not its overflow.
struct ForgetGuardOnDrop;

impl Drop for ForgetGuardOnDrop {
    fn drop(&mut self) {
        GUARD_END.store(0, Ordering::SeqCst);
        GUARD_START.store(0, Ordering::SeqCst);
    }
}

/// Records the guard page of the stack this runs on (`stacker`'s: one page right below the
/// stack's lowest address, which `stacker::remaining_stack` measures from) and installs the
/// handler; `false` where that cannot be done (then an overflow ends the process by the
/// signal, as the guard page makes it).
#[cfg(unix)]
fn guard_overflow() -> bool {
    use std::sync::Once;
    // SAFETY: sysconf has no preconditions.
    let page = usize::try_from(unsafe { libc::sysconf(libc::_SC_PAGESIZE) }).unwrap_or(0);
    let Some(remaining) = stacker::remaining_stack() else {
        return false;
    };
    if !page.is_power_of_two() {
        return false;
    }
    // `here` is in this frame, less than a page above where `remaining_stack` measured, and
    // the stack's lowest address is page-aligned.
    let marker = 0u8;
    let here = std::ptr::addr_of!(marker) as usize;
    let lowest = here.saturating_sub(remaining) & !(page - 1);
    GUARD_START.store(lowest.saturating_sub(page), Ordering::SeqCst);
    GUARD_END.store(lowest, Ordering::SeqCst);
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        for (signal, previous) in SIGNALS.iter().zip(&PREVIOUS) {
            // SAFETY: a zeroed sigaction is valid (empty mask, no flags); the handler only
            // reads atomics, writes to stderr and exits, or hands the fault on.
            unsafe {
                let mut action: libc::sigaction = std::mem::zeroed();
                action.sa_sigaction = on_fault as *const () as libc::sighandler_t;
                action.sa_flags = libc::SA_SIGINFO | libc::SA_ONSTACK;
                let mut before: libc::sigaction = std::mem::zeroed();
                if libc::sigaction(*signal, &action, &mut before) == 0 {
                    previous.0.store(before.sa_sigaction, Ordering::SeqCst);
                    previous.1.store(before.sa_flags as usize, Ordering::SeqCst);
                }
            }
        }
    });
    true
}

#[cfg(not(unix))]
fn guard_overflow() -> bool {
    false
}

#[cfg(unix)]
const SIGNALS: [libc::c_int; 2] = [libc::SIGSEGV, libc::SIGBUS];

/// The handler and flags each of [`SIGNALS`] had before [`on_fault`].
#[cfg(unix)]
static PREVIOUS: [(AtomicUsize, AtomicUsize); 2] = [
    (AtomicUsize::new(libc::SIG_DFL), AtomicUsize::new(0)),
    (AtomicUsize::new(libc::SIG_DFL), AtomicUsize::new(0)),
];

/// A fault in the command stack's guard page is its overflow: reported, exit code 1. Any
/// other goes to the handler before this one, or, if that was the default, is taken again
/// with the default action.
#[cfg(unix)]
extern "C" fn on_fault(
    signal: libc::c_int,
    info: *mut libc::siginfo_t,
    context: *mut libc::c_void,
) {
    // SAFETY: the kernel passes a valid siginfo to an SA_SIGINFO handler.
    let address = unsafe { (*info).si_addr() } as usize;
    if (GUARD_START.load(Ordering::SeqCst)..GUARD_END.load(Ordering::SeqCst)).contains(&address) {
        const MESSAGE: &[u8] = b"error: internal error (a bug in ridegen; please report it): \
            the command overflowed its stack of 256 MiB\n";
        // SAFETY: write and _exit are async-signal-safe.
        unsafe {
            libc::write(2, MESSAGE.as_ptr().cast(), MESSAGE.len());
            libc::_exit(1);
        }
    }
    let Some(index) = SIGNALS.iter().position(|s| *s == signal) else {
        return;
    };
    let handler = PREVIOUS[index].0.load(Ordering::SeqCst);
    let flags = PREVIOUS[index].1.load(Ordering::SeqCst);
    // SAFETY: the previous handler was installed for this signal, with these flags.
    unsafe {
        if handler == libc::SIG_DFL || handler == libc::SIG_IGN {
            let mut default: libc::sigaction = std::mem::zeroed();
            default.sa_sigaction = libc::SIG_DFL;
            libc::sigaction(signal, &default, std::ptr::null_mut());
        } else if flags & libc::SA_SIGINFO as usize != 0 {
            let previous: extern "C" fn(libc::c_int, *mut libc::siginfo_t, *mut libc::c_void) =
                std::mem::transmute(handler);
            previous(signal, info, context);
        } else {
            let previous: extern "C" fn(libc::c_int) = std::mem::transmute(handler);
            previous(signal);
        }
    }
}

#[cfg(all(test, unix))]
mod tests {
    use std::sync::atomic::Ordering;

    /// Runs the test `name` of this binary again in a child process with the environment
    /// variable `marker` set (the test's child branch), and returns what the child did.
    fn run_as_child(name: &str, marker: &str) -> std::process::Output {
        std::process::Command::new(std::env::current_exe().unwrap())
            .args(["--exact", name, "--nocapture"])
            .env(marker, "1")
            .output()
            .unwrap()
    }

    /// While a command runs its stack's guard page is known; after it returns, and after it
    /// panics, it is forgotten (`stacker` has freed that stack). In a child process of its
    /// own: the range is the process's, and other tests run commands beside this one.
    #[test]
    fn the_guard_page_is_known_only_while_the_command_runs() {
        const CHILD: &str = "RIDEGEN_TEST_GUARD_PAGE_LIFETIME";
        if std::env::var_os(CHILD).is_some() {
            let known = || {
                let range = (
                    super::GUARD_START.load(Ordering::SeqCst),
                    super::GUARD_END.load(Ordering::SeqCst),
                );
                range.0 < range.1
            };
            assert!(super::on_command_stack(known));
            assert!(!known());
            let panicked = std::panic::catch_unwind(|| {
                super::on_command_stack(|| {
                    assert!(known());
                    panic!("a command's bug");
                })
            });
            assert!(panicked.is_err());
            assert!(!known());
            return;
        }
        let out = run_as_child(
            "cli::stack::tests::the_guard_page_is_known_only_while_the_command_runs",
            CHILD,
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(String::from_utf8_lossy(&out.stdout).contains("1 passed"));
    }

    /// An overflow of the command stack ends the process with the internal error's report and
    /// exit code 1. Seen from a child process: the test runs itself again, with the overflow.
    #[test]
    fn an_overflow_of_the_command_stack_is_an_internal_error() {
        const CHILD: &str = "RIDEGEN_TEST_OVERFLOW_THE_COMMAND_STACK";
        if std::env::var_os(CHILD).is_some() {
            fn deeper(levels: usize) -> usize {
                let frame = std::hint::black_box([levels as u8; 1024]);
                if levels == usize::MAX {
                    0
                } else {
                    1 + deeper(levels + 1) + usize::from(frame[levels % 1024] == 1)
                }
            }
            super::on_command_stack(|| deeper(0));
            unreachable!("the recursion has no end short of the stack's");
        }
        let out = run_as_child(
            "cli::stack::tests::an_overflow_of_the_command_stack_is_an_internal_error",
            CHILD,
        );
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(
            stderr.contains(
                "error: internal error (a bug in ridegen; please report it): the command \
                 overflowed its stack of 256 MiB\n"
            ),
            "{stderr}"
        );
    }
}
