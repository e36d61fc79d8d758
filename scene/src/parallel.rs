//! Checkerboard sweeps on several threads (MODEL.md §4.5).
//!
//! The kernel knows no threads: it offers the cube step of the checkerboard
//! schedule ([`Engine::run_cell`]) and the means to carry one copy's
//! changes over to another ([`ChangeLog`], [`Engine::apply_change_log`]).
//! [`Threads`] runs the cubes of each colour on `T` threads: thread 0 works
//! on the caller's engine, every other thread on its own copy; after each
//! colour every copy takes over the others' changes. Cubes of one colour
//! never touch the same data, and each draws from its own stream, so the
//! result is the caller's engine after the same sweeps on one thread, bit
//! for bit, whatever the number of threads or the order the cubes ran.
//!
//! **Why not a task pool.** A sweep has 18 points where every thread waits
//! for the others (per colour: the cubes done, the logs applied; the plan;
//! the end). A first version spawned each colour's work on a rayon pool,
//! whose idle workers go to sleep between colours, so that every one of
//! those points cost a wake-up through the operating system. The threads
//! here stay awake for a whole [`Threads::run_while`] call and meet at a
//! spinning barrier (they yield to the operating system after a few
//! thousand spins, so an oversubscribed machine still makes progress). On
//! the project's 2-core VM the two versions could not be told apart beyond
//! its noise (docs/PERFORMANCE.md §5.3); the spinning one needs no pool
//! crate. Threads are only worth it on cores nothing else uses.
//!
//! A copy costs one engine's memory per extra thread. The copies are made
//! afresh at the start of every [`Threads::run`] or [`Threads::run_while`],
//! so whatever the caller did to its engine between two calls is taken
//! over.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{RwLock, RwLockReadGuard, RwLockWriteGuard};

use minicell::rand_core::Rng;
use minicell::{CellPlan, CellTally, ChangeLog, EnergyTerm, Engine, Schedule};

/// Threads for checkerboard sweeps.
pub struct Threads<T> {
    threads: usize,
    copies: Vec<Engine<T>>,
    plan: CellPlan,
    logs: Vec<ChangeLog>,
    tallies: Vec<CellTally>,
}

impl<T: EnergyTerm + Clone + Send + Sync> Threads<T> {
    /// `threads` threads (0: one per available core); one thread runs the
    /// sweeps on the caller's thread alone.
    pub fn new(threads: usize) -> Self {
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |n| n.get())
        } else {
            threads
        };
        Threads {
            threads,
            copies: Vec::new(),
            plan: CellPlan::new(),
            logs: Vec::new(),
            tallies: Vec::new(),
        }
    }

    /// The number of threads.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// Runs `n` sweeps of `engine`, drawing from `rng` exactly as
    /// [`Engine::run`] does. Under the serial schedule, or with one thread,
    /// it is [`Engine::run`]; under the checkerboard schedule the cubes of
    /// each colour are shared among the threads.
    pub fn run<R: Rng + ?Sized>(&mut self, engine: &mut Engine<T>, n: u64, rng: &mut R) {
        self.run_while(engine, n, rng, |_| true);
    }

    /// [`Self::run`] that asks `more` after every sweep whether to go on
    /// (a host's progress display and interrupt check); returns the sweeps
    /// made. The copies are taken once per call, so a host that stops for
    /// its outputs every few thousand sweeps pays for them once per stop.
    ///
    /// # Panics
    /// If a thread cannot be started, or a sweep panics on any thread.
    pub fn run_while<R, F>(&mut self, engine: &mut Engine<T>, n: u64, rng: &mut R, mut more: F) -> u64
    where
        R: Rng + ?Sized,
        F: FnMut(&Engine<T>) -> bool,
    {
        if self.threads == 1 || engine.config().moves.schedule != Schedule::Checkerboard {
            for k in 0..n {
                engine.sweep(rng);
                if !more(engine) {
                    return k + 1;
                }
            }
            return n;
        }
        if n == 0 {
            return 0;
        }
        self.copies.clear();
        self.copies.extend((1..self.threads).map(|_| engine.clone()));
        let shared = Shared {
            plan: RwLock::new(std::mem::take(&mut self.plan)),
            logs: (0..self.threads)
                .map(|k| RwLock::new(self.logs.get_mut(k).map(std::mem::take).unwrap_or_default()))
                .collect(),
            tallies: RwLock::new(std::mem::take(&mut self.tallies)),
            barrier: Barrier::new(self.threads),
            stop: AtomicBool::new(false),
        };
        let mut done = 0;
        std::thread::scope(|s| {
            for (k, copy) in self.copies.iter_mut().enumerate() {
                let shared = &shared;
                std::thread::Builder::new()
                    .name(format!("minicell-cubes-{}", k + 1))
                    .spawn_scoped(s, move || {
                        let _guard = PoisonOnPanic(&shared.barrier);
                        while shared.wait_for_plan() {
                            shared.sweep_share(k + 1, copy);
                        }
                    })
                    .unwrap_or_else(|e| panic!("cannot start a checkerboard thread: {e}"));
            }
            let _guard = PoisonOnPanic(&shared.barrier);
            loop {
                {
                    let mut plan = write(&shared.plan);
                    engine.plan_cell_sweep(&mut plan, rng);
                    let mut tallies = write(&shared.tallies);
                    tallies.clear();
                    tallies.resize(plan.n_cells(), CellTally::default());
                }
                if !shared.wait_for_plan() {
                    break;
                }
                shared.sweep_share(0, engine);
                done += 1;
                // asked after every sweep, the last one too, as the serial path does
                let go_on = more(engine);
                if done == n || !go_on {
                    shared.stop.store(true, Ordering::Relaxed);
                    shared.wait_for_plan();
                    break;
                }
            }
        });
        self.plan = shared.plan.into_inner().unwrap_or_else(|e| e.into_inner());
        self.tallies = shared.tallies.into_inner().unwrap_or_else(|e| e.into_inner());
        self.logs = shared
            .logs
            .into_iter()
            .map(|l| l.into_inner().unwrap_or_else(|e| e.into_inner()))
            .collect();
        done
    }
}

