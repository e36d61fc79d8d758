//! `verdict.json` and the `report.md` fragment.

use std::fmt::Write as _;
use std::path::PathBuf;

use serde::Serialize;

use super::analysis::{self, Criterion, Loaded};
use super::criteria;
use super::groups::{self, Flow};
use super::phenotype::{Orientation, PhenotypeRecord};
use super::shear;
use super::stats::Verdict;
use super::Plan;

/// Wall and CPU times of a reproduction.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Timing {
    /// Phenotype runs, all seeds and calls together (s; they run in parallel).
    pub phenotype_wall_s: f64,
    /// Shear runs, all runs and calls together (core-seconds).
    pub shear_core_s: f64,
    /// Where only part of the shear sweeps kept their time (a campaign's
    /// state, whose older stretches did not): `(sweeps timed, sweeps run)`.
    pub shear_timed: Option<(u64, u64)>,
    /// Wall time of this call's shear stage (s), if it ran one.
    pub shear_wall_s: Option<f64>,
    /// Wall time of this call (s).
    pub this_call_s: f64,
}

/// Σ `wall_time_total_s` of the shear runs' `summary.json`, and, where
/// some summaries say only `timed_sweeps` of their `sweeps_done` kept their
/// time (a campaign's state with stretches of older builds), the sweeps
/// timed and run over all of them.
pub fn shear_core_seconds(plan: &Plan, l: &Loaded) -> (f64, Option<(u64, u64)>) {
    let (mut s, mut timed, mut done) = (0.0, 0, 0);
    for &k in &l.seeds {
        for c in &l.conditions {
            let p = shear::run_path(plan, &c.name, k).join("summary.json");
            let Some(v) = std::fs::read_to_string(p)
                .ok()
                .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            else {
                continue;
            };
            let num = |key: &str| v.get(key).and_then(|x| x.as_u64());
            s += v.get("wall_time_total_s").and_then(|x| x.as_f64()).unwrap_or(0.0);
            let d = num("sweeps_done").unwrap_or(0);
            done += d;
            timed += num("timed_sweeps").unwrap_or(d);
        }
    }
    (s, (timed < done).then_some((timed, done)))
}

#[derive(Serialize)]
struct PhenotypeSummary<'a> {
    seed_index: usize,
    seed: u64,
    formed: bool,
    sweeps: u64,
    exchange_rate: f64,
    exchange_used: bool,
    orientation: Orientation,
    evaluation: &'a criteria::Evaluation,
}

#[derive(Serialize)]
struct RunSummary {
    name: String,
    condition: String,
    seed_index: usize,
    frames: usize,
    sweeps: Option<u64>,
    status: Option<String>,
}

/// `verdict.json`.
#[derive(Serialize)]
pub struct VerdictFile<'a> {
    group: &'a str,
    title: &'a str,
    minicell_version: &'a str,
    git_hash: &'a str,
    command: String,
    plan: &'a Plan,
    conditions: &'a [groups::Condition],
    seeds_analysed: &'a [usize],
    phenotype_criterion: Option<String>,
    thresholds: serde_json::Value,
    phenotypes: Vec<PhenotypeSummary<'a>>,
    runs: Vec<RunSummary>,
    criteria: &'a [Criterion],
    summary: serde_json::Value,
    timing: &'a Timing,
}

