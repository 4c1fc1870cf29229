//! The compositions a tie compares with the file's graphs, in enclosed arithmetic that keeps
//! the magnitude of every term (the scale of a relative difference).

use crate::sampled::REL_TOL;

use super::*;

/// A quantity with the sum of the magnitudes of its terms: the scale of a relative
/// difference.
#[derive(Clone, Copy, Debug)]
pub(crate) struct T {
    pub(crate) v: I,
    pub(crate) s: f64,
}

impl T {
    pub(super) fn of(v: I) -> T {
        T { v, s: v.mag() }
    }
    pub(super) fn add(self, o: T) -> T {
        T {
            v: self.v.add(o.v),
            s: self.s + o.s,
        }
    }
    pub(super) fn sub(self, o: T) -> T {
        T {
            v: self.v.sub(o.v),
            s: self.s + o.s,
        }
    }
    pub(super) fn mul(self, o: T) -> T {
        T {
            v: self.v.mul(o.v),
            s: self.s * o.s,
        }
    }
    pub(super) fn scale(self, k: f64) -> T {
        T {
            v: self.v.mul(I::point(k)),
            s: self.s * k.abs(),
        }
    }
}

pub(super) fn ts(v: &[I]) -> Vec<T> {
    v.iter().map(|&x| T::of(x)).collect()
}

/// `a (r×k) · b (k×c)`, row-major.
pub(super) fn mm(a: &[T], b: &[T], r: usize, k: usize, c: usize) -> Vec<T> {
    (0..r * c)
        .map(|ij| {
            let (i, j) = (ij / c, ij % c);
            (1..k).fold(a[i * k].mul(b[j]), |acc, l| {
                acc.add(a[i * k + l].mul(b[l * c + j]))
            })
        })
        .collect()
}

pub(super) fn inv2(a: &[T]) -> Vec<T> {
    let det = a[0].mul(a[3]).sub(a[1].mul(a[2]));
    let r = |x: T| T {
        v: x.v.div(det.v),
        s: x.v.div(det.v).mag(),
    };
    vec![r(a[3]), r(a[1].scale(-1.0)), r(a[2].scale(-1.0)), r(a[0])]
}

/// Everything the ties and the conditions read, composed at one state.
pub(crate) struct At {
    /// q̈ of (16) (plain law), and the plant under the plain law's voltage.
    pub(crate) qdd_cl: [T; 2],
    pub(crate) qdd_law0: [T; 2],
    /// The same under the integral law: (16) plus M⁻¹ G u_c, and the plant under its v.
    pub(crate) qdd_cl_i: [T; 2],
    pub(crate) qdd_law: [T; 2],
    /// ζ̇ of (25), composed, and the law's.
    pub(crate) zdot_cl: T,
    pub(crate) zdot_law: T,
    /// H_d composed, and the law's.
    pub(crate) h_d: T,
    pub(crate) h_d_law: T,
    /// u1 of the plain law (iida_step at c = 0), u_di composed, u_c composed.
    pub(crate) u1_plain: T,
    pub(crate) u_di: T,
    pub(crate) u_c: T,
    pub(crate) u1_law: T,
    pub(crate) v_law: T,
    /// M_d⁻¹, ∇H_d = (∇_q H_d, y), and R_d's parts: G, sym(D M⁻¹ M_d), G⊥-free.
    pub(crate) md_inv: Vec<T>,
    pub(crate) grad_h_d: [T; 4],
    pub(crate) g: [T; 2],
    pub(crate) friction: [T; 4],
    pub(crate) d: Vec<T>,
}

