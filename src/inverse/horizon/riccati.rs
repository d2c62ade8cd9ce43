//! The Gauss–Newton subproblem of the whole-horizon inverse, solved by a Riccati recursion.
//!
//! Linearized about a run (forces F̄_j, grid states x̄_j), the whole-horizon least-squares
//! problem is a linear–quadratic tracking problem in the deviations. With the augmented state
//! z_j = (dx_j, dF_j) (the force is carried so that the smooth penalty on F_j − F_{j−1} is a
//! stage cost), z_0 = 0 (the start and its force are fixed), and
//!
//! z_j = Â_j·z_{j−1} + B̂_j·u_j, Â_j = \[A_j 0; 0 0\], B̂_j = \[B_j; I\], u_j = dF_j,
//!
//! the linearized cost is
//!
//! L(u) = Σ_i |e_i − C_i·dx_i|² + Σ_j |ρ_j + W·(u_j − S_j·z_{j−1})|² + Σ_j u_jᵀ·Λ_j·u_j,
//!
//! with e_i = χ(t_i) − χ^C(t_i) the tip residual at the measured indices, C_i = ∂χ^C/∂x the
//! tip Jacobian, ρ_j the penalty residuals at F̄, W = diag(w) the penalty weights, S_j the
//! selection of the previous force (smooth reference, j ≥ 2; zero otherwise) and Λ_j the
//! Levenberg–Marquardt damping. Its minimizer is exactly the solution of the damped normal
//! equations (JᵀJ + WᵀW + Λ)·δ = −g of the dense formulation (the unit test below checks it
//! against them), but the recursion costs O(P·(d + 2)³) instead of the dense O(P²·d + P³).
//!
//! # Defects
//! Linearized about a multiple-shooting point (the stable inverse's simultaneous solve,
//! [`crate::inverse::stable`]), whose grid states x̄_j are unknowns and need not be the run of
//! the forces, each map carries the point's defect c_j = Φ_j(x̄_{j−1}, F̄_j) − x̄_j (the state
//! the step reaches minus the one the point holds): dx_j = A_j·dx_{j−1} + B_j·dF_j + c_j. The
//! recursion below takes it as an affine term (p_j + P_j·ĉ_j in place of p_j in the stage's
//! q_u, q_z; ĉ_j = (c_j, 0)), and the linear model's forward pass adds it; the minimizer is
//! that of the same dense normal equations with the defects' accumulated states in the tip
//! residuals (the unit test checks it).
//!
//! # Recursion
//! With the value V_j(z) = zᵀ·P_j·z + 2·p_jᵀ·z (P_P, p_P the measured cost at the last index),
//! for j = P … 1:
//!
//! Q_uu = B̂ᵀPB̂ + W² + Λ_j, Q_uz = B̂ᵀPÂ − W²S, Q_zz = ÂᵀPÂ + SᵀW²S,
//! q_u = B̂ᵀp + Wρ_j, q_z = Âᵀp − SᵀWρ_j,
//!
//! u_j = k_j + K_j·z_{j−1}, k_j = −Q_uu⁻¹q_u, K_j = −Q_uu⁻¹Q_uz,
//!
//! P_{j−1} = Q_zz + Q_uzᵀK_j + (CᵀC at j − 1), p_{j−1} = q_z + Q_uzᵀk_j − (Cᵀe at j − 1).
//!
//! The damping is Marquardt's on each stage: Λ_j = μ·diag(B̂ᵀPB̂ + W²) (+ a floor of 1e-12 of
//! its largest entry), so that μ → ∞ shrinks every stage's step. The gains K_j make the next
//! forward run closed-loop (iLQR, Li & Todorov 2004): F_j = F̄_j + k_j + K_j·(z_{j−1} − z̄_{j−1})
//! with the real run's deviation, which keeps the rollout of an open-loop-unstable arm near
//! the linearization; to first order it is the same step.

use nalgebra::{DMatrix, DVector};

/// The linearized problem about a run.
pub struct Lq<'a> {
    /// (A_j, B_j), j = 1…P at index j − 1: the grid step maps (d × d, d × 2; d = 2u, the grid
    /// state (Q, Q̇) of [`super::linearize::grid_step_map`]).
    pub maps: &'a [(DMatrix<f64>, DMatrix<f64>)],
    /// At the grid indices 0…P: the tip Jacobian C_i (2 × d) and residual e_i of a measured
    /// index, `None` otherwise.
    pub tips: &'a [Option<(DMatrix<f64>, [f64; 2])>],
    /// The penalty weights w_k.
    pub weights: [f64; 2],
    /// The penalty residuals ρ_j = w·(F̄_j − R_j), j = 1…P at index j − 1.
    pub penalty: &'a [[f64; 2]],
    /// Whether the reference is the previous force (S_j, j ≥ 2).
    pub smooth: bool,
    /// The defects c_j of a multiple-shooting point, j = 1…P at index j − 1 (d each; empty:
    /// none, the linearization of a single run): the linearized map becomes affine,
    /// dx_j = A_j·dx_{j−1} + B_j·dF_j + c_j (module docs, "Defects").
    pub defects: &'a [DVector<f64>],
    /// A diagonal damping of the state steps, Σ_{j ≥ 1} dx_jᵀ·diag(δ)·dx_j (d entries; empty:
    /// none): the multiple-shooting point's trust region on its states.
    pub state_damping: &'a [f64],
}

