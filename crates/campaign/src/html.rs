//! `index.html` of a campaign: the headline numbers per diagnoser variant, the confusion
//! matrix as a heat map, the delay distributions, the fault-detection times against the FTTIs, detection rate against fault magnitude per
//! target family and the worst runs with the command that re-runs each one. One
//! self-contained page (figures as base64 PNG data URIs), from `templates/campaign.html`.

use crate::exec::{Campaign, RunRecord, Shard, Variant};
use crate::metrics::{Metrics, VariantMetrics};
use crate::spec::{families, family};
use crate::{Error, Result};
use base64::Engine;
use base64::engine::general_purpose::STANDARD;
use serde::Serialize;
use std::collections::BTreeMap;
use wheeldiag_report::plot::{Figure, Panel, Series, render_png_bytes};
use wheeldiag_session::score::score;

const TEMPLATE: &str = include_str!("../templates/campaign.html");

#[derive(Serialize)]
struct Headline {
    name: String,
    description: String,
    faults: usize,
    detection_rate: String,
    isolation_accuracy: String,
    false_alarms: usize,
    false_alarms_per_hour: String,
    p50: String,
    p90: String,
    p99: String,
    max: String,
}

#[derive(Serialize)]
struct Cell {
    count: u64,
    style: String,
    title: String,
}

#[derive(Serialize)]
struct Row {
    target: String,
    total: u64,
    cells: Vec<Cell>,
}

#[derive(Serialize)]
struct Image {
    title: String,
    src: String,
}

#[derive(Serialize)]
struct Worst {
    name: String,
    reason: String,
    injected: String,
    diagnosed: String,
    file: String,
}

#[derive(Serialize)]
struct FdtiRow {
    group: String,
    targets: String,
    ftti: String,
    budget: String,
    faults: usize,
    detected: usize,
    p50: String,
    p90: String,
    max: String,
    within_budget: String,
    within_ftti: usize,
}

#[derive(Serialize)]
struct Page {
    name: String,
    description: String,
    seed: u64,
    runs: usize,
    failed_runs: usize,
    fault_free_runs: usize,
    shard: Option<String>,
    headlines: Vec<Headline>,
    columns: Vec<String>,
    rows: Vec<Row>,
    delay_figure: Option<String>,
    reaction: String,
    fdti: Vec<FdtiRow>,
    magnitude_figures: Vec<Image>,
    worst: Vec<Worst>,
}

fn pct(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{:.1} %", 100.0 * v))
}

fn ms(x: Option<f64>) -> String {
    x.map_or("–".into(), |v| format!("{v:.0} ms"))
}

fn headline(name: &str, description: &str, v: &VariantMetrics) -> Headline {
    let d = &v.rates.delay_ms;
    Headline {
        name: name.into(),
        description: description.into(),
        faults: v.rates.faults,
        detection_rate: pct(v.rates.detection_rate),
        isolation_accuracy: pct(v.rates.isolation_accuracy),
        false_alarms: v.false_alarms,
        false_alarms_per_hour: v
            .false_alarms_per_hour
            .map_or("–".into(), |x| format!("{x:.1}")),
        p50: ms(d.p50),
        p90: ms(d.p90),
        p99: ms(d.p99),
        max: ms(d.max),
    }
}

fn png(fig: &Figure<'_>, w: u32, h: u32) -> Result<String> {
    let bytes = render_png_bytes(fig, w, h).map_err(Error::Figure)?;
    Ok(format!("data:image/png;base64,{}", STANDARD.encode(bytes)))
}

/// Heat-map rows: injected target (VEHICLE_TARGETS order) × diagnosed (the same, then
/// `unknown`, `missed`); colour = share of the row.
fn confusion(m: &VariantMetrics) -> (Vec<String>, Vec<Row>) {
    let mut columns: Vec<String> = wheeldiag_core::FaultTarget::VEHICLE_TARGETS
        .iter()
        .map(ToString::to_string)
        .filter(|t| m.confusion.values().any(|r| r.contains_key(t)) || m.confusion.contains_key(t))
        .collect();
    for extra in ["unknown", "missed"] {
        if m.confusion.values().any(|r| r.contains_key(extra)) {
            columns.push(extra.into());
        }
    }
    let rows = wheeldiag_core::FaultTarget::VEHICLE_TARGETS
        .iter()
        .map(ToString::to_string)
        .filter_map(|t| m.confusion.get(&t).map(|r| (t, r)))
        .map(|(t, r)| {
            let total: u64 = r.values().sum();
            let cells = columns
                .iter()
                .map(|c| {
                    let n = r.get(c).copied().unwrap_or(0);
                    let share = if total > 0 {
                        n as f64 / total as f64
                    } else {
                        0.0
                    };
                    let hue = if *c == t {
                        140
                    } else if c == "missed" {
                        0
                    } else {
                        30
                    };
                    let style = if n == 0 {
                        String::new()
                    } else {
                        format!("background:hsl({hue},70%,{:.0}%)", 92.0 - 52.0 * share)
                    };
                    Cell {
                        count: n,
                        style,
                        title: format!("{t} → {c}: {n} of {total} ({:.0} %)", 100.0 * share),
                    }
                })
                .collect();
            Row {
                target: t,
                total,
                cells,
            }
        })
        .collect();
    (columns, rows)
}

