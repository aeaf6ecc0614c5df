//! Coulomb friction for penalty contact: the elastic-predictor /
//! return-mapping update of the tangential force (Wriggers, Computational
//! Contact Mechanics, 2nd ed. 2006, §5.2; Laursen 2002, §5.3).
//!
//! The tangential force on the body is regularised by a tangential penalty
//! ε_T (the stiffness of the stick "spring" between the body point and the
//! point it sticks to). From the committed force f_T^n, a slip increment
//! Δg_T gives the trial
//!   f_T^tr = f_T^n − ε_T Δg_T,
//! and the Coulomb cone |f_T| ≤ μ f_N returns
//!   stick: f_T = f_T^tr                     if |f_T^tr| ≤ μ f_N,
//!   slip:  f_T = μ f_N t,  t = f_T^tr/|f_T^tr|  otherwise.
//! Its linearisation, for the Newton tangent, is
//!   stick: df_T = df_T^tr,
//!   slip:  df_T = μ t df_N + (μ f_N/|f_T^tr|)(I − t⊗t) df_T^tr,
//! which is not symmetric: a slipping contact makes the tangent
//! unsymmetric, and the Newton driver then factorises it by LU.

use nalgebra::{Matrix3, Vector3};

/// The Coulomb coefficient and the tangential penalty of a contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Coulomb {
    /// μ (dimensionless, ≥ 0); 0 is frictionless.
    pub coefficient: f64,
}

/// The returned tangential force and how it depends on the trial force
/// and the normal force.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Returned {
    /// f_T on the body [N].
    pub force: Vector3<f64>,
    pub slipping: bool,
    /// ∂f_T/∂f_T^tr.
    pub d_trial: Matrix3<f64>,
    /// ∂f_T/∂f_N.
    pub d_normal: Vector3<f64>,
}

impl Coulomb {
    /// The return mapping of the trial force `trial` under normal force
    /// `normal` (≥ 0) [N].
    pub fn return_map(&self, trial: Vector3<f64>, normal: f64) -> Returned {
        let limit = self.coefficient * normal.max(0.0);
        let size = trial.norm();
        if size <= limit {
            return Returned {
                force: trial,
                slipping: false,
                d_trial: Matrix3::identity(),
                d_normal: Vector3::zeros(),
            };
        }
        let t = trial / size;
        Returned {
            force: t * limit,
            slipping: true,
            d_trial: (Matrix3::identity() - t * t.transpose()) * (limit / size),
            d_normal: t * self.coefficient,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn inside_the_cone_the_trial_force_sticks() {
        let c = Coulomb { coefficient: 0.3 };
        let r = c.return_map(Vector3::new(0.1, 0.2, 0.0), 1.0);
        assert!(!r.slipping);
        assert_eq!(r.force, Vector3::new(0.1, 0.2, 0.0));
    }

    /// Outside the cone the force lies on it, along the trial direction.
    #[test]
    fn outside_the_cone_the_force_returns_to_mu_n_along_the_trial() {
        let c = Coulomb { coefficient: 0.1 };
        let r = c.return_map(Vector3::new(3.0, 4.0, 0.0), 2.0);
        assert!(r.slipping);
        assert_relative_eq!(r.force, Vector3::new(0.12, 0.16, 0.0), epsilon = 1e-15);
    }

    /// The linearisation against central differences (step 1e-7 of forces
    /// ~1: truncation ~1e-14, rounding ~1e-9).
    #[test]
    fn the_linearisation_is_the_derivative_of_the_return_map() {
        let c = Coulomb { coefficient: 0.25 };
        for (trial, normal) in [
            (Vector3::new(0.3, -0.7, 0.2), 1.5),
            (Vector3::new(0.05, 0.02, 0.0), 1.0),
        ] {
            let r = c.return_map(trial, normal);
            let h = 1e-7;
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = h;
                let d = (c.return_map(trial + e, normal).force
                    - c.return_map(trial - e, normal).force)
                    / (2.0 * h);
                assert_relative_eq!(r.d_trial.column(k).into_owned(), d, epsilon = 1e-8);
            }
            let d = (c.return_map(trial, normal + h).force - c.return_map(trial, normal - h).force)
                / (2.0 * h);
            assert_relative_eq!(r.d_normal, d, epsilon = 1e-8);
        }
    }
}
