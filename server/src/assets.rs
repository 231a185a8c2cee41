//! Finding babble's `assets/` folder: presets and test-goal sets.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use babble_engine::Config;
use babble_engine::config::ConfigError;

/// The assets folder: `--assets`, else `$BABBLE_ASSETS`, else `./assets`, else
/// the one of the source tree the binary was built from.
pub fn locate(flag: Option<&Path>) -> Result<PathBuf> {
    if let Some(p) = flag {
        return Ok(p.to_path_buf());
    }
    if let Some(p) = std::env::var_os("BABBLE_ASSETS") {
        return Ok(PathBuf::from(p));
    }
    let here = PathBuf::from("assets");
    if here.join("presets").is_dir() {
        return Ok(here);
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets");
    if built.join("presets").is_dir() {
        return Ok(built);
    }
    bail!("no assets folder found: pass --assets DIR or set BABBLE_ASSETS")
}

/// The names of the presets, sorted.
pub fn preset_names(assets: &Path) -> Result<Vec<String>> {
    let dir = assets.join("presets");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok())
        .filter_map(|e| e.file_name().to_str()?.strip_suffix(".toml").map(str::to_owned))
        .collect();
    names.sort();
    Ok(names)
}

/// The known name a mistyped `name` most likely meant: within a few edits,
/// the nearest.
fn nearest_name<'a>(name: &str, known: &'a [String]) -> Option<&'a str> {
    known.iter().map(|k| (strsim::levenshtein(name, k), k)).filter(|(d, k)| *d <= 3.max(k.len() / 4)).min_by_key(|(d, _)| *d).map(|(_, k)| k.as_str())
}

/// A preset's TOML, parsed but not yet typed (overrides apply to it first).
pub fn preset_table(assets: &Path, name: &str) -> Result<toml::Table> {
    let path = assets.join("presets").join(format!("{name}.toml"));
    if !path.is_file() {
        let known = preset_names(assets).unwrap_or_default();
        if let Some(close) = nearest_name(name, &known) {
            bail!("unknown preset `{name}`; did you mean `{close}`? (`babble presets` lists them all)");
        }
        bail!("unknown preset `{name}` (known: {})", known.join(", "));
    }
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let mut table: toml::Table = text.parse().with_context(|| format!("parsing {}", path.display()))?;
    table.entry("name").or_insert_with(|| toml::Value::String(name.to_owned()));
    // A body description in `assets/bodies/BODY.toml` is the body's section;
    // the preset's own keys in that section win.
    if let Some(body) = table.get("body").and_then(toml::Value::as_str).map(str::to_owned) {
        let file = assets.join("bodies").join(format!("{body}.toml"));
        if file.is_file() {
            let text = std::fs::read_to_string(&file).with_context(|| format!("reading {}", file.display()))?;
            let mut section: toml::Table = text.parse().with_context(|| format!("parsing {}", file.display()))?;
            if let Some(own) = table.get(&body).and_then(toml::Value::as_table) {
                section.extend(own.clone());
            }
            table.insert(body, toml::Value::Table(section));
        }
    }
    Ok(table)
}

/// Applies `key=value` overrides: `key` is a dotted path (`modes.p1`,
/// `reaching.timeout`), `value` a TOML value (`0.5`, `true`, `"golden"`,
/// `[1, 2]`) or, if it does not parse as one, a bare string.
pub fn apply_overrides(table: &mut toml::Table, overrides: &[String]) -> Result<()> {
    for o in overrides {
        let Some((key, raw)) = o.split_once('=') else {
            bail!("override `{o}` is not key=value");
        };
        let value = parse_value(raw.trim());
        let mut path = key.trim().split('.').peekable();
        let mut at = &mut *table;
        while let Some(part) = path.next() {
            if part.is_empty() {
                bail!("override `{o}`: empty key segment");
            }
            if path.peek().is_none() {
                at.insert(part.to_owned(), value.clone());
            } else {
                let next = at.entry(part).or_insert_with(|| toml::Value::Table(toml::Table::new()));
                at = next.as_table_mut().with_context(|| format!("override `{o}`: `{part}` is not a table"))?;
            }
        }
    }
    Ok(())
}

fn parse_value(raw: &str) -> toml::Value {
    format!("v = {raw}").parse::<toml::Table>().ok().and_then(|mut t| t.remove("v")).unwrap_or_else(|| toml::Value::String(raw.to_owned()))
}

