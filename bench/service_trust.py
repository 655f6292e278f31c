#!/usr/bin/python3
"""A service a cell can trust, measured against a real tandem-server (issue "A service a cell can trust"):

  start_under_load  While a PRECOMPUTED StartExecution of mosaic-50 plans (its offline paths: seconds),
                    GetExecution, ListExecutions and a metrics scrape are called every 20 ms; their
                    latencies (median, max) per start, over 3 starts (medians of them). Target: none
                    waits > 100 ms.
  slow_clients      20 metrics connections held open by idle or slow clients (half of them sent half a
                    request line); then 20 scrapes, one after another. Target: each <= 100 ms.
  watchers          200 WatchExecution streams on a mosaic-50 run of the simulated cell (virtual clock),
                    the server's threads counted (streams are reactors, not threads),
                    whose worker streams are replaced every 100 messages, every other old one left open
                    and silent (tandem-cell --reconnect-every): the run succeeds, the server's resident
                    memory before, at its peak during, and after. Target: >= 50 reconnects, SUCCEEDED.

Stubs are generated with protoc and Debian's grpc_python_plugin (python3-grpcio, python3-protobuf), as the
cross-language client check does. Writes JSON and a markdown table with the commit measured.
Usage: service_trust.py --out FILE.json --markdown FILE.md [--quick]
"""
import argparse
import importlib
import json
import os
import shutil
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SERVER = os.path.join(ROOT, "build/server/tandem-server")
CLI = os.path.join(ROOT, "build/client/tandem")
CELL = os.path.join(ROOT, "build/client/tandem-cell")
PROTOS = ["tandem/v1/scene.proto", "tandem/v1/process.proto", "tandem/v1/planner.proto", "tandem/v1/execution.proto"]


def stubs(work):
    out = os.path.join(work, "stubs")
    os.makedirs(out)
    subprocess.run(["protoc", f"-I{ROOT}/proto", "-I/usr/include", f"--python_out={out}", f"--grpc_out={out}",
                    "--plugin=protoc-gen-grpc=/usr/bin/grpc_python_plugin", *PROTOS], check=True)
    sys.path.insert(0, out)
    return (importlib.import_module("tandem.v1.execution_pb2"), importlib.import_module("tandem.v1.execution_pb2_grpc"),
            importlib.import_module("tandem.v1.planner_pb2"))


class Server:
    def __init__(self, work):
        self.port_file = os.path.join(work, "port")
        self.metrics_file = os.path.join(work, "metrics.port")
        self.log = open(os.path.join(work, "server.log"), "ab")
        self.process = subprocess.Popen(
            [SERVER, "--listen", "127.0.0.1:0", "--port-file", self.port_file, "--db", os.path.join(work, "tandem.db"),
             "--metrics-listen", "127.0.0.1:0", "--metrics-port-file", self.metrics_file],
            stdout=self.log, stderr=subprocess.STDOUT)
        for _ in range(400):
            if all(os.path.exists(f) and open(f).read().strip() for f in (self.port_file, self.metrics_file)):
                break
            time.sleep(0.05)
        self.address = "127.0.0.1:" + open(self.port_file).read().strip()
        self.metrics_port = int(open(self.metrics_file).read().strip())

    def threads(self):
        with open(f"/proc/{self.process.pid}/status") as status:
            for line in status:
                if line.startswith("Threads:"):
                    return int(line.split()[1])
        return 0

    def rss_mb(self):
        with open(f"/proc/{self.process.pid}/status") as status:
            for line in status:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
        return 0.0

    def scrape(self):
        started = time.perf_counter()
        with urllib.request.urlopen(f"http://127.0.0.1:{self.metrics_port}/metrics", timeout=30) as response:
            response.read()
        return time.perf_counter() - started

    def stop(self):
        self.process.terminate()
        self.process.wait(timeout=30)
        self.log.close()


