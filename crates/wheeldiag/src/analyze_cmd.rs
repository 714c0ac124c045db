//! `wheeldiag analyze [--model FILE] [--out DIR] [--format text|json|markdown] [--mso-limit N]`:
//! the structural analysis of the diagnoser's model (`wheeldiag_analyze`), printed in one
//! format and, with `--out`, written in all three.

use crate::cli::AnalyzeFormat;
use anyhow::Result;
use std::path::Path;
use wheeldiag_analyze::{Model, Options, analyze as run, format};

/// Runs the analysis and prints it.
pub fn analyze(
    model: Option<&Path>,
    out: Option<&Path>,
    fmt: AnalyzeFormat,
    mso_limit: usize,
) -> Result<()> {
    let model = match model {
        Some(path) => Model::load(path)?,
        None => Model::wheeldiag()?,
    };
    let opts = Options {
        mso_limit,
        ..Options::default()
    };
    let a = run(&model, &opts)?;
    let json = serde_json::to_string_pretty(&a)?;
    let text = format::text(&a);
    let md = format::markdown(&a, &model);
    match fmt {
        AnalyzeFormat::Text => print!("{text}"),
        AnalyzeFormat::Json => println!("{json}"),
        AnalyzeFormat::Markdown => print!("{md}"),
    }
    if let Some(dir) = out {
        let out = wheeldiag_session::output::OutputDir::create(dir)?;
        for (name, body) in [
            ("analysis.txt", &text),
            ("analysis.md", &md),
            ("analysis.json", &json),
        ] {
            wheeldiag_session::output::write_in(&out.path().join(name), body)?;
        }
        out.commit()?;
    }
    Ok(())
}
