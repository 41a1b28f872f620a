//! The `diffsweep` command; see `diffsweep --help` and docs/cli.md.

fn main() {
    // Mesa's Vulkan loader complains on stderr ("XDG_RUNTIME_DIR is invalid")
    // whenever the GPU is probed without it; give it the temp dir before any
    // thread exists, so `--quiet` stays quiet and the messages do not alarm.
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        std::env::set_var("XDG_RUNTIME_DIR", std::env::temp_dir());
    }
    std::process::exit(diffsweep::cli::main());
}
