//! Sine and cosine of a joint angle in one reduction, without branches.
//!
//! `f64::sin_cos` is a call into the C library (`sincos`): 45 % of the tool
//! FK's time, and a call the CPU cannot overlap with the matrix products
//! around it. Joint angles are small (within a few turns), so one
//! Cody-Waite reduction by pi/2 and the fdlibm/musl kernels give both,
//! within an ulp of the C library's, in straight-line code that inlines.
//! Pure arithmetic: the same bits on every machine and thread. One kernel,
//! generic over lanes, gives one angle or four at once (`sin_cos4`, the
//! tool-FK pass's), the same bits either way.

use std::ops::{Add, Mul, Sub};

use wide::f64x4;

/// Largest |x| reduced here; beyond it (never a joint angle) and for NaN or
/// infinity, the standard library answers.
const MAX_REDUCED: f64 = 1.0e5;

const FRAC_2_PI: f64 = std::f64::consts::FRAC_2_PI;
/// pi/2 as two 33-bit parts and a tail (fdlibm's `__rem_pio2`): `n * PIO2_1`
/// and `n * PIO2_2` are exact for |n| < 2^20. The constants here are
/// musl's, by their bits.
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000); // 1.5707963267341256
const PIO2_2: f64 = f64::from_bits(0x3DD0_B461_1A60_0000); // 6.077100506303966e-11
const PIO2_2T: f64 = f64::from_bits(0x3BA3_198A_2E03_7073); // 2.0222662487959506e-21
/// 1.5 * 2^52: adding and subtracting it rounds to the nearest integer.
const ROUND: f64 = 6_755_399_441_055_744.0;

const S1: f64 = f64::from_bits(0xBFC5_5555_5555_5549); // -0.16666666666666632
const S2: f64 = f64::from_bits(0x3F81_1111_1110_F8A6); // 0.00833333333332249
const S3: f64 = f64::from_bits(0xBF2A_01A0_19C1_61D5); // -0.0001984126982985795
const S4: f64 = f64::from_bits(0x3EC7_1DE3_57B1_FE7D); // 2.7557313707070068e-06
const S5: f64 = f64::from_bits(0xBE5A_E5E6_8A2B_9CEB); // -2.5050760253406863e-08
const S6: f64 = f64::from_bits(0x3DE5_D93A_5ACF_D57C); // 1.58969099521155e-10

const C1: f64 = f64::from_bits(0x3FA5_5555_5555_554C); // 0.0416666666666666
const C2: f64 = f64::from_bits(0xBF56_C16C_16C1_5177); // -0.001388888888887411
const C3: f64 = f64::from_bits(0x3EFA_01A0_19CB_1590); // 2.480158728947673e-05
const C4: f64 = f64::from_bits(0xBE92_7E4F_809C_52AD); // -2.7557314351390663e-07
const C5: f64 = f64::from_bits(0x3E21_EE9E_BDB4_B1C4); // 2.087572321298175e-09
const C6: f64 = f64::from_bits(0xBDA8_FAE9_BE88_38D4); // -1.1359647557788195e-11

/// `(x.sin(), x.cos())`, within an ulp or so of the standard library's.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= MAX_REDUCED {
        let (big, sin, cos) = kernel(x);
        turn(quadrant(big), sin, cos)
    } else {
        x.sin_cos()
    }
}

/// [`sin_cos`] of four angles at once, lane by lane the same operations
/// in the same order, so the same bits as four calls.
#[inline(always)]
pub fn sin_cos4(x: [f64; 4]) -> ([f64; 4], [f64; 4]) {
    let (big, sin, cos) = kernel(f64x4::new(x));
    let [q0, q1, q2, q3] = big.to_array().map(quadrant);
    let s0 = f64x4::new([q0[0], q1[0], q2[0], q3[0]]);
    let c0 = f64x4::new([q0[1], q1[1], q2[1], q3[1]]);
    let (mut s, mut c) = turn([s0, c0], sin, cos);
    if !x.iter().all(|v| v.abs() <= MAX_REDUCED) {
        let (mut s4, mut c4) = (s.to_array(), c.to_array());
        for ((v, s), c) in x.iter().zip(&mut s4).zip(&mut c4) {
            (*s, *c) = sin_cos(*v);
        }
        (s, c) = (f64x4::new(s4), f64x4::new(c4));
    }
    (s.to_array(), c.to_array())
}

/// What the kernel computes with: one angle or four in lanes.
trait Lanes: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> {
    fn splat(c: f64) -> Self;
}

impl Lanes for f64 {
    #[inline(always)]
    fn splat(c: f64) -> f64 {
        c
    }
}

impl Lanes for f64x4 {
    #[inline(always)]
    fn splat(c: f64) -> f64x4 {
        f64x4::splat(c)
    }
}

