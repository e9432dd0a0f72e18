//! The system OpenBLAS, loaded when the first LMI is solved instead of when the process starts.
//!
//! Clarabel's PSD cones call nine BLAS and LAPACK routines (`dgemm_`, `dsyevr_`, …). Linking
//! libopenblas made every process pay for it at start-up, whether it solves an LMI or not: the
//! dynamic loader maps it with libgfortran and libquadmath and resolves their relocations,
//! about half of a whole `ridegen --version`. This module defines those nine symbols itself,
//! each forwarding to the routine of the same name in `libopenblas.so.0`, which [`load`] opens
//! (with `libloading`) the first time a solve needs it. `derive`, `audit`, `generate` without
//! a synthesis and `--version` never load it.
//!
//! `RIDEGEN_OPENBLAS` names another library to load (a path or a file name). Loading also
//! fixes how OpenBLAS runs: on one thread (results that do not depend on the
//! number of cores, and no idle pool spinning on the second core), and without starting its
//! thread pool at all (its constructor starts one thread per core the calling thread may run
//! on, so the calling thread is pinned to one core while the library is opened).

use std::ffi::{c_char, c_int};
use std::sync::OnceLock;

use libloading::Library;

/// The file names tried, in order: the soname a program linked with `-lopenblas` would load,
/// then the development link.
const CANDIDATES: [&str; 2] = ["libopenblas.so.0", "libopenblas.so"];

/// The environment variable that names the library to load instead (a path, or a file name
/// the dynamic loader searches for), e.g. another build of OpenBLAS.
pub(crate) const LIBRARY_VARIABLE: &str = "RIDEGEN_OPENBLAS";

/// Declares the forwarded routines: the table of their addresses in the loaded library, and for
/// each one an exported function of the same (unmangled) name that calls it. The argument types
/// are those of the Fortran interfaces as `blas-sys` and `lapack-sys` declare them, which is how
/// Clarabel calls them.
macro_rules! forwarded_routines {
    ($($name:ident($($arg:ident: $ty:ty),* $(,)?);)*) => {
        /// The forwarded routines' addresses in the loaded library.
        struct Routines {
            $($name: unsafe extern "C" fn($($ty),*),)*
        }

        impl Routines {
            fn resolve(library: &Library) -> Result<Routines, String> {
                Ok(Routines {
                    $($name: {
                        let symbol = concat!(stringify!($name), "\0");
                        // SAFETY: the symbol is the routine of that name in the BLAS/LAPACK
                        // interface, with exactly this signature.
                        *unsafe { library.get::<unsafe extern "C" fn($($ty),*)>(symbol.as_bytes()) }
                            .map_err(|e| format!("it has no `{}` ({})", stringify!($name), describe(&e)))?
                    },)*
                })
            }
        }

        $(
            /// Forwards to the routine of the same name in the system OpenBLAS.
            ///
            /// # Safety
            /// The caller's contract is the BLAS/LAPACK routine's own.
            // Reached by its symbol name (Clarabel's BLAS calls link to it), not by a path.
            #[allow(unreachable_pub)]
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn $name($($arg: $ty),*) {
                // SAFETY: the arguments are passed on unchanged to the routine they were meant for.
                unsafe { (routines().$name)($($arg),*) }
            }
        )*
    };
}

