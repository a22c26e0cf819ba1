//! A fixed-width vector of `f64` lanes, one impact case per lane: the lockstep lane type.
//!
//! Every operation is written lane by lane over an array, `#[inline(always)]`, with exactly the
//! scalar operation of [`Lane for f64`](super::lane::Lane) in each lane; LLVM turns the loops into
//! SIMD instructions of whatever width the enclosing function is compiled for (AVX-512, AVX2 or
//! SSE2, see [`crate::kernel::batch`]). No fused multiply-add is formed (Rust never contracts
//! `a * b + c`), so every lane gives the scalar path's bits.

#![allow(clippy::needless_range_loop)] // indexed lane loops are what LLVM vectorises

use super::lane::Lane;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// `N` lanes of `f64`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[repr(C, align(64))]
pub struct Wide<const N: usize>(pub [f64; N]);

/// A lane mask: all bits set (true) or clear (false) in each lane.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[repr(C, align(64))]
pub struct WideMask<const N: usize>(pub [u64; N]);

impl<const N: usize> Wide<N> {
    /// Lane `i`.
    #[inline(always)]
    pub fn lane(self, i: usize) -> f64 {
        self.0[i]
    }
    /// Builds a vector lane by lane.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> f64) -> Self {
        Wide(core::array::from_fn(f))
    }
    #[inline(always)]
    fn map2(self, o: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let mut r = [0.0; N];
        for i in 0..N {
            r[i] = f(self.0[i], o.0[i]);
        }
        Wide(r)
    }
    #[inline(always)]
    fn cmp(self, o: Self, f: impl Fn(f64, f64) -> bool) -> WideMask<N> {
        let mut r = [0u64; N];
        for i in 0..N {
            r[i] = if f(self.0[i], o.0[i]) { !0 } else { 0 };
        }
        WideMask(r)
    }
}

macro_rules! wide_binop {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for Wide<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                self.map2(o, |a, b| a $op b)
            }
        }
    };
}
wide_binop!(Add, add, +);
wide_binop!(Sub, sub, -);
wide_binop!(Mul, mul, *);
wide_binop!(Div, div, /);

impl<const N: usize> Neg for Wide<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        let mut r = self.0;
        for v in &mut r {
            *v = -*v;
        }
        Wide(r)
    }
}

/// The lanes of a slice of vectors as one flat slice of `f64`.
#[inline(always)]
fn flat<const N: usize>(v: &[Wide<N>]) -> &[f64] {
    const {
        assert!(
            core::mem::size_of::<Wide<N>>() == 8 * N,
            "Wide<N> must have no padding"
        )
    };
    // SAFETY: Wide<N> is repr(C) over [f64; N] with no padding (asserted), so a slice of them is
    // a slice of f64 of N times the length.
    unsafe { core::slice::from_raw_parts(v.as_ptr().cast::<f64>(), v.len() * N) }
}

#[inline(always)]
fn flat_mut<const N: usize>(v: &mut [Wide<N>]) -> &mut [f64] {
    const {
        assert!(
            core::mem::size_of::<Wide<N>>() == 8 * N,
            "Wide<N> must have no padding"
        )
    };
    // SAFETY: as in `flat`.
    unsafe { core::slice::from_raw_parts_mut(v.as_mut_ptr().cast::<f64>(), v.len() * N) }
}

impl<const N: usize> Lane for Wide<N> {
    type Mask = WideMask<N>;
    const WIDTH: usize = N;

    /// Over the flat lanes, so that LLVM vectorises along contiguous memory (a loop over the
    /// vectors themselves gets vectorised across vectors, with gathers).
    #[inline(always)]
    fn axpy(out: &mut [Self], y: &[Self], a: Self, k: &[Self]) {
        let n = out.len().min(y.len()).min(k.len()) * N;
        let (o, y, k) = (&mut flat_mut(out)[..n], &flat(y)[..n], &flat(k)[..n]);
        for ((o, y), k) in o
            .chunks_exact_mut(N)
            .zip(y.chunks_exact(N))
            .zip(k.chunks_exact(N))
        {
            for i in 0..N {
                o[i] = y[i] + a.0[i] * k[i];
            }
        }
    }

