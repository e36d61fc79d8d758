//! The key=value scene format of the C ABI (`minicell_create_from_scene`).
//!
//! One `key = value` per line (or separated by `;`), `#` starts a comment,
//! blank lines are ignored, keys are case-insensitive, every key at most
//! once, unspecified keys keep the defaults of [`Params::default`]:
//!
//! ```text
//! # the paper's polar scene on a small vesicle, shear along +y
//! nshell = 10
//! density = 0.0345        # or: n_proteins = 17
//! kappa = 20; w = 1; F = 2
//! E_ad = 3; adhesion_cutoff = 1
//! shear_rate = 0.01
//! shear_direction = +y    # or "0, 1", "[0, 1]"
//! seed = 7
//! ```
//!
//! Key names follow the `minicell` runner's TOML scenes (`bending_rigidity`,
//! `adhesion_strength`, …) and accept the symbols of MODEL.md as aliases
//! (`kappa`, `w`, `F`, `E_ad`, `a`, `b`, `dmax`, …); [`KEYS`] lists them.
//!
//! ```
//! let p = minicell_ffi::scene::parse("nshell = 6\nkappa = 10; F = 0").unwrap();
//! assert_eq!((p.nshell, p.bending_rigidity, p.active_force), (6, 10.0, 0.0));
//!
//! let e = minicell_ffi::scene::parse("nshell = 6\nkapa = 10").unwrap_err();
//! assert_eq!(e.message, "scene line 2: unknown key `kapa` (did you mean `kappa`?)");
//! ```

use crate::error::{Error, Status};
use crate::params::*;

/// A scene key: canonical name, aliases and what its value means.
#[derive(Clone, Copy, Debug)]
pub struct Key {
    /// Canonical name (a [`Params`] field, except `density` and `shear_direction`).
    pub name: &'static str,
    /// Accepted aliases.
    pub aliases: &'static [&'static str],
    /// The expected value, in words.
    pub value: &'static str,
}

macro_rules! keys {
    ($($name:literal [$($alias:literal),*] $value:literal;)*) => {
        /// Every key of the scene format.
        pub const KEYS: &[Key] = &[$(Key { name: $name, aliases: &[$($alias),*], value: $value }),*];
    };
}

keys! {
    "nshell" [] "a whole number 1 ..= 1000";
    "n_proteins" ["protein_count", "proteins", "N_c"] "a whole number";
    "density" ["protein_density", "rho"] "a fraction 0 ..= 1 of the vertices (0.0345 = 3.45 %)";
    "spontaneous_curvature" ["c0"] "a number";
    "bending_rigidity" ["kappa"] "a number >= 0";
    "binding_energy" ["w"] "a number";
    "active_force" ["F"] "a number >= 0";
    "adhesion_strength" ["E_ad"] "a number >= 0";
    "adhesion_cutoff" ["delta_z", "dz"] "a number > 0";
    "substrate_height" ["z_ad", "z_adhesion"] "a number, or `auto` for the lowest vertex";
    "wall" [] "true or false";
    "shear_rate" ["a"] "a number >= 0";
    "shear_offset" ["b"] "a number >= 0";
    "shear_direction" ["flow_direction"] "`x, y`, `[x, y]` or one of +x, -x, +y, -y";
    "shear_direction_x" ["nx"] "a number";
    "shear_direction_y" ["ny"] "a number";
    "work_normal" ["normal"] "post-move or pre-move";
    "step_size" ["stepsize", "s"] "a number > 0";
    "max_bond_length" ["dmax", "l_max"] "a number below sqrt(3)";
    "flips_per_vertex" [] "a number >= 0";
    "protein_exchanges_per_vertex" ["exchanges_per_vertex"] "a number >= 0";
    "vertex_order" [] "sequential or random";
    "displacement" [] "reference or uniform-ball";
    "seed" [] "a whole number";
    "recenter_xy_every" ["fix_com_xy_every"] "a whole number of sweeps (0 = never)";
}

