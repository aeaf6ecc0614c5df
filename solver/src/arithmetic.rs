//! Floating-point arithmetic the crate and its harness share.

/// x^n by binary powering: the squares of x by the bits of |n|, multiplied
/// in order, and the reciprocal for n < 0. These are the numbers of
/// `f64::powi`, whose exponent known only at run time is a call into the
/// runtime library (costlier than the arithmetic for Tait's 7, which every
/// SPH particle takes every step), here in line; and one rounding for
/// every caller, so that an expression folded ahead and evaluated later
/// gives the same number.
#[inline]
pub fn powi(x: f64, n: i32) -> f64 {
    let (mut bits, mut square, mut product) = (n.unsigned_abs(), x, 1.0);
    loop {
        if bits & 1 == 1 {
            product *= square;
        }
        bits >>= 1;
        if bits == 0 {
            break;
        }
        square *= square;
    }
    if n < 0 { 1.0 / product } else { product }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Bit for bit `f64::powi`, for whole powers of either sign.
    #[test]
    fn powers_are_those_of_the_runtime() {
        for x in [
            0.5,
            0.93,
            1.0,
            1.000_123_456_789,
            1.07,
            3.3,
            -1.7,
            3.0e10,
            1e-200,
        ] {
            for n in [-3, -2, -1, 0, 1, 2, 3, 7, 12, 64] {
                assert_eq!(powi(x, n).to_bits(), x.powi(n).to_bits(), "{x}^{n}");
            }
        }
    }
}
