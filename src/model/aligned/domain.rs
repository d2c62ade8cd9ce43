//! The hub-aligned link 2's constants and the moving domain's bookkeeping: d_min, the unit
//! element stiffness, the reference quadratures, the stretch of the domain and the rates at fixed
//! ξ; element j's local coordinates and which of them sit at the hub.

use crate::ad::Real;
use crate::beam::quadrature::gauss_legendre_on;
use crate::beam::stiffness::element_stiffness;
use nalgebra::SMatrix;
use num_dual::DualSVec;

/// d_min / L2: below this free length the elastic coordinates are clamped (module docs). At
/// d_min the free part's static deflection under a tip load is 1e-6 of the whole link's, and its
/// stiffness is n³·1e6 times that of one element of the full link: finite, and far above any
/// frequency a step resolves, so the implicit integrator treats those modes quasi-statically.
pub const MIN_FREE_FRACTION: f64 = 1e-2;

/// The hub-aligned model's constants.
#[derive(Clone, Debug)]
pub(crate) struct Aligned {
    /// d_min \[m\].
    pub min_free: f64,
    /// EI·K̂: the element stiffness of unit length \[N·m² per m³ …\], from the AD Hessian of the
    /// strain energy ([`element_stiffness`]).
    pub(crate) unit: SMatrix<f64, 4, 4>,
    /// Reference quadrature on the unit element: (η, weight), [`crate::beam::quadrature::LINK2_POINTS`] points.
    pub(crate) points: Vec<(f64, f64)>,
    /// The same on the unit interval for the rigid part inside the hub, 2 points.
    pub(crate) inside: Vec<(f64, f64)>,
}

/// Powers of l in the nodal scaling (w, w′, w, w′) ↦ (1, l, 1, l) of the Hermite functions.
pub(crate) const SLOPE_POWER: [i32; 4] = [0, 1, 0, 1];

impl Aligned {
    pub(crate) fn new(ei: f64, l2: f64) -> Aligned {
        let unit_rule = |k| {
            let (xs, ws) = gauss_legendre_on(k, 1.0);
            xs.into_iter().zip(ws).collect()
        };
        Aligned {
            min_free: MIN_FREE_FRACTION * l2,
            unit: element_stiffness(ei, 1.0),
            points: unit_rule(crate::beam::quadrature::LINK2_POINTS),
            inside: unit_rule(2),
        }
    }

    /// K(l)_ab = EI·K̂_ab·l^{p_a + p_b − 3}, p = (0, 1, 0, 1): the Hermite element stiffness at
    /// length `l` \[m\] by the exact scaling of its shape functions (N2, N4 ∝ l, curvature ∝ 1/l²),
    /// and dK/dl = (p_a + p_b − 3)·K_ab/l. Generic in the scalar (l may carry derivatives).
    pub(crate) fn element_stiffness<D: Real>(&self, l: D) -> ([[D; 4]; 4], [[D; 4]; 4]) {
        let inv = D::from(1.0) / l;
        let mut k = [[D::from(0.0); 4]; 4];
        let mut dk = [[D::from(0.0); 4]; 4];
        for a in 0..4 {
            for b in 0..4 {
                let p = SLOPE_POWER[a] + SLOPE_POWER[b] - 3;
                let v = inv.powi(-p) * self.unit[(a, b)];
                k[a][b] = v;
                dk[a][b] = v * inv * p as f64;
            }
        }
        (k, dk)
    }
}

/// u̇*: element j's nodal rates at fixed ξ = (s − s_h)/d2 from its values `u` and rates `ud`
/// and the domain's relative stretch rate ρ \[1/s\] ([`Model::aligned_elastic_rows`]): the slopes'
/// u̇_c + u_c·ρ, the displacements' u̇_c, node 0's (the hub's) zero.
pub(crate) fn moving_domain_rates<T: Real>(j: usize, u: &[T; 4], ud: &[T; 4], rate: T) -> [T; 4] {
    std::array::from_fn(|c| {
        if at_hub(j, c) {
            T::from(0.0)
        } else if SLOPE_POWER[c] == 1 {
            ud[c] + u[c] * rate
        } else {
            ud[c]
        }
    })
}

/// The covered domain's stretch at one (d2, ḋ2), from [`Model::aligned_stretch`].
pub(crate) struct Stretch<T> {
    /// K(l), the element stiffness at the current length.
    pub k: [[T; 4]; 4],
    /// ∂K/∂l.
    pub dk: [[T; 4]; 4],
    /// dl/dd2: 1/n above d_min, 0 below.
    pub dl: f64,
    /// g = ∂ln(l)/∂d2 \[1/m\].
    pub g: T,
    /// ρ = g·ḋ2 \[1/s\].
    pub rate: T,
}

/// Whether local coordinate k (0…3) of element j is node 0's, at the hub.
#[inline(always)]
pub(crate) fn at_hub(j: usize, k: usize) -> bool {
    j == 1 && k < 2
}

pub(crate) fn constant6<T: Real>(x: T) -> DualSVec<T, 6> {
    crate::ad::constant::<6, _>(x)
}

/// An element's local state over its coordinates Q_jg = (q1, q2, u_{2j−1}, …, u_{2j+2}):
/// Q, Q̇ and Q̈ (`j = 0`, the rigid part inside the hub: (q1, q2) only, the rest unused).
#[derive(Clone, Copy, Debug)]
pub(crate) struct LocalState<T> {
    pub q: [T; 6],
    pub v: [T; 6],
    pub a: [T; 6],
}

/// The local coordinates of element j in Q (`j = 0`: q1, q2), and how many there are.
pub(crate) fn local_indices(j: usize) -> ([usize; 6], usize) {
    if j == 0 {
        ([0, 1, 0, 0, 0, 0], 2)
    } else {
        let o = 2 * j;
        ([0, 1, o, o + 1, o + 2, o + 3], 6)
    }
}
