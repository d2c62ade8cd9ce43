//! The hub-aligned link 2's energies: T, the elastic kinetic energy, uᵀKu and u̇*ᵀKu̇*.

use super::domain::{at_hub, moving_domain_rates};
use crate::model::system::Model;
use nalgebra::SVector;
use num_dual::DualSVec;

impl Model {
    /// (T, T_e, uᵀK(d2)u, u̇*ᵀK(d2)u̇*) of the hub-aligned model \[J, J, J, J/s²\] at (`q`, `v`),
    /// u̇* the nodal rates at fixed ξ ([`moving_domain_rates`], whose β-form is the damping's
    /// dissipation rate): T the
    /// kinetic energy ½Σμ|ṙ|² (link 1 included), ṙ the num-dual derivative of each point's
    /// position along Q̇ (T_e: along the elastic rates alone, the part α·M damps when
    /// `damping.joints = false`), and the elastic quadratic forms element by element. For the
    /// energy bookkeeping of the forward runs: no matrix is formed.
    pub(crate) fn aligned_energies(&self, q: &[f64], v: &[f64]) -> [f64; 4] {
        type D2 = DualSVec<f64, 2>;
        let geo = &self.geometry;
        let lift = |i: usize| {
            let e = SVector::<f64, 2>::new(v[i], if i >= 2 { v[i] } else { 0.0 });
            D2::new(q[i], num_dual::Derivative::some(e))
        };
        let rates = |r: [D2; 2], k: usize| {
            let d = |x: &D2| x.eps.0.as_ref().map_or(0.0, |e| e[k]);
            d(&r[0]).powi(2) + d(&r[1]).powi(2)
        };
        let (mut t, mut te) = (0.0, 0.0);
        let mut add = |r: [D2; 2], mu: f64| {
            t += 0.5 * mu * rates(r, 0);
            te += 0.5 * mu * rates(r, 1);
        };
        let q1 = lift(0);
        if self.m1 > 0.0 {
            for &(sigma, w) in &self.quad1 {
                add(geo.link1_point(q1, sigma), self.m1 / geo.l1 * w);
            }
        }
        let q2 = lift(1);
        let frame = geo.link2_frame(q1, q2);
        let n = self.elements;
        let us: Vec<[D2; 4]> = (0..=n)
            .map(|j| {
                std::array::from_fn(|c| {
                    if j == 0 || at_hub(j, c) {
                        D2::from(0.0)
                    } else {
                        lift(2 * j + c)
                    }
                })
            })
            .collect();
        self.for_each_aligned_point(q[1], |j, s, mu| {
            let r = if j == 0 {
                frame.to_base(q2 + (s - geo.l2), D2::from(0.0))
            } else {
                self.aligned_point(&frame, q2, j, D2::from(s), &us[j])
            };
            add(r, mu);
        });
        let st = self.aligned_stretch(q[1], v[1]);
        let k = st.k;
        let (mut qkq, mut vkv) = (0.0, 0.0);
        for j in 1..=n {
            let u = self.aligned_u(q, j);
            let ud = moving_domain_rates(j, &u, &self.aligned_u(v, j), st.rate);
            for a in 0..4 {
                for b in 0..4 {
                    qkq += u[a] * k[a][b] * u[b];
                    vkv += ud[a] * k[a][b] * ud[b];
                }
            }
        }
        [t, te, qkq, vkv]
    }
}
