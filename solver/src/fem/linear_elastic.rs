//! Isotropic linear elasticity (small strain), the material of the
//! verification spine.
//!
//! ε = ½ (∇u + ∇uᵀ), σ = λ tr(ε) I + 2 μ ε, W = ½ σ : ε, with the Lamé
//! constants from Young's modulus E and Poisson's ratio ν:
//! λ = E ν / ((1 + ν)(1 − 2ν)), μ = E / (2 (1 + ν)).
//!
//! For P1 the element stiffness is K_(ai)(bj) = V (λ ∂_i N_a ∂_j N_b +
//! μ ∂_j N_a ∂_i N_b + μ δ_ij ∇N_a · ∇N_b), indices a, b over nodes and
//! i, j over directions (Hughes, "The Finite Element Method", §3.10).

pub use super::material::MaterialError;
use super::p1::P1Tet;
use nalgebra::{Matrix3, SMatrix};

/// 12 × 12 element stiffness, dof order (node 0: x y z, node 1: x y z, …).
pub type ElementMatrix = SMatrix<f64, 12, 12>;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearElastic {
    pub lambda: f64,
    pub mu: f64,
}

impl LinearElastic {
    pub fn from_young_poisson(e: f64, nu: f64) -> Result<Self, MaterialError> {
        if !(e > 0.0 && e.is_finite()) {
            return Err(MaterialError::YoungsModulus(e));
        }
        if !(nu > -1.0 && nu < 0.5) {
            return Err(MaterialError::PoissonsRatio(nu));
        }
        Ok(Self {
            lambda: e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            mu: e / (2.0 * (1.0 + nu)),
        })
    }

    /// E = μ (3λ + 2μ)/(λ + μ).
    pub fn youngs_modulus(&self) -> f64 {
        self.mu * (3.0 * self.lambda + 2.0 * self.mu) / (self.lambda + self.mu)
    }

    /// ν = λ / (2 (λ + μ)).
    pub fn poissons_ratio(&self) -> f64 {
        self.lambda / (2.0 * (self.lambda + self.mu))
    }

    /// Cauchy stress for displacement gradient `grad_u` (∂u_i/∂x_j).
    pub fn stress(&self, grad_u: &Matrix3<f64>) -> Matrix3<f64> {
        let strain = strain(grad_u);
        Matrix3::identity() * (self.lambda * strain.trace()) + strain * (2.0 * self.mu)
    }

    /// Strain energy density W = ½ σ : ε.
    pub fn energy_density(&self, grad_u: &Matrix3<f64>) -> f64 {
        let strain = strain(grad_u);
        0.5 * self.lambda * strain.trace().powi(2) + self.mu * strain.norm_squared()
    }

    pub fn element_stiffness(&self, tet: &P1Tet) -> ElementMatrix {
        let mut k = ElementMatrix::zeros();
        let v = tet.volume;
        for a in 0..4 {
            let ga = tet.grads[a];
            for b in 0..4 {
                let gb = tet.grads[b];
                let dot = ga.dot(&gb);
                for i in 0..3 {
                    for j in 0..3 {
                        let delta = if i == j { dot } else { 0.0 };
                        k[(3 * a + i, 3 * b + j)] =
                            v * (self.lambda * ga[i] * gb[j] + self.mu * (ga[j] * gb[i] + delta));
                    }
                }
            }
        }
        k
    }
}

/// Symmetric part of the displacement gradient.
pub fn strain(grad_u: &Matrix3<f64>) -> Matrix3<f64> {
    (grad_u + grad_u.transpose()) * 0.5
}

