//! Builds the typed [`Scene`] from the TOML table, one section at a time, in the order the SPEC
//! lists them. Each level's unknown keys are refused before its values are read, so a misspelt
//! key is reported as such rather than as the required key it was meant to be.

use toml::Table;

use super::error::SceneError;
use super::reader::{Bound, Section, printable};
use super::resolved::{Initial, Scene, Solver};
use crate::integrate::settings::{Integration, Integrator};
use crate::inverse::bisection::Step4;
use crate::inverse::horizon::{PreStart, Regularization};
use crate::inverse::{bisection, horizon};
use crate::robot::{
    Branch, Configuration, Damping, Hub, JointKind, Joints, Link1, Link2, Payload, Robot,
};
use crate::trajectory::{Drive, Trajectory};

type Result<T> = std::result::Result<T, SceneError>;

/// Top-level keys and sections.
const TOP: &[&str] = &[
    "configuration",
    "link1",
    "link2",
    "payload",
    "joints",
    "damping",
    "gravity",
    "trajectory",
    "solver",
    "drive",
    "initial",
];

/// More elements than this is not a sane discretization of a slender link.
const MAX_ELEMENTS: usize = 400;
/// Largest `solver.steps`: 10⁷ rows of output is already gigabytes.
const MAX_STEPS: usize = 10_000_000;
/// Largest iteration cap or substep count.
const MAX_ITERATIONS: usize = 100_000;

pub(super) fn scene(text: &str, source: &str) -> Result<Scene> {
    let file = printable(source);
    let table: Table = text
        .parse()
        .map_err(|e: toml::de::Error| toml_error(&file, text, &e))?;
    let root = Section::root(&file, &table);
    root.allow(TOP)?;

    let robot = robot(&root)?;
    let trajectory = match root.section("trajectory")? {
        Some(s) => Some(trajectory(&s)?),
        None => None,
    };
    let solver = match root.section("solver")? {
        Some(s) => Some(solver(&s)?),
        None => None,
    };
    let drive = match root.section("drive")? {
        Some(s) => Some(drive(&s)?),
        None => None,
    };
    let initial = match root.section("initial")? {
        Some(s) => {
            s.allow(&["q", "qd"])?;
            Some(Initial {
                q: s.pair_req("q", Bound::Finite)?,
                qd: s.pair("qd", Bound::Finite)?.unwrap_or([0.0; 2]),
            })
        }
        None => None,
    };

    Ok(Scene {
        source: source.to_string(),
        robot,
        trajectory,
        solver,
        drive,
        initial,
    })
}

/// `configuration`, `[link1]`, `[link2]`, `[payload]`, `[joints]`, `[damping]`, `gravity`.
fn robot(root: &Section) -> Result<Robot> {
    let configuration = configuration(root)?;
    let link1 = link1(root)?;
    let link2 = link2(root, configuration)?;
    let payload = match root.section("payload")? {
        Some(s) => {
            s.allow(&["mass"])?;
            Some(Payload {
                mass: s.real_req("mass", Bound::NonNegative)?,
            })
        }
        None => None,
    };
    let joints = joints(root, configuration)?;
    let damping = match root.section("damping")? {
        Some(s) => Some(damping(&s)?),
        None => None,
    };
    let gravity = root.pair("gravity", Bound::Finite)?;
    Ok(Robot {
        configuration,
        link1,
        link2,
        payload,
        joints,
        damping,
        gravity,
    })
}

/// A TOML syntax error on one line, with the line and column of its span.
fn toml_error(file: &str, text: &str, e: &toml::de::Error) -> SceneError {
    let (line, column) = match e.span() {
        Some(span) => {
            let before = text.get(..span.start).unwrap_or(text);
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            (line, column)
        }
        None => (0, 0),
    };
    SceneError::Toml {
        file: file.to_string(),
        line,
        column,
        message: e.message().split_whitespace().collect::<Vec<_>>().join(" "),
    }
}

