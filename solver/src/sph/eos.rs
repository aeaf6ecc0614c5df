//! Equations of state of weakly compressible SPH blood, p(ρ), with the
//! sound speed c = √(dp/dρ) that sets the time step:
//! - Tait (Monaghan 1994; Batchelor 1967): p = B[(ρ/ρ0)^γ − 1] + p_b,
//!   B = ρ0 c0²/γ, γ = 7 for water-like liquids;
//! - linear Us–Up Hugoniot with Mie–Grüneisen (as in Abaqus and LS-DYNA,
//!   the SPH TAVI paper's choice with c0 = 75 m/s, s = 0, Γ0 = 0):
//!   η = 1 − ρ0/ρ, p = ρ0 c0² η/(1 − s η)² (1 − Γ0 η/2) + Γ0 ρ0 E_m + p_b;
//!   with s = Γ0 = 0, p = ρ0 c0² (1 − ρ0/ρ) + p_b.
//!
//! p_b is the initial (background) pressure, 80 mmHg in the LS-DYNA TAVI
//! study; both forms give p = p_b at ρ = ρ0 and c = c0 there.

/// An equation of state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Eos {
    Tait {
        /// ρ0 [kg/m³], c0 [m/s], γ, p_b [Pa].
        density: f64,
        sound_speed: f64,
        exponent: f64,
        background: f64,
    },
    UsUp {
        /// ρ0 [kg/m³], c0 [m/s], s, Γ0, p_b [Pa].
        density: f64,
        sound_speed: f64,
        slope: f64,
        gruneisen: f64,
        background: f64,
    },
}

/// x^γ, by multiplication for a whole γ (Tait's 7, the common case, which
/// every fluid particle takes every step; `arithmetic::powi`, in line) and
/// by `powf` otherwise.
fn power(x: f64, exponent: f64) -> f64 {
    if exponent.fract() == 0.0 && exponent.abs() <= 64.0 {
        crate::arithmetic::powi(x, exponent as i32)
    } else {
        x.powf(exponent)
    }
}

impl Eos {
    /// p(ρ) [Pa], with specific internal energy E_m [J/kg] (used by the
    /// Grüneisen term only).
    pub fn pressure(&self, rho: f64, energy: f64) -> f64 {
        match *self {
            Eos::Tait {
                density,
                sound_speed,
                exponent,
                background,
            } => {
                let b = density * sound_speed * sound_speed / exponent;
                b * (power(rho / density, exponent) - 1.0) + background
            }
            Eos::UsUp {
                density,
                sound_speed,
                slope,
                gruneisen,
                background,
            } => {
                let eta = 1.0 - density / rho;
                density * sound_speed * sound_speed * eta / (1.0 - slope * eta).powi(2)
                    * (1.0 - 0.5 * gruneisen * eta)
                    + gruneisen * density * energy
                    + background
            }
        }
    }

    /// ρ0 [kg/m³].
    pub fn reference_density(&self) -> f64 {
        match *self {
            Eos::Tait { density, .. } | Eos::UsUp { density, .. } => density,
        }
    }

    /// The density at which the law gives pressure `p` at zero internal
    /// energy [kg/m³]: what a wall particle takes from the pressure
    /// extrapolated to it (Adami et al. 2012, eq. 28). Tait inverts in
    /// closed form, ρ = ρ0 [(p − p_b)/B + 1]^(1/γ), clamped at ρ0/2 below
    /// the pressure of that expansion (the law's cavitation-free range);
    /// the Hugoniot by Newton's method on p(ρ), monotone for
    /// 0 ≤ s η < 1, from ρ0.
    pub fn density(&self, p: f64) -> f64 {
        match *self {
            Eos::Tait {
                density,
                sound_speed,
                exponent,
                background,
            } => {
                let b = density * sound_speed * sound_speed / exponent;
                let ratio = ((p - background) / b + 1.0).max(power(0.5, exponent));
                density * ratio.powf(1.0 / exponent)
            }
            Eos::UsUp { density, .. } => {
                let mut rho = density;
                for _ in 0..50 {
                    let c = self.sound_speed(rho);
                    let step = (self.pressure(rho, 0.0) - p) / (c * c);
                    rho = (rho - step).max(0.5 * density);
                    if step.abs() <= 1e-14 * density {
                        break;
                    }
                }
                rho
            }
        }
    }

