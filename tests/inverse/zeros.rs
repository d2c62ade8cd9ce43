//! `inverse::zeros`: the zeros of the linearized tip output, against an independent
//! formulation — the transfer matrix from the joint forces to the tip,
//!
//! G(s) = C·(s²·M + s·R_V + R_Q)⁻¹·E,
//!
//! (no state space, no null-space projection), singular at each transmission zero; there are
//! 2u − 4 of them (the degree of det G's numerator for relative degree 2); at rest without
//! damping G depends on s² alone, so the zeros come in pairs ±z; the rigid arm (n = 0) has
//! none.

use crate::common::golden;
use flexlink::dynamics::tangent::Tangent;
use flexlink::integrate::State;
use flexlink::inverse::horizon::linearize::{Space, tip_jacobian};
use flexlink::inverse::zeros::{path_zeros, tip_zeros};
use flexlink::model::Model;
use flexlink::scene::Scene;
use flexlink::simulate::{JointDrive, Simulation, forces::ForceInput};
use nalgebra::{Complex, DMatrix};

/// σ_min/σ_max of the transfer matrix G(s) = C·(s²·M + s·R_V + R_Q)⁻¹·E (2 × 2, joint
/// forces to tip) for the state `st` on the free coordinates `free`: 0 where s is a
/// transmission zero (det G(s) = 0), of order 1 elsewhere.
fn transfer_singularity(model: &Model, st: &State, free: &[usize], s: Complex<f64>) -> f64 {
    let u = free.len();
    let mut t = Tangent::zeros(model.dofs());
    model.residual_tangent(&st.q, &st.v, &st.acc, &mut t);
    let space = Space::new(free.to_vec(), model.dofs());
    let c = tip_jacobian(model, &st.q, &space);
    let mut z = DMatrix::<Complex<f64>>::zeros(u, u);
    let mut e = DMatrix::<Complex<f64>>::zeros(u, 2);
    for r in 0..u {
        for k in 0..u {
            let (i, j) = (free[r], free[k]);
            z[(r, k)] = s * s * t.mass[(i, j)] + s * t.rv[(i, j)] + Complex::from(t.rq[(i, j)]);
        }
        for k in 0..2 {
            if free[r] == k {
                e[(r, k)] = Complex::from(1.0);
            }
        }
    }
    let x = z.lu().solve(&e).expect("s is not a pole");
    let cc = c.map(Complex::from);
    let g = cc * x;
    let sv = g.singular_values();
    sv.min() / sv.max()
}

/// The state the zeros are computed at: the rigid motion at t on the path, undeformed,
/// accelerations consistent with `force`.
fn state_at(model: &Model, q: [f64; 2], qd: [f64; 2], force: [f64; 2]) -> State {
    let mut s = State::zeros(model.dofs());
    s.q[..2].copy_from_slice(&q);
    s.v[..2].copy_from_slice(&qd);
    let drive = JointDrive::Forces(ForceInput::Zero);
    Simulation::new(model, &drive).start(&mut s, force).unwrap();
    s
}

fn check_against_rosenbrock(model: &Model, st: &State) {
    let free = model.active(st.q[1]).unwrap();
    let z = tip_zeros(model, st, &free).unwrap();
    assert_eq!(z.len(), 2 * free.len() - 4);
    // The zeros below 1000 1/s, those that set the windows (the faster ones sit where G's
    // own rounding, σ_min/σ_max ~ 1e-9, is as large as the check's signal).
    for &zi in z.iter().filter(|z| z.norm() < 1e3) {
        // G is singular at a zero: near a simple zero σ_min(G) grows linearly with the
        // distance from it, so its value at z against the value 1e-2·|z| away bounds z's
        // error: below 1e-2 of it, z is a singularity of G to 1e-4 of |z|. (G itself is
        // ill-conditioned — σ_min/σ_max down to 1e-10 away from the zeros — which limits
        // the resolution of this check.)
        let at = transfer_singularity(model, st, &free, zi);
        let off = transfer_singularity(model, st, &free, zi * (1.0 + 1e-2));
        assert!(
            at < 1e-2 * off,
            "z = {zi}: σ_min/σ_max {at:e} against {off:e} nearby"
        );
    }
}

#[test]
fn the_zeros_are_the_singularities_of_the_transfer_matrix_on_every_configuration() {
    for name in ["cpr.toml", "crp.toml", "rr.toml", "pp.toml"] {
        let scene = Scene::from_file(&golden(name)).unwrap();
        let model = Model::from_robot(&scene.robot).unwrap();
        let traj = scene.trajectory.as_ref().unwrap();
        let rigid = model.rigid();
        // on the path at t = 2 s, moving (Coriolis terms in R_V), a clamp inside the hub for
        // the P joints
        let t = 2.0;
        let js = flexlink::rigid::joint_state(
            &rigid.geometry,
            scene.robot.joints.branch,
            t,
            traj.derivatives(t).into(),
        )
        .unwrap();
        let f = flexlink::rigid::rigid_force(&rigid, &js);
        let st = state_at(&model, js.q, js.qd, f);
        check_against_rosenbrock(&model, &st);
        let z = path_zeros(&model, traj, scene.robot.joints.branch, t).unwrap();
        let free = model.active(st.q[1]).unwrap();
        assert_eq!(z, tip_zeros(&model, &st, &free).unwrap(), "{name}");
    }
}

#[test]
fn undamped_at_rest_the_zeros_come_in_pairs_of_opposite_sign() {
    let text = std::fs::read_to_string(golden("rr.toml"))
        .unwrap()
        .replace("alpha = 0.01", "alpha = 0.0")
        .replace("beta = 0.002", "beta = 0.0");
    let scene = Scene::from_str(&text, "rr_undamped.toml").unwrap();
    assert!(scene.robot.damping.is_none() || text.contains("alpha = 0.0"));
    let model = Model::from_robot(&scene.robot).unwrap();
    let st = state_at(&model, [0.3, 1.1], [0.0, 0.0], [0.0, 0.0]);
    check_against_rosenbrock(&model, &st);
    let free = model.active(st.q[1]).unwrap();
    let z = tip_zeros(&model, &st, &free).unwrap();
    // to 1e-4 of |z|: the accuracy of the eigenvalues of the non-normal zero-dynamics matrix
    // (the pairs of C_PR-sized meshes agree to about 1e-5)
    for &zi in &z {
        let partner = z
            .iter()
            .map(|w| (w + zi).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(partner < 1e-4 * zi.norm(), "{zi} has no partner −z: {z:?}");
    }
}

#[test]
fn the_rigid_arm_has_no_zeros() {
    let text = std::fs::read_to_string(golden("rr.toml"))
        .unwrap()
        .replace("elements = 5", "elements = 0");
    let scene = Scene::from_str(&text, "rigid.toml").unwrap();
    let model = Model::from_robot(&scene.robot).unwrap();
    let traj = scene.trajectory.as_ref().unwrap();
    let z = path_zeros(&model, traj, scene.robot.joints.branch, 0.0).unwrap();
    assert!(z.is_empty(), "{z:?}");
}
