#!/usr/bin/env python3
"""spotlang side by side with Optuna GP, Optuna TPE and random search (benches/suite/README.md).

    python3 benches/suite/run.py [--spotlang BIN] [--profile P ...] [--keyless NAME]
                                 [--cases GLOB,...] [--tools T,...] [--jobs N] [--full]

Every tool runs on the cases of problems.py with the same spaces, budgets and seeds. Each run
is stored as one JSON line in OUT/runs/<tool>.jsonl; the peers' runs are reused from there
(Optuna is slow), spotlang's are redone unless --reuse is given. At the end the table of all
stored runs of the selected cases and tools is printed and written to OUT/table.txt, and
OUT/results.csv holds one row per run.
"""

import argparse
import concurrent.futures as cf
import csv
import fnmatch
import json
import math
import os
import platform
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.abspath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, HERE)

import problems  # noqa: E402

PEERS = ["optuna-gp", "optuna-tpe", "random"]
GROUPS = ["bbob", "yahpo", "classic", "mixed"]


# --------------------------------------------------------------------------------------------
# helpers


def median(v):
    return statistics.median(v) if v else float("nan")


def cpu_model():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def cpu_flags():
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("flags"):
                    f = set(line.split(":", 1)[1].split())
                    return "+".join(x for x in ("avx512f", "avx2", "fma") if x in f)
    except OSError:
        pass
    return ""


def family(case_name):
    """The case without its budget: runs of one family differ only in the budget."""
    head, sep, tail = case_name.rpartition("-b")
    return head if sep and tail[:1].isdigit() else case_name


def recommended(ys, scores):
    """(index, score) of the recommendation: the best y (first on ties)."""
    i = min(range(len(ys)), key=lambda k: (ys[k], k))
    return i, scores[i]


# --------------------------------------------------------------------------------------------
# peers (Optuna and random search)


def suggest(trial, space):
    p = {}
    for v in space:
        n = problems.ident(v["name"])
        if v["type"] == "float":
            p[n] = trial.suggest_float(n, v["low"], v["high"], log=v.get("log", False))
        elif v["type"] == "int":
            p[n] = trial.suggest_int(n, v["low"], v["high"], log=v.get("log", False))
        else:
            p[n] = trial.suggest_categorical(n, v["choices"])
    return p


def run_peer(tool, case, seed, instance=None):
    """One peer run; `instance` (the BBOB instance) defaults to the run's seed, as in the suite."""
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    import optuna

    optuna.logging.set_verbosity(optuna.logging.ERROR)
    import warnings

    warnings.filterwarnings("ignore")
    if tool == "optuna-gp":
        # Only the GP needs torch (one thread, like every run here).
        import torch

        torch.set_num_threads(1)
        sampler = optuna.samplers.GPSampler(seed=seed)
    elif tool == "optuna-tpe":
        sampler = optuna.samplers.TPESampler(seed=seed)
    elif tool == "random":
        sampler = optuna.samplers.RandomSampler(seed=seed)
    else:
        raise ValueError(tool)
    problem = dict(case["problem"], instance=seed if instance is None else instance)
    reps = case["replicates"]
    n_trials = case["budget"] // reps
    study = optuna.create_study(direction="minimize", sampler=sampler)
    ys, scores, tuner, objective = [], [], [], []
    t_start = time.perf_counter()
    cpu = []
    for _ in range(n_trials):
        t0, c0 = time.perf_counter(), time.process_time()
        trial = study.ask()
        params = suggest(trial, case["space"])
        t1, c1 = time.perf_counter(), time.process_time()
        vals = []
        for r in range(reps):
            y, score = problems.evaluate(problem, params, seed + r)
            vals.append(y)
        y = sum(vals) / len(vals)
        t2, c2 = time.perf_counter(), time.process_time()
        study.tell(trial, y)
        t3, c3 = time.perf_counter(), time.process_time()
        ys.append(y)
        scores.append(score)
        tuner.append((t1 - t0) + (t3 - t2))
        cpu.append((c1 - c0) + (c3 - c2))
        objective.append(t2 - t1)
    wall = time.perf_counter() - t_start
    rec = record(tool, case, seed, ys, scores, tuner, objective, wall)
    rec["tuner_cpu_s"] = sum(cpu)
    rec["tuner_cpu_s_per_trial"] = sum(cpu) / n_trials
    rec["trial_tuner_cpu_s"] = [round(c, 6) for c in cpu]
    return rec


