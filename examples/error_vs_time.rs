//! Error against run time (docs/PERFORMANCE.md §3): statistical error, discretisation error
//! and numerical drift, each written as CSV for `docs/perf/plot.py`.
//!
//! ```text
//! cargo run --release --example error_vs_time -- stat  SCENE EQUIL SWEEPS EVERY OUTDIR [NSHELL]
//! cargo run --release --example error_vs_time -- disc  OUTDIR
//! cargo run --release --example error_vs_time -- drift SCENE NSHELL SWEEPS OUTDIR
//! cargo run --release --example error_vs_time -- speed OUT.csv SECONDS REPEATS SCENE[:NSHELL[:RELAX[:SCHEDULE]]]...
//! cargo run --release --example error_vs_time -- termcost OUT.csv REPEATS
//! cargo run --release --example error_vs_time -- analyse SERIES.csv SCENE DISCARD OUTDIR N
//! cargo run --release --example error_vs_time -- campaign OBS.csv DISCARD OUTDIR LABEL SWEEPS_PER_S N
//! cargo run --release --example error_vs_time -- trials SCENE RELAX NV NF [NSHELL]
//! cargo run --release --example error_vs_time -- schedules OUT.csv SCENE NSHELL EQUIL SWEEPS EVERY SEEDS [coherent|interleaved|checkerboard]
//! ```
//!
//! SCENE: `none`, `bending`, `adhered`, `adhered_shear`, `polar`, `polar_shear`
//! (MODEL.md §9 parameters; N = 1447 at the default nshell 17).
//!
//! * `stat`: SCENE is `adhered` (protein-free, κ = 20, E_ad = 0.5) or
//!   `polar` (N_c = 50, c0 = 1, w = 1, F = 2, E_ad = 3), N = 1447 (or the
//!   dipyramid of NSHELL, with the file names suffixed `_nNSHELL`). After
//!   EQUIL sweeps (not timed) it runs SWEEPS production sweeps and samples
//!   W_b, W_ad, the adhered area A_ad and the CoM speed every EVERY sweeps.
//!   Writes `stat_SCENE_series.csv` (the time series with wall-clock time),
//!   `stat_SCENE_blocking.csv` (Flyvbjerg–Petersen blocking curves of the full
//!   run) and `stat_SCENE_sem_vs_time.csv` (standard error and τ_int of
//!   prefixes of the run against the wall-clock time of the prefix).
//! * `disc`: icospheres of frequency f with the radius chosen so that the
//!   shortest bond is 1.02 (all bonds then lie in [1.02, 1.50]); W_b of the sphere against 8πκ and of a c0 sphere
//!   against ½κ(2/R − c0)²·4πR², next to the measured cost per sweep of a
//!   bending-only engine on that mesh. Writes `disc.csv`.
//! * `drift`: |energy_sum − (E(now) − E(start))| at log-spaced sweep counts.
//!   Writes `drift_SCENE_nNSHELL.csv`.
//! * `speed`: ms per sweep (wall and thread CPU time) of several cases timed
//!   round-robin (SCHEDULE `reference`, the default, `coherent`: flips in
//!   storage order and the mesh renumbered along a Hilbert curve at the start
//!   and every 100 sweeps, or `interleaved`: the same with the flips made
//!   between the vertex trials); `termcost`: ns per vertex-move / flip evaluation of the
//!   same proposals on one mesh with different term sets; `trials`: a fixed
//!   number of trials, for callgrind; `analyse`: redo the `stat` analysis on
//!   a written series after dropping a leading fraction; `hints` and `isa`:
//!   pairs of batches on one engine with the cache hints off and on, or on
//!   the portable and the x86-64-v3 copy of the trial code; `campaign`: the
//!   same on a long run's `observables.csv` (one row per frame). See
//!   `docs/PERFORMANCE.md` for the exact commands and results.
//! * `schedules`: the reference and the coherent schedule compared on the
//!   equilibrium means of W_b, area, volume and the acceptances, SEEDS
//!   independent runs each (mean over seeds ± the standard error of the
//!   seed means).
use minicell::active_force::ActiveForce;
use minicell::adhesion::Adhesion;
use minicell::bending::Bending;
use minicell::binding::Binding;
use minicell::rand_core::SeedableRng;
use minicell::rand_xoshiro::Xoshiro256PlusPlus;
use minicell::shear::Shear;
use minicell::stats::blocking;
use minicell::{builder, vec3, Constraints, EnergyTerm, Engine, EngineConfig, Mesh};
use std::fmt::Write as _;
use std::time::Instant;

type Terms = (
    Option<Bending>,
    Option<Binding>,
    Option<ActiveForce>,
    Option<Adhesion>,
    Option<Shear>,
);

/// Sweeps per time unit τ (std-runner's `SWEEPS_PER_TAU`).
const SWEEPS_PER_TAU: u64 = 2000;
const KAPPA: f64 = 20.0;

fn scene_engine(scene: &str, nshell: usize, seed: u64) -> (Engine<Terms>, Xoshiro256PlusPlus, f64) {
    scene_engine_with(scene, nshell, seed, None)
}

