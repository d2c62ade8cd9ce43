//! `flexlink check`: the resolved model — its coordinates, which terms it includes and which it
//! leaves out because the scene does not need them.

use crate::model::{LINK1_POINTS, LINK2_POINTS, Model};
use crate::robot::JointKind;
use crate::scene::Scene;
use serde::Serialize;
use std::fmt::Write;

/// A term the model leaves out, and why.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct LeftOut {
    /// The term.
    pub term: String,
    /// Why the scene does not need it.
    pub reason: String,
}

/// The resolved model of a scene.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Report {
    /// The scene file.
    pub scene: String,
    /// RR, RP, PR or PP.
    pub configuration: String,
    /// n.
    pub elements: usize,
    /// Size of Q.
    pub dofs: usize,
    /// Names of the coordinates of Q, in order.
    pub coordinates: Vec<String>,
    /// le = L2/n \[m\] (null for n = 0).
    pub element_length: Option<f64>,
    /// The boundary condition of link 2.
    pub boundary: String,
    /// The hub model of a P joint 2 (`link2.hub`): `"nodes"` (the paper's clamp) or `"aligned"`;
    /// absent for an R joint 2.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hub: Option<&'static str>,
    /// Terms the model includes.
    pub included: Vec<String>,
    /// Terms the model leaves out.
    pub left_out: Vec<LeftOut>,
    /// What the scene asks of the solvers (grid, trajectory, drive), if anything.
    pub tasks: Vec<String>,
    /// With a trajectory and `[solver]`: the zeros of the linearized tip output at the path's
    /// start, \[re, im\] \[1/s\] (`crate::inverse::zeros`), which size the stable inverse's
    /// windows (SPEC §2).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub zeros: Option<Vec<[f64; 2]>>,
}

/// Builds the report for `scene` and its `model`.
pub fn report(scene: &Scene, model: &Model) -> Report {
    let n = model.elements;
    let c = model.configuration();
    let mut terms = Terms::default();
    link_terms(model, &mut terms);
    load_terms(model, &mut terms);
    let boundary = boundary(model, &mut terms);
    if model.geometric_stiffening() {
        terms.include("geometric stiffening: axial foreshortening ½∫(∂w/∂σ)² in the link-2 kinematics (M dense, 6 Gauss points per element)".into());
    } else {
        terms.leave_out(
            "geometric stiffening",
            "link2.geometric_stiffening = false: the paper's linear beam",
        );
    }
    let mut tasks = tasks(scene);
    let zeros = zeros(scene, model, &mut tasks);
    Report {
        scene: scene.source.clone(),
        configuration: c.name().to_string(),
        elements: n,
        dofs: model.dofs(),
        coordinates: model.dof_names(),
        element_length: (n > 0).then(|| model.element_length()),
        boundary,
        hub: (c.joint2() == JointKind::Prismatic).then_some(scene.robot.link2.hub.name()),
        included: terms.included,
        left_out: terms.left_out,
        tasks,
        zeros,
    }
}

/// The terms of a report, in the order they are found: those included and those left out.
#[derive(Default)]
struct Terms {
    included: Vec<String>,
    left_out: Vec<LeftOut>,
}

impl Terms {
    /// A term the model includes.
    fn include(&mut self, term: String) {
        self.included.push(term);
    }

    /// A term the model leaves out, and why.
    fn leave_out(&mut self, term: &str, reason: &str) {
        self.left_out.push(LeftOut {
            term: term.into(),
            reason: reason.into(),
        });
    }
}

