//! The warm starts of generalized-α's Newton iteration: the starting Q̈_{n+1} of a step.
//!
//! A step over an interval this stepper has solved before (the inverse solvers' repeated
//! trials from one accepted state) starts from that solution — interpolated linearly in the
//! joint force between the two such solutions nearest in force — and with the Newton matrix
//! that step ended with; else extrapolation of Q̈ from the last steps of a continuing run
//! ([`Extrapolation`]); else Q̈_n. Only the starting guess: Newton converges to the same
//! tolerance.

use super::newton::NewtonMatrix;
use super::state::State;
use std::collections::VecDeque;

/// Steps remembered (solution and final Newton matrix) as predictors for a repeated step over
/// the same interval (a trial of the inverse solvers runs a few substeps; 16 covers them).
const WARM_STARTS: usize = 16;

/// A step remembered as a predictor for a repeated step over the same interval.
struct Solved {
    /// t_n \[s\] and h \[s\]: the interval.
    t: f64,
    h: f64,
    /// The joint forces it ran under.
    f: [f64; 2],
    /// Its Q̈_{n+1}.
    acc: Vec<f64>,
    /// The last Newton matrix formed inside a step over this interval, if any.
    cache: Option<NewtonMatrix>,
}

/// The end of the last step: the history of the predictor of a continuing run (unused when
/// the caller has since restarted Q̈_n, e.g. at a force jump).
struct History {
    /// t_n \[s\], where the last step ended.
    t: f64,
    /// Q̈_{n−1}, the acceleration that step started from.
    prev: Vec<f64>,
    /// h \[s\] of the step that ended at t_n.
    h: f64,
    /// The Q̈_n it returned.
    returned: Vec<f64>,
}

/// One more point of a continuing run, for the quadratic predictor.
struct Older {
    /// h \[s\] of the step that ended at t_{n−1}.
    h: f64,
    /// Q̈_{n−2}.
    acc: Vec<f64>,
}

/// The predictor of a continuing run: Q̈_{n+1} extrapolated from Q̈_n, Q̈_{n−1} (linear) or
/// also Q̈_{n−2} (quadratic, on the nodes' true spacing). Each step records which of the two
/// predicted its converged Q̈ better and the next step uses that one: the quadratic one saves
/// Newton iterations where the acceleration is smooth over the steps (C_PR at 1 ms: 2.2 → 1.5
/// iterations per step), the linear one overshoots less at kinks and coarse steps. Only the
/// starting guess: Newton converges to the same tolerance.
struct Extrapolation<'a> {
    /// h/h_n.
    ratio: f64,
    /// Lagrange weights of (Q̈_{n−2}, Q̈_{n−1}, Q̈_n) and Q̈_{n−2}.
    older: Option<([f64; 3], &'a [f64])>,
}

impl Extrapolation<'_> {
    /// Coordinate i's prediction from `s` (Q̈_n) and `prev` (Q̈_{n−1}).
    #[inline]
    fn at(&self, i: usize, s: &State, prev: &[f64], quadratic: bool) -> f64 {
        match self.older {
            Some((l, a2)) if quadratic => l[0] * a2[i] + l[1] * prev[i] + l[2] * s.acc[i],
            _ => s.acc[i] + self.ratio * (s.acc[i] - prev[i]),
        }
    }
}

/// The earlier solutions over an interval nearest in force to a step's: the base (the
/// nearest, the newest on ties), the next nearest, and the coordinate λ of the step's force
/// along the line from the next nearest through the base.
struct Warm<'a> {
    base: &'a Solved,
    before: Option<&'a Solved>,
    lambda: f64,
}

/// The step a prediction is for.
pub struct Interval<'a> {
    /// The state it starts from (t_n, Q̈_n).
    pub s: &'a State,
    /// Its length h \[s\].
    pub h: f64,
    /// The joint forces at its end \[N or N·m\].
    pub f: [f64; 2],
    /// dim Q.
    pub n: usize,
}

/// The predictor's memory: the continuing run's history and the steps solved before.
#[derive(Default)]
pub struct Predictor {
    history: Option<History>,
    older: Option<Older>,
    /// Whether the quadratic extrapolation predicted the last step's Q̈ better than the linear
    /// one (the predictor of the next step; docs of [`Extrapolation`]).
    quadratic: bool,
    /// The last [`WARM_STARTS`] steps: predictors for repeated steps.
    solved: VecDeque<Solved>,
    /// Storage of the oldest remembered step's Q̈_{n+1}, reused for the next step's iterate.
    spare: Vec<f64>,
}

impl Predictor {
    /// Forgets the continuing run (after a change of the free set or a restart).
    pub fn reset(&mut self) {
        self.history = None;
        self.older = None;
        self.quadratic = false;
    }

    /// Storage for the next step's iterate.
    pub fn buffer(&mut self) -> Vec<f64> {
        std::mem::take(&mut self.spare)
    }

    /// The history, if the run continues from `s` (the caller has not restarted Q̈_n).
    fn continuing(&self, s: &State, n: usize) -> Option<&History> {
        self.history
            .as_ref()
            .filter(|x| x.t == s.t && x.prev.len() == n && x.returned == s.acc)
    }

