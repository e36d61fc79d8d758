//! Checkerboard sweeps on several threads (MODEL.md §4.5).
//!
//! The kernel knows no threads: it offers the cube step of the checkerboard
//! schedule ([`Engine::run_cell`]) and the means to carry one copy's
//! changes over to another ([`ChangeLog`], [`Engine::apply_change_log`]).
//! [`Threads`] runs the cubes of each colour on a rayon pool: thread 0
//! works on the caller's engine, every other thread on its own copy; after
//! each colour every copy takes over the others' changes. Cubes of one
//! colour never touch the same data, and each draws from its own stream, so
//! the result is the caller's engine after the same sweeps on one thread,
//! bit for bit, whatever the number of threads or the order the cubes ran.
//!
//! A copy costs one engine's memory per extra thread. The copies are made
//! afresh at the start of every [`Threads::run`], so whatever the caller did
//! to its engine between two calls is taken over.

use std::sync::atomic::{AtomicUsize, Ordering};

use minicell::rand_core::Rng;
use minicell::{CellPlan, CellTally, ChangeLog, EnergyTerm, Engine, Schedule};

/// A pool of threads for checkerboard sweeps.
pub struct Threads<T> {
    pool: Option<rayon::ThreadPool>,
    copies: Vec<Engine<T>>,
    logs: Vec<ChangeLog>,
    plan: CellPlan,
    tallies: Vec<CellTally>,
}

impl<T: EnergyTerm + Clone + Send + Sync> Threads<T> {
    /// A pool of `threads` threads (0: one per available core). One thread
    /// runs the sweeps on the caller's thread with no pool at all.
    pub fn new(threads: usize) -> std::result::Result<Self, rayon::ThreadPoolBuildError> {
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        let pool = if threads > 1 {
            Some(rayon::ThreadPoolBuilder::new().num_threads(threads).build()?)
        } else {
            None
        };
        Ok(Threads {
            pool,
            copies: Vec::new(),
            logs: (0..threads).map(|_| ChangeLog::new()).collect(),
            plan: CellPlan::new(),
            tallies: Vec::new(),
        })
    }

    /// The number of threads.
    pub fn threads(&self) -> usize {
        self.logs.len()
    }

    /// Runs `n` sweeps of `engine`, drawing from `rng` exactly as
    /// [`Engine::run`] does. Under the serial schedule, or with one thread,
    /// it is [`Engine::run`]; under the checkerboard schedule the cubes of
    /// each colour are shared among the threads.
    pub fn run<R: Rng + Send + ?Sized>(&mut self, engine: &mut Engine<T>, n: u64, rng: &mut R) {
        let Some(pool) = self.pool.as_ref() else {
            engine.run(n, rng);
            return;
        };
        if engine.config().moves.schedule != Schedule::Checkerboard || n == 0 {
            engine.run(n, rng);
            return;
        }
        let extra = self.logs.len() - 1;
        self.copies.clear();
        self.copies.extend((0..extra).map(|_| engine.clone()));
        let (plan, tallies, logs, copies) = (&mut self.plan, &mut self.tallies, &mut self.logs, &mut self.copies);
        pool.install(|| {
            for _ in 0..n {
                engine.plan_cell_sweep(plan, rng);
                tallies.clear();
                tallies.resize(plan.n_cells(), CellTally::default());
                for colour in 0..8 {
                    let cells = plan.colour_cells(colour);
                    if cells.is_empty() {
                        continue;
                    }
                    run_colour(engine, copies, logs, plan, cells);
                    for log in logs.iter() {
                        for &(c, t) in log.tallies() {
                            tallies[c] = t;
                        }
                    }
                }
                let tallies = &*tallies;
                rayon::scope(|s| {
                    for copy in copies.iter_mut() {
                        s.spawn(move |_| copy.finish_cell_sweep(tallies));
                    }
                    engine.finish_cell_sweep(tallies);
                });
            }
        });
    }
}

/// One colour: the threads take its cubes one at a time from a shared
/// counter, each on its own copy; then every copy applies the others' logs.
fn run_colour<T: EnergyTerm + Clone + Send + Sync>(
    engine: &mut Engine<T>,
    copies: &mut [Engine<T>],
    logs: &mut [ChangeLog],
    plan: &CellPlan,
    cells: std::ops::Range<usize>,
) {
    let next = AtomicUsize::new(cells.start);
    let work = |e: &mut Engine<T>, log: &mut ChangeLog| {
        log.clear();
        loop {
            let c = next.fetch_add(1, Ordering::Relaxed);
            if c >= cells.end {
                break;
            }
            e.run_cell(plan, c, Some(log));
        }
    };
    let (first, rest) = logs.split_first_mut().expect("one log per thread");
    rayon::scope(|s| {
        for (copy, log) in copies.iter_mut().zip(rest.iter_mut()) {
            s.spawn(|_| work(copy, log));
        }
        work(engine, first);
    });
    let logs = &*logs;
    rayon::scope(|s| {
        for (k, copy) in copies.iter_mut().enumerate() {
            s.spawn(move |_| {
                for (j, log) in logs.iter().enumerate() {
                    if j != k + 1 {
                        copy.apply_change_log(log);
                    }
                }
            });
        }
        for log in &logs[1..] {
            engine.apply_change_log(log);
        }
    });
}
