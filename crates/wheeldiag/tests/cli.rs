//! Every test of the `wheeldiag` command line, in one integration-test binary (one link).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn wheeldiag(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_wheeldiag"))
        .args(args)
        .output()
        .expect("wheeldiag runs")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("wd-cli-{}-{name}", std::process::id()));
    if d.exists() {
        std::fs::remove_dir_all(&d).unwrap();
    }
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

const SHORT: &str = r#"
name = "short-drive"
duration = 0.5
seed = 3

[initial]
vx = 10.0

[driver]
throttle = 0.3
steer = 0.01

[[fault]]
target = "sensor.yaw_rate"
kind = "offset"
value = 0.05
start = 0.2
end = 0.3
"#;

#[test]
fn simulate_writes_trace_plots_diagnosis_and_recording() {
    let dir = scratch("sim");
    let scenario = write(&dir, "s.toml", SHORT);
    let out = dir.join("out");
    let o = wheeldiag(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--record",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));

    let diag: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("diagnosis.json")).unwrap())
            .unwrap();
    assert_eq!(diag["schema"], "wheeldiag.diagnosis.v1");
    assert_eq!(diag["scenario"], "short-drive");
    assert_eq!(diag["duration"], 0.5);
    assert!(diag["events"].is_array());

    for png in [
        "vehicle.png",
        "wheels.png",
        "torques.png",
        "motor_fl.png",
        "motor_rr.png",
    ] {
        let bytes = std::fs::read(out.join(png)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{png}");
    }

    let vehicle = std::fs::read_to_string(out.join("record/vehicle.csv")).unwrap();
    let mut lines = vehicle.lines();
    assert_eq!(
        lines.next().unwrap(),
        "t,ax,ay,yaw_rate,vx,vx_gps,steer,omega_fl,omega_fr,omega_rl,omega_rr,\
         torque_cmd_fl,torque_cmd_fr,torque_cmd_rl,torque_cmd_rr"
    );
    assert_eq!(lines.count(), 500, "1 kHz for 0.5 s");
    let motor = std::fs::read_to_string(out.join("record/motor_fl.csv")).unwrap();
    let mut lines = motor.lines();
    assert_eq!(lines.next().unwrap(), "t,ia,ib,theta,omega_r,vd,vq");
    assert_eq!(lines.count(), 10_000, "20 kHz for 0.5 s");
    let meta: toml::Table =
        toml::from_str(&std::fs::read_to_string(out.join("record/meta.toml")).unwrap()).unwrap();
    assert_eq!(meta["kind"].as_str(), Some("vehicle"));
    assert_eq!(meta["park"].as_str(), Some("q-on-a"));
    assert_eq!(meta["vehicle"]["preset"].as_str(), Some("e-class-sedan"));
    assert_eq!(meta["motor"]["preset"].as_str(), Some("ac6-100kw-ipmsm"));

    // The GPS column is empty until the first fix arrives, then filled.
    let first_row = vehicle.lines().nth(1).unwrap();
    assert_eq!(first_row.split(',').nth(5), Some(""));
    let last_row = vehicle.lines().last().unwrap();
    assert!(last_row.split(',').nth(5).unwrap().parse::<f64>().is_ok());
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn the_same_scenario_and_seed_give_identical_bytes() {
    let dir = scratch("det");
    let scenario = write(&dir, "s.toml", SHORT);
    let run = |name: &str| {
        let out = dir.join(name);
        let o = wheeldiag(&[
            "simulate",
            scenario.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--record",
            "--no-plots",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        out
    };
    let (a, b) = (run("a"), run("b"));
    for f in [
        "trace/vehicle.csv",
        "trace/motor_rl.csv",
        "record/vehicle.csv",
        "record/motor_fr.csv",
        "diagnosis.json",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f}"
        );
    }
    // A different seed changes the noise.
    let other = write(&dir, "s2.toml", &SHORT.replace("seed = 3", "seed = 4"));
    let out = dir.join("c");
    let o = wheeldiag(&[
        "simulate",
        other.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--record",
        "--no-plots",
    ]);
    assert!(o.status.success());
    assert_ne!(
        std::fs::read(a.join("record/vehicle.csv")).unwrap(),
        std::fs::read(out.join("record/vehicle.csv")).unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs a bad scenario: must fail, name the expected words on stderr, and leave no output.
fn rejects(name: &str, text: &str, expect: &[&str]) {
    let dir = scratch(name);
    let scenario = write(&dir, "bad.toml", text);
    let out = dir.join("out");
    let o = wheeldiag(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{name}: accepted");
    for e in expect {
        assert!(err.contains(e), "{name}: {e:?} not in {err:?}");
    }
    assert!(!out.exists(), "{name}: output folder left behind");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left.len(), 1, "{name}: {left:?}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_scenarios_fail_with_key_value_and_line_and_leave_nothing() {
    rejects(
        "unknown-key",
        &SHORT.replace("seed = 3", "seed = 3\nsped = 2"),
        &["line 5", "sped"],
    );
    rejects(
        "wrong-type",
        &SHORT.replace("duration = 0.5", "duration = \"long\""),
        &["line 3"],
    );
    rejects(
        "negative-duration",
        &SHORT.replace("duration = 0.5", "duration = -2.0"),
        &["line 3", "duration", "-2"],
    );
    rejects(
        "end-before-start",
        &SHORT.replace("end = 0.3", "end = 0.1"),
        &["line 18", "fault[1].end", "0.1"],
    );
    rejects(
        "throttle",
        &SHORT.replace("throttle = 0.3", "throttle = 1.3"),
        &["line 10", "driver.throttle", "1.3"],
    );
    rejects(
        "target",
        &SHORT.replace("sensor.yaw_rate", "sensor.yaw"),
        &["line 14", "fault[1].target", "sensor.yaw"],
    );
    rejects(
        "kind",
        &SHORT.replace("\"offset\"", "\"jitter\""),
        &["line 15", "fault[1].kind", "jitter"],
    );
    rejects(
        "preset-override",
        &format!("{SHORT}\n[vehicle]\nmass = -5.0\n"),
        &["line 21", "vehicle.mass", "-5"],
    );
    rejects(
        "unknown-override",
        &format!("{SHORT}\n[motor]\nresistance = 1.0\n"),
        &["line 21", "motor.resistance"],
    );
}

#[test]
fn presets_lists_every_parameter_with_unit_and_source() {
    let o = wheeldiag(&["presets"]);
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    for want in [
        "e-class-sedan",
        "ac6-100kw-ipmsm",
        "lab-pmsm",
        "production",
        "0.008296",
        "Table 4",
    ] {
        assert!(text.contains(want), "{want} missing from presets listing");
    }
    let o = wheeldiag(&["presets", "nope"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("nope"));
}

/// Simulates `text` with `--record`, then diagnoses the recording; returns both folders.
fn record_and_replay(name: &str, text: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = scratch(name);
    let scenario = write(&dir, "s.toml", text);
    let live = dir.join("live");
    let o = wheeldiag(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        live.to_str().unwrap(),
        "--record",
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let replay = dir.join("replay");
    let o = wheeldiag(&[
        "diagnose",
        live.join("record").to_str().unwrap(),
        "--out",
        replay.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (dir, live, replay)
}

fn events(dir: &Path) -> serde_json::Value {
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("diagnosis.json")).unwrap())
            .unwrap();
    v["events"].clone()
}

/// The replay runs each motor's low level on its log's thread and hands only its event
/// changes to the integrated decision: motor-sensor faults in the vehicle (Table 6) and on
/// the bench must still come out as live.
#[test]
fn motor_sensor_faults_replay_to_the_live_decision_in_the_vehicle_and_on_the_bench() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/paper");
    for (name, file, want) in [
        (
            "replay-low-vehicle",
            "vehicle-fl-current-a.toml",
            "motor.fl.current_a",
        ),
        (
            "replay-low-bench",
            "fig9-ac6-torque-control.toml",
            "motor.bench.position",
        ),
    ] {
        let text = std::fs::read_to_string(root.join(file)).unwrap();
        let (dir, live, replay) = record_and_replay(name, &text);
        let live_events = events(&live);
        let faults: Vec<&str> = live_events
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|e| e["fault"].as_str())
            .collect();
        assert!(faults.contains(&want), "{file}: {faults:?}");
        assert_eq!(live_events, events(&replay), "{file}");
        let low = if file.starts_with("fig9") {
            "lowlevel_bench.csv"
        } else {
            "lowlevel_fl.csv"
        };
        assert_eq!(
            std::fs::read(live.join("trace").join(low)).unwrap(),
            std::fs::read(replay.join("trace").join(low)).unwrap(),
            "{file}: {low}"
        );
        std::fs::remove_dir_all(&dir).ok();
    }
}

#[test]
fn a_csv_recording_replays_to_the_live_diagnosis() {
    let text = SHORT
        .replace("duration = 0.5", "duration = 1.5")
        .replace("value = 0.05", "value = 0.2")
        .replace("end = 0.3", "end = 1.0");
    let (dir, live, replay) = record_and_replay("replay", &text);
    assert_eq!(events(&live), events(&replay));
    let d: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(replay.join("diagnosis.json")).unwrap())
            .unwrap();
    assert_eq!(d["scenario"], "short-drive");
    assert_eq!(d["duration"], 1.5);
    // The residual traces agree sample for sample.
    assert_eq!(
        std::fs::read(live.join("trace/residuals.csv")).unwrap(),
        std::fs::read(replay.join("trace/residuals.csv")).unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_logs_give_clear_errors_or_flagged_samples_never_a_panic() {
    let (dir, live, _) = record_and_replay("badlogs", SHORT);
    let rec = live.join("record");
    let vehicle = std::fs::read_to_string(rec.join("vehicle.csv")).unwrap();
    let run = |name: &str, edit: &dyn Fn(&Path)| {
        let copy = dir.join(name);
        std::fs::create_dir_all(&copy).unwrap();
        for f in std::fs::read_dir(&rec).unwrap() {
            let f = f.unwrap();
            std::fs::copy(f.path(), copy.join(f.file_name())).unwrap();
        }
        edit(&copy);
        let out = dir.join(format!("{name}-out"));
        let o = wheeldiag(&[
            "diagnose",
            copy.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--no-plots",
        ]);
        (o, out)
    };
    // A missing channel is named.
    let (o, out) = run("missing", &|d| {
        std::fs::write(
            d.join("vehicle.csv"),
            vehicle.replacen("yaw_rate", "yawrate", 1),
        )
        .unwrap()
    });
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("yaw_rate") && err.contains("vehicle.csv"),
        "{err}"
    );
    assert!(!out.exists());
    // ... unless the channel map names it.
    let copy = dir.join("missing");
    let out2 = dir.join("mapped-out");
    let o = wheeldiag(&[
        "diagnose",
        copy.to_str().unwrap(),
        "--out",
        out2.to_str().unwrap(),
        "--no-plots",
        "--map",
        "yaw_rate=yawrate",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // Time that goes back is an error naming the row.
    let (o, _) = run("backwards", &|d| {
        let mut lines: Vec<&str> = vehicle.lines().collect();
        lines.swap(10, 11);
        std::fs::write(d.join("vehicle.csv"), lines.join("\n") + "\n").unwrap()
    });
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("row 11") && err.contains("time goes back"),
        "{err}"
    );
    // NaN and empty fields are flagged samples, not errors.
    let (o, _) = run("nan", &|d| {
        let text = vehicle
            .lines()
            .enumerate()
            .map(|(i, l)| {
                if (100..120).contains(&i) {
                    let mut f: Vec<&str> = l.split(',').collect();
                    f[1] = "NaN";
                    f[3] = "";
                    f.truncate(15);
                    f.join(",")
                } else {
                    l.to_string()
                }
            })
            .collect::<Vec<_>>()
            .join("\n");
        std::fs::write(d.join("vehicle.csv"), text + "\n").unwrap()
    });
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.contains("flagged"), "{out}");
    // A truncated file (cut in the middle of a row) is an error, not a panic.
    let (o, _) = run("truncated", &|d| {
        let cut = &vehicle[..vehicle.len() / 2];
        std::fs::write(d.join("vehicle.csv"), cut).unwrap()
    });
    assert!(o.status.code().is_some(), "killed by a signal");
    // A corrupt motor log is an error naming it.
    let (o, _) = run("corrupt", &|d| {
        std::fs::write(d.join("motor_fl.csv"), "t,ia,ib\n0,1,2\n").unwrap()
    });
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("motor_fl.csv") && err.contains("theta"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn paper_writes_one_self_contained_page_and_each_runs_folder() {
    let dir = scratch("paper");
    let scenarios = dir.join("scenarios");
    std::fs::create_dir_all(&scenarios).unwrap();
    write(&scenarios, "short.toml", SHORT);
    let out = dir.join("report");
    let o = wheeldiag(&[
        "paper",
        "--out",
        out.to_str().unwrap(),
        "--scenarios",
        scenarios.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(html.contains("short-drive"));
    assert!(
        html.contains("<code>sensor.yaw_rate</code>"),
        "injected fault listed"
    );
    assert!(
        html.contains("src=\"data:image/png;base64,iVBORw0KGgo"),
        "embedded PNG"
    );
    // Table 2's X marks (70 shared with the paper, 3 in the added steering column) and no
    // reference to a file outside the page.
    assert!(html.matches("<td class=\"x\">X</td>").count() >= 70);
    assert!(!html.contains("src=\"http") && !html.contains("<link"));
    // One verdict badge per injected fault.
    let badges = [
        "badge ok\" title",
        "badge warn\" title",
        "badge bad\" title",
    ];
    assert_eq!(
        badges
            .iter()
            .map(|b| html.matches(b).count())
            .sum::<usize>(),
        1
    );
    // The run's own folder, as `simulate` writes it.
    let diag: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(out.join("short-drive/diagnosis.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(diag["scenario"], "short-drive");
    assert!(out.join("short-drive/vehicle.png").is_file());
    // The structural analysis section: the isolability matrix and each non-isolable pair.
    assert!(html.contains("<h2 id=\"analysis\">"));
    assert!(html.contains("The 64 ordered pairs the implemented residuals do not isolate"));
    assert!(
        html.contains("<code>motor.fl.torque</code></td><td><code>sensor.wheel_speed.fl</code>")
    );

    // A bad scenario in the folder: fails naming the file, leaves no report and no partial folder.
    write(
        &scenarios,
        "zz-broken.toml",
        &SHORT
            .replace("short-drive", "other")
            .replace("duration = 0.5", "duration = -1.0"),
    );
    let out2 = dir.join("report2");
    let o = wheeldiag(&[
        "paper",
        "--out",
        out2.to_str().unwrap(),
        "--scenarios",
        scenarios.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("zz-broken.toml") && err.contains("duration"),
        "{err}"
    );
    assert!(!out2.exists());
    let mut left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    left.sort();
    assert_eq!(left, ["report", "scenarios"]);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_mf4_recording_replays_to_the_live_diagnosis_and_a_corrupt_one_is_named() {
    let dir = scratch("mf4");
    let text = SHORT
        .replace("duration = 0.5", "duration = 0.8")
        .replace("value = 0.05", "value = 0.2")
        .replace("end = 0.3", "end = 0.6");
    let scenario = write(&dir, "s.toml", &text);
    let live = dir.join("live");
    let o = wheeldiag(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        live.to_str().unwrap(),
        "--record",
        "--format",
        "mf4",
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = live.join("record");
    for name in ["vehicle.mf4", "motor_fl.mf4", "motor_rr.mf4"] {
        let bytes = std::fs::read(rec.join(name)).unwrap();
        assert_eq!(&bytes[..8], b"MDF     ", "{name}");
    }
    let replay = dir.join("replay");
    let o = wheeldiag(&[
        "diagnose",
        rec.to_str().unwrap(),
        "--out",
        replay.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(events(&live), events(&replay));
    assert_eq!(
        std::fs::read(live.join("trace/residuals.csv")).unwrap(),
        std::fs::read(replay.join("trace/residuals.csv")).unwrap()
    );

    // A truncated motor log: the error names the file and the fault.
    let motor = rec.join("motor_fl.mf4");
    let bytes = std::fs::read(&motor).unwrap();
    std::fs::write(&motor, &bytes[..bytes.len() / 2]).unwrap();
    let o = wheeldiag(&[
        "diagnose",
        rec.to_str().unwrap(),
        "--out",
        dir.join("bad").to_str().unwrap(),
        "--no-plots",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("motor_fl.mf4") && err.contains("end of the file"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

const TINY_CAMPAIGN: &str = r#"
name = "tiny"
seed = 5
runs = 4
fault_free = 0.25
duration = 0.5
[initial]
vx = [8.0, 12.0]
[driver]
modes = ["throttle", "speed"]
manoeuvres = ["straight", "sine"]
[deviation]
mass = 0.05
[faults]
targets = ["sensor.*", "motor.*.current_a"]
onset = [0.1, 0.25]
duration = [0.1, 0.2]
[ftti]
default = 0.3
reaction = 0.02
"#;

#[test]
fn campaign_shards_merge_to_the_unsharded_metrics_whatever_the_jobs() {
    let d = scratch("campaign");
    let file = write(&d, "tiny.toml", TINY_CAMPAIGN);
    let f = file.to_str().unwrap();
    let run = |extra: &[&str], out: &str| {
        let o = d.join(out);
        let mut args = vec!["-q", "campaign", f, "--out", o.to_str().unwrap()];
        args.extend_from_slice(extra);
        let r = wheeldiag(&args);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
        o
    };
    let whole = run(&["--jobs", "2"], "whole");
    let serial = run(&["--jobs", "1"], "serial");
    let s1 = run(&["--shard", "1/2"], "s1");
    let s2 = run(&["--shard", "2/2"], "s2");
    let merged = d.join("merged");
    let r = wheeldiag(&[
        "-q",
        "campaign",
        "merge",
        s1.to_str().unwrap(),
        s2.to_str().unwrap(),
        "--out",
        merged.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let read = |p: &Path| std::fs::read_to_string(p.join("metrics.json")).unwrap();
    assert_eq!(read(&whole), read(&serial), "--jobs changes metrics.json");
    assert_eq!(
        read(&whole),
        read(&merged),
        "merged shards differ from one run"
    );
    assert_ne!(read(&whole), read(&s1));
    let m: serde_json::Value = serde_json::from_str(&read(&whole)).unwrap();
    assert_eq!(
        (m["runs"].as_u64(), m["fault_free_runs"].as_u64()),
        (Some(4), Some(1))
    );
    assert_eq!(m["faults"].as_u64(), Some(3));
    for k in [
        "detection_rate",
        "isolation_accuracy",
        "false_alarms",
        "fault_free_hours",
        "false_alarms_per_hour",
        "delay_ms",
        "confusion",
        "per_target",
    ] {
        assert!(m.get(k).is_some(), "metrics.json lacks {k}");
    }
    // The FDTI against the campaign's own [ftti], merged like the rest.
    let fdti = &m["fdti"];
    assert_eq!(fdti["reaction_ms"].as_f64(), Some(20.0));
    let groups = fdti["groups"].as_array().unwrap();
    let faults: u64 = groups.iter().map(|g| g["faults"].as_u64().unwrap()).sum();
    assert_eq!(faults, 3);
    for g in groups {
        assert_eq!(g["ftti_ms"].as_f64(), Some(300.0), "{g}");
        assert_eq!(g["budget_ms"].as_f64(), Some(280.0), "{g}");
    }
    let html = std::fs::read_to_string(whole.join("index.html")).unwrap();
    assert!(html.contains("Confusion matrix") && html.contains("Worst runs"));
    assert!(html.contains("Fault-detection time against the FTTI"));
    // Every worst run is a scenario `simulate` accepts as it stands.
    for w in m["worst"].as_array().unwrap() {
        let name = w["name"].as_str().unwrap();
        let scen = whole.join("worst").join(format!("{name}.toml"));
        let r = wheeldiag(&[
            "-q",
            "simulate",
            scen.to_str().unwrap(),
            "--out",
            d.join(name).to_str().unwrap(),
            "--no-plots",
        ]);
        assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    }
    // A slice of another campaign is refused.
    let other = write(
        &d,
        "other.toml",
        &TINY_CAMPAIGN.replace("seed = 5", "seed = 6"),
    );
    let o2 = d.join("o2");
    let r = wheeldiag(&[
        "-q",
        "campaign",
        other.to_str().unwrap(),
        "--shard",
        "2/2",
        "--out",
        o2.to_str().unwrap(),
    ]);
    assert!(r.status.success());
    let r = wheeldiag(&[
        "-q",
        "campaign",
        "merge",
        s1.to_str().unwrap(),
        o2.to_str().unwrap(),
        "--out",
        d.join("bad").to_str().unwrap(),
    ]);
    assert!(!r.status.success());
    assert!(String::from_utf8_lossy(&r.stderr).contains("another campaign"));
}

#[test]
fn baseline_variants_and_calibrated_thresholds_run_end_to_end() {
    let d = scratch("campaign-baseline");
    let file = write(&d, "tiny.toml", TINY_CAMPAIGN);
    let out = d.join("base");
    let r = wheeldiag(&[
        "-q",
        "campaign",
        file.to_str().unwrap(),
        "--baseline",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).unwrap()).unwrap();
    let variants = m["variants"].as_object().unwrap();
    for v in [
        "full",
        "fixed",
        "high-r1-r4",
        "low-only",
        "calibrated",
        "sequential",
    ] {
        let f = &variants[v];
        assert_eq!(f["faults"].as_u64(), Some(3), "{v}");
        assert!(f.get("false_alarms_per_hour").is_some(), "{v}");
    }
    // The prior art cannot name a motor current sensor: it never isolates `motor.*.current_a`.
    let confusion = &variants["high-r1-r4"]["confusion"];
    for (injected, row) in confusion.as_object().unwrap() {
        if injected.contains("current_a") {
            assert!(row.get(injected).is_none(), "{row}");
        }
    }
    // Calibration writes a [diagnosis] table that a campaign accepts as it stands.
    let cal = d.join("cal.toml");
    let r = wheeldiag(&[
        "-q",
        "calibrate",
        file.to_str().unwrap(),
        "--out",
        cal.to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let table = std::fs::read_to_string(&cal).unwrap();
    assert!(
        table.contains("[diagnosis]") && table.contains("\"threshold.r9.cv\""),
        "{table}"
    );
    let with = write(&d, "calibrated.toml", &format!("{TINY_CAMPAIGN}\n{table}"));
    let r = wheeldiag(&[
        "-q",
        "campaign",
        with.to_str().unwrap(),
        "--out",
        d.join("cal-run").to_str().unwrap(),
    ]);
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
}

#[test]
fn campaign_file_errors_name_key_and_line() {
    let d = scratch("campaign-bad");
    let file = write(&d, "bad.toml", "name = \"x\"\nruns = 2\n[road]\nmu = 3.0\n");
    let r = wheeldiag(&[
        "campaign",
        file.to_str().unwrap(),
        "--out",
        d.join("o").to_str().unwrap(),
    ]);
    assert!(!r.status.success());
    let e = String::from_utf8_lossy(&r.stderr);
    assert!(e.contains("line 4") && e.contains("road.mu"), "{e}");
}

/// Simulates `text` with `--record --format FORMAT`, then diagnoses the recording; returns
/// (scratch folder, live run, replay).
#[cfg_attr(not(feature = "parquet"), allow(dead_code))]
fn record_as_and_replay(name: &str, text: &str, format: &str) -> (PathBuf, PathBuf, PathBuf) {
    let dir = scratch(name);
    let scenario = write(&dir, "s.toml", text);
    let live = dir.join("live");
    let o = wheeldiag(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        live.to_str().unwrap(),
        "--record",
        "--format",
        format,
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let replay = dir.join("replay");
    let o = wheeldiag(&[
        "diagnose",
        live.join("record").to_str().unwrap(),
        "--out",
        replay.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    (dir, live, replay)
}

#[cfg(feature = "parquet")]
#[test]
fn a_parquet_recording_replays_to_the_live_diagnosis_and_a_truncated_one_is_named() {
    let text = SHORT
        .replace("duration = 0.5", "duration = 1.5")
        .replace("value = 0.05", "value = 0.2")
        .replace("end = 0.3", "end = 1.0");
    let (dir, live, replay) = record_as_and_replay("parquet", &text, "parquet");
    let rec = live.join("record");
    for name in ["vehicle", "motor_fl", "motor_fr", "motor_rl", "motor_rr"] {
        let bytes = std::fs::read(rec.join(format!("{name}.parquet"))).unwrap();
        assert!(
            bytes.starts_with(b"PAR1") && bytes.ends_with(b"PAR1"),
            "{name}"
        );
        assert!(!rec.join(format!("{name}.csv")).exists());
    }
    let live_events = events(&live);
    assert!(!live_events.as_array().unwrap().is_empty(), "{live_events}");
    assert_eq!(live_events, events(&replay));
    assert_eq!(
        std::fs::read(live.join("trace/residuals.csv")).unwrap(),
        std::fs::read(replay.join("trace/residuals.csv")).unwrap()
    );

    // A truncated motor log: an error naming the file, not a panic.
    let motor = rec.join("motor_rl.parquet");
    let bytes = std::fs::read(&motor).unwrap();
    std::fs::write(&motor, &bytes[..bytes.len() / 2]).unwrap();
    let o = wheeldiag(&[
        "diagnose",
        rec.to_str().unwrap(),
        "--out",
        dir.join("bad").to_str().unwrap(),
        "--no-plots",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && o.status.code().is_some());
    assert!(
        err.contains("motor_rl.parquet") && err.contains("Parquet") && !err.contains("panicked"),
        "{err}"
    );
    assert!(!dir.join("bad").exists());
    std::fs::remove_dir_all(&dir).ok();
}

#[cfg(not(feature = "parquet"))]
#[test]
fn without_the_parquet_feature_a_parquet_recording_is_refused_by_name() {
    let dir = scratch("no-parquet");
    let scenario = write(&dir, "s.toml", SHORT);
    let o = wheeldiag(&[
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        dir.join("live").to_str().unwrap(),
        "--record",
        "--format",
        "parquet",
        "--no-plots",
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("vehicle.parquet"),
        "{err}"
    );
    assert!(err.contains("not available in this build"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn analyze_prints_json_with_the_structure_and_writes_its_folder() {
    let dir = scratch("analyze");
    let out = dir.join("analysis");
    let o = wheeldiag(&[
        "analyze",
        "--format",
        "json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let a: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(a["schema"], "wheeldiag.analysis.v1");
    assert_eq!(a["model"]["structure"].as_array().unwrap().len(), 115);
    assert_eq!(
        a["implemented"]["not_isolable"].as_array().unwrap().len(),
        64
    );
    assert_eq!(a["implemented"]["matrix"]["counts"]["one_way"], 64);
    for f in ["analysis.txt", "analysis.md", "analysis.json"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    let text = std::fs::read_to_string(out.join("analysis.txt")).unwrap();
    assert!(text.contains("motor.fl.torque from sensor.wheel_speed.fl: every residual sensitive"));
    // docs/analysis.md is this markdown, below its header.
    let md = std::fs::read_to_string(out.join("analysis.md")).unwrap();
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/analysis.md"
    ))
    .unwrap();
    let Some((_, body)) = doc.split_once("-->\n\n") else {
        panic!("docs/analysis.md: no header comment")
    };
    assert!(
        body == md,
        "docs/analysis.md is stale: wheeldiag analyze --format markdown (see its header)"
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn analyze_names_a_bad_model_file_and_its_entry() {
    let dir = scratch("analyze-bad");
    let missing = dir.join("none.toml");
    let o = wheeldiag(&["analyze", "--model", missing.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("none.toml"), "{err}");
    let bad = write(
        &dir,
        "bad.toml",
        "name = \"x\"\ndescription = \"y\"\ncolour = 1\n",
    );
    let o = wheeldiag(&["analyze", "--model", bad.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("bad.toml") && err.contains("colour"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The names in `dir`, sorted.
fn names_in(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

/// A short soak: no false alarm, the learnt quantities finite and inside their bounds, memory
/// not growing from the first to the last minute (beyond a generous margin: the process is
/// alone, but allocators keep what they freed), the folder complete and nothing else left.
#[test]
fn a_short_soak_raises_no_false_alarm_stays_bounded_and_writes_its_folder_whole() {
    let dir = scratch("soak");
    let out = dir.join("soak");
    let o = wheeldiag(&[
        "soak",
        "--minutes",
        "3",
        "--cycle-minutes",
        "1,2",
        "--seed",
        "7",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{}{stdout}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("0 false alarms"), "{stdout}");
    assert_eq!(
        names_in(&out),
        [
            "false_alarms.csv",
            "index.html",
            "learnt.csv",
            "learnt.png",
            "memory.png",
            "summary.json"
        ]
    );
    assert_eq!(names_in(&dir), ["soak"]);
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["schema"], "wheeldiag.soak.v1");
    assert_eq!(s["false_alarms"].as_array().unwrap().len(), 0, "{s:#}");
    assert_eq!(s["bound_violations"].as_u64(), Some(0), "{s:#}");
    // 1-2 minute cycles in 3 minutes: at least two ignition cycles, each ending at standstill.
    let cycles = s["cycles"].as_array().unwrap();
    assert!(cycles.len() >= 2, "{cycles:?}");
    let total: f64 = cycles.iter().map(|c| c["duration"].as_f64().unwrap()).sum();
    assert_eq!(total, 180.0);
    // Minutes 0, 1, 2 (and 3 if the last sample reaches it).
    assert!(s["minutes"].as_u64().unwrap() >= 3);
    let learnt = s["learnt"].as_array().unwrap();
    assert_eq!(learnt.len(), 21);
    for q in learnt {
        let (min, max) = (q["min"].as_f64(), q["max"].as_f64());
        let (lo, hi) = (q["lower_bound"].as_f64(), q["upper_bound"].as_f64());
        assert!(
            matches!((min, max, lo, hi), (Some(a), Some(b), Some(l), Some(h)) if l <= a && a <= b && b <= h),
            "{q}"
        );
    }
    let m = &s["memory"];
    if Path::new("/proc/self/status").exists() {
        assert_eq!(m["measured"], true);
        let first = m["rss_first_kb"].as_f64().unwrap();
        let last = m["rss_last_kb"].as_f64().unwrap();
        assert!(first > 0.0);
        assert!(last <= 1.5 * first + 64.0 * 1024.0, "{m}");
    }
    let csv = std::fs::read_to_string(out.join("learnt.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(
        lines
            .next()
            .unwrap()
            .starts_with("t_h,cycle,kx,kx_calibrated,mass")
    );
    assert_eq!(lines.count() as u64, s["minutes"].as_u64().unwrap());
    let html = std::fs::read_to_string(out.join("index.html")).unwrap();
    assert!(
        html.contains("0 in 0.05 h") && html.contains("learnt.png"),
        "{html}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The soak's options are checked by name before anything is written.
#[test]
fn soak_options_are_named_and_nothing_is_written() {
    let dir = scratch("soak-bad");
    let out = dir.join("soak");
    let o = wheeldiag(&[
        "soak",
        "--minutes",
        "3",
        "--cycle-minutes",
        "5,2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--cycle-minutes"));
    assert_eq!(names_in(&dir), Vec::<String>::new());
    std::fs::remove_dir_all(&dir).ok();
}

/// Runs `script` (sh) in a private mount namespace where `$M` is a fresh tmpfs of `kb` kB,
/// with `$BIN` the wheeldiag binary; what the script leaves in `$M` is copied to `snap` after
/// each `snap N` call (`snap` is a shell function: `cp -a $M/. $SNAP/N`). `None` when this
/// system cannot make one (no `unshare`, no user namespaces), which the tests report.
fn in_tmpfs(kb: u32, script: &str, snap: &Path) -> Option<Output> {
    let mnt = snap.join("mnt");
    std::fs::create_dir_all(&mnt).unwrap();
    let probe = Command::new("unshare")
        .args(["-rm", "sh", "-c"])
        .arg(format!(
            "mount -t tmpfs -o size=64k tmpfs '{}'",
            mnt.display()
        ))
        .output();
    if !probe.map(|o| o.status.success()).unwrap_or(false) {
        // As root a mount namespace must work: only an unprivileged CI may lack one.
        let root = std::fs::read_to_string("/proc/self/status")
            .map(|s| s.lines().any(|l| l.starts_with("Uid:\t0\t")))
            .unwrap_or(false);
        assert!(!root, "unshare -rm with a tmpfs mount fails as root");
        eprintln!("skipped: no private tmpfs can be mounted here (unshare -rm)");
        return None;
    }
    let full = format!(
        "set -u\nmount -t tmpfs -o size={kb}k tmpfs \"$M\" || exit 99\nsnap() {{ mkdir -p \"$SNAP/$1\"; cp -a \"$M/.\" \"$SNAP/$1/\"; }}\n{script}\n"
    );
    Some(
        Command::new("unshare")
            .args(["-rm", "sh", "-c", &full])
            .env("M", &mnt)
            .env("SNAP", snap)
            .env("BIN", env!("CARGO_BIN_EXE_wheeldiag"))
            .output()
            .expect("unshare runs"),
    )
}

/// The exit codes the script echoes as `rc NAME=CODE`.
fn codes(o: &Output) -> std::collections::BTreeMap<String, i32> {
    String::from_utf8_lossy(&o.stdout)
        .lines()
        .filter_map(|l| l.strip_prefix("rc "))
        .filter_map(|l| {
            let (k, v) = l.split_once('=')?;
            Some((k.to_string(), v.trim().parse().ok()?))
        })
        .collect()
}

/// A full disk (a small tmpfs): each command family either writes its complete output or
/// leaves the previous one untouched, with no half folder and no temporary left behind, and
/// the error names the output path.
/// The tmpfs of the full-disk test, kB. Measured outputs of `SHORT` (du -sk, 2026-12-17):
/// simulate without plots 1908, with recording and plots 8048; diagnose without plots 872, with
/// them 2220; paper of `SHORT` alone 4928; the tiny campaign 84. So the small outputs fit,
/// and each large one does not fit beside the small one it replaces (872 + 2220 = 3092), nor
/// the paper alone, with about 500 kB to spare either way.
const FULL_DISK_KB: u32 = 2600;

#[test]
fn a_full_disk_leaves_the_complete_output_or_the_old_one_for_every_command_family() {
    let dir = scratch("enospc");
    let scenario = write(&dir, "s.toml", SHORT);
    let scenarios = dir.join("scenarios");
    std::fs::create_dir_all(&scenarios).unwrap();
    write(&scenarios, "short.toml", SHORT);
    let campaign = write(&dir, "tiny.toml", TINY_CAMPAIGN);
    // A recording to diagnose, written outside the tmpfs.
    let live = dir.join("live");
    let o = wheeldiag(&[
        "-q",
        "simulate",
        scenario.to_str().unwrap(),
        "--out",
        live.to_str().unwrap(),
        "--record",
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rec = live.join("record");
    let (s, r, sc, c) = (
        scenario.to_str().unwrap(),
        rec.to_str().unwrap(),
        scenarios.to_str().unwrap(),
        campaign.to_str().unwrap(),
    );
    // Small first (fits), then large (does not fit) into the same target.
    let script = format!(
        r#"
"$BIN" -q simulate '{s}' --out "$M/sim" --no-plots; echo "rc sim_small=$?"
snap sim_small
"$BIN" -q simulate '{s}' --out "$M/sim" --record 2>"$SNAP/sim_big.err"; echo "rc sim_big=$?"
snap sim_big
rm -rf "$M/sim"
"$BIN" -q diagnose '{r}' --out "$M/diag" --no-plots; echo "rc diag_small=$?"
snap diag_small
"$BIN" -q diagnose '{r}' --out "$M/diag" 2>"$SNAP/diag_big.err"; echo "rc diag_big=$?"
snap diag_big
rm -rf "$M/diag"
"$BIN" -q paper --scenarios '{sc}' --out "$M/paper" 2>"$SNAP/paper.err"; echo "rc paper=$?"
snap paper
"$BIN" -q campaign '{c}' --jobs 1 --out "$M/campaign" 2>"$SNAP/campaign.err"; echo "rc campaign=$?"
snap campaign
"#
    );
    let Some(o) = in_tmpfs(FULL_DISK_KB, &script, &dir) else {
        return;
    };
    let rc = codes(&o);
    let err = |name: &str| std::fs::read_to_string(dir.join(format!("{name}.err"))).unwrap();
    let mnt = dir.join("mnt");
    assert_eq!(
        rc.get("sim_small"),
        Some(&0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let small = names_in(&dir.join("sim_small/sim"));
    assert!(small.contains(&"diagnosis.json".to_string()), "{small:?}");
    for (step, target, name) in [
        ("sim_big", "sim", "sim"),
        ("diag_big", "diag", "diag"),
        ("paper", "", "paper"),
    ] {
        assert_ne!(
            rc.get(step),
            Some(&0),
            "{step} fits in {FULL_DISK_KB} kB: make it bigger"
        );
        let e = err(step);
        let path = mnt.join(name).display().to_string();
        assert!(
            e.contains(&path) && e.contains("No space left on device"),
            "{step}: {e}"
        );
        let left = names_in(&dir.join(step));
        // Only the previous complete output, or nothing: never a temporary.
        assert!(
            left.iter().all(|n| !n.contains(".tmp-")),
            "{step}: {left:?}"
        );
        if target.is_empty() {
            assert!(!left.contains(&name.to_string()), "{step}: {left:?}");
        } else {
            assert_eq!(left, [target], "{step}");
            assert_eq!(
                names_in(&dir.join(step).join(target)),
                names_in(&dir.join(format!("{target}_small")).join(target)),
                "{step}: the old output was changed"
            );
        }
    }
    assert_eq!(rc.get("diag_small"), Some(&0));
    // The tiny campaign's folder is small: it fits whole.
    assert_eq!(rc.get("campaign"), Some(&0), "{}", err("campaign"));
    let camp = names_in(&dir.join("campaign/campaign"));
    for f in ["campaign.toml", "index.html", "metrics.json", "runs.jsonl"] {
        assert!(camp.contains(&f.to_string()), "{camp:?}");
    }
    assert!(
        names_in(&dir.join("campaign"))
            .iter()
            .all(|n| !n.contains(".tmp-"))
    );
    // And the campaign in a disk too small for it: nothing.
    let script = format!(
        r#"
"$BIN" -q campaign '{c}' --jobs 1 --out "$M/campaign" 2>"$SNAP/campaign_full.err"; echo "rc campaign=$?"
snap campaign_full
"#
    );
    let o = in_tmpfs(8, &script, &dir).unwrap();
    assert_ne!(codes(&o).get("campaign"), Some(&0));
    let e = err("campaign_full");
    assert!(
        e.contains(&mnt.join("campaign").display().to_string()),
        "{e}"
    );
    assert_eq!(names_in(&dir.join("campaign_full")), Vec::<String>::new());
    std::fs::remove_dir_all(&dir).ok();
}

/// A killed run leaves only its `<out>.tmp-<pid>` sibling, never a half folder at the target;
/// the next run writing the same target removes it.
#[test]
fn a_killed_run_leaves_only_its_temporary_and_the_next_run_cleans_it() {
    let dir = scratch("kill");
    let long = write(
        &dir,
        "long.toml",
        &SHORT.replace("duration = 0.5", "duration = 120.0"),
    );
    let short = write(&dir, "s.toml", SHORT);
    let out = dir.join("out");
    let mut child = Command::new(env!("CARGO_BIN_EXE_wheeldiag"))
        .args(["-q", "simulate", long.to_str().unwrap(), "--out"])
        .arg(&out)
        .spawn()
        .unwrap();
    let tmp = dir.join(format!("out.tmp-{}", child.id()));
    let started = std::time::Instant::now();
    // Wait until the run has written into its temporary (its traces stream as it runs).
    while !tmp.is_dir() {
        assert!(
            started.elapsed().as_secs() < 120,
            "no temporary folder appeared"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(1500));
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success());
    assert_eq!(
        names_in(&dir),
        [
            "long.toml",
            &format!("out.tmp-{}", status_pid(&tmp)),
            "s.toml"
        ]
    );
    assert!(!out.exists());
    let o = wheeldiag(&[
        "-q",
        "simulate",
        short.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(names_in(&dir), ["long.toml", "out", "s.toml"]);
    assert!(out.join("diagnosis.json").is_file());
    std::fs::remove_dir_all(&dir).ok();
}

/// The pid in a temporary's name.
fn status_pid(tmp: &Path) -> String {
    tmp.file_name()
        .unwrap()
        .to_string_lossy()
        .rsplit('-')
        .next()
        .unwrap()
        .to_string()
}