/// Types a table into a [`Config`] and validates it; errors name the field.
pub fn to_config(table: toml::Table) -> Result<Config, ConfigError> {
    let config: Config = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let field = e.path().to_string();
        // The TOML error repeats the key on a second line; the path says it already.
        let inner = e.into_inner().to_string();
        ConfigError::new(field, inner.lines().next().unwrap_or_default().trim())
    })?;
    config.validate()?;
    Ok(config)
}

/// Applies overrides given as JSON (the server's `overrides` object): keys are
/// field names or dotted paths, nested objects merge into tables. Errors name
/// the override (`overrides.modes.p1`).
pub fn apply_json_overrides(table: &mut toml::Table, overrides: &serde_json::Map<String, serde_json::Value>) -> Result<(), ConfigError> {
    fn to_toml(field: &str, v: &serde_json::Value) -> Result<toml::Value, ConfigError> {
        use serde_json::Value as J;
        let bad = |m: &str| ConfigError::new(field, m);
        Ok(match v {
            J::Null => return Err(bad("null is not a config value")),
            J::Bool(b) => toml::Value::Boolean(*b),
            J::Number(n) => match n.as_i64() {
                Some(i) => toml::Value::Integer(i),
                None => toml::Value::Float(n.as_f64().ok_or_else(|| bad("number out of range"))?),
            },
            J::String(s) => toml::Value::String(s.clone()),
            J::Array(a) => toml::Value::Array(a.iter().enumerate().map(|(i, x)| to_toml(&format!("{field}[{i}]"), x)).collect::<Result<_, _>>()?),
            J::Object(o) => {
                let mut t = toml::Table::new();
                merge(&mut t, field, o)?;
                toml::Value::Table(t)
            }
        })
    }
    fn merge(table: &mut toml::Table, prefix: &str, o: &serde_json::Map<String, serde_json::Value>) -> Result<(), ConfigError> {
        for (key, v) in o {
            let field = format!("{prefix}.{key}");
            let mut at = &mut *table;
            let parts: Vec<&str> = key.split('.').collect();
            if parts.iter().any(|p| p.is_empty()) {
                return Err(ConfigError::new(field, "empty key segment"));
            }
            for part in &parts[..parts.len() - 1] {
                let next = at.entry(*part).or_insert_with(|| toml::Value::Table(toml::Table::new()));
                at = next.as_table_mut().ok_or_else(|| ConfigError::new(&field, format!("`{part}` is not a table")))?;
            }
            let last = parts[parts.len() - 1];
            match (v, at.get_mut(last)) {
                (serde_json::Value::Object(inner), Some(toml::Value::Table(existing))) => merge(existing, &field, inner)?,
                _ => {
                    at.insert(last.to_owned(), to_toml(&field, v)?);
                }
            }
        }
        Ok(())
    }
    merge(table, "overrides", overrides)
}

/// Loads a preset with overrides into a validated config.
pub fn load_config(assets: &Path, preset: &str, overrides: &[String]) -> Result<Config> {
    let mut table = preset_table(assets, preset)?;
    apply_overrides(&mut table, overrides)?;
    to_config(table).with_context(|| format!("preset `{preset}`"))
}

/// A test-goal set: a CSV with a header and one goal per row, a column per
/// goal-space dimension (`x,y` for the arm, `u,v,theta` for the quadruped).
pub fn test_goals(assets: &Path, name: &str) -> Result<Vec<Vec<f64>>> {
    let known = || test_goal_names(assets).unwrap_or_default().join(", ");
    let plain = !name.is_empty()
        && name.len() <= 100
        && name.ends_with(".csv")
        && !name.starts_with('.')
        && name.bytes().all(|b| b.is_ascii_alphanumeric() || b"-_.".contains(&b));
    if !plain {
        bail!("test goals `{name}`: give the name of a set in assets/test-goals/ (known: {})", known());
    }
    let path = assets.join("test-goals").join(name);
    let file = match std::fs::File::open(&path) {
        Ok(f) if f.metadata().is_ok_and(|m| m.is_file()) => f,
        _ => bail!("no test-goal set `{name}` in assets/test-goals/ (known: {})", known()),
    };
    if file.metadata()?.len() > MAX_TEST_GOALS_BYTES {
        bail!("{} is over {} bytes: a test-goal set is a few kilobytes", path.display(), MAX_TEST_GOALS_BYTES);
    }
    let mut reader = csv::Reader::from_reader(file);
    let mut goals = Vec::new();
    for (i, row) in reader.deserialize::<Vec<f64>>().enumerate() {
        if i == MAX_TEST_GOALS {
            bail!("{} holds more than {MAX_TEST_GOALS} test goals", path.display());
        }
        goals.push(row.with_context(|| format!("{} row {}", path.display(), i + 2))?);
    }
    if goals.is_empty() {
        bail!("{} holds no test goals", path.display());
    }
    Ok(goals)
}

