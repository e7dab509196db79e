"""Command-line test helpers: run ``paretogait`` in process, check a refusal.

What the project promises for bad input (README): one line ``error: ...`` on
standard error, exit code 2, no traceback.  :func:`assert_user_error` checks
exactly that, so every CLI test asserts the same rule.
"""

from __future__ import annotations

from typing import Any

from typer.testing import CliRunner

__all__ = ["assert_user_error", "invoke"]

_runner = CliRunner()


def invoke(*args: object) -> Any:
    """Run ``paretogait ARGS...`` in this process (Typer's ``CliRunner``); returns its result."""
    from paretogait.cli import app

    return _runner.invoke(app, [str(a) for a in args])


def assert_user_error(result: Any, *fragments: str) -> str:
    """Assert a one-line ``error: ...`` with exit code 2 containing every fragment; return it."""
    assert result.exit_code == 2, result.output
    err = result.stderr
    assert err.startswith("error: "), err
    assert err.strip().count("\n") == 0, f"not one line: {err!r}"
    assert "Traceback" not in result.output
    for frag in fragments:
        assert frag in err, (frag, err)
    return err
