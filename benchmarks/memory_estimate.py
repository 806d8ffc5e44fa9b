"""The memory estimate (solver/memory.py) against the measured peak, three sizes in 1D, 2D and 3D.

Each case runs in its own process: the scene's estimate as domain.check_memory makes it (host
bytes beyond the resident set at that moment), then the run (a few steps), then the peak
resident set size (getrusage ru_maxrss) and Simulation.memory_bytes (the device arrays held).

    python -m benchmarks.memory_estimate
"""

from __future__ import annotations

import json
import subprocess
import sys

CASES = [  # (scene module, keyword arguments of its run)
    ("one_way", dict(dx=0.01)), ("one_way", dict(dx=0.002)), ("one_way", dict(dx=0.0005)),
    ("periodic_pulse", dict(dim=2, dx=0.05)), ("periodic_pulse", dict(dim=2, dx=0.025)),
    ("periodic_pulse", dict(dim=2, dx=0.0125)),
    ("periodic_pulse", dict(dim=3, dx=0.2)), ("periodic_pulse", dict(dim=3, dx=0.1)),
    ("periodic_pulse", dict(dim=3, dx=0.0625)),
    ("periodic_pulse", dict(dim=2, dx=0.025, structure="csr")), ("periodic_pulse", dict(dim=3, dx=0.1, structure="csr")),
]

CHILD = r"""
import json, resource, sys, importlib
from warp_acoustics.model import domain
from warp_acoustics.solver import memory
seen = {}
original = domain.check_memory
def spy(scene, config):
    rss = memory.resident_bytes()
    est = original(scene, config)
    seen.update(rss0=rss, host=est.host, device=est.device, n=est.n, parts=est.parts)
    return est
domain.check_memory = spy
name, kw = sys.argv[1], json.loads(sys.argv[2])
mod = importlib.import_module("scenarios." + name)
kw.setdefault("t_end", 1e-4)
res = mod.run(**kw)
seen.update(peak=resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
            memory_bytes=res.metrics["memory_bytes"])
print("RESULT " + json.dumps(seen))
"""


def main() -> None:
    print(f"{'case':52s} {'N':>9s} {'est host':>10s} {'meas host':>10s} {'ratio':>6s} {'est dev':>9s} "
          f"{'memory_bytes':>12s} {'ratio':>6s}")
    for name, kw in CASES:
        out = subprocess.run([sys.executable, "-c", CHILD, name, json.dumps(kw)], capture_output=True, text=True)
        line = [l for l in out.stdout.splitlines() if l.startswith("RESULT ")]
        if not line:
            print(name, kw, "failed:", out.stderr.strip().splitlines()[-1:])
            continue
        r = json.loads(line[0][7:])
        grown = r["peak"] - r["rss0"]
        dev_state = r["device"] - r["parts"].get("device set-up", 0)
        print(f"{name + ' ' + json.dumps(kw):52s} {r['n']:9d} {r['host'] / 1e6:9.1f}M {grown / 1e6:9.1f}M "
              f"{r['host'] / max(grown, 1):6.2f} {dev_state / 1e6:8.2f}M {r['memory_bytes'] / 1e6:11.2f}M "
              f"{dev_state / max(r['memory_bytes'], 1):6.2f}")


if __name__ == "__main__":
    main()