/// The links' terms: link 1's rigid rod, link 2's elements (or its rigid rod), M and C·Q̇.
fn link_terms(model: &Model, terms: &mut Terms) {
    let n = model.elements;
    terms.include(match model.configuration().joint1() {
        JointKind::Prismatic => format!(
            "link 1: rigid rod, T1 = ½·m1·ḋ1² (m1 = {} kg, translating at α0 = {} rad)",
            model.m1, model.geometry.alpha0
        ),
        JointKind::Revolute => format!(
            "link 1: rigid rod, T1 = ½·(m1·L1²/3)·θ̇1² (m1 = {} kg, {LINK1_POINTS}-point Gauss, exact)",
            model.m1
        ),
    });
    if n > 0 {
        terms.include(format!(
            "link 2: {n} Euler–Bernoulli elements, T2 = ½∫m2|ṙ|²ds by {LINK2_POINTS}-point Gauss–Legendre per element (exact for the degree-6 integrand)"
        ));
        terms.include(format!(
            "elastic coordinates u1…u{} (cubic Hermite), K by AD of the strain energy (E·I = {} N·m²)",
            2 * n + 2,
            model.ei
        ));
        terms
            .include("M(Q) = ∂²T/∂Q̇² and C·Q̇ (eq. 3) by num-dual automatic differentiation".into());
    } else {
        terms.include("link 2: rigid rod (T2 = ½∫m2|ṙ|²ds with u ≡ 0)".into());
        terms.include(
            "M(q) and C·q̇ of the rigid robot by num-dual automatic differentiation".into(),
        );
        terms.leave_out("elastic coordinates", "elements = 0: the rigid robot");
        terms.leave_out("stiffness K", "elements = 0: no elastic coordinates");
    }
}

/// The payload, the damping and gravity: each included, or left out with why.
fn load_terms(model: &Model, terms: &mut Terms) {
    match model.payload {
        Some(mt) => terms.include(format!("payload: point mass mt = {mt} kg at the tip")),
        None => terms.leave_out("payload", "no [payload] (or mass 0)"),
    }
    match model.damping {
        Some(d) => terms.include(damping_line(model, d)),
        None => terms.leave_out("damping", "no [damping] (or α = β = 0)"),
    }
    match model.gravity {
        Some(g) => terms.include(format!("gravity ({}, {}) m/s²", g[0], g[1])),
        None => terms.leave_out("gravity", "no gravity key: motion in the horizontal plane"),
    }
}

/// The boundary condition of link 2, with the moving hub's terms (a P joint 2) or why there
/// is none.
fn boundary(model: &Model, terms: &mut Terms) -> String {
    let n = model.elements;
    match model.configuration().joint2() {
        JointKind::Revolute => {
            terms.leave_out(
                "moving boundary (hub capture and release)",
                "R joint 2: link 2 is clamped at O2",
            );
            if n > 0 {
                "clamped root: u1 = u2 = 0".to_string()
            } else {
                "rigid link 2".to_string()
            }
        }
        JointKind::Prismatic => {
            if let Some(d_min) = model.min_free_length() {
                terms.include(format!("moving hub, aligned (link2.hub = \"aligned\"): the {n} elements cover the free part d2 (length d2/{n} each) and move with it, the clamp exactly at the hub; the material flowing through the hub in T and P; elastic coordinates clamped below d2 = {d_min} m (0.01·L2)"));
                "rigid hub at s_h = L2 − d2, elements aligned with it (node 0 at the hub)"
                    .to_string()
            } else if n > 0 {
                terms.include("moving hub: nodes with s_k ≤ L2 − d2 clamped, the set changing with d2 (time-dependent boundary condition)".into());
                "rigid hub at s_h = L2 − d2: nodes inside it clamped (link2.hub = \"nodes\", the paper's)".to_string()
            } else {
                terms.leave_out(
                    "moving boundary (hub capture and release)",
                    "elements = 0: no elastic coordinates to clamp",
                );
                "rigid link 2 sliding through the hub".to_string()
            }
        }
    }
}

/// What the scene asks of the solvers: its trajectory, its drive, its grid.
fn tasks(scene: &Scene) -> Vec<String> {
    let mut tasks = vec![];
    if let Some(t) = &scene.trajectory {
        tasks.push(format!("trajectory: {t}"));
    }
    if let Some(d) = &scene.drive {
        tasks.push(format!("drive: {d}"));
    }
    if let Some(s) = &scene.solver {
        tasks.push(format!(
            "grid: T = {} s, m = {} steps (Δt = {} s); ε = {} m, κ = {}, cap {} iterations",
            s.duration,
            s.steps,
            s.dt(),
            s.bisection.epsilon,
            s.bisection.kappa,
            s.bisection.max_iterations
        ));
    }
    tasks
}

