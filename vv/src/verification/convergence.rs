//! Observed order of convergence from a refinement study.
//!
//! A discretisation error that behaves as `e = C h^p` is a straight line of
//! slope `p` in `(ln h, ln e)`. The observed `p` is compared with the
//! element's formal order (code verification in the sense of P. J. Roache,
//! "Verification and Validation in Computational Science and Engineering",
//! Hermosa, 1998, and W. L. Oberkampf and C. J. Roy, "Verification and
//! Validation in Scientific Computing", CUP, 2010, on the order-of-accuracy
//! test). Two estimators are provided: the least-squares
//! slope through all levels, which averages out scatter, and the orders of
//! consecutive pairs, which show whether the asymptotic range was reached.

use thiserror::Error;

/// Why an observed order could not be computed from the data given.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ConvergenceError {
    /// `h` and `e` must pair up one to one.
    #[error("{h_len} mesh sizes but {e_len} errors: the two must pair up")]
    LengthMismatch {
        /// Number of mesh sizes given.
        h_len: usize,
        /// Number of errors given.
        e_len: usize,
    },
    /// An order needs at least two refinement levels.
    #[error("{levels} refinement level(s): an order needs at least 2")]
    TooFewLevels {
        /// Number of levels given.
        levels: usize,
    },
    /// Logarithms need finite, strictly positive values.
    #[error("{name}[{index}] = {value}: mesh sizes and errors must be finite and > 0")]
    InvalidValue {
        /// `"h"` or `"e"`.
        name: &'static str,
        /// Position in the slice.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// With every `ln h` equal the least-squares slope is undefined.
    #[error("all mesh sizes are equal (h = {value}): the slope is undefined")]
    AllSpacingsEqual {
        /// The common mesh size.
        value: f64,
    },
    /// A pairwise order needs two different mesh sizes.
    #[error("h[{index}] = h[{next}] = {value}: the pairwise order is undefined")]
    RepeatedSpacing {
        /// First index of the pair.
        index: usize,
        /// Second index of the pair.
        next: usize,
        /// The repeated mesh size.
        value: f64,
    },
}

/// Observed order `p` as the slope of the least-squares line through the
/// points `(ln h_i, ln e_i)`:
///
/// ```text
/// p = Σ (x_i − x̄)(y_i − ȳ) / Σ (x_i − x̄)²,   x_i = ln h_i,  y_i = ln e_i
/// ```
///
/// Fitting all levels damps the effect of one noisy level, which a pairwise
/// order passes on undamped. `h` and `e` pair up by index; their order does
/// not matter.
///
/// # Errors
///
/// Fewer than 2 levels, slices of different lengths, a value that is not
/// finite and positive, or all mesh sizes equal.
pub fn least_squares_order(h: &[f64], e: &[f64]) -> Result<f64, ConvergenceError> {
    let (x, y) = log_log(h, e)?;
    let n = x.len() as f64;
    let x_mean = x.iter().sum::<f64>() / n;
    let y_mean = y.iter().sum::<f64>() / n;
    let sxx: f64 = x.iter().map(|xi| (xi - x_mean).powi(2)).sum();
    if sxx == 0.0 {
        return Err(ConvergenceError::AllSpacingsEqual { value: h[0] });
    }
    let sxy: f64 = x
        .iter()
        .zip(&y)
        .map(|(xi, yi)| (xi - x_mean) * (yi - y_mean))
        .sum();
    Ok(sxy / sxx)
}

/// Observed orders of consecutive levels,
///
/// ```text
/// p_i = ln(e_i / e_{i+1}) / ln(h_i / h_{i+1}),   i = 0 … n−2
/// ```
///
/// The sequence settling on one value is the sign that the study is in the
/// asymptotic range; a drifting sequence says the coarse levels are not.
///
/// # Errors
///
/// Fewer than 2 levels, slices of different lengths, a value that is not
/// finite and positive, or two consecutive mesh sizes equal.
pub fn pairwise_orders(h: &[f64], e: &[f64]) -> Result<Vec<f64>, ConvergenceError> {
    let (x, y) = log_log(h, e)?;
    (0..x.len() - 1)
        .map(|i| {
            let dx = x[i] - x[i + 1];
            if dx == 0.0 {
                Err(ConvergenceError::RepeatedSpacing {
                    index: i,
                    next: i + 1,
                    value: h[i],
                })
            } else {
                Ok((y[i] - y[i + 1]) / dx)
            }
        })
        .collect()
}

/// The results' record of the observed order of the relative errors `e`
/// against step or mesh size `h`, with the a-priori `expected` order.
pub fn order_fit(
    name: &str,
    expected: f64,
    h: &[f64],
    e: &[f64],
) -> Result<crate::results::OrderFit, String> {
    Ok(crate::results::OrderFit {
        norm: name.into(),
        unit: "1".into(),
        expected,
        least_squares: least_squares_order(h, e).map_err(|e| e.to_string())?,
        pairwise: pairwise_orders(h, e).map_err(|e| e.to_string())?,
    })
}

