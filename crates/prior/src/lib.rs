//! The pose prior.
