//! The Saltelli design for Sobol' indices: two independent base samples `A` and `B` of `N` rows
//! over the `d` random inputs, and for each input `i` the matrix `AB⁽ⁱ⁾`, `A` with column `i`
//! taken from `B`: `N (d + 2)` model runs.
//!
//! The base is plain random (not a scrambled Sobol' sequence): row `j` of `A` and of `B` come from
//! ChaCha20 streams `2j` and `2j + 1` of the seed, so the design is reproducible row by row and its
//! error is the ordinary Monte Carlo `O(N^-1/2)`, which the bootstrap intervals report. Values are
//! in (0, 1); map them through each input's quantile function.

use super::design::uniform_open;
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;

fn uniforms(seed: u64, stream: u64, d: usize) -> Vec<f64> {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    (0..d).map(|_| uniform_open(&mut rng)).collect()
}

/// Row `k` of block `j` in run order: `k = 0` is `A_j`, `k = 1` is `B_j`, `k = 2 + i` is
/// `AB⁽ⁱ⁾_j`. Run `r` of the design is block `r / (d + 2)`, row `r % (d + 2)`.
pub fn saltelli_row(seed: u64, d: usize, j: usize, k: usize) -> Vec<f64> {
    let a = uniforms(seed, 2 * j as u64, d);
    match k {
        0 => a,
        1 => uniforms(seed, 2 * j as u64 + 1, d),
        _ => {
            let b = uniforms(seed, 2 * j as u64 + 1, d);
            let mut ab = a;
            ab[k - 2] = b[k - 2];
            ab
        }
    }
}

/// All `N (d + 2)` rows of the design, in run order.
pub fn saltelli_uniforms(seed: u64, n: usize, d: usize) -> Vec<Vec<f64>> {
    (0..n).flat_map(|j| (0..d + 2).map(move |k| saltelli_row(seed, d, j, k))).collect()
}
