"""Seeded fuzz test of the CLI (hypothesis): mutated shipped study files, in process.

Bases: the quick-start study (serial, a 2-division lattice so that a study
that is still valid after its mutations runs in well under a second) and the
gait studies.  Mutations: a value replaced by a hostile one (NaN, inf, huge,
negative, empty, wrong type, wrong shape), a key misspelt, dropped or added,
a section duplicated, the text cut short, a stray byte, a broken reference
file.  Toy mutations run through ``study run``; gait mutations only through
``study check`` and, when that refuses them, ``study run`` too (so nothing is
ever solved by collocation or CMA-ES here).

Asserted for every example: exit code 0 or 2; never a traceback (an
exception other than ``SystemExit`` escaping the command); one error line on
exit 2; and no file left behind on exit 2.  Seeded (``derandomize``) and
bounded (``max_examples``), well under a minute on 2 shared cores.
"""

from __future__ import annotations

import re
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from paretogait import paths
from paretogait.cli import app

STUDIES = paths.project_root() / "studies"
QUICK = (STUDIES / "quickstart.toml").read_text(encoding="utf-8")
QUICK = QUICK.replace('kind = "process"\nworkers = 2', 'kind = "serial"').replace(
    "divisions = 6", "divisions = 2")
GAIT = {name: (STUDIES / f"{name}.toml").read_text(encoding="utf-8")
        for name in ("walking_collocation", "running_collocation", "lattice_collocation",
                     "walking_reflex", "running_reflex")}
#: A toy variant: fixed weights, fixed normalisation, no anchors.
TOY_FIXED = QUICK.replace('name = "lattice"\ndivisions = 2',
                          'name = "fixed"\nweights = [[0.2, 0.3, 0.5], [0.6, 0.2, 0.2]]') + (
    '\n[normalization]\nkind = "fixed"\nutopia = [0.0, 0.0, 0.0]\nnadir = [2.0, 2.0, 2.0]\n')
TOY = {"quickstart": QUICK, "toy_fixed": TOY_FIXED}
BASES = {**TOY, **GAIT}

#: Hostile TOML values.  No moderate positive number: a valid toy study must stay
#: fast (``delay = 1`` would sleep a second per solve).
VALUES = ["nan", "inf", "-inf", "1e308", "-1e308", "-1", "0", "9223372036854775807",
          "-9223372036854775808", "4611686018427387904", '""', '"x"', '"../../etc/passwd"',
          "[]", "[[]]", "[nan]", "[1e308, -1e308]", "[0.0, 0.0, 0.0, 0.0, 0.0]", "{}",
          "{ a = 1 }", "true", "false", "1979-05-27", '"' + "z" * 300 + '"', "-0.0",
          "[\"a\", \"a\"]", "0.5"]
KEYS = ["quantites", "divisons", "wokers", "nmae", "delay", "max_iter", "anchor", "dim",
        "address", "utopia", "penalty", "seed", "kind", "path", "label", "weights",
        "mesh_intervals", "generations", "checkpoint_dir", "base_dir", "source_text"]
SECTIONS = ["[study]", "[model]", "[solver]", "[search]", "[executor]", "[storage]",
            "[normalization]", "[reference]", "[[objectives]]", "[bogus]"]
REFERENCES = {
    "not_utf8": b"quantity,unit,percent_gait_cycle,mean,sd\ntoy_x0,1,0,\xff,0.1\n",
    "no_columns": b"a,b\n1,2\n",
    "nan": b"quantity,unit,percent_gait_cycle,mean,sd\ntoy_x0,1,0,nan,0.1\n",
    "empty": b"",
    "long_field": b"quantity,unit,percent_gait_cycle,mean,sd\ntoy_x0,1,0," + b"1" * 140_000
                  + b",0.1\n",
    "nul": b"quantity,unit,percent_gait_cycle,mean,sd\ntoy_x0,1,0\x00,1,0.1\n",
    "binary": bytes(range(256)),
}
_ASSIGN = re.compile(r"^(\s*)([A-Za-z_][A-Za-z0-9_]*)(\s*=\s*)(.*)$")

runner = CliRunner()


def _assignments(lines: list[str]) -> list[int]:
    return [i for i, line in enumerate(lines) if _ASSIGN.match(line)]


