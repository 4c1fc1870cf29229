//! Second-order jets over intervals: a value with its gradient and Hessian with respect to
//! `N` variables, each entry an [`Interval`]. Evaluated over a box `X`, every entry encloses
//! that derivative's range over `X` (forward-mode automatic differentiation, with the chain
//! rule applied to interval enclosures of `f`, `f'`, `f''`).
//!
//! With a jet over `X` and one at a point `c ∈ X`, [`taylor`] encloses `f(X)` by the
//! second-order Taylor form `f(c) + ∇f(c)·h + ½ hᵀ ∇²f(X) h` and by the mean-value form
//! `f(c) + ∇f(X)·h` (`h = X − c`), intersected with the plain enclosure: Taylor's theorem
//! holds along every segment from `c` inside the convex box. This is what makes the bounds
//! tight enough near a minimum of `V_d` or a zero of `det M_d` (docs/certificate.md).
//! `N = 0` is plain interval arithmetic.

use crate::interval::Interval;

/// A value, its gradient and its Hessian, as intervals.
#[derive(Clone, Copy, PartialEq, Debug)]
pub struct Jet<const N: usize> {
    /// The value.
    pub v: Interval,
    /// ∂/∂xᵢ.
    pub g: [Interval; N],
    /// ∂²/∂xᵢ∂xⱼ (symmetric).
    pub h: [[Interval; N]; N],
}

impl<const N: usize> Jet<N> {
    /// A constant.
    pub fn constant(v: Interval) -> Self {
        Jet {
            v,
            g: [Interval::ZERO; N],
            h: [[Interval::ZERO; N]; N],
        }
    }

    /// Variable `i` over `x` (if `i ≥ N`, a constant: a variable not differentiated).
    pub fn var(x: Interval, i: usize) -> Self {
        let mut j = Self::constant(x);
        if i < N {
            j.g[i] = Interval::ONE;
        }
        j
    }

    /// Everything unknown.
    pub fn entire() -> Self {
        Jet {
            v: Interval::ENTIRE,
            g: [Interval::ENTIRE; N],
            h: [[Interval::ENTIRE; N]; N],
        }
    }

    /// `a + b`.
    pub fn add(&self, b: &Self) -> Self {
        let mut r = *self;
        r.v = self.v.add(b.v);
        for i in 0..N {
            r.g[i] = self.g[i].add(b.g[i]);
            for j in 0..N {
                r.h[i][j] = self.h[i][j].add(b.h[i][j]);
            }
        }
        r
    }

    /// `−a`.
    pub fn neg(&self) -> Self {
        let mut r = *self;
        r.v = self.v.neg();
        for i in 0..N {
            r.g[i] = self.g[i].neg();
            for j in 0..N {
                r.h[i][j] = self.h[i][j].neg();
            }
        }
        r
    }

    /// `a − b`.
    pub fn sub(&self, b: &Self) -> Self {
        self.add(&b.neg())
    }

    /// `a · b`: `(ab)ᵢⱼ = aᵢⱼ b + aᵢ bⱼ + aⱼ bᵢ + a bᵢⱼ`.
    pub fn mul(&self, b: &Self) -> Self {
        let mut r = *self;
        r.v = self.v.mul(b.v);
        for i in 0..N {
            r.g[i] = self.g[i].mul(b.v).add(self.v.mul(b.g[i]));
        }
        for i in 0..N {
            for j in i..N {
                let x = self.h[i][j]
                    .mul(b.v)
                    .add(self.g[i].mul(b.g[j]))
                    .add(self.g[j].mul(b.g[i]))
                    .add(self.v.mul(b.h[i][j]));
                r.h[i][j] = x;
                r.h[j][i] = x;
            }
        }
        r
    }

    /// `a · a`, with a value that is never negative.
    pub fn sq(&self) -> Self {
        let mut r = self.mul(self);
        r.v = self.v.sq();
        r
    }

    /// `c · a` for an interval constant `c`.
    pub fn scale(&self, c: Interval) -> Self {
        let mut r = *self;
        r.v = self.v.mul(c);
        for i in 0..N {
            r.g[i] = self.g[i].mul(c);
            for j in 0..N {
                r.h[i][j] = self.h[i][j].mul(c);
            }
        }
        r
    }

    /// `a / b` (the caller checks that `b` excludes 0): `q = a/b`,
    /// `qᵢ = (aᵢ − q bᵢ)/b`, `qᵢⱼ = (aᵢⱼ − qᵢ bⱼ − qⱼ bᵢ − q bᵢⱼ)/b`.
    pub fn div(&self, b: &Self) -> Self {
        let mut r = *self;
        let q = self.v.div(b.v);
        r.v = q;
        for i in 0..N {
            r.g[i] = self.g[i].sub(q.mul(b.g[i])).div(b.v);
        }
        for i in 0..N {
            for j in i..N {
                let x = self.h[i][j]
                    .sub(r.g[i].mul(b.g[j]))
                    .sub(r.g[j].mul(b.g[i]))
                    .sub(q.mul(b.h[i][j]))
                    .div(b.v);
                r.h[i][j] = x;
                r.h[j][i] = x;
            }
        }
        r
    }

