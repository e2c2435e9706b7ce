//! `sin_cos` and `atan2` for the per-sample paths, from fdlibm (< 1 ulp).
//!
//! `sin_cos`: fdlibm's kernels on [−π/4, π/4] after a Cody–Waite reduction by π/2, about twice
//! as fast as two libm calls. Used for joint angles, which are small; |x| ≥ 1e3 or non-finite
//! inputs fall back to the standard library. `atan2`: fdlibm's `e_atan2.c`/`s_atan.c`, about half
//! the instructions of the system libm's correctly rounded one, and the same bits on every
//! machine (the leg IK calls it four times per leg and sample).
#![allow(clippy::excessive_precision)] // fdlibm's published constants, kept verbatim

const PIO2_1: f64 = 1.570_796_326_734_125_614_17e+00; // first 33 bits of π/2
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11; // π/2 − PIO2_1
const TWO_OVER_PI: f64 = std::f64::consts::FRAC_2_PI;

const S1: f64 = -1.666_666_666_666_663_243_48e-01;
const S2: f64 = 8.333_333_333_322_489_461_24e-03;
const S3: f64 = -1.984_126_982_985_794_931_34e-04;
const S4: f64 = 2.755_731_370_707_006_767_89e-06;
const S5: f64 = -2.505_076_025_340_686_341_95e-08;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-02;
const C2: f64 = -1.388_888_888_887_410_957_49e-03;
const C3: f64 = 2.480_158_728_947_672_941_78e-05;
const C4: f64 = -2.755_731_435_139_066_330_35e-07;
const C5: f64 = 2.087_572_321_298_174_827_90e-09;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

#[inline(always)]
fn kernel_sin(x: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = S2 + z * (S3 + z * S4) + z * w * (S5 + z * S6);
    x + z * x * (S1 + z * r)
}

#[inline(always)]
fn kernel_cos(x: f64) -> f64 {
    let z = x * x;
    let w = z * z;
    let r = z * (C1 + z * (C2 + z * C3)) + w * w * (C4 + z * (C5 + z * C6));
    let hz = 0.5 * z;
    let one_minus = 1.0 - hz;
    one_minus + (((1.0 - one_minus) - hz) + z * r)
}

/// `(sin x, cos x)`.
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() <= std::f64::consts::FRAC_PI_4 {
        return (kernel_sin(x), kernel_cos(x));
    }
    // NaN fails this comparison and takes the library path too.
    if x.is_nan() || x.abs() >= 1e3 {
        return x.sin_cos();
    }
    let n = (x * TWO_OVER_PI).round();
    let y = (x - n * PIO2_1) - n * PIO2_1T;
    let (s, c) = (kernel_sin(y), kernel_cos(y));
    match (n as i64) & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

const ATAN_HI: [f64; 4] = [
    4.636_476_090_008_060_935_15e-01,
    std::f64::consts::FRAC_PI_4,
    9.827_937_232_473_290_540_82e-01,
    std::f64::consts::FRAC_PI_2,
];
const ATAN_LO: [f64; 4] = [
    2.269_877_745_296_168_709_24e-17,
    3.061_616_997_868_383_017_93e-17,
    1.390_331_103_123_099_845_16e-17,
    6.123_233_995_736_766_035_87e-17,
];
const AT: [f64; 11] = [
    3.333_333_333_333_293_180_27e-01,
    -1.999_999_999_987_648_324_76e-01,
    1.428_571_427_250_346_637_11e-01,
    -1.111_111_040_546_235_578_80e-01,
    9.090_887_133_436_506_561_96e-02,
    -7.691_876_205_044_829_994_95e-02,
    6.661_073_137_387_531_206_69e-02,
    -5.833_570_133_790_573_486_45e-02,
    4.976_877_994_615_932_360_17e-02,
    -3.653_157_274_421_691_552_70e-02,
    1.628_582_011_536_578_236_23e-02,
];
const PI_LO: f64 = 1.224_646_799_147_353_207_2e-16; // π − PI

