//! The clock a solve's time budget runs on, and a stopwatch reading it
//! cheaply.

use std::time::{Duration, Instant};

/// The clock a solve's time budget runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BudgetClock {
    /// Wall-clock time: a latency cap for real-time callers.
    #[default]
    Wall,
    /// CPU time of the calling thread: the solver's own work, unaffected
    /// by other processes on a loaded machine (benchmarks).
    Thread,
}

/// CPU time used by the calling thread so far.
pub fn thread_cpu_time() -> Duration {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    Duration::new(t.tv_sec.max(0) as u64, t.tv_nsec.clamp(0, 999_999_999) as u32)
}

/// Elapsed time on a [`BudgetClock`].
#[derive(Debug, Clone, Copy)]
pub(super) struct Stopwatch {
    clock: BudgetClock,
    wall: Instant,
    cpu: Duration,
}

impl Stopwatch {
    pub(super) fn start(clock: BudgetClock) -> Stopwatch {
        let cpu = if clock == BudgetClock::Thread { thread_cpu_time() } else { Duration::ZERO };
        Stopwatch { clock, wall: Instant::now(), cpu }
    }

    /// True once `budget` has run out. CPU time never exceeds wall time,
    /// so the (costly) thread clock is read only after the wall clock says
    /// the budget may be spent.
    pub(super) fn spent(&self, budget: Duration) -> bool {
        let wall = self.wall.elapsed();
        match self.clock {
            BudgetClock::Wall => wall >= budget,
            BudgetClock::Thread => wall >= budget && thread_cpu_time().saturating_sub(self.cpu) >= budget,
        }
    }
}