@st.composite
def mutation(draw: st.DrawFn) -> tuple:
    kind = draw(st.sampled_from(["value", "value", "value", "rename", "drop", "add", "dup",
                                 "cut", "byte", "reference"]))
    if kind == "value":
        return (kind, draw(st.integers(0, 60)), draw(st.sampled_from(VALUES)))
    if kind == "rename":
        return (kind, draw(st.integers(0, 60)), draw(st.integers(0, 30)))
    if kind == "drop":
        return (kind, draw(st.integers(0, 60)))
    if kind == "add":
        return (kind, draw(st.sampled_from(SECTIONS[:-1])), draw(st.sampled_from(KEYS)),
                draw(st.sampled_from(VALUES)))
    if kind == "dup":
        return (kind, draw(st.sampled_from(SECTIONS)))
    if kind == "cut":
        return (kind, draw(st.floats(0.0, 1.0)))
    if kind == "byte":
        return (kind, draw(st.floats(0.0, 1.0)), draw(st.sampled_from([b"\x00", b"\xff", b"\""])))
    return (kind, draw(st.sampled_from(sorted(REFERENCES))))


def apply(text: str, mutations: list[tuple], folder: Path) -> bytes:
    lines = text.splitlines()
    raw: bytes | None = None
    for m in mutations:
        kind = m[0]
        if kind in ("value", "rename", "drop"):
            idx = _assignments(lines)
            if not idx:
                continue
            i = idx[m[1] % len(idx)]
            indent, key, eq, value = _ASSIGN.match(lines[i]).groups()  # type: ignore[union-attr]
            if kind == "value":
                lines[i] = f"{indent}{key}{eq}{m[2]}"
            elif kind == "rename":
                k = m[2] % max(1, len(key))
                lines[i] = f"{indent}{key[:k] + key[k + 1:] or 'x'}{eq}{value}"
            else:
                del lines[i]
        elif kind == "add":
            section, key, value = m[1], m[2], m[3]
            try:
                at = lines.index(section)
                lines.insert(at + 1, f"{key} = {value}")
            except ValueError:
                lines += [section, f"{key} = {value}"]
        elif kind == "dup":
            lines += [m[1], "x = 1" if m[1] == "[bogus]" else ""]
        elif kind == "cut":
            joined = "\n".join(lines)
            lines = joined[: int(len(joined) * m[1])].splitlines()
        elif kind == "byte":
            joined = "\n".join(lines).encode()
            at = int(len(joined) * m[1])
            raw = joined[:at] + m[2] + joined[at:]
        else:
            ref = folder / f"ref_{m[1]}.csv"
            ref.write_bytes(REFERENCES[m[1]])
            lines = [f'path = "{ref}"' if line.startswith("path = ") and "references" in line
                     or line.startswith('path = "{shared_data}') else line for line in lines]
    return raw if raw is not None else ("\n".join(lines) + "\n").encode()


def _invoke(args: list[str]):
    result = runner.invoke(app, args)
    exc = result.exception
    assert exc is None or isinstance(exc, SystemExit), (
        f"traceback: {type(exc).__name__}: {exc}\n{result.output}")
    assert result.exit_code in (0, 2), (result.exit_code, result.output)
    assert "Traceback" not in result.output
    if result.exit_code == 2:
        err = result.stderr
        assert err.startswith("error: ") and err.strip().count("\n") == 0, err
    return result


@settings(max_examples=250, deadline=None, derandomize=True, database=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
@given(base=st.one_of(st.sampled_from(sorted(TOY)), st.sampled_from(sorted(BASES))),
       mutations=st.lists(mutation(), min_size=1, max_size=3))
def test_fuzzed_study_files(base: str, mutations: list[tuple]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        study = folder / "study.toml"
        study.write_bytes(apply(BASES[base], mutations, folder))
        inputs = set(folder.iterdir())
        out = folder / "out" / "s.h5"
        if base in TOY:
            result = _invoke(["study", "run", str(study), "--out", str(out), "--quiet"])
        else:  # never solve a gait study here: run only what check refuses
            result = _invoke(["study", "check", str(study), "--out", str(out)])
            if result.exit_code == 2:
                result = _invoke(["study", "run", str(study), "--out", str(out), "--quiet"])
                assert result.exit_code == 2, "check refused it, run did not"
        if result.exit_code == 2:
            assert set(folder.iterdir()) == inputs, "a refused study left a file behind"
        assert study.read_bytes() == apply(BASES[base], mutations, folder)  # input untouched
