"""The examples of docs/guide/python.md work as written: its Python blocks
run in order as one script from a directory that has the repository's
scenes/, and the worked experiment prints the table the page shows."""

import contextlib
import io
import re

from conftest import ROOT


def test_the_guides_examples_run_and_print_what_it_shows(tmp_path, monkeypatch):
    text = (ROOT / "docs" / "guide" / "python.md").read_text()
    code = "\n".join(re.findall(r"```python\n(.*?)```", text, re.S))
    shown = re.search(r"```text\n(RMSE ~ .*?)```", text, re.S).group(1)
    (tmp_path / "scenes").symlink_to(ROOT / "scenes")
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, "docs/guide/python.md", "exec"), {"__name__": "guide"})
    printed = out.getvalue()
    assert shown in printed, printed
    assert (tmp_path / "cornell_py.exr").exists()
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return
    assert (tmp_path / "convergence.png").exists()
