//! Normal gap of a slave node over a master triangle, with its exact first
//! and second derivatives: the kinematics of node-to-segment penalty
//! contact (Wriggers, *Computational Contact Mechanics*, 2nd ed., Springer
//! 2006, ch. 4).
//!
//! For a slave node x_s and a master triangle (x_1, x_2, x_3), current
//! configuration,
//!
//! ```text
//! a = (x_2 − x_1) × (x_3 − x_1),   A = ‖a‖ (twice the area),   n = a / A,
//! g = (x_s − x_1) · n,
//! ```
//!
//! g < 0 when the node is behind the face (penetration). A penalty ε over a
//! slave area A_s stores W = ε A_s g² / 2 while g < 0, whose residual and
//! consistent tangent are
//!
//! ```text
//! r = ε A_s g ∇g,    K = ε A_s (∇g ⊗ ∇g + g ∇²g),
//! ```
//!
//! with ∇ over the twelve coordinates (x_s, x_1, x_2, x_3).
//!
//! # Derivatives
//!
//! Write E_1 = x_3 − x_2, E_2 = x_1 − x_3, E_3 = x_2 − x_1 for the edges
//! opposite each vertex and m_i = n × E_i / A for the in-plane gradients of
//! the barycentric coordinates, so that N_i(y) = m_i · (y − x_j) for any
//! j ≠ i. The projection of x_s on the plane is p = x_s − g n = Σ N_i x_i
//! with N_i = N_i(x_s). Let a ∈ {s, 1, 2, 3} index the four nodes, with
//!
//! ```text
//! c = (c_s, c_1, c_2, c_3) = (1, −N_1, −N_2, −N_3),   m_s = 0,
//! ```
//!
//! so that Σ_a c_a = 0 and Σ_a c_a x_a = x_s − p = g n.
//!
//! *Normal.* δa = Σ_i E_i × δx_i (i = 1, 2, 3). For an in-plane E_i only
//! the normal part of δx_i survives the in-plane projection
//! P = I − n ⊗ n: P (E_i × δx_i) = (n · δx_i) E_i × n = −A (n · δx_i) m_i,
//! hence
//!
//! ```text
//! δn = P δa / A = −Σ_i m_i (n · δx_i).
//! ```
//!
//! *Gradient.* m_i · (x_s − x_1) = N_i − δ_i1, so
//! (x_s − x_1) · δn = −Σ_i (N_i − δ_i1) n · δx_i and
//!
//! ```text
//! δg = n · (δx_s − δx_1) + (x_s − x_1) · δn = Σ_a c_a n · δx_a,
//! ∇g = (n, −N_1 n, −N_2 n, −N_3 n).
//! ```
//!
//! *Barycentric coordinates.* Varying p = x_s − g n = Σ_j N_j x_j gives
//! Σ_j δN_j x_j = δx_s − Σ_j N_j δx_j − δg n − g δn. Dotting with m_i,
//! which is orthogonal to n and has m_i · x_j − m_i · x_k = δ_ij − δ_ik
//! (and Σ_j δN_j = 0), isolates
//!
//! ```text
//! δN_i = m_i · Σ_a c_a δx_a + g Σ_j (m_i · m_j) (n · δx_j),
//! ```
//!
//! so δc_a = −m_a · Σ_b c_b δx_b − g Σ_b (m_a · m_b) (n · δx_b) for every
//! a (c_s is constant and m_s = 0).
//!
//! *Hessian.* Differentiating the blocks c_a n of ∇g, with
//! ∂n/∂x_b = −m_b ⊗ n and ∂c_a/∂x_b = −c_b m_a − g (m_a · m_b) n,
//!
//! ```text
//! ∂²g/∂x_a∂x_b = n ⊗ ∂c_a/∂x_b + c_a ∂n/∂x_b
//!              = −c_b n ⊗ m_a − c_a m_b ⊗ n − g (m_a · m_b) n ⊗ n,
//! ```
//!
//! visibly symmetric (block ba is the transpose of block ab). The slave
//! block vanishes (g is linear in x_s) and the slave–master blocks are
//! ∂n/∂x_b.

use nalgebra::{Matrix3, Point3, SMatrix, SVector, Vector3};

