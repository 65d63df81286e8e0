//! Reading configs: a TOML file and `--set path=value` assignments merged over a complete base
//! config (the defaults), so that any field can be given alone. The merged table is then read
//! with serde as before: unknown keys stay errors, and they name the key.
//!
//! Merging: tables merge key by key, at any depth; anything else (numbers, strings, arrays) is
//! replaced. A table that names its variant with [`TAG`] (`[clump] kind = "chain"`) replaces
//! the base's table whole when the variant differs from the base's, since the fields of one
//! variant mean nothing to another.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use toml::{Table, Value};

use crate::error::{Error, Result};

/// The key that names the variant of a tagged table (`kind = "chain"`).
pub const TAG: &str = "kind";

/// The crate version of this build.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The git commit this build was made from (`-dirty` with uncommitted changes; `unknown`
/// outside a checkout).
pub const COMMIT: &str = match option_env!("CLUMPDEM_GIT_COMMIT") {
    Some(c) => c,
    None => "unknown",
};

/// A config read from TOML: written and read by serde, checked by `validate`.
pub trait Config: Serialize + DeserializeOwned {
    /// What the config is called in messages (`repose config`).
    const ROLE: &'static str;
    /// Check every field; errors name the field and its allowed range.
    fn validate(&self) -> Result<()>;
}

/// Merge `over` into `base` (see the module doc).
pub fn merge(base: &mut Value, over: Value) {
    match (base, over) {
        (Value::Table(b), Value::Table(o)) if !replaces(b, &o) => {
            for (k, v) in o {
                match b.get_mut(&k) {
                    Some(slot) => merge(slot, v),
                    None => {
                        b.insert(k, v);
                    }
                }
            }
        }
        (b, o) => *b = o,
    }
}

/// Whether table `over` names a variant other than `base`'s.
fn replaces(base: &Table, over: &Table) -> bool {
    over.get(TAG).is_some_and(|t| base.get(TAG) != Some(t))
}

/// `value` as a TOML table.
pub fn to_value<T: Serialize>(value: &T) -> Result<Value> {
    Value::try_from(value).map_err(|e| Error::invalid(format!("config as TOML: {e}")))
}

/// `value` as TOML text (what `clumpdem config` prints and `--config` reads back).
pub fn to_toml<T: Serialize>(value: &T) -> Result<String> {
    toml::to_string(value).map_err(|e| Error::invalid(format!("config as TOML: {e}")))
}

/// One `--set` assignment, `a.b.c=value`, as its path and value. The value is read as TOML
/// (`0.05`, `true`, `"text"`, `[0, 0, -1]`); a bare word that is not TOML is a string.
pub fn parse_set(assignment: &str) -> Result<(Vec<String>, Value)> {
    let bad = |why: &str| Error::invalid(format!("--set `{assignment}`: {why}"));
    let (path, raw) = assignment
        .split_once('=')
        .ok_or_else(|| bad("expected path=value, e.g. cylinder.lift_speed=0.05"))?;
    let path: Vec<String> = path.split('.').map(|k| k.trim().to_string()).collect();
    if path.iter().any(|k| k.is_empty()) {
        return Err(bad("empty key in the path"));
    }
    let raw = raw.trim();
    let value = match format!("value = {raw}").parse::<Table>() {
        Ok(t) if t.len() == 1 => t.into_iter().next().map(|(_, v)| v),
        _ => None,
    };
    let value = match value {
        Some(v) => v,
        None if !raw.is_empty() && !raw.contains(['"', '\'', '[', ']', '{', '}', '=', '\n']) => {
            Value::String(raw.to_string())
        }
        None => return Err(bad("the value is not TOML")),
    };
    Ok((path, value))
}

/// The table of `--set` assignments (`a.b=1` -> `{a = {b = 1}}`), merged over a config as a
/// file's table is (so `clump.kind=chain` and `clump.spheres=5` go together in any order).
pub fn set_table(assignments: &[String]) -> Result<Value> {
    let mut root = Value::Table(Table::new());
    for a in assignments {
        let (path, value) = parse_set(a)?;
        let mut node = &mut root;
        for (depth, key) in path.iter().enumerate() {
            let table = node.as_table_mut().ok_or_else(|| {
                Error::invalid(format!(
                    "--set `{a}`: `{}` is set to a value, not a table",
                    path[..depth].join(".")
                ))
            })?;
            node = table
                .entry(key.clone())
                .or_insert_with(|| Value::Table(Table::new()));
        }
        merge(node, value);
    }
    Ok(root)
}

/// Read a config: `base`, the TOML `text` merged over it, then the `--set` assignments merged
/// over that; `source` names the input in errors (`repose config foo.toml`). Not validated.
pub fn load<T: Serialize + DeserializeOwned>(
    base: &T,
    text: Option<&str>,
    sets: &[String],
    source: &str,
) -> Result<T> {
    let mut merged = to_value(base)?;
    if let Some(text) = text {
        let table: Table = text
            .parse()
            .map_err(|e| Error::invalid(format!("{source}: {e}")))?;
        merge(&mut merged, Value::Table(table));
    }
    if !sets.is_empty() {
        merge(&mut merged, set_table(sets)?);
    }
    let source = match sets.is_empty() {
        true => source.to_string(),
        false => format!("{source} with --set"),
    };
    from_value(merged, &source)
}

