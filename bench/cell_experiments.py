#!/usr/bin/env python3
"""The paper's execution experiments, run in the simulated cell (tandem-cell) against a real tandem-server.

  tamp                   Experiment 3: optimized vs feasible plans on mosaic-50 (ET_P, IT, CT, ST, replans).
  robustness             Experiment 1.2: flexible vs FIXED_DURATION plans, human durations +-5 s, mosaic-4/9/16.
  online_vs_precomputed  Experiment 1.1: the proposed method (task-level plan, multi-goal actions online) vs the
                         movement-level baseline (Pellegrinelli 2017: the plan fixes the cubes, actions planned
                         offline and replayed), needed cubes and all 50 in supply.
  estimation             A plan that knows the cell: on a fresh database (no history), the first plan's
                         makespan against the executed time, replans, and robot tasks inside their planned
                         bounds, for mosaic-9/16/50; the duration estimate's time and a plan's with it kept.

Every run gets a fresh server on a copy of one database and a fresh import of its scene, so both sides of a
comparison see the same model; both sides use the same seeds. tamp and robustness plan with durations
calibrated by one execution run first (durations_from_history): the geometric robot estimate is short of
the planned trajectories, and both sides are to be judged on a model that fits the cell. Standard library
only. Writes JSON (means and standard deviations per side) and a markdown table beside the paper's figures.
"""
import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SERVER = os.path.join(ROOT, "build/server/tandem-server")
CLI = os.path.join(ROOT, "build/client/tandem")
CELL = os.path.join(ROOT, "build/client/tandem-cell")

PAPER = {
    "tamp": {"optimized": {"etp_s": 467, "it_pct": 2.36, "ct_pct": 79.6},
             "feasible": {"etp_s": 557, "it_pct": 44.2, "ct_pct": 45.8}},
    "robustness": {"mosaic-4": (43, 65), "mosaic-9": (85, 180), "mosaic-16": (166, 197)},
    "online_vs_precomputed": {"mosaic-4": (-14, -44), "mosaic-9": (-12, -22), "mosaic-16": (-20, -34)},
}
# The paper's planning latencies (its Table of planning times), charged in the sensitivity setting: per replan
# of the fixed-duration baseline and of the flexible method, and per multi-goal action (both sides).
PAPER_LATENCY = {"mosaic-4": {"fixed_duration": 0.26, "flexible": 0.39},
                 "mosaic-9": {"fixed_duration": 0.95, "flexible": 2.0},
                 "mosaic-16": {"fixed_duration": 5.1, "flexible": 8.9}}
PAPER_ACTION_LATENCY_S = 2.65
# The paper's human pick-and-places take about 17-20 s; ours about 5 s. Experiment 1.2 stretches the human's
# tasks to this mean, so that its +-5 s of noise is as large a share of a task as in the paper.
PAPER_HUMAN_TASK_S = 18.5


class Server:
    """tandem-server on a free loopback port with the database file `db`."""

    def __init__(self, db, work):
        self.port_file = os.path.join(work, "port")
        if os.path.exists(self.port_file):
            os.remove(self.port_file)
        self.log = open(os.path.join(work, "server.log"), "ab")
        self.process = subprocess.Popen([SERVER, "--listen", "127.0.0.1:0", "--port-file", self.port_file, "--db", db],
                                        stdout=self.log, stderr=subprocess.STDOUT)
        for _ in range(300):
            if os.path.exists(self.port_file) and open(self.port_file).read().strip():
                break
            if self.process.poll() is not None:
                raise RuntimeError("tandem-server did not start; see " + self.log.name)
            time.sleep(0.05)
        self.address = "127.0.0.1:" + open(self.port_file).read().strip()

    def stop(self):
        self.process.terminate()
        self.process.wait(timeout=30)
        self.log.close()


def head_commit():
    return subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()


def run(command, **kwargs):
    result = subprocess.run(command, capture_output=True, text=True, **kwargs)
    return result


