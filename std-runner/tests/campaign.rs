//! `minicell campaign`: a stretch, the committed state alone on another
//! "machine" (a new work directory), and the continuation equal bit for bit
//! to an uninterrupted campaign; the analysis from the state alone.

use std::fs;
use std::io::Read as _;
use std::path::{Path, PathBuf};

mod common;
use common::{ok, run, s, stderr_of};
use minicell_runner::observables::Observables;
use minicell_runner::reproduce::state;

fn phenotypes(group: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data/phenotypes")
        .join(group)
}

fn gunzip(p: &Path) -> Vec<u8> {
    let mut out = Vec::new();
    flate2::read::GzDecoder::new(fs::File::open(p).unwrap())
        .read_to_end(&mut out)
        .unwrap();
    out
}

/// Every row of a run's segments, in order, with one header.
fn series(state: &Path, run: &str) -> String {
    let dir = state.join(run).join("observables");
    let mut names: Vec<_> = fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    names.sort();
    let mut out = String::new();
    for (k, p) in names.iter().enumerate() {
        let text = String::from_utf8(gunzip(p)).unwrap();
        let skip = usize::from(k > 0);
        for l in text.lines().skip(skip) {
            out.push_str(l);
            out.push('\n');
        }
    }
    out
}

/// The checkpoint's state less what names the directory it ran in.
fn state_of(state: &Path, run: &str) -> serde_json::Value {
    let bytes = gunzip(&state.join(run).join("checkpoint.gz"));
    let mut v: serde_json::Value = serde_json::from_slice(&bytes[24..]).unwrap();
    let m = v.as_object_mut().unwrap();
    for k in [
        "observables_len",
        "clusters_len",
        "observables_crc",
        "clusters_crc",
        "scene_text",
        "run_id",
        "scene",
    ] {
        m.remove(k);
    }
    v
}

/// Two `verdict.json` files give every criterion the same verdict and the
/// same measured values to single precision's few parts in 10⁴ (a
/// displacement of 10⁻³ l_min read from positions of magnitude 2 loses about
/// that much; at the campaign's lengths it is 10⁻⁷).
fn same_verdicts(full: &Path, thinned: &Path, log: &str) {
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}\n{log}", p.display()))).unwrap()
    };
    let (a, b) = (read(full), read(thinned));
    let (ca, cb) = (a["criteria"].as_array().unwrap(), b["criteria"].as_array().unwrap());
    assert_eq!(ca.len(), cb.len());
    assert!(!ca.is_empty());
    let mut compared = 0;
    for (x, y) in ca.iter().zip(cb) {
        assert_eq!(x["id"], y["id"]);
        assert_eq!(x["reproduced"], y["reproduced"], "{}", x["id"]);
        for (m, n) in x["measured"]
            .as_array()
            .unwrap()
            .iter()
            .zip(y["measured"].as_array().unwrap())
        {
            let values = |m: &serde_json::Value| m["stat"]["values"].as_array().cloned().unwrap_or_default();
            assert_eq!(values(m).len(), values(n).len(), "{} {}", x["id"], m["name"]);
            for (u, v) in values(m).iter().zip(&values(n)) {
                let (Some(u), Some(v)) = (u.as_f64(), v.as_f64()) else {
                    assert_eq!(u, v, "{} {}", x["id"], m["name"]);
                    continue;
                };
                assert!(
                    (u - v).abs() <= 3e-4 * u.abs().max(v.abs()) + 1e-9,
                    "{} {}: {u} from every row at full precision, {v} from the state",
                    x["id"],
                    m["name"]
                );
                compared += 1;
            }
        }
    }
    assert!(compared > 20, "only {compared} values compared");
}

fn strs(v: &[String]) -> Vec<&str> {
    v.iter().map(String::as_str).collect()
}

/// A small campaign of `group`, one seed, in `work` with its state in
/// `state`, to `cap` sweeps in chunks of 120, frames of 60 sweeps, on
/// `jobs` threads, from the shipped phenotypes.
fn campaign(group: &str, jobs: &str, work: &Path, state: &Path, cap: &str, extra: &[&str]) -> Vec<String> {
    campaign_of(&[group], jobs, work, state, &phenotypes(group), cap, extra)
}

