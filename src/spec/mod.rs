//! Loading and validation of spec files.

pub mod schema;