/// `coherent`: the cache-friendly schedule with this flip order (flips in
/// storage order, plain or interleaved with the vertex trials; the mesh
/// renumbered along a Hilbert curve at the start and every 100 sweeps).
fn scene_engine_with(
    scene: &str,
    nshell: usize,
    seed: u64,
    coherent: Option<minicell::FlipOrder>,
) -> (Engine<Terms>, Xoshiro256PlusPlus, f64) {
    let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
    let mut mesh = builder::dipyramid(nshell).unwrap();
    let z_ad = builder::dipyramid_bottom(nshell);
    let np = (50.0 * mesh.n_vertices() as f64 / 1447.0).round().max(1.0) as usize;
    let polar = scene.starts_with("polar");
    if polar {
        mesh.place_random_proteins(np, 1.0, &mut rng).unwrap();
    }
    let shear = scene.ends_with("_shear");
    let e_ad = match scene {
        "adhered" | "adhered_shear" => Some(0.5),
        "polar" | "polar_shear" => Some(3.0),
        "bending" | "none" => None,
        _ => panic!("unknown scene {scene} (none | bending | adhered[_shear] | polar[_shear])"),
    };
    let terms: Terms = (
        (scene != "none").then(|| Bending::new(KAPPA).unwrap()),
        polar.then(|| Binding::new(1.0).unwrap()),
        polar.then(|| ActiveForce::new(2.0).unwrap()),
        e_ad.map(|s| Adhesion::new(s, z_ad, 1.0).unwrap()),
        shear.then(|| Shear::new(0.01, 0.0, vec3(1.0, 0.0, 0.0), z_ad).unwrap()),
    );
    let mut config = EngineConfig {
        constraints: Constraints {
            wall: Some(z_ad),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    if let Some(order) = coherent {
        config.moves.flip_order = order;
        config.renumber_every = 100;
    }
    let mut e = Engine::new(mesh, terms, config).unwrap();
    if coherent.is_some() {
        e.renumber_spatially();
    }
    (e, rng, z_ad)
}

fn conservative_total<T: EnergyTerm>(e: &Engine<T>) -> f64 {
    let mut s = 0.0;
    e.terms().for_each_total(e.mesh(), &mut |_, t| s += t);
    s
}

fn adhered_area(mesh: &Mesh, z_ad: f64) -> f64 {
    (0..mesh.n_vertices())
        .filter(|&i| (0.0..1.0).contains(&(mesh.position(i).z - z_ad)))
        .map(|i| mesh.vertex_geometry(i).area)
        .sum()
}

fn write(path: &str, s: &str) {
    std::fs::write(path, s).unwrap_or_else(|e| panic!("{path}: {e}"));
    eprintln!("wrote {path}");
}

/// Log-spaced sweep counts 1, 2, 5 × 10^k up to `max` (and `max` itself).
fn log_points(max: u64) -> Vec<u64> {
    let mut v = Vec::new();
    let mut d = 1000;
    while d <= max {
        for m in [1, 2, 5] {
            if m * d <= max {
                v.push(m * d);
            }
        }
        d *= 10;
    }
    if v.last() != Some(&max) {
        v.push(max);
    }
    v
}

fn stat(args: &[String]) {
    let scene = args[0].as_str();
    let equil: u64 = args[1].parse().unwrap();
    let sweeps: u64 = args[2].parse().unwrap();
    let every: u64 = args[3].parse().unwrap();
    let dir = &args[4];
    let nshell: usize = args.get(5).map_or(17, |s| s.parse().unwrap());
    let label = if nshell == 17 {
        scene.to_string()
    } else {
        format!("{scene}_n{nshell}")
    };
    let scene = label.as_str();
    let (mut e, mut rng, z_ad) = scene_engine(scene.split("_n").next().unwrap(), nshell, 7);
    let t0 = Instant::now();
    e.run(equil, &mut rng);
    let t_equil = t0.elapsed().as_secs_f64();
    eprintln!("{scene}: {equil} equilibration sweeps in {t_equil:.1} s");
    // CoM speed over one τ (2000 sweeps), as the runner measures it per frame.
    let lag = (SWEEPS_PER_TAU / every).max(1) as usize;
    let n_samples = (sweeps / every) as usize;
    let mut series: [Vec<f64>; 4] = Default::default();
    let mut wall: Vec<f64> = Vec::with_capacity(n_samples);
    let mut coms: Vec<[f64; 2]> = Vec::with_capacity(n_samples);
    let mut csv = String::from("sweep,wall_s,W_b,W_ad,A_ad,v_cm\n");
    let t1 = Instant::now();
    for s in 0..n_samples {
        e.run(every, &mut rng);
        let m = e.mesh();
        let wb = e.terms().0.as_ref().and_then(|t| t.total(m)).unwrap_or(0.0);
        let wad = e.terms().3.as_ref().and_then(|t| t.total(m)).unwrap_or(0.0);
        let aad = adhered_area(m, z_ad);
        let c = m.center_of_mass();
        coms.push([c.x, c.y]);
        let v = (s >= lag).then(|| {
            let p = coms[s - lag];
            ((c.x - p[0]).powi(2) + (c.y - p[1]).powi(2)).sqrt() / ((lag as u64 * every) as f64 / SWEEPS_PER_TAU as f64)
        });
        let t = t1.elapsed().as_secs_f64();
        wall.push(t);
        series[0].push(wb);
        series[1].push(wad);
        series[2].push(aad);
        if let Some(v) = v {
            series[3].push(v);
        }
        writeln!(
            csv,
            "{},{t:.6},{wb:.6},{wad:.6},{aad:.6},{}",
            (s as u64 + 1) * every,
            v.map_or(String::new(), |v| format!("{v:.6}"))
        )
        .unwrap();
    }
    let total = t1.elapsed().as_secs_f64();
    let s_per_sweep = total / sweeps as f64;
    eprintln!(
        "{scene}: {sweeps} production sweeps in {total:.1} s ({:.4} ms/sweep incl. sampling)",
        1e3 * s_per_sweep
    );
    write(&format!("{dir}/stat_{scene}_series.csv"), &csv);

    analyse(
        scene,
        dir,
        &series,
        &wall,
        every,
        s_per_sweep,
        &format!("equil {equil} sweeps, production {sweeps} sweeps"),
        e.mesh().n_vertices(),
    );
}

/// Blocking analysis of the four series; writes the blocking curves, the
/// SEM/τ_int of prefixes against wall-clock time, and a summary.
#[allow(clippy::too_many_arguments)]
fn analyse(
    scene: &str,
    dir: &str,
    series: &[Vec<f64>; 4],
    wall: &[f64],
    every: u64,
    s_per_sweep: f64,
    what: &str,
    n_vertices: usize,
) {
    let names = ["W_b", "W_ad", "A_ad", "v_cm"];
    let n_samples = wall.len();
    let mut bl = String::from("observable,block_samples,block_sweeps,n_blocks,sem,sem_err\n");
    let mut sv = String::from("observable,samples,sweeps,wall_s,mean,sem,converged,tau_int_sweeps,tau_int_s\n");
    let mut summary = String::new();
    for (k, name) in names.iter().enumerate() {
        let x = &series[k];
        for l in blocking(x, 32).levels {
            writeln!(
                bl,
                "{name},{},{},{},{:.6e},{:.6e}",
                l.block,
                l.block as u64 * every,
                l.n_blocks,
                l.err,
                l.err_err
            )
            .unwrap();
        }
        let offset = n_samples - x.len(); // v_cm starts `lag` samples late
        let mut len = x.len();
        let mut rows = Vec::new();
        while len >= 64 {
            let p = &x[..len];
            // the error from the levels with at least 32 blocks; the naive
            // variance for τ_int
            let b = blocking(p, 32);
            let (sem, conv) = (b.err, b.converged);
            let var = b.naive_err * b.naive_err * len as f64;
            let mean = b.mean;
            let tau_samples = len as f64 * sem * sem / (2.0 * var);
            let tau_sweeps = tau_samples * every as f64;
            let t = wall[offset + len - 1];
            rows.push(format!(
                "{name},{len},{},{t:.4},{mean:.6},{sem:.6e},{conv},{tau_sweeps:.1},{:.4}",
                (offset + len) as u64 * every,
                tau_sweeps * s_per_sweep
            ));
            if len == x.len() {
                writeln!(
                    summary,
                    "{scene} {name}: mean {mean:.4} ± {sem:.4} (plateau {}), tau_int = {tau_sweeps:.0} sweeps = {:.2} s",
                    if conv { "reached" } else { "NOT reached" },
                    tau_sweeps * s_per_sweep
                )
                .unwrap();
            }
            len = (len as f64 / 2f64.sqrt()) as usize;
        }
        rows.reverse();
        for r in rows {
            sv.push_str(&r);
            sv.push('\n');
        }
    }
    write(&format!("{dir}/stat_{scene}_blocking.csv"), &bl);
    write(&format!("{dir}/stat_{scene}_sem_vs_time.csv"), &sv);
    let head = format!(
        "# {scene}: N = {n_vertices}, {what}, sample every {every}, {:.4} ms/sweep\n",
        1e3 * s_per_sweep
    );
    write(&format!("{dir}/stat_{scene}_summary.txt"), &(head + &summary));
    print!("{summary}");
}

/// The kept rows' values of column `c`, for [`analyse`], which lines the
/// series up at their ends: leading values that are not finite numbers
/// (v_cm has none in a run's first frame) are dropped, and one after the
/// first finite value is refused, because dropping it would shift every
/// earlier sample by a frame.
fn column(file: &str, name: &str, rows: &[Vec<&str>], c: usize, first_row: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(rows.len());
    for (k, r) in rows.iter().enumerate() {
        match r.get(c).and_then(|v| v.parse::<f64>().ok()).filter(|x| x.is_finite()) {
            Some(x) => out.push(x),
            None if out.is_empty() => {}
            None => panic!(
                "{file}: row {} of the data: column {name} is {:?} after finite values; a gap would shift the series' time axis",
                first_row + k + 1,
                r.get(c).copied().unwrap_or("")
            ),
        }
    }
    out
}

/// `analyse SERIES.csv SCENE DISCARD OUTDIR N`: the analysis of `stat` on a
/// written series, dropping the first DISCARD fraction of it as further
/// equilibration (wall-clock time restarts at the first kept sample).
fn analyse_file(args: &[String]) {
    let text = std::fs::read_to_string(&args[0]).unwrap();
    let scene = format!("{}_from{}", args[1], args[2]);
    let discard: f64 = args[2].parse().unwrap();
    let n_vertices: usize = args[4].parse().unwrap();
    let rows: Vec<Vec<&str>> = text.lines().skip(1).map(|l| l.split(',').collect()).collect();
    let skip = (discard * rows.len() as f64) as usize;
    let kept = &rows[skip..];
    let every = rows[1][0].parse::<u64>().unwrap() - rows[0][0].parse::<u64>().unwrap();
    let t0: f64 = if skip > 0 {
        rows[skip - 1][1].parse().unwrap()
    } else {
        0.0
    };
    let wall: Vec<f64> = kept.iter().map(|r| r[1].parse::<f64>().unwrap() - t0).collect();
    let names = ["W_b", "W_ad", "A_ad", "v_cm"];
    let series: [Vec<f64>; 4] = core::array::from_fn(|k| column(&args[0], names[k], kept, 2 + k, skip));
    let s_per_sweep = wall[wall.len() - 1] / (kept.len() as u64 * every) as f64;
    let what = format!(
        "analysis of {} after discarding the first {:.0} % ({} sweeps)",
        args[0],
        100.0 * discard,
        skip as u64 * every
    );
    analyse(&scene, &args[3], &series, &wall, every, s_per_sweep, &what, n_vertices);
}

/// `campaign OBS.csv DISCARD OUTDIR LABEL SWEEPS_PER_S N`: the `stat`
/// analysis of a long run's `observables.csv` as the runner writes it (one
/// row per frame; `minicell campaign GROUP --stage analyze` rebuilds it from
/// the committed state under `WORK/from-state/shear/runs/RUN/`), after
/// dropping the leading fraction DISCARD. The run's rows carry no wall
/// time, so the time axis is the sweep count at the run's measured speed
/// SWEEPS_PER_S (from `--stage status`).
fn campaign_file(args: &[String]) {
    let text = std::fs::read_to_string(&args[0]).unwrap_or_else(|e| panic!("{}: {e}", args[0]));
    let discard: f64 = args[1].parse().expect("DISCARD: a fraction in [0, 1)");
    let (dir, label) = (&args[2], &args[3]);
    let rate: f64 = args[4].parse().expect("SWEEPS_PER_S: a positive number");
    let n_vertices: usize = args[5].parse().expect("N: the number of vertices");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .unwrap_or_else(|| panic!("{}: no column {name}", args[0]))
    };
    let names = ["w_b", "w_ad", "adhered_area", "vcm"];
    let (c_sweep, cols) = (col("sweep"), names.map(col));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let skip = (discard * rows.len() as f64) as usize;
    let kept = &rows[skip..];
    let sweep = |r: &Vec<&str>| r[c_sweep].parse::<u64>().unwrap();
    let every = sweep(&kept[1]) - sweep(&kept[0]);
    let s0 = sweep(&kept[0]) - every;
    let wall: Vec<f64> = kept.iter().map(|r| (sweep(r) - s0) as f64 / rate).collect();
    let series: [Vec<f64>; 4] = core::array::from_fn(|k| column(&args[0], names[k], kept, cols[k], skip));
    let what = format!(
        "analysis of {} (one row per {every} sweeps) after discarding the first {:.0} % ({} sweeps), time at {rate} sweeps/s",
        args[0],
        100.0 * discard,
        s0 + every
    );
    analyse(label, dir, &series, &wall, every, 1.0 / rate, &what, n_vertices);
}

fn disc(args: &[String]) {
    let dir = &args[0];
    let mut csv = String::from(
        "f,N,R,min_bond,max_bond,valid,W_b,rel_err_sphere,c0,W_b_c0,continuum_c0,rel_err_c0,timed_mesh,timed_N,ms_per_sweep,us_per_vertex_sweep\n",
    );
    let bending = Bending::new(KAPPA).unwrap();
    let w_sphere = 8.0 * std::f64::consts::PI * KAPPA;
    for f in [3usize, 4, 6, 8, 12, 17, 24, 34, 48, 68, 96] {
        // First guess: mean bond ≈ R · 1.1071 / f · 1.05 ≈ 1.2 (1.1071 rad:
        // the icosahedron's edge angle); rescaled below.
        let mut r = 1.2 * f as f64 / (1.1071 * 1.05);
        let mut mesh = builder::icosphere(f, r).unwrap();
        let (lo, hi) = mesh.bond_length_range();
        let mean = mesh
            .bonds()
            .iter()
            .map(|b| (mesh.position(b[0] as usize) - mesh.position(b[1] as usize)).norm())
            .sum::<f64>()
            / mesh.n_bonds() as f64;
        // Rescale so that the shortest bond is 1.02 (the projected
        // icosphere's bonds spread by a factor ≈ 1.47, so the longest is
        // ≈ 1.5 < 1.7): a valid MC mesh.
        let _ = mean;
        r *= 1.02 / lo;
        mesh = builder::icosphere(f, r).unwrap();
        let (lo2, hi2) = mesh.bond_length_range();
        let _ = (lo, hi);
        let n = mesh.n_vertices();
        let wb = bending.total(&mesh).unwrap();
        let c0 = 1.0;
        let mut m1 = mesh.clone();
        for i in 0..n {
            m1.set_protein(i, Some(c0));
        }
        let wb_c0 = bending.total(&m1).unwrap();
        let cont = 0.5 * KAPPA * (2.0 / r - c0).powi(2) * 4.0 * std::f64::consts::PI * r * r;
        // Cost per sweep: bending-only engine on this mesh if it is valid,
        // otherwise on a dipyramid of similar N.
        let (kind, engine) = match Engine::new(mesh.clone(), bending, EngineConfig::default()) {
            Ok(e) => ("icosphere", e),
            Err(_) => {
                let nshell = ((n as f64 - 2.0) / 5.0).sqrt().round() as usize;
                (
                    "dipyramid",
                    Engine::new(builder::dipyramid(nshell).unwrap(), bending, EngineConfig::default()).unwrap(),
                )
            }
        };
        let mut e = engine;
        let tn = e.mesh().n_vertices();
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(3);
        e.run(2, &mut rng);
        let reps = ((2.0e5 / tn as f64).ceil() as u64).clamp(2, 200);
        let t = Instant::now();
        e.run(reps, &mut rng);
        let ms = 1e3 * t.elapsed().as_secs_f64() / reps as f64;
        let valid = kind == "icosphere";
        writeln!(
            csv,
            "{f},{n},{r:.4},{lo2:.4},{hi2:.4},{valid},{wb:.6},{:.6e},{c0},{wb_c0:.6},{cont:.6},{:.6e},{kind},{tn},{ms:.5},{:.5}",
            (wb - w_sphere) / w_sphere,
            (wb_c0 - cont) / cont,
            1e3 * ms / tn as f64
        )
        .unwrap();
        eprintln!("f={f} N={n} R={r:.2} bonds [{lo2:.3},{hi2:.3}] valid={valid} W_b={wb:.3} c0: {wb_c0:.2} vs {cont:.2}; {ms:.3} ms/sweep ({kind} N={tn})");
    }
    write(&format!("{dir}/disc.csv"), &csv);
}

fn drift(args: &[String]) {
    let scene = args[0].as_str();
    let nshell: usize = args[1].parse().unwrap();
    let sweeps: u64 = args[2].parse().unwrap();
    let dir = &args[3];
    let (mut e, mut rng, _) = scene_engine(scene, nshell, 11);
    let e0 = conservative_total(&e);
    let mut csv = String::from("N,sweeps,wall_s,energy_sum,total_change,abs_drift,rel_drift\n");
    let t = Instant::now();
    let mut done = 0;
    for p in log_points(sweeps) {
        e.run(p - done, &mut rng);
        done = p;
        let now = conservative_total(&e);
        let d = (e.energy_sum() - (now - e0)).abs();
        let w = t.elapsed().as_secs_f64();
        writeln!(
            csv,
            "{},{p},{w:.3},{:.9e},{:.9e},{d:.3e},{:.3e}",
            e.mesh().n_vertices(),
            e.energy_sum(),
            now - e0,
            d / now.abs()
        )
        .unwrap();
        eprintln!(
            "{scene} N={} after {p} sweeps ({w:.1} s): drift {d:.3e} (E = {now:.3})",
            e.mesh().n_vertices()
        );
    }
    e.check_invariants().unwrap();
    write(&format!("{dir}/drift_{scene}_n{nshell}.csv"), &csv);
}

/// CPU time of this thread (ns) from `/proc/thread-self/schedstat`: robust
/// against other processes time-sharing the cores (wall time is not).
fn thread_cpu_ns() -> u64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse().ok()))
        .unwrap_or(0)
}