    /// c(ρ) = √(∂p/∂ρ) at fixed energy [m/s].
    pub fn sound_speed(&self, rho: f64) -> f64 {
        match *self {
            Eos::Tait {
                density,
                sound_speed,
                exponent,
                ..
            } => sound_speed * (rho / density).powf(0.5 * (exponent - 1.0)),
            Eos::UsUp {
                density,
                sound_speed,
                slope,
                gruneisen,
                ..
            } => {
                // p = K η g(η), K = ρ0 c0², g = (1 − Γη/2)/(1 − sη)²;
                // dp/dρ = K (ρ0/ρ²) d(η g)/dη.
                let eta = 1.0 - density / rho;
                let denominator = 1.0 - slope * eta;
                let g = (1.0 - 0.5 * gruneisen * eta) / (denominator * denominator);
                let dg = (-0.5 * gruneisen) / (denominator * denominator)
                    + (1.0 - 0.5 * gruneisen * eta) * 2.0 * slope / denominator.powi(3);
                let k = density * sound_speed * sound_speed;
                (k * density / (rho * rho) * (g + eta * dg)).sqrt()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// 80 mmHg, the LS-DYNA study's initial pressure.
    const BACKGROUND: f64 = 80.0 * 133.322_387_415;

    fn laws() -> [Eos; 3] {
        [
            Eos::Tait {
                density: 1060.0,
                sound_speed: 75.0,
                exponent: 7.0,
                background: BACKGROUND,
            },
            // The SPH paper's: c0 = 75 m/s, s = 0, Γ0 = 0.
            Eos::UsUp {
                density: 1060.0,
                sound_speed: 75.0,
                slope: 0.0,
                gruneisen: 0.0,
                background: BACKGROUND,
            },
            Eos::UsUp {
                density: 1060.0,
                sound_speed: 75.0,
                slope: 1.5,
                gruneisen: 0.5,
                background: BACKGROUND,
            },
        ]
    }

    /// At ρ0 every law gives the background pressure and the sound speed c0.
    #[test]
    fn at_the_reference_density_the_pressure_is_the_background_and_c_is_c0() {
        for law in laws() {
            assert_relative_eq!(law.pressure(1060.0, 0.0), BACKGROUND, max_relative = 1e-14);
            assert_relative_eq!(law.sound_speed(1060.0), 75.0, max_relative = 1e-14);
        }
    }

    /// c² = ∂p/∂ρ by central differences (step 1e-6 ρ0) at compressions
    /// and expansions of a few percent.
    #[test]
    fn the_sound_speed_is_the_derivative_of_the_pressure() {
        for law in laws() {
            for rho in [1000.0, 1060.0, 1100.0] {
                let e = 1e-6 * 1060.0;
                let dp = (law.pressure(rho + e, 0.0) - law.pressure(rho - e, 0.0)) / (2.0 * e);
                assert_relative_eq!(law.sound_speed(rho).powi(2), dp, max_relative = 1e-7);
            }
        }
    }

    /// `density` inverts `pressure` at zero energy, to rounding, across
    /// ±5 % compression for each law.
    #[test]
    fn the_density_inverts_the_pressure() {
        for law in laws() {
            for rho in [1010.0, 1060.0, 1110.0] {
                let p = law.pressure(rho, 0.0);
                assert_relative_eq!(law.density(p), rho, max_relative = 1e-12);
            }
        }
    }

    /// With s = Γ0 = 0 the Hugoniot form is p = ρ0 c0² (1 − ρ0/ρ) + p_b
    /// (ANCHORS.md): 1 % compression gives ρ0 c0² · 0.01/1.01.
    #[test]
    fn the_paper_hugoniot_is_linear_in_eta() {
        let law = laws()[1];
        let rho = 1.01 * 1060.0;
        assert_relative_eq!(
            law.pressure(rho, 0.0) - BACKGROUND,
            1060.0 * 75.0 * 75.0 * (0.01 / 1.01),
            max_relative = 1e-13
        );
    }
}
