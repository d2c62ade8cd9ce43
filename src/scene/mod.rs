//! Scene files (SPEC §3): the robot, its trajectory or drive, and the solver settings, in TOML.
//!
//! A scene states only what it uses. Reading one checks every key: an unknown key, a key the
//! configuration does not use (β0 in a PR scene), a missing required key, a value of the wrong
//! type or a non-physical value is a [`SceneError`] whose one-line message names the file and
//! the full dotted key. TOML integers are accepted wherever a real number is expected.
//!
//! Units are SI throughout: m, kg, s, rad, N, N·m.
//!
//! # Defaults
//!
//! | key | default when absent |
//! |---|---|
//! | `link2.geometric_stiffening` | `false` (the paper's linear beam) |
//! | `link2.hub` | `"aligned"` (elements over the free part, moving with it; P joint 2 only; `"nodes"`: the paper's node clamp) |
//! | `joints` (section), `joints.alpha0`, `joints.beta0` | 0 rad |
//! | `joints.branch` | `"positive"` |
//! | `damping.alpha`, `damping.beta` | 0 (when `[damping]` is present; absent section: no damping) |
//! | `damping.joints` | `true` (α·M over all coordinates, the paper's eq. 4) |
//! | `trajectory.phase` | 0 rad |
//! | `solver.epsilon` | 1e-6 m |
//! | `solver.kappa` | 3 |
//! | `solver.max_iterations` | 60 |
//! | `solver.integrator` | `"generalized-alpha"` (`"dopri5"`: explicit, with `solver.rtol` 1e-10 and `solver.atol` 1e-12) |
//! | `solver.substeps` | absent: generalized-α's steps are chosen by accuracy (`crate::integrate::control`), the explicit method takes 1 (its own control runs inside) |
//! | `solver.rtol` | generalized-α: [`Integration::DEFAULT_RTOL`](crate::integrate::settings::Integration::DEFAULT_RTOL) = 1e-3 (the local error per second of run relative to the running peak elastic deflection, `crate::integrate::control`); `"dopri5"`: 1e-10 |
//! | `solver.rho_inf` | 0.9 |
//! | `solver.step4` | `"rigid-delta"` |
//! | `solver.horizon_lambda` | λ = 1e-5 (`--solver horizon`: weight of the force penalty, relative to the reach and the RMS rigid force; see `crate::inverse::horizon`) |
//! | `solver.horizon_regularization` | `"smooth"` (penalty on F_j − F_{j−1}; `"rigid"`: on F − F^r) |
//! | `solver.horizon_substeps` | the larger of the automatic substeps and ⌈Δt / 0.25 ms⌉ (`--solver horizon`: the generalized-α substeps per grid step its forces are computed and self-checked with; replay them with `flexlink simulate --substeps K`) |
//! | `solver.horizon_max_iterations` | 30 (Levenberg–Marquardt iterations of `--solver horizon`) |
//! | `solver.horizon_continuation` | 1 (W, 1 ≤ W ≤ 1000: `--solver horizon` first solves the prefixes \[0, j·T/W\], j < W; 1 = none) |
//! | `solver.pre_actuation` | `--solver stable`: from the zeros (`crate::inverse::stable::windows`); `--solver horizon`: 0 s (T_pre: forces act from −T_pre, rounded up to whole steps) |
//! | `solver.post_actuation` | from the zeros (T_post: `--solver stable`'s forces go on to T + T_post, rounded up to whole steps) |
//! | `solver.stable_substeps` | the larger of the automatic substeps and ⌈Δt / 0.5 ms⌉ (`--solver stable`'s generalized-α substeps per grid step) |
//! | `solver.stable_lambda` | λ = 1e-7 (`--solver stable`: weight of the force-increment penalty) |
//! | `solver.stable_max_iterations` | 30 (`--solver stable`'s iteration cap) |
//! | `solver.pre_actuation_start` | `"path"` (on the rigid motion along the trajectory continued back to −T_pre; `"rest"`: at rest at the start pose) |
//! | `initial.qd` | [0, 0] |
//!
//! `solver.duration` and `solver.steps` are required whenever `[solver]` is present. The
//! settings are grouped as they are used — [`Integration`](crate::integrate::settings::Integration), [`crate::inverse::bisection::Params`], [`crate::inverse::horizon::Params`],
//! [`crate::inverse::stable::Params`] —
//! and every name is resolved to its enum when the scene is read.

mod error;
mod reader;
mod resolved;
mod sections;

use std::path::Path;

pub use error::SceneError;
pub use resolved::{Initial, Scene, Solver};

impl Scene {
    /// Reads and checks the scene file at `path`; errors name the path as given.
    ///
    /// # Errors
    /// [`SceneError::Io`] if the file cannot be read, else as [`Scene::from_str`].
    pub fn from_file(path: &Path) -> Result<Scene, SceneError> {
        let source = path.display().to_string();
        let bytes = std::fs::read(path).map_err(|e| SceneError::Io {
            file: reader::printable(&source),
            message: e.to_string(),
        })?;
        let text = reader::decode(bytes, &source)?;
        Scene::from_str(&text, &source)
    }

    /// Reads and checks a scene from its TOML `text`; `source` names it in every error
    /// (a path, or a name such as `"<stdin>"`).
    ///
    /// # Errors
    /// A [`SceneError`] naming `source` and the dotted key for the first problem found: TOML
    /// syntax, unknown keys (checked first, level by level), missing required keys, wrong
    /// types, keys the configuration does not use, non-physical values, bad expressions.
    #[allow(clippy::should_implement_trait)] // takes the source name too, so not `FromStr`
    pub fn from_str(text: &str, source: &str) -> Result<Scene, SceneError> {
        sections::scene(text, source)
    }
}