def cell_run(server, scene, seed, strategy="optimized", action="multi-goal", history=False, human_delta=None,
             model=None, latency="measured", level="task"):
    imported = run([CLI, "--server", server.address, "scene", "import", os.path.join(ROOT, "data/scenes", scene + ".json")])
    if imported.returncode != 0:
        raise RuntimeError(imported.stderr)
    command = [CELL, "--server", server.address, "--seed", str(seed), "--strategy", strategy, "--latency", latency,
               "--level", level, "--json"]
    if level == "task":
        command += ["--action-strategy", action]
    if model:
        command += ["--model", model]
    elif history:
        command.append("--durations-from-history")
    if human_delta is not None:
        command += ["--human-delta", str(human_delta)]
    result = run(command, timeout=900)
    if not result.stdout.strip():
        raise RuntimeError("tandem-cell: " + result.stderr)
    report = json.loads(result.stdout)
    execution = report["execution"]
    metrics = execution.get("metrics", {})
    tasks = execution.get("tasks", [])
    return {
        "succeeded": execution.get("state") == "EXECUTION_STATE_SUCCEEDED",
        "etp_s": metrics.get("processTimeS", 0.0),
        "it_pct": metrics.get("idleTimePercent", 0.0),
        "ct_pct": metrics.get("concurrentTimePercent", 0.0),
        "st_s": metrics.get("safetyStopTimeS", 0.0),
        "replans": metrics.get("replans", 0),
        # Replans that let a robot task blocked beside a human wait for it (no plan broke).
        "wait_replans": sum(1 for h in execution.get("history", []) if h.get("kind") == "EXECUTION_EVENT_KIND_REPLANNED"
                            and "waits for the human tasks under way" in h.get("detail", "")),
        "distance_rad": metrics.get("robotDistanceRad", 0.0),
        "planned_s": metrics.get("plannedMakespanS", 0.0),
        "latency_s": metrics.get("planningLatencyS", 0.0),
        "outside": metrics.get("tasksOutsideBounds", 0),
        "robot_tasks": sum(1 for t in tasks if t.get("workerId") == "robot"),
        "human_tasks": sum(1 for t in tasks if t.get("workerId") == "human"),
        "wall_s": report["cell"]["wallTimeS"],
        "overruns_robot": sum(1 for h in execution.get("history", []) if h.get("kind") == "EXECUTION_EVENT_KIND_OVERRUN"
                              and h.get("workerId") == "robot"),
        "overruns_human": sum(1 for h in execution.get("history", []) if h.get("kind") == "EXECUTION_EVENT_KIND_OVERRUN"
                              and h.get("workerId") == "human"),
        "failure": execution.get("failure", ""),
    }


def summary(values):
    return {"mean": statistics.fmean(values), "std": statistics.pstdev(values) if len(values) > 1 else 0.0,
            "median": statistics.median(values)}


def side(runs, keys):
    ok = [r for r in runs if r["succeeded"]]
    out = {"runs": len(runs), "succeeded": len(ok)}
    for key in keys:
        out[key] = summary([r[key] for r in ok]) if ok else None
    out["failures"] = sorted({r["failure"] for r in runs if not r["succeeded"]})
    return out