/// Read a `T` from a TOML value (a table built in memory, e.g. from a Python dict); errors name
/// `source` and the key (`simulation config: unknown field `x` (at `domain.x`)`). Not validated.
pub fn from_value<T: DeserializeOwned>(value: Value, source: &str) -> Result<T> {
    // read back through the TOML text: its errors point into the text, hence name the key
    let text = to_toml(&value)?;
    toml::from_str(&text).map_err(|e| {
        let at = e
            .span()
            .map(|s| format!(" (at `{}`)", key_at(&text, s.start)))
            .unwrap_or_default();
        Error::invalid(format!("{source}: {}{at}", e.message().trim_end()))
    })
}

/// Read a config from TOML `text` merged over `T::default()`; `source` names it in errors.
pub fn load_toml<T: Serialize + DeserializeOwned + Default>(text: &str, source: &str) -> Result<T> {
    load(&T::default(), Some(text), &[], source)
}

/// Read and check a config from TOML `text` merged over `T::default()`.
pub fn from_toml<T: Config + Default>(text: &str) -> Result<T> {
    let c: T = load_toml(text, T::ROLE)?;
    c.validate()?;
    Ok(c)
}

/// The dotted key at byte `at` of TOML text as `to_toml` writes it (`[a.b]` headers, one
/// `key = value` per line).
fn key_at(text: &str, at: usize) -> String {
    let at = at.min(text.len());
    let start = text[..at].rfind('\n').map_or(0, |i| i + 1);
    let header = |l: &str| {
        let l = l.trim();
        l.starts_with('[')
            .then(|| l.trim_matches(|c| c == '[' || c == ']').trim().to_string())
    };
    let line = text[start..].lines().next().unwrap_or("");
    if let Some(h) = header(line) {
        return h;
    }
    let key = line
        .split('=')
        .next()
        .unwrap_or("")
        .trim()
        .trim_matches('"');
    match text[..start].lines().rev().find_map(header) {
        Some(h) => format!("{h}.{key}"),
        None => key.to_string(),
    }
}

/// Read a text file; a failure names the file's role and its path
/// (`repose config foo.toml: not found`).
pub fn read_text(role: &str, path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::file(role, path, e))
}

/// What made a result: enough to make it again (`config` run with `seed`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance<C> {
    /// Crate version.
    pub version: String,
    /// Git commit of the build (`unknown` outside a checkout).
    pub commit: String,
    /// Random seed of the run.
    pub seed: u64,
    /// Worker threads of the run's parallel loops (results do not depend on it).
    pub threads: usize,
    /// The complete effective config.
    pub config: C,
}

