//! Gaussian mixtures fitted by EM on faer.
