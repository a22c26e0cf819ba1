//! Lane vectors of sixteen `f64` for x86-64, written with explicit intrinsics: [`Avx512`] (two
//! 512-bit registers), [`Avx2`] (four 256-bit registers) and [`Sse2`] (eight 128-bit registers, the
//! x86-64 baseline). Sixteen rather than eight lanes give every operation two (or more)
//! independent dependency chains, which the out-of-order core overlaps. Each implements [`Lane`] with, lane by lane, exactly the IEEE operation of the
//! scalar `f64` implementation: `min`/`max` are `MINPD`/`MAXPD`, whose "first operand if the
//! comparison holds, else the second" is the scalar compare-and-select; comparisons are the
//! ordered, quiet predicates (false on NaN), like `<`/`<=` on `f64`. No fused multiply-add is used.
//!
//! Why intrinsics and not arrays: LLVM vectorises a loop over a slice of `[f64; 8]` *across* the
//! slice (with gathers) instead of along each array, which made the array version barely faster
//! than the scalar path. With vector types in the IR that cannot happen.
//!
//! Safety: [`Avx512`] and [`Avx2`] execute AVX-512F and AVX2 instructions from safe methods, so
//! they must only exist on a CPU that has those features. The module is crate-private: code
//! outside the crate cannot name, build or call them. Inside it, only `kernel::dispatch` builds
//! them, inside its `#[target_feature]` entry points, which it calls only after
//! `is_x86_feature_detected!` confirmed every feature those entry points are compiled with (and
//! the lane tests, behind the same check). [`Sse2`] is always safe on x86-64.

#![allow(clippy::undocumented_unsafe_blocks)]

use super::scalar::Lane;
use core::arch::x86_64::*;
use core::ops::{Add, Div, Mul, Neg, Sub};

/// Cases held by every lane type here.
pub const WIDTH: usize = 16;

/// A lane type holding [`WIDTH`] cases, convertible to and from an array.
pub trait Pack: Lane {
    fn from_array(a: [f64; WIDTH]) -> Self;
    fn to_array(self) -> [f64; WIDTH];
    /// The lanes in place, as memory: plain loads and stores, no vector instruction, so a case
    /// is loaded into or read out of one lane at the cost of a scalar access.
    fn lanes(&self) -> &[f64; WIDTH];
    fn lanes_mut(&mut self) -> &mut [f64; WIDTH];
}

/// The lanes of a `repr(transparent)` array of `WIDTH / n` registers of `n` `f64` each, as
/// memory. Sound for any value and any CPU: the register types are plain data of `f64` lanes in
/// memory order (what `loadu`/`storeu` read and write), every bit pattern is a valid `f64`, the
/// sizes are equal (checked where it is used) and `f64`'s alignment is at most the registers'.
macro_rules! lanes_as_memory {
    () => {
        #[inline(always)]
        fn lanes(&self) -> &[f64; WIDTH] {
            const { assert!(core::mem::size_of::<Self>() == core::mem::size_of::<[f64; WIDTH]>()) };
            // SAFETY: see `lanes_as_memory`.
            unsafe { &*(self as *const Self).cast::<[f64; WIDTH]>() }
        }
        #[inline(always)]
        fn lanes_mut(&mut self) -> &mut [f64; WIDTH] {
            const { assert!(core::mem::size_of::<Self>() == core::mem::size_of::<[f64; WIDTH]>()) };
            // SAFETY: see `lanes_as_memory`.
            unsafe { &mut *(self as *mut Self).cast::<[f64; WIDTH]>() }
        }
    };
}

// ---------------------------------------------------------------------------------------------
// AVX-512: two __m512d, masks as 16 bits.

/// Sixteen lanes in two AVX-512 registers (two independent dependency chains per operation).
#[derive(Debug, Clone, Copy)]
#[repr(transparent)]
pub struct Avx512([__m512d; 2]);