/// Builds `verdict.json`.
pub fn verdict<'a>(plan: &'a Plan, l: &'a Loaded, criteria: &'a [Criterion], timing: &'a Timing) -> VerdictFile<'a> {
    let count = |v: Verdict| criteria.iter().filter(|c| c.reproduced == v).count();
    let mut runs = Vec::new();
    for &k in &l.seeds {
        for c in &l.conditions {
            let r = l.runs.get(&(c.name.clone(), k));
            runs.push(RunSummary {
                name: shear::run_name(&c.name, k),
                condition: c.name.clone(),
                seed_index: k,
                frames: r.map_or(0, |r| r.obs.len()),
                sweeps: r.and_then(|r| r.obs.last()).map(|o| o.sweep),
                status: r.and_then(|r| r.status.clone()),
            });
        }
    }
    VerdictFile {
        group: plan.group.name(),
        title: plan.group.title(),
        minicell_version: env!("CARGO_PKG_VERSION"),
        git_hash: crate::GIT_HASH,
        command: plan.command(),
        plan,
        conditions: &l.conditions,
        seeds_analysed: &l.seeds,
        phenotype_criterion: super::phenotype::phenotype_of(plan.group).map(|p| p.describe()),
        thresholds: serde_json::json!({
            "phenotype": criteria::thresholds(),
            "analysis": analysis::thresholds(),
        }),
        phenotypes: l
            .phenotypes
            .iter()
            .flatten()
            .map(|p| PhenotypeSummary {
                seed_index: p.seed_index,
                seed: p.seed,
                formed: p.formed,
                sweeps: p.sweeps,
                exchange_rate: p.exchange_rate,
                exchange_used: p.exchange_used,
                orientation: p.orientation,
                evaluation: &p.evaluation,
            })
            .collect(),
        runs,
        criteria,
        summary: serde_json::json!({
            "reproduced": count(Verdict::True),
            "not_reproduced": count(Verdict::False),
            "inconclusive": count(Verdict::Inconclusive),
            "informational": count(Verdict::NotApplicable),
        }),
        timing,
    }
}

/// Escapes a table cell.
fn cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// The values of `items` without repeats, in the order they first occur.
fn distinct(items: impl Iterator<Item = String>) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for x in items {
        if !out.contains(&x) {
            out.push(x);
        }
    }
    out
}

fn fmt_opt(x: Option<f64>, d: usize) -> String {
    x.map_or("—".into(), |v| format!("{v:.d$}"))
}

fn phenotype_row(p: &PhenotypeRecord) -> String {
    let e = &p.evaluation;
    format!(
        "| {} | {} | {} | {} | {} | {:.2} | {:.2} | {:.2} | {} | {}/{} |",
        p.seed_index,
        p.seed,
        if p.formed { "yes" } else { "**no**" },
        p.sweeps,
        if p.exchange_used {
            format!("{} / vertex / sweep", p.exchange_rate)
        } else {
            "off (paper's moves)".into()
        },
        e.frame.largest_fraction,
        e.frame.second_fraction,
        e.frame.force_fraction,
        fmt_opt(e.window.persistence, 2),
        e.streak.min(e.streak_required),
        e.streak_required
    )
}

