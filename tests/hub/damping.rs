//! Force-driven runs of the hub-aligned link 2 with Rayleigh damping (SPEC §1: β·K on the rates
//! at fixed ξ = (s − s_h)/d2): they converge in n, agree with an independent assumed-modes model
//! of the same equations ([`super::assumed_modes`]), and close the energy balance with the
//! dissipation integrated independently as ∫Q̇ᵀ·D·Q̇ dt.

use super::assumed_modes::{self, Joint1, ModesModel};
use flexlink::expr::Expr;
use flexlink::integrate::{Method, State, StepContext};
use flexlink::kinematics::Geometry;
use flexlink::model::{Model, Rayleigh};
use flexlink::robot::Configuration;
use flexlink::simulate::{Grid, JointDrive, Simulation, forces::ForceInput};

/// The run's length \[s\], its rows \[s\] and flexlink's fixed step \[s\] (the 1 ms).
const DURATION: f64 = 1.5;
const ROWS: usize = 150;
const SUBSTEPS: usize = 10;
/// The assumed-modes reference's modes.
const MODES: usize = 6;

/// One of the two force-driven robots: C_RP's arm (Table 2: L1 0.2 m, m1 0.226 kg, L2 0.8 m,
/// ρA 0.0785 kg/m, EI 4e-3 N·m², payload 0.02 kg) as RP, f1 = 0.01·sin t N·m,
/// f2 = 0.02·sin 2t N from d2 = 0.4 m at rest; the same arm as PP (α0 = β0 = 0: link 2 along
/// X, joint 1 along Y, transverse to it), f1 = 0.05·sin 3t N, f2 = 0.02·sin 2t N. d2 stays
/// within 0.3…0.6 m in both, far from d_min and L2.
#[derive(Clone, Copy, Debug)]
struct Case {
    configuration: Configuration,
    damped: bool,
    /// `damping.joints`.
    joints: bool,
}

const ALPHA: f64 = 0.005;
const BETA: f64 = 0.007;

impl Case {
    fn forces(&self) -> [&'static str; 2] {
        match self.configuration {
            Configuration::RP => ["0.01*sin(t)", "0.02*sin(2*t)"],
            _ => ["0.05*sin(3*t)", "0.02*sin(2*t)"],
        }
    }

    /// The forces' expressions, parsed (the one definition both models are driven by).
    fn exprs(&self) -> [Expr; 2] {
        self.forces().map(|s| Expr::parse(s).unwrap())
    }

    fn force(&self, t: f64) -> [f64; 2] {
        self.exprs().map(|e| e.eval_f64(t))
    }

    fn flexlink(&self, n: usize) -> Model {
        let g = Geometry {
            configuration: self.configuration,
            l1: 0.2,
            l2: 0.8,
            alpha0: 0.0,
            beta0: 0.0,
        };
        let d = self.damped.then_some(Rayleigh {
            alpha: ALPHA,
            beta: BETA,
            joints: self.joints,
        });
        Model::new(g, n, 0.226, 0.0785, 0.004, Some(0.02), d, None).with_hub_aligned()
    }

    fn modes(&self, m: usize) -> ModesModel {
        let joint1 = match self.configuration {
            Configuration::RP => Joint1::Revolute,
            _ => Joint1::Prismatic { alpha0: 0.0 },
        };
        let (a, b) = if self.damped {
            (ALPHA, BETA)
        } else {
            (0.0, 0.0)
        };
        let mut model =
            ModesModel::new(joint1, (0.2, 0.226), (0.8, 0.0785, 0.004), 0.02, (a, b), m);
        model.joints = self.joints;
        model
    }

    /// flexlink's rows (q1, q2, w_tip) at t_i = i·10 ms, generalized-α ρ∞ = 0.9 at 1 ms.
    fn run(&self, n: usize) -> Vec<[f64; 3]> {
        let model = self.flexlink(n);
        let drive = JointDrive::Forces(ForceInput::Expr(self.exprs()));
        let mut st = Method::GeneralizedAlpha { rho_inf: 0.9 }.stepper();
        let grid = Grid {
            duration: DURATION,
            steps: ROWS,
            substeps: SUBSTEPS,
            before: 0,
            after: 0,
            control: None,
        };
        let o = Simulation::new(&model, &drive).run(
            st.as_mut(),
            grid,
            [0.0, 0.4],
            [0.0; 2],
            &mut |_| {},
        );
        assert!(o.failure.is_none() && o.events.is_empty(), "{o:?}");
        o.rows.iter().map(|r| [r.q[0], r.q[1], r.w_tip]).collect()
    }