class Cell:
    """One working directory; a calibrated database copied for every run."""

    def __init__(self, work):
        self.work = work
        self.base_db = os.path.join(work, "base.db")

    def calibrate(self, scene, runs=3, model=None, strategies=("optimized",)):
        """Executions whose measured durations (mean and spread per task) the measured runs plan with, on a
        fresh base database; with `model`, executions of that model (e.g. beside a slower human); the runs
        take the strategies in turn (a feasible plan's random allocations sample the robot on other tasks,
        beside other human tasks)."""
        for suffix in ("", "-wal", "-shm"):
            if os.path.exists(self.base_db + suffix):
                os.remove(self.base_db + suffix)
        server = Server(self.base_db, self.work)
        try:
            for seed in range(1000, 1000 + runs):
                cell_run(server, scene, seed, history=seed > 1000 and not model, model=model,
                         strategy=strategies[(seed - 1000) % len(strategies)])
        finally:
            server.stop()

    def model(self, scene, human_delta_s, human_mean_s=None, coupled=False, name="model"):
        """The scene's mosaic model with the calibrated durations, every human bound set to +-human_delta_s;
        the human's nominal durations scaled to a mean of human_mean_s if given; coupled: the rows in order
        (each DoRow target before the next, as the paper's production timeline reads)."""
        db = os.path.join(self.work, "model.db")
        shutil.copy(self.base_db, db)
        server = Server(db, self.work)
        try:
            run([CLI, "--server", server.address, "scene", "import", os.path.join(ROOT, "data/scenes", scene + ".json")])
            planned = run([CLI, "--server", server.address, "--json", "plan", "process", "--stored-mosaic",
                           "--durations-from-history", "--budget", "1s"])
            if planned.returncode != 0:
                raise RuntimeError(planned.stderr)
            model = json.loads(planned.stdout)["model"]
        finally:
            server.stop()
            os.remove(db)
        workers = {w["id"]: w.get("kind") for w in model["workers"]}
        human = [d for task in model["tasks"] for d in task["durations"] if workers[d["workerId"]] == "WORKER_KIND_HUMAN"]
        scale = human_mean_s / statistics.fmean(d["nominalS"] for d in human) if human_mean_s and human else 1.0
        for duration in human:
            duration["nominalS"] *= scale
            duration["deltaS"] = min(human_delta_s, duration["nominalS"])
        if coupled:
            rows = sorted(t["id"] for t in model["targets"] if t["id"].startswith("DoRow_"))
            model["precedences"] = model.get("precedences", []) + [
                {"before": a, "after": b, "minGapS": 0.0} for a, b in zip(rows, rows[1:])]
        if model.get("maxProcessTimeS"):
            # The horizon was set for the calibrated durations; longer human tasks need a longer one.
            model["maxProcessTimeS"] *= max(1.0, scale)
        path = os.path.join(self.work, f"{scene}-{name}.json")
        with open(path, "w") as out:
            json.dump(model, out)
        return path

    def measure(self, scene, seed, calibrated=True, **kwargs):
        db = os.path.join(self.work, "run.db")
        for suffix in ("", "-wal", "-shm"):
            if os.path.exists(db + suffix):
                os.remove(db + suffix)
        if calibrated and os.path.exists(self.base_db):
            shutil.copy(self.base_db, db)
        server = Server(db, self.work)
        try:
            return cell_run(server, scene, seed, history=calibrated, **kwargs)
        finally:
            server.stop()


