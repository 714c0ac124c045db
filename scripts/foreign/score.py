"""Scoring per spec/diagnosis-output.md ("How a run is scored"), and the summary tables."""

import math

ANSWER_AFTER = 0.5  # s after a fault's end during which an event still answers it
GRACE_AFTER = 1.0  # s after a fault's end during which an unanswering event is no false alarm


def _end(f, duration):
    e = f.get("end")
    return duration if e is None else e


def score(events, faults, duration):
    """Per injected fault: detected, isolated, delay, the answering event; and the false alarms."""
    per_fault = []
    answered = set()
    for f in faults:
        end = _end(f, duration)
        answers = [i for i, e in enumerate(events) if f["start"] <= e["detected_at"] <= end + ANSWER_AFTER]
        answered.update(answers)
        first = min(answers, key=lambda i: events[i]["detected_at"]) if answers else None
        ev = events[first] if first is not None else None
        per_fault.append(
            dict(
                target=f["target"],
                kind=f["kind"],
                value=f["value"],
                start=f["start"],
                end=end,
                detected=ev is not None,
                isolated=ev is not None and ev["fault"] == f["target"],
                delay=None if ev is None else round(ev["detected_at"] - f["start"], 5),
                answer=None if ev is None else dict(fault=ev["fault"], detected_at=ev["detected_at"], residuals=ev.get("residuals", []), candidates=ev.get("candidates")),
            )
        )
    false_alarms = []
    for i, e in enumerate(events):
        if i in answered:
            continue
        t = e["detected_at"]
        if any(f["start"] <= t <= _end(f, duration) + GRACE_AFTER for f in faults):
            continue
        false_alarms.append(dict(fault=e["fault"], detected_at=t, cleared_at=e.get("cleared_at"), residuals=e.get("residuals", []), candidates=e.get("candidates")))
    return dict(faults=per_fault, false_alarms=false_alarms, events=len(events))


def line(sc):
    parts = []
    for f in sc["faults"]:
        if f["isolated"]:
            parts.append(f"{f['target']} isolated ({f['delay']:.3f} s)")
        elif f["detected"]:
            parts.append(f"{f['target']} detected as {f['answer']['fault']}")
        else:
            parts.append(f"{f['target']} MISSED")
    fa = sc["false_alarms"]
    if fa:
        parts.append(f"{len(fa)} false alarm(s): " + ", ".join(f"{a['fault']}@{a['detected_at']:.3f}" for a in fa))
    elif not sc["faults"]:
        parts.append("no event" if sc["events"] == 0 else f"{sc['events']} event(s)")
    return "; ".join(parts)


def _window(w):
    if not w:
        return "-"
    return ", ".join(f"{x['residual']} {x['value']:.3g} / th {x['threshold']:.3g} at {x['at']:.3f} s" for x in w)


def _fmt(x, n=2):
    return "-" if x is None else f"{x:.{n}f}"


def summarise(results, mode, wd, inverter, wall):
    plants = {}
    for r in results:
        p = plants.setdefault(
            r["plant"],
            dict(kind=r["kind"], recordings=0, clean=0, clean_with_events=0, faults=0, detected=0, isolated=0, false_alarms=0, peaks=[]),
        )
        p["recordings"] += 1
        sc = r["score"]
        p["faults"] += len(sc["faults"])
        p["detected"] += sum(f["detected"] for f in sc["faults"])
        p["isolated"] += sum(f["isolated"] for f in sc["faults"])
        p["false_alarms"] += len(sc["false_alarms"])
        if not r["faults"]:
            p["clean"] += 1
            if sc["events"]:
                p["clean_with_events"] += 1
            if r["kind"] == "drive":
                own = r["own"]["peaks"]
                pk = r["peaks"]
                p["peaks"].append(
                    dict(
                        op=r["op"],
                        r13=pk["r13"]["peak"], r14=pk["r14"]["peak"],
                        th13=pk["r13"]["threshold"], th14=pk["r14"]["threshold"],
                        own_r13=own["r13"]["peak"], own_r14=own["r14"]["peak"],
                        factor=max(pk["r13"]["peak"] / own["r13"]["peak"], pk["r14"]["peak"] / own["r14"]["peak"]),
                        one_step_recorded=r["one_step_error_recorded"],
                    )
                )
            else:
                pk, own = r["peaks"], r["own"]["peaks"]
                worst_r = max((k for k, v in pk["residuals"].items() if v), key=lambda k: pk["residuals"][k]["ratio"])
                p["peaks"].append(
                    dict(
                        op=r["op"],
                        worst=pk["worst"], worst_residual=worst_r, worst_at=pk["residuals"][worst_r]["at"],
                        worst_settled=r["peaks_settled"]["worst"],
                        own_worst=own["worst"], own_worst_settled=r["own"]["peaks_settled"]["worst"],
                        # compared after the first second: both plants' recordings start
                        # with the diagnoser's start-up transient (issue 12 lists it apart)
                        factor=r["peaks_settled"]["worst"] / r["own"]["peaks_settled"]["worst"] if r["own"]["peaks_settled"]["worst"] else None,
                    )
                )
    clean_ok = all(p["clean_with_events"] == 0 and p["false_alarms"] == 0 for p in plants.values())
    faults_ok = all(p["detected"] == p["faults"] and p["isolated"] == p["faults"] for p in plants.values())
    peaks_ok = all(x["factor"] is not None and x["factor"] <= 2.0 for p in plants.values() for x in p["peaks"])
    return dict(
        schema="wheeldiag.foreign.v1",
        mode=mode,
        wheeldiag=wd,
        inverter_table=inverter,
        wall_seconds=round(wall, 1),
        plants=plants,
        criteria=dict(
            clean_no_events=clean_ok,
            faults_detected_and_isolated=faults_ok,
            clean_peaks_within_2x_own=peaks_ok,
            all_pass=clean_ok and faults_ok and peaks_ok,
        ),
        recordings=results,
    )


