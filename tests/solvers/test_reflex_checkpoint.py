"""Reflex CMA-ES checkpoints hold plain arrays and JSON: never a pickle, checked before use."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from paretogait_plugins.models.gait2d import Gait2D
from paretogait_plugins.objectives.metabolic_rate import MetabolicRate
from paretogait_plugins.objectives.torque_effort import TorqueEffort
from paretogait_plugins.scalarizations.weighted_sum import WeightedSum
from paretogait_plugins.solvers.reflex.fitness import FitnessSettings
from paretogait_plugins.solvers.reflex.optimize import optimize

from paretogait.errors import InputError
from paretogait.interfaces import Normalization, Problem

W = np.array([0.5, 0.5])
ROOT = Path(__file__).resolve().parents[2]


def _problem() -> Problem:
    model = Gait2D(body_mass=62.0, height=1.70)
    return Problem(model=model, objectives=[MetabolicRate(), TorqueEffort()],
                   scalarization=WeightedSum(),
                   normalization=Normalization(np.zeros(2), np.array([2e5, 50.0])),
                   token="reflex-ck-test")


@pytest.fixture(scope="module")
def problem() -> Problem:
    return _problem()


def _run(problem: Problem, **kw: object):
    s = FitnessSettings(speed=1.3, duration=0.2)
    args: dict = {"popsize": 4, "max_generations": 1, "seed": 3, "workers": 1}
    args.update(kw)
    return optimize(problem, W, s, **args)


class _Payload:
    """Unpickling this object creates a file: proof that a pickle was loaded."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return (Path.touch, (self.marker,))


def test_a_crafted_pickle_checkpoint_is_never_loaded(problem: Problem, tmp_path: Path) -> None:
    marker = tmp_path / "code-ran"
    ck = tmp_path / "reflex-x-seed3.pkl"
    ck.write_bytes(pickle.dumps({"fingerprint": "x", "es": _Payload(marker)}))
    with pytest.raises(InputError, match="cannot be read"):
        _run(problem, checkpoint=ck)
    assert not marker.exists()
    assert ck.read_bytes().startswith(b"\x80")  # left as it was


def test_checkpoint_is_npz_without_objects_and_resumes_exactly(problem: Problem,
                                                                tmp_path: Path) -> None:
    ck = tmp_path / "run.ck"
    full = _run(problem, max_generations=2)
    first = _run(problem, max_generations=1, checkpoint=ck)
    assert first.generations == 1
    with np.load(ck, allow_pickle=False) as data:  # plain arrays only
        assert set(data.files) == {"meta", "best_x", "asked", "told"}
        meta = json.loads(str(data["meta"][()]))
        assert data["asked"].shape[:2] == (1, 4) and data["told"].shape == (1, 4)
    assert meta["generation"] == 1 and meta["format"] == "paretogait-reflex-cmaes"
    # resumed in a fresh interpreter: the replay does not depend on this process's RNG state
    code = (
        "import sys, json, numpy as np\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "from test_reflex_checkpoint import _problem, _run\n"
        "p = _problem()\n"
        f"r = _run(p, max_generations=2, checkpoint={str(ck)!r})\n"
        "print(json.dumps({'x': r.x.tolist(), 'g': r.generations, 'e': r.evaluations}))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT,
                         timeout=300, check=False)
    assert out.returncode == 0, out.stderr
    resumed = json.loads(out.stdout.strip().splitlines()[-1])
    assert resumed["g"] == 2 and resumed["e"] == full.evaluations
    np.testing.assert_array_equal(np.array(resumed["x"]), full.x)


@pytest.mark.parametrize("tamper", ["shape", "nan", "fingerprint", "stop_replay"])
def test_a_tampered_checkpoint_is_refused(problem: Problem, tmp_path: Path, tamper: str) -> None:
    ck = tmp_path / "run.ck"
    _run(problem, max_generations=1, checkpoint=ck)
    with np.load(ck, allow_pickle=False) as data:
        arrays = {k: np.asarray(data[k]) for k in data.files}
    meta = json.loads(str(arrays["meta"][()]))
    if tamper == "shape":
        arrays["asked"] = arrays["asked"][:, :3]
    elif tamper == "nan":
        arrays["best_x"] = np.full_like(arrays["best_x"], np.nan)
    elif tamper == "fingerprint":
        meta["fingerprint"] = "0" * 16
    else:
        arrays["asked"] = arrays["asked"] * 0.5  # candidates CMA-ES never asked for
    arrays["meta"] = np.array(json.dumps(meta))
    with ck.open("wb") as fh:
        np.savez(fh, **arrays)
    before = ck.read_bytes()
    match = {"shape": "do not fit", "nan": "non-finite", "fingerprint": "different optimisation",
             "stop_replay": "does not replay"}[tamper]
    with pytest.raises(InputError, match=match):
        _run(problem, max_generations=2, checkpoint=ck)
    assert ck.read_bytes() == before  # never overwritten


def test_no_pickle_load_of_a_user_named_path() -> None:
    """grep: no pickle.load / np.load(allow_pickle=True) / torch-style loaders in the package."""
    offenders = []
    for base in (ROOT / "paretogait", ROOT / "plugins"):
        for path in base.rglob("*.py"):
            text = path.read_text(encoding="utf-8")
            for bad in ("pickle.load(", "allow_pickle=True", "cloudpickle.load",
                        "joblib.load", "shelve.open", "dill.load"):
                if bad in text:
                    offenders.append(f"{path.relative_to(ROOT)}: {bad}")
    assert not offenders, offenders
