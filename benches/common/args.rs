//! The value after `--name` on the bench's command line (the custom harness
//! takes a few options; `cargo bench` adds `--bench`, which is ignored).

pub fn arg<T: std::str::FromStr>(name: &str) -> Option<T> {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
}