def markdown(s):
    out = [f"# Foreign plants ({s['mode']} set)", ""]
    out.append(
        f"Made by `scripts/foreign.sh --{s['mode']}` in {s['wall_seconds']:.0f} s; inverter declared under "
        + ("`[inverter]`." if s["inverter_table"] else "`[motor]` (the binary does not accept `[inverter]` yet).")
    )
    out += ["", "| plant | recordings | clean | clean with events | faults | detected | isolated | false alarms |", "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for name, p in s["plants"].items():
        out.append(f"| {name} | {p['recordings']} | {p['clean']} | {p['clean_with_events']} | {p['faults']} | {p['detected']} | {p['isolated']} | {p['false_alarms']} |")
    out.append("")
    c = s["criteria"]
    out.append(
        "Criteria (issue 12): clean recordings raise no event: **{}**; every fault detected and isolated: **{}**; clean residual peaks within 2x of our plant's: **{}**.".format(
            *("pass" if c[k] else "FAIL" for k in ("clean_no_events", "faults_detected_and_isolated", "clean_peaks_within_2x_own"))
        )
    )
    out += ["", "## Clean residual peaks", ""]
    drive = [(n, p) for n, p in s["plants"].items() if p["kind"] == "drive"]
    if drive:
        out += [
            "Drives: peak |r13|, |r14| (A) of the clean recording, threshold, and our plant's peak at the same operating point; factor = foreign / own (worse of the two); one-step = largest one-step prediction error of the d-q model from the recording's own rows (A).",
            "",
            "| plant | operating point | r13 | r14 | th13 | th14 | own r13 | own r14 | factor | one-step |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for n, p in drive:
            for x in p["peaks"]:
                out.append(f"| {n} | {x['op']} | {x['r13']:.2f} | {x['r14']:.2f} | {x['th13']:.1f} | {x['th14']:.1f} | {x['own_r13']:.2f} | {x['own_r14']:.2f} | {x['factor']:.1f} | {x['one_step_recorded']:.2f} |")
        out.append("")
    veh = [(n, p) for n, p in s["plants"].items() if p["kind"] == "vehicle"]
    if veh:
        out += [
            "Vehicles: the largest |r_i| / threshold over r1-r12 of the clean recording (which residual, when), the same after the first second, and our plant's (e-class-sedan) in the same manoeuvre; factor = foreign / own, both after the first second (the start-up transient of the filters is left out of the comparison).",
            "",
            "| plant | manoeuvre | worst | residual | at (s) | after 1 s | own | own after 1 s | factor |",
            "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        ]
        for n, p in veh:
            for x in p["peaks"]:
                out.append(f"| {n} | {x['op']} | {x['worst']:.2f} | {x['worst_residual']} | {x['worst_at']:.3f} | {x['worst_settled']:.2f} | {x['own_worst']:.2f} | {x['own_worst_settled']:.2f} | {_fmt(x['factor'], 1)} |")
        out.append("")
    out += ["## Misses, wrong isolations and false alarms", ""]
    any_ = False
    for r in s["recordings"]:
        for f in r["score"]["faults"]:
            if not f["isolated"]:
                any_ = True
                a = f["answer"]
                what = "missed" if a is None else f"detected as {a['fault']} at {a['detected_at']:.4f} s ({', '.join(a['residuals'])})" + (f", candidates {a['candidates']}" if a.get("candidates") else "")
                out.append(f"- {r['name']}: {f['target']} {f['kind']} {f['value']:.4g} [{f['start']}, {f['end']}] s {what}; in the window: {_window(f.get('window'))}")
        for a in r["score"]["false_alarms"]:
            any_ = True
            out.append(f"- {r['name']}: false alarm {a['fault']} at {a['detected_at']:.4f} s (cleared {a['cleared_at']}), residuals {', '.join(a['residuals'])}" + (f", candidates {a['candidates']}" if a.get("candidates") else "") + f"; over the 50 ms before: {_window(a.get('window'))}")
    if not any_:
        out.append("None.")
    out.append("")
    return "\n".join(out)
