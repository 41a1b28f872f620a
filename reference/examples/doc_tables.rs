//! Print docs/parameters.md (generated from the parameter, metric and channel tables).
fn main() {
    print!(
        "{}",
        diffsweep_reference::io::doc_tables::parameters_markdown()
    );
}
