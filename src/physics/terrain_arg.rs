//! physics/terrain_arg: the `--terrain SPEC` command-line shorthand.
//!
//! Owns: turning `flat`, `slope:DEG`, `bumps[:H[:WAVELENGTH]]`,
//! `random:SEED[:AMPLITUDE[:CORRELATION]]` (joined by `+`) into overrides of the model
//! file's `terrain` keys. The spec first resets the terrain to flat, then adds each part.

use toml::Value;

/// Bump height used by `bumps` without a value, m.
pub const DEFAULT_BUMP_HEIGHT: f64 = 0.1;
/// Bump wavelength used by `bumps` without a value, m.
pub const DEFAULT_BUMP_WAVELENGTH: f64 = 2.5;
/// Relief amplitude used by `random:SEED` without a value, m.
pub const DEFAULT_RANDOM_AMPLITUDE: f64 = 0.05;
/// Relief correlation length used by `random:SEED` without a value, m.
pub const DEFAULT_RANDOM_CORRELATION: f64 = 1.0;

/// The `(key path, value)` overrides a terrain spec stands for.
pub fn overrides(spec: &str) -> Result<Vec<(String, Value)>, String> {
    let mut out = vec![
        ("terrain.slope_deg".to_string(), Value::Float(0.0)),
        ("terrain.bumps.height".to_string(), Value::Float(0.0)),
        ("terrain.random.amplitude".to_string(), Value::Float(0.0)),
        ("terrain.boxes".to_string(), Value::Array(Vec::new())),
    ];
    for part in spec.split('+') {
        let mut fields = part.trim().split(':');
        let kind = fields.next().unwrap_or("");
        let args: Vec<&str> = fields.collect();
        match kind {
            "flat" => no_args(kind, &args)?,
            "slope" => {
                let deg = number(kind, args.first().copied(), None)?;
                at_most(kind, &args, 1)?;
                out.push(("terrain.slope_deg".into(), Value::Float(deg)));
            }
            "bumps" => {
                at_most(kind, &args, 2)?;
                let h = number(kind, args.first().copied(), Some(DEFAULT_BUMP_HEIGHT))?;
                let w = number(kind, args.get(1).copied(), Some(DEFAULT_BUMP_WAVELENGTH))?;
                out.push(("terrain.bumps.height".into(), Value::Float(h)));
                out.push(("terrain.bumps.wavelength".into(), Value::Float(w)));
            }
            "random" => {
                at_most(kind, &args, 3)?;
                let seed = args.first().ok_or("`random` needs a seed, e.g. random:7")?;
                let seed: i64 = seed.parse().map_err(|_| format!("`{seed}` is not a seed (a whole number)"))?;
                let a = number(kind, args.get(1).copied(), Some(DEFAULT_RANDOM_AMPLITUDE))?;
                let c = number(kind, args.get(2).copied(), Some(DEFAULT_RANDOM_CORRELATION))?;
                out.push(("terrain.random.seed".into(), Value::Integer(seed)));
                out.push(("terrain.random.amplitude".into(), Value::Float(a)));
                out.push(("terrain.random.correlation".into(), Value::Float(c)));
            }
            other => return Err(format!("unknown terrain kind `{other}`")),
        }
    }
    Ok(out)
}

fn no_args(kind: &str, args: &[&str]) -> Result<(), String> {
    at_most(kind, args, 0)
}

fn at_most(kind: &str, args: &[&str], n: usize) -> Result<(), String> {
    if args.len() > n {
        return Err(format!("`{kind}` takes at most {n} value(s)"));
    }
    Ok(())
}

fn number(kind: &str, s: Option<&str>, default: Option<f64>) -> Result<f64, String> {
    match (s, default) {
        (Some(s), _) => s.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or(format!("`{s}` is not a number")),
        (None, Some(d)) => Ok(d),
        (None, None) => Err(format!("`{kind}` needs a value, e.g. {kind}:8")),
    }
}