fn lookup(key: &str) -> Option<&'static Key> {
    KEYS.iter()
        .find(|k| k.name.eq_ignore_ascii_case(key) || k.aliases.iter().any(|a| a.eq_ignore_ascii_case(key)))
}

/// Levenshtein distance of two short ASCII-lowercased strings.
fn distance(a: &str, b: &str) -> usize {
    let a: Vec<u8> = a.bytes().map(|c| c.to_ascii_lowercase()).collect();
    let b: Vec<u8> = b.bytes().map(|c| c.to_ascii_lowercase()).collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, &ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1; b.len() + 1];
        for (j, &cb) in b.iter().enumerate() {
            cur[j + 1] = (prev[j] + usize::from(ca != cb)).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        prev = cur;
    }
    prev[b.len()]
}

/// The closest known key name or alias, if close enough to be a typo.
fn suggest(key: &str) -> Option<&'static str> {
    let mut best: Option<(usize, &'static str)> = None;
    for k in KEYS {
        for &n in core::iter::once(&k.name).chain(k.aliases.iter()) {
            let d = distance(key, n);
            if best.is_none_or(|(bd, _)| d < bd) {
                best = Some((d, n));
            }
        }
    }
    let limit = (key.len() / 3).clamp(1, 3);
    best.filter(|&(d, _)| d <= limit).map(|(_, n)| n)
}

fn number(v: &str) -> Option<f64> {
    v.parse::<f64>().ok().filter(|x| x.is_finite())
}

fn whole(v: &str) -> Option<u64> {
    v.replace('_', "").parse::<u64>().ok()
}

fn boolean(v: &str) -> Option<bool> {
    match v.to_ascii_lowercase().as_str() {
        "true" | "yes" | "on" | "1" => Some(true),
        "false" | "no" | "off" | "0" => Some(false),
        _ => None,
    }
}

fn direction(v: &str) -> Option<[f64; 2]> {
    match v.to_ascii_lowercase().as_str() {
        "+x" | "x" => return Some([1.0, 0.0]),
        "-x" => return Some([-1.0, 0.0]),
        "+y" | "y" => return Some([0.0, 1.0]),
        "-y" => return Some([0.0, -1.0]),
        _ => {}
    }
    let inner = v
        .trim()
        .strip_prefix('[')
        .and_then(|s| s.strip_suffix(']'))
        .unwrap_or(v);
    let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [x, y] => Some([number(x)?, number(y)?]),
        [x, y, z] if number(z) == Some(0.0) => Some([number(x)?, number(y)?]),
        _ => None,
    }
}

/// Removes one pair of matching quotes around a value.
fn unquote(v: &str) -> &str {
    for q in ['"', '\''] {
        if let Some(s) = v.strip_prefix(q).and_then(|s| s.strip_suffix(q)) {
            return s;
        }
    }
    v
}

/// Parses a scene into parameters (starting from [`Params::default`]).
///
/// Errors have [`Status::Scene`] and a message naming the line and key.
pub fn parse(scene: &str) -> Result<Params, Error> {
    parse_onto(scene, Params::default())
}

