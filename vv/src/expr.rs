//! Symbolic scalar expressions for manufactured solutions.
//!
//! Case files declare manufactured fields as strings such as
//! `ux = "0.01*sin(pi*x)*y^2 + a*cos(2*z)"`. The harness needs the body force
//! `-div σ` (second derivatives of `u`) and surface tractions (first
//! derivatives) of such fields *exactly*: a finite-difference body force would
//! add its own truncation error to the discretisation error that the
//! convergence study is trying to measure. This module therefore
//!
//! * parses the strings ([`parse()`], [`parse_with`]) with column-accurate
//!   errors ([`ParseError`]),
//! * differentiates them symbolically ([`Expr::diff`]),
//! * compiles any number of them into one flat [`Program`] that shares common
//!   subexpressions and evaluates all outputs at a point without allocating,
//!   because the body force is sampled at every quadrature point of meshes
//!   with ~200k tetrahedra.
//!
//! # Representation
//!
//! [`Expr`] is an enum whose children sit behind [`Arc`]. Cloning a subtree is
//! a reference-count bump, so derivative rules reuse their operands
//! (`d(uv) = u'v + uv'` points at the very same `u` and `v`) and derivatives
//! are DAGs rather than copy-exploded trees. Differentiation, substitution
//! and compilation memoise on node addresses, so shared nodes are visited
//! once (only the test-oriented [`Expr::eval`] walks them per use).
//!
//! Nodes built through the smart constructors (the `+ - * /` and unary `-`
//! operator impls, [`Expr::pow`], [`Expr::call`]) are simplified locally:
//! constant folding (only when the result is finite, so `sqrt(-1)`, `ln(0)`
//! and `1/0` stay symbolic), `0+a`, `a-0`, `0-a`, `a*0`, `a*1`, `a*-1`,
//! `0/a`, `a/1`, `a^0`, `a^1`, `1^a`, `-(-a)`, moving signs outwards
//! (`(-a)*b = -(a*b)`, `a+(-b) = a-b`), constants to the left of products and
//! merging of nested constant factors (`2*(3*x) = 6*x`). Every rewrite but
//! that merge is exact in IEEE arithmetic for finite operands (the identities
//! with zero ignore `0*inf = NaN`), and the merge costs at most one rounding
//! of the product of the constants.
//!
//! Sharing between separately built but equal subtrees (the `cos(pi*x)` that
//! appears in both `d/dx` and `d²/dx dy`) is found when compiling, by
//! structural hashing of instructions. Doing it there rather than
//! hash-consing every node keeps `Expr` a plain enum that callers can match
//! on, and keeps it `Send + Sync` without a global interner.

use std::collections::{HashMap, HashSet};
use std::f64::consts::{E, PI};
use std::fmt;
use std::sync::Arc;
// `x^n` by binary powering, which tree evaluation, folding and
// [`Program`] share so that all three round identically.
use tavi_solver::arithmetic::powi;

mod compile;
mod diff;
mod parse;

pub use compile::{Program, Scratch, UnboundParameter};
pub use parse::{ParseError, parse, parse_with};

/// A spatial coordinate: the independent variables of every expression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Var {
    /// The `x` coordinate.
    X,
    /// The `y` coordinate.
    Y,
    /// The `z` coordinate.
    Z,
}

impl Var {
    /// All coordinates in order, for loops over gradient components.
    pub const ALL: [Var; 3] = [Var::X, Var::Y, Var::Z];

    /// Index of the coordinate in a point `[x, y, z]`.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The name used in expression sources (`x`, `y` or `z`).
    pub fn name(self) -> &'static str {
        match self {
            Var::X => "x",
            Var::Y => "y",
            Var::Z => "z",
        }
    }
}

impl fmt::Display for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// An elementary function of one argument. `pow(a, b)` is not here: it parses
/// to [`Expr::Pow`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Exponential.
    Exp,
    /// Natural logarithm (`ln` or `log` in sources).
    Ln,
    /// Square root.
    Sqrt,
    /// Hyperbolic sine.
    Sinh,
    /// Hyperbolic cosine.
    Cosh,
    /// Hyperbolic tangent.
    Tanh,
    /// Arc tangent.
    Atan,
}

