"""Every study notebook runs in its ci profile through the runner; the batch survives a failure,
runs in parallel with the same bits as in sequence, and never leaves a study's folder half new."""

import ast
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

import nbformat
import pytest

from studylib import results, runner, studies
from studylib.params import StudyParams
from studylib.paths import notebooks_dir

STUDIES = list(studies.all_studies())


@pytest.mark.notebook
@pytest.mark.parametrize("name", STUDIES)
def test_notebook_ci_profile(name, tmp_path):
    outcomes = runner.run([name], "ci", tmp_path / "out", data_dir=tmp_path / "data", progress=False)
    (o,) = outcomes
    assert o.status == "ok", o.error
    folder = tmp_path / "out" / name
    assert (folder / "run.log").read_text().count("Ending Cell") > 1
    assert not (tmp_path / "out" / runner.STAGING).exists()
    doc = results.load(folder / "results.json")
    assert doc["study"] == name and doc["profile"] == "ci" and doc["params"]["profile"] == "ci"
    assert doc["params"]["out_dir"] == str(folder), "the final folder, not the staging one"
    assert doc["claims"] and doc["metrics"]
    declared = {c.id for c in studies.get(name).claims}
    assert {c["id"] for c in doc["claims"]} == declared, "every declared claim is scored, nothing else"
    for f in doc["figures"] + doc["tables"]:
        assert (folder / f).stat().st_size > 0, f
    executed = nbformat.read(folder / f"{name}.ipynb", as_version=4)
    assert any(c.get("outputs") for c in executed.cells if c.cell_type == "code")
    assert (tmp_path / "out" / "README.md").read_text().count(f"## {name}") == 1


# a switch by which a `default` profile trains less than `ci` and `paper` (issue 15), run at the ci
# sizes end to end: 02 without its LSTM once failed at its last cell where the unit tests passed.
# 01's fnn_studies / lnn_studies and 05's train_cells have unit tests of their parts instead
# (tests/test_lnn_flexure.py, tests/test_gan_ik_id.py), to keep make test short.
DEFAULT_CUTS = {"02_batoid_fin": {"train_lstm": False}}


@pytest.mark.notebook
@pytest.mark.parametrize("name", sorted(DEFAULT_CUTS))
def test_notebook_ci_profile_with_the_defaults_parts_left_out(name, tmp_path):
    (o,) = runner.run([name], "ci", tmp_path / "out", overrides=DEFAULT_CUTS[name], data_dir=tmp_path / "data",
                      progress=False)
    assert o.status == "ok", o.error
    doc = results.load(tmp_path / "out" / name / "results.json")
    assert {c["id"] for c in doc["claims"]} == {c.id for c in studies.get(name).claims}
    assert any(c["verdict"] == "untestable" and "not run in this profile" in c["note"] for c in doc["claims"])


def test_committed_notebooks_have_no_outputs_and_a_kernelspec():
    paths = sorted(notebooks_dir().glob("*.ipynb"))  # registered as a study or not
    assert {s.notebook for s in studies.all_studies().values()} <= set(paths)
    for path in paths:
        nb = json.loads(path.read_text())
        assert nb["metadata"]["kernelspec"]["language"] == "python", path.name
        for cell in nb["cells"]:
            if cell["cell_type"] == "code":
                assert not cell["outputs"] and cell["execution_count"] is None, path.name


def _code(path: Path) -> str:
    return "\n".join("".join(c["source"]) for c in json.loads(path.read_text())["cells"] if c["cell_type"] == "code")


@pytest.mark.parametrize("name", STUDIES)
def test_notebooks_use_the_shared_chores(name):
    """Issue 18: timing, save-and-show and the last cell go through ``Run`` (no hand copies)."""
    code = _code(studies.get(name).notebook)
    for chore, helper in (("perf_counter", "run.timed"), ("plt.show", "run.show"), ("run.figure(", "run.show"),
                          ("run.summary()", "run.finish's scorecard"), ("ax.imshow(plant.snapshot", "plots.plant_figure")):
        assert chore not in code, f"{name}: {chore} by hand; use {helper}"
    assert code.rstrip().splitlines()[-1].startswith("run.finish("), "the last cell returns the scorecard"


@pytest.mark.parametrize("name", STUDIES)
def test_plot_functions_are_named_after_the_files_they_write(name):
    """``run.show(x.plot_fig8(...), "fig8")``: a reader finds the function from the file's name."""
    shown = [node for node in ast.walk(ast.parse(_code(studies.get(name).notebook)))
             if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "show"
             and isinstance(node.func.value, ast.Name) and node.func.value.id == "run"]
    assert shown, f"{name} shows no figure through run.show"
    for call in shown:
        drawn, fname = call.args[0], call.args[1]
        assert isinstance(fname, ast.Constant), f"{name}: run.show's file name is a literal"
        if isinstance(drawn, ast.Call) and isinstance(drawn.func, ast.Attribute) and drawn.func.attr.startswith("plot_"):
            drawn_name = drawn.func.attr.removeprefix("plot_")  # plot_fig8_fig10 writes fig8 or fig10
            allowed = {drawn_name} | set(re.findall(r"fig_?s?\d+", drawn_name))
            assert fname.value in allowed, f"{name}: {drawn.func.attr} writes {fname.value}.png"


