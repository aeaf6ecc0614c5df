//! Richardson extrapolation and the Grid Convergence Index (GCI).
//!
//! Follows I. B. Celik, U. Ghia, P. J. Roache, C. J. Freitas, H. Coleman and
//! P. E. Raad, "Procedure for estimation and reporting of uncertainty due to
//! discretization in CFD applications", J. Fluids Eng. 130(7):078001, 2008
//! (doi:10.1115/1.2960953), the procedure ASME V&V 20 adopts for the
//! numerical uncertainty `u_num`. The paper's equations could not be checked
//! against a stored copy, so they are cited by what they compute ("the
//! apparent-order equation"), not by number.
//!
//! Grids are indexed finest first: `h1 < h2 < h3`, solutions `φ1, φ2, φ3`.
//! All relative errors and GCIs are returned as fractions (0.022, not 2.2 %).
//!
//! "Roache 1998" below is P. J. Roache, "Verification and Validation in
//! Computational Science and Engineering", Hermosa, 1998, the origin of the
//! GCI and of its safety factors 1.25 (three grids) and 3 (two grids).

use serde::Serialize;
use thiserror::Error;

/// Safety factor of the three-grid GCI, `Fs = 1.25` (Celik et al. 2008,
/// fine-grid GCI; Roache 1998): the observed order is known, so a small margin
/// suffices.
pub const SAFETY_FACTOR_THREE_GRID: f64 = 1.25;

/// Safety factor of the two-grid GCI, `Fs = 3` (Roache 1998): the
/// order is assumed, not observed, so the margin is larger.
pub const SAFETY_FACTOR_TWO_GRID: f64 = 3.0;

/// Relative change at which the fixed-point iteration of the apparent-order
/// equation is taken as converged: `|p_{k+1} − p_k| ≤ 1e-12 p_{k+1}`.
pub const ORDER_TOLERANCE: f64 = 1e-12;

/// Iteration cap for the apparent-order equation. The iteration contracts
/// with factor about `|1 − ln r32 / ln r21|` (at large `p`), so it converges
/// in tens of iterations for comparable ratios and not at all when `r32` is
/// much larger than `r21` (roughly `r32 > r21²`); the cap turns the latter
/// into an error.
pub const MAX_ORDER_ITERATIONS: usize = 1000;

/// Why a GCI could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum GciError {
    /// Mesh sizes must be finite and strictly positive.
    #[error("{name} = {value}: mesh sizes must be finite and > 0")]
    InvalidSpacing {
        /// `"h1"`, `"h2"` or `"h3"`.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Grids must come finest first, with no two of the same size.
    #[error(
        "{finer} = {finer_value} is not < {coarser} = {coarser_value}: \
         mesh sizes must be strictly increasing, finest grid first"
    )]
    NotIncreasing {
        /// Name of the grid that should be finer.
        finer: &'static str,
        /// Its mesh size.
        finer_value: f64,
        /// Name of the grid that should be coarser.
        coarser: &'static str,
        /// Its mesh size.
        coarser_value: f64,
    },
    /// Solutions must be finite.
    #[error("{name} = {value}: solutions must be finite")]
    NonFiniteSolution {
        /// `"φ1"`, `"φ2"` or `"φ3"`.
        name: &'static str,
        /// The offending value.
        value: f64,
    },
    /// `ε21 = φ2 − φ1 = 0`.
    #[error("ε21 = 0: the two finest grids agree exactly; the order is undefined")]
    FinestGridsAgree,
    /// `ε32 = φ3 − φ2 = 0`.
    #[error("ε32 = 0: the two coarsest grids agree exactly; the order is undefined")]
    CoarsestGridsAgree,
    /// The relative errors divide by this value, which is zero.
    #[error("{name} = 0: relative errors with respect to it are undefined")]
    ZeroReference {
        /// `"φ1"`, `"φ2"` or `"φext21"`.
        name: &'static str,
    },
    /// The fixed-point iteration of the apparent-order equation failed.
    #[error(
        "the apparent order did not converge after {iterations} iteration(s) \
         (last p = {last_p}); the fixed point of Celik's order equation fails when r32 is \
         much larger than r21"
    )]
    OrderNotConverged {
        /// Iterations performed.
        iterations: usize,
        /// Last iterate (may be NaN or infinite).
        last_p: f64,
    },
    /// The apparent order came out as 0: `r21^p − 1 = 0` and Richardson
    /// extrapolation divides by it.
    #[error("the apparent order is 0 (|ε32| = |ε21| at equal ratios): no extrapolation")]
    ZeroOrder,
    /// The assumed order of the two-grid GCI must be finite and positive.
    #[error("p = {p}: the assumed order must be finite and > 0")]
    InvalidOrder {
        /// The offending order.
        p: f64,
    },
}

