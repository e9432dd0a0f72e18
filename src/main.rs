//! The `ridegen` command-line tool; all logic lives in the library (`ridegen::cli`).

fn main() {
    std::process::exit(ridegen::cli::main());
}
