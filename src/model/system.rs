//! The resolved model of one scene: its parameters, quadratures and K, the link-2 model it uses,
//! and the quantities every link-2 model shares (sizes, coordinates' names, the active set, the
//! tip, D, the potentials).

use super::aligned::domain::Aligned;
use super::stiffening;
use crate::beam::quadrature::{LINK1_POINTS, LINK2_POINTS, gauss_legendre_on};
use crate::beam::shape::hermite;
use crate::beam::stiffness::element_stiffness;
use crate::boundary::{Clamp, clamp};
use crate::kinematics::Geometry;
use crate::robot::{Configuration, Hub, JointKind, Robot};
use nalgebra::{DMatrix, DVector};

/// Errors in building or evaluating the model.
#[derive(Debug, thiserror::Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum ModelError {
    /// A state vector has the wrong length.
    #[error("state `{name}` has {got} values, expected {expected} (2n+4 with n = {elements})")]
    StateLength {
        /// Which vector (`q` or `qd`).
        name: &'static str,
        /// Its length.
        got: usize,
        /// The expected length.
        expected: usize,
        /// n.
        elements: usize,
    },
    /// A state value is NaN or infinite.
    #[error("state `{name}[{index}]` is not finite ({value})")]
    NonFinite {
        /// Which vector.
        name: &'static str,
        /// 0-based index.
        index: usize,
        /// The value.
        value: f64,
    },
    /// d2 > L2 on a P joint 2: the link would leave the hub.
    #[error("d2 = {d2} m exceeds L2 = {l2} m: link 2 would leave the hub", d2 = crate::expr::Plain(*d2), l2 = crate::expr::Plain(*l2))]
    OutOfLink {
        /// d2 \[m\].
        d2: f64,
        /// L2 \[m\].
        l2: f64,
    },
    /// A factorization failed in floating point (mathematically impossible, numerically possible
    /// for extreme parameters).
    #[error("numerical breakdown: {what}")]
    Breakdown {
        /// What failed.
        what: &'static str,
    },
    /// A result that is not a finite number though its inputs are: their magnitudes overflow
    /// the arithmetic.
    #[error("the {what} is not finite: {hint}")]
    Overflow {
        /// Which result.
        what: &'static str,
        /// Which inputs are too large.
        hint: &'static str,
    },
    /// Natural frequencies beyond double precision's resolution.
    #[error(
        "the highest {count} of {total} natural frequencies are not resolved in double precision (1/ω² within {total}·ε of the lowest mode's): the scene's mass and stiffness ratios are too extreme"
    )]
    Unresolved {
        /// The unresolved modes.
        count: usize,
        /// All modes.
        total: usize,
    },
    /// A scene option that this version does not implement.
    #[error("key `{key}`: {what} is not implemented in this version")]
    Unsupported {
        /// The key.
        key: &'static str,
        /// What is missing.
        what: &'static str,
    },
}

/// Rayleigh damping (eq. 4).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rayleigh {
    /// α \[1/s\].
    pub alpha: f64,
    /// β \[s\].
    pub beta: f64,
    /// Whether α·M also acts on the joint coordinates (the paper's form, default true).
    pub joints: bool,
}

/// How link 2 meets the hub (`link2.hub`): the one field that picks the link-2 model.
/// [`super::link2`] dispatches every operation whose form depends on it; a new beam model is a
/// new variant there.
#[derive(Clone, Debug)]
pub(crate) enum Link2Model {
    /// The paper's node clamp (every R joint 2, n = 0, `link2.hub = "nodes"`): elements fixed
    /// to the material, nodes inside the hub clamped (with or without geometric stiffening).
    NodeClamp,
    /// The hub-aligned moving domain of a P joint 2 ([`super::aligned`]).
    Aligned(Aligned),
}