def record(tool, case, seed, ys, scores, tuner, objective, wall):
    i, score = recommended(ys, scores)
    return {
        "tool": tool,
        "case": case["name"],
        "family": family(case["name"]),
        "group": case["group"],
        "seed": seed,
        "budget": case["budget"],
        "trials": len(ys),
        "score": score,
        "best_trial": i,
        "wall_s": wall,
        "objective_s": sum(objective),
        "tuner_s": sum(tuner),
        "tuner_s_per_trial": sum(tuner) / max(1, len(ys)),
        "ys": [float(f"{y:.10g}") for y in ys],
        "scores": [float(f"{s:.10g}") for s in scores],
        "trial_tuner_s": [round(t, 6) for t in tuner],
    }


def truncated(rec, case):
    """A peer's run of a larger budget cut to this case's budget (the samplers do not know
    the number of trials, so the first n trials are those of a run of n)."""
    n = case["budget"] // case["replicates"]
    ys, scores, tt = rec["ys"][:n], rec["scores"][:n], rec["trial_tuner_s"][:n]
    i, score = recommended(ys, scores)
    out = dict(rec)
    out.update(
        case=case["name"],
        budget=case["budget"],
        trials=n,
        score=score,
        best_trial=i,
        tuner_s=sum(tt),
        tuner_s_per_trial=sum(tt) / n,
        wall_s=None,
        objective_s=None,
        ys=ys,
        scores=scores,
        trial_tuner_s=tt,
        cut_from=rec["budget"],
    )
    if "trial_tuner_cpu_s" in rec:
        tc = rec["trial_tuner_cpu_s"][:n]
        out.update(tuner_cpu_s=sum(tc), tuner_cpu_s_per_trial=sum(tc) / n, trial_tuner_cpu_s=tc)
    return out


# --------------------------------------------------------------------------------------------
# spotlang


def toml_value(v):
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    return str(v)


def spec_text(case, seed, profile, python, problem_file):
    """The spec of one run: the space, the budget and the seeds, and nothing else a new user
    would not write (plus the replicates of a noisy case, and `profile` only when given)."""
    worker = os.path.join(HERE, "worker.py")
    lines = [
        "[experiment]",
        f"name = {toml_value(case['name'] + '-s' + str(seed))}",
        'objective = "command"',
        "",
        "[objective]",
        f"command = {toml_value([python, worker, problem_file])}",
        'mode = "worker"',
        "timeout = 600",
        'env = { OMP_NUM_THREADS = "1" }',
        "",
    ]
    for v in case["space"]:
        lines.append(f"[tunevars.{problems.ident(v['name'])}]")
        if v["type"] == "cat":
            lines += ['type = "factor"', f"levels = {toml_value(v['choices'])}"]
        elif v["type"] == "int" and v.get("log"):
            # A log-scaled integer: searched as log2 of it, handed over rounded.
            lo, hi = math.log2(v["low"]), math.log2(v["high"])
            lines += ['type = "numeric"', f"lower = {lo!r}", f"upper = {hi!r}"]
            lines.append('transform = "round(2^x)"')
        elif v["type"] == "int":
            lines += ['type = "integer"', f"lower = {int(v['low'])}", f"upper = {int(v['high'])}"]
        elif v.get("log"):
            lo, hi = math.log10(v["low"]), math.log10(v["high"])
            lines += ['type = "numeric"', f"lower = {lo!r}", f"upper = {hi!r}"]
            lines.append('transform = "10^x"')
        else:
            lines += ['type = "numeric"', f"lower = {float(v['low'])!r}"]
            lines.append(f"upper = {float(v['high'])!r}")
        lines.append("")
    lines += ["[control]", f"fun_evals = {case['budget']}", f"seed_spot = {seed}", f"seed_fun = {seed}"]
    if case["replicates"] > 1:
        r = case["replicates"]
        lines += ["noise = true", f"replicates = {r}", f"design = {{ replicates = {r} }}"]
    if profile is not None:
        lines.append(f"profile = {toml_value(profile)}")
    return "\n".join(lines) + "\n"


