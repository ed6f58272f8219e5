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


def test_readme_observables_table_is_the_generated_one():
    from vertexflow.analysis.observables import markdown_table

    text = README.read_text()
    start = text.index("<!-- observables table")
    start = text.index("\n", start) + 1
    end = text.index("<!-- end of observables table -->")
    assert text[start:end].strip() == markdown_table()


def test_readme_development_section_shows_every_room():
    package = README.parent / "src" / "vertexflow"
    rooms = [p.name for p in package.iterdir()
             if (p.is_dir() and (p / "__init__.py").exists())
             or (p.suffix == ".py" and not p.name.startswith("_"))]
    section = README.read_text().split("## Development", 1)[1]
    for room in rooms:
        name = room if room.endswith(".py") else room + "/"
        assert name in section, f"the Development section does not show {name}"
