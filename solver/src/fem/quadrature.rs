//! Quadrature rules on the reference triangle and tetrahedron.
//!
//! The rules integrate load vectors, surface tractions and, above all, the
//! L2/H1 error norms of a convergence study. An error norm has to be computed
//! with a rule exact well beyond the element's own degree, or the quadrature
//! error ends up in the observed order of convergence; hence rules of any
//! degree up to [`MAX_DEGREE`].
//!
//! Points are given in barycentric coordinates `λ = [λ0, λ1, …]` (`λi` is the
//! weight of vertex `i`, `Σ λi = 1`), so one rule serves every element: the
//! physical point is `x = Σ λi Xi`. Weights are normalised to sum to 1, so
//!
//! ```text
//! ∫_T f dx ≈ |T| Σ_q w_q f(x(λ_q))
//! ```
//!
//! with `|T|` the element's area or volume.
//!
//! Sources:
//! - degree 4 and 5, positive weights: on the tetrahedron the 15-point rule
//!   6 of P. Keast, "Moderate-degree tetrahedral quadrature formulas",
//!   Comput. Methods Appl. Mech. Engrg. 55:339–348, 1986; on the triangle the
//!   7-point rule of J. Radon, Monatsh. Math. 52:286–300, 1948 (Dunavant's
//!   degree-5 rule). These are also FFCx's default rules of degree 5, so a
//!   load integrated here and in FEniCSx at that degree is the same sum.
//! - degree ≤ 1, 3 and 6 ..= [`MAX_DEGREE`]: A. Grundmann and H. M. Möller,
//!   "Invariant integration formulas for the n-simplex by combinatorial
//!   methods", SIAM J. Numer. Anal. 15(2):282–290, 1978 (Theorem 4). The
//!   family of index `s` is exact for degree `2s + 1`, has all points strictly
//!   inside the simplex, and for `s ≥ 1` has weights of both signs.
//! - degree 2, positive weights: on the tetrahedron the 4-point rule of
//!   P. C. Hammer, O. J. Marlowe and A. H. Stroud, Math. Tables Aids Comput.
//!   10:130–137, 1956 (rule 2 in P. Keast, "Moderate-degree tetrahedral
//!   quadrature formulas", Comput. Methods Appl. Mech. Engrg. 55:339–348,
//!   1986); on the triangle the 3-point interior rule of G. Strang and
//!   G. Fix, "An Analysis of the Finite Element Method", 1973 (the degree-2
//!   rule of D. A. Dunavant, Int. J. Numer. Meth. Engng 21:1129–1148, 1985).
//!
//! Nothing is cached: callers build a rule once and reuse it.

/// Highest polynomial degree for which [`tetrahedron`] and [`triangle`] build
/// a rule.
///
/// Grundmann–Möller rules exist for every odd degree, but their weights
/// alternate in sign and grow in magnitude (`Σ|w| ≈ 116` on the tetrahedron
/// at degree 13), so rounding error grows with the degree. Up to degree 13
/// every monomial integral is reproduced to a relative 1e-13 in `f64` (tested
/// below); beyond that the rules degrade (≈ 1.5e-13 at degree 15, ≈ 4e-13 at
/// 17) and are not offered.
pub const MAX_DEGREE: usize = 13;

/// A quadrature rule on a simplex with `N` vertices (`N = 3`: triangle,
/// `N = 4`: tetrahedron).
///
/// `points[q]` holds the barycentric coordinates of point `q` and
/// `weights[q]` its weight; the weights sum to 1, so the caller multiplies by
/// the element's area or volume. `degree` is the highest total degree `d`
/// such that every polynomial of degree `≤ d` is integrated exactly (in exact
/// arithmetic); it can exceed the degree asked for, since Grundmann–Möller
/// rules come in odd degrees only.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule<const N: usize> {
    /// Barycentric coordinates of the points, one `[λ0, …, λ(N-1)]` each.
    pub points: Vec<[f64; N]>,
    /// Weights, summing to 1 (multiply by the element's measure).
    pub weights: Vec<f64>,
    /// Polynomial degree of exactness.
    pub degree: usize,
}

