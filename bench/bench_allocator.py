"""What the allocator settings (phygrasp.allocator) save, side by side in fresh interpreters: page
faults and CPU seconds with and without each setting, on the work each was made for.

    .venv/bin/python bench/bench_allocator.py [--repeats 3]

- ``retain_freed_memory``: 20 training steps of one of the network's MLPs on 8,192 points (8 MiB
  activations, under glibc's largest mmap threshold), after 5 warm-up steps;
- ``huge_pages_for_large_tensors``: forty 64 MiB buffers (pretraining's largest activations) made
  and freed after importing what the pretraining job imports (so the count also shows that those
  imports made no tensor before the setting; with ``transparent_hugepage`` set to never, both
  counts are the same).

The counts depend on the kernel, its huge-page setting and the machine's memory state, which is
why they are measured here and not asserted in the tests (tests/test_allocator.py checks that the
settings are applied and change no bit). Prints one JSON line: the median minor faults and CPU-s
of each variant, their ratios and the kernel's transparent_hugepage mode.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

STEPS = """
import resource, sys, time
import torch
from phygrasp.allocator import retain_freed_memory
from phygrasp.network.model import mlp
if sys.argv[1] == "retain":
    assert retain_freed_memory()
torch.manual_seed(0)
torch.set_num_threads(1)
net = mlp([67, 256, 256, 1], False)
opt = torch.optim.Adam(net.parameters())
x = torch.randn(8192, 67)
def step():
    loss = net(x).square().mean()
    opt.zero_grad()
    loss.backward()
    opt.step()
for _ in range(5):
    step()
before, t0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt, time.process_time()
for _ in range(20):
    step()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before, time.process_time() - t0)
"""

LARGE_BUFFERS = """
import resource, sys, time
import phygrasp.features.vision, phygrasp.workflow
from phygrasp.allocator import huge_pages_for_large_tensors
if sys.argv[1] == "huge":
    assert huge_pages_for_large_tensors()
import torch
before, t0 = resource.getrusage(resource.RUSAGE_SELF).ru_minflt, time.process_time()
for _ in range(40):
    torch.zeros(16, 1024, 32, 32)
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before, time.process_time() - t0)
"""


def measure(code: str, mode: str, repeats: int) -> dict:
    """Median (faults, CPU-s) of ``repeats`` fresh interpreters running ``code`` in ``mode``."""
    env = {k: v for k, v in os.environ.items() if k != "THP_MEM_ALLOC_ENABLE"}
    runs = []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", code, mode], capture_output=True, text=True, check=True, env=env)
        faults, cpu = out.stdout.split()[-2:]
        runs.append((int(faults), float(cpu)))
    return {"faults": statistics.median(f for f, _ in runs), "cpu_s": statistics.median(c for _, c in runs)}


def transparent_huge_pages() -> str:
    path = Path("/sys/kernel/mm/transparent_hugepage/enabled")
    try:
        return path.read_text().split("[")[1].split("]")[0]
    except (OSError, IndexError):
        return "absent"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    steps = {mode: measure(STEPS, mode, args.repeats) for mode in ("default", "retain")}
    large = {mode: measure(LARGE_BUFFERS, mode, args.repeats) for mode in ("default", "huge")}
    result = {
        "steps": steps,
        "steps_fault_ratio": steps["default"]["faults"] / max(steps["retain"]["faults"], 1),
        "steps_cpu_ratio": steps["default"]["cpu_s"] / steps["retain"]["cpu_s"],
        "large": large,
        "large_fault_ratio": large["default"]["faults"] / max(large["huge"]["faults"], 1),
        "large_cpu_ratio": large["default"]["cpu_s"] / large["huge"]["cpu_s"],
        "transparent_hugepage": transparent_huge_pages(),
    }
    print(json.dumps(result))


if __name__ == "__main__":
    main()