def run_spotlang(tool, profile, binary, python, workdir, case, seed, instance=None, control=()):
    """One spotlang run; `instance` (the BBOB instance) defaults to the run's seed, as in the
    suite, and `control` lines are added to the spec's [control] table."""
    inst = seed if instance is None else instance
    name = f"{case['name']}-s{seed}" if instance is None else f"{case['name']}-i{inst}-s{seed}"
    folder = os.path.join(workdir, tool, name)
    shutil.rmtree(folder, ignore_errors=True)
    os.makedirs(folder)
    problem_file = os.path.join(folder, "problem.json")
    with open(problem_file, "w") as fh:
        json.dump(dict(case["problem"], instance=inst), fh)
    spec = os.path.join(folder, "spec.toml")
    with open(spec, "w") as fh:
        fh.write(spec_text(case, seed, profile, python, problem_file) + "".join(line + "\n" for line in control))
    out = os.path.join(folder, "run")
    log = os.path.join(folder, "spotlang.out")
    t0 = time.perf_counter()
    with open(log, "w") as fh:
        proc = subprocess.Popen([binary, "run", spec, "--out", out, "--quiet"], cwd=folder, stdout=fh, stderr=subprocess.STDOUT)
        _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        with open(log) as fh:
            tail = fh.read()[-2000:]
        raise RuntimeError(f"{tool} {case['name']} seed {seed}: exit {code}: {tail}")
    # CPU time of spotlang and the workers it waited for, less the workers' own
    tree_cpu = usage.ru_utime + usage.ru_stime
    with open(os.path.join(out, "journal.jsonl")) as fh:
        journal = [json.loads(line) for line in fh if line.strip()]
    ok = [e for e in journal if e.get("status") == "ok" and e.get("phase", "tune") == "tune"]
    if not ok:
        raise RuntimeError(f"{tool} {case['name']} seed {seed}: no successful evaluation")
    # One trial per distinct configuration (tuning-scale point), in order of first evaluation;
    # its y the mean over its evaluations (one without noise).
    groups = {}
    for e in ok:
        groups.setdefault(json.dumps(e["x"]), []).append(e)
    ys = [sum(e["y"] for e in g) / len(g) for g in groups.values()]
    scores = [g[0]["info"]["score"] for g in groups.values()]
    eval_s = sum(e.get("seconds", 0.0) for e in journal)
    objective_s = sum(e["info"]["objective_s"] for e in ok)
    tuner_total = max(0.0, wall - eval_s)
    n = len(ys)
    rec = record(tool, case, seed, ys, scores, [tuner_total / n] * n, [objective_s / n] * n, wall)
    rec["evaluations"] = len(journal)
    rec["failed"] = sum(1 for e in journal if e.get("status") != "ok")
    # The run folder is deleted below: keep what a failed evaluation said (its first three).
    failures = [f"eval {e.get('eval')}: {e.get('error', '')}"[:500] for e in journal if e.get("status") != "ok"]
    if failures:
        rec["failures"] = failures[:3]
    rec["evaluation_s"] = eval_s
    worker_cpu = {}
    for e in ok:
        info = e["info"]
        if "worker_pid" in info:
            worker_cpu[info["worker_pid"]] = max(worker_cpu.get(info["worker_pid"], 0.0), info["worker_cpu_s"])
    rec["tuner_cpu_s"] = max(0.0, tree_cpu - sum(worker_cpu.values()))
    rec["tuner_cpu_s_per_trial"] = rec["tuner_cpu_s"] / n
    rec.pop("trial_tuner_s")
    shutil.rmtree(folder, ignore_errors=True)
    return rec


# --------------------------------------------------------------------------------------------
# storage


def load_runs(path):
    runs = {}
    if os.path.exists(path):
        with open(path) as fh:
            for line in fh:
                if line.strip():
                    r = json.loads(line)
                    runs[(r["case"], r["seed"])] = r
    return runs


