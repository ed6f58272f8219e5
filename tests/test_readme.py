"""The README's Python example runs as written."""

import re
from pathlib import Path

from vertexflow.config import RunConfig

from conftest import quiet_run

README = Path(__file__).resolve().parents[1] / "README.md"


def test_readme_python_example_runs(tmp_path, monkeypatch):
    text = README.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has no Python example"
    monkeypatch.chdir(tmp_path)
    quiet_run(RunConfig(cells=100, steps=200, seed=1), tmp_path / "run.h5")  # the file it opens
    namespace = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)
    assert namespace["obs"]["step"] == 20_000
    assert namespace["F"].shape == (namespace["tissue"].n_verts, 2)
    assert len(blocks[0].strip().splitlines()) <= 20
