//! The config reference (`docs/guide/config.md`) names every config field.
//!
//! Each preset in `assets/presets/` is read as the command line reads it (its
//! body description from `assets/bodies/` merged in as the body's section),
//! typed into a [`Config`], serialised back to TOML and walked: every dotted
//! key it holds must appear in the reference, written in backticks
//! (`` `reaching.timeout` ``). The default config is walked too. Optional
//! sections (a McSAGG-RIAC constraint, the quadruped's control window) are
//! seen in the presets that set them, so a field added to the config types
//! without a line in the reference fails this test.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

use babble_engine::Config;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the workspace holds the engine").to_path_buf()
}

/// A preset's table, with `assets/bodies/BODY.toml` as its body's section (the
/// preset's own keys in that section win), as `babble` reads it.
fn preset_table(assets: &Path, path: &Path) -> toml::Table {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let mut table: toml::Table = text.parse().unwrap_or_else(|e| panic!("parsing {}: {e}", path.display()));
    table.entry("name").or_insert_with(|| toml::Value::String(path.file_stem().unwrap().to_string_lossy().into_owned()));
    if let Some(body) = table.get("body").and_then(toml::Value::as_str).map(str::to_owned) {
        let file = assets.join("bodies").join(format!("{body}.toml"));
        if file.is_file() {
            let mut section: toml::Table = std::fs::read_to_string(&file).unwrap().parse().unwrap();
            if let Some(own) = table.get(&body).and_then(toml::Value::as_table) {
                section.extend(own.clone());
            }
            table.insert(body, toml::Value::Table(section));
        }
    }
    table
}

/// Every dotted key below `prefix` whose value is not a table (arrays of
/// tables are walked through their elements, so `[[maturation.window.x]]`
/// gives `maturation.window.x.key`).
fn keys(prefix: &str, value: &toml::Value, out: &mut BTreeSet<String>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                keys(&path, v, out);
            }
        }
        toml::Value::Array(items) if items.iter().any(toml::Value::is_table) => {
            for item in items {
                keys(prefix, item, out);
            }
        }
        _ => {
            out.insert(prefix.to_owned());
        }
    }
}

fn config_keys(config: &Config, out: &mut BTreeSet<String>) {
    let value = toml::Value::try_from(config).expect("a config serialises to TOML");
    keys("", &value, out);
}

/// The keys of the default config and of every preset, each with where it was seen first.
fn every_key() -> Vec<(String, String)> {
    let assets = root().join("assets");
    let mut seen: Vec<(String, String)> = Vec::new();
    let mut add = |config: &Config, source: &str| {
        let mut ks = BTreeSet::new();
        config_keys(config, &mut ks);
        for k in ks {
            if !seen.iter().any(|(s, _)| *s == k) {
                seen.push((k, source.to_owned()));
            }
        }
    };
    // The default: a minimal config, every other field at its default.
    let minimal: Config = toml::from_str("strategy = \"sagg-riac\"\nsteps = 1").expect("a minimal config");
    add(&minimal, "the default config");
    let mut presets: Vec<PathBuf> = std::fs::read_dir(assets.join("presets"))
        .expect("assets/presets")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    presets.sort();
    assert!(presets.len() > 10, "expected the presets in {}", assets.join("presets").display());
    for path in &presets {
        let table = preset_table(&assets, path);
        let config: Config = toml::Value::Table(table).try_into().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        config.validate().unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        add(&config, &format!("preset {}", path.file_stem().unwrap().to_string_lossy()));
    }
    seen
}

#[test]
fn every_config_field_is_in_the_reference() {
    let doc_path = root().join("docs/guide/config.md");
    let doc = std::fs::read_to_string(&doc_path).unwrap_or_else(|e| panic!("reading {}: {e}", doc_path.display()));
    let missing: Vec<String> =
        every_key().into_iter().filter(|(k, _)| !doc.contains(&format!("`{k}`"))).map(|(k, source)| format!("`{k}` (seen in {source})")).collect();
    assert!(missing.is_empty(), "docs/guide/config.md does not document these config fields:\n  {}", missing.join("\n  "));
}

#[test]
fn the_walk_sees_the_optional_sections() {
    // A guard on the test itself: if the presets stopped setting these, the
    // reference test would no longer see their fields.
    let keys: Vec<String> = every_key().into_iter().map(|(k, _)| k).collect();
    for section in ["arm.", "reaching.", "episodic.", "quadruped.", "synergy.", "competence.", "regions.", "modes.", "evaluation.", "memory.", "maturation."] {
        assert!(keys.iter().any(|k| k.starts_with(section)), "no key under `{section}` in the default config or any preset");
    }
}

/// Prints every key (run with `--ignored --nocapture` to list them when writing the reference).
#[test]
#[ignore]
fn list_every_key() {
    for (k, source) in every_key() {
        println!("{k}\t{source}");
    }
}