fn configuration(root: &Section) -> Result<Configuration> {
    let names: Vec<&'static str> = Configuration::ALL.iter().map(|c| c.name()).collect();
    let name = root.choice("configuration", "configuration", &names)?;
    let name = root.required("configuration", name)?;
    Configuration::from_name(name).ok_or_else(|| {
        // unreachable: `choice` only returns one of `names`
        root.bad_value("configuration", format!("unknown configuration {name:?}"))
    })
}

fn required_section<'a>(root: &Section<'a>, key: &str) -> Result<Section<'a>> {
    let s = root.section(key)?;
    root.required(key, s)
}

fn link1(root: &Section) -> Result<Link1> {
    let s = required_section(root, "link1")?;
    s.allow(&["length", "mass"])?;
    Ok(Link1 {
        length: s.real_req("length", Bound::Positive)?,
        mass: s.real_req("mass", Bound::NonNegative)?,
    })
}

fn link2(root: &Section, configuration: Configuration) -> Result<Link2> {
    let s = required_section(root, "link2")?;
    s.allow(&[
        "length",
        "mass_per_length",
        "youngs_modulus",
        "second_moment",
        "elements",
        "geometric_stiffening",
        "hub",
    ])?;
    if configuration.joint2() != JointKind::Prismatic && s.has("hub") {
        return Err(s.not_used("hub", configuration));
    }
    // SPEC §1: the hub-aligned link 2 is the default for a P joint 2; an R joint 2 has no hub.
    let hub = match s.choice("hub", "hub model", &["nodes", "aligned"])? {
        Some("aligned") => Hub::Aligned,
        Some(_) => Hub::Nodes,
        None if configuration.joint2() == JointKind::Prismatic => Hub::Aligned,
        None => Hub::Nodes,
    };
    let geometric_stiffening = s.flag("geometric_stiffening")?.unwrap_or(false);
    if geometric_stiffening && configuration.joint2() == JointKind::Prismatic {
        return Err(s.bad_value(
            "geometric_stiffening",
            "geometric stiffening with a P joint 2 (sliding link) is not implemented in this \
             version"
                .to_string(),
        ));
    }
    let youngs_modulus = s.real_req("youngs_modulus", Bound::Positive)?;
    let second_moment = s.real_req("second_moment", Bound::Positive)?;
    let ei = youngs_modulus * second_moment;
    if !(ei.is_finite() && ei > 0.0) {
        return Err(s.non_physical(
            s.key("youngs_modulus"),
            "must give, times link2.second_moment, a finite positive E·I".into(),
            ei,
        ));
    }
    Ok(Link2 {
        length: s.real_req("length", Bound::Positive)?,
        mass_per_length: s.real_req("mass_per_length", Bound::Positive)?,
        youngs_modulus,
        second_moment,
        elements: s.count_req("elements", 0, MAX_ELEMENTS)?,
        geometric_stiffening,
        hub,
    })
}

fn joints(root: &Section, configuration: Configuration) -> Result<Joints> {
    let Some(s) = root.section("joints")? else {
        return Ok(Joints::default());
    };
    s.allow(&["alpha0", "beta0", "branch"])?;
    let uses = [
        ("alpha0", configuration.uses_alpha0()),
        ("beta0", configuration.uses_beta0()),
        ("branch", configuration.uses_branch()),
    ];
    if let Some((key, _)) = uses.iter().find(|(key, used)| !used && s.has(key)) {
        return Err(s.not_used(key, configuration));
    }
    let branch = match s.choice("branch", "branch", &["positive", "negative"])? {
        Some("negative") => Branch::Negative,
        _ => Branch::Positive,
    };
    Ok(Joints {
        alpha0: s.real("alpha0", Bound::Finite)?.unwrap_or(0.0),
        beta0: s.real("beta0", Bound::Finite)?.unwrap_or(0.0),
        branch,
    })
}

/// `[damping]`: absent coefficients are 0, `joints` defaults to `true`.
fn damping(s: &Section) -> Result<Damping> {
    s.allow(&["alpha", "beta", "joints"])?;
    Ok(Damping {
        alpha: s.real("alpha", Bound::NonNegative)?.unwrap_or(0.0),
        beta: s.real("beta", Bound::NonNegative)?.unwrap_or(0.0),
        joints: s.flag("joints")?.unwrap_or(true),
    })
}

