#!/usr/bin/env python3
"""Checks `wheeldiag analyze` against faultdiagnosistoolbox (issue 14).

Reads the JSON of `wheeldiag analyze --format json` (schema wheeldiag.analysis.v1), builds the
same structural model in faultdiagnosistoolbox (a MatrixStruc model: one row per equation of
`model.structure`, X = its unknowns, Z = its known signals, F = its fault) and compares:

- detectability and the isolability matrix of the whole model (DetectabilityAnalysis,
  IsolabilityAnalysis, mixed causality);
- the same of each scope (the vehicle log alone, each drive alone: the model's rows of
  `scopes[].equation_ids`);
- the isolability matrix of the implemented residuals r1-r14 and r_theta (IsolabilityAnalysisArrs
  on the residuals' equation sets), and with each proposal's added tests;
- Table 2 alone (the paper's 13 columns, the core's 14) as a fault signature matrix
  (IsolabilityAnalysisFSM): its one-way pairs;
- the number of MSO sets of every scope whose count wheeldiag enumerated, up to
  --mso-max (the vehicle scope's 298 469 sets take the toolbox some seconds).

Matrices: wheeldiag's `isolable[i][j]` is 1 when fault i is isolable from fault j; the
toolbox's `im[i][j]` is 1 when it is NOT (its docstring says the opposite; its code and the
Matlab toolbox's documentation agree with this). Diagonals are not compared.

Exits 1 on any mismatch, printing each one; prints one line per check.
"""

import argparse
import json
import sys
import time

import numpy as np
import faultdiagnosistoolbox as fdt


def build(structure, rows=None):
    """The toolbox model of the equations `rows` (indices into `structure`; all by default),
    with the faults that enter them (in wheeldiag's order), and those faults' indices."""
    if rows is None:
        rows = list(range(len(structure)))
    eqs = [structure[r] for r in rows]
    xs = sorted({u for e in eqs for u in e["unknowns"]})
    zs = sorted({k for e in eqs for k in e["known"]})
    present = {e["fault"] for e in eqs if e["fault"] is not None}
    fs = [f for f in FAULTS if f in present]
    xi = {v: i for i, v in enumerate(xs)}
    zi = {v: i for i, v in enumerate(zs)}
    fi = {v: i for i, v in enumerate(fs)}
    X = np.zeros((len(eqs), len(xs)), dtype=np.int64)
    Z = np.zeros((len(eqs), len(zs)), dtype=np.int64)
    F = np.zeros((len(eqs), len(fs)), dtype=np.int64)
    for r, e in enumerate(eqs):
        for u in e["unknowns"]:
            X[r, xi[u]] = 1
        for k in e["known"]:
            Z[r, zi[k]] = 1
        if e["fault"] is not None:
            F[r, fi[e["fault"]]] = 1
    model = fdt.DiagnosisModel(
        {"type": "MatrixStruc", "X": X, "F": F, "Z": Z, "x": xs, "f": fs, "z": zs},
        name="wheeldiag",
    )
    return model, [FAULTS.index(f) for f in fs]


def compare(what, ours, im, faults=None):
    """Compares and reports (see `differences`)."""
    bad, summary = differences(ours, im, faults)
    report(what, bad, summary)


def differences(ours, im, faults=None):
    """Compares a wheeldiag matrix (1 = isolable, all faults) with a toolbox one (1 = not
    isolable) over `faults` (indices into FAULTS, the toolbox matrix's order; all by default).
    A fault outside `faults` enters no equation: wheeldiag must isolate it from none."""
    n = len(FAULTS)
    if faults is None:
        faults = list(range(n))
    bad = []
    isolable = 0
    for a, i in enumerate(faults):
        for b, j in enumerate(faults):
            if i == j:
                continue
            theirs = 1 - int(im[a][b])
            isolable += theirs
            if int(ours[i][j]) != theirs:
                bad.append(
                    f"{FAULTS[i]} from {FAULTS[j]}: wheeldiag {'isolable' if ours[i][j] else 'not isolable'}, "
                    f"toolbox {'isolable' if theirs else 'not isolable'}"
                )
    for i in set(range(n)) - set(faults):
        if any(ours[i][j] for j in range(n)):
            bad.append(f"{FAULTS[i]} enters no equation of the scope, yet wheeldiag isolates it")
    k = len(faults)
    return bad, f"{isolable} of {k * (k - 1)} ordered pairs of its {k} faults isolable"


def report(what, bad, summary):
    if bad:
        FAILURES.append(what)
        print(f"MISMATCH {what}: {len(bad)} cells")
        for b in bad[:40]:
            print(f"    {b}")
    else:
        print(f"ok  {what}: {summary}")


