//! A long run's progress, as it reports it to the caller (a progress bar, a Python callback).

/// A long run's progress, reported as it goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Progress {
    /// `done` of `total` grid steps.
    Step {
        /// Steps done.
        done: usize,
        /// Steps in all.
        total: usize,
    },
    /// `done` of at most `total` iterations, at `cost` \[m²\].
    Iteration {
        /// Iterations done.
        done: usize,
        /// The most there can be.
        total: usize,
        /// The current cost \[m²\].
        cost: f64,
    },
}
