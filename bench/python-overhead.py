"""What the Python package adds to an evaluation, in CPU time (so a loaded machine does not
blur it), against the simulation's own CPU time: BENCHMARKS.md, "The Python package".

  simulate: per call, the calling thread's CPU time in dirloco.simulate minus the
            simulation's own (Evaluation.cpu_seconds; it runs on the calling thread); with
            --worker PATH, beside it the CPU time of `worker simulate` (a process: start-up,
            the robot file, the simulation, the written result) on the same controller.: building the request, checking the
            controller, and turning the trajectory into a NumPy array.
  cluster:  the main thread's CPU time during Cluster.evaluate of a batch (building the
            requests, waiting, converting the results; the simulations run on the workers'
            threads), per evaluation, against the simulations' mean CPU time.

  dispatch: with --coordinator PATH, rounds of --jobs random spider9 controllers (seeds 0 to
            jobs-1) through Cluster.evaluate, and `coordinator bench` with the same jobs,
            rounds and local workers, in turn --blocks times: evaluations per second (wall),
            so the machine must be idle.

Usage: python bench/python-overhead.py [--repeats 3] [--batch 20] [--workers 2]
           [--worker target/release/worker] [--coordinator target/release/coordinator --jobs 40 --rounds 3 --blocks 2]
"""

import argparse
import os
import re
import resource
import statistics
import subprocess
import tempfile
import time

import dirloco

parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("--repeats", type=int, default=3)
parser.add_argument("--batch", type=int, default=20)
parser.add_argument("--workers", type=int, default=2)
parser.add_argument("--worker", help="the worker binary, for the comparison with `worker simulate`")
parser.add_argument("--coordinator", help="the coordinator binary, for the dispatch comparison")
parser.add_argument("--jobs", type=int, default=40)
parser.add_argument("--rounds", type=int, default=3)
parser.add_argument("--blocks", type=int, default=2)
args = parser.parse_args()

print(f"dirloco {dirloco.__version__}, build {dirloco.BUILD_FINGERPRINT}")
# The process's first simulation pays once for what later calls reuse (NumPy's array
# machinery on the first trajectory): measured apart. Thread CPU, not the process's: NumPy's
# BLAS threads spin for a while after it loads, on other threads.
warm = dirloco.robot("spider9")
start = time.thread_time()
first = dirloco.simulate(warm, dirloco.Controller.random(warm, 999), target_deg=20.0)
first.trajectory
print(f"first call in the process: {1e3 * (time.thread_time() - start - first.cpu_seconds):.1f} ms beyond its simulation, once")


def worker_cpu(name, seed):
    """The CPU seconds of `worker simulate NAME --seed SEED` (user + system)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([args.worker, "simulate", name, "--target", "20", "--seed", str(seed), "--out", os.path.join(out, "r")], check=True, capture_output=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime


print("robot     sim CPU s  call CPU s  overhead ms  overhead %" + ("  worker simulate CPU s" if args.worker else ""))
shares = []
sim_cpu = {}
for name in dirloco.robots():
    body = dirloco.robot(name)
    sims, calls, workers = [], [], []
    for seed in range(args.repeats):
        controller = dirloco.Controller.random(body, seed)
        start = time.thread_time()
        result = dirloco.simulate(body, controller, target_deg=20.0)
        result.trajectory  # the NumPy array a caller reads
        calls.append(time.thread_time() - start)
        sims.append(result.cpu_seconds)
        if args.worker:
            workers.append(worker_cpu(name, seed))
    sim, call = statistics.mean(sims), statistics.mean(calls)
    sim_cpu[name] = sim
    shares.append((call - sim) / sim)
    print(f"{name:9s} {sim:9.3f}  {call:10.3f}  {1e3 * (call - sim):11.2f}  {100 * (call - sim) / sim:10.2f}" + (f"  {statistics.mean(workers):21.3f}" if workers else ""))
print(f"simulate: the Python call adds {100 * statistics.mean(shares):.2f}% on average (max {100 * max(shares):.2f}%)")

body = dirloco.robot("gecko7")
batch = [(body, dirloco.Controller.random(body, 100 + i), 20.0) for i in range(args.batch)]
with dirloco.Cluster(local_workers=args.workers, cluster="bench-python") as cluster:
    cluster.evaluate(batch[:2])  # the workers' first job, outside the measure
    start_cpu, start_wall = time.thread_time(), time.perf_counter()
    results = cluster.evaluate(batch)
    main_cpu, wall = time.thread_time() - start_cpu, time.perf_counter() - start_wall
    per = main_cpu / len(batch)
    print(f"cluster: {len(batch)} evaluations of gecko7 on {args.workers} local workers in {wall:.2f} s ({len(batch) / wall:.2f} evaluations/s); the Python thread's CPU {1e3 * per:.3f} ms per evaluation, {100 * per / sim_cpu['gecko7']:.3f}% of gecko7's simulation CPU ({sim_cpu['gecko7']:.3f} s)")

if args.coordinator:
    spider = dirloco.robot("spider9")
    jobs = [(spider, dirloco.Controller.random(spider, i), 20.0) for i in range(args.jobs)]
    for block in range(args.blocks):
        with dirloco.Cluster(local_workers=args.workers, cluster=f"bench-python-{block}") as cluster:
            cluster.wait_for_workers(args.workers)
            rates = []
            for _ in range(args.rounds):
                start = time.perf_counter()
                cluster.evaluate(jobs)
                rates.append(len(jobs) / (time.perf_counter() - start))
        out = subprocess.run([args.coordinator, "bench", "spider9", "--jobs", str(args.jobs), "--rounds", str(args.rounds), "--local-workers", str(args.workers), "--cluster", f"bench-coordinator-{block}"], check=True, capture_output=True, text=True).stdout
        theirs = [float(r) for r in re.search(r"rounds of \d+: ([\d. ]+) evaluations/s", out).group(1).split()]
        # Its rates print with one decimal; its median time per evaluation is exact.
        py, co = statistics.median(rates), 1e6 / float(re.search(r"median ([\d.]+) µs per evaluation", out).group(1))
        print(f"dispatch block {block + 1}: Cluster.evaluate {' '.join(f'{r:.2f}' for r in rates)} evaluations/s (median {py:.2f}); coordinator bench {' '.join(f'{r:.1f}' for r in theirs)} (median {co:.2f}); Python/coordinator {py / co:.3f}")
