//! SPH smoothing kernels W(r, h) in 1, 2 and 3 dimensions, with support
//! radius 2h and q = r/h:
//! - cubic spline (Monaghan 1992, Annu. Rev. Astron. Astrophys. 30:543):
//!   W = σ_d/h^d · {1 − 3q²/2 + 3q³/4, q < 1; (2 − q)³/4, 1 ≤ q < 2; 0},
//!   σ_1 = 2/3, σ_2 = 10/(7π), σ_3 = 1/π;
//! - Wendland C2 (Wendland 1995; Dehnen & Aly 2012), written for the same
//!   support 2h: W = α_d/h^d (1 − q/2)^4 (2q + 1) for q < 2, with
//!   α_2 = 7/(4π), α_3 = 21/(16π); in 1D the C2 function is Wendland's
//!   ψ_{2,1}, W = α_1/h (1 − q/2)^3 (1.5q + 1), α_1 = 5/8.
//!
//! Each integrates to one over its support (the normalisation: mixing the
//! support-h and support-2h conventions scales it by 2^d, a classic bug)
//! and `gradient` returns dW/dr, the radial derivative the momentum and
//! continuity equations use.

use std::f64::consts::PI;

/// Which kernel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kernel {
    CubicSpline,
    WendlandC2,
}

/// Dimensions a kernel supports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dimension {
    One = 1,
    Two = 2,
    Three = 3,
}

impl Kernel {
    /// The support radius in units of h.
    pub const SUPPORT: f64 = 2.0;

    /// The normalisation σ_d (or α_d).
    fn normalisation(self, dim: Dimension) -> f64 {
        match (self, dim) {
            (Kernel::CubicSpline, Dimension::One) => 2.0 / 3.0,
            (Kernel::CubicSpline, Dimension::Two) => 10.0 / (7.0 * PI),
            (Kernel::CubicSpline, Dimension::Three) => 1.0 / PI,
            (Kernel::WendlandC2, Dimension::One) => 5.0 / 8.0,
            (Kernel::WendlandC2, Dimension::Two) => 7.0 / (4.0 * PI),
            (Kernel::WendlandC2, Dimension::Three) => 21.0 / (16.0 * PI),
        }
    }

    /// The dimensionless shape f(q) and its derivative f′(q).
    fn shape(self, dim: Dimension, q: f64) -> (f64, f64) {
        match self {
            Kernel::CubicSpline => {
                if q < 1.0 {
                    (
                        1.0 - 1.5 * q * q + 0.75 * q * q * q,
                        -3.0 * q + 2.25 * q * q,
                    )
                } else if q < 2.0 {
                    let t = 2.0 - q;
                    (0.25 * t * t * t, -0.75 * t * t)
                } else {
                    (0.0, 0.0)
                }
            }
            Kernel::WendlandC2 => {
                if q >= 2.0 {
                    return (0.0, 0.0);
                }
                let t = 1.0 - 0.5 * q;
                match dim {
                    Dimension::One => (
                        t.powi(3) * (1.5 * q + 1.0),
                        -1.5 * t * t * (1.5 * q + 1.0) + 1.5 * t.powi(3),
                    ),
                    _ => (
                        t.powi(4) * (2.0 * q + 1.0),
                        -2.0 * t.powi(3) * (2.0 * q + 1.0) + 2.0 * t.powi(4),
                    ),
                }
            }
        }
    }

    /// W(r, h) [1/m^d].
    pub fn value(self, dim: Dimension, r: f64, h: f64) -> f64 {
        let d = dim as i32;
        self.normalisation(dim) / h.powi(d) * self.shape(dim, r / h).0
    }

    /// dW/dr (r, h) [1/m^(d+1)], ≤ 0.
    pub fn gradient(self, dim: Dimension, r: f64, h: f64) -> f64 {
        self.at(dim, h).gradient(r)
    }

    /// The kernel at fixed h and dimension, its constants computed once:
    /// the form a step evaluates for every pair.
    pub fn at(self, dim: Dimension, h: f64) -> Radial {
        Radial {
            kernel: self,
            dim,
            inverse_h: 1.0 / h,
            value_scale: self.normalisation(dim) / h.powi(dim as i32),
            gradient_scale: self.normalisation(dim) / h.powi(dim as i32 + 1),
        }
    }
}

