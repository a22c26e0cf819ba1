//! Sampling, pure: distributions ([`dist`]), reproducible designs over random inputs
//! ([`design`]: random, Latin hypercube, Gaussian copula), the Saltelli design ([`saltelli`]), the map
//! of the random inputs to independent standard normals ([`normal_space`]) and subset simulation in
//! that space ([`subset`], Au & Beck 2001, with its estimators).
//! Nothing here knows a study file, the model or the kernel: inputs are names and distributions,
//! outputs are numbers.

pub mod design;
pub mod dist;
pub mod normal_space;
pub mod saltelli;
pub mod subset;