forwarded_routines! {
    dgemm_(transa: *const c_char, transb: *const c_char, m: *const c_int, n: *const c_int,
        k: *const c_int, alpha: *const f64, a: *const f64, lda: *const c_int, b: *const f64,
        ldb: *const c_int, beta: *const f64, c: *mut f64, ldc: *const c_int);
    dsyrk_(uplo: *const c_char, trans: *const c_char, n: *const c_int, k: *const c_int,
        alpha: *const f64, a: *const f64, lda: *const c_int, beta: *const f64, c: *mut f64,
        ldc: *const c_int);
    dsyr2k_(uplo: *const c_char, trans: *const c_char, n: *const c_int, k: *const c_int,
        alpha: *const f64, a: *const f64, lda: *const c_int, b: *const f64, ldb: *const c_int,
        beta: *const f64, c: *mut f64, ldc: *const c_int);
    dgesdd_(jobz: *const c_char, m: *const c_int, n: *const c_int, a: *mut f64,
        lda: *const c_int, s: *mut f64, u: *mut f64, ldu: *const c_int, vt: *mut f64,
        ldvt: *const c_int, work: *mut f64, lwork: *const c_int, iwork: *mut c_int,
        info: *mut c_int);
    dgesvd_(jobu: *const c_char, jobvt: *const c_char, m: *const c_int, n: *const c_int,
        a: *mut f64, lda: *const c_int, s: *mut f64, u: *mut f64, ldu: *const c_int,
        vt: *mut f64, ldvt: *const c_int, work: *mut f64, lwork: *const c_int,
        info: *mut c_int);
    dpotrf_(uplo: *const c_char, n: *const c_int, a: *mut f64, lda: *const c_int,
        info: *mut c_int);
    dpotrs_(uplo: *const c_char, n: *const c_int, nrhs: *const c_int, a: *const f64,
        lda: *const c_int, b: *mut f64, ldb: *const c_int, info: *mut c_int);
    dsyevr_(jobz: *const c_char, range: *const c_char, uplo: *const c_char, n: *const c_int,
        a: *mut f64, lda: *const c_int, vl: *const f64, vu: *const f64, il: *const c_int,
        iu: *const c_int, abstol: *const f64, m: *mut c_int, w: *mut f64, z: *mut f64,
        ldz: *const c_int, isuppz: *mut c_int, work: *mut f64, lwork: *const c_int,
        iwork: *mut c_int, liwork: *const c_int, info: *mut c_int);
}

/// The opened library (kept open for the life of the process) and its routines.
struct Loaded {
    _library: Library,
    routines: Routines,
}

static LOADED: OnceLock<Result<Loaded, String>> = OnceLock::new();

/// Opens the system OpenBLAS, once per process; later calls return the first one's outcome.
/// The error says which library was looked for and why it could not be used.
pub(crate) fn load() -> Result<(), String> {
    LOADED
        .get_or_init(open)
        .as_ref()
        .map(|_| ())
        .map_err(Clone::clone)
}

/// The routines, loading the library if no solve has yet. Only reached from Clarabel's calls,
/// which cannot be told of an error: every solve calls [`load`] first and stops on its error,
/// so a failure here means a caller skipped that, and the process stops with the reason.
fn routines() -> &'static Routines {
    match LOADED.get_or_init(open) {
        Ok(loaded) => &loaded.routines,
        Err(e) => {
            eprintln!("error: internal error: a BLAS routine was called without OpenBLAS: {e}");
            std::process::abort();
        }
    }
}

fn open() -> Result<Loaded, String> {
    let chosen = std::env::var(LIBRARY_VARIABLE).ok();
    let candidates = match &chosen {
        Some(name) => vec![name.as_str()],
        None => CANDIDATES.to_vec(),
    };
    let mut reasons = Vec::new();
    for name in candidates {
        // SAFETY: OpenBLAS's initialisers only set up its own state (CPU detection, buffers;
        // its thread pool is kept from starting by `on_one_core`).
        match on_one_core(|| unsafe { Library::new(name) }) {
            Ok(library) => {
                let routines = Routines::resolve(&library)
                    .map_err(|e| format!("{name} is not a usable OpenBLAS: {e}"))?;
                // SAFETY: the symbol is OpenBLAS's `void openblas_set_num_threads(int)`.
                let set_num_threads = *unsafe {
                    library.get::<unsafe extern "C" fn(c_int)>(b"openblas_set_num_threads\0")
                }
                .map_err(|e| format!("{name} is not OpenBLAS ({})", describe(&e)))?;
                // SAFETY: a plain call with a valid argument, before any other call into it.
                unsafe { set_num_threads(1) };
                return Ok(Loaded {
                    _library: library,
                    routines,
                });
            }
            Err(e) => reasons.push(describe(&e)),
        }
    }
    let remedy = match chosen {
        Some(_) => format!("{LIBRARY_VARIABLE} names it; unset it for the system's"),
        None => "install it (Debian/Ubuntu: `apt-get install libopenblas0`)".to_string(),
    };
    Err(format!(
        "the LMI solver needs OpenBLAS, which could not be loaded ({}); {remedy}",
        reasons.join("; ")
    ))
}

/// libloading's error with the loader's own words (its `Display` alone says only "dlopen
/// failed"; the reason, e.g. "cannot open shared object file", is its source).
fn describe(e: &libloading::Error) -> String {
    use std::error::Error;
    match e.source() {
        Some(reason) => reason.to_string(),
        None => e.to_string(),
    }
}