/// Result of the three-grid procedure of Celik et al. (2008), steps 1–5.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GciOutcome {
    /// Refinement ratio `r21 = h2/h1` (> 1).
    pub r21: f64,
    /// Refinement ratio `r32 = h3/h2` (> 1).
    pub r32: f64,
    /// Apparent order `p` from the apparent-order equation.
    pub p: f64,
    /// Fixed-point iterations the apparent-order equation needed to
    /// converge to [`ORDER_TOLERANCE`].
    pub p_iterations: usize,
    /// `s = sign(ε32/ε21) < 0`: the solution oscillates with refinement.
    /// The GCI is then less reliable and should be reported as such.
    pub oscillatory: bool,
    /// The outer absolute value of the apparent-order equation was active
    /// at the solution, `ln|ε32/ε21| + q(p) < 0`: the data fit a *growing*
    /// error. For a constant ratio this is exactly `|ε21| > |ε32|`
    /// (convergence ratio `ε21/ε32` beyond 1 in magnitude): divergence, and
    /// the GCI is meaningless. Not part of the paper's procedure; flagged
    /// because the absolute value hides it. For unequal ratios it is an
    /// indicator, not a proof.
    pub diverging: bool,
    /// Extrapolated value `φext21 = (r21^p φ1 − φ2)/(r21^p − 1)`.
    pub phi_ext: f64,
    /// Approximate relative error `ea21 = |(φ1 − φ2)/φ1|`.
    pub ea21: f64,
    /// Approximate relative error `ea32 = |(φ2 − φ3)/φ2|` of the coarser
    /// pair (used for `gci32`).
    pub ea32: f64,
    /// Extrapolated relative error `e_ext21 = |(φext21 − φ1)/φext21|`.
    pub e_ext21: f64,
    /// Fine-grid convergence index `GCI21 = 1.25 ea21/(r21^p − 1)`.
    pub gci21: f64,
    /// Coarser-pair index `GCI32 = 1.25 ea32/(r32^p − 1)` (Roache 1998),
    /// for the asymptotic-range check.
    pub gci32: f64,
    /// `GCI32 / (r21^p GCI21)`, ≈ 1 in the asymptotic range (Roache 1998;
    /// NASA NPARC verification tutorial).
    ///
    /// Caution: when `p` is the apparent order of the same three grids and
    /// the convergence is monotone, the apparent-order equation makes
    /// `|ε32|/(r32^p − 1) = r21^p |ε21|/(r21^p − 1)` hold exactly, so this
    /// ratio is identically `|φ1/φ2|`. It is close to 1 whenever the two
    /// finest solutions are close, and says nothing more; it carries
    /// information only in the oscillatory case or with an assumed order.
    pub asymptotic_ratio: f64,
}

impl GciOutcome {
    /// The results' record of this outcome for `quantity` on the grids `h`
    /// (finest first) with values `phi`, and its exact value if known.
    pub fn record(
        &self,
        quantity: String,
        unit: &str,
        h: [f64; 3],
        phi: [f64; 3],
        exact: Option<f64>,
    ) -> crate::results::Gci {
        crate::results::Gci {
            quantity,
            unit: unit.into(),
            h,
            phi,
            r21: self.r21,
            r32: self.r32,
            p: self.p,
            p_iterations: self.p_iterations,
            convergence: match (self.oscillatory, self.diverging) {
                (true, _) => "oscillatory",
                (false, true) => "diverging",
                (false, false) => "monotone",
            }
            .into(),
            phi_ext: self.phi_ext,
            ea21: self.ea21,
            e_ext21: self.e_ext21,
            gci21: self.gci21,
            gci32: self.gci32,
            asymptotic_ratio: self.asymptotic_ratio,
            exact,
        }
    }
}

