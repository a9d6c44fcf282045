//! `--set PATH=VALUE` overrides, applied to the typed experiment.
use anyhow::{anyhow, bail, Context, Result};
use serde::de::DeserializeOwned;
use serde::Serialize;

use super::ron_options;

/// Parses an override value as RON (`64`, `0.5`, `true`, `"text"`, `(1, 2)`). A bare word
/// that is not RON is taken as a string, so `--set scene=scenes/a.obj` works unquoted.
pub fn parse_value(text: &str) -> Result<ron::Value> {
    match ron_options().from_str::<ron::Value>(text) {
        Ok(v) => Ok(v),
        Err(_) => Ok(ron::Value::String(text.to_string())),
    }
}

/// Sets one field of a variant's parameter struct by name, with the struct's own
/// validation (unknown fields list the valid ones).
pub fn set_field<P: Serialize + DeserializeOwned>(params: &P, variant: &str, field: &str, value: ron::Value) -> Result<P> {
    let text = ron::to_string(params).context("serialising parameters")?;
    let mut v: ron::Value = ron_options().from_str(&text).context("re-reading parameters")?;
    match &mut v {
        ron::Value::Map(m) => {
            m.insert(ron::Value::String(field.to_string()), value);
        }
        _ => bail!("`{variant}` has no parameters (cannot set `{field}`)"),
    }
    P::deserialize(v).map_err(|e| anyhow!("{variant}.{field}: {e}"))
}

/// `slot=variant` or `slot=variant(field: value, ...)`.
pub fn parse_variant<E: DeserializeOwned>(slot: &str, text: &str, names: &[&str], with_name: fn(&str) -> Option<E>) -> Result<E> {
    let t = text.trim();
    if let Some(e) = with_name(t) {
        return Ok(e);
    }
    if t.chars().all(|c| c.is_alphanumeric() || c == '_') {
        bail!("unknown {slot} variant `{t}`; valid choices: {}", names.join(", "));
    }
    ron_options().from_str::<E>(t).map_err(|e| anyhow!("--set {slot}={t}: {e}; valid variants: {}", names.join(", ")))
}