/// The normal gap of a slave node over a master triangle and its
/// derivatives with respect to (x_s, x_1, x_2, x_3).
#[derive(Debug, Clone, PartialEq)]
pub struct NormalGap {
    /// g = (x_s − x_1) · n, negative behind the face.
    pub gap: f64,
    /// Unit normal n = (x_2 − x_1) × (x_3 − x_1) / ‖·‖.
    pub normal: Vector3<f64>,
    /// Barycentric coordinates (N_1, N_2, N_3) of the projection of x_s on
    /// the triangle's plane (outside [0, 1] when it falls off the triangle).
    pub barycentric: [f64; 3],
    /// ∂g/∂(x_s, x_1, x_2, x_3) = (n, −N_1 n, −N_2 n, −N_3 n).
    pub gradient: SVector<f64, 12>,
    /// ∂²g/∂(x_s, x_1, x_2, x_3)², exact and symmetric.
    pub hessian: SMatrix<f64, 12, 12>,
}

/// Normal gap of the slave node `xs` over the plane of the master triangle
/// `x` (counter-clockwise about its normal), with its gradient and Hessian.
///
/// # Panics
///
/// If the triangle has zero area (no normal).
pub fn normal_gap(xs: &Point3<f64>, x: [&Point3<f64>; 3]) -> NormalGap {
    let [x1, x2, x3] = x;
    let a = (x2 - x1).cross(&(x3 - x1));
    let twice_area = a.norm();
    assert!(
        twice_area > 0.0,
        "a master triangle must have a positive area"
    );
    let n = a / twice_area;
    let gap = (xs - x1).dot(&n);
    let edges = [x3 - x2, x1 - x3, x2 - x1];
    let m = edges.map(|e| n.cross(&e) / twice_area);
    let n2 = m[1].dot(&(xs - x3));
    let n3 = m[2].dot(&(xs - x1));
    let n1 = 1.0 - n2 - n3;
    // Slave first: c = (1, −N_1, −N_2, −N_3), m_s = 0.
    let c = [1.0, -n1, -n2, -n3];
    let ms = [Vector3::zeros(), m[0], m[1], m[2]];
    let mut gradient = SVector::<f64, 12>::zeros();
    let mut hessian = SMatrix::<f64, 12, 12>::zeros();
    let nn = n * n.transpose();
    for i in 0..4 {
        gradient.fixed_rows_mut::<3>(3 * i).copy_from(&(c[i] * n));
        for j in i..4 {
            let block: Matrix3<f64> = -c[j] * n * ms[i].transpose()
                - c[i] * ms[j] * n.transpose()
                - gap * ms[i].dot(&ms[j]) * nn;
            hessian
                .fixed_view_mut::<3, 3>(3 * i, 3 * j)
                .copy_from(&block);
            hessian
                .fixed_view_mut::<3, 3>(3 * j, 3 * i)
                .copy_from(&block.transpose());
        }
    }
    NormalGap {
        gap,
        normal: n,
        barycentric: [n1, n2, n3],
        gradient,
        hessian,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Rotation3;
    use proptest::prelude::*;
    use proptest::test_runner::RngSeed;

    /// The gap at twelve stacked coordinates (x_s, x_1, x_2, x_3).
    fn at(q: &SVector<f64, 12>) -> NormalGap {
        let p = |i: usize| Point3::new(q[3 * i], q[3 * i + 1], q[3 * i + 2]);
        normal_gap(&p(0), [&p(1), &p(2), &p(3)])
    }

    fn stack(xs: Point3<f64>, x: [Point3<f64>; 3]) -> SVector<f64, 12> {
        SVector::from_iterator(
            [xs, x[0], x[1], x[2]]
                .iter()
                .flat_map(|p| p.coords.iter().copied()),
        )
    }

    /// A slave point and a triangle perturbed from the unit right triangle
    /// by at most 0.3 per coordinate: edges of order one, area ≥ 0.05.
    fn configuration() -> impl Strategy<Value = SVector<f64, 12>> {
        (
            prop::array::uniform3(-1.0..2.0f64),
            prop::array::uniform3(prop::array::uniform3(-0.3..0.3f64)),
        )
            .prop_map(|(xs, d)| {
                let base = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
                let corner = |i: usize| {
                    Point3::new(
                        base[i][0] + d[i][0],
                        base[i][1] + d[i][1],
                        base[i][2] + d[i][2],
                    )
                };
                stack(Point3::from(xs), [corner(0), corner(1), corner(2)])
            })
    }

    #[test]
    fn flat_triangle_in_closed_form() {
        // Triangle (0,0,0), (2,0,0), (0,1,0): n = e_z, N_2 = x/2, N_3 = y.
        let [x1, x2, x3] = [
            Point3::origin(),
            Point3::new(2.0, 0.0, 0.0),
            Point3::new(0.0, 1.0, 0.0),
        ];
        let gap = normal_gap(&Point3::new(0.5, 0.25, 0.3), [&x1, &x2, &x3]);
        // Sums and products of short binary fractions: exact to rounding.
        assert_relative_eq!(gap.gap, 0.3, epsilon = 1e-15);
        assert_relative_eq!(gap.normal, Vector3::z(), epsilon = 1e-15);
        for (got, want) in gap.barycentric.iter().zip([0.5, 0.25, 0.25]) {
            assert_relative_eq!(*got, want, epsilon = 1e-15);
        }
        let mut want = SVector::<f64, 12>::zeros();
        for (block, c) in [1.0, -0.5, -0.25, -0.25].into_iter().enumerate() {
            want[3 * block + 2] = c;
        }
        assert_relative_eq!(gap.gradient, want, epsilon = 1e-15);
        // Moving x_s in its plane leaves g unchanged: H_ss = 0 exactly.
        assert_eq!(gap.hessian.fixed_view::<3, 3>(0, 0).amax(), 0.0);
    }

    #[test]
    fn sign_of_the_gap() {
        let x = [
            Point3::new(0.1, 0.2, 0.3),
            Point3::new(1.2, 0.1, 0.5),
            Point3::new(0.3, 0.9, 0.1),
        ];
        let normal = (x[1] - x[0]).cross(&(x[2] - x[0])).normalize();
        let centroid = Point3::from((x[0].coords + x[1].coords + x[2].coords) / 3.0);
        for offset in [-0.2, 0.2] {
            let gap = normal_gap(&(centroid + offset * normal), [&x[0], &x[1], &x[2]]);
            // g is the offset along n, up to the rounding of order-one terms.
            assert_relative_eq!(gap.gap, offset, epsilon = 1e-14);
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 64,
            rng_seed: RngSeed::Fixed(4),
            ..ProptestConfig::default()
        })]

        /// ∇g and ∇²g against central differences of g and of ∇g, step
        /// h = 1e-6 on unit lengths: truncation O(h²) ≈ 1e-12 and rounding
        /// ε/h ≈ 1e-10, so a tolerance of 1e-6 × max(1, |·|) is far above
        /// both and far below any wrong term.
        #[test]
        fn derivatives_match_central_differences(q in configuration()) {
            let exact = at(&q);
            let h = 1e-6;
            let mut gradient = SVector::<f64, 12>::zeros();
            let mut hessian = SMatrix::<f64, 12, 12>::zeros();
            for k in 0..12 {
                let mut plus = q;
                let mut minus = q;
                plus[k] += h;
                minus[k] -= h;
                let (up, down) = (at(&plus), at(&minus));
                gradient[k] = (up.gap - down.gap) / (2.0 * h);
                hessian.set_column(k, &((up.gradient - down.gradient) / (2.0 * h)));
            }
            assert_relative_eq!(gradient, exact.gradient, epsilon = 1e-6 * exact.gradient.amax().max(1.0));
            assert_relative_eq!(hessian, exact.hessian, epsilon = 1e-6 * exact.hessian.amax().max(1.0));
        }

        /// ∇²g is symmetric (block ba = (block ab)ᵀ), to rounding.
        #[test]
        fn hessian_is_symmetric(q in configuration()) {
            let h = at(&q).hessian;
            assert_relative_eq!(h, h.transpose(), epsilon = 1e-12 * h.amax());
        }

        /// g is invariant, and ∇g rotates with the configuration, under a
        /// rigid motion x ↦ Q x + t (both to the rounding of order-one sums).
        #[test]
        fn rigid_motions_preserve_the_gap(
            q in configuration(),
            axis_angle in prop::array::uniform3(-3.0..3.0f64),
            shift in prop::array::uniform3(-5.0..5.0f64),
        ) {
            let rotation = Rotation3::new(Vector3::from(axis_angle));
            let shift = Vector3::from(shift);
            let mut moved = q;
            for i in 0..4 {
                let x = q.fixed_rows::<3>(3 * i).into_owned();
                moved.fixed_rows_mut::<3>(3 * i).copy_from(&(rotation * x + shift));
            }
            let (before, after) = (at(&q), at(&moved));
            assert_relative_eq!(after.gap, before.gap, epsilon = 1e-12);
            for i in 0..4 {
                let rotated = rotation * before.gradient.fixed_rows::<3>(3 * i).into_owned();
                assert_relative_eq!(after.gradient.fixed_rows::<3>(3 * i).into_owned(), rotated, epsilon = 1e-12);
            }
        }
    }
}