/// [`campaign`] of one or more groups, the phenotypes from `pheno` (with
/// several groups, `work`, `state` and `pheno` are parent directories).
fn campaign_of(
    groups: &[&str],
    jobs: &str,
    work: &Path,
    state: &Path,
    pheno: &Path,
    cap: &str,
    extra: &[&str],
) -> Vec<String> {
    let mut v: Vec<String> = std::iter::once("campaign")
        .chain(groups.iter().copied())
        .chain([
            "-o",
            s(work),
            "--state",
            s(state),
            "--from-phenotypes",
            s(pheno),
            "--cap",
            cap,
            "--chunk",
            "120",
            "--frame-sweeps",
            "60",
            "--seeds",
            "1",
            "--jobs",
            jobs,
            "-q",
        ])
        .map(|x| x.to_string())
        .collect();
    v.extend(extra.iter().map(|x| x.to_string()));
    v
}

/// [`campaign`] of the polar group on 2 threads.
fn polar_campaign(work: &Path, state: &Path, cap: &str, extra: &[&str]) -> Vec<String> {
    campaign("polar", "2", work, state, cap, extra)
}

#[test]
fn a_campaign_continued_from_its_committed_state_equals_an_uninterrupted_one() {
    let t = tempfile::tempdir().unwrap();
    let p = phenotypes("polar");
    let args = |work: &Path, state: &Path| polar_campaign(work, state, "300", &[]);
    let (wa, sa) = (t.path().join("wa"), t.path().join("sa"));
    let a = args(&wa, &sa);
    ok(&strs(&a));
    // one round; then a new work directory (another machine) continues from
    // the state alone
    let (wb, sb) = (t.path().join("wb"), t.path().join("sb"));
    let mut b = args(&wb, &sb);
    b.extend(["--rounds".into(), "1".into()]);
    ok(&strs(&b));
    // the turn of 120 sweeps ends at 200, where the engine re-sums its
    // cached geometry: the checkpoint carries no copy of the sums
    let e = &state_of(&sb, "along_seed-0")["engine"];
    assert_eq!(e["sweeps"], 200);
    assert!(
        e.get("vertex_sums").is_none() && e.get("unrefreshed_moves").is_none(),
        "{e}"
    );
    // wb stays behind on "this machine"; another one (wc) continues from the state
    let wc = t.path().join("wc");
    let o = ok(&strs(&args(&wc, &sb)));
    assert!(String::from_utf8_lossy(&o.stdout).contains("restored 4 runs"));
    for run in ["along_seed-0", "perpendicular_seed-0", "none_seed-0", "against_seed-0"] {
        assert_eq!(series(&sa, run), series(&sb, run), "{run}: the time series differ");
        assert_eq!(state_of(&sa, run), state_of(&sb, run), "{run}: the final states differ");
        let rec: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(sb.join(run).join("run.json")).unwrap()).unwrap();
        assert_eq!(rec["sweeps_done"], 300);
        assert_eq!(rec["status"], "finished");
        assert_eq!(rec["segments"], 2, "{run}: one segment per stretch");
        // both calls ran this build: one stretch, its time the sum of both
        let st = rec["stretches"].as_array().unwrap();
        assert_eq!(st.len(), 1, "{run}: {st:?}");
        assert!(st[0]["run_seconds"].as_f64().is_some_and(|t| t > 0.0), "{run}: {st:?}");
        assert!(sb.join(run).join("snapshots/frame_000000.vtu.gz").exists());
    }
    // the stale work directory does not win over the newer state: its runs
    // are replaced from the state, and nothing is run or changed
    let series_before = series(&sb, "along_seed-0");
    let o = ok(&strs(&args(&wb, &sb)));
    assert!(String::from_utf8_lossy(&o.stdout).contains("restored 4 runs"));
    assert_eq!(series(&sb, "along_seed-0"), series_before);
    assert_eq!(state_of(&sb, "along_seed-0"), state_of(&sa, "along_seed-0"));
    // the analysis from the state alone
    let o = ok(&strs(&polar_campaign(&wc, &sb, "300", &["--stage", "analyze"])));
    assert!(wc.join("from-state/verdict.json").exists(), "{}", stderr_of(&o));
    // with every stretch timed the report states the runs' time, no caveat
    let report = fs::read_to_string(wc.join("from-state/report.md")).unwrap();
    let time = report.lines().find(|l| l.starts_with("Time:")).unwrap();
    let core_s: f64 = time
        .split("shear runs ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(core_s >= 0.0 && !time.contains("kept their time"), "{time}");
    // the uninterrupted campaign's work directory holds every row at full
    // precision: its analysis gives the same verdicts as the thinned state's
    let o = ok(&[
        "reproduce",
        "polar",
        "-o",
        s(&wa),
        "--from-phenotypes",
        s(&p),
        "--sweeps",
        "300",
        "--frame-sweeps",
        "60",
        "--seeds",
        "1",
        "--stage",
        "analyze",
        "-q",
    ]);
    same_verdicts(
        &wa.join("verdict.json"),
        &wc.join("from-state/verdict.json"),
        &stderr_of(&o),
    );
    // a state as an older build wrote it (every column at full precision,
    // no `format`, no run time kept): read the same, and compacted in place
    // into what this build writes, checkpoints untouched; a second
    // compaction changes nothing
    let old = t.path().join("old");
    for run in ["along_seed-0", "perpendicular_seed-0", "none_seed-0", "against_seed-0"] {
        let (from, to) = (sa.join(run), old.join(run));
        fs::create_dir_all(to.join("observables")).unwrap();
        fs::copy(from.join("checkpoint.gz"), to.join("checkpoint.gz")).unwrap();
        let mut rec: serde_json::Value =
            serde_json::from_str(&fs::read_to_string(from.join("run.json")).unwrap()).unwrap();
        rec.as_object_mut().unwrap().remove("format").unwrap();
        for st in rec["stretches"].as_array_mut().unwrap() {
            st.as_object_mut().unwrap().remove("run_seconds").unwrap();
        }
        fs::write(to.join("run.json"), serde_json::to_string_pretty(&rec).unwrap()).unwrap();
        let full = fs::read(wa.join("shear/runs").join(run).join("observables.csv")).unwrap();
        let mut e = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
        std::io::Write::write_all(&mut e, &full).unwrap();
        fs::write(to.join("observables/0001.csv.gz"), e.finish().unwrap()).unwrap();
    }
    let analyze_old = |work: &Path| {
        ok(&strs(&polar_campaign(work, &old, "300", &["--stage", "analyze"])));
        work.join("from-state/verdict.json")
    };
    let before = analyze_old(&t.path().join("we"));
    let report = fs::read_to_string(t.path().join("we/from-state/report.md")).unwrap();
    assert!(
        report.contains(
            "shear runs 0 core-s (sum over runs; over the 0 of 1200 sweeps whose campaign stretches kept their time)"
        ),
        "{report}"
    );
    same_verdicts(&wc.join("from-state/verdict.json"), &before, "");
    let compact = |state: &Path| {
        let o = ok(&["campaign", "polar", "--state", s(state), "--stage", "compact"]);
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let checkpoint_before = fs::read(old.join("along_seed-0/checkpoint.gz")).unwrap();
    let said = compact(&old);
    assert!(
        said.contains("4 segments rewritten") && said.contains("0 already so"),
        "{said}"
    );
    for run in ["along_seed-0", "perpendicular_seed-0", "none_seed-0", "against_seed-0"] {
        assert_eq!(
            series(&old, run),
            series(&sa, run),
            "{run}: compacted ≠ written by this build"
        );
    }
    assert_eq!(
        fs::read(old.join("along_seed-0/checkpoint.gz")).unwrap(),
        checkpoint_before
    );
    let bytes = |p: &Path| fs::read(p.join("along_seed-0/observables/0001.csv.gz")).unwrap();
    let once = bytes(&old);
    let said = compact(&old);
    assert!(
        said.contains("0 segments rewritten") && said.contains("4 already so"),
        "{said}"
    );
    assert_eq!(bytes(&old), once, "a second compaction rewrote a segment");
    // and the state written by this build needs none
    assert!(compact(&sa).contains("0 segments rewritten"));
    // a state of other options is refused, nothing changed
    let before = series(&sb, "along_seed-0");
    let mut other = args(&t.path().join("wd"), &sb);
    other[9] = "400".into(); // --cap
    let o = run(&strs(&other));
    assert_eq!(o.status.code(), Some(2), "{}", stderr_of(&o));
    assert!(stderr_of(&o).contains("a run of another scene"), "{}", stderr_of(&o));
    assert_eq!(series(&sb, "along_seed-0"), before);
}

/// The campaign state committed under `data/campaign/` must stay readable:
/// a build that cannot decode it would silently restart the long runs, and
/// one that cannot read its segments could not analyse them.
#[test]
fn every_committed_campaign_checkpoint_is_readable_by_this_build() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/campaign");
    let mut n = 0;
    for g in fs::read_dir(&root).unwrap_or_else(|e| panic!("{}: {e}", root.display())) {
        for r in fs::read_dir(g.unwrap().path()).unwrap() {
            let dir = r.unwrap().path();
            let ck = dir.join("checkpoint.gz");
            if !ck.exists() {
                continue;
            }
            let st = minicell_runner::checkpoint::decode(&ck, &gunzip(&ck))
                .unwrap_or_else(|e| panic!("this build cannot continue {}: {e}", dir.display()));
            let rec: serde_json::Value =
                serde_json::from_str(&fs::read_to_string(dir.join("run.json")).unwrap()).unwrap();
            assert_eq!(rec["sweeps_done"], st.engine.sweeps, "{}", dir.display());
            // and its time series, whichever build wrote which segment,
            // rebuilds into rows this build reads, in order, to the last saved
            let segs: Vec<String> = (1..=rec["segments"].as_u64().unwrap())
                .map(|k| String::from_utf8(gunzip(&dir.join(format!("observables/{k:04}.csv.gz")))).unwrap())
                .collect();
            let cols = state::columns_of::<Observables>().unwrap();
            let csv = state::join_segments(&cols, &segs, state::DROPPED_COLUMNS);
            let rows: Vec<Observables> = csv::Reader::from_reader(csv.as_bytes())
                .deserialize()
                .collect::<Result<_, _>>()
                .unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
            assert!(rows.windows(2).all(|w| w[1].sweep > w[0].sweep), "{}", dir.display());
            assert_eq!(
                rows.last().map(|r| r.sweep),
                rec["saved_sweep"].as_u64(),
                "{}",
                dir.display()
            );
            n += 1;
        }
    }
    assert!(n > 0, "no committed campaign state under {}", root.display());
}