    /// The assumed-modes model's samples at the same times (Dormand–Prince, rtol 1e-10).
    fn reference(&self, m: usize) -> Vec<[f64; 3]> {
        let dt = DURATION / ROWS as f64;
        let s = assumed_modes::run(
            &self.modes(m),
            &|t| self.force(t),
            [0.0, 0.4],
            DURATION,
            dt,
            1e-10,
        );
        assert_eq!(s.len(), ROWS + 1);
        for (i, x) in s.iter().enumerate() {
            assert!((x.t - i as f64 * dt).abs() < 1e-9, "sample {i} at {}", x.t);
        }
        s.iter().map(|s| [s.q[0], s.q[1], s.w_tip]).collect()
    }
}

fn cases() -> Vec<Case> {
    let mut out = vec![];
    for configuration in [Configuration::RP, Configuration::PP] {
        for damped in [true, false] {
            out.push(Case {
                configuration,
                damped,
                joints: true,
            });
        }
    }
    out.push(Case {
        configuration: Configuration::RP,
        damped: true,
        joints: false,
    });
    out
}

/// max over the rows of |a − b| for (q1, q2, w_tip).
fn max_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> [f64; 3] {
    let mut out = [0.0f64; 3];
    for (x, y) in a.iter().zip(b) {
        for k in 0..3 {
            out[k] = out[k].max((x[k] - y[k]).abs());
        }
    }
    out
}

fn peak_w(a: &[[f64; 3]]) -> f64 {
    a.iter().fold(0.0f64, |m, r| m.max(r[2].abs()))
}

/// The mesh study of the force-driven runs: n = 4, 8, 16 against n = 32 at the same 1 ms step
/// (the time discretization's error is nearly the same at every n, so the differences are the
/// mesh's). Damped and undamped, RP and PP: from n = 8 to n = 32 the joints move by less than
/// 1e-5 (rad or m), and the differences fall as n doubles — by at least 4 per doubling where
/// they stand above the integrator's own floor (1e-8 on the joints, 1e-7 m on w_tip: the
/// changes of the time error with n at 1 ms). With β·K on the physical nodal slopes' rates the
/// damped runs diverged instead (d2 at 1.5 s: 0.5795, 0.5764, 0.5644, 0.5249 m at n = 4…32).
#[test]
fn force_driven_runs_converge_in_n() {
    for case in cases() {
        let reference = case.run(32);
        let diffs: Vec<[f64; 3]> = [4, 8, 16]
            .iter()
            .map(|&n| max_diff(&case.run(n), &reference))
            .collect();
        eprintln!("{case:?}: max |x_n − x_32| over (q1, d2, w_tip) at n = 4, 8, 16: {diffs:?}");
        assert!(
            diffs[1][0] < 1e-5 && diffs[1][1] < 1e-5,
            "{case:?}: {diffs:?}"
        );
        for k in 0..3 {
            let floor = if k < 2 { 1e-8 } else { 1e-7 };
            for i in 0..2 {
                if diffs[i + 1][k] > floor {
                    assert!(
                        diffs[i][k] >= 4.0 * diffs[i + 1][k],
                        "{case:?}: coordinate {k} {diffs:?}"
                    );
                }
            }
        }
    }
}

/// The independent assumed-modes model of the same equations (6 modes, within 1e-9 of 8 modes:
/// `assumed_modes_model_converges_in_its_modes`) against flexlink at n = 8 and n = 32: the
/// joints within 1e-5 and w_tip within 2e-3 of its peak, damped and undamped, RP and PP. The
/// differences measured, 0.4–2.5e-7 on the joints and 0.5–2e-7 m on w_tip (1.3e-1 and 4.9e-2 m
/// peaks), are flexlink's 1 ms step: the mesh's part is below 1e-8 from n = 8 on.
#[test]
fn agrees_with_an_assumed_modes_model() {
    for case in cases() {
        let truth = case.reference(MODES);
        let peak = peak_w(&truth);
        for n in [8, 32] {
            let d = max_diff(&case.run(n), &truth);
            eprintln!(
                "{case:?} n = {n}: max |flexlink − modes| (q1, d2, w_tip) {d:?}, peak w_tip {peak:.4e}"
            );
            assert!(d[0] < 1e-5 && d[1] < 1e-5, "{case:?} n = {n}: {d:?}");
            assert!(d[2] < 2e-3 * peak, "{case:?} n = {n}: {d:?} vs {peak}");
        }
    }
}

/// The reference's own convergence: 6 against 8 modes on the damped RP run, within 1e-8 on the
/// joints and 1e-7 of the peak on w_tip (measured: 6.6e-10, 4.4e-11, 3.0e-10 m).
#[test]
#[ignore = "about 10 s; tools/test.sh stage 2"]
fn assumed_modes_model_converges_in_its_modes() {
    let case = Case {
        configuration: Configuration::RP,
        damped: true,
        joints: true,
    };
    let truth = case.reference(MODES);
    let d = max_diff(&case.reference(MODES + 2), &truth);
    eprintln!("{MODES} against {} modes: {d:?}", MODES + 2);
    assert!(
        d[0] < 1e-8 && d[1] < 1e-8 && d[2] < 1e-7 * peak_w(&truth),
        "{d:?}"
    );
}