/// The resolved model of one scene.
#[derive(Clone, Debug)]
pub struct Model {
    /// Fixed geometry (configuration, L1, L2, α0, β0).
    pub geometry: Geometry,
    /// n: number of beam elements of link 2 (0: the rigid robot).
    pub elements: usize,
    /// m1: mass of link 1 \[kg\].
    pub m1: f64,
    /// m2: mass per length of link 2 \[kg/m\].
    pub m2: f64,
    /// E·I: bending stiffness of link 2 \[N·m²\].
    pub ei: f64,
    /// mt: payload mass \[kg\], `None` when the scene has none.
    pub payload: Option<f64>,
    /// Rayleigh damping, `None` when the scene has none.
    pub damping: Option<Rayleigh>,
    /// Gravity (gx, gy) \[m/s²\], `None` when the scene sets none.
    pub gravity: Option<[f64; 2]>,
    /// K: global stiffness matrix \[(2n+4)×(2n+4)\], zero in the joint rows and columns (for the
    /// hub-aligned link 2, K at d2 = L2; use [`Model::stiffness_at`]).
    pub stiffness: DMatrix<f64>,
    /// Link-2 quadrature on one element: points x \[m\], weights \[m\], shape values N(x).
    pub(crate) quad2: Vec<(f64, f64, [f64; 4])>,
    /// Link-1 quadrature: points σ \[m\] and weights \[m\].
    pub(crate) quad1: Vec<(f64, f64)>,
    /// Geometric stiffening (axial foreshortening in the kinematics), `None` for the paper's
    /// linear beam.
    pub(crate) stiffening: Option<stiffening::Foreshortening>,
    /// The link-2 model: the paper's node clamp or the hub-aligned moving domain
    /// ([`super::link2`] dispatches on it).
    pub(crate) link2: Link2Model,
}

impl Model {
    /// Builds the model of `robot`: its geometry, n elements, masses, EI, payload, damping,
    /// gravity and link-2 model (node clamp, hub-aligned, or with geometric stiffening).
    ///
    /// # Errors
    /// [`ModelError::Unsupported`] for geometric stiffening with a P joint 2 (the scene reader
    /// refuses that combination first, naming the file).
    pub fn from_robot(robot: &Robot) -> Result<Model, ModelError> {
        if robot.link2.geometric_stiffening && robot.configuration.joint2() == JointKind::Prismatic
        {
            return Err(ModelError::Unsupported {
                key: "link2.geometric_stiffening",
                what: "geometric stiffening with a P joint 2 (sliding link)",
            });
        }
        let geometry = Geometry {
            configuration: robot.configuration,
            l1: robot.link1.length,
            l2: robot.link2.length,
            alpha0: robot.joints.alpha0,
            beta0: robot.joints.beta0,
        };
        let payload = robot.payload.as_ref().map(|p| p.mass).filter(|&m| m > 0.0);
        let damping = robot
            .damping
            .as_ref()
            .map(|d| Rayleigh {
                alpha: d.alpha,
                beta: d.beta,
                joints: d.joints,
            })
            .filter(|d| d.alpha != 0.0 || d.beta != 0.0);
        let gravity = robot.gravity.filter(|g| g[0] != 0.0 || g[1] != 0.0);
        let link2 = &robot.link2;
        let stiff = link2.geometric_stiffening && link2.elements > 0;
        let model = Model::new(
            geometry,
            link2.elements,
            robot.link1.mass,
            link2.mass_per_length,
            link2.youngs_modulus * link2.second_moment,
            payload,
            damping,
            gravity,
        );
        if model.stiffness.iter().any(|k| !k.is_finite()) {
            return Err(ModelError::Overflow {
                what: "stiffness matrix",
                hint: "link2.youngs_modulus × link2.second_moment is too large for the mesh (12·E·I/le³ overflows)",
            });
        }
        Ok(if stiff {
            model.with_geometric_stiffening()
        } else if link2.hub == Hub::Aligned {
            model.with_hub_aligned()
        } else {
            model
        })
    }

