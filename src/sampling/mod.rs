//! Sampling, pure: distributions ([`dist`]), reproducible designs over random inputs
//! ([`design`]: random, Latin hypercube, Gaussian copula) and the Saltelli design ([`saltelli`]).
//! Nothing here knows a study file, the model or the kernel: inputs are names and distributions,
//! outputs are numbers.

pub mod design;
pub mod dist;
pub mod saltelli;