fn trajectory(s: &Section) -> Result<Trajectory> {
    const CIRCLE: &[&str] = &["center", "radius", "omega", "phase"];
    const EXPR: &[&str] = &["x", "y"];
    s.allow(&["kind", "center", "radius", "omega", "phase", "x", "y"])?;
    let kind = s.choice("kind", "trajectory kind", &["circle", "expr"])?;
    let kind = s.required("kind", kind)?;
    let (own, other) = if kind == "circle" {
        (CIRCLE, EXPR)
    } else {
        (EXPR, CIRCLE)
    };
    if let Some(key) = s.present(other).first() {
        return Err(s.bad_value(
            key,
            format!(
                "is not used by trajectory kind {kind:?} (its keys: kind, {})",
                own.join(", ")
            ),
        ));
    }
    if kind == "circle" {
        Ok(Trajectory::Circle {
            center: s.pair_req("center", Bound::Finite)?,
            radius: s.real_req("radius", Bound::Positive)?,
            omega: s.real_req("omega", Bound::Finite)?,
            phase: s.real("phase", Bound::Finite)?.unwrap_or(0.0),
        })
    } else {
        let x = s.expr_req("x")?;
        let y = s.expr_req("y")?;
        Ok(Trajectory::Expr {
            x_src: x.source().to_string(),
            y_src: y.source().to_string(),
            x,
            y,
        })
    }
}

/// `[solver]`: `duration` and `steps` required, the rest at [`Solver::new`]'s defaults.
fn solver(s: &Section) -> Result<Solver> {
    s.allow(&[
        "duration",
        "steps",
        "epsilon",
        "kappa",
        "max_iterations",
        "integrator",
        "substeps",
        "rho_inf",
        "step4",
        "horizon_continuation",
        "horizon_lambda",
        "horizon_max_iterations",
        "horizon_regularization",
        "horizon_substeps",
        "pre_actuation",
        "pre_actuation_start",
        "post_actuation",
        "stable_substeps",
        "stable_lambda",
        "stable_max_iterations",
        "rtol",
        "atol",
    ])?;
    let mut solver = Solver::new(
        s.real_req("duration", Bound::Positive)?,
        s.count_req("steps", 1, MAX_STEPS)?,
    );
    bisection_keys(s, &mut solver.bisection)?;
    integration_keys(s, &mut solver.integration)?;
    horizon_keys(s, &mut solver.horizon)?;
    let pre = window(s, "pre_actuation", solver.dt())?;
    let post = window(s, "post_actuation", solver.dt())?;
    if let Some(v) = pre {
        solver.horizon.pre_actuation = v;
    }
    let st = &mut solver.stable;
    st.pre_actuation = pre;
    st.post_actuation = post;
    st.substeps = s.count("stable_substeps", 1, MAX_ITERATIONS)?;
    if let Some(v) = s.real("stable_lambda", Bound::NonNegative)? {
        st.lambda = v;
    }
    if let Some(v) = s.count("stable_max_iterations", 1, MAX_ITERATIONS)? {
        st.max_iterations = v;
    }
    if let Some(v) = named(
        s,
        "pre_actuation_start",
        "pre-actuation start",
        PreStart::NAMED,
    )? {
        solver.horizon.pre_start = v;
    }
    Ok(solver)
}

/// `solver.epsilon`, `kappa`, `max_iterations`, `step4` into the paper's algorithm's settings.
fn bisection_keys(s: &Section, b: &mut bisection::Params) -> Result<()> {
    if let Some(v) = s.real("epsilon", Bound::Positive)? {
        b.epsilon = v;
    }
    if let Some(v) = s.real("kappa", Bound::Positive)? {
        b.kappa = v;
    }
    if let Some(v) = s.count("max_iterations", 1, MAX_ITERATIONS)? {
        b.max_iterations = v;
    }
    if let Some(v) = named(s, "step4", "step-4 reading", Step4::NAMED)? {
        b.step4 = v;
    }
    Ok(())
}