impl Func {
    /// The name printed by `Display` (and accepted by the parser).
    pub fn name(self) -> &'static str {
        match self {
            Func::Sin => "sin",
            Func::Cos => "cos",
            Func::Tan => "tan",
            Func::Exp => "exp",
            Func::Ln => "ln",
            Func::Sqrt => "sqrt",
            Func::Sinh => "sinh",
            Func::Cosh => "cosh",
            Func::Tanh => "tanh",
            Func::Atan => "atan",
        }
    }

    /// Evaluates the function; tree evaluation, constant folding and
    /// [`Program`] all call this, so they agree bit for bit.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Sqrt => x.sqrt(),
            Func::Sinh => x.sinh(),
            Func::Cosh => x.cosh(),
            Func::Tanh => x.tanh(),
            Func::Atan => x.atan(),
        }
    }
}

/// A scalar expression of `x`, `y`, `z` and named parameters.
///
/// Build it with [`parse()`]/[`parse_with`] or with the smart constructors
/// (operators, [`Expr::pow`], [`Expr::call`]), which simplify as they go (see
/// the module docs). The variants are public so that callers can inspect an
/// expression (for example, to see that a traction is identically zero);
/// building variants directly skips simplification but is otherwise valid.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// A number. Everything the parser, the smart constructors (from finite
    /// inputs) and `diff` build holds a finite value.
    Const(f64),
    /// A coordinate.
    Var(Var),
    /// A named parameter left symbolic by [`parse()`]; it must be replaced with
    /// [`Expr::substitute`] before compiling, and it differentiates to zero.
    Param(Arc<str>),
    /// Negation `-a`.
    Neg(Arc<Expr>),
    /// Sum `a + b`.
    Add(Arc<Expr>, Arc<Expr>),
    /// Difference `a - b`.
    Sub(Arc<Expr>, Arc<Expr>),
    /// Product `a * b`.
    Mul(Arc<Expr>, Arc<Expr>),
    /// Quotient `a / b`.
    Div(Arc<Expr>, Arc<Expr>),
    /// Power `a ^ b`. Small integer constant exponents are evaluated by
    /// repeated multiplication (exact for squares), others with `powf`.
    Pow(Arc<Expr>, Arc<Expr>),
    /// An elementary function applied to an argument.
    Call(Func, Arc<Expr>),
}

/// Largest |n| for which `a^n` with integer constant `n` is evaluated by
/// binary powering: beyond it the accumulated rounding of repeated
/// multiplication (about |n| ulp) would exceed that of `powf`.
const MAX_INT_EXPONENT: f64 = 32.0;

/// The integer value of an exponent that is a small integer constant.
fn int_exponent(exponent: &Expr) -> Option<i32> {
    match *exponent {
        Expr::Const(n) if n.fract() == 0.0 && n.abs() <= MAX_INT_EXPONENT => Some(n as i32),
        _ => None,
    }
}

/// `base ^ exponent` where the exponent node decides the method (see
/// [`Expr::Pow`]).
fn pow_value(base: f64, exponent_node: &Expr, exponent: f64) -> f64 {
    match int_exponent(exponent_node) {
        Some(n) => powi(base, n),
        None => base.powf(exponent),
    }
}

/// A constant node, but only when the folded value is finite; otherwise the
/// caller keeps the operation symbolic.
fn folded(value: f64) -> Option<Expr> {
    value.is_finite().then_some(Expr::Const(value))
}

/// `op` of two constant nodes, when both are constants and the result is
/// finite.
fn fold(a: &Expr, b: &Expr, op: impl FnOnce(f64, f64) -> f64) -> Option<Expr> {
    folded(op(a.as_const()?, b.as_const()?))
}

/// Moves an operand out of its `Arc`, cloning (shallowly) only when shared.
fn own(e: Arc<Expr>) -> Expr {
    Arc::unwrap_or_clone(e)
}

impl Expr {
    /// A numeric constant.
    pub fn num(value: f64) -> Expr {
        Expr::Const(value)
    }

    /// A coordinate variable.
    pub fn var(var: Var) -> Expr {
        Expr::Var(var)
    }

    /// A symbolic parameter, to be substituted before compiling.
    pub fn param(name: &str) -> Expr {
        Expr::Param(Arc::from(name))
    }