def cli(server, *arguments):
    result = subprocess.run([CLI, "--server", server.address, "--timeout", "120", *arguments], capture_output=True,
                            text=True)
    if result.returncode != 0:
        raise RuntimeError(" ".join(arguments) + ": " + result.stderr)
    return result.stdout


def summary_ms(seconds):
    values = [s * 1000.0 for s in seconds]
    return {"median_ms": statistics.median(values), "max_ms": max(values), "calls": len(values)}


def start_under_load(server, execution_pb2, execution_grpc, planner_pb2, channel, repetitions):
    stub = execution_grpc.ExecutionServiceStub(channel)
    # An earlier execution to read (and the duration estimate made, as a cell's first start would).
    earlier = stub.StartExecution(execution_pb2.StartExecutionRequest(mosaic={}, clock=2), timeout=300).execution.id
    stub.CancelExecution(execution_pb2.CancelExecutionRequest(execution_id=earlier), timeout=30)
    runs = []
    for _ in range(repetitions):
        done = threading.Event()
        start_s = {}

        def start():
            began = time.perf_counter()
            request = execution_pb2.StartExecutionRequest(mosaic={}, clock=2,
                                                          action_strategy=planner_pb2.ACTION_STRATEGY_PRECOMPUTED)
            start_s["id"] = stub.StartExecution(request, timeout=600).execution.id
            start_s["s"] = time.perf_counter() - began
            done.set()

        thread = threading.Thread(target=start)
        thread.start()
        latencies = {"GetExecution": [], "ListExecutions": [], "metrics scrape": []}
        while not done.is_set():
            began = time.perf_counter()
            stub.GetExecution(execution_pb2.GetExecutionRequest(execution_id=earlier), timeout=30)
            latencies["GetExecution"].append(time.perf_counter() - began)
            began = time.perf_counter()
            stub.ListExecutions(execution_pb2.ListExecutionsRequest(), timeout=30)
            latencies["ListExecutions"].append(time.perf_counter() - began)
            latencies["metrics scrape"].append(server.scrape())
            time.sleep(0.02)
        thread.join()
        stub.CancelExecution(execution_pb2.CancelExecutionRequest(execution_id=start_s["id"]), timeout=30)
        runs.append({"start_s": start_s["s"], "calls": {name: summary_ms(values) for name, values in latencies.items()}})
    names = runs[0]["calls"].keys()
    return {"runs": runs, "start_s_median": statistics.median(r["start_s"] for r in runs),
            "calls": {name: {"calls": sum(r["calls"][name]["calls"] for r in runs),
                             "median_ms": statistics.median(r["calls"][name]["median_ms"] for r in runs),
                             "max_ms_per_run": [r["calls"][name]["max_ms"] for r in runs],
                             "max_ms_median": statistics.median(r["calls"][name]["max_ms"] for r in runs)}
                      for name in names}}


def slow_clients(server, scrapes):
    held = []
    for i in range(20):
        connection = socket.create_connection(("127.0.0.1", server.metrics_port))
        if i % 2:
            connection.sendall(b"GET /metr")
        held.append(connection)
    time.sleep(0.1)
    times = [server.scrape() for _ in range(scrapes)]
    for connection in held:
        connection.close()
    return summary_ms(times)


