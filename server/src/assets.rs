//! Finding babble's `assets/` folder: presets and test-goal sets.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use babble_engine::Config;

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

/// A preset's TOML, parsed but not yet typed (overrides apply to it first).
pub fn preset_table(assets: &Path, name: &str) -> Result<toml::Table> {
    let path = assets.join("presets").join(format!("{name}.toml"));
    if !path.is_file() {
        let known = preset_names(assets).unwrap_or_default().join(", ");
        bail!("unknown preset `{name}` (known: {known})");
    }
    let text = std::fs::read_to_string(&path).with_context(|| format!("reading {}", path.display()))?;
    let mut table: toml::Table = text.parse().with_context(|| format!("parsing {}", path.display()))?;
    table.entry("name").or_insert_with(|| toml::Value::String(name.to_owned()));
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
    format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_owned()))
}

/// Types a table into a [`Config`] and validates it; errors name the field.
pub fn to_config(table: toml::Table) -> Result<Config> {
    let config: Config = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        let path = e.path().to_string();
        // The TOML error repeats the key on a second line; the path says it already.
        let inner = e.into_inner().to_string();
        anyhow::anyhow!("{path}: {}", inner.lines().next().unwrap_or_default().trim())
    })?;
    config.validate()?;
    Ok(config)
}

/// Loads a preset with overrides into a validated config.
pub fn load_config(assets: &Path, preset: &str, overrides: &[String]) -> Result<Config> {
    let mut table = preset_table(assets, preset)?;
    apply_overrides(&mut table, overrides)?;
    to_config(table).with_context(|| format!("preset `{preset}`"))
}

/// A test-goal set: a CSV of `x,y` rows with a header.
pub fn test_goals(assets: &Path, name: &str) -> Result<Vec<[f64; 2]>> {
    let path = assets.join("test-goals").join(name);
    let mut reader = csv::Reader::from_path(&path).with_context(|| format!("reading {}", path.display()))?;
    let mut goals = Vec::new();
    for (i, row) in reader.deserialize::<(f64, f64)>().enumerate() {
        let (x, y) = row.with_context(|| format!("{} row {}", path.display(), i + 2))?;
        goals.push([x, y]);
    }
    if goals.is_empty() {
        bail!("{} holds no test goals", path.display());
    }
    Ok(goals)
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let e = to_config(t).unwrap_err().to_string();
        assert!(e.starts_with("reaching.timeout"), "{e}");
        let t: toml::Table = "strategy = \"sagg-riac\"\nsteps = 10\n[modes]\np1 = nan\n".parse().unwrap();
        let e = to_config(t).unwrap_err().to_string();
        assert!(e.starts_with("modes.p1"), "{e}");
        let t: toml::Table = "strategy = \"wander\"\nsteps = 10\n".parse().unwrap();
        assert!(to_config(t).unwrap_err().to_string().starts_with("strategy"));
    }
}
