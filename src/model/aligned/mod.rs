//! The hub-aligned link 2 (SPEC §1, `link2.hub = "aligned"`): a sliding beam whose n elements
//! cover its free part, from the hub to the tip, and move with it.
//!
//! # Kinematics
//!
//! Link 2 is one material body, s ∈ \[0, L2\], sliding through the rigid hub at O1 along X2
//! (a P joint 2). With d2 the free length, the hub sits at s_h = L2 − d2 and the material point s
//! is at frame-2 abscissa ξ = s − L2 + d2 (paper eq. 5). The deflection of the free part is
//! interpolated in ξ, not in s: n elements of length l = d2/n, element j over
//! ξ ∈ \[(j−1)·l, j·l\], with the cubic Hermite functions of the current length,
//!
//! w(ξ) = Σ_k N_k(x; l)·u_k, x = ξ − (j−1)·l (N2, N4 scale with l),
//!
//! node k at ξ_k = k·l carrying (w, ∂w/∂ξ) = (u_{2k+1}, u_{2k+2}). Node 0 sits at the hub and is
//! clamped for every d2: nothing is captured or released while the link slides. Its coordinates
//! u1, u2 keep their place in Q (SPEC's layout) but the kinematics read them as the hub's zeros,
//! so they enter neither T nor P (their rows and columns of M, K, D are zero). The part inside the
//! hub, s ∈ \[0, L2 − d2\], is straight and moves rigidly with frame 2.
//!
//! # Energies, and the material flowing through the hub
//!
//! The kinetic energy is that of the material, T2 = ½∫₀^{L2} m2·|ṙ(s)|² ds, with the velocity of
//! the material point s (fixed s), so that ṙ includes the transport terms: the element length
//! and the point's place in its element change with d2, ∂w/∂d2|_s = (1 − (j−1)/n)·∂N/∂x·u +
//! (1/n)·∂N/∂l·u (material sliding out of the hub at ḋ2 carries the slope w′·ḋ2). The strain
//! energy is that of the free part, P = ½Σ_j u_jᵀ·K(l)·u_j, K(l) the Hermite element matrix at
//! the current length (EI/l³ scaling, `Aligned::element_stiffness`); its gradient has a d2 row,
//! ½Σ u_jᵀ·∂K/∂d2·u_j: the strain energy the free part gains or loses as material flows through
//! the hub. Both integrals run over domains that move with d2; since the velocity field and the
//! point positions are continuous at the hub (w = ∂w/∂ξ = 0 on both sides), the boundary terms of
//! Lagrange's equations cancel and the equations take the material form of [`crate::model::mass`]:
//! d/dt ∂T/∂Q̇ − ∂T/∂Q = Σ μ·Jᵀ·r̈ over the current quadrature points, with J = ∂r/∂Q at fixed s.
//! [`crate::model::reference`] evaluates the literal Lagrangian instead (quadrature points and weights
//! that move with Q, differentiated by num-dual), and the tests hold the two equal. Neither T nor
//! P depends on time explicitly, so joint work = ΔE + damping holds exactly for the
//! semi-discrete model: no hub term.
//!
//! # As d2 → 0
//!
//! The free part vanishes: its stiffness grows like 1/d2³, its mass like d2, its first frequency
//! like 1/d2², and its static deflection under a tip load like d2³. Below the shortest free length
//! d_min = [`MIN_FREE_FRACTION`]·L2 the elastic coordinates are clamped (the whole link rigid,
//! every node counted as inside the hub); the elements are then laid over the last d_min of the
//! link, where only their mass matters (u = 0). Crossing d_min releases or captures them all at
//! once, a hub event like the paper's, whose energy is booked as hub work; at d_min the static
//! deflection is (d_min/L2)³ = 1e-6 of the full link's under the same tip load, so the impulse is
//! small. This keeps every matrix finite at d2 = 0, where the paper's C_RP path starts and ends.
//!
//! # References
//! Tabarrok, Leech & Kim (1974), J. Franklin Inst. 297, on the axially moving, variable-length
//! beam; Buffinton (1992), J. Dyn. Syst. Meas. Control 114, elastic manipulators with prismatic
//! joints; Theodore & Ghosal (2003), Multibody Syst. Dyn. 9, variable-domain finite elements.

pub mod domain;
pub mod elastic;
pub mod energies;
pub mod kinetic;
pub mod residual;

pub use domain::MIN_FREE_FRACTION;
