//! Elementary functions from IEEE-754 +, −, ×, ÷ (and √, which IEEE-754 also rounds
//! exactly) only, so that they give the same bits on every machine: the platform's
//! `sin`, `powf`, `cbrt` and `log` differ between libms in their last bit, and a last
//! bit can move a vertex across a pixel's sampling point or decide a rounded colour
//! byte, and so change the bytes of a frame.

/// `v` if it is greater than `acc`, else `acc` (the first of equals, and `acc` when `v`
/// is NaN): for floats one `maxss`/`maxsd`, where `f32::max` and `f64::max` spend three
/// or four instructions on NaN.
#[inline(always)]
pub(crate) fn greater<T: PartialOrd>(acc: T, v: T) -> T {
    if v > acc { v } else { acc }
}

/// `v` if it is less than `acc`, else `acc`: [`greater`]'s twin.
#[inline(always)]
pub(crate) fn lesser<T: PartialOrd>(acc: T, v: T) -> T {
    if v < acc { v } else { acc }
}

/// The `n`th root of `x ≥ 0` (`n ≥ 1`) by Newton's method, y ← ((n − 1)·y + x / yⁿ⁻¹) / n.
/// It starts from the exponent divided by n (read from the bits: within a few percent),
/// after whose first step every iterate is at or above the root (the arithmetic mean of
/// (n − 1) y's and x/yⁿ⁻¹ is at least their geometric mean, x^(1/n)) and falls
/// monotonically; it stops when a step no longer falls (what is left is rounding).
pub(crate) const fn root(x: f64, n: u32) -> f64 {
    if x <= 0.0 || n == 0 || x.is_nan() || x.is_infinite() {
        return if x.is_infinite() { x } else { 0.0 };
    }
    // log₂ x ≈ (bits − bits of 1.0)/2⁵²: divide that by n for a first guess.
    let one = 1.0f64.to_bits() as i64;
    let guess = f64::from_bits(((x.to_bits() as i64 - one) / n as i64 + one) as u64);
    let mut y = newton_root_step(x, n, guess);
    let mut steps = 0;
    while steps < 200 {
        let next = newton_root_step(x, n, y);
        if next >= y {
            break;
        }
        y = next;
        steps += 1;
    }
    y
}

/// One Newton step toward x^(1/n) from y: ((n − 1)·y + x / yⁿ⁻¹) / n.
const fn newton_root_step(x: f64, n: u32, y: f64) -> f64 {
    let mut p = 1.0; // y^(n−1)
    let mut k = 1;
    while k < n {
        p *= y;
        k += 1;
    }
    ((n - 1) as f64 * y + x / p) / n as f64
}

/// log₂ x for finite x > 0: x = m·2ᵉ with m in [√½, √2], and
/// ln m = 2·atanh z = 2·(z + z³/3 + z⁵/5 + …), z = (m − 1)/(m + 1), |z| < 0.172.
pub(crate) fn log2(x: f64) -> f64 {
    if x.is_nan() || x <= 0.0 {
        return f64::NAN;
    }
    // Subnormals: scale into the normal range first.
    let (x, bias) = if x < f64::MIN_POSITIVE {
        (x * (1u64 << 54) as f64, -54)
    } else {
        (x, 0)
    };
    let bits = x.to_bits();
    let mut e = ((bits >> 52) & 0x7ff) as i64 - 1023 + bias;
    let mut m = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52)); // in [1, 2)
    if m > std::f64::consts::SQRT_2 {
        m /= 2.0;
        e += 1;
    }
    let z = (m - 1.0) / (m + 1.0);
    let z2 = z * z;
    // Σ z²ᵏ/(2k + 1) by Horner's rule over nine terms: the first left out, z¹⁸/19, is
    // below 2·10⁻¹⁵ (and is multiplied by z again).
    let mut sum = 0.0;
    let mut k = INV_ODD.len();
    while k > 0 {
        k -= 1;
        sum = sum * z2 + INV_ODD[k];
    }
    e as f64 + 2.0 * z * sum * std::f64::consts::LOG2_E
}

/// 1/(2k + 1) for k = 0, 1, …, worked out when the program is compiled.
const INV_ODD: [f64; 9] = {
    let mut t = [0.0; 9];
    let mut k = 0;
    while k < 9 {
        t[k] = 1.0 / (2 * k + 1) as f64;
        k += 1;
    }
    t
};

/// 1/n! for n = 0, 1, …, worked out when the program is compiled.
const INV_FACTORIAL: [f64; 21] = {
    let mut t = [1.0; 21];
    let mut n = 1;
    while n < 21 {
        t[n] = t[n - 1] / n as f64;
        n += 1;
    }
    t
};