/// The step's policy u_j = k_j + K_j·z_{j−1} and the linear model's figures.
pub struct Policy {
    /// k_j, j = 1…P at index j − 1.
    pub feedforward: Vec<[f64; 2]>,
    /// K_j (2 × (d + 2)), j = 1…P at index j − 1.
    pub gains: Vec<DMatrix<f64>>,
    /// The undamped linear model's cost at the linearization point minus at the step (its
    /// predicted decrease, for the gain ratio) \[m²\].
    pub predicted: f64,
    /// The open-loop force steps dF_j of the linear model (z_0 = 0).
    pub steps: Vec<[f64; 2]>,
    /// The state steps dx_j of the linear model, j = 1…P at index j − 1.
    pub states: Vec<DVector<f64>>,
    /// The undamped linear model's cost at the step (its defects closed) \[m²\].
    pub model_cost: f64,
}

impl Lq<'_> {
    fn dim(&self) -> usize {
        self.maps.first().map_or(0, |m| m.0.nrows())
    }

    /// The measured cost's (CᵀC, Cᵀe) at index i, on the augmented state.
    fn add_measured(&self, i: usize, pm: &mut DMatrix<f64>, pv: &mut DVector<f64>) {
        if i >= 1 {
            for (k, &delta) in self.state_damping.iter().enumerate() {
                pm[(k, k)] += delta;
            }
        }
        if let Some((c, e)) = &self.tips[i] {
            let d = c.ncols();
            let ctc = c.tr_mul(c);
            let mut v = pm.view_mut((0, 0), (d, d));
            v += &ctc;
            let ev = DVector::from_column_slice(e);
            let cte = c.tr_mul(&ev);
            let mut w = pv.rows_mut(0, d);
            w -= &cte;
        }
    }

    /// The policy at damping μ ≥ 0; `None` if a stage's Q_uu is not positive definite.
    pub fn solve(&self, mu: f64) -> Option<Policy> {
        let d = self.dim();
        let nz = d + 2;
        let np = self.maps.len();
        let mut pm = DMatrix::<f64>::zeros(nz, nz);
        let mut pv = DVector::<f64>::zeros(nz);
        self.add_measured(np, &mut pm, &mut pv);
        let mut feedforward = vec![[0.0; 2]; np];
        let mut gains = vec![DMatrix::zeros(2, nz); np];
        for j in (1..=np).rev() {
            let (kff, kfb) = self.stage(j, mu, &mut pm, &mut pv)?;
            self.add_measured(j - 1, &mut pm, &mut pv);
            feedforward[j - 1] = [kff[0], kff[1]];
            gains[j - 1] = kfb;
        }
        let (steps, states, [base, model_cost]) = self.predict(&feedforward, &gains);
        Some(Policy {
            feedforward,
            gains,
            predicted: base - model_cost,
            steps,
            states,
            model_cost,
        })
    }

    /// Stage j of the recursion at damping μ (module docs): from the value (P_j, p_j) in
    /// `pm`, `pv`, the feedforward k_j and gain K_j, and (P_{j−1}, p_{j−1}) in their place
    /// before the measured cost at j − 1; `None` if Q_uu is not positive definite.
    fn stage(
        &self,
        j: usize,
        mu: f64,
        pm: &mut DMatrix<f64>,
        pv: &mut DVector<f64>,
    ) -> Option<(DVector<f64>, DMatrix<f64>)> {
        let d = self.dim();
        let nz = d + 2;
        let w2 = [self.weights[0].powi(2), self.weights[1].powi(2)];
        let (a, b) = &self.maps[j - 1];
        // P·B̂ and P·Â through the blocks (Â's last two columns and rows are zero).
        let pxx = pm.view((0, 0), (d, d));
        let pxf = pm.view((0, d), (d, 2));
        let pff = pm.view((d, d), (2, 2));
        let btp = b.tr_mul(&pxx);
        // B̂ᵀPB̂ = BᵀPxx·B + BᵀPxf + PfxB + Pff.
        let mut quu = &btp * b + b.tr_mul(&pxf) + pxf.tr_mul(b) + pff;
        // B̂ᵀPÂ on the x columns: (BᵀPxx + Pfx)·A.
        let bpa = (&btp + pxf.transpose()) * a;
        let mut quz = DMatrix::<f64>::zeros(2, nz);
        quz.columns_mut(0, d).copy_from(&bpa);
        let mut qzz = DMatrix::<f64>::zeros(nz, nz);
        qzz.view_mut((0, 0), (d, d))
            .copy_from(&(a.tr_mul(&pxx) * a));
        // With a defect c_j the value at z_j = Â·z + B̂·u + ĉ is that at Â·z + B̂·u with
        // p_j + P_j·ĉ in place of p_j (ĉ = (c_j, 0)), plus a constant.
        let pv_c = match self.defects.get(j - 1) {
            Some(c) => &*pv + pm.columns(0, d) * c,
            None => pv.clone(),
        };
        let px = pv_c.rows(0, d);
        let pf = pv_c.rows(d, 2);
        let rho = self.penalty[j - 1];
        let mut qu = b.tr_mul(&px) + pf;
        let mut qz = DVector::<f64>::zeros(nz);
        qz.rows_mut(0, d).copy_from(&a.tr_mul(&px));
        let s = self.smooth && j >= 2;
        for k in 0..2 {
            quu[(k, k)] += w2[k];
            qu[k] += self.weights[k] * rho[k];
            if s {
                quz[(k, d + k)] -= w2[k];
                qzz[(d + k, d + k)] += w2[k];
                qz[d + k] -= self.weights[k] * rho[k];
            }
        }
        let dmax = quu[(0, 0)].max(quu[(1, 1)]).max(f64::MIN_POSITIVE);
        for k in 0..2 {
            quu[(k, k)] += mu * (quu[(k, k)] + 1e-12 * dmax);
        }
        let ch = quu.cholesky()?;
        let kff = -ch.solve(&qu);
        let kfb = -ch.solve(&quz);
        let p = &qzz + quz.tr_mul(&kfb);
        *pm = (&p + p.transpose()) * 0.5;
        *pv = &qz + quz.tr_mul(&kff);
        Some((kff, kfb))
    }

    /// The linear model forward from z_0 = 0 under the policy (`feedforward`, `gains`): the
    /// open-loop force and state steps and the undamped linear cost \[m²\] at zero force steps
    /// (where the defects alone move the states) and at the step.
    fn predict(
        &self,
        feedforward: &[[f64; 2]],
        gains: &[DMatrix<f64>],
    ) -> (Vec<[f64; 2]>, Vec<DVector<f64>>, [f64; 2]) {
        let d = self.dim();
        let np = self.maps.len();
        let mut z = DVector::<f64>::zeros(d + 2);
        let mut steps = Vec::with_capacity(np);
        let mut states = Vec::with_capacity(np);
        let mut base = 0.0;
        let mut lin = 0.0;
        let mut drift = DVector::<f64>::zeros(d);
        for j in 1..=np {
            let (a, b) = &self.maps[j - 1];
            drift = a * &drift;
            let kz = &gains[j - 1] * &z;
            let u = [feedforward[j - 1][0] + kz[0], feedforward[j - 1][1] + kz[1]];
            let rho = self.penalty[j - 1];
            for k in 0..2 {
                let prev = if self.smooth && j >= 2 { z[d + k] } else { 0.0 };
                base += rho[k] * rho[k];
                lin += (rho[k] + self.weights[k] * (u[k] - prev)).powi(2);
            }
            let mut x = a * z.rows(0, d) + b * DVector::from_column_slice(&u);
            if let Some(c) = self.defects.get(j - 1) {
                x += c;
                drift += c;
            }
            z.rows_mut(0, d).copy_from(&x);
            states.push(x);
            z[d] = u[0];
            z[d + 1] = u[1];
            steps.push(u);
            if let Some((c, e)) = &self.tips[j] {
                let cx = c * z.rows(0, d);
                let c0 = c * &drift;
                for k in 0..2 {
                    base += (e[k] - c0[k]).powi(2);
                    lin += (e[k] - cx[k]).powi(2);
                }
            }
        }
        (steps, states, [base, lin])
    }
}