@dataclass(frozen=True)
class _ToyParams(StudyParams):
    fail: bool


def toy_study(folder: Path, name: str, cells: list[str], profiles: dict | None = None) -> studies.Study:
    """A study whose notebook (written in ``folder``) is a parameters cell, ``NAME = name``, then
    ``cells``."""
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.metadata["language_info"] = {"name": "python"}
    params = nbformat.v4.new_code_cell(
        "profile = 'default'\nout_dir = ''\ndata_dir = ''\nseed = 0\nprogress = False\nfail = False")
    params.metadata["tags"] = ["parameters"]
    nb.cells = [params, nbformat.v4.new_code_cell(f"NAME = {name!r}")]
    nb.cells += [nbformat.v4.new_code_cell(c) for c in cells]
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.ipynb"
    nbformat.write(nb, path)
    return studies.Study(name=name, title="toy", citation="-", params=_ToyParams,
                         profiles=profiles or {}, path=path)


def use_toys(monkeypatch, *toys: studies.Study) -> None:
    """Make ``toys`` the registered studies for this test."""
    registry = {s.name: s for s in toys}
    monkeypatch.setattr(studies, "_registry", lambda: registry)


def _toy_study(tmp_path, fail: bool):
    return toy_study(tmp_path, f"toy_{fail}", [
        "from studylib.results import Run\n"
        "run = Run('toy', dict(profile=profile, fail=fail), out_dir)\n"
        "if fail:\n    raise RuntimeError('boom in the toy study')\n"
        "from studylib import claims\nrun.claim(claims.Threshold('c', 'toy claim', paper_value=1.0, op='<', threshold=2.0).evaluate(1.0))\nrun.save()"], profiles={"ci": {"fail": fail}})


@pytest.mark.notebook
def test_batch_continues_past_a_failure_and_names_the_cell(tmp_path, monkeypatch):
    use_toys(monkeypatch, _toy_study(tmp_path, True), _toy_study(tmp_path, False))
    outcomes = runner.run(None, "ci", tmp_path / "out", jobs=2, progress=False)  # on a LocalCluster
    status = {o.study: o for o in outcomes}
    assert status["toy_True"].status == "failed" and status["toy_False"].status == "ok"
    err = status["toy_True"].error
    assert "`from studylib.results import Run`" in err and "RuntimeError: boom in the toy study" in err
    assert status["toy_False"].holding == 1 and status["toy_False"].scored == 1
    table = runner.summary(outcomes)
    assert "toy_True | failed" in table and "toy_False | ok" in table


# -- parallel runs: same bits; staged outputs ---------------------------------------------------

COMPUTE = (  # a little numerics, a figure and a table: what a study writes
    "import matplotlib\nmatplotlib.use('Agg')\nimport matplotlib.pyplot as plt\nimport numpy as np\n"
    "from studylib.results import Run\n"
    "run = Run(NAME, dict(profile=profile, out_dir=out_dir, seed=seed), out_dir)\n"
    "x = np.random.default_rng(seed + len(NAME)).normal(size=(300, 12))\n"
    "w = np.linalg.lstsq(x, x @ np.arange(12.0) + np.sin(3 * x[:, 0]), rcond=None)[0]\n"
    "run.metrics['w'] = w\n"
    "fig, ax = plt.subplots(); ax.plot(w, 'o-'); run.figure(fig, 'fig1')\n"
    "run.table('table1', ('i', 'w'), [(i, float(v)) for i, v in enumerate(w)])",
    "(run.out_dir / 'fresh.txt').write_text('written by this run')\n"
    "if fail:\n    raise RuntimeError('boom after writing fresh.txt')",
    "from studylib import claims\nrun.claim(claims.Threshold('c', 'toy claim', paper_value=1.0, op='<', threshold=2.0).evaluate(1.0))\nrun.save()",
)


def _files(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir()) if p.is_file()}


@pytest.mark.notebook
def test_parallel_batch_is_bit_identical_to_a_sequential_one(tmp_path, monkeypatch):
    use_toys(monkeypatch, toy_study(tmp_path, "toy_a", list(COMPUTE)), toy_study(tmp_path, "toy_bb", list(COMPUTE)))
    seq = runner.run(None, "ci", tmp_path / "seq", jobs=1, progress=False)
    par = runner.run(None, "ci", tmp_path / "par", jobs=2, progress=False)
    assert [(o.study, o.status) for o in seq] == [(o.study, o.status) for o in par] == [
        ("toy_a", "ok"), ("toy_bb", "ok")]
    for name in ("toy_a", "toy_bb"):
        a, b = _files(tmp_path / "seq" / name), _files(tmp_path / "par" / name)
        assert set(a) == set(b) == {f"{name}.ipynb", "run.log", "results.json", runner.INPUTS, "fresh.txt",
                                    "fig1.png", "fig1.pdf", "table1.csv", "table1.md"}
        for f in ("fig1.png", "fig1.pdf", "table1.csv", "table1.md", "fresh.txt"):
            assert a[f] == b[f], f"{name}/{f} differs between jobs=1 and jobs=2"
        docs = [results.load(tmp_path / run / name / "results.json") for run in ("seq", "par")]
        assert docs[0]["metrics"] == docs[1]["metrics"] and docs[0]["claims"] == docs[1]["claims"]
        assert docs[1]["params"]["out_dir"] == str(tmp_path / "par" / name), "the final folder, not the staging one"
    assert not (tmp_path / "par" / runner.STAGING).exists()


