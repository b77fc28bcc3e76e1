"""The Python examples of the READMEs run as written (in a scratch folder), so they cannot
go stale: the package README's, the main README's "From Python" and its MDF example."""

import os
import re

import pytest

from conftest import ROOT


def blocks(path, start=None, end=None):
    text = (ROOT / path).read_text()
    if start is not None:
        text = text[text.index(start):]
        text = text[:text.index(end)] if end else text
    return re.findall(r"^```python\n(.*?)^```$", text, flags=re.S | re.M)


def run_block(code, cwd):
    old = os.getcwd()
    os.chdir(cwd)
    try:
        exec(compile(code, "<README example>", "exec"), {"__name__": "__readme__"})
    finally:
        os.chdir(old)


def test_the_package_readme_example_runs(tmp_path):
    (code,) = blocks("crates/emsopt-py/README.md")
    run_block(code, tmp_path)


def test_the_main_readme_python_examples_run(tmp_path):
    (code,) = blocks("README.md", "## From Python", "## The controller on its own")
    run_block(code, tmp_path)
    assert (tmp_path / "out" / "summary.json").is_file()


def test_the_main_readme_mdf_example_runs(tmp_path):
    pytest.importorskip("asammdf")
    from test_cycle import write_mdf

    write_mdf(tmp_path / "drive.mf4")
    (code,) = blocks("README.md", "**An MDF measurement file**", "## The scenario file")
    run_block(code, tmp_path)
    assert (tmp_path / "drive.csv").read_text().startswith("time_s,speed_mps,gear,grade_pct\n")
