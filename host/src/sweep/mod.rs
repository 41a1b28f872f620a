//! Sweep files: parsing, validation and the sampling plan (issue "Sweeps from the CLI").