@pytest.mark.notebook
@pytest.mark.parametrize("jobs,error", [(1, "RuntimeError"), (2, "KeyboardInterrupt")])
def test_failed_run_keeps_the_previous_outputs(tmp_path, monkeypatch, jobs, error):
    cells = list(COMPUTE)
    cells[1] = cells[1].replace("RuntimeError('boom after writing fresh.txt')", error)
    use_toys(monkeypatch, toy_study(tmp_path, "toy", cells))
    out = tmp_path / "out"
    (first,) = runner.run(None, "ci", out, jobs=jobs, progress=False)
    assert first.status == "ok", first.error
    (out / "toy" / "fresh.txt").write_text("from the previous run")
    before = _files(out / "toy")

    (failed,) = runner.run(None, "ci", out, {"fail": True}, jobs=jobs, progress=False)
    assert failed.status == "failed" and error in failed.error
    after = _files(out / "toy")
    assert set(after) == set(before) | {"toy.failed.ipynb", "run.failed.log"}
    assert all(after[f] == before[f] for f in before), "previous outputs must stay as they were"
    assert failed.log == str(out / "toy" / "run.failed.log")
    assert "Executing Cell 4" in after["run.failed.log"].decode()
    executed = nbformat.read(out / "toy" / "toy.failed.ipynb", as_version=4)
    assert executed.metadata.papermill["exception"]
    assert not (out / runner.STAGING).exists()

    (again,) = runner.run(None, "ci", out, jobs=1, progress=False)  # an ok run replaces it all
    assert again.status == "ok"
    files = _files(out / "toy")
    assert "toy.failed.ipynb" not in files and "run.failed.log" not in files
    assert files["fresh.txt"] == b"written by this run"


@pytest.mark.notebook
def test_interrupted_run_keeps_the_previous_outputs(tmp_path, monkeypatch):
    """Ctrl-C in the runner's own process (jobs=1), after papermill has written some files."""
    import papermill

    use_toys(monkeypatch, toy_study(tmp_path, "toy", list(COMPUTE)))
    out = tmp_path / "out"
    assert runner.run(None, "ci", out, jobs=1, progress=False)[0].status == "ok"
    before = _files(out / "toy")

    def interrupted(input_path, output_path, parameters, **kwargs):
        (Path(parameters["out_dir"]) / "fig1.png").write_bytes(b"half a new figure")
        Path(output_path).write_text(Path(input_path).read_text())
        raise KeyboardInterrupt

    monkeypatch.setattr(papermill, "execute_notebook", interrupted)
    with pytest.raises(KeyboardInterrupt):  # forced: its inputs are those of the kept outputs
        runner.run(None, "ci", out, jobs=1, progress=False, force=True)
    after = _files(out / "toy")
    assert set(after) == set(before) | {"toy.failed.ipynb", "run.failed.log"}
    assert all(after[f] == before[f] for f in before)
    assert not (out / runner.STAGING).exists()


@pytest.mark.notebook
def test_interrupt_while_waiting_on_the_cluster_settles_unfinished_studies(tmp_path, monkeypatch):
    """Ctrl-C reaches the batch while a notebook runs on a local worker: the cluster stops, and the
    unfinished study keeps its previous outputs, with its partial run beside them."""
    fast = toy_study(tmp_path, "fast", list(COMPUTE))
    slow = toy_study(tmp_path, "slow", [COMPUTE[0], "import time\nif fail:\n    time.sleep(60)", COMPUTE[2]])
    use_toys(monkeypatch, fast, slow)
    out = tmp_path / "out"
    assert [o.status for o in runner.run(None, "ci", out, jobs=1, progress=False)] == ["ok", "ok"]
    before = _files(out / "slow")

    def ctrl_c(self, i, outcome):
        raise KeyboardInterrupt

    monkeypatch.setattr(runner._Lines, "done", ctrl_c)  # as soon as "fast" has finished
    with pytest.raises(KeyboardInterrupt):
        runner.run(None, "ci", out, {"fail": True}, jobs=2, progress=False)
    after = _files(out / "slow")
    assert set(after) == set(before) | {"slow.failed.ipynb", "run.failed.log"}
    assert all(after[f] == before[f] for f in before)
    assert not (out / runner.STAGING).exists()


def test_jupyter_path_is_set_once(monkeypatch):
    monkeypatch.setenv("JUPYTER_PATH", "/somewhere/else")
    for _ in range(3):
        runner._use_kernel_dir()
    assert os.environ["JUPYTER_PATH"].split(os.pathsep) == [runner._kernel_dir(), "/somewhere/else"]
