"""The allocator settings (phygrasp.allocator) are applied where the jobs ask for them and change no
bit of what is computed. How much they save (page faults, CPU) depends on the kernel, its huge-page
setting and the machine's memory state, so bench/bench_allocator.py measures that, side by side."""

import os
import platform
import subprocess
import sys

import pytest

# a process that trains one of the network's MLPs for 25 steps with the named setting (or none)
# and prints a digest of its final weights
STEPS = """
import hashlib, sys
from phygrasp.allocator import huge_pages_for_large_tensors, retain_freed_memory
if sys.argv[1] == "retain":
    assert retain_freed_memory()
if sys.argv[1] == "huge":
    assert huge_pages_for_large_tensors()
import torch
from phygrasp.network.model import mlp
torch.manual_seed(0)
torch.set_num_threads(1)
net = mlp([67, 256, 256, 1], False)
opt = torch.optim.Adam(net.parameters())
x = torch.randn(8192, 67)
for _ in range(25):
    loss = net(x).square().mean()
    opt.zero_grad()
    loss.backward()
    opt.step()
print(hashlib.sha256(b"".join(p.detach().numpy().tobytes() for p in net.parameters())).hexdigest())
"""


def python(code: str, *args: str, env_drop: tuple[str, ...] = ("THP_MEM_ALLOC_ENABLE",)) -> str:
    env = {k: v for k, v in os.environ.items() if k not in env_drop}
    out = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, check=True, env=env)
    return out.stdout.strip()


def test_the_settings_change_no_bit_of_a_training_step():
    digests = {mode: python(STEPS, mode) for mode in ("default", "retain", "huge")}
    assert len(set(digests.values())) == 1, digests


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="mallopt is glibc's")
def test_glibc_takes_both_heap_settings():
    assert python("from phygrasp.allocator import retain_freed_memory as r; print(r())") == "True"


def test_huge_pages_are_asked_for_unless_the_user_chose_otherwise(monkeypatch):
    from phygrasp.allocator import huge_pages_for_large_tensors

    monkeypatch.delenv("THP_MEM_ALLOC_ENABLE", raising=False)
    assert huge_pages_for_large_tensors() and os.environ["THP_MEM_ALLOC_ENABLE"] == "1"
    monkeypatch.setenv("THP_MEM_ALLOC_ENABLE", "0")
    assert not huge_pages_for_large_tensors() and os.environ["THP_MEM_ALLOC_ENABLE"] == "0"


# the pretraining job's call in a fresh process whose environment does not set the variable
PRETRAIN = """
import os, sys, tempfile
from phygrasp.features.toyshapes import make_objects
from phygrasp.features.vision import pretrain_vision
clouds, labels = make_objects(2, seed=0, n_points=256)
before = os.environ.get("THP_MEM_ALLOC_ENABLE")
pretrain_vision(clouds, labels.assign(split="train"), {"epochs": 0, "threads": 1}, 0, tempfile.mkdtemp())
print(before, os.environ.get("THP_MEM_ALLOC_ENABLE"))
"""


def test_pretraining_asks_for_huge_pages_in_its_own_process():
    assert python(PRETRAIN) == "None 1"
