//! The time grid of a run: T split into m equal steps Δt = T/m (SPEC §2), the one place Δt and
//! the grid times t_i are computed.

/// The grid t_i = i·T/m, i = 0…m, of a run over `duration` T \[s\] in `steps` m steps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TimeGrid {
    /// T \[s\], > 0.
    pub duration: f64,
    /// m, ≥ 1 (0 is read as 1).
    pub steps: usize,
}

impl TimeGrid {
    /// The grid of `steps` steps over `duration` \[s\].
    pub fn new(duration: f64, steps: usize) -> TimeGrid {
        TimeGrid { duration, steps }
    }

    /// Δt = T/m \[s\].
    pub fn dt(&self) -> f64 {
        self.duration / self.steps.max(1) as f64
    }

    /// t_i \[s\] for i = 0…m: i·Δt, the last exactly T.
    pub fn time(&self, i: usize) -> f64 {
        if i == self.steps {
            self.duration
        } else {
            i as f64 * self.dt()
        }
    }

    /// t_0 … t_m (m + 1 values, the last exactly T).
    pub fn times(&self) -> impl Iterator<Item = f64> + '_ {
        (0..=self.steps).map(move |i| self.time(i))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_last_time_is_exactly_the_duration() {
        // 3·(0.9/3) ≠ 0.9 in binary, yet t_m is T to the bit.
        let g = TimeGrid::new(0.9, 3);
        assert_ne!(3.0 * (0.9 / 3.0), 0.9);
        let t: Vec<f64> = g.times().collect();
        assert_eq!(t.len(), 4);
        assert_eq!(t[0], 0.0);
        assert_eq!(t[3], 0.9);
        assert_eq!(t[2], 2.0 * (0.9 / 3.0));
    }
}