def watchers(server, execution_pb2, execution_grpc, channel, count):
    stub = execution_grpc.ExecutionServiceStub(channel)
    before = server.rss_mb()
    threads_before = server.threads()
    started = stub.StartExecution(execution_pb2.StartExecutionRequest(mosaic={}, clock=2, seed=1), timeout=300).execution.id
    updates = [0] * count
    streams = []

    def watch(index):
        call = stub.WatchExecution(execution_pb2.WatchExecutionRequest(execution_id=started), timeout=900)
        streams.append(call)
        for _ in call:
            updates[index] += 1

    threads = [threading.Thread(target=watch, args=(i,)) for i in range(count)]
    for thread in threads:
        thread.start()
    time.sleep(1.0)
    peak = [server.rss_mb()]
    threads_peak = [server.threads()]
    sampling = threading.Event()

    def sample():
        while not sampling.wait(0.05):
            peak.append(server.rss_mb())
            threads_peak.append(server.threads())

    sampler = threading.Thread(target=sample)
    sampler.start()
    began = time.perf_counter()
    report = json.loads(subprocess.run([CELL, "--server", server.address, "--execution", started, "--seed", "1",
                                        "--reconnect-every", "100", "--json"],
                                       capture_output=True, text=True, timeout=900).stdout)
    wall = time.perf_counter() - began
    for thread in threads:
        thread.join(timeout=60)
    sampling.set()
    sampler.join()
    return {"watchers": count, "state": report["execution"]["state"], "cell_wall_s": wall,
            "reconnects": report["cell"]["reconnects"],
            "server_threads_before": threads_before, "server_threads_peak": max(threads_peak),
            "rss_before_mb": before, "rss_peak_mb": max(peak), "rss_after_mb": server.rss_mb(),
            "updates_per_watcher": {"min": min(updates), "median": statistics.median(updates), "max": max(updates)}}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--out", required=True)
    parser.add_argument("--markdown", required=True)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    import grpc  # python3-grpcio

    work = tempfile.mkdtemp(prefix="tandem-trust-")
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    try:
        execution_pb2, execution_grpc, planner_pb2 = stubs(work)
        server = Server(work)
        try:
            cli(server, "scene", "import", os.path.join(ROOT, "data/scenes/mosaic-50.json"))
            channel = grpc.insecure_channel(server.address)
            result = {"commit": commit,
                      "start_under_load": start_under_load(server, execution_pb2, execution_grpc, planner_pb2, channel,
                                                          1 if args.quick else 3),
                      "slow_clients": slow_clients(server, 5 if args.quick else 20),
                      "watchers": watchers(server, execution_pb2, execution_grpc, channel, 50 if args.quick else 200)}
            channel.close()
        finally:
            server.stop()
    finally:
        shutil.rmtree(work, ignore_errors=True)
    with open(args.out, "w") as out:
        json.dump(result, out, indent=2)
        out.write("\n")
    load = result["start_under_load"]
    rows = [f"# service_trust at {commit}: a real tandem-server, mosaic-50", "",
            f"PRECOMPUTED StartExecution, {len(load['runs'])} runs, median {load['start_s_median']:.2f} s; calls made "
            "meanwhile (target: max <= 100 ms; medians over the runs):", "",
            "| call | calls | median (ms) | max per run (ms) | median of the maxima (ms) |", "|---|---|---|---|---|"]
    for name, figures in load["calls"].items():
        per_run = ", ".join(f"{m:.1f}" for m in figures["max_ms_per_run"])
        rows.append(f"| {name} | {figures['calls']} | {figures['median_ms']:.1f} | {per_run} | {figures['max_ms_median']:.1f} |")
    slow = result["slow_clients"]
    rows += ["", f"Metrics scrapes with 20 slow clients holding connections (target <= 100 ms): {slow['calls']} scrapes, "
                 f"median {slow['median_ms']:.1f} ms, max {slow['max_ms']:.1f} ms.", ""]
    watched = result["watchers"]
    rows += [f"{watched['watchers']} WatchExecution streams on a simulated mosaic-50 run whose workers replaced their "
             f"streams {watched['reconnects']} times (half of the old ones left open): {watched['state']} in "
             f"{watched['cell_wall_s']:.1f} s; server RSS {watched['rss_before_mb']:.0f} MB before, "
             f"{watched['rss_peak_mb']:.0f} MB at its peak, {watched['rss_after_mb']:.0f} MB after; server threads "
             f"{watched['server_threads_before']} before, {watched['server_threads_peak']} at the peak; updates per watcher "
             f"{watched['updates_per_watcher']['min']}..{watched['updates_per_watcher']['max']}."]
    with open(args.markdown, "w") as out:
        out.write("\n".join(rows) + "\n")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