#[cfg(test)]
mod tests {
    use crate::inverse::horizon::riccati::*;

    /// A small random problem: the dense Jacobian of the tip residuals by chaining the maps,
    /// the dense normal equations, and the recursion's open-loop steps agree at μ = 0 (with
    /// random defects when `with_defects`).
    fn check(smooth: bool, with_defects: bool) {
        let (d, np) = (6, 7);
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let maps: Vec<_> = (0..np)
            .map(|_| {
                (
                    DMatrix::from_fn(d, d, |_, _| 0.5 * rnd()),
                    DMatrix::from_fn(d, 2, |_, _| rnd()),
                )
            })
            .collect();
        let tips: Vec<_> = (0..=np)
            .map(|i| {
                (i % 2 == 1 || i == np)
                    .then(|| (DMatrix::from_fn(2, d, |_, _| rnd()), [rnd(), rnd()]))
            })
            .collect();
        let penalty: Vec<[f64; 2]> = (0..np).map(|_| [rnd(), rnd()]).collect();
        let defects: Vec<DVector<f64>> = if with_defects {
            (0..np).map(|_| DVector::from_fn(d, |_, _| rnd())).collect()
        } else {
            vec![]
        };
        let weights = [0.3, 0.7];
        let lq = Lq {
            maps: &maps,
            tips: &tips,
            weights,
            penalty: &penalty,
            smooth,
            defects: &defects,
            state_damping: &[],
        };
        let pol = lq.solve(0.0).unwrap();
        let (g, r0) = dense(&lq);
        let n = g.tr_mul(&g);
        let delta = n.cholesky().unwrap().solve(&(-(g.tr_mul(&r0))));
        let scale = delta.amax();
        for j in 0..np {
            for k in 0..2 {
                let diff = (pol.steps[j][k] - delta[2 * j + k]).abs();
                assert!(diff < 1e-10 * scale, "step {j} {k}: {diff:e}");
            }
        }
        let after = r0.clone() + &g * &delta;
        let predicted = r0.norm_squared() - after.norm_squared();
        assert!(
            (pol.predicted - predicted).abs() < 1e-10 * predicted.abs(),
            "{} {}",
            pol.predicted,
            predicted
        );
        // Damping shrinks the step and its predicted decrease, which stays positive.
        let damped = lq.solve(10.0).unwrap();
        assert!(damped.predicted > 0.0 && damped.predicted < pol.predicted);
        let norm = |s: &[[f64; 2]]| s.iter().map(|u| u[0] * u[0] + u[1] * u[1]).sum::<f64>();
        assert!(norm(&damped.steps) < norm(&pol.steps));
    }