/// A kernel at fixed h (`Kernel::at`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Radial {
    kernel: Kernel,
    dim: Dimension,
    inverse_h: f64,
    value_scale: f64,
    gradient_scale: f64,
}

impl Radial {
    /// W at r [1/m^d].
    #[inline]
    pub fn value(&self, r: f64) -> f64 {
        self.value_scale * self.kernel.shape(self.dim, r * self.inverse_h).0
    }

    /// dW/dr at r [1/m^(d+1)], ≤ 0.
    #[inline]
    pub fn gradient(&self, r: f64) -> f64 {
        self.gradient_scale * self.kernel.shape(self.dim, r * self.inverse_h).1
    }

    /// (dW/dr)/r at r, given 1/r [1/m^(d+2)]: the factor every pair term
    /// multiplies x_ij by. Written without branches on q, which a step's
    /// pairs take in no predictable order (a sixth of a Verlet list lies
    /// beyond the support, where it is zero): the cubic spline's
    /// f′(q) = 3 (1 − q)₊² − ¾ (2 − q)₊², taken as ¾ (2u − t)(2u + t) with
    /// u = (1 − q)₊ and t = (2 − q)₊, one multiplication where the squares
    /// take four; Wendland C2's f′(q)/q = −5 (1 − q/2)₊³ (in 1-D
    /// −3 (1 − q/2)₊²), which needs no 1/r. `factors4` is the same
    /// arithmetic on four lanes.
    #[inline(always)]
    pub fn factor(&self, r: f64, inverse_r: f64) -> f64 {
        match (self.kernel, self.dim) {
            (Kernel::CubicSpline, _) => {
                let q = r * self.inverse_h;
                let (t, u) = (positive(2.0 - q), positive(1.0 - q));
                0.75 * self.gradient_scale * ((u + u - t) * (u + u + t)) * inverse_r
            }
            (Kernel::WendlandC2, Dimension::One) => {
                let t = positive(1.0 - 0.5 * r * self.inverse_h);
                self.gradient_scale * self.inverse_h * (-3.0 * t * t)
            }
            (Kernel::WendlandC2, _) => {
                let t = positive(1.0 - 0.5 * r * self.inverse_h);
                self.gradient_scale * self.inverse_h * (-5.0 * t * t * t)
            }
        }
    }

    /// `factor` on four lanes (AVX2), operation for operation.
    ///
    /// # Safety
    /// The processor must have AVX2 (`lanes` checks before it calls).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    pub fn factors4(
        &self,
        r: std::arch::x86_64::__m256d,
        inverse_r: std::arch::x86_64::__m256d,
    ) -> std::arch::x86_64::__m256d {
        use std::arch::x86_64::*;
        let splat = _mm256_set1_pd;
        let zero = _mm256_setzero_pd();
        // max(x, 0) is x₊ as `positive` gives it: 0 for x ≤ 0 and for NaN.
        let positive = |x| _mm256_max_pd(x, zero);
        match (self.kernel, self.dim) {
            (Kernel::CubicSpline, _) => {
                let q = _mm256_mul_pd(r, splat(self.inverse_h));
                let t = positive(_mm256_sub_pd(splat(2.0), q));
                let u = positive(_mm256_sub_pd(splat(1.0), q));
                let twice = _mm256_add_pd(u, u);
                let shape = _mm256_mul_pd(_mm256_sub_pd(twice, t), _mm256_add_pd(twice, t));
                _mm256_mul_pd(
                    _mm256_mul_pd(splat(0.75 * self.gradient_scale), shape),
                    inverse_r,
                )
            }
            (Kernel::WendlandC2, dim) => {
                let half_q = _mm256_mul_pd(_mm256_mul_pd(splat(0.5), r), splat(self.inverse_h));
                let t = positive(_mm256_sub_pd(splat(1.0), half_q));
                let shape = if dim == Dimension::One {
                    _mm256_mul_pd(_mm256_mul_pd(splat(-3.0), t), t)
                } else {
                    _mm256_mul_pd(_mm256_mul_pd(_mm256_mul_pd(splat(-5.0), t), t), t)
                };
                _mm256_mul_pd(splat(self.gradient_scale * self.inverse_h), shape)
            }
        }
    }
}

