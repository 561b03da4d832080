#!/usr/bin/env python3
"""How far a worker build moves the committed champions' fitness.

Each committed run's best controller (docs/results/**/best/) is simulated by WORKER with the
run's own body, target and profile, and its Eq. 5 fitness set against the one stored with it
(made by the build that ran it; `coordinator replay` checks the committed build reproduces it
exactly). Prints issue 13's learned-gait figures: the Spearman rank correlation, the median
and worst of |f_new - f_stored| / max(|f_stored|, 0.05), and the five gaits that moved most.
For a physics change that is meant to move results only a little.

    bench/champions-agree.py WORKER [RESULTS_DIR]    e.g. bench/champions-agree.py /tmp/worker-experiment

Needs Python 3.11 (tomllib). Runs two simulations at once.
"""
import concurrent.futures
import glob
import json
import os
import subprocess
import sys
import tempfile
import tomllib

if len(sys.argv) not in (2, 3):
    sys.exit(__doc__)
worker = sys.argv[1]
root = os.path.abspath(sys.argv[2] if len(sys.argv) == 3 else os.path.join(os.path.dirname(__file__), '..', 'docs', 'results'))
runs = sorted(os.path.dirname(os.path.dirname(p)) for p in glob.glob(f'{root}/**/best/controller.json', recursive=True))
if not runs:
    sys.exit(f'champions-agree: no best/controller.json under {root}')
work = tempfile.mkdtemp(prefix='champions-agree-')


def profile_of(config_text):
    """The run config's [profile] tables as a profile file: `[profile.x]` becomes `[x]`."""
    lines = config_text.splitlines()
    out = []
    for line in lines[lines.index('[profile]') + 1:]:
        out.append('[' + line[len('[profile.'):] if line.startswith('[profile.') else line)
    return '\n'.join(out) + '\n'


def simulate(run):
    text = open(f'{run}/config.toml').read()
    tag = os.path.relpath(run, root).replace('/', '_')
    profile = f'{work}/{tag}.toml'
    open(profile, 'w').write(profile_of(text))
    out = f'{work}/{tag}'
    done = subprocess.run([worker, 'simulate', f'{run}/body.json', '--controller', f'{run}/best/controller.json',
                           '--target', str(tomllib.loads(text)['target_deg']), '--profile', profile, '--out', out],
                          capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit(f'champions-agree: {worker} failed on {run}:\n{done.stderr[-2000:]}')
    return json.load(open(f'{run}/best/result.json'))['fitness'], json.load(open(f'{out}/result.json'))['fitness']


with concurrent.futures.ThreadPoolExecutor(2) as pool:
    pairs = list(pool.map(simulate, runs))


def ranks(values):
    order = sorted(range(len(values)), key=lambda i: values[i])
    rank = [0] * len(values)
    for position, i in enumerate(order):
        rank[i] = position
    return rank


n = len(pairs)
stored, new = [p[0] for p in pairs], [p[1] for p in pairs]
spearman = 1 - 6 * sum((a - b) ** 2 for a, b in zip(ranks(stored), ranks(new))) / (n * (n * n - 1))
errors = [abs(b - a) / max(abs(a), 0.05) for a, b in pairs]
ordered = sorted(errors)
median = ordered[n // 2] if n % 2 else (ordered[n // 2 - 1] + ordered[n // 2]) / 2
print(f'{n} champions: Spearman {spearman:.3f}, median error {100 * median:.2f}%, worst {100 * ordered[-1]:.1f}%, '
      f'{sum(a == b for a, b in pairs)} identical')
for i in sorted(range(n), key=lambda i: -errors[i])[:5]:
    print(f'  {os.path.relpath(runs[i], root)}: {stored[i]:.4f} -> {new[i]:.4f}')