impl Avx512 {
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(__m512d, __m512d) -> __m512d) -> Self {
        Avx512([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
    }
    #[inline(always)]
    fn cmp(self, o: Self, f: impl Fn(__m512d, __m512d) -> u8) -> u16 {
        f(self.0[0], o.0[0]) as u16 | (f(self.0[1], o.0[1]) as u16) << 8
    }
}

impl Add for Avx512 {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        self.zip(o, |a, b| unsafe { _mm512_add_pd(a, b) })
    }
}
impl Sub for Avx512 {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        self.zip(o, |a, b| unsafe { _mm512_sub_pd(a, b) })
    }
}
impl Mul for Avx512 {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        self.zip(o, |a, b| unsafe { _mm512_mul_pd(a, b) })
    }
}
impl Div for Avx512 {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        self.zip(o, |a, b| unsafe { _mm512_div_pd(a, b) })
    }
}
impl Neg for Avx512 {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.zip(self, |a, _| unsafe {
            _mm512_castsi512_pd(_mm512_xor_si512(_mm512_castpd_si512(a), _mm512_set1_epi64(i64::MIN)))
        })
    }
}

impl Lane for Avx512 {
    type Mask = u16;
    const WIDTH: usize = 16;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        unsafe { Avx512([_mm512_set1_pd(v); 2]) }
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.zip(o, |a, b| unsafe { _mm512_min_pd(a, b) })
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.zip(o, |a, b| unsafe { _mm512_max_pd(a, b) })
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.zip(self, |a, _| unsafe {
            _mm512_castsi512_pd(_mm512_and_si512(_mm512_castpd_si512(a), _mm512_set1_epi64(i64::MAX)))
        })
    }
    #[inline(always)]
    fn gt(self, o: Self) -> u16 {
        self.cmp(o, |a, b| unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, b) })
    }
    #[inline(always)]
    fn le(self, o: Self) -> u16 {
        self.cmp(o, |a, b| unsafe { _mm512_cmp_pd_mask::<_CMP_LE_OQ>(a, b) })
    }
    #[inline(always)]
    fn select(m: u16, a: Self, b: Self) -> Self {
        // blend: lanes whose mask bit is set come from the second vector.
        unsafe {
            Avx512([
                _mm512_mask_blend_pd(m as u8, b.0[0], a.0[0]),
                _mm512_mask_blend_pd((m >> 8) as u8, b.0[1], a.0[1]),
            ])
        }
    }
    #[inline(always)]
    fn and(a: u16, b: u16) -> u16 {
        a & b
    }
    #[inline(always)]
    fn or(a: u16, b: u16) -> u16 {
        a | b
    }
    #[inline(always)]
    fn not(a: u16) -> u16 {
        !a
    }
    #[inline(always)]
    fn any(a: u16) -> bool {
        a != 0
    }
    #[inline(always)]
    fn powf(self, e: Self) -> Self {
        let (a, b) = (<Self as Pack>::to_array(self), <Self as Pack>::to_array(e));
        <Self as Pack>::from_array(core::array::from_fn(|i| a[i].powf(b[i])))
    }
    #[inline(always)]
    fn is_finite(self) -> u16 {
        // f64::is_finite is |x| < inf (false for NaN).
        let inf = Self::splat(f64::INFINITY);
        self.abs().cmp(inf, |a, b| unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(a, b) })
    }
}

impl Pack for Avx512 {
    #[inline(always)]
    fn from_array(a: [f64; 16]) -> Self {
        unsafe { Avx512([_mm512_loadu_pd(a.as_ptr()), _mm512_loadu_pd(a.as_ptr().add(8))]) }
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 16] {
        let mut a = [0.0; 16];
        unsafe {
            _mm512_storeu_pd(a.as_mut_ptr(), self.0[0]);
            _mm512_storeu_pd(a.as_mut_ptr().add(8), self.0[1]);
        }
        a
    }
    lanes_as_memory!();
}

