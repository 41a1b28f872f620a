//! The `diffsweep` command; see `diffsweep --help` and docs/cli.md.

fn main() {
    std::process::exit(diffsweep::cli::main());
}