/// A rule on the tetrahedron: barycentric coordinates of length 4.
pub type TetRule = Rule<4>;

/// A rule on the triangle: barycentric coordinates of length 3.
pub type TriRule = Rule<3>;

impl<const N: usize> Rule<N> {
    /// `Σ_q w_q f(λ_q)`: the mean of `f` over the element as the rule sees it.
    ///
    /// Multiply by the element's area or volume to get `∫_T f`. `f` receives
    /// barycentric coordinates; map them to physical points as `x = Σ λi Xi`.
    pub fn integrate<F: FnMut(&[f64; N]) -> f64>(&self, mut f: F) -> f64 {
        self.points
            .iter()
            .zip(&self.weights)
            .map(|(point, weight)| weight * f(point))
            .sum()
    }
}

/// A rule on the tetrahedron exact for all polynomials of total degree
/// `≤ degree` (the returned `degree` may be higher).
///
/// Degree 0 and 1: the centroid (1 point). Degree 2: the positive 4-point
/// rule of Hammer, Marlowe & Stroud (1956), Keast (1986) rule 2, with points
/// the permutations of `(a, b, b, b)`, `a = (5 + 3√5)/20`, `b = (5 − √5)/20`,
/// weights 1/4. Degree 4 and 5: Keast's (1986) rule 6, 15 points with
/// positive weights (Grundmann–Möller's has 15 too, with mixed signs): the
/// centroid, the face centroids' orbit `(0, ⅓, ⅓, ⅓)`, the orbit of
/// `(8/11, 1/11, 1/11, 1/11)` and the six permutations of `(a, a, b, b)`,
/// `a + b = ½`. Degree 3 and 6 ..= 13: the Grundmann–Möller (1978) rule of
/// index `s = ⌊degree/2⌋`, exact to degree `2s + 1`, with 5, 15, 35, 70,
/// 126, 210 points for `s = 1..=6` and weights of both signs, which is fine
/// for error norms and load vectors but not for lumped mass matrices.
///
/// # Panics
///
/// If `degree > MAX_DEGREE`: a silently inaccurate rule would pollute the
/// convergence orders this module exists to measure.
pub fn tetrahedron(degree: usize) -> TetRule {
    check_degree(degree);
    match degree {
        2 => {
            let a = (5.0 + 3.0 * 5f64.sqrt()) / 20.0;
            let b = (5.0 - 5f64.sqrt()) / 20.0;
            Rule {
                points: vec![[a, b, b, b], [b, a, b, b], [b, b, a, b], [b, b, b, a]],
                weights: vec![0.25; 4],
                degree: 2,
            }
        }
        4 | 5 => keast_15(),
        _ => grundmann_moller(degree / 2),
    }
}

/// Keast (1986) rule 6: 15 points, degree 5. Weights as printed (for the
/// reference tetrahedron of volume 1/6), scaled to sum to 1.
fn keast_15() -> TetRule {
    let (c, f, v, e) = (
        0.030283678097089182,
        0.006026785714285717,
        0.011645249086028967,
        0.010949141561386449,
    );
    let (third, p, q) = (1.0 / 3.0, 8.0 / 11.0, 1.0 / 11.0);
    let (a, b) = (0.0665501535736643, 0.4334498464263357);
    let mut points = vec![[0.25; 4]];
    let mut weights = vec![6.0 * c];
    for k in 0..4 {
        let mut face = [third; 4];
        face[k] = 0.0;
        let mut vertex = [q; 4];
        vertex[k] = p;
        points.extend([face, vertex]);
        weights.extend([6.0 * f, 6.0 * v]);
    }
    for (i, j) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
        let mut edge = [b; 4];
        edge[i] = a;
        edge[j] = a;
        points.push(edge);
        weights.push(6.0 * e);
    }
    Rule {
        points,
        weights,
        degree: 5,
    }
}

