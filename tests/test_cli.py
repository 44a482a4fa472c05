"""`studylib run` on the command line: how -p is read, what is refused (exit 2, nothing written),
and where relative or brace-holding folders end up."""

import json
import os
import socket

import pytest

from studylib import cli, parallel, results, runner
from test_notebooks import toy_study, use_toys


@pytest.fixture
def captured(monkeypatch):
    """runner.run replaced by a recorder: what the command line hands to the runner."""
    calls = []

    def fake_run(names, profile, out, overrides, data_dir, **kwargs):
        calls.append(dict(names=names, profile=profile, out=out, overrides=overrides, data_dir=data_dir, **kwargs))
        return []

    monkeypatch.setattr(runner, "run", fake_run)
    return calls


def test_param_forms(captured):
    assert cli.main(["run", "04_haptic_wrist", "-p", "lr=-1e-3", "-p", "seed", "-3", "--param=epochs=7",
                     "-p", "split=(0.5, 0.25, 0.25)", "-p", "hidden", "8", "-p", "name=a=b"]) == 0
    (call,) = captured
    assert call["overrides"] == {"lr": -1e-3, "seed": -3, "epochs": 7, "split": (0.5, 0.25, 0.25),
                                 "hidden": 8, "name": "a=b"}
    assert call["names"] == ["04_haptic_wrist"]


def test_jobs_and_scheduler_are_passed(captured):
    assert cli.main(["run"]) == 0  # jobs None: parallel.executor takes the cores (or the cluster's threads)
    assert cli.main(["run", "--jobs", "1", "--scheduler", "tcp://10.0.0.1:8786", "-q"]) == 0
    assert captured[0]["jobs"] is None and captured[0]["scheduler"] is None and captured[0]["progress"]
    assert captured[1]["jobs"] == 1 and captured[1]["scheduler"] == "tcp://10.0.0.1:8786"
    assert not captured[1]["progress"]


def test_default_jobs_are_the_cores(monkeypatch):
    monkeypatch.delenv(parallel.ENV_JOBS, raising=False)
    assert parallel.default_jobs() == os.cpu_count()


@pytest.mark.parametrize("argv", [["-p", "3x", "4"], ["-p", "=3"], ["-p", "seed"], ["--jobs", "0"],
                                  ["--jobs", "two"], ["--profile", "quick"]])
def test_malformed_options_exit_2(argv, captured, capsys):
    with pytest.raises(SystemExit) as exc:
        cli.main(["run", *argv])
    assert exc.value.code == 2 and not captured
    assert "error:" in capsys.readouterr().err


@pytest.mark.parametrize("name,flag", [("profile", "--profile"), ("out_dir", "--out"), ("data_dir", "--data-dir")])
@pytest.mark.parametrize("form", ["pair", "equals"])
def test_profile_and_folders_are_not_p_parameters(name, flag, form, tmp_path, capsys):
    value = "paper" if name == "profile" else str(tmp_path / "elsewhere")
    p = ["-p", name, value] if form == "pair" else ["-p", f"{name}={value}"]
    code = cli.main(["run", "04_haptic_wrist", "--profile", "ci", "--out", str(tmp_path / "out"), *p])
    err = capsys.readouterr().err
    assert code == 2
    assert repr(name) in err and flag in err
    assert not any(tmp_path.iterdir()), "nothing may be written"


def test_bad_values_and_studies_exit_2_with_nothing_written(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["run", "nope", "--out", str(out)]) == 2
    assert "unknown study 'nope'" in capsys.readouterr().err
    assert cli.main(["run", "04_haptic_wrist", "--profile", "ci", "--out", str(out), "-p", "seed", "zero"]) == 2
    assert "'seed'" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())
    (tmp_path / "a_file").write_text("")
    for flag in ("--out", "--data-dir"):
        assert cli.main(["run", "04_haptic_wrist", "--profile", "ci", flag, str(tmp_path / "a_file")]) == 2
        assert f"{flag} " in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["a_file"]


def test_unreachable_scheduler_exits_2_with_nothing_written(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(parallel, "CONNECT_TIMEOUT_S", 1)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    code = cli.main(["run", "04_haptic_wrist", "--profile", "ci", "--out", str(tmp_path / "out"),
                     "--scheduler", f"tcp://127.0.0.1:{port}"])
    assert code == 2
    assert f"no Dask scheduler at 'tcp://127.0.0.1:{port}'" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


TOUCH = ("from pathlib import Path\nfrom studylib.results import Run\n"
         "run = Run(NAME, dict(profile=profile, out_dir=out_dir, data_dir=data_dir), out_dir)\n"
         "Path(data_dir).mkdir(parents=True, exist_ok=True)\n(Path(data_dir) / 'touched').write_text(out_dir)\n"
         "from studylib import claims\n"
         "run.claim(claims.Threshold('c', 'toy claim', paper_value=1.0, op='<', threshold=2.0).evaluate(1.0))\n"
         "run.save()")


@pytest.mark.notebook
def test_relative_folders_are_the_callers(tmp_path, monkeypatch):
    use_toys(monkeypatch, toy_study(tmp_path / "notebooks", "toy", [TOUCH]))
    caller = tmp_path / "caller"
    caller.mkdir()
    monkeypatch.chdir(caller)
    assert cli.main(["run", "--profile", "ci", "--out", "rel/out", "--data-dir", "rel/data", "--jobs", "1", "-q"]) == 0
    doc = results.load(caller / "rel" / "out" / "toy" / "results.json")
    assert doc["params"]["out_dir"] == str(caller / "rel" / "out" / "toy")
    assert doc["params"]["data_dir"] == str(caller / "rel" / "data")
    assert (caller / "rel" / "data" / "touched").exists()
    assert sorted(p.name for p in (tmp_path / "notebooks").iterdir()) == ["toy.ipynb"], "nothing beside the notebook"


@pytest.mark.notebook
def test_out_with_braces(tmp_path, monkeypatch):
    use_toys(monkeypatch, toy_study(tmp_path / "nb{seed}", "toy", [TOUCH]))  # the notebook's path too
    out = tmp_path / "out {seed} {missing} }{"
    assert cli.main(["run", "--profile", "ci", "--out", str(out), "--data-dir", str(tmp_path / "d{x}"),
                     "--jobs", "1", "-q"]) == 0
    assert json.loads((out / "toy" / "results.json").read_text())["params"]["out_dir"] == str(out / "toy")
    assert (out / "toy" / "toy.ipynb").exists() and (out / "toy" / "run.log").exists()
    assert (tmp_path / "d{x}" / "touched").read_text().startswith(str(out / runner.STAGING))