    /// The dense form of `lq`: the residual r(δ) = r0 + G·δ over (tips; penalties),
    /// δ = (dF_1 … dF_P), the defects' accumulated state x^c_i = A_i·x^c_{i−1} + c_i in r0;
    /// (G, r0).
    fn dense(lq: &Lq) -> (DMatrix<f64>, DVector<f64>) {
        let (maps, tips, penalty, weights, smooth) =
            (lq.maps, lq.tips, lq.penalty, lq.weights, lq.smooth);
        let (d, np) = (lq.dim(), maps.len());
        let nv = 2 * np;
        let measured: Vec<usize> = (0..=np).filter(|&i| tips[i].is_some()).collect();
        let nr = 2 * measured.len() + nv;
        let mut g = DMatrix::<f64>::zeros(nr, nv);
        let mut r0 = DVector::<f64>::zeros(nr);
        // Φ_i = ∂x_i/∂δ.
        let mut phi = DMatrix::<f64>::zeros(d, nv);
        let mut xc = DVector::<f64>::zeros(d);
        let mut row = 0;
        for i in 1..=np {
            let (a, b) = &maps[i - 1];
            phi = a * &phi;
            phi.columns_mut(2 * (i - 1), 2).copy_from(b);
            xc = a * &xc;
            if let Some(c) = lq.defects.get(i - 1) {
                xc += c;
            }
            if let Some((c, e)) = &tips[i] {
                let ci = -(c * &phi);
                g.rows_mut(row, 2).copy_from(&ci);
                let cx = c * &xc;
                r0[row] = e[0] - cx[0];
                r0[row + 1] = e[1] - cx[1];
                row += 2;
            }
        }
        for j in 0..np {
            for k in 0..2 {
                let r = row + 2 * j + k;
                r0[r] = penalty[j][k];
                g[(r, 2 * j + k)] = weights[k];
                if smooth && j >= 1 {
                    g[(r, 2 * (j - 1) + k)] = -weights[k];
                }
            }
        }
        (g, r0)
    }

    #[test]
    fn recursion_solves_the_dense_normal_equations_rigid_reference() {
        check(false, false);
    }

    #[test]
    fn recursion_with_defects_solves_the_dense_normal_equations() {
        check(false, true);
        check(true, true);
    }

    #[test]
    fn recursion_solves_the_dense_normal_equations_smooth_reference() {
        check(true, false);
    }
}