/// Parses a scene onto `base`: keys present override `base`'s values.
pub fn parse_onto(scene: &str, base: Params) -> Result<Params, Error> {
    let mut p = base;
    let mut seen: Vec<(&'static str, usize)> = Vec::new();
    let mut density: Option<(f64, usize)> = None;
    for (ln, raw_line) in scene.lines().enumerate() {
        let line_no = ln + 1;
        let err = |msg: String| Error::new(Status::Scene, format!("scene line {line_no}: {msg}"));
        let line = raw_line.split('#').next().unwrap_or("");
        for stmt in line.split(';') {
            let stmt = stmt.trim();
            if stmt.is_empty() {
                continue;
            }
            let Some((k, v)) = stmt.split_once('=') else {
                return Err(err(format!("expected `key = value`, got `{stmt}`")));
            };
            let (k, v) = (k.trim(), unquote(v.trim()));
            if k.is_empty() {
                return Err(err(format!("missing key before `=` in `{stmt}`")));
            }
            let Some(key) = lookup(k) else {
                return Err(err(match suggest(k) {
                    Some(s) => format!("unknown key `{k}` (did you mean `{s}`?)"),
                    None => {
                        format!("unknown key `{k}` (known keys: see minicell_ffi::scene::KEYS or docs/EMBEDDING.md)")
                    }
                }));
            };
            if let Some(&(_, first)) = seen.iter().find(|(n, _)| *n == key.name) {
                return Err(err(format!("`{}` is given twice (first on line {first})", key.name)));
            }
            seen.push((key.name, line_no));
            if v.is_empty() {
                return Err(err(format!("`{k}` has no value (expected {})", key.value)));
            }
            let bad = || err(format!("`{k}` expects {}, got `{v}`", key.value));
            let num = || number(v).ok_or_else(bad);
            let u32v = || whole(v).and_then(|x| u32::try_from(x).ok()).ok_or_else(bad);
            match key.name {
                "nshell" => p.nshell = u32v()?,
                "n_proteins" => p.n_proteins = u32v()?,
                "density" => {
                    let d = num()?;
                    if !(0.0..=1.0).contains(&d) {
                        return Err(bad());
                    }
                    density = Some((d, line_no));
                }
                "spontaneous_curvature" => p.spontaneous_curvature = num()?,
                "bending_rigidity" => p.bending_rigidity = num()?,
                "binding_energy" => p.binding_energy = num()?,
                "active_force" => p.active_force = num()?,
                "adhesion_strength" => p.adhesion_strength = num()?,
                "adhesion_cutoff" => p.adhesion_cutoff = num()?,
                "substrate_height" => {
                    p.substrate_height = if v.eq_ignore_ascii_case("auto") {
                        f64::NAN
                    } else {
                        num()?
                    }
                }
                "wall" => p.wall = u32::from(boolean(v).ok_or_else(bad)?),
                "shear_rate" => p.shear_rate = num()?,
                "shear_offset" => p.shear_offset = num()?,
                "shear_direction" => {
                    let [x, y] = direction(v).ok_or_else(bad)?;
                    p.shear_direction_x = x;
                    p.shear_direction_y = y;
                }
                "shear_direction_x" => p.shear_direction_x = num()?,
                "shear_direction_y" => p.shear_direction_y = num()?,
                "work_normal" => {
                    p.work_normal = match v.to_ascii_lowercase().replace('_', "-").as_str() {
                        "post-move" | "post" => MINICELL_NORMAL_POST_MOVE,
                        "pre-move" | "pre" => MINICELL_NORMAL_PRE_MOVE,
                        _ => return Err(bad()),
                    }
                }
                "step_size" => p.step_size = num()?,
                "max_bond_length" => p.max_bond_length = num()?,
                "flips_per_vertex" => p.flips_per_vertex = num()?,
                "protein_exchanges_per_vertex" => p.protein_exchanges_per_vertex = num()?,
                "vertex_order" => {
                    p.vertex_order = match v.to_ascii_lowercase().as_str() {
                        "sequential" => MINICELL_VERTEX_ORDER_SEQUENTIAL,
                        "random" => MINICELL_VERTEX_ORDER_RANDOM,
                        _ => return Err(bad()),
                    }
                }
                "displacement" => {
                    p.displacement = match v.to_ascii_lowercase().replace('_', "-").as_str() {
                        "reference" => MINICELL_DISPLACEMENT_REFERENCE,
                        "uniform-ball" => MINICELL_DISPLACEMENT_UNIFORM_BALL,
                        _ => return Err(bad()),
                    }
                }
                "seed" => p.seed = whole(v).ok_or_else(bad)?,
                "recenter_xy_every" => p.recenter_xy_every = whole(v).ok_or_else(bad)?,
                other => unreachable!("key table and parser disagree on `{other}`"),
            }
        }
    }
    if let Some((d, line)) = density {
        if let Some(&(_, l)) = seen.iter().find(|(n, _)| *n == "n_proteins") {
            return Err(Error::new(
                Status::Scene,
                format!("scene: `density` (line {line}) and `n_proteins` (line {l}) are mutually exclusive"),
            ));
        }
        let n = minicell::builder::dipyramid_vertex_count(p.nshell as usize) as f64;
        p.n_proteins = (d * n).round() as u32;
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_and_overrides() {
        assert_eq!(format!("{:?}", parse("").unwrap()), format!("{:?}", Params::default()));
        let p = parse("nshell=4 ; KAPPA = 15 # comment\n\n  E_ad=0.5\nshear_direction = [0, -2]\nwall = off").unwrap();
        assert_eq!(p.nshell, 4);
        assert_eq!(p.bending_rigidity, 15.0);
        assert_eq!(p.adhesion_strength, 0.5);
        assert_eq!((p.shear_direction_x, p.shear_direction_y), (0.0, -2.0));
        assert_eq!(p.wall, 0);
        let p = parse("shear_direction = \"-x\"\nvertex_order = random\ndisplacement = uniform_ball").unwrap();
        assert_eq!(p.shear_direction_x, -1.0);
        assert_eq!(p.vertex_order, MINICELL_VERTEX_ORDER_RANDOM);
        assert_eq!(p.displacement, MINICELL_DISPLACEMENT_UNIFORM_BALL);
    }

    #[test]
    fn density_matches_the_runner() {
        // nshell = 10: N = 502, 3.45 % -> 17 proteins (scenes/demo.toml).
        let p = parse("nshell = 10\ndensity = 0.0345").unwrap();
        assert_eq!(p.n_proteins, 17);
        let e = parse("density = 0.1\nn_proteins = 3").unwrap_err();
        assert!(e.message.contains("mutually exclusive"), "{}", e.message);
    }

    #[test]
    fn error_messages_name_line_and_key() {
        let msg = |s: &str| parse(s).unwrap_err().message;
        assert_eq!(msg("kappa 20"), "scene line 1: expected `key = value`, got `kappa 20`");
        assert_eq!(
            msg("\nnshell = ten"),
            "scene line 2: `nshell` expects a whole number 1 ..= 1000, got `ten`"
        );
        assert_eq!(
            msg("kappa = 1\nkappa = 2"),
            "scene line 2: `bending_rigidity` is given twice (first on line 1)"
        );
        assert_eq!(
            msg("bending_rigidty = 1"),
            "scene line 1: unknown key `bending_rigidty` (did you mean `bending_rigidity`?)"
        );
        assert!(msg("zzz = 1").starts_with("scene line 1: unknown key `zzz` (known keys"));
        assert_eq!(msg("F ="), "scene line 1: `F` has no value (expected a number >= 0)");
        assert_eq!(msg("F = inf"), "scene line 1: `F` expects a number >= 0, got `inf`");
        assert_eq!(msg("= 3"), "scene line 1: missing key before `=` in `= 3`");
        assert!(msg("shear_direction = up").contains("one of +x, -x, +y, -y"));
        assert_eq!(parse("nshell = -1").unwrap_err().status, Status::Scene);
    }

    #[test]
    fn every_key_is_parsed() {
        for k in KEYS {
            let v = match k.name {
                "wall" => "true",
                "shear_direction" => "1, 0",
                "work_normal" => "pre-move",
                "vertex_order" => "random",
                "displacement" => "reference",
                "density" => "0.01",
                _ => "1",
            };
            parse(&format!("{} = {v}", k.name)).unwrap_or_else(|e| panic!("{}: {e}", k.name));
            for a in k.aliases {
                parse(&format!("{a} = {v}")).unwrap_or_else(|e| panic!("{a}: {e}"));
            }
        }
    }
}
