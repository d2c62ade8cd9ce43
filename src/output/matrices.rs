//! `flexlink matrices`: M, K, D, C·Q̇, the tip and the active set at one state (SPEC §4).

use crate::model::{Model, ModelError};
use serde::{Deserialize, Serialize};

/// STATE.json: `{"q": \[2n+4 values\], "qd": \[2n+4 values\]}`.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct State {
    /// Q \[m, rad\].
    pub q: Vec<f64>,
    /// Q̇ \[m/s, rad/s\].
    pub qd: Vec<f64>,
}

/// The JSON that `flexlink matrices` prints, for the full Q before the boundary conditions
/// remove coordinates (clamped coordinates keep their rows and columns).
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Matrices {
    /// Names of the coordinates of Q.
    pub dofs: Vec<String>,
    /// 0-based indices of the unclamped coordinates.
    pub active: Vec<usize>,
    /// M(Q), rows of Q.
    #[serde(rename = "M")]
    pub m: Vec<Vec<f64>>,
    /// K.
    #[serde(rename = "K")]
    pub k: Vec<Vec<f64>>,
    /// D = α·M(Q) + β·K.
    #[serde(rename = "D")]
    pub d: Vec<Vec<f64>>,
    /// C(Q,Q̇)·Q̇.
    pub coriolis: Vec<f64>,
    /// The tip χ \[m\].
    pub tip: [f64; 2],
    /// The hub-aligned link 2 only: the elastic force ∂P/∂Q \[N, N·m\], which is K(d2)·Q plus
    /// a d2 row ½uᵀ·∂K/∂d2·u that K·Q does not carry (`crate::model::aligned`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub elastic_force: Option<Vec<f64>>,
}

fn rows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|r| m.row(r).iter().copied().collect())
        .collect()
}

/// The matrices of `model` at `state`.
///
/// For the rigid robot (n = 0) Q = \[q1, q2\]; a state of the degenerate size 2n+4 = 4 is accepted
/// too, its u1, u2 clamped and with zero rows and columns.
pub fn matrices(model: &Model, state: &State) -> Result<Matrices, ModelError> {
    let padded = model.elements == 0 && state.q.len() == 4 && state.qd.len() == 4;
    let (q, qd) = if padded {
        (&state.q[..2], &state.qd[..2])
    } else {
        (&state.q[..], &state.qd[..])
    };
    if padded {
        // The two extra entries are the clamped u1, u2: they must still be finite.
        for (i, &v) in state.q.iter().chain(&state.qd).enumerate() {
            if !v.is_finite() {
                let name = if i < 4 { "q" } else { "qd" };
                return Err(ModelError::NonFinite {
                    name,
                    index: i % 4,
                    value: v,
                });
            }
        }
    }
    model.check_state("q", q)?;
    model.check_state("qd", qd)?;
    let active = model.active(q[1])?;
    let e = model.evaluate(q, qd);
    let d = model.damping_matrix(&e.mass, q);
    let mut out = Matrices {
        dofs: model.dof_names(),
        active,
        m: rows(&e.mass),
        k: rows(&model.stiffness_at(q[1])),
        d: rows(&d),
        coriolis: e.coriolis.iter().copied().collect(),
        tip: model.tip(q),
        elastic_force: model.hub_aligned().then(|| model.elastic_force(q)),
    };
    if padded {
        out.dofs.extend(["u1".to_string(), "u2".to_string()]);
        for m in [&mut out.m, &mut out.k, &mut out.d] {
            for r in m.iter_mut() {
                r.extend([0.0, 0.0]);
            }
            m.extend([vec![0.0; 4], vec![0.0; 4]]);
        }
        out.coriolis.extend([0.0, 0.0]);
    }
    out.check_finite()?;
    Ok(out)
}

impl Matrices {
    /// An error naming the first result that is not finite (finite q and q̇ so large that the
    /// model's products overflow: JSON would print it as `null`).
    fn check_finite(&self) -> Result<(), ModelError> {
        let flat = |m: &[Vec<f64>]| m.iter().flatten().all(|x| x.is_finite());
        let parts: [(&'static str, bool); 6] = [
            ("mass matrix", flat(&self.m)),
            ("stiffness matrix", flat(&self.k)),
            ("damping matrix", flat(&self.d)),
            (
                "Coriolis vector",
                self.coriolis.iter().all(|x| x.is_finite()),
            ),
            ("tip", self.tip.iter().all(|x| x.is_finite())),
            (
                "elastic force",
                self.elastic_force.iter().flatten().all(|x| x.is_finite()),
            ),
        ];
        match parts.iter().find(|(_, finite)| !finite) {
            Some(&(what, _)) => Err(ModelError::Overflow {
                what,
                hint: "the state's q or qd are too large for the model's arithmetic",
            }),
            None => Ok(()),
        }
    }
}
