//! Parquet output of results and traces (issue "Sweeps from the CLI").
