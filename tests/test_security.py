"""No pickle, eval or unsafe YAML anywhere in dpexp (README, Security and trust)."""

import re
from pathlib import Path

SOURCES = sorted((Path(__file__).resolve().parents[1] / "dpexp").rglob("*.py"))
FORBIDDEN = {
    "pickle": re.compile(r"\b(c?pickle|dill|cloudpickle|marshal)\b"),
    "eval/exec": re.compile(r"(?<![\w.])(eval|exec)\s*\("),
    "unsafe YAML": re.compile(r"yaml\.(unsafe_load|full_load|load)\s*\((?![^)]*Safe)"),
    "numpy pickles": re.compile(r"allow_pickle\s*=\s*True"),
}


def test_the_sources_are_found():
    assert len(SOURCES) > 20


def test_no_source_loads_pickles_evaluates_input_or_loads_unsafe_yaml():
    hits = [f"{p.name}:{i}: {name}" for p in SOURCES
            for i, line in enumerate(p.read_text().splitlines(), 1)
            for name, pattern in FORBIDDEN.items() if pattern.search(line.split("#")[0])]
    assert hits == []


def test_the_patterns_catch_what_they_are_for():
    bad = ["import pickle", "eval(text)", "yaml.load(f)", "np.load(p, allow_pickle=True)"]
    assert all(any(p.search(line) for p in FORBIDDEN.values()) for line in bad)
    fine = ["yaml.load(f, Loader=yaml.SafeLoader)", "self.evaluate(x)", "model.eval_step(x)"]
    assert not any(p.search(line) for line in fine for p in FORBIDDEN.values())