def save_runs(path, runs):
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        for key in sorted(runs):
            fh.write(json.dumps(runs[key], sort_keys=True) + "\n")
    os.replace(tmp, path)


# --------------------------------------------------------------------------------------------
# the table


def fmt(v):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    a = abs(v)
    if a != 0 and (a < 1e-3 or a >= 1e5):
        return f"{v:.3e}"
    return f"{v:.6g}"


def table(cases, tools, runs, reference, header):
    out = list(header)
    med = {}
    for c in cases:
        for t in tools:
            rs = [runs[t].get((c["name"], s)) for s in c["seeds"]]
            if all(r is not None for r in rs):
                med[(c["name"], t)] = median([r["score"] for r in rs])
    w = 28
    out.append("Per-case medians of the score over the seeds (smaller is better; BBOB: f - f_opt of")
    out.append("the best evaluated point; YAHPO: the surrogate's error; noisy Rosenbrock: noise-free")
    out.append("value at the best-mean point). '*' marks the best median of the row.")
    out.append("")
    out.append(f"{'case':<{w}}" + "".join(f"{t:>16}" for t in tools))
    for c in cases:
        vals = [med.get((c["name"], t)) for t in tools]
        known = [v for v in vals if v is not None]
        best = min(known) if known else None
        cells = []
        for v in vals:
            s = fmt(v) + ("*" if v is not None and v == best else " ")
            cells.append(f"{s:>16}")
        out.append(f"{c['name']:<{w}}" + "".join(cells))
    out.append("")
    if reference in tools:
        out.append(f"Win counts: cases where {reference}'s median is at least as good as (<=) the other")
        out.append("tool's median, per group (cases with every seed of both tools present).")
        out.append("")
        head = f"{'vs':<16}" + "".join(f"{g:>12}" for g in GROUPS) + f"{'all':>12}"
        out.append(head)
        for t in tools:
            if t == reference:
                continue
            row = f"{t:<16}"
            tot_w = tot_n = 0
            for g in GROUPS:
                names = [c["name"] for c in cases if c["group"] == g]
                pairs = [(med[(n, reference)], med[(n, t)]) for n in names if (n, reference) in med and (n, t) in med]
                wins = sum(1 for a, b in pairs if a <= b)
                tot_w += wins
                tot_n += len(pairs)
                row += f"{f'{wins}/{len(pairs)}':>12}"
            row += f"{f'{tot_w}/{tot_n}':>12}"
            out.append(row)
        out.append("")
    for key, what in (
        ("tuner_s_per_trial", "wall time minus objective time"),
        ("tuner_cpu_s_per_trial", "CPU time of the tuner alone"),
    ):
        tpp = {}
        for c in cases:
            for t in tools:
                rs = [runs[t].get((c["name"], s)) for s in c["seeds"]]
                if all(r is not None and r.get(key) is not None for r in rs):
                    tpp[(c["name"], t)] = median([r[key] for r in rs])
        out.append(f"Tuner time per proposal ({what}, per trial; seconds), median over the")
        out.append("group's cases of the per-case median over seeds:")
        out.append("")
        out.append(f"{'tool':<16}" + "".join(f"{g:>12}" for g in GROUPS))
        for t in tools:
            row = f"{t:<16}"
            for g in GROUPS:
                vals = [tpp[(c["name"], t)] for c in cases if c["group"] == g and (c["name"], t) in tpp]
                row += f"{fmt(median(vals)) if vals else '-':>12}"
            out.append(row)
        if reference in tools and "optuna-gp" in tools:
            ratios = [
                tpp[(c["name"], reference)] / tpp[(c["name"], "optuna-gp")]
                for c in cases
                if (c["name"], reference) in tpp and (c["name"], "optuna-gp") in tpp and tpp[(c["name"], "optuna-gp")] > 0
            ]
            if ratios:
                out.append(
                    f"{reference} / optuna-gp over {len(ratios)} cases: median {median(ratios):.4f}, "
                    f"max {max(ratios):.4f}"
                )
        out.append("")
    out.extend(targets(cases, tools, runs, med, reference))
    return "\n".join(out) + "\n"


