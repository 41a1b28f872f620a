//! `diffsweep compare`: statistical comparison of layouts from result files.
