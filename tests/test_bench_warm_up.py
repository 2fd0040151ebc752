"""``tools/bench_sim.py`` warms each process up before it times the loop. A compiled kernel
that the warm-up misses is loaded from numba's cache inside the timing (about 4 ms each),
and the benchmark charges that to the loop (docs/model.md, "Loop overhead, eleventh pass").
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: In a fresh interpreter (a kernel that earlier tests compiled would hide a gap): the
#: warm-up, then the timed cases whose first runs loaded kernels before; prints each
#: kernel that gained a signature in the cases.
PROBE = """
import json, sys
import numba
sys.path.insert(0, "tools")
from bench_sim import _case, warm_up
from ehgrn.sim.simulation import Simulation

def signatures():
    found = {}
    for name, module in list(sys.modules.items()):
        if name.startswith("ehgrn"):
            for value in vars(module).values():
                if isinstance(value, numba.core.registry.CPUDispatcher):
                    found[value.__module__ + "." + value.__name__] = len(value.signatures)
    return found

warm_up()
before = signatures()
for kind, robots, seconds in (("swarms", 100, 20.0), ("fig4", 20, 60.0)):
    Simulation(_case(kind, robots, seconds)).run()
after = signatures()
print(json.dumps(sorted(name for name in after if after[name] > before.get(name, 0))))
"""


@pytest.mark.slow
def test_after_the_warm_up_the_timed_cases_load_no_kernel():
    probe = subprocess.run(
        [sys.executable, "-c", PROBE], cwd=ROOT, capture_output=True, text=True, check=True
    )
    loaded = json.loads(probe.stdout.strip().splitlines()[-1])
    assert loaded == [], f"kernels first loaded inside the timing: {loaded}"