def targets(cases, tools, runs, med, ref):
    """The default profile's targets, each with the measured figure and whether it holds."""
    if ref not in tools:
        return []
    out = [f"Targets for {ref} (on the cases where both tools have every seed):", ""]

    def share(group, peer):
        names = [c["name"] for c in cases if group in (None, c["group"]) and (c["name"], ref) in med and (c["name"], peer) in med]
        wins = sum(1 for n in names if med[(n, ref)] <= med[(n, peer)])
        return wins, len(names)

    def line(text, ok):
        out.append(f"  [{'met' if ok else 'NOT met'}] {text}")

    for group, peer, need in (("bbob", "optuna-gp", 2 / 3), ("yahpo", "optuna-gp", 2 / 3), (None, "optuna-tpe", 3 / 4)):
        if peer in tools:
            w, n = share(group, peer)
            if n:
                line(f"at least as good as {peer} on >= {need:.0%} of {'the ' + group if group else 'all'} cases: {w}/{n}", w >= need * n)
    if "random" in tools:
        w, n = share(None, "random")
        if n:
            line(f"never worse than random search: {w}/{n}", w == n)
    by_name = {c["name"]: c for c in cases}
    for name, med_max, worst_max in (("branin-b050", 0.39790, None), ("hartmann6-b100", -3.322, -3.31)):
        if name in by_name and (name, ref) in med:
            scores = [runs[ref][(name, s)]["score"] for s in by_name[name]["seeds"]]
            line(f"{name} median {med[(name, ref)]:.6f} <= {med_max}", med[(name, ref)] <= med_max)
            if worst_max is not None:
                line(f"{name} worst {max(scores):.6f} <= {worst_max}", max(scores) <= worst_max)
    if "rosenbrock6-noisy-b300r5" in by_name and "optuna-gp" in tools:
        k = ("rosenbrock6-noisy-b300r5", ref), ("rosenbrock6-noisy-b300r5", "optuna-gp")
        if k[0] in med and k[1] in med:
            line(f"noisy Rosenbrock median {med[k[0]]:.4g} <= optuna-gp's {med[k[1]]:.4g}", med[k[0]] <= med[k[1]])
    out.append("")
    return out


# --------------------------------------------------------------------------------------------
# main


def select(cases, pattern):
    if not pattern:
        return cases
    pats = [p.strip() for p in pattern.split(",") if p.strip()]
    return [c for c in cases if any(fnmatch.fnmatch(c["name"], p) or fnmatch.fnmatch(c["group"], p) for p in pats)]