    /// Builds a model from its parameters (units as on the fields).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        geometry: Geometry,
        elements: usize,
        m1: f64,
        m2: f64,
        ei: f64,
        payload: Option<f64>,
        damping: Option<Rayleigh>,
        gravity: Option<[f64; 2]>,
    ) -> Model {
        let n = elements;
        let le = geometry.l2 / n.max(1) as f64;
        let (xs, ws) = gauss_legendre_on(LINK2_POINTS, le);
        let quad2 = xs
            .iter()
            .zip(&ws)
            .map(|(&x, &w)| (x, w, hermite(x, le)))
            .collect();
        let (ss, vs) = gauss_legendre_on(LINK1_POINTS, geometry.l1);
        let quad1 = ss.into_iter().zip(vs).collect();
        let dofs = if n == 0 { 2 } else { 2 * n + 4 };
        let mut stiffness = DMatrix::zeros(dofs, dofs);
        if n > 0 {
            let ke = element_stiffness(ei, le);
            for j in 1..=n {
                let o = 2 * j;
                for a in 0..4 {
                    for b in 0..4 {
                        stiffness[(o + a, o + b)] += ke[(a, b)];
                    }
                }
            }
        }
        Model {
            geometry,
            elements: n,
            m1,
            m2,
            ei,
            payload,
            damping,
            gravity,
            stiffness,
            quad2,
            quad1,
            stiffening: None,
            link2: Link2Model::NodeClamp,
        }
    }

    /// This model with the hub-aligned link 2 ([`super::aligned`]): the elements over the free part,
    /// the clamp exactly at the hub. Only for a P joint 2 with n ≥ 1 (otherwise unchanged).
    pub fn with_hub_aligned(mut self) -> Model {
        if self.elements > 0 && !self.is_revolute(1) {
            self.link2 = Link2Model::Aligned(Aligned::new(self.ei, self.geometry.l2));
            self.stiffness = self.aligned_stiffness(self.geometry.l2);
        }
        self
    }

    /// This model with geometric stiffening: the axial foreshortening
    /// −½∫₀ˢ(∂w/∂σ)²dσ enters the link-2 kinematics (R joint 2 only), so that the automatic
    /// differentiation of the kinetic energy produces the centrifugal stiffening terms.
    pub fn with_geometric_stiffening(mut self) -> Model {
        self.stiffening = Some(stiffening::Foreshortening::new(self.element_length()));
        self
    }

    /// Whether geometric stiffening is on.
    pub fn geometric_stiffening(&self) -> bool {
        self.stiffening.is_some()
    }

    /// The configuration.
    pub fn configuration(&self) -> Configuration {
        self.geometry.configuration
    }

    /// Whether joint `k` (0 or 1) is revolute.
    pub fn is_revolute(&self, k: usize) -> bool {
        let c = self.configuration();
        let kind = if k == 0 { c.joint1() } else { c.joint2() };
        kind == JointKind::Revolute
    }

    /// The rigid robot of the same scene: this model with no elastic coordinates.
    pub fn rigid(&self) -> Model {
        Model::new(
            self.geometry.clone(),
            0,
            self.m1,
            self.m2,
            self.ei,
            self.payload,
            self.damping,
            self.gravity,
        )
    }

    /// le = L2/n: element length \[m\] (L2 for n = 0).
    pub fn element_length(&self) -> f64 {
        self.geometry.l2 / self.elements.max(1) as f64
    }

    /// Size of Q: 2n+4, or 2 for the rigid robot (n = 0).
    pub fn dofs(&self) -> usize {
        if self.elements == 0 {
            2
        } else {
            2 * self.elements + 4
        }
    }

    /// Names of the coordinates of Q: `d1`/`theta1`, `theta2`/`d2`, `u1` … `u{2n+2}`.
    pub fn dof_names(&self) -> Vec<String> {
        let c = self.configuration();
        let mut names = vec![
            match c.joint1() {
                JointKind::Prismatic => "d1".to_string(),
                JointKind::Revolute => "theta1".to_string(),
            },
            match c.joint2() {
                JointKind::Prismatic => "d2".to_string(),
                JointKind::Revolute => "theta2".to_string(),
            },
        ];
        names.extend((1..self.dofs() - 1).map(|k| format!("u{k}")));
        names
    }

    /// The clamp of link 2 at joint coordinate `q2`.
    pub fn clamp(&self, q2: f64) -> Clamp {
        clamp(&self.geometry, self.elements, q2, self.min_free_length())
    }

    /// Active (unclamped) 0-based indices into Q at joint coordinate `q2`.
    pub fn active(&self, q2: f64) -> Result<Vec<usize>, ModelError> {
        if self.elements == 0 {
            return Ok(vec![0, 1]);
        }
        match self.clamp(q2) {
            Clamp::OutOfLink => Err(ModelError::OutOfLink {
                d2: q2,
                l2: self.geometry.l2,
            }),
            c => Ok(c.active(self.elements)),
        }
    }

    /// Checks that `v` is a finite state vector of the model's size.
    pub fn check_state(&self, name: &'static str, v: &[f64]) -> Result<(), ModelError> {
        if v.len() != self.dofs() {
            return Err(ModelError::StateLength {
                name,
                got: v.len(),
                expected: self.dofs(),
                elements: self.elements,
            });
        }
        if let Some((index, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(ModelError::NonFinite { name, index, value });
        }
        Ok(())
    }

    /// D(Q) = α·M + β·K (eq. 4) for the given M(Q) at `q` (all 2n+4 coordinates, or the two
    /// joints' for n = 0); α·M only on the elastic block when `damping.joints = false`. For the
    /// hub-aligned link 2, β·K acts on the rates at fixed ξ = (s − s_h)/d2 (SPEC §1), which gives
    /// it a d2 row and column here (`Model::aligned_beta_damping`). Zero when the scene has no
    /// damping. Q̇ᵀ·D·Q̇ is the power the damping dissipates.
    pub fn damping_matrix(&self, mass: &DMatrix<f64>, q: &[f64]) -> DMatrix<f64> {
        let n = self.dofs();
        let Some(d) = self.damping else {
            return DMatrix::zeros(n, n);
        };
        let mut out = self.beta_damping(q, d.beta);
        if d.joints {
            out += mass * d.alpha;
        } else {
            let sub = mass.view((2, 2), (n - 2, n - 2)) * d.alpha;
            let mut v = out.view_mut((2, 2), (n - 2, n - 2));
            v += sub;
        }
        out
    }

    /// The tip χ \[m\] (paper eq. 7 at j = n, x = le), deflection included.
    pub fn tip(&self, q: &[f64]) -> [f64; 2] {
        let g = &self.geometry;
        let f = g.link2_frame(q[0], q[1]);
        let w = if self.elements == 0 {
            0.0
        } else {
            q[2 * self.elements + 2]
        };
        let shortening = self.foreshortening_at(q, self.elements, self.element_length());
        f.to_base(g.abscissa(q[1], g.l2) - shortening, w)
    }

    /// (u_{2n+1}, u_{2n+2}): the tip's flexural displacement \[m\] and slope \[rad\]; zeros for
    /// the rigid robot.
    pub fn tip_deflection(&self, q: &[f64]) -> (f64, f64) {
        let n = self.elements;
        if n > 0 {
            (q[2 * n + 2], q[2 * n + 3])
        } else {
            (0.0, 0.0)
        }
    }

    /// ½∫₀ˢ(∂w/∂σ)²dσ \[m\] at s = (j−1)·le + x, 0 when stiffening is off.
    pub fn foreshortening_at(&self, q: &[f64], j: usize, x: f64) -> f64 {
        match &self.stiffening {
            Some(fs) if j >= 1 => {
                let mut g = 0.0;
                for i in 1..j {
                    g += fs.element(&self.element_u(q, i));
                }
                g + fs.partial(&self.element_u(q, j), x)
            }
            _ => 0.0,
        }
    }

    /// Elastic potential energy ½ uᵀK u \[J\] plus the gravity potential where the scene sets it.
    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        let qv = DVector::from_column_slice(q);
        let elastic = 0.5 * qv.dot(&(&*self.stiffness_at(q[1]) * &qv));
        elastic + self.gravity_potential(q)
    }

    /// P_g = −Σ m·g·r over link 1, link 2 and the payload \[J\]; 0 without gravity.
    pub fn gravity_potential(&self, q: &[f64]) -> f64 {
        let Some(gv) = self.gravity else {
            return 0.0;
        };
        let g = &self.geometry;
        let dot = |r: [f64; 2]| r[0] * gv[0] + r[1] * gv[1];
        let mut p = 0.0;
        for &(sigma, w) in &self.quad1 {
            p -= self.m1 / g.l1 * w * dot(g.link1_point(q[0], sigma));
        }
        self.link2_gravity_potential(q, gv, p)
    }

    /// Link 2's and the payload's share of [`Model::gravity_potential`] for the node-clamped
    /// link 2, subtracted from `p` \[J\] (link 1's share).
    pub(crate) fn clamped_gravity_potential(&self, q: &[f64], gv: [f64; 2], mut p: f64) -> f64 {
        let g = &self.geometry;
        let dot = |r: [f64; 2]| r[0] * gv[0] + r[1] * gv[1];
        let frame = g.link2_frame(q[0], q[1]);
        let le = self.element_length();
        for j in 1..=self.elements.max(1) {
            let u = self.element_u(q, j);
            let points: Vec<(f64, f64, [f64; 4])> = match &self.stiffening {
                Some(fs) => fs.points.iter().map(|p| (p.0, p.1, p.2)).collect(),
                None => self.quad2.clone(),
            };
            for &(x, w, ref nn) in &points {
                let s = (j - 1) as f64 * le + x;
                let wdef = crate::beam::shape::deflection(nn, &u);
                let x_axial = g.abscissa(q[1], s) - self.foreshortening_at(q, j, x);
                p -= self.m2 * w * dot(frame.to_base(x_axial, wdef));
            }
        }
        if let Some(mt) = self.payload {
            p -= mt * dot(self.tip(q));
        }
        p
    }

    /// The four nodal values of element j (1-based); zeros for the rigid robot.
    pub(crate) fn element_u<T: Copy + From<f64>>(&self, q: &[T], j: usize) -> [T; 4] {
        if self.elements == 0 {
            [T::from(0.0); 4]
        } else {
            [q[2 * j], q[2 * j + 1], q[2 * j + 2], q[2 * j + 3]]
        }
    }
}
