//! `sprung derive`: the numeric matrices against an independent derivation.
