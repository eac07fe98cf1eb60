"""Hostile scenario files for the reliability tests (CLI and the planner node's ``scenario`` parameter).

Each case is a file written from test/data/walled.yaml (a valid scenario) with one thing broken, and
a word the one-line refusal must contain.
"""
from __future__ import annotations

import math
from pathlib import Path

WALLED = Path(__file__).resolve().parent / "data" / "walled.yaml"
SQUARE = "[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]"
GROUND = "[[-1.5, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]"


def _pentagram(r: float, cx: float = 0.0, cy: float = 0.0) -> str:
    pts = [(cx + r * math.cos(math.pi / 2 + k * 4 * math.pi / 5), cy + r * math.sin(math.pi / 2 + k * 4 * math.pi / 5))
           for k in range(5)]
    return "[" + ", ".join(f"[{x:.6f}, {y:.6f}]" for x, y in pts) + "]"


def bad_scenario_files(folder: Path) -> dict:
    """name -> (path, word of the expected reason). Writes the files into ``folder``."""
    base = WALLED.read_text()
    assert SQUARE in base and GROUND in base
    cases = {}

    def write(name: str, data, word: str) -> None:
        path = folder / f"{name}.yaml"
        if isinstance(data, bytes):
            path.write_bytes(data)
        else:
            path.write_text(data)
        cases[name] = (path, word)

    bomb = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    bomb += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]" for i in range(1, 10)]
    write("alias_bomb", base + "\n".join(bomb) + "\nextra: *a9\n", "aliases")
    write("deep_flow", base + "extra: " + "[" * 20_000 + "]" * 20_000 + "\n", "nested deeper")
    write("deep_block", base + "extra:\n" + "".join(" " * k + "- \n" for k in range(0, 200)), "nested deeper")
    write("huge_integer", base.replace("mass: 1.0", "mass: 1" + "0" * 5000), "integer")
    write("huge_integer_small", base.replace("mass: 1.0", "mass: 1" + "0" * 400), "integer")
    with open(folder / "big.yaml", "w") as f:  # 50 MB: valid YAML (comments) after a valid scenario
        f.write(base)
        line = "# " + "x" * 97 + "\n"
        f.write(line * (50 * 1024 * 1024 // len(line)))
    cases["big_50MB"] = (folder / "big.yaml", "larger than")
    write("latin1", base.replace("name: walled\n", "name: walled_\xe9\n").encode("latin-1"), "not UTF-8")
    write("utf16", base.encode("utf-16"), "UTF-16")
    write("star_object", base.replace(SQUARE, _pentagram(0.5)), "crosses itself")
    write("star_environment", base.replace(GROUND, _pentagram(1.0, 5.0, -1.0)), "crosses itself")
    write("duplicate_vertex_environment",
          base.replace(GROUND, "[[-1.5, -1.0], [8.0, -1.0], [8.0, -1.0], [8.0, 0.0], [-1.5, 0.0]]"), "repeats vertex")
    write("duplicate_vertex_object",
          base.replace(SQUARE, "[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [0.5, 0.5], [-0.5, 0.5]]"),
          "repeats vertex")
    return cases