/// `speed OUT.csv SECONDS REPEATS SCENE[:NSHELL[:RELAX]]...`: ms per sweep
/// (wall and thread CPU time) of each case, measured round-robin so that a
/// change of machine load hits every case alike; per case the minimum and
/// the median over the repeats. Each case first runs RELAX untimed sweeps
/// (default 300) from the dipyramid start: the flip acceptance of a fresh
/// dipyramid is ~10× below its relaxed value (0.3 % after 20 sweeps, 3.5 %
/// after 300 at N = 1447), so comparing sizes after a few sweeps compares
/// unlike states. The flip and vertex acceptance of the timed sweeps go
/// into the CSV.
fn speed(args: &[String]) {
    let out = &args[0];
    let secs: f64 = args[1].parse().unwrap();
    let repeats: usize = args[2].parse().unwrap();
    let mut cases = Vec::new();
    // `ISA=portable` times the baseline copy of the trial code (the
    // default is the widest this CPU has, `Engine::isa`).
    let isa = std::env::var("ISA")
        .ok()
        .map(|name| minicell::Isa::from_name(&name).expect("ISA: portable or x86-64-v3"));
    for c in &args[3..] {
        let (mut e, rng, batch) = timing_case(c, secs);
        if let Some(isa) = isa {
            e.set_isa(isa).unwrap();
        }
        eprintln!("{c}: trials on {}", e.isa());
        cases.push((c.clone(), e, rng, batch, Vec::new(), Vec::new()));
    }
    for rep in 0..repeats {
        for (name, e, rng, batch, wall, cpu) in cases.iter_mut() {
            let c0 = thread_cpu_ns();
            let t = Instant::now();
            e.run(*batch, rng);
            let w = t.elapsed().as_secs_f64() * 1e3 / *batch as f64;
            let c = (thread_cpu_ns() - c0) as f64 * 1e-6 / *batch as f64;
            wall.push(w);
            cpu.push(c);
            eprintln!("rep {rep} {name}: wall {w:.4} ms/sweep, cpu {c:.4} ms/sweep ({batch} sweeps)");
        }
    }
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    let mut csv = String::from("case,N,sweeps_per_rep,repeats,wall_ms_min,wall_ms_median,cpu_ms_min,cpu_ms_median,cpu_us_per_vertex_median,sweeps_per_s_cpu_median,vertex_acceptance,flip_acceptance\n");
    let med = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v[v.len() / 2]
    };
    for (name, e, _, batch, wall, cpu) in cases.iter_mut() {
        let n = e.mesh().n_vertices();
        let (wm, cm) = (med(wall), med(cpu));
        let st = e.stats();
        writeln!(
            csv,
            "{name},{n},{batch},{repeats},{:.5},{wm:.5},{:.5},{cm:.5},{:.5},{:.1},{:.4},{:.4}",
            wall[0],
            cpu[0],
            1e3 * cm / n as f64,
            1e3 / cm,
            st.vertex.acceptance(),
            st.flip.acceptance()
        )
        .unwrap();
    }
    print!("{csv}");
    eprintln!("loadavg at end: {load}");
    write(out, &csv);
}