    /// The value of a constant node, `None` for anything else.
    pub fn as_const(&self) -> Option<f64> {
        match *self {
            Expr::Const(c) => Some(c),
            _ => None,
        }
    }

    /// Whether this node is the constant `value`.
    fn is(&self, value: f64) -> bool {
        self.as_const() == Some(value)
    }

    /// `self ^ exponent`, simplified: folds constants, `a^0 = 1`, `a^1 = a`,
    /// `1^b = 1`.
    pub fn pow(self, exponent: Expr) -> Expr {
        if let Some(c) = fold(&self, &exponent, |a, b| pow_value(a, &exponent, b)) {
            return c;
        }
        if exponent.is(0.0) || self.is(1.0) {
            return Expr::Const(1.0);
        }
        if exponent.is(1.0) {
            return self;
        }
        Expr::Pow(Arc::new(self), Arc::new(exponent))
    }

    /// `f(arg)`, folded when `arg` is constant and the result finite.
    pub fn call(f: Func, arg: Expr) -> Expr {
        if let Some(c) = arg.as_const().and_then(|a| folded(f.apply(a))) {
            return c;
        }
        Expr::Call(f, Arc::new(arg))
    }

    /// Evaluates the tree at `point = [x, y, z]`. Meant for tests and one-off
    /// values: it walks shared subtrees once per use, so evaluate many points
    /// with a [`Program`] instead. Unsubstituted parameters evaluate to NaN.
    pub fn eval(&self, point: [f64; 3]) -> f64 {
        match self {
            Expr::Const(c) => *c,
            Expr::Var(v) => point[v.index()],
            Expr::Param(_) => f64::NAN,
            Expr::Neg(a) => -a.eval(point),
            Expr::Add(a, b) => a.eval(point) + b.eval(point),
            Expr::Sub(a, b) => a.eval(point) - b.eval(point),
            Expr::Mul(a, b) => a.eval(point) * b.eval(point),
            Expr::Div(a, b) => a.eval(point) / b.eval(point),
            Expr::Pow(a, b) => pow_value(a.eval(point), b, b.eval(point)),
            Expr::Call(f, a) => f.apply(a.eval(point)),
        }
    }

    /// The operands of this node (none, one or two).
    fn operands(&self) -> impl Iterator<Item = &Expr> {
        let (a, b) = match self {
            Expr::Const(_) | Expr::Var(_) | Expr::Param(_) => (None, None),
            Expr::Neg(a) | Expr::Call(_, a) => (Some(a), None),
            Expr::Add(a, b)
            | Expr::Sub(a, b)
            | Expr::Mul(a, b)
            | Expr::Div(a, b)
            | Expr::Pow(a, b) => (Some(a), Some(b)),
        };
        a.into_iter().chain(b).map(|e| &**e)
    }

    /// Whether the expression mentions `var`. The differentiation rule for
    /// `a^b` uses it to pick the power rule or the general `exp(b ln a)` rule.
    pub fn depends_on(&self, var: Var) -> bool {
        fn walk(e: &Expr, var: Var, seen: &mut HashSet<*const Expr>) -> bool {
            // A node seen before was fully explored without finding `var`
            // (finding it ends the walk), so it need not be explored again.
            if !seen.insert(e) {
                return false;
            }
            match e {
                Expr::Var(v) => *v == var,
                _ => e.operands().any(|o| walk(o, var, seen)),
            }
        }
        walk(self, var, &mut HashSet::new())
    }

