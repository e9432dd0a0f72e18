//! Numerical control layer (work in progress).

pub mod hinf_norm;
mod linalg;
pub mod lmi;
pub mod riccati;
pub mod state_feedback;
pub mod svec;
pub mod system;

// Clarabel references `blas_src`/`lapack_src` itself; naming them here as well makes the
// link to the system OpenBLAS explicit and independent of Clarabel's internals.
use blas_src as _;
use lapack_src as _;
use openblas_src as _;
