import os
import subprocess
import sys

import pytest

# a process that trains one of the network's MLPs on 8,192 points for 25 steps and prints how many
# pages the last 20 steps faulted in
STEPS = """
import resource, sys
import torch
from phygrasp.allocator import retain_freed_memory
from phygrasp.network.model import mlp
if sys.argv[1] == "retain":
    assert retain_freed_memory()
torch.manual_seed(0)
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
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(20):
    step()
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def _faults(mode: str) -> int:
    out = subprocess.run([sys.executable, "-c", STEPS, mode], capture_output=True, text=True, check=True)
    return int(out.stdout.split()[-1])


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="mallopt is glibc's")
def test_retained_memory_lets_training_steps_reuse_their_pages():
    # each step's 8 MiB activations: under glibc's own thresholds the freed ones are handed back and
    # fault in again at the next step (~65,000 pages in 20 steps here); retained, they are reused
    default, retained = _faults("default"), _faults("retain")
    assert default > 20_000
    assert retained < default / 10


# a process that imports what the pretraining job imports, then makes and frees five 64 MiB
# buffers (pretraining's largest activations) and prints the pages they faulted in
LARGE_BUFFERS = """
import resource, sys
import phygrasp.features.vision, phygrasp.workflow
from phygrasp.allocator import huge_pages_for_large_tensors
if sys.argv[1] == "huge":
    assert huge_pages_for_large_tensors()
import torch
before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
for _ in range(5):
    torch.zeros(16, 1024, 32, 32)
print(resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before)
"""


def _transparent_huge_pages() -> str:
    try:
        text = open("/sys/kernel/mm/transparent_hugepage/enabled").read()
    except OSError:
        return "absent"
    return text.split("[")[1].split("]")[0]


@pytest.mark.skipif(_transparent_huge_pages() not in ("always", "madvise"), reason="the kernel offers no huge pages")
def test_huge_pages_cut_the_faults_of_large_buffers():
    env = {k: v for k, v in os.environ.items() if k != "THP_MEM_ALLOC_ENABLE"}

    def faults(mode):
        out = subprocess.run(
            [sys.executable, "-c", LARGE_BUFFERS, mode], capture_output=True, text=True, check=True, env=env
        )
        return int(out.stdout.split()[-1])

    # 5 x 16,384 pages of 4 KiB with torch's default (~82,000 here); with huge pages ~2,800 in all,
    # which also shows that importing the job's modules made no tensor before the call
    default, huge = faults("default"), faults("huge")
    assert default > 4 * 16_384
    assert huge < default / 10