/// Result of the two-grid GCI with an assumed order (Roache 1998).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GciTwoGridOutcome {
    /// Refinement ratio `r = h2/h1` (> 1).
    pub r: f64,
    /// The assumed order `p` (usually the formal order of the scheme).
    pub p: f64,
    /// The safety factor used, [`SAFETY_FACTOR_TWO_GRID`].
    pub safety_factor: f64,
    /// Extrapolated value `φext = (r^p φ1 − φ2)/(r^p − 1)`.
    pub phi_ext: f64,
    /// Approximate relative error `ea = |(φ1 − φ2)/φ1|`.
    pub ea: f64,
    /// Extrapolated relative error `e_ext = |(φext − φ1)/φext|`.
    pub e_ext: f64,
    /// `GCI = Fs ea/(r^p − 1)` with `Fs = 3`.
    pub gci: f64,
}

/// Discretisation uncertainty from three grids, Celik et al. (2008).
///
/// `h` are representative mesh sizes (`h = (V/N)^(1/dim)` for `N` cells in
/// a domain of measure `V`; only ratios enter) and `phi` the solutions,
/// **finest first**. With
/// `ε21 = φ2 − φ1`, `ε32 = φ3 − φ2` and `s = sign(ε32/ε21)`, the apparent
/// order solves
///
/// ```text
/// p = |ln|ε32/ε21| + q(p)| / ln r21,   q(p) = ln((r21^p − s)/(r32^p − s))
/// ```
///
/// by fixed-point iteration from `q = 0`, to a relative change of
/// [`ORDER_TOLERANCE`]. Then `φext21`, `ea21`, `e_ext21`, `GCI21`
/// (`Fs = 1.25`), `GCI32` and the asymptotic ratio; see [`GciOutcome`].
///
/// # Errors
///
/// Mesh sizes not finite, positive and strictly increasing; solutions not
/// finite; `ε21 = 0` or `ε32 = 0`; `φ1`, `φ2` or `φext21` zero; the
/// iteration not converging within [`MAX_ORDER_ITERATIONS`]; a zero order.
pub fn gci_three_grid(h: [f64; 3], phi: [f64; 3]) -> Result<GciOutcome, GciError> {
    check_spacings(&h, &["h1", "h2", "h3"])?;
    check_solutions(&phi, &["φ1", "φ2", "φ3"])?;
    let [phi1, phi2, phi3] = phi;
    let r21 = h[1] / h[0];
    let r32 = h[2] / h[1];
    let eps21 = phi2 - phi1;
    let eps32 = phi3 - phi2;
    if eps21 == 0.0 {
        return Err(GciError::FinestGridsAgree);
    }
    if eps32 == 0.0 {
        return Err(GciError::CoarsestGridsAgree);
    }
    nonzero(phi1, "φ1")?;
    nonzero(phi2, "φ2")?;

    let s = (eps32 / eps21).signum();
    let log_ratio = (eps32 / eps21).abs().ln();
    let ln_r21 = r21.ln();
    let q = |p: f64| ((r21.powf(p) - s) / (r32.powf(p) - s)).ln();

    let mut p = log_ratio.abs() / ln_r21;
    let mut iterations = 0;
    loop {
        if iterations == MAX_ORDER_ITERATIONS {
            return Err(GciError::OrderNotConverged {
                iterations,
                last_p: p,
            });
        }
        iterations += 1;
        let next = (log_ratio + q(p)).abs() / ln_r21;
        if !next.is_finite() {
            return Err(GciError::OrderNotConverged {
                iterations,
                last_p: next,
            });
        }
        let converged = (next - p).abs() <= ORDER_TOLERANCE * next;
        p = next;
        if converged {
            break;
        }
    }
    let r21p = r21.powf(p);
    let r32p = r32.powf(p);
    if r21p == 1.0 {
        return Err(GciError::ZeroOrder);
    }

    let phi_ext = (r21p * phi1 - phi2) / (r21p - 1.0);
    nonzero(phi_ext, "φext21")?;
    let ea21 = ((phi1 - phi2) / phi1).abs();
    let ea32 = ((phi2 - phi3) / phi2).abs();
    let gci21 = SAFETY_FACTOR_THREE_GRID * ea21 / (r21p - 1.0);
    let gci32 = SAFETY_FACTOR_THREE_GRID * ea32 / (r32p - 1.0);
    Ok(GciOutcome {
        r21,
        r32,
        p,
        p_iterations: iterations,
        oscillatory: s < 0.0,
        diverging: log_ratio + q(p) < 0.0,
        phi_ext,
        ea21,
        ea32,
        e_ext21: ((phi_ext - phi1) / phi_ext).abs(),
        gci21,
        gci32,
        asymptotic_ratio: gci32 / (r21p * gci21),
    })
}

