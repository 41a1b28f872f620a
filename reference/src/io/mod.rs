//! The crate's text in and out, apart from the physics: TOML files read with
//! locations ([`files`]: every error names the file, line and column), vehicle
//! files ([`vehicle`]) with their user tables ([`maps`]), drive-cycle CSV ([`cycle_csv`]) and the generated
//! Markdown tables of `docs/parameters.md` ([`doc_tables`]). The sweep-file
//! reader in host/ builds on [`files`].

pub mod cycle_csv;
pub mod doc_tables;
pub mod files;
pub mod maps;
pub mod vehicle;