/// One case of `speed` or `hints`, `SCENE[:NSHELL[:RELAX[:SCHEDULE]]]`:
/// its engine after RELAX untimed sweeps (default 300) from the dipyramid,
/// the stream, and the number of sweeps that take about `secs` of CPU time.
fn timing_case(case: &str, secs: f64) -> (Engine<Terms>, Xoshiro256PlusPlus, u64) {
    let mut parts = case.split(':');
    let scene = parts.next().unwrap();
    let nshell: usize = parts.next().map_or(17, |s| s.parse().unwrap());
    let relax: u64 = parts.next().map_or(300, |s| s.parse().unwrap());
    let coherent = match parts.next() {
        None | Some("reference") => None,
        Some("coherent") => Some(minicell::FlipOrder::Sequential),
        Some("interleaved") => Some(minicell::FlipOrder::Interleaved),
        Some(x) => panic!("unknown schedule {x} (reference | coherent | interleaved)"),
    };
    // As benches/kernel.rs: seed 12345.
    let (mut e, mut rng, _) = scene_engine_with(scene, nshell, 12345, coherent);
    e.run(relax, &mut rng);
    e.reset_stats();
    // Calibrate the batch size (wall clock: schedstat is only updated at
    // scheduler ticks).
    let t = Instant::now();
    e.run(2, &mut rng);
    let per = t.elapsed().as_secs_f64() / 2.0;
    (e, rng, ((secs / per).ceil() as u64).max(3))
}

