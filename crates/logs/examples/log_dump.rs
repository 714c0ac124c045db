//! Prints a measurement log (any format of `wheeldiag_logs`: `.csv`, `.parquet`, `.mf4`) as
//! CSV on standard output, through `wheeldiag_logs::open`: a header of channel names, then one
//! line per row, each value in Rust's shortest round-trip form (`NaN` for a missing sample), so
//! that another tool can compare the values bit for bit. Used by scripts/mdf4-interop.sh.
//!
//! `cargo run -p wheeldiag-logs --example log_dump -- FILE`

use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::io::Write;
use std::path::PathBuf;

fn main() -> Result<()> {
    let path: PathBuf = std::env::args_os()
        .nth(1)
        .context("usage: log_dump FILE")?
        .into();
    let mut src = wheeldiag_logs::open(&path)?;
    let stdout = std::io::stdout();
    let mut out = std::io::BufWriter::new(stdout.lock());
    writeln!(out, "{}", src.columns().join(","))?;
    let mut row = vec![f64::NAN; src.columns().len()];
    let mut line = String::new();
    while src.next_row(&mut row)? {
        line.clear();
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            write!(line, "{v:?}")?;
        }
        line.push('\n');
        out.write_all(line.as_bytes())?;
    }
    out.flush()?;
    Ok(())
}