/// x₊ = max(x, 0), as a select the lanes vectorise.
#[inline(always)]
fn positive(x: f64) -> f64 {
    if x > 0.0 { x } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    const KERNELS: [Kernel; 2] = [Kernel::CubicSpline, Kernel::WendlandC2];
    const DIMS: [Dimension; 3] = [Dimension::One, Dimension::Two, Dimension::Three];

    /// ∫ W dV = 1 over the support: ∫_0^{2h} W(r) S_d r^(d−1) dr with the
    /// sphere's measure S = 2, 2π, 4π, by the midpoint rule on 200 000
    /// intervals (error ~1e-10 for these piecewise polynomials).
    #[test]
    fn every_kernel_integrates_to_one() {
        let h = 0.37;
        let n = 200_000;
        for kernel in KERNELS {
            for dim in DIMS {
                let measure = [2.0, 2.0 * PI, 4.0 * PI][dim as usize - 1];
                let dr = 2.0 * h / n as f64;
                let integral: f64 = (0..n)
                    .map(|k| {
                        let r = (k as f64 + 0.5) * dr;
                        kernel.value(dim, r, h) * measure * r.powi(dim as i32 - 1) * dr
                    })
                    .sum();
                assert_relative_eq!(integral, 1.0, max_relative = 1e-8);
            }
        }
    }

    /// dW/dr by central differences (step 1e-7 h; the kernels are C2 or
    /// smoother inside the support), and zero beyond 2h.
    #[test]
    fn the_gradient_is_the_radial_derivative_and_the_support_is_2h() {
        let h = 0.5;
        for kernel in KERNELS {
            for dim in DIMS {
                for q in [0.1, 0.7, 1.0, 1.3, 1.9] {
                    let r = q * h;
                    let e = 1e-7 * h;
                    let fd =
                        (kernel.value(dim, r + e, h) - kernel.value(dim, r - e, h)) / (2.0 * e);
                    assert_relative_eq!(
                        kernel.gradient(dim, r, h),
                        fd,
                        max_relative = 1e-6,
                        epsilon = 1e-9
                    );
                }
                assert_eq!(kernel.value(dim, 2.0 * h, h), 0.0);
                assert_eq!(kernel.value(dim, 2.5 * h, h), 0.0);
                assert!(kernel.value(dim, 0.0, h) > 0.0);
            }
        }
    }

    /// The branch-free (dW/dr)/r and the precomputed W are the kernel's
    /// own, inside the support and beyond it, to rounding.
    #[test]
    fn the_radial_factor_and_value_are_the_kernels() {
        let h = 0.3;
        for kernel in KERNELS {
            for dim in DIMS {
                let radial = kernel.at(dim, h);
                for q in [0.05, 0.5, 0.99, 1.0, 1.01, 1.7, 1.999, 2.0, 2.4] {
                    let r = q * h;
                    assert_relative_eq!(
                        radial.factor(r, 1.0 / r),
                        kernel.gradient(dim, r, h) / r,
                        max_relative = 1e-12,
                        epsilon = 1e-12
                    );
                    assert_relative_eq!(
                        radial.value(r),
                        kernel.value(dim, r, h),
                        max_relative = 1e-12
                    );
                }
            }
        }
    }

    /// The cubic spline's central value σ_d/h^d (Monaghan 1992).
    #[test]
    fn the_cubic_spline_peaks_at_sigma_over_h_to_the_d() {
        assert_relative_eq!(
            Kernel::CubicSpline.value(Dimension::Three, 0.0, 2.0),
            1.0 / (8.0 * PI)
        );
        assert_relative_eq!(
            Kernel::CubicSpline.value(Dimension::Two, 0.0, 1.0),
            10.0 / (7.0 * PI)
        );
    }
}