/// `hints OUT.csv SECONDS REPEATS CASE...` (cases as for `speed`): thread
/// CPU ms per sweep of each case with the cache hints off and on
/// ([`Engine::set_cache_hints`]), in pairs of batches of about SECONDS on
/// the same engine, the order within a pair alternating from repeat to
/// repeat. Both halves of a pair run on the same trajectory (a hint changes
/// no bit) within seconds of each other, so a pair's ratio cancels most of
/// the host's drift; the CSV gives per case the minimum of each and the
/// median and range of the pairs' ratios off/on.
fn hints(args: &[String]) {
    paired(args, ["hints off", "hints on "], |e, on| e.set_cache_hints(on));
}

/// `isa OUT.csv SECONDS REPEATS CASE...`: as `hints`, the two halves of a
/// pair on the portable and the x86-64-v3 copy of the trial code
/// ([`Engine::set_isa`]; the same bits on either, so again one trajectory).
fn isa(args: &[String]) {
    assert!(minicell::Isa::X86_64V3.supported(), "this CPU lacks x86-64-v3");
    paired(args, ["portable ", "x86-64-v3"], |e, on| {
        e.set_isa(if on {
            minicell::Isa::X86_64V3
        } else {
            minicell::Isa::Portable
        })
        .unwrap()
    });
}