/// What the threads of one call share.
struct Shared {
    plan: RwLock<CellPlan>,
    logs: Vec<RwLock<ChangeLog>>,
    tallies: RwLock<Vec<CellTally>>,
    barrier: Barrier,
    stop: AtomicBool,
}

impl Shared {
    /// Waits until thread 0 has planned the next sweep; false when there is
    /// none.
    fn wait_for_plan(&self) -> bool {
        self.barrier.wait();
        !self.stop.load(Ordering::Relaxed)
    }

    /// Thread `k`'s part of one sweep on its copy `e`.
    fn sweep_share<T: EnergyTerm>(&self, k: usize, e: &mut Engine<T>) {
        {
            let plan = read(&self.plan);
            for colour in 0..8 {
                let cells = plan.colour_cells(colour);
                if cells.is_empty() {
                    continue;
                }
                {
                    let mut log = write(&self.logs[k]);
                    log.clear();
                    for c in share(&plan, cells, k, self.logs.len()) {
                        e.run_cell(&plan, c, Some(&mut log));
                    }
                }
                self.barrier.wait();
                for (j, log) in self.logs.iter().enumerate() {
                    if j != k {
                        e.apply_change_log(&read(log));
                    }
                }
                if k == 0 {
                    let mut tallies = write(&self.tallies);
                    for log in &self.logs {
                        for &(c, t) in read(log).tallies() {
                            tallies[c] = t;
                        }
                    }
                }
                self.barrier.wait();
            }
        }
        e.finish_cell_sweep(read(&self.tallies).iter());
    }
}

/// Thread `k`'s cubes of the range `cells`: a contiguous run holding its
/// share (1/`t`) of the range's vertices. Contiguous, because consecutive
/// cubes of a colour are neighbours in space and share the data around
/// them in the thread's cache (dealing the cubes out one by one made each
/// cube 1.5× dearer with two threads); by vertices, because a cube's work
/// is proportional to them.
fn share(plan: &CellPlan, cells: std::ops::Range<usize>, k: usize, t: usize) -> std::ops::Range<usize> {
    let total: usize = cells.clone().map(|c| plan.cell_vertices(c).len()).sum();
    let (lo, hi) = (total * k / t, total * (k + 1) / t);
    let (mut start, mut end, mut seen) = (cells.end, cells.end, 0);
    for c in cells.clone() {
        // a cube goes to the thread whose share holds its first vertex
        if seen >= lo && start == cells.end {
            start = c;
        }
        if seen >= hi {
            end = c;
            break;
        }
        seen += plan.cell_vertices(c).len();
    }
    start.min(end)..end
}

fn read<X>(l: &RwLock<X>) -> RwLockReadGuard<'_, X> {
    l.read().unwrap_or_else(|e| e.into_inner())
}

fn write<X>(l: &RwLock<X>) -> RwLockWriteGuard<'_, X> {
    l.write().unwrap_or_else(|e| e.into_inner())
}

/// A barrier whose waiters spin (then yield): the threads of a sweep meet
/// every few hundred microseconds, faster than an operating system wakes a
/// sleeping thread.
struct Barrier {
    n: usize,
    count: AtomicUsize,
    generation: AtomicUsize,
    poisoned: AtomicBool,
}

impl Barrier {
    fn new(n: usize) -> Self {
        Barrier {
            n,
            count: AtomicUsize::new(0),
            generation: AtomicUsize::new(0),
            poisoned: AtomicBool::new(false),
        }
    }

    fn wait(&self) {
        let g = self.generation.load(Ordering::Acquire);
        if self.count.fetch_add(1, Ordering::AcqRel) + 1 == self.n {
            self.count.store(0, Ordering::Relaxed);
            self.generation.fetch_add(1, Ordering::Release);
            return;
        }
        let mut spins = 0u32;
        while self.generation.load(Ordering::Acquire) == g {
            assert!(
                !self.poisoned.load(Ordering::Relaxed),
                "another checkerboard thread panicked"
            );
            if spins < 4000 {
                spins += 1;
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
    }
}

/// Marks the barrier when its thread unwinds, so that the others stop
/// waiting for it and the panic reaches the caller.
struct PoisonOnPanic<'a>(&'a Barrier);

impl Drop for PoisonOnPanic<'_> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            self.0.poisoned.store(true, Ordering::Relaxed);
        }
    }
}
