//! Campaign speed (BENCHMARKS.md): one ten-second run of `campaigns/broad.toml` (vehicle with
//! four drives at 20 kHz, sensors, one fault, the full integrated diagnoser, all in memory),
//! and the same with the three baseline diagnosers beside it. The 1,000-run wall time and the
//! `--jobs 1` / `--jobs 2` scaling are measured with the CLI (see BENCHMARKS.md).

use std::sync::atomic::{AtomicU64, Ordering};
use wheeldiag_campaign::exec::{Campaign, Variant, run_one};

fn main() {
    divan::main();
}

fn broad() -> Campaign {
    let text = include_str!("../../../campaigns/broad.toml");
    Campaign::new(text, "campaigns/broad.toml").unwrap()
}

static NEXT: AtomicU64 = AtomicU64::new(0);

/// One run (a different run index each time: a mix of targets, kinds and manoeuvres).
#[divan::bench(sample_count = 20)]
fn broad_run_full(b: divan::Bencher) {
    let c = broad();
    b.bench(|| {
        let i = NEXT.fetch_add(1, Ordering::Relaxed) % c.spec.runs;
        run_one(&c, i, &[Variant::Full])
    });
}

/// One run diagnosed by all four variants (`--baseline`).
#[divan::bench(sample_count = 10)]
fn broad_run_baseline(b: divan::Bencher) {
    let c = broad();
    b.bench(|| {
        let i = NEXT.fetch_add(1, Ordering::Relaxed) % c.spec.runs;
        run_one(&c, i, &Variant::ALL)
    });
}
