//! Verdicts: a measured quantity against the reference a case names, with
//! the tolerance and reason the case gives.

use crate::case::{Case, CaseError, ExpectSpec, ReferenceSpec};
use crate::results::{Quantity, Reference, Tolerance, Verdict};
use std::collections::BTreeMap;

/// What a case kind measured: value, unit, and the exact value where the
/// kind knows one (for `reference = "exact"`).
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    pub value: f64,
    pub unit: String,
    pub exact: Option<(f64, String)>,
    /// What a numeric reference for this quantity is: `theory` (an a-priori
    /// rate), `analytic` (an exact value), `criterion` (an acceptance
    /// threshold of the context of use).
    pub reference_kind: &'static str,
}

impl Case {
    /// Judges the case's expectations against what its kind measured; an
    /// expectation of an unknown quantity is an error at its place in the file.
    pub fn judge(&self, measured: &BTreeMap<String, Measured>) -> Result<Vec<Quantity>, CaseError> {
        let expects: Vec<ExpectSpec> = self
            .file
            .expect
            .iter()
            .map(|e| e.get_ref().clone())
            .collect();
        judge(&expects, measured)
            .map_err(|(i, msg)| self.error_at(self.file.expect[i].span(), format!("expect: {msg}")))
    }
}

/// Judges each expectation against the measurements. An expectation naming
/// a quantity the kind does not measure is an error listing what it does.
pub fn judge(
    expects: &[ExpectSpec],
    measured: &BTreeMap<String, Measured>,
) -> Result<Vec<Quantity>, (usize, String)> {
    expects
        .iter()
        .enumerate()
        .map(|(i, e)| {
            let m = measured.get(&e.quantity).ok_or_else(|| {
                let known: Vec<&str> = measured.keys().map(String::as_str).collect();
                (
                    i,
                    format!(
                        "unknown quantity {:?}; this case measures: {}",
                        e.quantity,
                        known.join(", ")
                    ),
                )
            })?;
            let reference = match &e.reference {
                ReferenceSpec::Value(v) => Reference {
                    value: *v,
                    kind: m.reference_kind.into(),
                    source: e.source.clone(),
                },
                ReferenceSpec::Named(_) => {
                    let (value, how) = m.exact.clone().ok_or_else(|| {
                        (
                            i,
                            format!(
                                "{:?} has no exact value in this case; give a number as reference",
                                e.quantity
                            ),
                        )
                    })?;
                    Reference {
                        value,
                        kind: m.reference_kind.into(),
                        source: format!("{}; {how}", e.source),
                    }
                }
            };
            let tolerance = Tolerance {
                abs: e.abs_tolerance,
                rel: e.rel_tolerance,
            };
            let verdict = if tolerance.admits(m.value, reference.value) {
                Verdict::Pass
            } else {
                Verdict::Fail
            };
            Ok(Quantity {
                name: e.quantity.clone(),
                value: m.value,
                unit: m.unit.clone(),
                reference,
                tolerance,
                why: e.why.clone(),
                verdict,
                known_failure: e.known_failure.clone(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn expect(q: &str, r: ReferenceSpec, abs: f64) -> ExpectSpec {
        ExpectSpec {
            quantity: q.into(),
            reference: r,
            source: "s".into(),
            abs_tolerance: abs,
            rel_tolerance: 0.0,
            why: "w".into(),
            known_failure: None,
        }
    }

    #[test]
    fn verdicts_follow_the_tolerance() {
        let mut m = BTreeMap::new();
        m.insert(
            "order.L2".to_string(),
            Measured {
                value: 1.95,
                unit: "1".into(),
                exact: None,
                reference_kind: "theory",
            },
        );
        m.insert(
            "e".to_string(),
            Measured {
                value: 1.0,
                unit: "J".into(),
                exact: Some((1.001, "quadrature".into())),
                reference_kind: "theory",
            },
        );
        let q = judge(&[expect("order.L2", ReferenceSpec::Value(2.0), 0.1)], &m).unwrap();
        assert_eq!(q[0].verdict, Verdict::Pass);
        assert_eq!(q[0].reference.kind, "theory");
        let q = judge(&[expect("order.L2", ReferenceSpec::Value(2.0), 0.01)], &m).unwrap();
        assert_eq!(q[0].verdict, Verdict::Fail);
        let q = judge(
            &[expect("e", ReferenceSpec::Named("exact".into()), 1e-4)],
            &m,
        )
        .unwrap();
        assert_eq!((q[0].reference.value, q[0].verdict), (1.001, Verdict::Fail));
        let err = judge(&[expect("order.L3", ReferenceSpec::Value(2.0), 0.1)], &m).unwrap_err();
        assert!(err.1.contains("order.L2"), "{}", err.1);
        // NaN never passes.
        m.insert(
            "n".into(),
            Measured {
                value: f64::NAN,
                unit: "1".into(),
                exact: None,
                reference_kind: "theory",
            },
        );
        assert_eq!(
            judge(&[expect("n", ReferenceSpec::Value(0.0), 1e9)], &m).unwrap()[0].verdict,
            Verdict::Fail
        );
    }
}