/// `solver.integrator`, `substeps`, `rho_inf`, `rtol`, `atol` into the integrator's settings.
fn integration_keys(s: &Section, i: &mut Integration) -> Result<()> {
    if let Some(v) = named(s, "integrator", "integrator", Integrator::NAMED)? {
        i.method = v;
    }
    i.substeps = s.count("substeps", 1, MAX_ITERATIONS)?;
    if let Some(v) = s.real("rho_inf", Bound::UnitInterval)? {
        i.rho_inf = v;
    }
    i.rtol = s.real("rtol", Bound::Positive)?;
    if let Some(v) = i.rtol.filter(|&v| v >= 1.0) {
        return Err(s.non_physical(s.key("rtol"), "must be < 1".to_string(), v));
    }
    if let Some(v) = s.real("atol", Bound::Positive)? {
        i.atol = v;
    }
    Ok(())
}

/// `solver.horizon_lambda`, `_max_iterations`, `_continuation`, `_regularization`,
/// `_substeps` into the whole-horizon inverse's settings.
fn horizon_keys(s: &Section, h: &mut horizon::Params) -> Result<()> {
    if let Some(v) = s.real("horizon_lambda", Bound::NonNegative)? {
        h.lambda = v;
    }
    if let Some(v) = s.count("horizon_max_iterations", 1, MAX_ITERATIONS)? {
        h.max_iterations = v;
    }
    if let Some(v) = s.count("horizon_continuation", 1, 1000)? {
        h.continuation = v;
    }
    if let Some(v) = named(
        s,
        "horizon_regularization",
        "horizon regularization",
        Regularization::NAMED,
    )? {
        h.regularization = v;
    }
    h.substeps = s.count("horizon_substeps", 1, MAX_ITERATIONS)?;
    Ok(())
}

/// A window length `key` \[s\] (T_pre or T_post), ≥ 0 and at most [`MAX_STEPS`] grid steps of
/// `dt` \[s\] (more would not fit in memory).
fn window(s: &Section, key: &str, dt: f64) -> Result<Option<f64>> {
    let v = s.real(key, Bound::NonNegative)?;
    if let Some(v) = v {
        if v / dt > MAX_STEPS as f64 {
            let most = MAX_STEPS as f64 * dt;
            return Err(s.non_physical(
                s.key(key),
                format!(
                    "must be at most {MAX_STEPS} grid steps of {} s, i.e. {} s",
                    crate::expr::Short(dt),
                    crate::expr::Short(most)
                ),
                v,
            ));
        }
    }
    Ok(v)
}

/// The value of a key that names one of `named`'s entries (an unknown name is the
/// [`Section::choice`] error listing the names), resolved to its enum.
fn named<T: Copy>(
    s: &Section,
    key: &str,
    what: &str,
    named: &[(&'static str, T)],
) -> Result<Option<T>> {
    let names: Vec<&'static str> = named.iter().map(|(n, _)| *n).collect();
    Ok(s.choice(key, what, &names)?
        .and_then(|v| named.iter().find(|(n, _)| *n == v).map(|(_, t)| *t)))
}

/// `[drive]`: forces `f1`, `f2` or motions `q1`, `q2`, both of a pair, never a mix.
fn drive(s: &Section) -> Result<Drive> {
    const FORCES: &[&str] = &["f1", "f2"];
    const MOTIONS: &[&str] = &["q1", "q2"];
    s.allow(&["f1", "f2", "q1", "q2"])?;
    let forces = s.present(FORCES);
    let motions = s.present(MOTIONS);
    match (forces.first(), motions.first()) {
        (Some(f), Some(q)) => Err(s.bad_value(
            q,
            format!(
                "cannot be combined with `{}`: a drive gives either forces f1, f2 or motions q1, q2",
                s.key(f)
            ),
        )),
        (Some(_), None) => Ok(Drive::Forces {
            f1: s.expr_req("f1")?,
            f2: s.expr_req("f2")?,
        }),
        (None, Some(_)) => Ok(Drive::Motion {
            q1: s.expr_req("q1")?,
            q2: s.expr_req("q2")?,
        }),
        (None, None) => Err(SceneError::BadValue {
            file: s.file(),
            key: s.path().to_string(),
            message: "must give either forces `f1`, `f2` or motions `q1`, `q2`".to_string(),
        }),
    }
}