/// Von Mises equivalent stress √(3/2 s : s), s the deviator of σ.
pub fn von_mises(stress: &Matrix3<f64>) -> f64 {
    let dev = stress - Matrix3::identity() * (stress.trace() / 3.0);
    (1.5 * dev.norm_squared()).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Point3, Rotation3, SVector, Vector3};
    use proptest::prelude::*;

    /// E and ν come back from the Lamé constants they made (rounding only).
    #[test]
    fn youngs_modulus_and_poissons_ratio_round_trip() {
        for (e, nu) in [(2e6, 0.48), (60e9, 0.3), (1.0, -0.2)] {
            let law = LinearElastic::from_young_poisson(e, nu).unwrap();
            assert_relative_eq!(law.youngs_modulus(), e, max_relative = 1e-14);
            assert_relative_eq!(law.poissons_ratio(), nu, max_relative = 1e-14);
        }
    }

    fn random_tet() -> impl Strategy<Value = P1Tet> {
        prop::array::uniform4(prop::array::uniform3(-1.0..1.0f64)).prop_filter_map(
            "well shaped",
            |v| {
                let v = v.map(Point3::from);
                let vol = (v[1] - v[0]).dot(&(v[2] - v[0]).cross(&(v[3] - v[0]))) / 6.0;
                let v = if vol < 0.0 {
                    [v[0], v[1], v[3], v[2]]
                } else {
                    v
                };
                (vol.abs() > 1e-2).then(|| P1Tet::new(v)).flatten()
            },
        )
    }

    fn material() -> impl Strategy<Value = LinearElastic> {
        (1e3..1e9f64, -0.9..0.49f64)
            .prop_map(|(e, nu)| LinearElastic::from_young_poisson(e, nu).unwrap())
    }

    fn nodal(f: impl Fn(&Point3<f64>) -> Vector3<f64>, tet: &P1Tet) -> SVector<f64, 12> {
        let mut u = SVector::<f64, 12>::zeros();
        for a in 0..4 {
            u.fixed_rows_mut::<3>(3 * a).copy_from(&f(&tet.vertices[a]));
        }
        u
    }

    proptest! {
        /// K is symmetric (it is the Hessian of a quadratic energy).
        #[test]
        fn stiffness_is_symmetric(tet in random_tet(), m in material()) {
            let k = m.element_stiffness(&tet);
            assert_relative_eq!(k, k.transpose(), max_relative = 1e-12, epsilon = 1e-12 * k.norm());
        }

        /// Rigid-body modes (three translations, three infinitesimal
        /// rotations) cost no energy: they span the null space of K, and K is
        /// positive on the six straining modes, so the null space is exactly six.
        #[test]
        fn rigid_body_modes_are_the_null_space(tet in random_tet(), m in material(), w in prop::array::uniform3(-1.0..1.0f64), t in prop::array::uniform3(-1.0..1.0f64)) {
            let k = m.element_stiffness(&tet);
            let omega = Vector3::from(w);
            let rigid = nodal(|x| Vector3::from(t) + omega.cross(&x.coords), &tet);
            prop_assert!((k * rigid).norm() <= 1e-9 * k.norm() * rigid.norm());
            let eig = nalgebra::SymmetricEigen::new(k).eigenvalues;
            let mut sorted: Vec<f64> = eig.iter().copied().collect();
            sorted.sort_by(f64::total_cmp);
            let scale = sorted[11];
            prop_assert!(sorted[..6].iter().all(|l| l.abs() < 1e-9 * scale));
            prop_assert!(sorted[6] > 1e-9 * scale);
        }

        /// uᵀ K u / 2 equals the energy of the (constant) strain of any affine
        /// field: the element integrates the energy exactly.
        #[test]
        fn energy_of_affine_fields_is_exact(tet in random_tet(), m in material(), g in prop::array::uniform9(-1.0..1.0f64)) {
            let grad = Matrix3::from_row_slice(&g);
            let u = nodal(|x| grad * x.coords, &tet);
            let k = m.element_stiffness(&tet);
            let discrete = 0.5 * (u.transpose() * k * u)[0];
            let exact = m.energy_density(&grad) * tet.volume;
            assert_relative_eq!(discrete, exact, max_relative = 1e-10, epsilon = 1e-12 * k.norm());
        }

        /// Objectivity of the small-strain energy: rotating the element does
        /// not change its stiffness in the rotated basis (K' = R K Rᵀ).
        #[test]
        fn stiffness_is_frame_invariant(tet in random_tet(), m in material(), axis in prop::array::uniform3(-1.0..1.0f64), angle in 0.0..6.0f64) {
            let r = Rotation3::new(Vector3::from(axis).normalize() * angle);
            let rotated = P1Tet::new(tet.vertices.map(|x| r * x)).unwrap();
            let mut big_r = SMatrix::<f64, 12, 12>::zeros();
            for a in 0..4 {
                big_r.fixed_view_mut::<3, 3>(3 * a, 3 * a).copy_from(r.matrix());
            }
            let k = m.element_stiffness(&tet);
            let expect = big_r * k * big_r.transpose();
            assert_relative_eq!(m.element_stiffness(&rotated), expect, epsilon = 1e-9 * k.norm());
        }
    }

    #[test]
    fn lame_constants() {
        let m = LinearElastic::from_young_poisson(200e9, 0.3).unwrap();
        assert_relative_eq!(m.mu, 200e9 / 2.6, max_relative = 1e-15);
        assert_relative_eq!(m.lambda, 200e9 * 0.3 / (1.3 * 0.4), max_relative = 1e-15);
        assert!(LinearElastic::from_young_poisson(1.0, 0.5).is_err());
        assert!(LinearElastic::from_young_poisson(-1.0, 0.3).is_err());
        // Uniaxial stress σ = E ε: strain (ε, −νε, −νε) gives σ_xx = E ε.
        let eps = 1e-3;
        let grad = Matrix3::from_diagonal(&Vector3::new(eps, -0.3 * eps, -0.3 * eps));
        let s = m.stress(&grad);
        assert_relative_eq!(s[(0, 0)], 200e9 * eps, max_relative = 1e-12);
        assert!(s[(1, 1)].abs() < 1e-6 * s[(0, 0)]);
    }
}