impl<C> Provenance<C> {
    /// The provenance of a run of `config` with `seed`, on the current rayon pool.
    pub fn of(config: C, seed: u64) -> Self {
        Provenance {
            version: VERSION.to_string(),
            commit: COMMIT.to_string(),
            seed,
            threads: rayon::current_num_threads(),
            config,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::impact::ImpactConfig;
    use crate::experiments::lab::LabConfig;
    use crate::experiments::repose::{ClumpSource, ReposeConfig};
    use crate::experiments::seeder::SeederConfig;
    use crate::study::closed_loop::DiagnoseConfig;

    #[test]
    fn partial_tables_merge_over_the_defaults() {
        let c: ReposeConfig = from_toml("[cylinder]\nlift_speed = 0.05\n").unwrap();
        let mut want = ReposeConfig::default();
        want.cylinder.lift_speed = 0.05;
        assert_eq!(c, want);
        let c: ReposeConfig = from_toml("[seed_steel]\nrolling_friction = 0.2\n").unwrap();
        assert_eq!(c.seed_steel.rolling_friction, 0.2);
        assert_eq!(c.seed_steel.static_friction, 0.53);
        let c: ReposeConfig = from_toml("[time_step]\nfraction = 0.2\n").unwrap();
        assert_eq!(c.time_step.fraction, 0.2);
        // the same variant merges; another variant replaces the table
        let c: ReposeConfig = from_toml("[clump]\nspheres = 607\n").unwrap();
        assert_eq!(c.clump, ClumpSource::Peanut { spheres: 607 });
        let c: ReposeConfig = from_toml("[clump]\nkind = \"chain\"\nspheres = 5\n").unwrap();
        assert_eq!(c.clump, ClumpSource::Chain { spheres: 5 });
        let e = from_toml::<ReposeConfig>("[clump]\nkind = \"file\"\n").unwrap_err();
        assert!(e.to_string().contains("missing field `path`"), "{e}");
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let e = from_toml::<ReposeConfig>("[cylinder]\nlift_sped = 0.05\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("repose config")
                && e.contains("`lift_sped`")
                && e.contains("cylinder.lift_sped"),
            "{e}"
        );
        let e = from_toml::<ReposeConfig>("[cylinder]\nlift_speed = \"fast\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("cylinder.lift_speed"), "{e}");
        let e = from_toml::<ReposeConfig>("[cylinder]\nlift_speed = -0.05\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("cylinder.lift_speed") && e.contains("(0, inf)"),
            "{e}"
        );
        let e = from_toml::<ReposeConfig>("seeds = \n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1"), "{e}");
    }

    #[test]
    fn set_assignments() {
        let base = ReposeConfig::default();
        let sets = |s: &[&str]| s.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        let c = load(
            &base,
            Some("[cylinder]\nlift_speed = 0.05\n"),
            &sets(&[
                "seed_steel.rolling_friction=0.2",
                "factory_velocity=[0, 0, -2]",
                "seed_material.name=pea",
                "clump.spheres=5",
                "clump.kind=chain",
                "time_step.force=true",
            ]),
            "repose config",
        )
        .unwrap();
        assert_eq!(c.cylinder.lift_speed, 0.05);
        assert_eq!(c.seed_steel.rolling_friction, 0.2);
        assert_eq!(c.factory_velocity, [0.0, 0.0, -2.0]);
        assert_eq!(c.seed_material.name, "pea");
        assert_eq!(c.clump, ClumpSource::Chain { spheres: 5 });
        assert!(c.time_step.force);
        let e = load(&base, None, &sets(&["cylinder.bogus=1"]), "repose config")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`bogus`") && e.contains("cylinder.bogus"), "{e}");
        let e = load(&base, None, &sets(&["nothing.here=1"]), "repose config")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`nothing`"), "{e}");
        for bad in ["lift_speed", "a..b=1", "a=[1,", "seeds.x=2", "seeds=1 2"] {
            let r = load(&base, None, &sets(&["seeds=1", bad]), "repose config");
            assert!(r.is_err(), "{bad}");
        }
    }

    /// Every default config survives TOML (what `clumpdem config` prints reads back equal).
    #[test]
    fn defaults_round_trip() {
        fn check<T: Config + Default + PartialEq + std::fmt::Debug>() {
            let d = T::default();
            d.validate().unwrap();
            assert_eq!(from_toml::<T>(&to_toml(&d).unwrap()).unwrap(), d);
            assert_eq!(from_toml::<T>("").unwrap(), d);
        }
        check::<ReposeConfig>();
        check::<SeederConfig>();
        check::<ImpactConfig>();
        check::<LabConfig>();
        check::<DiagnoseConfig>();
        let q = ReposeConfig::quick(100);
        assert_eq!(load(&q, Some(&to_toml(&q).unwrap()), &[], "").unwrap(), q);
    }

    /// The shipped presets mean what they meant when a nested table was its type's default
    /// completed by serde: they spell out every field that differs from the merge base.
    #[test]
    fn presets_read_the_same() {
        let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/presets");
        for f in std::fs::read_dir(dir).unwrap() {
            let p = f.unwrap().path();
            let text = std::fs::read_to_string(&p).unwrap();
            if p.to_string_lossy().contains("diagnose") {
                let plain: DiagnoseConfig = toml::from_str(&text).unwrap();
                assert_eq!(from_toml::<DiagnoseConfig>(&text).unwrap(), plain, "{p:?}");
            } else {
                let plain: ReposeConfig = toml::from_str(&text).unwrap();
                assert_eq!(from_toml::<ReposeConfig>(&text).unwrap(), plain, "{p:?}");
            }
        }
    }

    /// The config a run records reads back equal, from result.json (JSON) and from config.toml.
    #[test]
    fn recorded_config_round_trips() {
        let mut cfg = ReposeConfig::quick(10);
        cfg.seed = 42;
        cfg.measure.axis_xy_m = Some([0.001, -0.002]);
        let p = Provenance::of(cfg.clone(), cfg.seed);
        assert_eq!(p.version, VERSION);
        assert!(!p.commit.is_empty() && p.threads >= 1);
        let json = serde_json::to_string_pretty(&p).unwrap();
        let back: Provenance<ReposeConfig> = serde_json::from_str(&json).unwrap();
        assert_eq!(back, p);
        assert_eq!(
            from_toml::<ReposeConfig>(&to_toml(&cfg).unwrap()).unwrap(),
            cfg
        );
    }

    #[test]
    fn values_built_in_memory_name_the_key() {
        let v: Value = toml::from_str("seeds = 20\n[cylinder]\nlift_sped = 1.0\n").unwrap();
        let e = from_value::<ReposeConfig>(v, "dict")
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("dict: ") && e.contains("cylinder.lift_sped"),
            "{e}"
        );
        let v: Value = toml::from_str("seeds = 20\n").unwrap();
        assert_eq!(from_value::<ReposeConfig>(v, "dict").unwrap().seeds, 20);
    }

    #[test]
    fn key_at_reads_headers() {
        let t = "seeds = 1\n[cylinder]\nheight = 2\n[a.b]\nc = 3\n";
        assert_eq!(key_at(t, 2), "seeds");
        assert_eq!(key_at(t, t.find("height").unwrap()), "cylinder.height");
        assert_eq!(key_at(t, t.find("[a.b]").unwrap()), "a.b");
        assert_eq!(key_at(t, t.find("c =").unwrap() + 4), "a.b.c");
    }
}