    /// Writes the starting Q̈_{n+1} of the step `at` into `acc1` on the `free` coordinates;
    /// returns the Newton matrix last formed over the same interval, to start with, if any.
    pub fn predict(&self, at: &Interval, free: &[usize], acc1: &mut [f64]) -> Option<NewtonMatrix> {
        let s = at.s;
        if let Some(w) = self.warm(at) {
            for &i in free {
                acc1[i] = match w.before {
                    Some(a) if w.lambda != 0.0 => {
                        w.base.acc[i] + w.lambda * (w.base.acc[i] - a.acc[i])
                    }
                    _ => w.base.acc[i],
                };
            }
            // and the last Newton matrix formed over this interval (near this answer)
            return w.base.cache.clone();
        }
        if let Some(hist) = self.continuing(s, at.n) {
            let x = self.extrapolation(at.h);
            for &i in free {
                acc1[i] = x.at(i, s, &hist.prev, self.quadratic);
            }
        } else {
            for &i in free {
                acc1[i] = s.acc[i];
            }
        }
        None
    }

    /// Earlier solutions over the same interval (repeated trials, as the inverse solvers make
    /// them), interpolated linearly in the joint force along the line through the two nearest
    /// in force (the bisection's trial forces all lie on one segment F^r–F^U; the nearest is
    /// the base, the newest on ties).
    fn warm(&self, at: &Interval) -> Option<Warm<'_>> {
        let f = at.f;
        let dist = |e: &Solved| (e.f[0] - f[0]).hypot(e.f[1] - f[1]);
        let (mut newest, mut before): (Option<&Solved>, Option<&Solved>) = (None, None);
        for e in self
            .solved
            .iter()
            .rev()
            .filter(|e| e.t == at.s.t && e.h == at.h && e.acc.len() == at.n)
        {
            match newest {
                Some(b) if dist(e) >= dist(b) => {
                    if before.is_none_or(|a| dist(e) < dist(a)) {
                        before = Some(e);
                    }
                }
                _ => {
                    before = newest;
                    newest = Some(e);
                }
            }
        }
        newest.map(|b| {
            let lambda = before.map_or(0.0, |a| {
                let d = [b.f[0] - a.f[0], b.f[1] - a.f[1]];
                let dd = d[0] * d[0] + d[1] * d[1];
                if dd > 0.0 {
                    ((f[0] - b.f[0]) * d[0] + (f[1] - b.f[1]) * d[1]) / dd
                } else {
                    0.0
                }
            });
            Warm {
                base: b,
                before,
                lambda,
            }
        })
    }

    /// The extrapolation of Q̈ to t_n + `h` from the history of a continuing run.
    fn extrapolation(&self, h: f64) -> Extrapolation<'_> {
        let hp = self.history.as_ref().map_or(h, |x| x.h);
        let older = self
            .older
            .as_ref()
            .filter(|o| {
                self.history
                    .as_ref()
                    .is_some_and(|x| o.acc.len() == x.prev.len())
            })
            .map(|o| {
                // Lagrange weights at τ = h on the nodes −hp − hq, −hp, 0
                let (t0, t1, t) = (-hp - o.h, -hp, h);
                let l0 = (t - t1) * t / ((t0 - t1) * t0);
                let l1 = (t - t0) * t / ((t1 - t0) * t1);
                let l2 = (t - t0) * (t - t1) / (t0 * t1);
                ([l0, l1, l2], o.acc.as_slice())
            });
        Extrapolation {
            ratio: h / hp,
            older,
        }
    }

    /// Records the step `at` that returned `out` with the converged iterate `acc1` (its free
    /// entries) and the Newton matrix `matrix` to remember for its interval.
    pub fn record(
        &mut self,
        at: &Interval,
        free: &[usize],
        out: &State,
        acc1: Vec<f64>,
        matrix: Option<NewtonMatrix>,
    ) {
        self.choose_order(at, free, &acc1);
        self.advance_history(at, out);
        if self.solved.len() >= WARM_STARTS {
            if let Some(oldest) = self.solved.pop_front() {
                self.spare = oldest.acc;
            }
        }
        self.solved.push_back(Solved {
            t: at.s.t,
            h: at.h,
            f: at.f,
            acc: acc1,
            cache: matrix,
        });
    }

    /// Whether the quadratic or the linear extrapolation predicted `acc1` better (the next
    /// step's predictor), if the step continued the run.
    fn choose_order(&mut self, at: &Interval, free: &[usize], acc1: &[f64]) {
        let s = at.s;
        if let Some(hist) = self.continuing(s, at.n) {
            let x = self.extrapolation(at.h);
            let (mut lin, mut quad) = (0.0f64, 0.0f64);
            for &i in free {
                lin = lin.max((acc1[i] - x.at(i, s, &hist.prev, false)).abs());
                quad = quad.max((acc1[i] - x.at(i, s, &hist.prev, true)).abs());
            }
            self.quadratic = x.older.is_some() && quad < lin;
        }
    }

    /// Moves the history on to the end of the step `at`, which returned `out`.
    fn advance_history(&mut self, at: &Interval, out: &State) {
        let s = at.s;
        match &mut self.history {
            Some(hist) => {
                if hist.t == s.t && hist.returned == s.acc {
                    let o = self.older.get_or_insert_with(|| Older {
                        h: 0.0,
                        acc: Vec::new(),
                    });
                    o.h = hist.h;
                    o.acc.clone_from(&hist.prev);
                } else {
                    self.older = None;
                    self.quadratic = false;
                }
                hist.t = out.t;
                hist.prev.clone_from(&s.acc);
                hist.h = at.h;
                hist.returned.clone_from(&out.acc);
            }
            None => {
                self.history = Some(History {
                    t: out.t,
                    prev: s.acc.clone(),
                    h: at.h,
                    returned: out.acc.clone(),
                })
            }
        }
    }
}