// ---------------------------------------------------------------------------------------------
// AVX2 (two __m256d) and SSE2 (four __m128d), generated from one template.

macro_rules! multi_register_lane {
    (
        $name:ident, $reg:ty, $n:literal, $width:literal,
        add = $add:ident, sub = $sub:ident, mul = $mul:ident, div = $div:ident,
        min = $min:ident, max = $max:ident, and = $and:ident, or = $or:ident, xor = $xor:ident,
        set1 = $set1:ident, loadu = $loadu:ident, storeu = $storeu:ident, movemask = $movemask:ident,
        gt = $gt:expr, le = $le:expr, lt = $lt:expr, blend = $blend:expr, ones = $ones:expr,
        abs_mask = $abs_mask:expr
    ) => {
        /// Sixteen lanes in several registers.
        #[derive(Debug, Clone, Copy)]
        #[repr(transparent)]
        pub struct $name([$reg; $n]);

        impl $name {
            #[inline(always)]
            fn zip(self, o: Self, f: impl Fn($reg, $reg) -> $reg) -> Self {
                let mut r = self.0;
                for i in 0..$n {
                    r[i] = f(self.0[i], o.0[i]);
                }
                $name(r)
            }
        }

        impl Add for $name {
            type Output = Self;
            #[inline(always)]
            fn add(self, o: Self) -> Self {
                self.zip(o, |a, b| unsafe { $add(a, b) })
            }
        }
        impl Sub for $name {
            type Output = Self;
            #[inline(always)]
            fn sub(self, o: Self) -> Self {
                self.zip(o, |a, b| unsafe { $sub(a, b) })
            }
        }
        impl Mul for $name {
            type Output = Self;
            #[inline(always)]
            fn mul(self, o: Self) -> Self {
                self.zip(o, |a, b| unsafe { $mul(a, b) })
            }
        }
        impl Div for $name {
            type Output = Self;
            #[inline(always)]
            fn div(self, o: Self) -> Self {
                self.zip(o, |a, b| unsafe { $div(a, b) })
            }
        }
        impl Neg for $name {
            type Output = Self;
            #[inline(always)]
            fn neg(self) -> Self {
                self.zip(self, |a, _| unsafe { $xor(a, $set1(-0.0)) })
            }
        }

        impl Lane for $name {
            type Mask = $name;
            const WIDTH: usize = $width;
            #[inline(always)]
            fn splat(v: f64) -> Self {
                unsafe { $name([$set1(v); $n]) }
            }
            #[inline(always)]
            fn min(self, o: Self) -> Self {
                self.zip(o, |a, b| unsafe { $min(a, b) })
            }
            #[inline(always)]
            fn max(self, o: Self) -> Self {
                self.zip(o, |a, b| unsafe { $max(a, b) })
            }
            #[inline(always)]
            fn abs(self) -> Self {
                self.zip(self, |a, _| unsafe { $and(a, $abs_mask) })
            }
            #[inline(always)]
            fn gt(self, o: Self) -> Self {
                self.zip(o, |a, b| unsafe { $gt(a, b) })
            }
            #[inline(always)]
            fn le(self, o: Self) -> Self {
                self.zip(o, |a, b| unsafe { $le(a, b) })
            }
            #[inline(always)]
            fn select(m: Self, a: Self, b: Self) -> Self {
                let mut r = a.0;
                for i in 0..$n {
                    r[i] = unsafe { $blend(m.0[i], a.0[i], b.0[i]) };
                }
                $name(r)
            }
            #[inline(always)]
            fn and(a: Self, b: Self) -> Self {
                a.zip(b, |x, y| unsafe { $and(x, y) })
            }
            #[inline(always)]
            fn or(a: Self, b: Self) -> Self {
                a.zip(b, |x, y| unsafe { $or(x, y) })
            }
            #[inline(always)]
            fn not(a: Self) -> Self {
                a.zip(a, |x, _| unsafe { $xor(x, $ones) })
            }
            #[inline(always)]
            fn any(a: Self) -> bool {
                let mut bits = 0;
                for i in 0..$n {
                    bits |= unsafe { $movemask(a.0[i]) };
                }
                bits != 0
            }
            #[inline(always)]
            fn powf(self, e: Self) -> Self {
                let (a, b) = (<Self as Pack>::to_array(self), <Self as Pack>::to_array(e));
                <Self as Pack>::from_array(core::array::from_fn(|i| a[i].powf(b[i])))
            }
            #[inline(always)]
            fn is_finite(self) -> Self {
                let inf = Self::splat(f64::INFINITY);
                self.abs().zip(inf, |a, b| unsafe { $lt(a, b) })
            }
        }

        impl Pack for $name {
            #[inline(always)]
            fn from_array(a: [f64; $width]) -> Self {
                let mut r = Self::splat(0.0).0;
                for i in 0..$n {
                    r[i] = unsafe { $loadu(a.as_ptr().add(i * $width / $n)) };
                }
                $name(r)
            }
            #[inline(always)]
            fn to_array(self) -> [f64; $width] {
                let mut a = [0.0; $width];
                for i in 0..$n {
                    unsafe { $storeu(a.as_mut_ptr().add(i * $width / $n), self.0[i]) };
                }
                a
            }
            lanes_as_memory!();
        }
    };
}

