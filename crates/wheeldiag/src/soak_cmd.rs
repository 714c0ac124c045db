//! `wheeldiag soak`: arguments to `wheeldiag_campaign::soak`, the summary lines, the bar.

use crate::cli::SoakArgs;
use anyhow::{Result, anyhow};
use wheeldiag_campaign::soak::{SoakOptions, run};

/// Runs `wheeldiag soak`.
pub fn soak(args: SoakArgs, quiet: bool) -> Result<()> {
    let hours = args.minutes.map_or(args.hours, |m| m / 60.0);
    let cycle_minutes = match args.cycle_minutes.as_slice() {
        [lo, hi] => (*lo, *hi),
        _ => return Err(anyhow!("--cycle-minutes takes MIN,MAX")),
    };
    let opts = SoakOptions {
        hours,
        seed: args.seed,
        cycle_minutes,
        keep_diagnoser: args.keep_diagnoser,
        plots: !args.no_plots,
    };
    let bar = crate::progress::MinutesBar::new(quiet)?;
    let r = run(&opts, &args.out, &bar)?;
    if !quiet {
        let s = &r.summary;
        println!(
            "{:.3} h simulated in {} ignition cycles ({} stops, {} sine / {} lane-change / {} step-steer manoeuvres) in {:.1} s wall ({:.0}x real time)",
            s.hours,
            s.cycles.len(),
            s.standstills,
            s.manoeuvres[0],
            s.manoeuvres[1],
            s.manoeuvres[2],
            s.wall_seconds,
            s.real_time_factor
        );
        println!(
            "  {} false alarms ({:.2} per hour){}",
            s.false_alarms.len(),
            s.false_alarms_per_hour,
            s.false_alarms
                .iter()
                .take(10)
                .map(|a| format!(
                    "\n    {:10.3} s  cycle {}  {}",
                    a.detected_at, a.cycle, a.fault
                ))
                .collect::<String>()
        );
        println!(
            "  learnt quantities: {} minutes sampled, {} minutes out of bounds or not finite",
            s.minutes, s.bound_violations
        );
        if s.memory.measured {
            println!(
                "  peak RSS {} kB at 1 h, {} kB at the end ({:+.2} %)",
                s.memory.hwm_1h_kb,
                s.memory.hwm_last_kb,
                100.0 * s.memory.hwm_growth_from_1h
            );
        }
        println!("wrote {}", r.out.display());
    }
    Ok(())
}
