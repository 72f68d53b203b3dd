"""Wall time of `mrsfd rotor show` against the size of the shaft.

    python benchmarks/rotor_show.py               # 6, 20, 50 and 200 elements
    python benchmarks/rotor_show.py 6 20          # the sizes given

The rotor is examples/rotor.toml's (1 m of 50 mm shaft, two discs, two MR dampers) cut into
N equal elements, the discs, dampers and unbalances at the same places along it. `rotor show`
finds the critical speeds with the dampers free and locked, some 900 eigenproblems of the
whole unreduced model: the dense Schur form below 400 states, shift-invert Arnoldi from there
(docs/theory/multi-dof.md §10.1). Printed: N, the model's states, the wall time, and the
critical speeds, which must hardly move with N.
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "rotor.toml"


def rotor_toml(elements: int) -> str:
    """examples/rotor.toml with its 5 elements of 0.2 m replaced by `elements` equal ones."""
    text = EXAMPLE.read_text()
    head, rest = text.split("[[shaft.elements]]", 1)
    tail = rest[rest.index("[[discs]]") :]
    element = f"[[shaft.elements]]\nlength_m = {1.0 / elements!r}\nouter_diameter_m = 0.05\n\n"
    # Nodes 0, 2, 4, 5 of 5 elements sit at 0, 0.4, 0.8 and 1 m.
    at = {"0": 0, "2": round(0.4 * elements), "4": round(0.8 * elements), "5": elements}
    tail = re.sub(r"node = (\d+)\n", lambda m: f"node = {at[m.group(1)]}\n", tail)
    head = head.replace("outputs = [2, 5]", f"outputs = [{at['2']}, {at['5']}]")
    return head + element * elements + tail


def main(sizes: list[int]) -> None:
    print(f"{'elements':>8} {'states':>6} {'wall s':>7}  critical speeds free | locked, rad/s")
    with tempfile.TemporaryDirectory() as folder:
        for n in sizes:
            path = Path(folder) / f"rotor_{n}.toml"
            path.write_text(rotor_toml(n))
            start = time.perf_counter()
            out = subprocess.run(
                [sys.executable, "-m", "mrsfd", "rotor", "show", str(path), "--json"],
                check=True,
                capture_output=True,
                text=True,
            ).stdout
            wall = time.perf_counter() - start
            shown = json.loads(out)
            free = ", ".join(f"{w:.2f}" for w in shown["critical_speeds_free_rad_s"])
            locked = ", ".join(f"{w:.2f}" for w in shown["critical_speeds_locked_rad_s"])
            states = 8 * shown["nodes"]
            print(f"{n:>8} {states:>6} {wall:>7.1f}  {free} | {locked}")


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [6, 20, 50, 200])