def tamp(cell, runs):
    cell.calibrate("mosaic-50")
    keys = ["etp_s", "planned_s", "it_pct", "ct_pct", "st_s", "replans", "latency_s", "robot_tasks", "human_tasks",
            "wall_s"]
    sides = {"optimized": [], "feasible": []}
    for seed in range(1, runs + 1):
        for strategy in sides:
            sides[strategy].append(cell.measure("mosaic-50", seed, strategy=strategy))
            print(f"tamp seed {seed} {strategy}: {sides[strategy][-1]['etp_s']:.1f} s", file=sys.stderr)
    result = {name: side(r, keys) for name, r in sides.items()}
    o, f = result["optimized"], result["feasible"]
    result["etp_ratio"] = o["etp_s"]["mean"] / f["etp_s"]["mean"] if o["etp_s"] and f["etp_s"] else None
    result["commit"] = head_commit()
    rows = [f"Measured at commit {result['commit']}; each plan's measured planning time is charged to the virtual "
            "clock (replans and online robot actions). Optimized replans warm-started and improving; feasible plans "
            "repaired (re-timed), searched anew only after a refusal or a failure.", "",
            "| plan | ET_P s (paper) | first plan s | IT % (paper) | CT % (paper) | ST s | replans | latency s "
            "| robot / human tasks (human sd) | wall s |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for name in ("optimized", "feasible"):
        s, p = result[name], PAPER["tamp"][name]
        if not s["etp_s"]:
            rows.append(f"| {name} | no run succeeded: {s['failures']} ||||||||")
            continue
        rows.append(f"| {name} ({s['succeeded']}/{s['runs']}) | {s['etp_s']['mean']:.1f} ± {s['etp_s']['std']:.1f} ({p['etp_s']}) "
                    f"| {s['planned_s']['mean']:.1f} "
                    f"| {s['it_pct']['mean']:.2f} ± {s['it_pct']['std']:.2f} ({p['it_pct']}) "
                    f"| {s['ct_pct']['mean']:.1f} ± {s['ct_pct']['std']:.1f} ({p['ct_pct']}) | {s['st_s']['mean']:.1f} "
                    f"| {s['replans']['mean']:.1f} | {s['latency_s']['mean']:.2f} "
                    f"| {s['robot_tasks']['mean']:.1f} / {s['human_tasks']['mean']:.1f} "
                    f"({s['human_tasks']['std']:.1f}) "
                    f"| {s['wall_s']['median']:.1f} |")
    if result["etp_ratio"]:
        rows.append(f"\nOptimized ET_P / feasible ET_P = {result['etp_ratio']:.3f} (paper 467/557 = 0.838; target <= 0.84).")
    return result, rows


def robustness(cell, runs, scenes=("mosaic-4", "mosaic-9", "mosaic-16")):
    """Experiment 1.2: each side executed as its method executes it. Flexible: OPTIMIZED, its bounds kept,
    warm-started improving replans. Fixed-duration: its schedule held (each task at its planned start, a late
    end a violation), replanned from scratch. Human tasks of the paper's length, +-5 s drawn the same for both
    sides; planning latency charged, as measured and (sensitivity) as the paper's."""
    result = {"commit": head_commit(), "human_mean_s": PAPER_HUMAN_TASK_S, "human_delta_s": 5.0,
              "paper_latency": PAPER_LATENCY, "paper_action_latency_s": PAPER_ACTION_LATENCY_S}
    paper_latencies = ", ".join(f"{k} {v['fixed_duration']} / {v['flexible']} s" for k, v in PAPER_LATENCY.items())
    rows = [f"Measured at commit {result['commit']}. Human tasks stretched to a mean of {PAPER_HUMAN_TASK_S} s "
            "(the paper's length), durations drawn in nominal +- 5 s, the same draw for both sides. The flexible plan "
            "keeps its bounds and replans warm-started; the fixed-duration plan is held to its schedule and replanned "
            "from scratch. Latency `measured`: each plan's wall time on the virtual clock; `paper`: the paper's "
            f"planning times per replan (fixed / flexible: {paper_latencies})"
            f" and {PAPER_ACTION_LATENCY_S} s per robot action, both sides.", "",
            "| mosaic | rows | latency | flexible exec s (ok/runs) | first plan s | replans (waits) | outside bounds "
            "| latency s | fixed exec s (ok/runs) | first plan s | replans (waits) | latency s | flexible / fixed (paper) |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    fmt = lambda s: f"{s['mean']:.1f} ± {s['std']:.1f}" if s else "n/a"
    mean = lambda s, digits=1: f"{s['mean']:.{digits}f}" if s else "n/a"
    for scene in scenes:
        cell.calibrate(scene)
        # The robot's durations are measured beside the human it will work beside: the paper-length human slows
        # it for longer than the usual one does.
        cell.calibrate(scene, runs=6, model=cell.model(scene, 5.0, PAPER_HUMAN_TASK_S, name="calibration"),
                       strategies=("optimized", "feasible"))
        result[scene] = {}
        for rows_kind in ("uncoupled", "coupled"):
            # Both plans are made for the noise the human brings: its bounds are +-5 s (the flexible plan keeps
            # them, the fixed-duration one plans the nominal durations only).
            model = cell.model(scene, 5.0, PAPER_HUMAN_TASK_S, coupled=rows_kind == "coupled", name=rows_kind)
            result[scene][rows_kind] = {}
            for latency in ("measured", "paper"):
                sides = {"flexible": [], "fixed_duration": []}
                for seed in range(1, runs + 1):
                    for name, strategy in (("flexible", "optimized"), ("fixed_duration", "fixed-duration")):
                        charged = latency if latency == "measured" else \
                            f"{PAPER_LATENCY[scene][name]},{PAPER_ACTION_LATENCY_S}"
                        sides[name].append(cell.measure(scene, seed, strategy=strategy, human_delta=5.0, model=model,
                                                        latency=charged))
                    print(f"robustness {scene} {rows_kind} {latency} seed {seed}: {sides['flexible'][-1]['etp_s']:.1f}"
                          f" vs {sides['fixed_duration'][-1]['etp_s']:.1f} s", file=sys.stderr)
                entry = {}
                for name, r in sides.items():
                    s_ = side(r, ["etp_s", "planned_s", "replans", "wait_replans", "outside", "latency_s",
                                  "overruns_robot", "overruns_human"])
                    entry[name] = {"exec_s": s_["etp_s"], "planned_s": s_["planned_s"], "replans": s_["replans"],
                                   "wait_replans": s_["wait_replans"],
                                   "outside_bounds": s_["outside"], "latency_s": s_["latency_s"],
                                   "overruns_robot": s_["overruns_robot"], "overruns_human": s_["overruns_human"],
                                   "runs": s_["runs"], "succeeded": s_["succeeded"], "failures": s_["failures"]}
                fl, fx, p = entry["flexible"], entry["fixed_duration"], PAPER["robustness"][scene]
                entry["ratio"] = fl["exec_s"]["mean"] / fx["exec_s"]["mean"] if fl["exec_s"] and fx["exec_s"] else None
                result[scene][rows_kind][latency] = entry
                ratio = f"{entry['ratio']:.2f}" if entry["ratio"] else "n/a"
                rows.append(f"| {scene} | {rows_kind} | {latency} | {fmt(fl['exec_s'])} ({fl['succeeded']}/{fl['runs']}) "
                            f"| {mean(fl['planned_s'])} | {mean(fl['replans'], 2)} ({mean(fl['wait_replans'], 2)}) "
                            f"| {mean(fl['outside_bounds'], 2)} "
                            f"| {mean(fl['latency_s'], 2)} | {fmt(fx['exec_s'])} ({fx['succeeded']}/{fx['runs']}) "
                            f"| {mean(fx['planned_s'])} | {mean(fx['replans'], 1)} ({mean(fx['wait_replans'], 1)}) "
                            f"| {mean(fx['latency_s'], 2)} "
                            f"| {ratio} ({p[0]}/{p[1]} = {p[0] / p[1]:.2f}) |")
    rows += ["", "Means ± standard deviations over the succeeded runs; `replans (waits)`: all replans, and in brackets "
             "those that let a robot task blocked beside a human wait for it (no plan broke); `outside bounds`: done "
             "tasks whose duration fell outside the bounds they were dispatched with; `latency s`: planning time "
             "charged per run. The robot's durations come from calibration runs beside the "
             "paper-length human tasks."]
    return result, rows


def online_vs_precomputed(cell, runs, scenes=("mosaic-4", "mosaic-9", "mosaic-16")):
    """Experiment 1.1: the proposed method (task-level plan, each robot action planned online to all its goals)
    against the paper's baseline, the movement-level plan of Pellegrinelli et al. 2017 (its plan chooses each
    slot's cube; the robot's actions are planned offline with them and replayed). Fresh databases; each plan's
    measured planning time charged to the virtual clock."""
    result = {"commit": head_commit()}
    rows = [f"Measured at commit {result['commit']} on fresh databases (no history). Multi-goal: the task-level plan "
            "with its duration estimate, each robot action planned online to every goal (its planning time charged to "
            "the virtual clock). Movement level: the baseline of Pellegrinelli et al. 2017, its plan choosing each "
            "slot's cube (movement durations from the geometry, the robot's re-timed by its offline paths), every "
            "robot action planned offline and replayed, re-checked against the human and the cubes placed since.", "",
            "| mosaic | supply | movement level exec s (ok/runs) | first plan s | replans | rad "
            "| multi-goal exec s (ok/runs) | first plan s | replans | latency s | rad "
            "| exec time change (paper) | distance change |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    fmt = lambda s: f"{s['mean']:.1f} ± {s['std']:.1f}" if s else "n/a"
    mean = lambda s, digits=1: f"{s['mean']:.{digits}f}" if s else "n/a"
    for scene in scenes:
        result[scene] = {}
        for supply, file in (("needed", scene), ("all_cubes", scene + "-all-cubes")):
            sides = {"movement_level": [], "multi_goal": []}
            for seed in range(1, runs + 1):
                sides["movement_level"].append(cell.measure(file, seed, calibrated=False, level="movement"))
                sides["multi_goal"].append(cell.measure(file, seed, calibrated=False, action="multi-goal"))
            entry = {}
            for name, r in sides.items():
                s_ = side(r, ["etp_s", "planned_s", "replans", "latency_s", "distance_rad"])
                entry[name] = {"exec_s": s_["etp_s"], "planned_s": s_["planned_s"], "replans": s_["replans"],
                               "latency_s": s_["latency_s"], "distance_rad": s_["distance_rad"], "runs": s_["runs"],
                               "succeeded": s_["succeeded"], "failures": s_["failures"]}
            base, mg = entry["movement_level"], entry["multi_goal"]
            if base["exec_s"] and mg["exec_s"]:
                entry["exec_change_pct"] = 100.0 * (mg["exec_s"]["mean"] / base["exec_s"]["mean"] - 1.0)
                entry["distance_change_pct"] = 100.0 * (mg["distance_rad"]["mean"] / base["distance_rad"]["mean"] - 1.0)
            result[scene][supply] = entry
            paper = PAPER["online_vs_precomputed"][scene][0 if supply == "needed" else 1]
            change = (f"{entry['exec_change_pct']:+.1f} % ({paper:+d} %) | {entry['distance_change_pct']:+.1f} %"
                      if "exec_change_pct" in entry else f"n/a ({paper:+d} %) | n/a")
            rows.append(f"| {scene} | {supply} | {fmt(base['exec_s'])} ({base['succeeded']}/{base['runs']}) "
                        f"| {mean(base['planned_s'])} | {mean(base['replans'])} | {mean(base['distance_rad'])} "
                        f"| {fmt(mg['exec_s'])} ({mg['succeeded']}/{mg['runs']}) | {mean(mg['planned_s'])} "
                        f"| {mean(mg['replans'])} | {mean(mg['latency_s'], 2)} | {mean(mg['distance_rad'])} | {change} |")
            failures = base["failures"] + mg["failures"]
            if failures:
                rows.append(f"|  | failures: {'; '.join(failures)[:300]} |||||||||||")
            print(f"online_vs_precomputed {scene} {supply}: {rows[-1]}", file=sys.stderr)
    rows += ["", "Means ± standard deviations over the succeeded runs; `exec time change`: multi-goal against the movement "
             "level (negative: the proposed method is faster)."]
    return result, rows


def robot_bounds(execution):
    """Per robot task of the execution: (actual duration, the initial plan's duration bound)."""
    bounds = {}
    for timeline in execution.get("initialPlan", {}).get("timelines", []):
        for token in timeline.get("tokens", []):
            d = token.get("duration", {})
            bounds[(timeline["workerId"], token["value"])] = (d.get("lowerS", 0.0), d.get("upperS", 0.0))
    out = []
    for task in execution.get("tasks", []):
        if task.get("workerId") != "robot" or ("robot", task["taskId"]) not in bounds:
            continue
        out.append((task["actualEndS"] - task["actualStartS"], bounds[("robot", task["taskId"])]))
    return out


def timed_plan(server):
    started = time.time()
    planned = run([CLI, "--server", server.address, "--timeout", "300", "--json", "plan", "process", "--stored-mosaic",
                   "--budget", "1s"])
    if planned.returncode != 0:
        raise RuntimeError(planned.stderr)
    response = json.loads(planned.stdout)
    return time.time() - started, response


# The mosaic no shipped file holds: mosaic-16's table moved and turned, with a barrier and distractor cubes
# (bench/scene_variant.py, this seed).
GENERATED_BASE, GENERATED_SEED = "mosaic-16", 1


def generated_scene(work):
    base = os.path.join(ROOT, "data/scenes", GENERATED_BASE + ".json")
    made = run([sys.executable, os.path.join(ROOT, "bench/scene_variant.py"), base, str(GENERATED_SEED)])
    if made.returncode != 0:
        raise RuntimeError("scene_variant.py: " + made.stderr)
    path = os.path.join(work, f"{GENERATED_BASE}-variant-{GENERATED_SEED}.json")
    with open(path, "w") as f:
        f.write(made.stdout)
    return path


def kept_rpc_s(log, start):
    """The second PlanProcess call of a run as the server's call log times it (from offset `start`)."""
    with open(log, "rb") as f:
        f.seek(start)
        text = f.read().decode("utf-8", "replace")
    calls = re.findall(r"/tandem\.v1\.PlannerService/PlanProcess OK ([0-9.]+) ms", text)
    if len(calls) < 2:
        raise RuntimeError("the server's log holds " + str(len(calls)) + " PlanProcess calls of this run, not 2")
    return float(calls[1]) / 1000.0


def estimation(cell, runs, scenes=("mosaic-9", "mosaic-16", "mosaic-50", "generated")):
    result = {"commit": run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"]).stdout.strip(), "scenes": {},
              "generated_scene": f"bench/scene_variant.py data/scenes/{GENERATED_BASE}.json {GENERATED_SEED}"}
    paths = {scene: os.path.join(ROOT, "data/scenes", scene + ".json") for scene in scenes if scene != "generated"}
    if "generated" in scenes:
        paths["generated"] = generated_scene(cell.work)
    rows = [f"Measured at commit {result['commit']}. Every run on a fresh database with no execution history; each plan's measured planning time charged to the virtual clock.", "",
            "| mosaic | runs ok | first plan (s) | executed ET_P (s) | gap | replans | robot tasks in bounds | "
            "estimate + first plan (s) | plan with the estimate kept (s) | its PlanProcess call (ms) |",
            "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|"]
    for scene in scenes:
        samples = []
        for seed in range(1, runs + 1):
            db = os.path.join(cell.work, "run.db")
            for suffix in ("", "-wal", "-shm"):
                if os.path.exists(db + suffix):
                    os.remove(db + suffix)
            log = os.path.join(cell.work, "server.log")
            log_start = os.path.getsize(log) if os.path.exists(log) else 0
            server = Server(db, cell.work)
            try:
                imported = run([CLI, "--server", server.address, "scene", "import", paths[scene]])
                if imported.returncode != 0:
                    raise RuntimeError(f"{scene}: " + imported.stderr)
                first_s, first = timed_plan(server)
                kept_s, _ = timed_plan(server)
                measured = run([CELL, "--server", server.address, "--seed", str(seed), "--latency", "measured", "--json"],
                               timeout=900)
                execution = json.loads(measured.stdout)["execution"]
            finally:
                server.stop()
            metrics = execution.get("metrics", {})
            bounded = robot_bounds(execution)
            inside = sum(1 for actual, (lower, upper) in bounded if lower - 1e-3 <= actual <= upper + 1e-3)
            planned = metrics.get("plannedMakespanS", 0.0)
            samples.append({
                "succeeded": execution.get("state") == "EXECUTION_STATE_SUCCEEDED",
                "planned_s": planned, "etp_s": metrics.get("processTimeS", 0.0),
                "gap_pct": 100.0 * (metrics.get("processTimeS", 0.0) / planned - 1.0) if planned else 0.0,
                "replans": metrics.get("replans", 0),
                "robot_inside_pct": 100.0 * inside / len(bounded) if bounded else 100.0,
                "estimate_and_plan_s": first_s, "kept_plan_s": kept_s, "kept_rpc_s": kept_rpc_s(log, log_start),
                "durations_source": first.get("durationsSource", ""), "failure": execution.get("failure", ""),
            })
        summary_of = side(samples, ["planned_s", "etp_s", "gap_pct", "replans", "robot_inside_pct",
                                    "estimate_and_plan_s", "kept_plan_s", "kept_rpc_s"])
        summary_of["durations_sources"] = sorted({r["durations_source"] for r in samples})
        summary_of["gap_pct_per_seed"] = [round(r["gap_pct"], 2) for r in samples]
        result["scenes"][scene] = summary_of
        m = {k: (summary_of[k] or {}).get("median", float("nan")) for k in
             ("planned_s", "etp_s", "gap_pct", "replans", "robot_inside_pct", "estimate_and_plan_s", "kept_plan_s",
              "kept_rpc_s")}
        rows.append(f"| {scene} | {summary_of['succeeded']}/{summary_of['runs']} | {m['planned_s']:.1f} | {m['etp_s']:.1f} | "
                    f"{m['gap_pct']:+.1f} % | {m['replans']:.0f} | {m['robot_inside_pct']:.0f} % | "
                    f"{m['estimate_and_plan_s']:.2f} | {m['kept_plan_s']:.2f} | {1000 * m['kept_rpc_s']:.0f} |")
    rows += ["", "Medians over the seeded runs. Targets: gap within 5 %, at most 2 replans, at least 95 % of robot "
             "tasks inside their bounds; the estimate of mosaic-50 within 10 s, a plan with it kept within 0.1 s "
             "(whole CLI calls, process start and printing the response included; the call itself as the "
             "server's call log times it, in the last column); the generated mosaic (`"
             + result["generated_scene"] + "`: the table moved and turned, a barrier, distractor cubes) within 10 %."]
    return result, rows


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("name", choices=["tamp", "robustness", "online_vs_precomputed", "estimation"])
    parser.add_argument("--out", required=True)
    parser.add_argument("--markdown", required=True)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--runs", type=int, default=0)
    args = parser.parse_args()
    runs = args.runs or (3 if args.quick else {"tamp": 20, "robustness": 20, "online_vs_precomputed": 20,
                                               "estimation": 10}[args.name])
    work = tempfile.mkdtemp(prefix="tandem-bench-")
    started = time.time()
    try:
        cell = Cell(work)
        experiments = {"tamp": tamp, "robustness": robustness, "online_vs_precomputed": online_vs_precomputed,
                       "estimation": estimation}
        result, rows = experiments[args.name](cell, runs)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    result["runs_per_side"] = runs
    result["bench_wall_s"] = time.time() - started
    with open(args.out, "w") as out:
        json.dump(result, out, indent=2)
        out.write("\n")
    header = [f"# {args.name}: simulated cell, {runs} seeded runs per side (means ± std over succeeded runs)", ""]
    with open(args.markdown, "w") as out:
        out.write("\n".join(header + rows) + "\n")


if __name__ == "__main__":
    main()
