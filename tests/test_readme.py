"""The README's quick start: exactly two commands, the second is what CI runs."""

from __future__ import annotations

import re

from paretogait import paths


def _quick_start_commands() -> list[str]:
    text = (paths.project_root() / "README.md").read_text(encoding="utf-8")
    section = text.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    return [b.strip() for b in re.findall(r"```bash\n(.*?)```", section, flags=re.DOTALL)]


def test_quick_start_has_two_one_line_commands() -> None:
    cmds = _quick_start_commands()
    assert len(cmds) == 2
    assert all("\n" not in c for c in cmds)
    assert "studies/quickstart_gait.toml" in cmds[0] and "study report" in cmds[0]
    assert "pytest" in cmds[1]
    assert (paths.project_root() / "studies" / "quickstart_gait.toml").is_file()
    assert (paths.project_root() / "studies" / "quickstart.toml").is_file()  # the toy example


def test_ci_runs_the_readme_test_command() -> None:
    ci = (paths.project_root() / ".ci" / "run").read_text(encoding="utf-8")
    assert _quick_start_commands()[1] in ci.splitlines()