/// `--conditions` advances only the runs asked for, each exactly as the
/// whole group's campaign would; a name that is not a condition of the group
/// is refused before anything is written.
#[test]
fn a_campaign_limited_to_some_conditions_runs_only_those_and_the_same_bits() {
    let t = tempfile::tempdir().unwrap();
    let args = |work: &Path, state: &Path, extra: &[&str]| polar_campaign(work, state, "240", extra);
    let (wa, sa) = (t.path().join("wa"), t.path().join("sa"));
    let o = run(&strs(&args(&wa, &sa, &["--conditions", "along,sideways"])));
    assert_eq!(o.status.code(), Some(2), "{}", stderr_of(&o));
    let err = stderr_of(&o);
    assert!(
        err.contains("--conditions sideways") && err.contains("none, along, against, perpendicular"),
        "{err}"
    );
    assert!(!sa.exists() && !wa.exists(), "a refused call wrote something");
    // one round of two conditions: the others never start
    ok(&strs(&args(&wa, &sa, &["--conditions", "along,none", "--rounds", "1"])));
    for run in ["perpendicular_seed-0", "against_seed-0"] {
        assert!(!sa.join(run).join("run.json").exists(), "{run} ran");
    }
    // one round of the whole group, then the same two conditions on another
    // machine (a new work directory): the two left out keep their saved
    // files byte for byte, the two asked for reach their cap
    ok(&strs(&args(&wa, &sa, &["--rounds", "1"])));
    let saved = |run: &str| {
        let d = sa.join(run);
        (
            fs::read(d.join("checkpoint.gz")).unwrap(),
            fs::read(d.join("run.json")).unwrap(),
        )
    };
    let before = (saved("perpendicular_seed-0"), saved("against_seed-0"));
    let wa2 = t.path().join("wa2");
    let o = ok(&strs(&args(&wa2, &sa, &["--conditions", "along,none"])));
    assert!(
        stderr_of(&o).contains("every run of along, none is at its cap"),
        "{}",
        stderr_of(&o)
    );
    assert!(
        before == (saved("perpendicular_seed-0"), saved("against_seed-0")),
        "a run left out was rewritten"
    );
    // the whole group afterwards equals a campaign of the whole group in one go
    ok(&strs(&args(&wa2, &sa, &[])));
    let (wb, sb) = (t.path().join("wb"), t.path().join("sb"));
    ok(&strs(&args(&wb, &sb, &[])));
    for run in ["along_seed-0", "perpendicular_seed-0", "none_seed-0", "against_seed-0"] {
        assert_eq!(series(&sa, run), series(&sb, run), "{run}: the time series differ");
        assert_eq!(state_of(&sa, run), state_of(&sb, run), "{run}: the final states differ");
    }
}

