//! `wheeldiag presets [NAME]`: the built-in presets with every parameter, unit and source.

use anyhow::{Result, bail};
use std::fmt::Write as _;
use wheeldiag_sim::preset::{Preset, PresetKind, names};

const KINDS: [PresetKind; 3] = [PresetKind::Vehicle, PresetKind::Motor, PresetKind::Sensors];

/// The listing, as text: every preset, or only `only`.
pub fn listing(only: Option<&str>) -> Result<String> {
    let mut out = String::new();
    let mut found = false;
    for kind in KINDS {
        for name in names(kind) {
            if only.is_some_and(|o| o != name) {
                continue;
            }
            found = true;
            let p = Preset::builtin(kind, name)?;
            write_preset(&mut out, kind, &p)?;
        }
    }
    if !found {
        let all: Vec<&str> = KINDS.iter().flat_map(|k| names(*k)).collect();
        bail!(
            "no preset named {:?} (built-in: {})",
            only.unwrap_or_default(),
            all.join(", ")
        );
    }
    Ok(out)
}

fn write_preset(out: &mut String, kind: PresetKind, p: &Preset) -> Result<()> {
    writeln!(out, "[{}] preset = \"{}\"", kind.table(), p.name)?;
    for line in wrap(&p.description, 96) {
        writeln!(out, "  {line}")?;
    }
    let name_w = p
        .params
        .iter()
        .map(|x| x.name.len())
        .max()
        .unwrap_or(4)
        .max(9);
    let value_w = p
        .params
        .iter()
        .map(|x| value_text(&x.value).len())
        .max()
        .unwrap_or(5)
        .max(5);
    let unit_w = p
        .params
        .iter()
        .map(|x| x.unit.len())
        .max()
        .unwrap_or(4)
        .max(4);
    writeln!(
        out,
        "  {:name_w$}  {:>value_w$}  {:unit_w$}  source",
        "parameter", "value", "unit"
    )?;
    for x in &p.params {
        writeln!(
            out,
            "  {:name_w$}  {:>value_w$}  {:unit_w$}  {}",
            x.name,
            value_text(&x.value),
            x.unit,
            x.source
        )?;
    }
    writeln!(out)?;
    Ok(())
}

fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("\"{s}\""),
        other => other.to_string(),
    }
}

fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        if !line.is_empty() && line.len() + word.len() + 1 > width {
            lines.push(std::mem::take(&mut line));
        }
        if !line.is_empty() {
            line.push(' ');
        }
        line.push_str(word);
    }
    if !line.is_empty() {
        lines.push(line);
    }
    lines
}