/// `atan(x)` for finite `x ≥ 0` (fdlibm `s_atan.c`).
#[inline(always)]
fn atan_nonneg(x: f64) -> f64 {
    if x >= 7.378_697_629_483_820_6e19 {
        // 2^66: atan is π/2 to double precision.
        return ATAN_HI[3] + ATAN_LO[3];
    }
    let (id, x) = if x < 0.4375 {
        if x < 7.450_580_596_923_828e-9 {
            return x; // 2^-27
        }
        (None, x)
    } else if x < 1.1875 {
        if x < 0.6875 { (Some(0), (2.0 * x - 1.0) / (2.0 + x)) } else { (Some(1), (x - 1.0) / (x + 1.0)) }
    } else if x < 2.4375 {
        (Some(2), (x - 1.5) / (1.0 + 1.5 * x))
    } else {
        (Some(3), -1.0 / x)
    };
    let z = x * x;
    let w = z * z;
    let s1 = z * (AT[0] + w * (AT[2] + w * (AT[4] + w * (AT[6] + w * (AT[8] + w * AT[10])))));
    let s2 = w * (AT[1] + w * (AT[3] + w * (AT[5] + w * (AT[7] + w * AT[9]))));
    match id {
        None => x - x * (s1 + s2),
        Some(i) => ATAN_HI[i] - ((x * (s1 + s2) - ATAN_LO[i]) - x),
    }
}

/// `atan2(y, x)` (rad, in [−π, π]); non-finite inputs fall back to the standard library.
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    if !(y.is_finite() && x.is_finite()) {
        return y.atan2(x);
    }
    let pi = std::f64::consts::PI;
    if y == 0.0 {
        // ±0 for x > +0, ±π for x < −0 (the sign of y kept).
        return if x.is_sign_negative() { pi.copysign(y) } else { y };
    }
    if x == 0.0 {
        return std::f64::consts::FRAC_PI_2.copysign(y);
    }
    let (ay, ax) = (y.abs(), x.abs());
    // |y/x| beyond 2^60: π/2; below 2^-60 with x < 0: the quotient vanishes next to π.
    let z = if ay > ax * 1.152_921_504_606_847e18 {
        std::f64::consts::FRAC_PI_2 + 0.5 * PI_LO
    } else if x < 0.0 && ay < ax * 8.673_617_379_884_035e-19 {
        0.0
    } else {
        atan_nonneg(ay / ax)
    };
    match (y < 0.0, x < 0.0) {
        (false, false) => z,
        (true, false) => -z,
        (false, true) => pi - (z - PI_LO),
        (true, true) => (z - PI_LO) - pi,
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn atan2_matches_the_standard_library() {
        let mut worst_ulps = 0.0f64;
        let mut n = 0u32;
        for i in 0..4001 {
            // Both signs, magnitudes from 1e-6 to 1e6, angles all round the circle.
            let a = -std::f64::consts::PI + i as f64 * std::f64::consts::TAU / 4000.0;
            for r in [1e-6, 0.37, 1.0, 2.9, 1e6] {
                let (y, x) = (r * a.sin(), r * (1.0 + 0.1 * i as f64 % 1.0) * a.cos());
                let (got, want) = (super::atan2(y, x), y.atan2(x));
                let ulp = f64::EPSILON * want.abs().max(f64::MIN_POSITIVE);
                worst_ulps = worst_ulps.max((got - want).abs() / ulp);
                n += 1;
            }
        }
        assert!(n > 20_000 && worst_ulps <= 1.0, "worst {worst_ulps} ulp");
        for (y, x) in [
            (0.0, 1.0),
            (-0.0, 1.0),
            (0.0, -1.0),
            (-0.0, -1.0),
            (1.0, 0.0),
            (-1.0, -0.0),
            (1e-300, -1e300),
            (1e300, 1e-300),
            (3.0, 3.0),
            (-3.0, -3.0),
        ] {
            let (got, want) = (super::atan2(y, x), f64::atan2(y, x));
            assert!(got == want || (got - want).abs() <= 4e-16, "atan2({y}, {x}) = {got}, want {want}");
            assert_eq!(got.is_sign_negative(), want.is_sign_negative(), "atan2({y}, {x}) sign");
        }
        assert!(super::atan2(f64::NAN, 1.0).is_nan() && super::atan2(1.0, f64::INFINITY) == 0.0);
    }

    #[test]
    fn matches_the_standard_library() {
        let mut worst = 0.0f64;
        let mut x = -40.0;
        while x < 40.0 {
            let (s, c) = super::sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            x += 0.000_731;
        }
        assert!(worst < 4e-16, "worst {worst:e}");
        for x in [0.0, -0.0, 1e-300, std::f64::consts::FRAC_PI_4, 1e3, 1e6, -1e9] {
            let (s, c) = super::sin_cos(x);
            assert!((s - x.sin()).abs() < 1e-15 && (c - x.cos()).abs() < 1e-15, "{x}");
        }
        let (s, c) = super::sin_cos(f64::NAN);
        assert!(s.is_nan() && c.is_nan());
    }
}