/// The two-arc analysis reads the arcs from `clusters.csv` of the runs along
/// the body axis: the state keeps those rows too (thinned like the
/// observables), so the analysis from the state alone finds them, over two
/// stretches, row for row.
#[test]
fn a_two_arc_campaign_keeps_the_arcs_its_analysis_reads() {
    let t = tempfile::tempdir().unwrap();
    let (w, st) = (t.path().join("w"), t.path().join("s"));
    let args = |work: &Path, extra: &[&str]| campaign("two-arc", "1", work, &st, "240", extra);
    ok(&strs(&args(&w, &["--rounds", "1"])));
    ok(&strs(&args(&w, &[])));
    let along = st.join("along_seed-0");
    assert!(along.join("clusters/0001.csv.gz").exists() && along.join("clusters/0002.csv.gz").exists());
    assert!(
        !st.join("none_seed-0/clusters").exists(),
        "clusters kept where no analysis reads them"
    );
    let w2 = t.path().join("w2");
    let o = ok(&strs(&args(&w2, &["--stage", "analyze"])));
    assert!(w2.join("from-state/verdict.json").exists(), "{}", stderr_of(&o));
    let rebuilt = fs::read_to_string(w2.join("from-state/shear/runs/along_seed-0/clusters.csv")).unwrap();
    let full = fs::read_to_string(w.join("shear/runs/along_seed-0/clusters.csv")).unwrap();
    assert!(full.lines().count() > 10, "{full}");
    assert_eq!(rebuilt, minicell_runner::reproduce::state::thin_csv(&full, &[]));
}