/// A rule on the triangle exact for all polynomials of total degree
/// `≤ degree` (the returned `degree` may be higher).
///
/// Degree 0 and 1: the centroid (1 point). Degree 2: the positive 3-point
/// interior rule of Strang & Fix (1973) / Dunavant (1985), points the
/// permutations of `(2/3, 1/6, 1/6)`, weights 1/3. Degree 4 and 5: Radon's
/// (1948) 7-point rule, the centroid (weight 9/40) and the permutations of
/// `(1 − 2a, a, a)`, `a = (6 ∓ √15)/21`, weights `(155 ∓ √15)/1200`.
/// Degree 3 and 6 ..= 13: the Grundmann–Möller (1978) rule of index
/// `s = ⌊degree/2⌋`, exact to degree `2s + 1` (4, 10, 20, 35, 56, 84 points
/// for `s = 1..=6`), weights of both signs.
///
/// # Panics
///
/// If `degree > MAX_DEGREE`, for the reason given at [`tetrahedron`].
pub fn triangle(degree: usize) -> TriRule {
    check_degree(degree);
    match degree {
        2 => {
            let a = 2.0 / 3.0;
            let b = 1.0 / 6.0;
            Rule {
                points: vec![[a, b, b], [b, a, b], [b, b, a]],
                weights: vec![1.0 / 3.0; 3],
                degree: 2,
            }
        }
        4 | 5 => {
            let root = 15f64.sqrt();
            let mut points = vec![[1.0 / 3.0; 3]];
            let mut weights = vec![9.0 / 40.0];
            for (a, w) in [
                ((6.0 - root) / 21.0, (155.0 - root) / 1200.0),
                ((6.0 + root) / 21.0, (155.0 + root) / 1200.0),
            ] {
                for k in 0..3 {
                    let mut point = [a; 3];
                    point[k] = 1.0 - 2.0 * a;
                    points.push(point);
                    weights.push(w);
                }
            }
            Rule {
                points,
                weights,
                degree: 5,
            }
        }
        _ => grundmann_moller(degree / 2),
    }
}

fn check_degree(degree: usize) {
    assert!(
        degree <= MAX_DEGREE,
        "quadrature of degree {degree} requested; rules are provided up to degree {MAX_DEGREE}"
    );
}

/// The Grundmann–Möller rule of index `s` on the simplex with `N` vertices
/// (dimension `n = N − 1`), degree `d = 2s + 1` (Grundmann & Möller 1978,
/// Theorem 4), with weights rescaled from the unit simplex (volume `1/n!`)
/// to sum to 1:
///
/// ```text
/// Σ_{i=0}^{s} w_i Σ_{|β| = s−i} f((2β0 + 1)/(d+n−2i), …, (2βn + 1)/(d+n−2i)),
/// w_i = (−1)^i 2^(−2s) (d+n−2i)^d n! / (i! (d+n−i)!)
/// ```
///
/// where `β` runs over the `N`-tuples of non-negative integers summing to
/// `s − i`; the arguments are barycentric coordinates.
fn grundmann_moller<const N: usize>(s: usize) -> Rule<N> {
    let n = N - 1;
    let d = 2 * s + 1;
    let mut points = Vec::new();
    let mut weights = Vec::new();
    for i in 0..=s {
        let denominator = (d + n - 2 * i) as f64;
        let magnitude = pow(denominator, d) * factorial(n)
            / (pow(4.0, s) * factorial(i) * factorial(d + n - i));
        let weight = if i % 2 == 0 { magnitude } else { -magnitude };
        for beta in compositions::<N>(s - i) {
            points.push(beta.map(|b| (2 * b + 1) as f64 / denominator));
            weights.push(weight);
        }
    }
    Rule {
        points,
        weights,
        degree: d,
    }
}

/// `x^k` by repeated multiplication (exact for the small integers used here).
fn pow(x: f64, k: usize) -> f64 {
    (0..k).fold(1.0, |acc, _| acc * x)
}

/// `k!` as a float (exact for `k ≤ 18`, far beyond what the rules need).
fn factorial(k: usize) -> f64 {
    (1..=k).fold(1.0, |acc, j| acc * j as f64)
}