multi_register_lane!(
    Avx2,
    __m256d,
    4,
    16,
    add = _mm256_add_pd,
    sub = _mm256_sub_pd,
    mul = _mm256_mul_pd,
    div = _mm256_div_pd,
    min = _mm256_min_pd,
    max = _mm256_max_pd,
    and = _mm256_and_pd,
    or = _mm256_or_pd,
    xor = _mm256_xor_pd,
    set1 = _mm256_set1_pd,
    loadu = _mm256_loadu_pd,
    storeu = _mm256_storeu_pd,
    movemask = _mm256_movemask_pd,
    gt = |a, b| _mm256_cmp_pd::<_CMP_GT_OQ>(a, b),
    le = |a, b| _mm256_cmp_pd::<_CMP_LE_OQ>(a, b),
    lt = |a, b| _mm256_cmp_pd::<_CMP_LT_OQ>(a, b),
    // Not `_mm256_blendv_pd`: LLVM sees a select in it and turns `*x = select(m, a, *x)` (every
    // running maximum, every accepted state) into `VMASKMOVPD` stores, which are slow on AMD's
    // Zen 3 (a tenth of the adaptive loop's time). The masks are all-ones or all-zeros per lane
    // (comparisons and their logic), so this is the same select, bit for bit.
    blend = |m, a, b| _mm256_or_pd(_mm256_and_pd(m, a), _mm256_andnot_pd(m, b)),
    ones = _mm256_castsi256_pd(_mm256_set1_epi64x(-1)),
    abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX))
);

multi_register_lane!(
    Sse2,
    __m128d,
    8,
    16,
    add = _mm_add_pd,
    sub = _mm_sub_pd,
    mul = _mm_mul_pd,
    div = _mm_div_pd,
    min = _mm_min_pd,
    max = _mm_max_pd,
    and = _mm_and_pd,
    or = _mm_or_pd,
    xor = _mm_xor_pd,
    set1 = _mm_set1_pd,
    loadu = _mm_loadu_pd,
    storeu = _mm_storeu_pd,
    movemask = _mm_movemask_pd,
    gt = |a, b| _mm_cmpgt_pd(a, b),
    le = |a, b| _mm_cmple_pd(a, b),
    lt = |a, b| _mm_cmplt_pd(a, b),
    blend = |m, a, b| _mm_or_pd(_mm_and_pd(m, a), _mm_andnot_pd(m, b)),
    ones = _mm_castsi128_pd(_mm_set1_epi64x(-1)),
    abs_mask = _mm_castsi128_pd(_mm_set1_epi64x(i64::MAX))
);