/// Several groups in one call: each runs to its end before the next starts,
/// under parent directories named once; a group that stops on the budget
/// (here `--rounds`) ends the call before the next one starts, and a
/// misspelt group is refused before anything runs.
#[test]
fn several_groups_run_one_after_the_other_in_one_call() {
    let t = tempfile::tempdir().unwrap();
    let (work, state) = (t.path().join("work"), t.path().join("state"));
    let pheno = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/phenotypes");
    let args = |extra: &[&str]| campaign_of(&["polar", "weakly-spread"], "2", &work, &state, &pheno, "240", extra);
    let done = |group: &str, run: &str| -> Option<serde_json::Value> {
        let p = state.join(group).join(run).join("run.json");
        fs::read_to_string(p).ok().map(|t| serde_json::from_str(&t).unwrap())
    };
    // a misspelt second group: refused, nothing run
    let mut bad = args(&[]);
    bad[2] = "weakly-spred".into();
    let o = run(&strs(&bad));
    assert_eq!(o.status.code(), Some(2), "{}", stderr_of(&o));
    assert!(!state.exists() && !work.exists(), "a refused call wrote something");
    // one turn per run: the polar group stops there, the next is not started
    let o = ok(&strs(&args(&["--rounds", "1"])));
    assert!(
        stderr_of(&o).contains("campaign polar: budget reached"),
        "{}",
        stderr_of(&o)
    );
    assert_eq!(done("polar", "along_seed-0").unwrap()["sweeps_done"], 200);
    assert!(done("weakly-spread", "none_seed-0").is_none());
    // without the limit: polar to its cap, then weakly-spread from the start to its cap
    let o = ok(&strs(&args(&[])));
    let err = stderr_of(&o);
    assert!(
        err.contains("campaign polar: every run is at its cap")
            && err.contains("campaign weakly-spread: every run is at its cap"),
        "{err}"
    );
    for (g, r) in [("polar", "against_seed-0"), ("weakly-spread", "x_seed-0")] {
        let rec = done(g, r).unwrap_or_else(|| panic!("{g}/{r}: no state"));
        assert_eq!(
            (rec["sweeps_done"].as_u64(), rec["status"].as_str()),
            (Some(240), Some("finished"))
        );
    }
    assert!(work.join("weakly-spread").is_dir());
    // status names each group
    let o = ok(&[
        "campaign",
        "polar",
        "weakly-spread",
        "--state",
        s(&state),
        "-o",
        s(&work),
        "--stage",
        "status",
        "--cap",
        "240",
        "--seeds",
        "1",
        "--frame-sweeps",
        "60",
        "--from-phenotypes",
        s(&pheno),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        out.contains("polar:") && out.contains("weakly-spread:") && out.contains("x_seed-0"),
        "{out}"
    );
}