impl At {
    pub(super) fn compose(
        s: &State,
        p: Prims,
        law: LawOutputs,
        (kv, kv_hat, [c1, c2, c3]): (f64, f64, [f64; 3]),
    ) -> At {
        let qd = [T::of(I::point(s.qd[0])), T::of(I::point(s.qd[1]))];
        let m = ts(&p.m);
        let minv = inv2(&m);
        let pv = mm(&m, &qd, 2, 2, 1);
        let md = ts(&p.md);
        let mdinv = inv2(&md);
        let y = mm(&mdinv, &pv, 2, 2, 1);
        // ∇_q H_d = ∇V_d − ½ yᵀ (∂M_d/∂q_i) y at fixed p.
        let grad_q: Vec<T> = (0..2)
            .map(|i| {
                let dmd = ts(&p.dmd[i]);
                let q = mm(&mm(&[y[0], y[1]], &dmd, 1, 2, 2), &y, 1, 2, 1)[0];
                T::of(p.grad_vd[i]).sub(q.scale(0.5))
            })
            .collect();
        let g = ts(&p.g);
        let d = ts(&p.d);
        let mdm = mm(&md, &minv, 2, 2, 2);
        let dmm = mm(&d, &mm(&minv, &md, 2, 2, 2), 2, 2, 2);
        let j2 = ts(&p.j2);
        let gty = g[0].mul(y[0]).add(g[1].mul(y[1]));
        // ṗ of (16) with damping gain k.
        let pdot = |k: f64| -> Vec<T> {
            let a = mm(&mdm, &grad_q, 2, 2, 1);
            let jy = mm(&j2, &y, 2, 2, 1);
            let dy = mm(&dmm, &y, 2, 2, 1);
            (0..2)
                .map(|i| jy[i].sub(a[i]).sub(g[i].mul(gty).scale(k)).sub(dy[i]))
                .collect()
        };
        let mdot_qd: Vec<T> = (0..2)
            .map(|r| {
                (0..2).fold(T::of(I::ZERO), |acc, i| {
                    let dm = ts(&p.dm[i]);
                    acc.add(
                        dm[r * 2]
                            .mul(qd[0])
                            .add(dm[r * 2 + 1].mul(qd[1]))
                            .mul(qd[i]),
                    )
                })
            })
            .collect();
        let pd = pdot(kv);
        let rhs: Vec<T> = (0..2).map(|i| pd[i].sub(mdot_qd[i])).collect();
        let qdd_cl = mm(&minv, &rhs, 2, 2, 1);
        let f = ts(&p.f);
        let pg = ts(&p.pg);
        let (v0, v) = (T::of(law.v0), T::of(law.v));
        let qdd_law0 = [f[0].add(pg[0].mul(v0)), f[1].add(pg[1].mul(v0))];
        let qdd_law = [f[0].add(pg[0].mul(v)), f[1].add(pg[1].mul(v))];
        // u of (24): −c1 c3 g_d (c2 Gᵀp − ζ).
        let gtp = g[0].mul(pv[0]).add(g[1].mul(pv[1]));
        let eps = gtp.scale(c2).sub(T::of(I::point(s.zeta)));
        let u_c = T::of(p.gd).mul(eps).scale(-c1 * c3);
        let mgu = mm(&minv, &[g[0].mul(u_c), g[1].mul(u_c)], 2, 2, 1);
        let qdd_cl_i = [qdd_cl[0].add(mgu[0]), qdd_cl[1].add(mgu[1])];
        // ζ̇ of (25): c2 Gᵀ ṗ(K̂_v) − c1 g_d Gᵀ y + c2 (dG/dt)ᵀ p.
        let pdh = pdot(kv_hat);
        let gdot: Vec<T> = (0..2)
            .map(|r| {
                let (a, b) = (T::of(p.dg[0][r]), T::of(p.dg[1][r]));
                a.mul(qd[0]).add(b.mul(qd[1]))
            })
            .collect();
        let zdot_cl = g[0]
            .mul(pdh[0])
            .add(g[1].mul(pdh[1]))
            .scale(c2)
            .sub(T::of(p.gd).mul(gty).scale(c1))
            .add(gdot[0].mul(pv[0]).add(gdot[1].mul(pv[1])).scale(c2));
        let h_d = mm(&[pv[0], pv[1]], &mm(&mdinv, &pv, 2, 2, 1), 1, 2, 1)[0]
            .scale(0.5)
            .add(T::of(p.vd));
        let sym = |a: &[T]| {
            [
                a[0],
                a[1].add(a[2]).scale(0.5),
                a[1].add(a[2]).scale(0.5),
                a[3],
            ]
        };

        At {
            qdd_cl: [qdd_cl[0], qdd_cl[1]],
            qdd_law0,
            qdd_cl_i,
            qdd_law,
            zdot_cl,
            zdot_law: T::of(law.zeta_dot),
            h_d,
            h_d_law: T::of(law.h_d),
            u1_plain: T::of(law.u10),
            u_di: gty.scale(-kv),
            u_c,
            u1_law: T::of(law.u1),
            v_law: v,
            md_inv: mdinv,
            grad_h_d: [grad_q[0], grad_q[1], y[0], y[1]],
            g: [g[0], g[1]],
            friction: sym(&dmm),
            d,
        }
    }
}

/// A difference certainly above [`REL_TOL`] of the magnitudes involved: `(lower bound of the
/// relative difference)`.
pub(super) fn off(a: T, b: T) -> Option<f64> {
    let diff = a.v.sub(b.v);
    let scale = a.s + b.s + a.v.mag() + b.v.mag();
    (diff.mig() > REL_TOL * scale).then(|| I::point(diff.mig()).div(I::point(scale)).lo)
}

/// The largest relative difference seen (midpoints), for the message of a consistent tie.
pub(super) fn rel(a: T, b: T) -> f64 {
    let scale = a.s + b.s + a.v.mag() + b.v.mag();
    if scale > 0.0 {
        (a.v.mid() - b.v.mid()).abs() / scale
    } else {
        0.0
    }
}