/// Checks the inputs and returns `(ln h, ln e)`.
fn log_log(h: &[f64], e: &[f64]) -> Result<(Vec<f64>, Vec<f64>), ConvergenceError> {
    if h.len() != e.len() {
        return Err(ConvergenceError::LengthMismatch {
            h_len: h.len(),
            e_len: e.len(),
        });
    }
    if h.len() < 2 {
        return Err(ConvergenceError::TooFewLevels { levels: h.len() });
    }
    let logs = |name: &'static str, values: &[f64]| {
        values
            .iter()
            .enumerate()
            .map(|(index, &value)| {
                if value.is_finite() && value > 0.0 {
                    Ok(value.ln())
                } else {
                    Err(ConvergenceError::InvalidValue { name, index, value })
                }
            })
            .collect::<Result<Vec<f64>, _>>()
    };
    Ok((logs("h", h)?, logs("e", e)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn exact_power_law_gives_its_exponent() {
        let h = [0.2, 0.1, 0.05, 0.025, 0.0125];
        for p in [1.0, 2.0, 2.5, 4.0] {
            let e: Vec<f64> = h.iter().map(|hi: &f64| 3.7 * hi.powf(p)).collect();
            let lsq = least_squares_order(&h, &e).unwrap();
            assert!((lsq - p).abs() < 1e-12, "LSQ {lsq} for p = {p}");
            for pair in pairwise_orders(&h, &e).unwrap() {
                assert!((pair - p).abs() < 1e-12, "pairwise {pair} for p = {p}");
            }
        }
    }

    #[test]
    fn pairwise_orders_follow_each_pair() {
        // e = h on the first pair, e ∝ h² on the second: orders 1 then 2.
        let h = [1.0, 0.5, 0.25];
        let e = [1.0, 0.5, 0.125];
        let orders = pairwise_orders(&h, &e).unwrap();
        assert_eq!(orders.len(), 2);
        assert!((orders[0] - 1.0).abs() < 1e-14);
        assert!((orders[1] - 2.0).abs() < 1e-14);
    }

    #[test]
    fn noise_on_one_level_moves_the_fit_less_than_the_pairs() {
        let h = [1.0, 0.5, 0.25, 0.125, 0.0625];
        let clean: Vec<f64> = h.iter().map(|hi: &f64| hi * hi).collect();
        for noisy in 0..h.len() {
            let mut e = clean.clone();
            e[noisy] *= 1.1;
            let lsq_shift = (least_squares_order(&h, &e).unwrap() - 2.0).abs();
            let pair_shift = pairwise_orders(&h, &e)
                .unwrap()
                .iter()
                .map(|p| (p - 2.0).abs())
                .fold(0.0, f64::max);
            // A 10 % error on one level shifts a pair by ln 1.1 / ln 2 ≈ 0.14.
            assert!((pair_shift - 1.1f64.ln() / 2f64.ln()).abs() < 1e-12);
            assert!(
                lsq_shift < pair_shift / 2.0,
                "level {noisy}: LSQ moved {lsq_shift}, pairs {pair_shift}"
            );
        }
    }

    #[test]
    fn bad_inputs_are_rejected() {
        assert_eq!(
            least_squares_order(&[0.1], &[0.01]),
            Err(ConvergenceError::TooFewLevels { levels: 1 })
        );
        assert_eq!(
            pairwise_orders(&[], &[]),
            Err(ConvergenceError::TooFewLevels { levels: 0 })
        );
        assert_eq!(
            least_squares_order(&[0.1, 0.05], &[0.01]),
            Err(ConvergenceError::LengthMismatch { h_len: 2, e_len: 1 })
        );
        assert_eq!(
            least_squares_order(&[0.1, 0.0], &[0.01, 0.001]),
            Err(ConvergenceError::InvalidValue {
                name: "h",
                index: 1,
                value: 0.0
            })
        );
        assert_eq!(
            pairwise_orders(&[0.1, 0.05], &[-0.01, 0.001]),
            Err(ConvergenceError::InvalidValue {
                name: "e",
                index: 0,
                value: -0.01
            })
        );
        assert!(matches!(
            least_squares_order(&[0.1, 0.05], &[f64::NAN, 0.001]),
            Err(ConvergenceError::InvalidValue { name: "e", .. })
        ));
        assert_eq!(
            least_squares_order(&[0.1, 0.05], &[0.01, f64::INFINITY]),
            Err(ConvergenceError::InvalidValue {
                name: "e",
                index: 1,
                value: f64::INFINITY
            })
        );
        assert_eq!(
            least_squares_order(&[0.1, 0.1, 0.1], &[0.01, 0.02, 0.03]),
            Err(ConvergenceError::AllSpacingsEqual { value: 0.1 })
        );
        assert_eq!(
            pairwise_orders(&[0.2, 0.1, 0.1], &[0.04, 0.01, 0.02]),
            Err(ConvergenceError::RepeatedSpacing {
                index: 1,
                next: 2,
                value: 0.1
            })
        );
        // One repeated pair is fine for the fit as long as the h differ overall.
        assert!(least_squares_order(&[0.2, 0.1, 0.1], &[0.04, 0.01, 0.01]).is_ok());
    }

    proptest! {
        #[test]
        fn power_law_recovered_for_random_studies(
            c in 1e-3f64..1e3,
            p in 0.5f64..4.0,
            h0 in 1e-2f64..1.0,
            ratios in proptest::collection::vec(1.1f64..3.0, 1..7),
        ) {
            let mut h = vec![h0];
            for r in &ratios {
                let last = h[h.len() - 1];
                h.push(last / r);
            }
            let e: Vec<f64> = h.iter().map(|hi| c * hi.powf(p)).collect();
            let lsq = least_squares_order(&h, &e).unwrap();
            prop_assert!((lsq - p).abs() < 1e-10, "LSQ {} vs {}", lsq, p);
            for pair in pairwise_orders(&h, &e).unwrap() {
                prop_assert!((pair - p).abs() < 1e-10, "pairwise {} vs {}", pair, p);
            }
        }
    }
}
