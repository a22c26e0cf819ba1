//! Every lane operation of every lane type against the scalar `f64` reference, lane by lane and
//! bit for bit, on ordinary values and on the awkward ones (±0, ±∞, NaN, subnormals). The
//! lockstep path agrees with the scalar path only because each of these does.

use super::scalar::Lane;

/// Values that exercise every branch of the operations.
fn values() -> Vec<f64> {
    let mut v = vec![
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.5,
        -2.5,
        1e-310,
        -1e-310,
        1e300,
        -1e300,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        f64::MIN_POSITIVE,
        3.0,
        7.25,
    ];
    let mut s = 0x2545_F491_4F6C_DD1Du64;
    for _ in 0..48 {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        v.push(((s >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 200.0);
    }
    v
}

/// Checks lane type `L` (of `width` lanes, packed and unpacked by `pack`/`unpack`) against `f64`.
pub fn check<L: Lane>(width: usize, pack: impl Fn(&[f64]) -> L, unpack: impl Fn(L) -> Vec<f64>) {
    let vals = values();
    let n = vals.len();
    let mask_bits = |m: L::Mask| unpack(L::select(m, L::splat(1.0), L::splat(0.0)));
    let same = |what: &str, got: &[f64], want: &[f64]| {
        for (l, (g, w)) in got.iter().zip(want).enumerate() {
            assert!(g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan()), "{what}, lane {l}: {g:e} vs {w:e}");
        }
    };
    for shift in 0..n {
        let a: Vec<f64> = (0..width).map(|l| vals[(l + shift) % n]).collect();
        let b: Vec<f64> = (0..width).map(|l| vals[(3 * l + 5 * shift + 1) % n]).collect();
        let c: Vec<f64> = (0..width).map(|l| vals[(7 * l + shift + 2) % n]).collect();
        let (x, y, z) = (pack(&a), pack(&b), pack(&c));
        let each = |f: &dyn Fn(f64, f64) -> f64| -> Vec<f64> { a.iter().zip(&b).map(|(&p, &q)| f(p, q)).collect() };
        let bool_each = |f: &dyn Fn(f64, f64) -> bool| -> Vec<f64> {
            a.iter().zip(&b).map(|(&p, &q)| if f(p, q) { 1.0 } else { 0.0 }).collect()
        };
        same("add", &unpack(x + y), &each(&|p, q| p + q));
        same("sub", &unpack(x - y), &each(&|p, q| p - q));
        same("mul", &unpack(x * y), &each(&|p, q| p * q));
        same("div", &unpack(x / y), &each(&|p, q| p / q));
        same("neg", &unpack(-x), &each(&|p, _| -p));
        same("min", &unpack(x.min(y)), &each(&|p, q| Lane::min(p, q)));
        same("max", &unpack(x.max(y)), &each(&|p, q| Lane::max(p, q)));
        same("abs", &unpack(x.abs()), &each(&|p, _| Lane::abs(p)));
        same("powf", &unpack(x.powf(y)), &each(&|p, q| p.powf(q)));
        same("splat", &unpack(L::splat(a[0])), &vec![a[0]; width]);
        same("gt", &mask_bits(x.gt(y)), &bool_each(&|p, q| p > q));
        same("le", &mask_bits(x.le(y)), &bool_each(&|p, q| p <= q));
        same("is_finite", &mask_bits(x.is_finite()), &bool_each(&|p, _| p.is_finite()));
        same(
            "select",
            &unpack(L::select(x.gt(y), x, z)),
            &(0..width).map(|l| if a[l] > b[l] { a[l] } else { c[l] }).collect::<Vec<_>>(),
        );
        let (m1, m2) = (x.gt(y), y.le(z));
        let (w1, w2): (Vec<bool>, Vec<bool>) =
            ((0..width).map(|l| a[l] > b[l]).collect(), (0..width).map(|l| b[l] <= c[l]).collect());
        let bits = |v: Vec<bool>| v.into_iter().map(|t| if t { 1.0 } else { 0.0 }).collect::<Vec<f64>>();
        same("and", &mask_bits(L::and(m1, m2)), &bits((0..width).map(|l| w1[l] & w2[l]).collect()));
        same("or", &mask_bits(L::or(m1, m2)), &bits((0..width).map(|l| w1[l] | w2[l]).collect()));
        same("not", &mask_bits(L::not(m1)), &bits(w1.iter().map(|t| !t).collect()));
        assert_eq!(L::any(m1), w1.iter().any(|t| *t), "any");
        same("clamp", &unpack(x.clamp(y, z)), &(0..width).map(|l| Lane::clamp(a[l], b[l], c[l])).collect::<Vec<_>>());
    }
    // `any` with exactly one lane set, in every position.
    for l in 0..width {
        let a: Vec<f64> = (0..width).map(|k| if k == l { 1.0 } else { 0.0 }).collect();
        assert!(L::any(pack(&a).gt(L::splat(0.5))), "any with lane {l} alone");
    }
    assert!(!L::any(pack(&vec![0.0; width]).gt(L::splat(0.5))), "any with no lane");
}

#[test]
fn wide_lanes_match_f64() {
    use super::wide::Wide;
    check::<Wide<16>>(16, |a| Wide::from_fn(|l| a[l]), |w| w.0.to_vec());
    check::<Wide<3>>(3, |a| Wide::from_fn(|l| a[l]), |w| w.0.to_vec());
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::check;
    use crate::model::lane::simd_x86::{Avx2, Avx512, Pack, Sse2, WIDTH};

    fn check_pack<L: Pack>() {
        check::<L>(WIDTH, |a| L::from_array(std::array::from_fn(|l| a[l])), |w| w.to_array().to_vec());
        // The lanes as memory are the array, in order, and a store into one lane changes that
        // lane alone.
        let a: [f64; WIDTH] = std::array::from_fn(|l| l as f64 + 0.5);
        let mut v = L::from_array(a);
        assert_eq!(*v.lanes(), a);
        for l in 0..WIDTH {
            v.lanes_mut()[l] = -(l as f64);
            let want: [f64; WIDTH] = std::array::from_fn(|k| if k <= l { -(k as f64) } else { a[k] });
            assert_eq!(v.to_array(), want, "after a store into lane {l}");
        }
    }

    #[target_feature(enable = "avx2,avx")]
    unsafe fn check_avx2() {
        check_pack::<Avx2>();
    }

    #[target_feature(enable = "avx512f,avx2,avx")]
    unsafe fn check_avx512() {
        check_pack::<Avx512>();
    }

    #[test]
    fn sse2_lanes_match_f64() {
        check_pack::<Sse2>();
    }

    #[test]
    fn avx2_lanes_match_f64() {
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("avx") {
            // SAFETY: the features were detected just now.
            unsafe { check_avx2() }
        } else {
            eprintln!("this CPU has no AVX2: skipped");
        }
    }

    #[test]
    fn avx512_lanes_match_f64() {
        if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx2") {
            // SAFETY: the features were detected just now.
            unsafe { check_avx512() }
        } else {
            eprintln!("this CPU has no AVX-512: skipped");
        }
    }
}