/// Most test goals a set may hold: each is reached at every evaluation.
pub const MAX_TEST_GOALS: usize = 10_000;
const MAX_TEST_GOALS_BYTES: u64 = 4 << 20;

/// The test-goal sets of `assets/test-goals/`.
pub fn test_goal_names(assets: &Path) -> Result<Vec<String>> {
    let mut names: Vec<String> =
        std::fs::read_dir(assets.join("test-goals"))?.filter_map(|e| e.ok()?.file_name().into_string().ok()).filter(|n| n.ends_with(".csv")).collect();
    names.sort();
    Ok(names)
}

/// The quadruped's teacher library, `assets/teachers/quadruped.toml` (see
/// [`babble_engine::social::teacher::SynergyLibrary`]).
pub fn quadruped_library(assets: &Path) -> Result<babble_engine::social::teacher::SynergyLibrary> {
    let path = assets.join("teachers").join("quadruped.toml");
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading the quadruped's teacher library {}", path.display()))?;
    toml::from_str(&text).with_context(|| format!("reading the quadruped's teacher library {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn json_overrides_merge_and_name_the_field() {
        let mut t: toml::Table = "strategy = \"sagg-riac\"\nsteps = 10\n[modes]\np1 = 0.7\np2 = 0.2\n".parse().unwrap();
        let o: serde_json::Value = serde_json::json!({"steps": 20, "modes": {"p1": 0.5}, "arm.dofs": 7, "arm.segments": "golden"});
        apply_json_overrides(&mut t, o.as_object().unwrap()).unwrap();
        assert_eq!(t["steps"].as_integer(), Some(20));
        assert_eq!(t["modes"]["p1"].as_float(), Some(0.5));
        assert_eq!(t["modes"]["p2"].as_float(), Some(0.2), "merged, not replaced");
        assert_eq!(t["arm"]["dofs"].as_integer(), Some(7));
        let o = serde_json::json!({"modes": {"p3": null}});
        let e = apply_json_overrides(&mut t, o.as_object().unwrap()).unwrap_err();
        assert_eq!(e.field, "overrides.modes.p3");
        let o = serde_json::json!({"steps.x": 1});
        assert_eq!(apply_json_overrides(&mut t, o.as_object().unwrap()).unwrap_err().field, "overrides.steps.x");
    }

    #[test]
    fn overrides_set_nested_typed_values() {
        let mut t: toml::Table = "strategy = \"sagg-riac\"\nsteps = 10\n[modes]\np1 = 0.7\n".parse().unwrap();
        apply_overrides(&mut t, &["modes.p1=0.5".into(), "arm.segments=golden".into(), "steps=20".into()]).unwrap();
        assert_eq!(t["modes"]["p1"].as_float(), Some(0.5));
        assert_eq!(t["arm"]["segments"].as_str(), Some("golden"));
        assert_eq!(t["steps"].as_integer(), Some(20));
        assert!(apply_overrides(&mut t, &["steps".into()]).is_err());
    }

    #[test]
    fn type_errors_name_the_field() {
        let t: toml::Table = "strategy = \"sagg-riac\"\nsteps = 10\n[reaching]\ntimeout = -3\n".parse().unwrap();
        let e = to_config(t).unwrap_err();
        assert_eq!(e.field, "reaching.timeout", "{e}");
        let t: toml::Table = "strategy = \"sagg-riac\"\nsteps = 10\n[modes]\np1 = nan\n".parse().unwrap();
        let e = to_config(t).unwrap_err().to_string();
        assert!(e.starts_with("modes.p1"), "{e}");
        let t: toml::Table = "strategy = \"wander\"\nsteps = 10\n".parse().unwrap();
        assert!(to_config(t).unwrap_err().to_string().starts_with("strategy"));
    }
}