    /// Replaces every [`Expr::Param`] named in `values` by its value and
    /// re-simplifies, so `a*x` with `a = 0` becomes `0`. Parameters missing
    /// from `values` stay symbolic.
    pub fn substitute(&self, values: &HashMap<String, f64>) -> Expr {
        fn walk(
            e: &Expr,
            values: &HashMap<String, f64>,
            memo: &mut HashMap<*const Expr, Expr>,
        ) -> Expr {
            if let Some(done) = memo.get(&(e as *const Expr)) {
                return done.clone();
            }
            let mut sub = |a: &Expr| walk(a, values, memo);
            let out = match e {
                Expr::Const(_) | Expr::Var(_) => e.clone(),
                Expr::Param(name) => match values.get(&**name) {
                    Some(&v) => Expr::Const(v),
                    None => e.clone(),
                },
                Expr::Neg(a) => -sub(a),
                Expr::Add(a, b) => sub(a) + sub(b),
                Expr::Sub(a, b) => sub(a) - sub(b),
                Expr::Mul(a, b) => sub(a) * sub(b),
                Expr::Div(a, b) => sub(a) / sub(b),
                Expr::Pow(a, b) => sub(a).pow(sub(b)),
                Expr::Call(f, a) => Expr::call(*f, sub(a)),
            };
            memo.insert(e, out.clone());
            out
        }
        walk(self, values, &mut HashMap::new())
    }

    /// Number of nodes when shared subtrees are counted once per use: the
    /// work of evaluating the tree naively, against which [`Program::len`]
    /// measures the gain from sharing. Saturates at `usize::MAX`.
    pub fn tree_size(&self) -> usize {
        fn walk(e: &Expr, memo: &mut HashMap<*const Expr, usize>) -> usize {
            if let Some(&n) = memo.get(&(e as *const Expr)) {
                return n;
            }
            let n = e
                .operands()
                .fold(1usize, |acc, o| acc.saturating_add(walk(o, memo)));
            memo.insert(e, n);
            n
        }
        walk(self, &mut HashMap::new())
    }

    /// Binding strength in printed form: 1 sums, 2 products, 3 unary minus,
    /// 4 powers, 5 atoms.
    fn precedence(&self) -> u8 {
        match self {
            Expr::Add(..) | Expr::Sub(..) => 1,
            Expr::Mul(..) | Expr::Div(..) => 2,
            Expr::Neg(_) => 3,
            Expr::Pow(..) => 4,
            Expr::Const(_) | Expr::Var(_) | Expr::Param(_) | Expr::Call(..) => 5,
        }
    }

    /// Writes the expression, in parentheses when it binds more loosely than
    /// `min` requires.
    fn write(&self, f: &mut fmt::Formatter<'_>, min: u8) -> fmt::Result {
        if self.precedence() < min {
            f.write_str("(")?;
            self.write_bare(f)?;
            f.write_str(")")
        } else {
            self.write_bare(f)
        }
    }

    /// Writes the expression without outer parentheses. Right operands of
    /// `+ - * /` demand a strictly tighter operand, so `a - (b - c)` and
    /// `a + (b + c)` keep the parse (and rounding) of the original.
    fn write_bare(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let binary = |f: &mut fmt::Formatter<'_>, a: &Expr, op: &str, b: &Expr, p: u8| {
            a.write(f, p)?;
            f.write_str(op)?;
            b.write(f, p + 1)
        };
        match self {
            Expr::Const(c) => write_const(f, *c),
            Expr::Var(v) => write!(f, "{v}"),
            Expr::Param(name) => f.write_str(name),
            Expr::Neg(a) => {
                f.write_str("-")?;
                a.write(f, 3)
            }
            Expr::Add(a, b) => binary(f, a, " + ", b, 1),
            Expr::Sub(a, b) => binary(f, a, " - ", b, 1),
            Expr::Mul(a, b) => binary(f, a, " * ", b, 2),
            Expr::Div(a, b) => binary(f, a, " / ", b, 2),
            Expr::Pow(a, b) => {
                // The base must be an atom; the exponent may carry a sign
                // (`x^-2`) and powers nest to the right (`2^3^2`).
                a.write(f, 5)?;
                f.write_str("^")?;
                b.write(f, 3)
            }
            Expr::Call(func, a) => {
                write!(f, "{}(", func.name())?;
                a.write(f, 0)?;
                f.write_str(")")
            }
        }
    }
}

/// Writes a constant so that it parses back to the same bits: `pi` and `e`
/// by name, negative values in parentheses (so `(-2)^2` keeps its base),
/// non-finite values as quotients that evaluate to them.
fn write_const(f: &mut fmt::Formatter<'_>, c: f64) -> fmt::Result {
    if c == PI {
        f.write_str("pi")
    } else if c == E {
        f.write_str("e")
    } else if c.is_nan() {
        f.write_str("(0/0)")
    } else if c.is_infinite() {
        f.write_str(if c > 0.0 { "(1/0)" } else { "(-1/0)" })
    } else if c.is_sign_negative() {
        f.write_str("(")?;
        write_number(f, c)?;
        f.write_str(")")
    } else {
        write_number(f, c)
    }
}