def detectability(what, model, faults, ours):
    """wheeldiag's undetectable faults: the toolbox's, and those entering none of the equations."""
    df, ndf = model.DetectabilityAnalysis()
    theirs = sorted(set(ndf) | {f for i, f in enumerate(FAULTS) if i not in faults})
    mine = sorted(ours["undetectable"])
    bad = [] if theirs == mine else [f"undetectable: wheeldiag {mine}, toolbox {theirs}"]
    report(what, bad, f"{len(df)} detectable, {len(theirs)} undetectable")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("analysis", help="the JSON of `wheeldiag analyze --format json`")
    ap.add_argument("--mso-max", type=int, default=400_000,
                    help="count the MSO sets of scopes with at most this many (wheeldiag's count)")
    args = ap.parse_args()
    with open(args.analysis, encoding="utf-8") as f:
        a = json.load(f)
    if a.get("schema") != "wheeldiag.analysis.v1":
        sys.exit(f"{args.analysis}: schema {a.get('schema')!r}, expected wheeldiag.analysis.v1")
    global FAULTS
    FAULTS = a["faults"]
    structure = a["model"]["structure"]
    index = {e["id"]: r for r, e in enumerate(structure)}
    print(f"faultdiagnosistoolbox {fdt.__version__}: {len(structure)} equations, {len(FAULTS)} faults")

    # The whole model.
    model, _ = build(structure)
    detectability("detectability, whole model", model, range(len(FAULTS)), a["model_isolability"])
    compare("isolability, whole model", a["model_isolability"]["isolable"], model.IsolabilityAnalysis())

    # The implemented residuals, and with each proposal's tests.
    arrs = [np.array([index[e] for e in r["equations"]]) for r in a["residuals"]]
    byname = dict(zip([r["name"] for r in a["residuals"]], arrs))
    compare("isolability, implemented residuals", a["implemented"]["matrix"]["isolable"],
            model.IsolabilityAnalysisArrs(arrs))
    for p in a["proposals"]:
        t = [byname[r] for r in p["implemented"]]
        t += [np.array([index[e] for e in test["equations"]]) for test in p["tests"]]
        compare(f"isolability, proposal {p['scope']} ({len(p['implemented'])} residuals + "
                f"{len(p['tests'])} tests)", p["with_tests"]["isolable"], model.IsolabilityAnalysisArrs(t))

    # Table 2 alone as a fault signature matrix (IsolabilityAnalysisFSM): the 42 one-way
    # pairs of the paper's 13 columns.
    for which in ("paper", "core"):
        m = a["table2"][f"{which}_matrix"]
        im = model.IsolabilityAnalysisFSM(np.array(m["rows"]))
        k = len(m["columns"])
        one_way = sum(1 for i in range(k) for j in range(i) if im[i][j] != im[j][i])
        ours = a["table2"][which]["one_way"]
        bad = [] if one_way == ours else [f"one-way pairs: wheeldiag {ours}, toolbox {one_way}"]
        report(f"Table 2 ({which}, {k} columns) as a fault signature matrix", bad,
               f"{one_way} pairs isolable one way only")

    # A negative control: one flipped cell must be reported (else the comparison checks nothing).
    flipped = [row[:] for row in a["implemented"]["matrix"]["isolable"]]
    flipped[0][1] ^= 1
    bad, _ = differences(flipped, model.IsolabilityAnalysisArrs(arrs))
    report("negative control (one flipped cell is found)",
           [] if len(bad) == 1 else [f"{len(bad)} differences found, 1 expected"], bad[0] if bad else "")

    # Each scope: isolability and MSO sets.
    for s in a["scopes"]:
        rows = [index[e] for e in s["equation_ids"]]
        sub, faults = build(structure, rows)
        detectability(f"detectability, scope {s['name']}", sub, faults, s["isolability"])
        compare(f"isolability, scope {s['name']}", s["isolability"]["isolable"], sub.IsolabilityAnalysis(),
                faults)
        count = s["mso"]["count"]
        if count is None or count > args.mso_max:
            print(f"--  MSO sets, scope {s['name']}: not compared (wheeldiag: {count})")
            continue
        t0 = time.monotonic()
        msos = sub.MSO()
        dt = time.monotonic() - t0
        sizes = {}
        for m in msos:
            sizes[len(m)] = sizes.get(len(m), 0) + 1
        ours = {int(k): v for k, v in s["mso"]["sizes"].items()}
        bad = []
        if len(msos) != count:
            bad.append(f"count: wheeldiag {count}, toolbox {len(msos)}")
        elif sizes != ours:
            bad.append(f"sizes: wheeldiag {ours}, toolbox {sizes}")
        report(f"MSO sets, scope {s['name']}", bad, f"{len(msos)} sets, same sizes ({dt:.1f} s)")

    if FAILURES:
        print(f"FAIL: {len(FAILURES)} checks disagree with faultdiagnosistoolbox")
        return 1
    print("all checks agree with faultdiagnosistoolbox")
    return 0


FAULTS = []
FAILURES = []

if __name__ == "__main__":
    sys.exit(main())