/// 2ʸ: y = k + f with f in [0, 1), 2ᶠ = eᵗ = Σ tⁿ/n! for t = f·ln 2 < 0.7, scaled by 2ᵏ.
pub(crate) fn exp2(y: f64) -> f64 {
    if y.is_nan() {
        return f64::NAN;
    }
    if y < -1075.0 {
        return 0.0;
    }
    if y > 1024.0 {
        return f64::INFINITY;
    }
    let k = y.floor();
    let t = (y - k) * std::f64::consts::LN_2;
    // Σ tⁿ/n! by Horner's rule; t¹⁷/17! < 10⁻¹⁷, so seventeen terms do.
    let mut sum = 0.0;
    let mut n = 17;
    while n > 0 {
        n -= 1;
        sum = sum * t + INV_FACTORIAL[n];
    }
    sum * pow2(k as i32)
}

/// (sin, cos) of an angle of `degrees`. The angle is brought into [−45°, 45°] in degrees,
/// where whole multiples of 90° come off exactly, and only then turned into radians t
/// (|t| ≤ π/4), where sin t = Σ (−1)ᵏ t²ᵏ⁺¹/(2k + 1)! and cos t = Σ (−1)ᵏ t²ᵏ/(2k)!
/// reach f64's precision within ten terms each. Exact at multiples of 90°.
pub(crate) fn sin_cos_deg(degrees: f64) -> (f64, f64) {
    if !degrees.is_finite() {
        return (f64::NAN, f64::NAN);
    }
    let mut x = degrees % 360.0; // exact
    if x < 0.0 {
        x += 360.0;
    }
    let quarter = (x / 90.0).round(); // 0 to 4
    let r = x - 90.0 * quarter; // exact (x is within a factor of two of 90·quarter)
    let t = r * (std::f64::consts::PI / 180.0);
    let t2 = t * t;
    // Horner's rule over the odd and the even terms, up to t¹⁹/19! and t²⁰/20!.
    let (mut sin, mut cos) = (0.0, 0.0);
    let mut k = 10;
    while k > 0 {
        k -= 1;
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        sin = sin * t2 + sign * INV_FACTORIAL[2 * k + 1];
        cos = cos * t2 + sign * INV_FACTORIAL[2 * k];
    }
    let (s, c) = (sin * t, cos);
    let (s, c) = match quarter as u32 % 4 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    };
    // + 0 turns a −0 into 0: cos 90° is 0, not −0.
    (s + 0.0, c + 0.0)
}

/// The angle of the point (x, y) from the +x axis, in degrees in (−180°, 180°]: atan2.
///
/// With +, −, ×, ÷ and √ only. |y/x| is brought to at most 1 (atan t = 90° − atan 1/t),
/// then twice halved by atan t = 2·atan(t / (1 + √(1 + t²))) to |t| ≤ tan(π/16) < 0.2,
/// where atan t = Σ (−1)ᵏ t²ᵏ⁺¹/(2k + 1) reaches f64's precision within twelve terms.
pub(crate) fn atan2_deg(y: f64, x: f64) -> f64 {
    if !(x.is_finite() && y.is_finite()) {
        return f64::NAN;
    }
    if x == 0.0 && y == 0.0 {
        return 0.0;
    }
    let (ax, ay) = (x.abs(), y.abs());
    // The angle in the first octant, of t = small/large ≤ 1.
    let swapped = ay > ax;
    let mut t = if swapped { ax / ay } else { ay / ax };
    for _ in 0..2 {
        t /= 1.0 + (1.0 + t * t).sqrt();
    }
    let t2 = t * t;
    let mut sum = 0.0;
    let mut k = 12;
    while k > 0 {
        k -= 1;
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        sum = sum * t2 + sign / (2 * k + 1) as f64;
    }
    let mut a = 4.0 * sum * t * (180.0 / std::f64::consts::PI);
    if swapped {
        a = 90.0 - a;
    }
    if x < 0.0 {
        a = 180.0 - a;
    }
    if y < 0.0 { -a } else { a }
}

/// 2ᵏ exactly (as far as f64 holds it), from the bits.
fn pow2(k: i32) -> f64 {
    if k < -1022 {
        // Below the normal range: two steps, the second one rounding into a subnormal.
        return pow2(k + 1022) * f64::from_bits(1u64 << 52);
    }
    f64::from_bits(((k + 1023) as u64) << 52)
}