/// Shortest round-tripping decimal: positional for moderate magnitudes,
/// scientific (`1e-7`) otherwise.
fn write_number(f: &mut fmt::Formatter<'_>, c: f64) -> fmt::Result {
    if c == 0.0 || (1e-4..1e15).contains(&c.abs()) {
        write!(f, "{c}")
    } else {
        write!(f, "{c:?}")
    }
}

/// Prints a form that [`parse()`] reads back to an expression with the same
/// value; parameters print by name.
impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.write(f, 0)
    }
}

/// Simplifying sum: folds constants, drops zeros, turns `a + (-b)` into
/// `a - b`.
impl std::ops::Add for Expr {
    type Output = Expr;

    fn add(self, rhs: Expr) -> Expr {
        if let Some(c) = fold(&self, &rhs, |a, b| a + b) {
            return c;
        }
        if self.is(0.0) {
            return rhs;
        }
        if rhs.is(0.0) {
            return self;
        }
        match (self, rhs) {
            (a, Expr::Neg(b)) => a - own(b),
            (Expr::Neg(a), b) => b - own(a),
            (a, b) => Expr::Add(Arc::new(a), Arc::new(b)),
        }
    }
}

/// Simplifying difference: folds constants, `a - 0 = a`, `0 - b = -b`,
/// `a - (-b) = a + b`.
impl std::ops::Sub for Expr {
    type Output = Expr;

    fn sub(self, rhs: Expr) -> Expr {
        if let Some(c) = fold(&self, &rhs, |a, b| a - b) {
            return c;
        }
        if rhs.is(0.0) {
            return self;
        }
        if self.is(0.0) {
            return -rhs;
        }
        match rhs {
            Expr::Neg(b) => self + own(b),
            b => Expr::Sub(Arc::new(self), Arc::new(b)),
        }
    }
}

/// Simplifying product: folds constants, `a*0 = 0`, `a*1 = a`, `a*-1 = -a`,
/// pulls signs out, puts a constant factor on the left and merges nested
/// constant factors (`2*(3*x) = 6*x`).
impl std::ops::Mul for Expr {
    type Output = Expr;

    fn mul(self, rhs: Expr) -> Expr {
        if let Some(c) = fold(&self, &rhs, |a, b| a * b) {
            return c;
        }
        if self.is(0.0) || rhs.is(0.0) {
            return Expr::Const(0.0);
        }
        if self.is(1.0) {
            return rhs;
        }
        if rhs.is(1.0) {
            return self;
        }
        if self.is(-1.0) {
            return -rhs;
        }
        if rhs.is(-1.0) {
            return -self;
        }
        match (self, rhs) {
            (Expr::Neg(a), b) => -(own(a) * b),
            (a, Expr::Neg(b)) => -(a * own(b)),
            (a, Expr::Const(c)) if a.as_const().is_none() => Expr::Const(c) * a,
            (Expr::Const(c), Expr::Mul(k, r)) => match k.as_const().and_then(|k| folded(c * k)) {
                Some(ck) => ck * own(r),
                None => Expr::Mul(Arc::new(Expr::Const(c)), Arc::new(Expr::Mul(k, r))),
            },
            (a, b) => Expr::Mul(Arc::new(a), Arc::new(b)),
        }
    }
}

/// Simplifying quotient: folds constants (not `x/0`), `0/b = 0` for
/// non-zero-constant `b`, `a/1 = a`, `a/-1 = -a`, pulls signs out.
impl std::ops::Div for Expr {
    type Output = Expr;

    fn div(self, rhs: Expr) -> Expr {
        if let Some(c) = fold(&self, &rhs, |a, b| a / b) {
            return c;
        }
        if self.is(0.0) && !rhs.is(0.0) {
            return Expr::Const(0.0);
        }
        if rhs.is(1.0) {
            return self;
        }
        if rhs.is(-1.0) {
            return -self;
        }
        match (self, rhs) {
            (Expr::Neg(a), b) => -(own(a) / b),
            (a, Expr::Neg(b)) => -(a / own(b)),
            (a, b) => Expr::Div(Arc::new(a), Arc::new(b)),
        }
    }
}