/// The paired timing of `hints` and `isa`: `set(engine, on)` switches
/// between the two settings, `labels` name them (off, on) in the log.
fn paired(args: &[String], labels: [&str; 2], set: impl Fn(&mut Engine<Terms>, bool)) {
    let out = &args[0];
    let secs: f64 = args[1].parse().unwrap();
    let repeats: usize = args[2].parse().unwrap();
    let mut csv = String::from("case,N,sweeps_per_batch,pairs,cpu_ms_min_off,cpu_ms_min_on,ratio_off_on_median,ratio_min,ratio_max,ratio_of_minima\n");
    for c in &args[3..] {
        let (mut e, mut rng, batch) = timing_case(c, secs);
        let mut times = [Vec::new(), Vec::new()];
        for rep in 0..repeats {
            for k in 0..2 {
                let on = (k + rep) % 2 == 1;
                set(&mut e, on);
                let c0 = thread_cpu_ns();
                e.run(batch, &mut rng);
                let ms = (thread_cpu_ns() - c0) as f64 * 1e-6 / batch as f64;
                times[on as usize].push(ms);
                eprintln!(
                    "rep {rep} {c} {}: cpu {ms:.4} ms/sweep ({batch} sweeps)",
                    labels[on as usize]
                );
            }
        }
        let mut ratios: Vec<f64> = times[0].iter().zip(&times[1]).map(|(a, b)| a / b).collect();
        ratios.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let min = |v: &[f64]| v.iter().copied().fold(f64::INFINITY, f64::min);
        let (off, on) = (min(&times[0]), min(&times[1]));
        writeln!(
            csv,
            "{c},{},{batch},{repeats},{off:.5},{on:.5},{:.4},{:.4},{:.4},{:.4}",
            e.mesh().n_vertices(),
            ratios[ratios.len() / 2],
            ratios[0],
            ratios[ratios.len() - 1],
            off / on
        )
        .unwrap();
    }
    print!("{csv}");
    eprintln!(
        "loadavg at end: {}",
        std::fs::read_to_string("/proc/loadavg").unwrap_or_default()
    );
    write(out, &csv);
}

/// A term set's engine with its vertex-move and flip timings.
type Timed<'a> = (&'a str, Engine<Terms>, Vec<f64>, Vec<f64>);