/// Discretisation uncertainty from two grids and an assumed order `p`
/// (Roache 1998; Celik et al. 2008 recommend three grids, this is the
/// fallback when only two exist).
///
/// With `r = h2/h1`:
///
/// ```text
/// φext = (r^p φ1 − φ2)/(r^p − 1),  ea = |(φ1 − φ2)/φ1|,  GCI = 3 ea/(r^p − 1)
/// ```
///
/// Two equal solutions give a zero GCI: with the order assumed there is
/// nothing undefined about it, but it is worth a second look.
///
/// # Errors
///
/// Mesh sizes not finite, positive and `h1 < h2`; solutions not finite;
/// `p` not finite and positive; `φ1` or `φext` zero.
pub fn gci_two_grid(
    h1: f64,
    h2: f64,
    phi1: f64,
    phi2: f64,
    p: f64,
) -> Result<GciTwoGridOutcome, GciError> {
    check_spacings(&[h1, h2], &["h1", "h2"])?;
    check_solutions(&[phi1, phi2], &["φ1", "φ2"])?;
    if !(p.is_finite() && p > 0.0) {
        return Err(GciError::InvalidOrder { p });
    }
    nonzero(phi1, "φ1")?;
    let r = h2 / h1;
    let rp = r.powf(p);
    let phi_ext = (rp * phi1 - phi2) / (rp - 1.0);
    nonzero(phi_ext, "φext21")?;
    let ea = ((phi1 - phi2) / phi1).abs();
    Ok(GciTwoGridOutcome {
        r,
        p,
        safety_factor: SAFETY_FACTOR_TWO_GRID,
        phi_ext,
        ea,
        e_ext: ((phi_ext - phi1) / phi_ext).abs(),
        gci: SAFETY_FACTOR_TWO_GRID * ea / (rp - 1.0),
    })
}