/// Simplifying negation: folds constants, `-(-a) = a`, `-(c*a) = (-c)*a`.
impl std::ops::Neg for Expr {
    type Output = Expr;

    fn neg(self) -> Expr {
        match self {
            Expr::Const(c) => Expr::Const(-c),
            Expr::Neg(a) => own(a),
            Expr::Mul(k, r) => match *k {
                Expr::Const(c) => Expr::Const(-c) * own(r),
                _ => Expr::Neg(Arc::new(Expr::Mul(k, r))),
            },
            a => Expr::Neg(Arc::new(a)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const X: [f64; 3] = [0.3, -0.7, 1.1];

    fn p(src: &str) -> Expr {
        parse(src, &["a", "b"]).expect("test source parses")
    }

    #[test]
    fn smart_constructors_simplify() {
        assert_eq!(p("0 + x"), p("x"));
        assert_eq!(p("x - 0"), p("x"));
        assert_eq!(p("0 - x"), p("-x"));
        assert_eq!(p("x * 0"), Expr::Const(0.0));
        assert_eq!(p("1 * x * 1"), p("x"));
        assert_eq!(p("x^1"), p("x"));
        assert_eq!(p("x^0"), Expr::Const(1.0));
        assert_eq!(p("1^x"), Expr::Const(1.0));
        assert_eq!(p("-(-x)"), p("x"));
        assert_eq!(p("x / 1"), p("x"));
        assert_eq!(p("0 / x"), Expr::Const(0.0));
        assert_eq!(p("x * 2 * 3"), p("6 * x"));
        assert_eq!(p("(-x) * y"), p("-(x * y)"));
        assert_eq!(p("x + -y"), p("x - y"));
        assert_eq!(p("-(2 * x)"), p("(-2) * x"));
        assert_eq!(p("2 * 3 + 1"), Expr::Const(7.0));
        assert_eq!(p("sqrt(4)"), Expr::Const(2.0));
        assert_eq!(p("2^-1"), Expr::Const(0.5));
    }

    #[test]
    fn non_finite_folds_stay_symbolic() {
        assert!(matches!(p("sqrt(-1)"), Expr::Call(Func::Sqrt, _)));
        assert!(matches!(p("ln(0)"), Expr::Call(Func::Ln, _)));
        assert!(matches!(p("1/0"), Expr::Div(..)));
        assert!(matches!(p("(-8)^(1/3)"), Expr::Pow(..)));
        assert!(p("sqrt(-1)").eval(X).is_nan());
        assert_eq!(p("ln(0)").eval(X), f64::NEG_INFINITY);
    }

    #[test]
    fn display_round_trips() {
        let sources = [
            "-x^2",
            "(-x)^2",
            "2^3^x",
            "(2^x)^3",
            "x - (y - z)",
            "x + (y + z)",
            "x / (y / z)",
            "x / (y * z)",
            "x^-y",
            "x^-(y * z)",
            "-(x + y) * z",
            "(-2)^x + 1e-7 * x - 1e20 * y + 0.1 * z",
            "pi * e * x",
            "sin(cos(x * y)) / sqrt(1 + z^2) - atan(x) * tanh(-y)",
            "pow(x, y) * exp(-x^2) + ln(2 + sinh(x) * cosh(y)) - tan(z)",
            "1/0 + x",
            "a * x - b",
        ];
        for src in sources {
            let e = p(src);
            let printed = e.to_string();
            let back = p(&printed);
            assert_eq!(back.to_string(), printed, "{src}");
            let (u, v) = (e.eval(X), back.eval(X));
            assert!(
                u.to_bits() == v.to_bits() || (u.is_nan() && v.is_nan()),
                "{src}: {printed}: {u} vs {v}"
            );
        }
        assert_eq!(p("-x^2").to_string(), "-x^2");
        assert_eq!(p("(-x)^2").to_string(), "(-x)^2");
        assert_eq!(p("2*x").to_string(), "2 * x");
        assert_eq!(Expr::Const(-2.0).pow(p("x")).to_string(), "(-2)^x");
    }

    #[test]
    fn substitute_replaces_and_simplifies() {
        let e = p("a * x + b");
        let values = HashMap::from([("a".to_string(), 0.0), ("b".to_string(), 2.5)]);
        assert_eq!(e.substitute(&values), Expr::Const(2.5));
        let partial = e.substitute(&HashMap::from([("a".to_string(), 2.0)]));
        assert_eq!(partial, p("2 * x + b"));
        assert!(e.eval(X).is_nan());
    }

    #[test]
    fn depends_on_and_tree_size() {
        let e = p("sin(x) * y^2");
        assert!(e.depends_on(Var::X) && e.depends_on(Var::Y) && !e.depends_on(Var::Z));
        assert_eq!(e.tree_size(), 6);
        let s = Arc::new(e);
        let shared = Expr::Add(s.clone(), s);
        assert_eq!(shared.tree_size(), 13);
    }

    #[test]
    fn integer_powers_are_exact_products() {
        for x in [0.3, -1.7, 3.0e10, 1e-200] {
            assert_eq!(powi(x, 2), x * x);
            assert_eq!(powi(x, 3), x * (x * x));
            assert_eq!(powi(x, -2), 1.0 / (x * x));
            assert_eq!(powi(x, 0), 1.0);
        }
    }

    /// Random expressions built with the smart constructors, as parsing
    /// builds them.
    fn arb_expr() -> impl Strategy<Value = Expr> {
        let leaf = prop_oneof![
            prop::sample::select(vec![
                0.0, 1.0, -1.0, 2.0, -0.5, 0.1, 3.0, PI, E, 1e-7, 2.5e20
            ])
            .prop_map(Expr::num),
            prop::sample::select(Var::ALL.to_vec()).prop_map(Expr::var),
        ];
        let funcs = vec![
            Func::Sin,
            Func::Cos,
            Func::Tan,
            Func::Exp,
            Func::Ln,
            Func::Sqrt,
            Func::Sinh,
            Func::Cosh,
            Func::Tanh,
            Func::Atan,
        ];
        leaf.prop_recursive(5, 48, 2, move |inner| {
            prop_oneof![
                inner.clone().prop_map(|a| -a),
                (inner.clone(), inner.clone()).prop_map(|(a, b)| a + b),
                (inner.clone(), inner.clone()).prop_map(|(a, b)| a - b),
                (inner.clone(), inner.clone()).prop_map(|(a, b)| a * b),
                (inner.clone(), inner.clone()).prop_map(|(a, b)| a / b),
                (inner.clone(), inner.clone()).prop_map(|(a, b)| a.pow(b)),
                (
                    inner.clone(),
                    prop::sample::select(vec![2.0, 3.0, -1.0, -2.0, 0.5])
                )
                    .prop_map(|(a, n)| a.pow(Expr::num(n))),
                (prop::sample::select(funcs.clone()), inner).prop_map(|(f, a)| Expr::call(f, a)),
            ]
        })
    }

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    proptest! {
        /// Printing and re-parsing reproduces the expression (printing is
        /// idempotent) and its value; compiling it and its derivatives gives
        /// the tree's values bit for bit.
        #[test]
        fn random_expressions_round_trip_and_compile(
            e in arb_expr(),
            x in -2.0f64..2.0,
            y in -2.0f64..2.0,
            z in -2.0f64..2.0,
        ) {
            let pt = [x, y, z];
            let printed = e.to_string();
            let back = parse(&printed, &[]).map_err(|err| TestCaseError::fail(format!("{printed}: {err}")))?;
            prop_assert_eq!(back.to_string(), printed.clone());
            prop_assert!(same(back.eval(pt), e.eval(pt)), "{}", printed);
            let exprs = [e.clone(), e.diff(Var::X), e.diff(Var::Y).diff(Var::Z)];
            let program = Program::new(&exprs).map_err(|err| TestCaseError::fail(err.to_string()))?;
            let mut out = [0.0; 3];
            program.eval(pt, &mut out);
            for (got, e) in out.iter().zip(&exprs) {
                prop_assert!(same(*got, e.eval(pt)), "{} at {:?}", e, pt);
            }
        }
    }
}
