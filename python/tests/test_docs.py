"""Every Python example of the README's *Python* section runs as written."""

from __future__ import annotations

import re

from conftest import REPO


def python_examples() -> list[str]:
    text = (REPO / "README.md").read_text()
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, re.S)


def test_readme_python_examples_run(capsys):
    examples = python_examples()
    assert examples, "the README's Python section has no example"
    for code in examples:
        exec(compile(code, "README.md", "exec"), {"__name__": "readme"})
    out = capsys.readouterr().out
    assert "rgb" in out