/// With a trajectory and `[solver]`: the zeros of the linearized tip output at the path's
/// start, \[re, im\] \[1/s\], and their line in `tasks` (or why they are not computable).
fn zeros(scene: &Scene, model: &Model, tasks: &mut Vec<String>) -> Option<Vec<[f64; 2]>> {
    let (Some(t), Some(sv)) = (&scene.trajectory, &scene.solver) else {
        return None;
    };
    let b = scene.robot.joints.branch;
    match crate::inverse::stable::windows(model, t, b, sv.duration, sv.steps) {
        Ok(w) => {
            let unstable = w.zeros.iter().filter(|z| z.re > 0.0).count();
            let slowest = w
                .zeros
                .iter()
                .filter(|z| z.re > 0.0)
                .map(|z| z.re)
                .fold(f64::INFINITY, f64::min);
            let mut line = format!(
                "tip-output zeros at t = 0: {} ({unstable} unstable",
                w.zeros.len()
            );
            if unstable > 0 {
                let _ = write!(line, ", slowest Re {} 1/s", crate::expr::Short(slowest));
            }
            let _ = write!(
                line,
                "); the stable inverse's windows from the zeros along the path: T_pre = {} s, T_post = {} s",
                crate::expr::Short(w.pre),
                crate::expr::Short(w.post)
            );
            tasks.push(line);
            Some(w.zeros.iter().map(|z| [z.re, z.im]).collect())
        }
        Err(e) => {
            tasks.push(format!("tip-output zeros at t = 0: not computable: {e}"));
            None
        }
    }
}

impl Report {
    /// The report as text, one item a line.
    pub fn to_text(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "scene: {}", self.scene);
        let _ = writeln!(s, "configuration: {}", self.configuration);
        let _ = writeln!(
            s,
            "coordinates ({}): [{}]",
            self.dofs,
            self.coordinates.join(", ")
        );
        if self.hub == Some("aligned") {
            let _ = writeln!(
                s,
                "elements: {} over the free part, of length d2/{}",
                self.elements, self.elements
            );
        } else if let Some(le) = self.element_length {
            let _ = writeln!(s, "elements: {} of length {le} m", self.elements);
        } else {
            let _ = writeln!(s, "elements: 0 (rigid robot)");
        }
        let _ = writeln!(s, "boundary: {}", self.boundary);
        if let Some(h) = self.hub {
            let _ = writeln!(s, "hub: {h}");
        }
        let _ = writeln!(s, "includes:");
        for t in &self.included {
            let _ = writeln!(s, "  + {t}");
        }
        let _ = writeln!(s, "leaves out:");
        for t in &self.left_out {
            let _ = writeln!(s, "  - {}: {}", t.term, t.reason);
        }
        for t in &self.tasks {
            let _ = writeln!(s, "{t}");
        }
        s
    }
}

/// The `check` line of the Rayleigh damping `d` (paper eq. 4): α, β, where α·M acts, and for
/// the hub-aligned link 2 that β·K acts on the rates at fixed ξ (SPEC §1).
fn damping_line(model: &Model, d: crate::model::Rayleigh) -> String {
    format!(
        "Rayleigh damping D = α·M + β·K, α = {} 1/s, β = {} s, α·M {}{}",
        d.alpha,
        d.beta,
        if d.joints {
            "on all coordinates (the paper's eq. 4)"
        } else {
            "on the elastic block only (damping.joints = false)"
        },
        if model.hub_aligned() {
            ", β·K on the elastic rates at fixed ξ = (s − s_h)/d2 (hub-aligned link 2)"
        } else {
            ""
        }
    )
}