    /// Over the flat lanes, as [`Lane::axpy`] here.
    #[inline(always)]
    fn rk4_update(y: &mut [Self], k: [&[Self]; 4], sixth_h: Self, active: WideMask<N>) {
        let n = y.len() * N;
        let y = flat_mut(y);
        let (k1, k2, k3, k4) = (
            &flat(k[0])[..n],
            &flat(k[1])[..n],
            &flat(k[2])[..n],
            &flat(k[3])[..n],
        );
        for (c, yc) in y.chunks_exact_mut(N).enumerate() {
            let base = c * N;
            for i in 0..N {
                let j = base + i;
                let incr = k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j];
                let new = yc[i] + sixth_h.0[i] * incr;
                let m = active.0[i];
                yc[i] = f64::from_bits((new.to_bits() & m) | (yc[i].to_bits() & !m));
            }
        }
    }

    #[inline(always)]
    fn splat(value: f64) -> Self {
        Wide([value; N])
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.map2(o, |a, b| if a < b { a } else { b })
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.map2(o, |a, b| if a > b { a } else { b })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        let mut r = self.0;
        for v in &mut r {
            *v = f64::from_bits(v.to_bits() & !(1u64 << 63));
        }
        Wide(r)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> WideMask<N> {
        self.cmp(o, |a, b| a > b)
    }
    #[inline(always)]
    fn le(self, o: Self) -> WideMask<N> {
        self.cmp(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn select(m: WideMask<N>, a: Self, b: Self) -> Self {
        let mut r = [0.0; N];
        for i in 0..N {
            r[i] = f64::from_bits((a.0[i].to_bits() & m.0[i]) | (b.0[i].to_bits() & !m.0[i]));
        }
        Wide(r)
    }
    #[inline(always)]
    fn and(a: WideMask<N>, b: WideMask<N>) -> WideMask<N> {
        let mut r = a.0;
        for i in 0..N {
            r[i] &= b.0[i];
        }
        WideMask(r)
    }
    #[inline(always)]
    fn or(a: WideMask<N>, b: WideMask<N>) -> WideMask<N> {
        let mut r = a.0;
        for i in 0..N {
            r[i] |= b.0[i];
        }
        WideMask(r)
    }
    #[inline(always)]
    fn not(a: WideMask<N>) -> WideMask<N> {
        let mut r = a.0;
        for v in &mut r {
            *v = !*v;
        }
        WideMask(r)
    }
    #[inline(always)]
    fn any(a: WideMask<N>) -> bool {
        let mut acc = 0u64;
        for v in a.0 {
            acc |= v;
        }
        acc != 0
    }
    #[inline(always)]
    fn is_finite(self) -> WideMask<N> {
        // Finite iff the exponent bits are not all ones.
        let mut r = [0u64; N];
        for i in 0..N {
            let exp = self.0[i].to_bits() & 0x7ff0_0000_0000_0000;
            r[i] = if exp != 0x7ff0_0000_0000_0000 { !0 } else { 0 };
        }
        WideMask(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_operation_matches_the_scalar_lane_for_lane() {
        let a = [1.5, -2.0, 0.0, -0.0, f64::INFINITY, f64::NAN, 1e-310, 3.0];
        let b = [2.5, -2.0, -0.0, 0.0, 1.0, 1.0, -1e-310, f64::NEG_INFINITY];
        let (wa, wb) = (Wide(a), Wide(b));
        for i in 0..8 {
            let (x, y) = (a[i], b[i]);
            let same = |w: Wide<8>, s: f64| {
                w.0[i].to_bits() == s.to_bits() || (w.0[i].is_nan() && s.is_nan())
            };
            assert!(
                same(wa + wb, x + y)
                    && same(wa - wb, x - y)
                    && same(wa * wb, x * y)
                    && same(wa / wb, x / y)
            );
            assert!(same(wa.min(wb), Lane::min(x, y)) && same(wa.max(wb), Lane::max(x, y)));
            assert!(same(wa.abs(), x.abs()) && same(-wa, -x));
            assert_eq!(wa.gt(wb).0[i] != 0, x > y);
            assert_eq!(wa.le(wb).0[i] != 0, x <= y);
            assert_eq!(wa.is_finite().0[i] != 0, x.is_finite());
            assert!(same(
                Wide::select(wa.gt(wb), wa, wb),
                if x > y { x } else { y }
            ));
        }
    }
}