    /// `f(a)` from enclosures of `f`, `f'`, `f''` over `a.v`: `(f∘a)ᵢ = f' aᵢ`,
    /// `(f∘a)ᵢⱼ = f'' aᵢ aⱼ + f' aᵢⱼ`.
    pub fn chain(&self, f0: Interval, f1: Interval, f2: Interval) -> Self {
        let mut r = *self;
        r.v = f0;
        for i in 0..N {
            r.g[i] = f1.mul(self.g[i]);
        }
        for i in 0..N {
            for j in i..N {
                let x = f2.mul(self.g[i].mul(self.g[j])).add(f1.mul(self.h[i][j]));
                r.h[i][j] = x;
                r.h[j][i] = x;
            }
        }
        r
    }

    /// A function that is constant over the box (a decided comparison, `floor` between two
    /// integers): derivatives 0.
    pub fn flat(v: Interval) -> Self {
        Self::constant(v)
    }
}

/// The enclosure of `f(X)` from its jet `at_x` over the box `x` and its jet `at_c` at the
/// point `c ∈ x`: the plain enclosure ∩ the mean-value form ∩ the second-order Taylor form.
/// Both jets must be of a function that is C² on `x`.
pub fn taylor<const N: usize>(
    at_x: &Jet<N>,
    at_c: &Jet<N>,
    x: &[Interval; N],
    c: &[f64; N],
) -> Interval {
    let mut d = [Interval::ZERO; N];
    for i in 0..N {
        d[i] = x[i].sub(Interval::point(c[i]));
    }
    let mut mv = at_c.v;
    let mut t = at_c.v;
    let mut quad = Interval::ZERO;
    for i in 0..N {
        mv = mv.add(at_x.g[i].mul(d[i]));
        t = t.add(at_c.g[i].mul(d[i]));
        quad = quad.add(at_x.h[i][i].mul(d[i].sq()));
        for j in (i + 1)..N {
            // The two off-diagonal terms together.
            quad = quad.add(at_x.h[i][j].mul(d[i].mul(d[j])).twice());
        }
    }
    t = t.add(quad.mul(Interval::point(0.5)));
    let mut r = at_x.v;
    for e in [mv, t] {
        if let Some(i) = r.intersect(e) {
            r = i;
        }
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_product_and_a_quotient_have_the_textbook_derivatives() {
        // f = x y / (1 + x) at (2, 3): f = 2, f_x = y/(1+x)² = 1/3, f_y = x/(1+x) = 2/3,
        // f_xx = −2y/(1+x)³ = −2/9, f_xy = 1/(1+x)² = 1/9, f_yy = 0.
        let x = Jet::<2>::var(Interval::point(2.0), 0);
        let y = Jet::<2>::var(Interval::point(3.0), 1);
        let one = Jet::<2>::constant(Interval::ONE);
        let f = x.mul(&y).div(&one.add(&x));
        let near =
            |i: Interval, v: f64| i.contains(v) || (i.lo - v).abs().max((i.hi - v).abs()) < 1e-15;
        assert!(near(f.v, 2.0));
        assert!(near(f.g[0], 1.0 / 3.0) && near(f.g[1], 2.0 / 3.0));
        assert!(near(f.h[0][0], -2.0 / 9.0) && near(f.h[0][1], 1.0 / 9.0) && near(f.h[1][1], 0.0));
        assert_eq!(f.h[0][1], f.h[1][0]);
    }

    #[test]
    fn the_taylor_form_is_tight_near_a_minimum() {
        // f = x² over [0.9, 1.1]: plain x·x gives [0.81, 1.21]; Taylor at 1 gives the same
        // width to first order, and near 0 the quadratic term wins: over [−0.1, 0.1] the
        // form gives [0, 0.01] and not the plain product's [−0.01, 0.01].
        let xs = [Interval::new(-0.1, 0.1)];
        let at_x = Jet::<1>::var(xs[0], 0);
        let at_x = at_x.mul(&at_x);
        let at_c = Jet::<1>::var(Interval::point(0.0), 0);
        let at_c = at_c.mul(&at_c);
        let e = taylor(&at_x, &at_c, &xs, &[0.0]);
        assert!(e.lo >= 0.0 && e.hi >= 0.01 && e.hi < 0.0101, "{e:?}");
    }
}