/// Every `N`-tuple of non-negative integers summing to `total`.
fn compositions<const N: usize>(total: usize) -> Vec<[usize; N]> {
    fn fill<const N: usize>(
        out: &mut Vec<[usize; N]>,
        current: &mut [usize; N],
        slot: usize,
        remaining: usize,
    ) {
        if slot + 1 == N {
            current[slot] = remaining;
            out.push(*current);
            return;
        }
        for k in (0..=remaining).rev() {
            current[slot] = k;
            fill(out, current, slot + 1, remaining - k);
        }
    }
    let mut out = Vec::new();
    fill(&mut out, &mut [0; N], 0, total);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `k!` exactly, as an integer (k ≤ 20).
    fn factorial_u64(k: u32) -> u64 {
        (1..=u64::from(k)).product()
    }

    /// Exact `∫ x^a y^b z^c` over the reference tetrahedron
    /// (0,0,0),(1,0,0),(0,1,0),(0,0,1): `a! b! c! / (a+b+c+3)!`.
    fn tet_monomial_exact(a: u32, b: u32, c: u32) -> f64 {
        (factorial_u64(a) * factorial_u64(b) * factorial_u64(c)) as f64
            / factorial_u64(a + b + c + 3) as f64
    }

    /// Exact `∫ x^a y^b` over the reference triangle (0,0),(1,0),(0,1):
    /// `a! b! / (a+b+2)!`.
    fn tri_monomial_exact(a: u32, b: u32) -> f64 {
        (factorial_u64(a) * factorial_u64(b)) as f64 / factorial_u64(a + b + 2) as f64
    }

    /// Reference-tetrahedron quadrature of `x^a y^b z^c`; with vertices at
    /// the origin and the unit points, `x = λ1`, `y = λ2`, `z = λ3` and the
    /// volume is 1/6.
    fn tet_monomial_rule(rule: &TetRule, a: u32, b: u32, c: u32) -> f64 {
        rule.integrate(|l| l[1].powi(a as i32) * l[2].powi(b as i32) * l[3].powi(c as i32)) / 6.0
    }

    /// Reference-triangle quadrature of `x^a y^b`; `x = λ1`, `y = λ2`, area 1/2.
    fn tri_monomial_rule(rule: &TriRule, a: u32, b: u32) -> f64 {
        rule.integrate(|l| l[1].powi(a as i32) * l[2].powi(b as i32)) / 2.0
    }

    fn relative_error(approx: f64, exact: f64) -> f64 {
        ((approx - exact) / exact).abs()
    }

    /// Every (a, b, c) with a + b + c = total.
    fn tet_exponents(total: u32) -> Vec<(u32, u32, u32)> {
        (0..=total)
            .flat_map(|a| (0..=total - a).map(move |b| (a, b, total - a - b)))
            .collect()
    }

    #[test]
    fn tetrahedron_integrates_every_monomial_up_to_its_degree() {
        for requested in 0..=MAX_DEGREE {
            let rule = tetrahedron(requested);
            assert!(rule.degree >= requested.max(1));
            for total in 0..=rule.degree as u32 {
                for (a, b, c) in tet_exponents(total) {
                    let err = relative_error(
                        tet_monomial_rule(&rule, a, b, c),
                        tet_monomial_exact(a, b, c),
                    );
                    assert!(
                        err < 1e-13,
                        "tetrahedron({requested}) x^{a} y^{b} z^{c}: relative error {err:e}"
                    );
                }
            }
        }
    }

    #[test]
    fn triangle_integrates_every_monomial_up_to_its_degree() {
        for requested in 0..=MAX_DEGREE {
            let rule = triangle(requested);
            assert!(rule.degree >= requested.max(1));
            for total in 0..=rule.degree as u32 {
                for a in 0..=total {
                    let b = total - a;
                    let err =
                        relative_error(tri_monomial_rule(&rule, a, b), tri_monomial_exact(a, b));
                    assert!(
                        err < 1e-13,
                        "triangle({requested}) x^{a} y^{b}: relative error {err:e}"
                    );
                }
            }
        }
    }

    /// The degree claimed is the true one: some monomial one degree higher is
    /// missed by far more than rounding. True for every rule offered here.
    #[test]
    fn rules_are_not_exact_one_degree_beyond_their_claim() {
        for requested in 0..=MAX_DEGREE {
            let tet = tetrahedron(requested);
            let worst_tet = tet_exponents(tet.degree as u32 + 1)
                .into_iter()
                .map(|(a, b, c)| {
                    relative_error(
                        tet_monomial_rule(&tet, a, b, c),
                        tet_monomial_exact(a, b, c),
                    )
                })
                .fold(0.0, f64::max);
            assert!(
                worst_tet > 1e-6,
                "tetrahedron({requested}) looks exact beyond degree {}: {worst_tet:e}",
                tet.degree
            );

            let tri = triangle(requested);
            let total = tri.degree as u32 + 1;
            let worst_tri = (0..=total)
                .map(|a| {
                    relative_error(
                        tri_monomial_rule(&tri, a, total - a),
                        tri_monomial_exact(a, total - a),
                    )
                })
                .fold(0.0, f64::max);
            assert!(
                worst_tri > 1e-6,
                "triangle({requested}) looks exact beyond degree {}: {worst_tri:e}",
                tri.degree
            );
        }
    }

    #[test]
    fn weights_sum_to_one_and_points_lie_inside() {
        fn check<const N: usize>(rule: &Rule<N>, label: &str) {
            assert_eq!(rule.points.len(), rule.weights.len(), "{label}");
            let sum: f64 = rule.weights.iter().sum();
            assert!((sum - 1.0).abs() < 1e-13, "{label}: weights sum to {sum}");
            for point in &rule.points {
                // Keast's rule 6 has an orbit on the faces (λ = 0); every
                // other point lies strictly inside.
                assert!(
                    point.iter().all(|&l| l >= 0.0),
                    "{label}: {point:?} outside"
                );
                let total: f64 = point.iter().sum();
                assert!(
                    (total - 1.0).abs() < 1e-15,
                    "{label}: {point:?} sums to {total}"
                );
            }
        }
        for degree in 0..=MAX_DEGREE {
            check(&tetrahedron(degree), &format!("tetrahedron({degree})"));
            check(&triangle(degree), &format!("triangle({degree})"));
        }
    }

    #[test]
    fn low_degree_rules_have_positive_weights_and_few_points() {
        for degree in 0..=5 {
            if degree == 3 {
                continue; // Grundmann–Möller, a negative centroid weight
            }
            let tet = tetrahedron(degree);
            let tri = triangle(degree);
            assert!(tet.weights.iter().all(|&w| w > 0.0));
            assert!(tri.weights.iter().all(|&w| w > 0.0));
        }
        assert_eq!(tetrahedron(1).points.len(), 1);
        assert_eq!(tetrahedron(2).points.len(), 4);
        assert_eq!(triangle(1).points.len(), 1);
        assert_eq!(triangle(2).points.len(), 3);
        assert_eq!(tetrahedron(5).points.len(), 15);
        assert_eq!(triangle(5).points.len(), 7);
        // Grundmann–Möller point counts, Σ_{i=0}^{s} C(s−i+n, n).
        assert_eq!(tetrahedron(8).points.len(), 70);
        assert_eq!(triangle(8).points.len(), 35);
    }

    #[test]
    fn rules_are_symmetric_under_vertex_permutation() {
        // The integral of a non-symmetric function must not depend on which
        // vertex is called 0: swap λ0 and λ3 (λ0 and λ2 on the triangle).
        let f4 = |l: &[f64; 4]| l[0].powi(3) * l[1] + l[2] * l[3].powi(2);
        let g4 = |l: &[f64; 4]| l[3].powi(3) * l[1] + l[2] * l[0].powi(2);
        let f3 = |l: &[f64; 3]| l[0].powi(4) * l[1] + l[2];
        let g3 = |l: &[f64; 3]| l[2].powi(4) * l[1] + l[0];
        for degree in 0..=MAX_DEGREE {
            let tet = tetrahedron(degree);
            assert!((tet.integrate(f4) - tet.integrate(g4)).abs() < 1e-14);
            let tri = triangle(degree);
            assert!((tri.integrate(f3) - tri.integrate(g3)).abs() < 1e-14);
        }
    }

    #[test]
    #[should_panic(expected = "rules are provided up to degree 13")]
    fn degree_beyond_the_supported_range_panics() {
        let _ = tetrahedron(MAX_DEGREE + 1);
    }
}