/// xʸ for x in [0, 1] and y > 0 (a specular power): by repeated squaring when y is a
/// whole number up to 2¹⁶ (the usual shininess, and quick), else as 2^(y·log₂ x).
pub(crate) fn pow01(x: f64, y: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    if y == y.floor() && (1.0..=65536.0).contains(&y) {
        // x^y = Π x^(2^i) over the bits i of y.
        let (mut n, mut base, mut acc) = (y as u32, x, 1.0);
        while n > 0 {
            if n & 1 == 1 {
                acc *= base;
            }
            base *= base;
            n >>= 1;
        }
        return acc;
    }
    exp2(y * log2(x))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs().max(f64::MIN_POSITIVE)
    }

    #[test]
    fn sines_and_cosines_agree_with_the_platforms() {
        for i in -7200..=7200 {
            let d = i as f64 * 0.37;
            let (s, c) = sin_cos_deg(d);
            // The reference reduced to [−180°, 180°] in degrees first (exactly): radians of
            // a large angle have already lost more than the last bit.
            let mut x = d % 360.0;
            if x > 180.0 {
                x -= 360.0;
            } else if x < -180.0 {
                x += 360.0;
            }
            let r = x.to_radians();
            assert!((s - r.sin()).abs() < 1e-15, "sin {d}: {s} vs {}", r.sin());
            assert!((c - r.cos()).abs() < 1e-15, "cos {d}: {c} vs {}", r.cos());
        }
        for (d, s, c) in [
            (0.0, 0.0, 1.0),
            (90.0, 1.0, 0.0),
            (180.0, 0.0, -1.0),
            (-90.0, -1.0, 0.0),
        ] {
            let (s2, c2) = sin_cos_deg(d);
            assert_eq!((s2, c2), (s, c), "{d}");
            assert!(s2.is_sign_positive() || s2 != 0.0, "no −0");
        }
        assert!(sin_cos_deg(f64::INFINITY).0.is_nan());
    }

    #[test]
    fn roots_agree_with_the_platforms() {
        for i in 0..=2000 {
            let x = i as f64 / 1000.0;
            assert!(close(root(x, 3), x.cbrt(), 1e-15), "cbrt {x}");
            assert!(close(root(x, 5), x.powf(0.2), 1e-15), "fifth root {x}");
        }
        assert_eq!(root(0.0, 3), 0.0);
        assert_eq!(root(8.0, 3), 2.0);
    }

    #[test]
    fn logs_and_powers_agree_with_the_platforms() {
        for i in 1..=5000 {
            let x = i as f64 / 5000.0;
            assert!(
                close(log2(x), x.log2(), 1e-14) || (log2(x) - x.log2()).abs() < 1e-15,
                "log2 {x}"
            );
            for y in [0.5, 1.0, 2.4, 8.0, 32.0, 96.078_431, 100.0, 1000.0, 1000.5] {
                assert!(close(pow01(x, y), x.powf(y), 1e-10), "{x}^{y}");
            }
        }
        for y in [
            -1074.0, -1030.5, -100.25, -1.0, 0.0, 0.5, 1.0, 10.75, 1000.0,
        ] {
            assert!(close(exp2(y), f64::exp2(y), 1e-14), "2^{y}");
        }
        assert_eq!(log2(1.0), 0.0);
        assert_eq!(log2(0.25), -2.0);
        assert!(close(log2(1e-310), 1e-310f64.log2(), 1e-14));
        assert_eq!(pow01(0.0, 2.0), 0.0);
        assert_eq!(pow01(1.0, 2.0), 1.0);
    }
    #[test]
    fn arctangents_agree_with_the_platforms() {
        for i in -400..=400 {
            for j in -40..=40 {
                let (y, x) = (i as f64 * 0.0731, j as f64 * 0.917 + 0.003);
                let ours = atan2_deg(y, x);
                let theirs = y.atan2(x).to_degrees();
                assert!(
                    (ours - theirs).abs() < 1e-12,
                    "atan2({y}, {x}): {ours} vs {theirs}"
                );
            }
        }
        assert_eq!(atan2_deg(0.0, 1.0), 0.0);
        assert_eq!(atan2_deg(1.0, 0.0), 90.0);
        assert_eq!(atan2_deg(0.0, -1.0), 180.0);
        assert_eq!(atan2_deg(-1.0, 0.0), -90.0);
        assert!((atan2_deg(1.0, 1.0) - 45.0).abs() < 1e-13);
        assert_eq!(atan2_deg(0.0, 0.0), 0.0);
    }
}
