"""Every study notebook runs in its ci profile through the runner; the batch survives a failure."""

import json
from dataclasses import dataclass

import nbformat
import pytest

from studylib import results, runner, studies
from studylib.params import StudyParams

STUDIES = list(studies.all_studies())


@pytest.mark.notebook
@pytest.mark.parametrize("name", STUDIES)
def test_notebook_ci_profile(name, tmp_path):
    outcomes = runner.run([name], "ci", tmp_path / "out", data_dir=tmp_path / "data",
                          log_output=False, progress_bar=False)
    (o,) = outcomes
    assert o.status == "ok", o.error
    folder = tmp_path / "out" / name
    doc = results.load(folder / "results.json")
    assert doc["study"] == name and doc["profile"] == "ci" and doc["params"]["profile"] == "ci"
    assert doc["claims"] and doc["metrics"]
    for f in doc["figures"] + doc["tables"]:
        assert (folder / f).stat().st_size > 0, f
    executed = nbformat.read(folder / f"{name}.ipynb", as_version=4)
    assert any(c.get("outputs") for c in executed.cells if c.cell_type == "code")
    assert (tmp_path / "out" / "README.md").read_text().count(f"## {name}") == 1


def test_committed_notebooks_have_no_outputs_and_a_kernelspec():
    for study in studies.all_studies().values():
        nb = json.loads(study.notebook.read_text())
        assert nb["metadata"]["kernelspec"]["language"] == "python"
        for cell in nb["cells"]:
            if cell["cell_type"] == "code":
                assert not cell["outputs"] and cell["execution_count"] is None, study.name


@dataclass(frozen=True)
class _ToyParams(StudyParams):
    fail: bool


def _toy_study(tmp_path, fail: bool):
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    params = nbformat.v4.new_code_cell(
        "profile = 'default'\nout_dir = ''\ndata_dir = ''\nseed = 0\nprogress = False\nfail = False")
    params.metadata["tags"] = ["parameters"]
    body = nbformat.v4.new_code_cell(
        "from studylib.results import Run\n"
        "run = Run('toy', dict(profile=profile, fail=fail), out_dir)\n"
        "if fail:\n    raise RuntimeError('boom in the toy study')\n"
        "run.claim('c', 'toy claim', 1, 1, True)\nrun.save()")
    nb.cells = [params, body]
    path = tmp_path / f"toy_{fail}.ipynb"
    nbformat.write(nb, path)
    return studies.Study(name=f"toy_{fail}", title="toy", citation="-", params=_ToyParams,
                         profiles={"ci": {"fail": fail}}, path=path)


@pytest.mark.notebook
def test_batch_continues_past_a_failure_and_names_the_cell(tmp_path, monkeypatch):
    toys = {s.name: s for s in (_toy_study(tmp_path, True), _toy_study(tmp_path, False))}
    monkeypatch.setattr(studies, "_registry", lambda: toys)
    outcomes = runner.run(None, "ci", tmp_path / "out", log_output=False, progress_bar=False)
    status = {o.study: o for o in outcomes}
    assert status["toy_True"].status == "failed" and status["toy_False"].status == "ok"
    err = status["toy_True"].error
    assert "`from studylib.results import Run`" in err and "RuntimeError: boom in the toy study" in err
    assert status["toy_False"].holding == 1 and status["toy_False"].scored == 1
    table = runner.summary(outcomes)
    assert "toy_True | failed" in table and "toy_False | ok" in table