/// The assumed-modes model's own energy balance, W = ΔE + ∫ẋᵀDẋ dt, to 1e-9 of the work:
/// the check that the reference is a closed mechanical model.
#[test]
fn assumed_modes_model_balances_its_energy() {
    let case = Case {
        configuration: Configuration::RP,
        damped: true,
        joints: true,
    };
    let s = assumed_modes::run(
        &case.modes(6),
        &|t| case.force(t),
        [0.0, 0.4],
        DURATION,
        0.01,
        1e-11,
    );
    let (a, b) = (&s[0], s.last().unwrap());
    let err = b.work - (b.energy - a.energy) - b.dissipated;
    eprintln!(
        "modes model: W {:.6e} J, D {:.6e} J, balance error {err:.3e} J",
        b.work, b.dissipated
    );
    assert!(b.dissipated > 1e-3 * b.work.abs());
    assert!(err.abs() < 1e-9 * b.work.abs(), "{err}");
}

/// flexlink's energy balance with damping on a force-driven run: the joint work
/// W = ∫f·q̇ dt equals ΔE + ∫Q̇ᵀ·D(Q)·Q̇ dt, both integrals taken here by the trapezoid rule over
/// the substeps' states, D from [`Model::damping_matrix`] with the AD mass matrix (not the
/// residual). Generalized-α at ρ∞ = 1 (no algorithmic dissipation): the residual falls at
/// second order in the step, to below 1e-5 of the work at 0.25 ms.
#[test]
fn energy_balance_with_damping_closes() {
    for configuration in [Configuration::RP, Configuration::PP] {
        let case = Case {
            configuration,
            damped: true,
            joints: true,
        };
        let model = case.flexlink(8);
        let mut errs = vec![];
        let mut diss = 0.0;
        let mut work = 0.0;
        for h in [1e-3, 5e-4, 2.5e-4] {
            let (e, w, d) = balance(&model, &case, h);
            errs.push(e.abs() / w.abs());
            diss = d;
            work = w;
        }
        eprintln!(
            "{configuration:?}: W {work:.4e} J, dissipated {diss:.4e} J, relative balance errors {errs:?}"
        );
        assert!(diss > 1e-3 * work.abs(), "{diss} {work}");
        assert!(errs.iter().all(|&e| e < 1e-6), "{errs:?}");
        assert!(
            errs[0] >= 2.0 * errs[1] && errs[1] >= 2.0 * errs[2],
            "{errs:?}"
        );
    }
}

/// (W − ΔE − ∫Q̇ᵀDQ̇, W, ∫Q̇ᵀDQ̇) over the run at fixed steps `h`.
fn balance(model: &Model, case: &Case, h: f64) -> (f64, f64, f64) {
    let n = model.dofs();
    let free: Vec<usize> = (0..n).filter(|&i| i != 2 && i != 3).collect();
    let fixed = |_t: f64| vec![(2, 0.0, 0.0, 0.0), (3, 0.0, 0.0, 0.0)];
    let force = |t: f64| case.force(t);
    let ctx = StepContext {
        free: &free,
        fixed: &fixed,
        force: &force,
    };
    let mut s = State::zeros(n);
    s.q[1] = 0.4;
    model
        .solve_accelerations(&s.q, &s.v, &mut s.acc, case.force(0.0), &free)
        .unwrap();
    s.a = s.acc.clone();
    let mut st = Method::GeneralizedAlpha { rho_inf: 1.0 }.stepper();
    let rate = |s: &State| {
        let d = model.damping_matrix(&model.mass_matrix(&s.q), &s.q);
        let v = nalgebra::DVector::from_column_slice(&s.v);
        v.dot(&(&d * &v))
    };
    let power = |s: &State| {
        let f = case.force(s.t);
        f[0] * s.v[0] + f[1] * s.v[1]
    };
    let e0 = model.total_energy(&s.q, &s.v);
    let (mut w, mut d) = (0.0, 0.0);
    let steps = (DURATION / h).round() as usize;
    for _ in 0..steps {
        let next = st.step(model, &s, h, &ctx).unwrap();
        w += 0.5 * h * (power(&s) + power(&next));
        d += 0.5 * h * (rate(&s) + rate(&next));
        s = next;
    }
    let e1 = model.total_energy(&s.q, &s.v);
    (w - (e1 - e0) - d, w, d)
}