def default_binary():
    local = os.path.join(REPO, "target", "release", "spotlang")
    if os.path.exists(local):
        return local
    return shutil.which("spotlang") or local


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--spotlang", default=None, help="spotlang binary (default: the repo's target/release/spotlang, else PATH)")
    ap.add_argument("--profile", action="append", default=[], help="add tool spotlang-P whose specs carry control.profile = P (repeatable; with neither this nor --keyless: default and spot)")
    ap.add_argument("--keyless", default=None, help="add a spotlang tool of this name whose specs name no profile (they get the default profile)")
    ap.add_argument("--tools", default=None, help="comma-separated subset of the tools to run and tabulate (spotlang tools by name; peers: " + ",".join(PEERS) + ")")
    ap.add_argument("--cases", default=None, help="comma-separated globs over case names or groups (bbob, yahpo, classic, mixed)")
    ap.add_argument("--full", action="store_true", help="also BBOB D = 10 at 50*D evaluations (hours of Optuna GP)")
    ap.add_argument("--jobs", type=int, default=1, help="runs at once")
    ap.add_argument("--python", default=os.environ.get("PYTHON", sys.executable), help="interpreter of the spotlang worker (default $PYTHON, else this one)")
    ap.add_argument("--out", default=os.path.join(REPO, "benches", "baselines", "suite"), help="results folder")
    ap.add_argument("--reuse", action="store_true", help="reuse stored spotlang runs too (only tabulate what is missing)")
    ap.add_argument("--rerun-peers", action="store_true", help="run the peers again even where stored")
    ap.add_argument("--reference", default=None, help="the tool the win counts are for (default spotlang-default if present, else the first spotlang tool)")
    ap.add_argument("--table-only", action="store_true", help="run nothing; tabulate what is stored")
    ap.add_argument("--list", action="store_true", help="list the selected cases and exit")
    ap.add_argument("--nice", type=int, default=10, help="niceness increment for this process and its children")
    ap.add_argument("--control", action="append", default=[], help="a line added to every spotlang spec's [control] table, e.g. 'model = { compress_tail = false }', to measure a variant (repeatable; use its own --out)")
    args = ap.parse_args()

    cases = select(problems.all_cases(args.full), args.cases)
    if args.list:
        for c in cases:
            print(f"{c['name']:<28} {c['group']:<8} budget {c['budget']:>4}  seeds {c['seeds']}")
        print(f"{len(cases)} cases")
        return 0
    if args.nice:
        os.nice(args.nice)

    binary = os.path.abspath(args.spotlang) if args.spotlang else default_binary()
    # With neither --profile nor --keyless: both profiles, as table.txt has them (a spec that
    # names no profile gets the default one, so it must not be filed as spotlang-spot).
    profiles = args.profile or ([] if args.keyless else ["default", "spot"])
    spot_tools = {f"spotlang-{p}": p for p in profiles}
    if args.keyless:
        spot_tools[args.keyless] = None
    all_tools = list(spot_tools) + PEERS
    tools = [t.strip() for t in args.tools.split(",")] if args.tools else all_tools
    for t in tools:
        if t not in all_tools and not os.path.exists(os.path.join(args.out, "runs", t + ".jsonl")):
            ap.error(f"unknown tool {t!r} (known: {', '.join(all_tools)})")
    reference = args.reference or ("spotlang-default" if "spotlang-default" in tools else next((t for t in tools if t.startswith("spotlang")), tools[0]))

    os.makedirs(os.path.join(args.out, "runs"), exist_ok=True)
    runs = {t: load_runs(os.path.join(args.out, "runs", t + ".jsonl")) for t in tools}

    todo = []
    if not args.table_only:
        for t in tools:
            is_peer = t in PEERS
            if not is_peer and t not in spot_tools:
                continue  # a stored tool, tabulated only
            for c in cases:
                for s in c["seeds"]:
                    have = runs[t].get((c["name"], s))
                    if have is not None and (args.reuse or (is_peer and not args.rerun_peers)):
                        continue
                    if is_peer and c["replicates"] == 1:
                        f = family(c["name"])
                        stored = [] if args.rerun_peers else list(runs[t].values())
                        if any(r["family"] == f and r["seed"] == s and r["budget"] > c["budget"] for r in stored):
                            continue  # cut from the larger run (complete() below)
                    todo.append((t, c, s))
        # Cheap cases first, over all tools, so that a run cut short still covers whole
        # cases: the non-BBOB groups, then BBOB by dimension times budget; within a case the
        # cheap tools first.
        rank = {"random": 1, "optuna-tpe": 2, "optuna-gp": 3}
        todo.sort(
            key=lambda x: (
                x[1]["group"] == "bbob",
                x[1]["budget"] * len(x[1]["space"]) if x[1]["group"] == "bbob" else 0,
                rank.get(x[0], 0),
                x[1]["name"],
                x[2],
            )
        )

    workdir = tempfile.mkdtemp(prefix="spotlang-suite-")
    print(f"{len(todo)} runs to do ({', '.join(tools)}); {len(cases)} cases; jobs {args.jobs}", flush=True)
    t_all = time.perf_counter()
    dirty = set()
    # SIGTERM like Ctrl-C: store what is done, drop what is queued
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    pool = cf.ProcessPoolExecutor(max_workers=max(1, args.jobs))
    try:
        futs = {}
        for t, c, s in todo:
            if t in PEERS:
                f = pool.submit(run_peer, t, c, s)
            else:
                f = pool.submit(run_spotlang, t, spot_tools[t], binary, args.python, workdir, c, s, None, tuple(args.control))
            futs[f] = (t, c, s)
        done = 0
        last_save = time.perf_counter()
        for f in cf.as_completed(futs):
            t, c, s = futs[f]
            done += 1
            try:
                r = f.result()
            except Exception as exc:  # report and go on; the run stays missing
                print(f"[{done}/{len(todo)}] {t} {c['name']} seed {s}: FAILED {exc}", flush=True)
                continue
            runs[t][(c["name"], s)] = r
            dirty.add(t)
            print(
                f"[{done}/{len(todo)}] {t:<16} {c['name']:<28} seed {s:>2}: score {fmt(r['score']):>10}"
                f"  tuner {r['tuner_s_per_trial'] * 1e3:8.2f} ms/trial (CPU {r['tuner_cpu_s_per_trial'] * 1e3:7.2f})"
                f"  wall {r['wall_s']:.1f} s",
                flush=True,
            )
            if time.perf_counter() - last_save > 30:
                for d in dirty:
                    save_runs(os.path.join(args.out, "runs", d + ".jsonl"), runs[d])
                dirty.clear()
                last_save = time.perf_counter()
    finally:
        pool.shutdown(wait=False, cancel_futures=True)
        for d in dirty:
            save_runs(os.path.join(args.out, "runs", d + ".jsonl"), runs[d])
        shutil.rmtree(workdir, ignore_errors=True)

    for t in tools:
        complete(t, runs[t], problems.all_cases(full=True))

    header = [
        "spotlang benchmark suite (benches/suite/run.py)",
        f"machine: {cpu_model()} ({os.cpu_count()} logical CPUs, {cpu_flags()}); "
        f"load average at the end {os.getloadavg()[0]:.2f} (shared machine)",
        f"spotlang: {binary_version(binary)}; tools: {', '.join(tools)}; reference: {reference}"
        + (f"; spotlang specs add {'; '.join(args.control)}" if args.control else ""),
        f"python {platform.python_version()}; {peer_versions()}",
        f"this invocation ran {len(todo)} runs in {time.perf_counter() - t_all:.0f} s with --jobs {args.jobs}",
        "",
    ]
    text = table(cases, tools, runs, reference, header)
    print()
    print(text)
    with open(os.path.join(args.out, "table.txt"), "w") as fh:
        fh.write(text)
    write_csv(os.path.join(args.out, "results.csv"), args.out)
    return 0


def binary_version(binary):
    try:
        out = subprocess.run([binary, "--version"], capture_output=True, text=True, timeout=30).stdout
        v = "; ".join(line.strip() for line in out.splitlines() if line.strip())
    except OSError:
        v = "?"
    return f"{v} ({os.path.basename(binary)})"


def peer_versions():
    try:
        import optuna

        return f"optuna {optuna.__version__}"
    except ImportError:
        return "optuna not importable"


def complete(tool, runs, cases):
    """Add a peer's smaller budgets, cut from its larger runs of the same family."""
    if tool not in PEERS:
        return
    for c in cases:
        if c["replicates"] != 1:
            continue
        for s in c["seeds"]:
            if (c["name"], s) in runs:
                continue
            big = [
                r
                for r in runs.values()
                if r["family"] == family(c["name"]) and r["seed"] == s and r["budget"] > c["budget"] and "cut_from" not in r
            ]
            if big:
                runs[(c["name"], s)] = truncated(min(big, key=lambda r: r["budget"]), c)


def write_csv(path, out):
    """results.csv: every stored run of every tool (all of OUT/runs, with the peers' cut runs)."""
    rows = []
    folder = os.path.join(out, "runs")
    every = problems.all_cases(full=True)
    for name in sorted(os.listdir(folder)):
        if name.endswith(".jsonl"):
            runs = load_runs(os.path.join(folder, name))
            complete(name[: -len(".jsonl")], runs, every)
            rows.extend(runs.values())
    cols = [
        "tool",
        "group",
        "case",
        "seed",
        "budget",
        "trials",
        "score",
        "best_trial",
        "tuner_s_per_trial",
        "tuner_cpu_s_per_trial",
        "tuner_s",
        "tuner_cpu_s",
        "objective_s",
        "wall_s",
        "cut_from",
    ]
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in sorted(rows, key=lambda r: (r["tool"], r["case"], r["seed"])):
            w.writerow([r.get(c) for c in cols])


if __name__ == "__main__":
    sys.exit(main())