/// `termcost OUT.csv REPEATS`: the marginal cost of each term. One relaxed
/// polar-scene mesh (N = 1447, 50 proteins, adhered) is priced by engines
/// that differ only in their term set, on the same fixed list of 2¹⁶
/// vertex-move and 2¹⁶ bond-flip proposals (`evaluate_*`: nothing is
/// accepted, so every engine does exactly the same geometry work). ns per
/// proposal, thread CPU time, median over round-robin repeats.
fn termcost(args: &[String]) {
    let out = &args[0];
    let repeats: usize = args[1].parse().unwrap();
    let (mut e, mut rng, z_ad) = scene_engine("polar_shear", 17, 12345);
    e.run(2000, &mut rng);
    let mesh = e.mesh().clone();
    let n = mesh.n_vertices();
    let nb = mesh.n_bonds();
    const K: usize = 1 << 16;
    let moves: Vec<(usize, minicell::Vec3)> = (0..K)
        .map(|_| {
            (
                minicell::math::uniform_index(&mut rng, n),
                e.propose_displacement(&mut rng),
            )
        })
        .collect();
    let flips: Vec<usize> = (0..K).map(|_| minicell::math::uniform_index(&mut rng, nb)).collect();
    let sets: [(&str, [bool; 5]); 12] = [
        ("none", [false; 5]),
        ("bending", [true, false, false, false, false]),
        ("binding", [false, true, false, false, false]),
        ("active", [false, false, true, false, false]),
        ("adhesion", [false, false, false, true, false]),
        ("shear", [false, false, false, false, true]),
        ("all", [true; 5]),
        ("scene:bending_only", [true, false, false, false, false]),
        ("scene:adhered", [true, false, false, true, false]),
        ("scene:adhered_shear", [true, false, false, true, true]),
        ("scene:polar", [true, true, true, true, false]),
        ("scene:polar_shear", [true; 5]),
    ];
    let config = EngineConfig {
        constraints: Constraints {
            wall: Some(z_ad),
            ..Constraints::default()
        },
        ..EngineConfig::default()
    };
    let mut engines: Vec<Timed<'_>> = sets
        .iter()
        .map(|(name, on)| {
            let t: Terms = (
                on[0].then(|| Bending::new(KAPPA).unwrap()),
                on[1].then(|| Binding::new(1.0).unwrap()),
                on[2].then(|| ActiveForce::new(2.0).unwrap()),
                on[3].then(|| Adhesion::new(3.0, z_ad, 1.0).unwrap()),
                on[4].then(|| Shear::new(0.01, 0.0, vec3(1.0, 0.0, 0.0), z_ad).unwrap()),
            );
            (
                *name,
                Engine::new(mesh.clone(), t, config).unwrap(),
                Vec::new(),
                Vec::new(),
            )
        })
        .collect();
    let mut sink = 0.0;
    for _ in 0..repeats {
        for (_, e, vm, fl) in engines.iter_mut() {
            let c0 = thread_cpu_ns();
            for _ in 0..8 {
                for &(i, d) in &moves {
                    let p = e.evaluate_vertex_move(i, d);
                    sink += std::hint::black_box(&p) as *const _ as usize as f64 * 0.0;
                }
            }
            let c1 = thread_cpu_ns();
            for _ in 0..8 {
                for &b in &flips {
                    let p = e.evaluate_flip(b);
                    sink += std::hint::black_box(&p) as *const _ as usize as f64 * 0.0;
                }
            }
            let c2 = thread_cpu_ns();
            vm.push((c1 - c0) as f64 / (8 * K) as f64);
            fl.push((c2 - c1) as f64 / (8 * K) as f64);
        }
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v[v.len() / 2]
    };
    let mut csv = String::from("terms,vertex_move_ns_median,vertex_move_ns_min,bond_flip_ns_median,bond_flip_ns_min\n");
    for (name, _, vm, fl) in engines.iter_mut() {
        let (a, b) = (med(vm), med(fl));
        writeln!(csv, "{name},{a:.1},{:.1},{b:.1},{:.1}", vm[0], fl[0]).unwrap();
    }
    let _ = std::hint::black_box(sink);
    print!("{csv}");
    write(out, &csv);
}

/// `trials SCENE RELAX NV NF`: RELAX sweeps, then NV vertex-move trials
/// (sequential vertices) and NF bond-flip trials — for callgrind: the
/// difference of two runs divided by NV (or NF) is the instruction count of
/// one trial.
fn trials(args: &[String]) {
    let nshell = args.get(4).map_or(17, |s| s.parse().unwrap());
    let (mut e, mut rng, _) = scene_engine(&args[0], nshell, 12345);
    let relax: u64 = args[1].parse().unwrap();
    let nv: usize = args[2].parse().unwrap();
    let nf: usize = args[3].parse().unwrap();
    e.run(relax, &mut rng);
    e.reset_stats();
    let n = e.mesh().n_vertices();
    let nb = e.mesh().n_bonds();
    let mut acc = [0usize; 2];
    let t0 = Instant::now();
    for t in 0..nv {
        let d = e.propose_displacement(&mut rng);
        acc[0] += matches!(e.try_vertex_move(t % n, d, &mut rng), minicell::Outcome::Accepted) as usize;
    }
    let t1 = Instant::now();
    for _ in 0..nf {
        let b = minicell::math::uniform_index(&mut rng, nb);
        acc[1] += matches!(e.try_flip(b, &mut rng), minicell::Outcome::Accepted) as usize;
    }
    let t2 = Instant::now();
    let per = |d: std::time::Duration, k: usize| 1e9 * d.as_secs_f64() / k.max(1) as f64;
    println!(
        "{} vertex trials ({} accepted, {:.1} ns each), {} flip trials ({} accepted, {} valid, {} stopped by the degree cap, {:.1} ns each)",
        nv,
        acc[0],
        per(t1 - t0, nv),
        nf,
        acc[1],
        nf as u64 - e.stats().flip.invalid,
        e.stats().flip_degree_cap,
        per(t2 - t1, nf)
    );
}

