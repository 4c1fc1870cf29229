//! A hand-written IDA-PBC / iIDA-PBC law from spec §3–4, used only to drive
//! the plant in closed-loop tests. It is not the project's controller (that
//! is generated elsewhere); it exists so that the simulation plumbing, the
//! disturbance sign and the spec's predictions can be checked here.

#![allow(dead_code, non_snake_case)]

use plant::{
    Case, ContinuousController, ControlError, ControlOutput, Convention, Plant, PlantParams, State,
};

#[derive(Debug, Clone)]
pub struct RefController {
    /// Nominal model used for (10) and g_d in (24)-(25).
    pub model: Plant,
    pub k: f64,
    pub P: f64,
    pub K_v: f64,
    pub K_v_hat: f64,
    pub c1: f64,
    pub c2: f64,
    pub c3: f64,
    pub theta_max: f64,
}

impl RefController {
    pub fn new(params: PlantParams, case: &Case) -> Self {
        Self {
            model: Plant::new(params, Convention::Paper).unwrap(),
            k: case.k,
            P: case.P,
            K_v: case.K_v,
            K_v_hat: case.K_v_hat,
            c1: case.c1,
            c2: case.c2,
            c3: case.c3,
            theta_max: 1.2,
        }
    }
}

fn mv(a: &[[f64; 2]; 2], v: [f64; 2]) -> [f64; 2] {
    [
        a[0][0] * v[0] + a[0][1] * v[1],
        a[1][0] * v[0] + a[1][1] * v[1],
    ]
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

impl ContinuousController for RefController {
    fn eval(&mut self, _t: f64, s: State, zeta: f64) -> Result<ControlOutput, ControlError> {
        let pp = *self.model.params();
        let (l, g) = (pp.l, pp.g);
        let (x, th, xd, thd) = (s[0], s[1], s[2], s[3]);
        if th.abs() >= self.theta_max {
            return Err(ControlError::OutOfDomain(format!(
                "|theta| = {} >= theta_max = {}",
                th.abs(),
                self.theta_max
            )));
        }
        let (sn, c) = th.sin_cos();
        let k = self.k;
        let p = [xd, thd];
        let G = [1.0, c / l];
        // M_d and its inverse (Table II step 2).
        let md = [
            [k * c, k * c * c / (2.0 * l)],
            [k * c * c / (2.0 * l), k * c.powi(3) / (3.0 * l * l)],
        ];
        let mi = [
            [4.0 / (k * c), -6.0 * l / (k * c * c)],
            [-6.0 * l / (k * c * c), 12.0 * l * l / (k * c.powi(3))],
        ];
        let dmi = [
            [4.0 * sn / (k * c * c), -12.0 * l * sn / (k * c.powi(3))],
            [
                -12.0 * l * sn / (k * c.powi(3)),
                36.0 * l * l * sn / (k * c.powi(4)),
            ],
        ];
        let w = mv(&mi, p);
        // Ω_d (Table II step 4) gradient, and ∇_q H_d of (17).
        let sec = 1.0 / c;
        let z = x - 3.0 * l * (sec + sn / c).ln();
        let dom_dx = self.P * z;
        let dom_dth = 6.0 * g * l / k * sec * sec * (sn / c) - 3.0 * l * sec * self.P * z;
        let dhd_q = [dom_dx, 0.5 * dot(p, mv(&dmi, p)) + dom_dth];
        let dh_q = [0.0, -g / l * sn];
        // J_2 M_d⁻¹ p with J_2 = a (pᵀ M_d⁻¹ G) W.
        let a = k * k / (12.0 * l * l) * sn * c.powi(3);
        let wg = dot(w, G);
        let j2w = [a * wg * w[1], -a * wg * w[0]];
        let mdh = mv(&md, dhd_q);
        let bracket = [dh_q[0] - mdh[0] + j2w[0], dh_q[1] - mdh[1] + j2w[1]];
        let u_es = dot(G, bracket) / dot(G, G);
        let u_di = -self.K_v * wg;
        let terms = self.model.terms(&s);
        let gd = terms.g_d;
        // (24), (25).
        let gtp = dot(G, p);
        let u = -self.c1 * self.c3 * gd * (self.c2 * gtp - zeta);
        let dcoef = pp.b2 / (pp.m * l * l);
        // (J_2 − G K̂_v Gᵀ − D M_d) M_d⁻¹ p
        let dmd_w = mv(&md, w); // = p
        let inner = [
            j2w[0] - G[0] * self.K_v_hat * wg,
            j2w[1] - G[1] * self.K_v_hat * wg - dcoef * dmd_w[1],
        ];
        let zeta_dot = self.c2 * dot(G, [-mdh[0] + inner[0], -mdh[1] + inner[1]])
            - self.c1 * gd * wg
            - self.c2 * sn / l * thd * thd;
        let u1 = u_es + u_di + u;
        let v = (u1 - terms.f1) / terms.g1;
        Ok(ControlOutput { v, zeta_dot, u1 })
    }
}