/// For |x| <= [`MAX_REDUCED`]: the rounding sum that holds the quadrant,
/// and sin and cos of the reduced angle.
#[inline(always)]
fn kernel<T: Lanes>(x: T) -> (T, T, T) {
    let k = T::splat;
    // x = n pi/2 + (y0 + y1), |y0 + y1| <= pi/4, with pi/2 to 119 bits
    // (the second round of musl's `__rem_pio2`, always taken: for |n| <
    // 2^17 no double comes close enough to a multiple of pi/2 to need the
    // third). n mod 4 is read off the rounding sum's low bits.
    let big = x * k(FRAC_2_PI) + k(ROUND);
    let n = big - k(ROUND);
    let r1 = x - n * k(PIO2_1);
    let w2 = n * k(PIO2_2);
    let r2 = r1 - w2;
    let w = n * k(PIO2_2T) - ((r1 - r2) - w2);
    let y0 = r2 - w;
    let y1 = (r2 - y0) - w;

    let z = y0 * y0;
    let zz = z * z;
    let v = z * y0;
    let rs = k(S2) + z * (k(S3) + z * k(S4)) + z * zz * (k(S5) + z * k(S6));
    let sin = y0 - ((z * (k(0.5) * y1 - v * rs) - y1) - v * k(S1));
    let rc = z * (k(C1) + z * (k(C2) + z * k(C3))) + zz * zz * (k(C4) + z * (k(C5) + z * k(C6)));
    let hz = k(0.5) * z;
    let one_hz = k(1.0) - hz;
    let cos = one_hz + (((k(1.0) - one_hz) - hz) + (z * rc - y0 * y1));
    (big, sin, cos)
}

/// Quadrant n mod 4 from a table of (sin, cos) of n pi/2: an angle sum
/// with one term exactly zero, not branches (random angles mispredict)
/// nor sign bits moved through integer registers.
#[inline(always)]
fn quadrant(big: f64) -> [f64; 2] {
    QUADRANTS[(big.to_bits() & 3) as usize]
}

/// (sin, cos) of the quadrant's angle plus the reduced one.
#[inline(always)]
fn turn<T: Lanes>([s0, c0]: [T; 2], sin: T, cos: T) -> (T, T) {
    (s0 * cos + c0 * sin, c0 * cos - s0 * sin)
}

/// (sin, cos) of n pi/2 by n mod 4; the zero sines are -0 so that
/// `sin_cos(-0.0)` keeps the sign of zero, as the C library does (a -0 in
/// a rotation matrix decides whether a yaw prints as 180 or -180).
const QUADRANTS: [[f64; 2]; 4] = [[-0.0, 1.0], [1.0, 0.0], [-0.0, -1.0], [-1.0, 0.0]];

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{rngs::SmallRng, Rng, SeedableRng};

    /// Distance in units of the last place of `want`.
    fn ulps(got: f64, want: f64) -> f64 {
        if got == want {
            0.0
        } else {
            (got - want).abs() / (f64::EPSILON * want.abs()).max(f64::MIN_POSITIVE)
        }
    }

    #[test]
    fn within_an_ulp_of_the_standard_library() {
        let mut rng = SmallRng::seed_from_u64(5);
        let mut xs: Vec<f64> = (0..200_000).map(|_| rng.gen_range(-20.0..20.0)).collect();
        // The doubles nearest every multiple of pi/2 in the reduced range
        // (the worst cancellation), and whole degrees.
        for k in -63_700..=63_700 {
            let m = k as f64 * std::f64::consts::FRAC_PI_2;
            xs.extend([m, m.next_up(), m.next_down(), m.next_up().next_up(), m.next_down().next_down()]);
        }
        xs.extend((-720..=720).map(|d| (d as f64).to_radians()));
        xs.extend([0.0, 1e-300, -1e-300, MAX_REDUCED, -MAX_REDUCED, 3e5, -7e8]);
        for &x in &xs {
            let (s, c) = sin_cos(x);
            let (es, ec) = x.sin_cos();
            assert!(ulps(s, es) <= 1.0 && ulps(c, ec) <= 1.0, "{x}: ({s}, {c}) vs ({es}, {ec})");
        }
        // Four at a time: the same bits, the fallback lanes included.
        let odd = [f64::NAN, 1.0, f64::INFINITY, -0.0, 0.5, -3e5, 2.0, f64::NEG_INFINITY];
        for x in odd.chunks_exact(4).chain(xs.chunks_exact(4)) {
            let x: [f64; 4] = x.try_into().unwrap();
            let (s4, c4) = sin_cos4(x);
            for (k, v) in x.iter().enumerate() {
                let (s, c) = sin_cos(*v);
                assert_eq!((s4[k].to_bits(), c4[k].to_bits()), (s.to_bits(), c.to_bits()), "{v}");
            }
        }
        for zero in [0.0f64, -0.0] {
            let (s, c) = sin_cos(zero);
            assert_eq!((s.to_bits(), c), (zero.to_bits(), 1.0));
        }
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let (s, c) = sin_cos(bad);
            assert!(s.is_nan() && c.is_nan());
        }
    }
}