/// Empirical CDFs of the detection delay per target family (full diagnoser).
fn delay_figure(records: &[RunRecord]) -> Result<Option<String>> {
    let mut by_family: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for r in records.iter().filter(|r| r.error.is_none()) {
        let faults: Vec<wheeldiag_session::score::InjectedFault> = r
            .plan
            .faults
            .iter()
            .map(|f| wheeldiag_session::score::InjectedFault {
                target: f.target.clone(),
                start: f.start,
                end: f.end,
            })
            .collect();
        let events = r
            .events
            .get(Variant::Full.as_str())
            .map(Vec::as_slice)
            .unwrap_or(&[]);
        let s = score(&faults, events, r.plan.duration);
        for fs in &s.faults {
            if let Some(d) = fs.delay {
                by_family
                    .entry(family(&fs.fault.target))
                    .or_default()
                    .push(d * 1e3);
            }
        }
    }
    if by_family.is_empty() {
        return Ok(None);
    }
    let curves: Vec<(String, Vec<f64>, Vec<f64>)> = families()
        .into_iter()
        .filter_map(|f| by_family.remove(&f).map(|d| (f, d)))
        .map(|(f, mut d)| {
            d.sort_by(f64::total_cmp);
            let n = d.len();
            let y: Vec<f64> = (0..=n).map(|i| i as f64 / n as f64).collect();
            d.insert(0, 0.0);
            (format!("{f} ({n})"), d, y)
        })
        .collect();
    let mut panel = Panel::new(
        "Detection delay, cumulative share of the detected faults",
        "share [-]",
    )
    .with_y_range(0.0, 1.0);
    for (label, x, y) in &curves {
        panel = panel.with(Series::step(label.clone(), x, y));
    }
    let fig = Figure::new(
        "Detection delay per target family (full diagnoser)",
        "delay [ms]",
    )
    .with_panel(panel);
    png(&fig, 1100, 520).map(Some)
}

/// Detection rate against magnitude, one figure per target family, one line per kind; x is
/// the bin centre as a fraction of the range of magnitudes drawn (the table in metrics.json has units).
fn magnitude_figures(m: &VariantMetrics) -> Result<Vec<Image>> {
    let mut out = Vec::new();
    for fam in families() {
        let Some(kinds) = m.detection_vs_magnitude.get(&fam) else {
            continue;
        };
        let curves: Vec<(String, Vec<f64>, Vec<f64>)> = kinds
            .iter()
            .map(|(k, bins)| {
                let lo = bins.first().map_or(0.0, |b| b.lo);
                let hi = bins.last().map_or(1.0, |b| b.hi);
                let span = if hi > lo { hi - lo } else { 1.0 };
                let x = bins
                    .iter()
                    .map(|b| (0.5 * (b.lo + b.hi) - lo) / span)
                    .collect();
                let y = bins
                    .iter()
                    .map(|b| {
                        if b.faults > 0 {
                            b.detected as f64 / b.faults as f64
                        } else {
                            f64::NAN
                        }
                    })
                    .collect();
                (format!("{k} {lo:.3}..{hi:.3}"), x, y)
            })
            .collect();
        let mut panel =
            Panel::new(format!("{fam}: detection rate"), "detected [-]").with_y_range(0.0, 1.05);
        for (label, x, y) in &curves {
            panel = panel.with(Series::solid(label.clone(), x, y));
        }
        let fig = Figure::new(fam.clone(), "magnitude, position in the sampled range [-]")
            .with_panel(panel)
            .with_x_range(0.0, 1.0);
        out.push(Image {
            title: fam,
            src: png(&fig, 560, 360)?,
        });
    }
    Ok(out)
}

/// The page.
pub fn render(
    c: &Campaign,
    records: &[RunRecord],
    m: &Metrics,
    shard: Option<Shard>,
) -> Result<String> {
    let mut headlines = Vec::new();
    if m.variants.is_empty() {
        headlines.push(headline(
            Variant::Full.as_str(),
            Variant::Full.describe(),
            &m.full,
        ));
    } else {
        for v in Variant::ALL {
            if let Some(vm) = m.variants.get(v.as_str()) {
                headlines.push(headline(v.as_str(), v.describe(), vm));
            }
        }
    }
    let (columns, rows) = confusion(&m.full);
    let page = Page {
        name: c.spec.name.clone(),
        description: c.spec.description.clone(),
        seed: c.spec.seed,
        runs: m.runs,
        failed_runs: m.failed_runs,
        fault_free_runs: m.fault_free_runs,
        shard: shard.map(|s| format!("{}/{}", s.k, s.n)),
        headlines,
        columns,
        rows,
        delay_figure: delay_figure(records)?,
        reaction: ms(Some(m.fdti.reaction_ms)),
        fdti: m
            .fdti
            .groups
            .iter()
            .map(|g| FdtiRow {
                group: g.group.into(),
                targets: g.targets.into(),
                ftti: ms(Some(g.ftti_ms)),
                budget: ms(Some(g.budget_ms)),
                faults: g.faults,
                detected: g.detected,
                p50: ms(g.fdti_ms.p50),
                p90: ms(g.fdti_ms.p90),
                max: ms(g.fdti_ms.max),
                within_budget: format!("{} ({})", g.within_budget, pct(g.within_budget_share)),
                within_ftti: g.within_ftti,
            })
            .collect(),
        magnitude_figures: magnitude_figures(&m.full)?,
        worst: m
            .worst
            .iter()
            .map(|w| Worst {
                name: w.name.clone(),
                reason: w.reason.clone(),
                injected: w.injected.clone(),
                diagnosed: w.diagnosed.clone(),
                file: format!("worst/{}.toml", w.name),
            })
            .collect(),
    };
    let mut env = minijinja::Environment::new();
    env.add_template("campaign.html", TEMPLATE)
        .map_err(Error::TemplateParse)?;
    env.get_template("campaign.html")?
        .render(minijinja::value::Serde(&page))
        .map_err(Error::TemplateRender)
}
