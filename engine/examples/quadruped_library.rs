//! Writes the quadruped's teacher library (see
//! `babble_engine::social::teacher::SynergyLibrary`): random synergies run
//! on the quadruped, and the outcome of each.
//!
//! ```sh
//! cargo run --release -p babble-engine --example quadruped_library -- \
//!     [--size 4000] [--seed 1] [--quadruped body.toml] [--out assets/teachers/quadruped.toml]
//! ```
//!
//! `--quadruped` reads a `[quadruped]` table (the default body without it);
//! a run uses the library only if its `[quadruped]` is the library's.

use std::time::Instant;

use babble_engine::body::quadruped::QuadrupedConfig;
use babble_engine::social::teacher::SynergyLibrary;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let (mut size, mut seed, mut body, mut out) = (4000usize, 1u64, None, "assets/teachers/quadruped.toml".to_owned());
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = || args.next().ok_or(format!("{flag} needs a value"));
        match flag.as_str() {
            "--size" => size = value()?.parse()?,
            "--seed" => seed = value()?.parse()?,
            "--quadruped" => body = Some(value()?),
            "--out" => out = value()?,
            _ => return Err(format!("unknown flag {flag}: --size N, --seed S, --quadruped FILE, --out FILE").into()),
        }
    }
    let config = match body {
        Some(path) => {
            #[derive(serde::Deserialize)]
            struct Body {
                quadruped: QuadrupedConfig,
            }
            toml::from_str::<Body>(&std::fs::read_to_string(&path)?)?.quadruped
        }
        None => QuadrupedConfig::default(),
    };
    config.validate()?;
    let t0 = Instant::now();
    let library = SynergyLibrary::build(&config, size, seed);
    let head = format!(
        "# The quadruped's teacher: {size} random synergies (seed {seed}) and the outcome (u, v, θ) of each,\n\
         # made by `cargo run --release -p babble-engine --example quadruped_library -- --size {size} --seed {seed}`.\n"
    );
    std::fs::write(&out, head + &toml::to_string(&library)?)?;
    eprintln!("{size} synergies in {:.1} s: {out}", t0.elapsed().as_secs_f64());
    Ok(())
}