/// Mesh sizes finite, positive and strictly increasing (finest first).
fn check_spacings(h: &[f64], names: &[&'static str]) -> Result<(), GciError> {
    for (&value, &name) in h.iter().zip(names) {
        if !(value.is_finite() && value > 0.0) {
            return Err(GciError::InvalidSpacing { name, value });
        }
    }
    for i in 1..h.len() {
        if h[i - 1] >= h[i] {
            return Err(GciError::NotIncreasing {
                finer: names[i - 1],
                finer_value: h[i - 1],
                coarser: names[i],
                coarser_value: h[i],
            });
        }
    }
    Ok(())
}

fn check_solutions(phi: &[f64], names: &[&'static str]) -> Result<(), GciError> {
    match phi.iter().zip(names).find(|(value, _)| !value.is_finite()) {
        Some((&value, &name)) => Err(GciError::NonFiniteSolution { name, value }),
        None => Ok(()),
    }
}

fn nonzero(value: f64, name: &'static str) -> Result<(), GciError> {
    if value == 0.0 {
        Err(GciError::ZeroReference { name })
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `|actual − printed| ≤ half a unit in the printed value's last digit`,
    /// i.e. `actual` rounds to what was printed.
    fn assert_rounds_to(actual: f64, printed: f64, last_digit: f64, what: &str) {
        assert!(
            (actual - printed).abs() <= 0.5 * last_digit,
            "{what}: {actual} does not round to {printed}"
        );
    }

    /// Worked example of Celik et al. (2008), Table 1, first column
    /// (φ = dimensionless reattachment length; 2-D, N = 18000, 8000, 4500
    /// cells, `h = (A/N)^(1/2)`, any fixed `A`).
    ///
    /// Source check: the paper's Table 1 itself could not be read. The
    /// stored copies searched (Scribd transcriptions of the paper, DOI
    /// 10.1115/1.2960953) yielded only its opening paragraphs. The values
    /// asserted are those of the task brief. The same inputs are the worked
    /// example of the third-party pyGCS package (GitHub
    /// tomrobin-teschner/pyGCS): its tests/test_GCI.py asserts
    /// `1.53 < p < 1.54`, `6.168 < φext < 6.169`, `0.0217 < GCI21 < 0.0218`,
    /// `0.0411 < GCI32 < 0.0412` and `1.015 < GCI32/(r21^p GCI21) < 1.016`,
    /// and its README prints "order = 1.53", "extrapolated value = 6.1685",
    /// "GCI_21 = 2.17%", "GCI_32 = 4.11%", "asymptotic GCI = 1.015"; all
    /// agree with the brief and with the values computed here. Whether the
    /// paper prints GCI32 and the asymptotic ratio, and to how many digits
    /// it prints p and GCI21, is unconfirmed.
    ///
    /// Tolerance: each value is asserted to half a unit of its last printed
    /// digit, the most a correctly rounded table entry can differ from the
    /// exact result. (GCI21 = 0.0217499 lies 1.3e-7 inside the 2.17 %
    /// rounding boundary, so it also rounds to the 2.2 % a two-digit table
    /// would print.)
    #[test]
    fn celik_2008_table_1_reattachment_length() {
        let h = [18000.0, 8000.0, 4500.0].map(|n: f64| (1.0 / n).sqrt());
        let out = gci_three_grid(h, [6.063, 5.972, 5.863]).unwrap();
        assert_rounds_to(out.r21, 1.5, 1e-12, "r21");
        assert_rounds_to(out.r32, 1.333, 1e-3, "r32");
        assert_rounds_to(out.p, 1.534, 1e-3, "p");
        assert_rounds_to(out.p, 1.53, 1e-2, "p as pyGCS prints it");
        assert_rounds_to(out.phi_ext, 6.1685, 1e-4, "φext21");
        assert_rounds_to(out.ea21, 0.015, 1e-3, "ea21");
        assert_rounds_to(out.e_ext21, 0.017, 1e-3, "e_ext21");
        assert_rounds_to(out.gci21, 0.0217, 1e-4, "GCI21");
        assert_rounds_to(out.gci32, 0.0411, 1e-4, "GCI32");
        assert_rounds_to(out.asymptotic_ratio, 1.015, 1e-3, "asymptotic ratio");
        assert!(!out.oscillatory && !out.diverging);
        assert!(out.p_iterations > 1 && out.p_iterations < 100);
    }

    #[test]
    fn synthetic_power_law_recovers_order_and_limit_for_unequal_ratios() {
        let (phi0, p) = (1.0, 2.0);
        for h in [[0.5, 0.8, 1.2], [0.1, 0.2, 0.25], [0.1, 0.13, 0.2]] {
            for c in [1.0, -0.5] {
                let phi = h.map(|hi: f64| phi0 + c * hi.powf(p));
                let out = gci_three_grid(h, phi).unwrap();
                assert!(out.r21 != out.r32);
                assert!((out.p - p).abs() < 1e-10, "{h:?}, C = {c}: p = {}", out.p);
                assert!((out.phi_ext - phi0).abs() < 1e-10, "{h:?}: {}", out.phi_ext);
                assert!(!out.oscillatory && !out.diverging);
                // e_ext21 is the true relative error of the finest grid.
                let true_error = ((phi[0] - phi0) / phi0).abs();
                assert!((out.e_ext21 - true_error).abs() < 1e-10);
                // The identity documented on `asymptotic_ratio`.
                assert!((out.asymptotic_ratio - phi[0] / phi[1]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn oscillatory_convergence_is_flagged() {
        // ε21 = −0.1, ε32 = +0.3: the solution overshoots and comes back.
        let out = gci_three_grid([1.0, 2.0, 4.0], [1.0, 0.9, 1.2]).unwrap();
        assert!(out.oscillatory);
        assert!(!out.diverging);
        // Equal ratios and s = −1 give q = 0, so p = ln 3 / ln 2 at once.
        assert!((out.p - 3f64.ln() / 2f64.ln()).abs() < 1e-14);
        assert_eq!(out.p_iterations, 1);
    }

    #[test]
    fn monotone_divergence_is_flagged() {
        // |ε21| = 0.1 > |ε32| = 0.05 at r = 2: the error grows with refinement,
        // yet the order equation alone returns p = 1.
        let out = gci_three_grid([1.0, 2.0, 4.0], [1.0, 1.1, 1.15]).unwrap();
        assert!(out.diverging);
        assert!(!out.oscillatory);
        assert!((out.p - 1.0).abs() < 1e-12);
    }

    #[test]
    fn grids_must_come_finest_first() {
        assert_eq!(
            gci_three_grid([0.2, 0.1, 0.4], [1.0, 1.1, 1.2]),
            Err(GciError::NotIncreasing {
                finer: "h1",
                finer_value: 0.2,
                coarser: "h2",
                coarser_value: 0.1
            })
        );
        assert_eq!(
            gci_three_grid([0.1, 0.2, 0.2], [1.0, 1.1, 1.2]),
            Err(GciError::NotIncreasing {
                finer: "h2",
                finer_value: 0.2,
                coarser: "h3",
                coarser_value: 0.2
            })
        );
        let message = gci_three_grid([0.4, 0.2, 0.1], [1.0, 1.1, 1.2])
            .unwrap_err()
            .to_string();
        assert!(message.contains("h1 = 0.4 is not < h2 = 0.2"), "{message}");
        assert_eq!(
            gci_two_grid(0.2, 0.1, 1.0, 1.1, 2.0),
            Err(GciError::NotIncreasing {
                finer: "h1",
                finer_value: 0.2,
                coarser: "h2",
                coarser_value: 0.1
            })
        );
    }

    #[test]
    fn degenerate_inputs_are_rejected() {
        assert_eq!(
            gci_three_grid([0.0, 0.2, 0.4], [1.0, 1.1, 1.2]),
            Err(GciError::InvalidSpacing {
                name: "h1",
                value: 0.0
            })
        );
        assert!(matches!(
            gci_three_grid([0.1, 0.2, f64::NAN], [1.0, 1.1, 1.2]),
            Err(GciError::InvalidSpacing { name: "h3", .. })
        ));
        assert_eq!(
            gci_three_grid([0.1, 0.2, 0.4], [1.0, f64::INFINITY, 1.2]),
            Err(GciError::NonFiniteSolution {
                name: "φ2",
                value: f64::INFINITY
            })
        );
        let agree = gci_three_grid([0.1, 0.2, 0.4], [1.0, 1.0, 1.2]);
        assert_eq!(agree, Err(GciError::FinestGridsAgree));
        assert_eq!(
            agree.unwrap_err().to_string(),
            "ε21 = 0: the two finest grids agree exactly; the order is undefined"
        );
        assert_eq!(
            gci_three_grid([0.1, 0.2, 0.4], [1.0, 1.1, 1.1]),
            Err(GciError::CoarsestGridsAgree)
        );
        assert_eq!(
            gci_three_grid([0.1, 0.2, 0.4], [0.0, 0.1, 0.3]),
            Err(GciError::ZeroReference { name: "φ1" })
        );
        // Equal ratios, s = −1, |ε32| = |ε21|: q ≡ 0 and p = 0.
        assert_eq!(
            gci_three_grid([0.1, 0.2, 0.4], [1.0, 1.5, 1.0]),
            Err(GciError::ZeroOrder)
        );
        // Equal ratios, s = +1, ε32 = ε21: the first step needs q(0) = ln(0/0).
        assert!(matches!(
            gci_three_grid([0.1, 0.2, 0.4], [1.0, 1.5, 2.0]),
            Err(GciError::OrderNotConverged { iterations: 1, .. })
        ));
    }

    /// The documented limitation of the fixed point of the order equation: a coarse
    /// ratio much larger than the fine one makes the map expand, and the
    /// error is reported instead of a wrong order.
    #[test]
    fn fixed_point_failure_is_reported_not_hidden() {
        for h in [[1.0, 1.2, 2.0], [1.0, 1.1, 2.2]] {
            let phi = h.map(|hi: f64| 1.0 + hi * hi);
            assert!(
                matches!(
                    gci_three_grid(h, phi),
                    Err(GciError::OrderNotConverged { .. })
                ),
                "{h:?}"
            );
        }
    }

    #[test]
    fn two_grid_gci_with_assumed_order() {
        // φ = 2 + h², second order assumed and true: exact extrapolation.
        let (h1, h2) = (0.1, 0.2);
        let (phi1, phi2) = (2.0 + h1 * h1, 2.0 + h2 * h2);
        let out = gci_two_grid(h1, h2, phi1, phi2, 2.0).unwrap();
        assert!((out.r - 2.0).abs() < 1e-15);
        assert!((out.phi_ext - 2.0).abs() < 1e-14);
        let ea = (phi2 - phi1) / phi1;
        assert!((out.ea - ea).abs() < 1e-15);
        assert!((out.gci - 3.0 * ea / 3.0).abs() < 1e-15);
        assert!((out.e_ext - (phi1 - 2.0) / 2.0).abs() < 1e-14);
        assert_eq!(out.safety_factor, SAFETY_FACTOR_TWO_GRID);

        assert_eq!(
            gci_two_grid(h1, h2, phi1, phi2, 0.0),
            Err(GciError::InvalidOrder { p: 0.0 })
        );
        assert_eq!(
            gci_two_grid(h1, h2, 0.0, phi2, 2.0),
            Err(GciError::ZeroReference { name: "φ1" })
        );
        let same = gci_two_grid(h1, h2, phi1, phi1, 2.0).unwrap();
        assert_eq!(same.gci, 0.0);
    }

    #[test]
    fn outcomes_serialize() {
        let out = gci_three_grid([0.5, 0.8, 1.2], [1.25, 1.64, 2.44]).unwrap();
        let json = serde_json::to_string(&out).unwrap();
        assert!(json.contains("\"gci21\""), "{json}");
    }

    proptest! {
        #[test]
        fn random_power_laws_are_recovered(
            phi0 in 0.5f64..10.0,
            c in -2.0f64..2.0,
            p in 0.5f64..4.0,
            h1 in 0.05f64..1.0,
            r21 in 1.2f64..2.0,
            // r32 ≤ r21^1.5 keeps the order equation's fixed point contracting.
            exponent in 0.5f64..1.5,
        ) {
            prop_assume!(c.abs() > 0.05);
            let h = [h1, h1 * r21, h1 * r21 * r21.powf(exponent)];
            let phi = h.map(|hi| phi0 + c * hi.powf(p));
            let out = gci_three_grid(h, phi).unwrap();
            prop_assert!((out.p - p).abs() < 1e-7 * p, "p = {} vs {}", out.p, p);
            prop_assert!((out.phi_ext - phi0).abs() < 1e-8 * phi0);
            prop_assert!(!out.oscillatory && !out.diverging);
        }
    }
}