/// Runs `f` with the calling thread pinned to the first core it may run on, then gives the
/// thread its cores back. OpenBLAS's constructor counts the cores of the thread that loads it
/// and starts a pool of one thread per core beyond the first; pinned, it starts none.
#[cfg(target_os = "linux")]
fn on_one_core<T>(f: impl FnOnce() -> T) -> T {
    let size = std::mem::size_of::<libc::cpu_set_t>();
    // SAFETY: plain system calls on the calling thread (pid 0) with `cpu_set_t`s of this frame.
    unsafe {
        let mut starting: libc::cpu_set_t = std::mem::zeroed();
        if libc::sched_getaffinity(0, size, &mut starting) != 0 || libc::CPU_COUNT(&starting) < 2 {
            return f();
        }
        let Some(first) =
            (0..libc::CPU_SETSIZE as usize).find(|&cpu| libc::CPU_ISSET(cpu, &starting))
        else {
            return f();
        };
        let mut one: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(first, &mut one);
        let pinned = libc::sched_setaffinity(0, size, &one) == 0;
        let result = f();
        if pinned {
            // Restoring cannot fail where pinning worked: the set is the one the thread had.
            libc::sched_setaffinity(0, size, &starting);
        }
        result
    }
}

#[cfg(not(target_os = "linux"))]
fn on_one_core<T>(f: impl FnOnce() -> T) -> T {
    f()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_forwarded_routines_compute_what_blas_defines() {
        load().expect("the tests need the system OpenBLAS");
        // C = αAB + βC with A 2×3, B 3×2 (column-major).
        let a = [1.0, 4.0, 2.0, 5.0, 3.0, 6.0];
        let b = [7.0, 9.0, 11.0, 8.0, 10.0, 12.0];
        let mut c = [1.0, 1.0, 1.0, 1.0];
        let (m, n, k, alpha, beta) = (2, 2, 3, 1.0, 2.0);
        // SAFETY: the arrays have the sizes the dimensions say.
        unsafe {
            dgemm_(
                c"N".as_ptr(),
                c"N".as_ptr(),
                &m,
                &n,
                &k,
                &alpha,
                a.as_ptr(),
                &m,
                b.as_ptr(),
                &k,
                &beta,
                c.as_mut_ptr(),
                &m,
            )
        };
        assert_eq!(c, [60.0, 141.0, 66.0, 156.0]);
        // The eigenvalues of a symmetric 2×2 by dsyevr_.
        let mut s = [2.0, 1.0, 1.0, 2.0];
        let (mut found, mut info) = (0, 0);
        let mut w = [0.0; 2];
        let mut z = [0.0; 4];
        let mut isuppz = [0; 4];
        let mut work = [0.0; 64];
        let mut iwork = [0; 32];
        let (order, zero, none, tol, lwork, liwork) = (2, 0.0, 0, 0.0, 64, 32);
        // SAFETY: the work arrays are larger than dsyevr_'s minimum (26n, 10n).
        unsafe {
            dsyevr_(
                c"V".as_ptr(),
                c"A".as_ptr(),
                c"U".as_ptr(),
                &order,
                s.as_mut_ptr(),
                &order,
                &zero,
                &zero,
                &none,
                &none,
                &tol,
                &mut found,
                w.as_mut_ptr(),
                z.as_mut_ptr(),
                &order,
                isuppz.as_mut_ptr(),
                work.as_mut_ptr(),
                &lwork,
                iwork.as_mut_ptr(),
                &liwork,
                &mut info,
            )
        };
        assert_eq!((info, found), (0, 2));
        assert!(
            (w[0] - 1.0).abs() < 1e-14 && (w[1] - 3.0).abs() < 1e-14,
            "{w:?}"
        );
    }

    #[test]
    fn openblas_runs_on_one_thread_once_loaded() {
        load().expect("the tests need the system OpenBLAS");
        let Some(Ok(loaded)) = LOADED.get() else {
            panic!("load() succeeded without a library");
        };
        // SAFETY: the symbol is OpenBLAS's `int openblas_get_num_threads(void)`.
        let threads = unsafe {
            loaded
                ._library
                .get::<unsafe extern "C" fn() -> c_int>(b"openblas_get_num_threads\0")
                .expect("OpenBLAS has openblas_get_num_threads")()
        };
        assert_eq!(threads, 1);
    }
}