/// The `report.md` fragment: parameters, commands, timing, the phenotype
/// table, the criteria table (measured numbers next to the paper's
/// statement) and the plots (linked as `reproduction/NAME/FILE.png`,
/// relative to `docs/`).
pub fn markdown(plan: &Plan, l: &Loaded, criteria: &[Criterion], t: &Timing, plots: &[PathBuf]) -> String {
    let g = plan.group;
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<!-- BEGIN minicell reproduce {0}: generated by `minicell reproduce` ({1}, git {2}); paste into docs/REPRODUCTION.md and copy {3}/plots/*.png to docs/reproduction/{0}/ -->",
        g.name(),
        env!("CARGO_PKG_VERSION"),
        crate::GIT_HASH,
        plan.dir.display()
    );
    let _ = writeln!(s, "### {} — `minicell reproduce {}`\n", g.title(), g.name());
    let _ = writeln!(s, "Command: `{}`\n", plan.command());
    let conds: Vec<String> = l
        .conditions
        .iter()
        .map(|c| {
            let dir = match c.flow {
                Flow::None => String::new(),
                _ => format!(", a = {}", c.shear_rate),
            };
            format!("`{}` ({}{dir})", c.name, c.label)
        })
        .collect();
    // the phenotypes' own mesh (shipped phenotypes may come from another --nshell)
    let first = l.phenotypes.iter().flatten().next();
    let nc = first.map_or(groups::scaled_proteins(g.proteins(), plan.n_vertices), |p| p.n_proteins);
    let nv = first.map_or(plan.n_vertices, |p| p.n_vertices);
    if g.has_phenotype() {
        let _ = writeln!(
            s,
            "Parameters: E_ad = {}, F = {}, N_c = {nc} of N = {} vertices, κ = {}, w = {}, c0 = {}, s = {}, l_max = {}, δz = {}; frame = {} sweeps.\n",
            g.adhesion(),
            g.active_force(),
            nv,
            groups::KAPPA,
            groups::BINDING,
            groups::C0,
            groups::STEP_SIZE,
            groups::MAX_BOND,
            groups::ADHESION_CUTOFF,
            plan.frame_sweeps
        );
        // What the phenotypes were made with, as their records say: runs
        // started from shipped phenotypes did not form them with this
        // call's budget.
        let made = |f: &dyn Fn(&PhenotypeRecord) -> String| distinct(l.phenotypes.iter().flatten().map(f));
        let exch = made(&|p| p.exchange_rate.to_string());
        let budget = made(&|p| format!("{} to {}", p.min_sweeps, p.max_sweeps));
        let _ = writeln!(
            s,
            "Phenotype stage: from the dipyramid with {}, no shear, {} sweeps, protein exchange rate {} per vertex per sweep (0 = the paper's move set). Criterion: {}.\n",
            if plan.seeded { g.seeded_description() } else { "random proteins (MODEL.md §2.2)" },
            if budget.is_empty() {
                format!("{} to {}", plan.phenotype_min_sweeps, plan.phenotype_max_sweeps)
            } else {
                budget.join("; ")
            },
            if exch.is_empty() { "—".into() } else { exch.join(", ") },
            super::phenotype::phenotype_of(g).map_or(String::new(), |p| p.describe())
        );
    } else {
        let _ = writeln!(
            s,
            "Parameters: E_ad = {}, rows a–d (N_c = 0, 50, 50, 100 scaled to N = {}; F = 0, 0, 0.5, 0), κ = {}, w = {}, c0 = {}, s = {}, l_max = {}; CoM x–y fixed; from the dipyramid (no phenotype stage); frame = {} sweeps; late means over the last {} % of the frames.\n",
            g.adhesion(),
            plan.n_vertices,
            groups::KAPPA,
            groups::BINDING,
            groups::C0,
            groups::STEP_SIZE,
            groups::MAX_BOND,
            plan.frame_sweeps,
            (g.late_fraction() * 100.0).round()
        );
    }
    let _ = writeln!(
        s,
        "Shear stage: {} sweeps ({} τ) per run, the paper's move set; conditions: {}; seeds analysed: {:?}.\n",
        plan.sweeps,
        plan.sweeps as f64 / 2000.0,
        conds.join(", "),
        l.seeds
    );
    let _ = writeln!(
        s,
        "Time: {}shear runs {:.0} core-s (sum over runs{}){}.\n",
        if g.has_phenotype() {
            format!("phenotype runs {:.0} s (sum over seeds), ", t.phenotype_wall_s)
        } else {
            "no phenotype stage, ".into()
        },
        t.shear_core_s,
        t.shear_timed.map_or(String::new(), |(timed, done)| format!(
            "; over the {timed} of {done} sweeps whose campaign stretches kept their time"
        )),
        t.shear_wall_s.map_or(String::new(), |w| format!(
            ", shear stage wall time {w:.0} s on {} jobs",
            plan.jobs
        ))
    );
    if g.has_phenotype() {
        let _ = writeln!(s, "#### Phenotypes\n");
        let _ = writeln!(
            s,
            "| seed | seed value | formed | sweeps | exchange | largest / N_c | second / N_c | \\|F_act,xy\\| / (N_c F) | polarity persistence | streak |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
        for p in l.phenotypes.iter().flatten() {
            let _ = writeln!(s, "{}", phenotype_row(p));
        }
        s.push('\n');
    }
    let _ = writeln!(s, "#### Measured criteria\n");
    let _ = writeln!(
        s,
        "| criterion | paper | test | measured (mean ± std [min, max] (n seeds)) | reproduced |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for c in criteria {
        let measured: Vec<String> = c
            .measured
            .iter()
            .map(|m| format!("{}: {} {}", m.name, m.stat.display(3), m.unit))
            .collect();
        let _ = writeln!(
            s,
            "| `{}` | {} | {} | {} | {}{} |",
            c.id,
            cell(&c.paper),
            cell(&c.rule),
            cell(&measured.join("<br>")),
            c.reproduced.word(),
            c.note.as_ref().map_or(String::new(), |n| format!(" ({})", cell(n)))
        );
    }
    s.push('\n');
    if !plots.is_empty() {
        let _ = writeln!(s, "#### Plots\n");
        for p in plots {
            let name = p
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default();
            let _ = writeln!(s, "![{name}](reproduction/{}/{name})", g.name());
        }
        s.push('\n');
    }
    let _ = writeln!(s, "<!-- END minicell reproduce {} -->", g.name());
    s
}