/// `schedules`: the reference and the coherent schedule on the same scene
/// and start, each from its own seeds, compared on the equilibrium means of
/// W_b, total area, volume and the two acceptances (blocking standard
/// errors of each run, then the mean over seeds with the scatter of the seed
/// means as its error). Writes one CSV row per schedule and observable. An
/// optional 8th argument `interleaved` compares the interleaved variant of
/// the coherent schedule instead.
fn schedules(args: &[String]) {
    let out = &args[0];
    let scene = args[1].as_str();
    let nshell: usize = args[2].parse().unwrap();
    let equil: u64 = args[3].parse().unwrap();
    let sweeps: u64 = args[4].parse().unwrap();
    let every: u64 = args[5].parse().unwrap();
    let seeds: u64 = args[6].parse().unwrap();
    let (other, label) = match args.get(7).map(String::as_str) {
        None | Some("coherent") => (Some(minicell::FlipOrder::Sequential), "coherent"),
        Some("interleaved") => (Some(minicell::FlipOrder::Interleaved), "interleaved"),
        // the paper's orders under the checkerboard schedule
        Some("checkerboard") => (None, "checkerboard"),
        Some(x) => panic!("unknown schedule {x} (coherent | interleaved | checkerboard)"),
    };
    let names = ["W_b", "area", "volume", "vertex_acceptance", "flip_acceptance"];
    let mut csv = String::from("schedule,observable,mean,sem,seeds,sweeps_per_seed\n");
    let mut table: Vec<[(f64, f64); 5]> = Vec::new();
    for coherent in [false, true] {
        let mut per_seed: Vec<[f64; 5]> = Vec::new();
        for seed in 0..seeds {
            let (mut e, mut rng, _) = scene_engine_with(scene, nshell, 1000 + seed, other.filter(|_| coherent));
            if coherent && other.is_none() {
                let mut m = e.config().moves;
                m.schedule = minicell::Schedule::Checkerboard;
                e.set_moves(m).unwrap();
            }
            e.run(equil, &mut rng);
            e.reset_stats();
            let mut series: [Vec<f64>; 3] = Default::default();
            for _ in 0..sweeps / every {
                e.run(every, &mut rng);
                let m = e.mesh();
                series[0].push(e.terms().0.as_ref().and_then(|t| t.total(m)).unwrap_or(0.0));
                series[1].push(m.total_area());
                series[2].push(m.volume());
            }
            let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
            let st = e.stats();
            per_seed.push([
                mean(&series[0]),
                mean(&series[1]),
                mean(&series[2]),
                st.vertex.acceptance(),
                st.flip.acceptance(),
            ]);
            eprintln!(
                "{} seed {seed}: W_b {:.3} area {:.3} volume {:.3} acc {:.4} / {:.4}",
                if coherent { label } else { "reference" },
                per_seed.last().unwrap()[0],
                per_seed.last().unwrap()[1],
                per_seed.last().unwrap()[2],
                per_seed.last().unwrap()[3],
                per_seed.last().unwrap()[4]
            );
        }
        let k = per_seed.len() as f64;
        let mut row = [(0.0, 0.0); 5];
        for (j, r) in row.iter_mut().enumerate() {
            let m = per_seed.iter().map(|x| x[j]).sum::<f64>() / k;
            let var = per_seed.iter().map(|x| (x[j] - m).powi(2)).sum::<f64>() / (k - 1.0);
            *r = (m, (var / k).sqrt());
            writeln!(
                csv,
                "{},{},{m:.8},{:.8},{seeds},{sweeps}",
                if coherent { label } else { "reference" },
                names[j],
                r.1
            )
            .unwrap();
        }
        table.push(row);
    }
    println!("| observable | reference | {label} | difference / combined s.e. |");
    println!("|---|---|---|---|");
    for (j, name) in names.iter().enumerate() {
        let (a, b) = (table[0][j], table[1][j]);
        let z = (b.0 - a.0) / (a.1 * a.1 + b.1 * b.1).sqrt();
        println!(
            "| {name} | {:.5} ± {:.5} | {:.5} ± {:.5} | {z:+.2} |",
            a.0, a.1, b.0, b.1
        );
    }
    write(out, &csv);
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("stat") if args.len() == 6 || args.len() == 7 => stat(&args[1..]),
        Some("disc") if args.len() == 2 => disc(&args[1..]),
        Some("drift") if args.len() == 5 => drift(&args[1..]),
        Some("termcost") if args.len() == 3 => termcost(&args[1..]),
        Some("trials") if args.len() == 5 || args.len() == 6 => trials(&args[1..]),
        Some("analyse") if args.len() == 6 => analyse_file(&args[1..]),
        Some("campaign") if args.len() == 7 => campaign_file(&args[1..]),
        Some("speed") if args.len() >= 5 => speed(&args[1..]),
        Some("hints") if args.len() >= 5 => hints(&args[1..]),
        Some("isa") if args.len() >= 5 => isa(&args[1..]),
        Some("schedules") if args.len() == 8 || args.len() == 9 => schedules(&args[1..]),
        _ => {
            eprintln!("usage: error_vs_time stat SCENE EQUIL SWEEPS EVERY OUTDIR [NSHELL] | disc OUTDIR | drift SCENE NSHELL SWEEPS OUTDIR | speed OUT.csv SECONDS REPEATS SCENE[:NSHELL[:RELAX[:SCHEDULE]]]... | hints OUT.csv SECONDS REPEATS SCENE[:NSHELL[:RELAX[:SCHEDULE]]]... | isa OUT.csv SECONDS REPEATS SCENE[:NSHELL[:RELAX[:SCHEDULE]]]... | termcost OUT.csv REPEATS | analyse SERIES.csv SCENE DISCARD OUTDIR N | campaign OBS.csv DISCARD OUTDIR LABEL SWEEPS_PER_S N | trials SCENE RELAX NV NF [NSHELL] | schedules OUT.csv SCENE NSHELL EQUIL SWEEPS EVERY SEEDS [coherent|interleaved|checkerboard]");
            std::process::exit(2);
        }
    }
}
