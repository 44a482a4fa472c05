"""Parameter validation: bad names or types stop a run before anything executes."""

import pytest

from studylib import studies
from studylib.cli import main
from studylib.params import ParameterError, parse_cli_value, parse_parameters_cell


@pytest.fixture(params=list(studies.all_studies()))
def study(request):
    return studies.get(request.param)


def test_parameters_cell_matches_declared_fields(study):
    defaults = study.defaults()
    assert list(defaults) == study.params.names(), "parameters cell and Params fields must agree, in order"
    assert defaults["profile"] == "default"
    study.params.from_values(defaults)  # the default profile itself is valid


@pytest.mark.parametrize("profile", studies.PROFILES)
def test_every_profile_resolves(study, profile):
    P = studies.resolve(study, profile)
    assert P.profile == profile
    changed = {k for k in study.profiles.get(profile, {})}
    assert changed <= set(study.params.names())


def test_unknown_parameter_named_with_accepted_ones(study):
    with pytest.raises(ParameterError) as err:
        studies.resolve(study, "ci", {"n_epochz": 3})
    msg = str(err.value)
    assert "n_epochz" in msg and "accepted:" in msg and "seed" in msg


def test_wrong_type_named(study):
    with pytest.raises(ParameterError, match="'seed' must be an int"):
        studies.resolve(study, "ci", {"seed": "zero"})
    with pytest.raises(ParameterError, match="'progress' must be True or False"):
        studies.resolve(study, "ci", {"progress": 1})


def test_int_accepted_for_float_but_not_bool_for_int():
    from studylib.studies.haptic_wrist import STUDY

    P = studies.resolve(STUDY, "ci", {"lr": 1})
    assert isinstance(P.lr, float) and P.lr == 1.0
    with pytest.raises(ParameterError, match="'epochs' must be an int"):
        studies.resolve(STUDY, "ci", {"epochs": True})
    with pytest.raises(ParameterError, match="'split'"):
        studies.resolve(STUDY, "ci", {"split": (0.5, 0.5)})


def test_unknown_profile_and_study():
    with pytest.raises(ParameterError, match="unknown profile"):
        studies.resolve(studies.get("04_haptic_wrist"), "quick")
    with pytest.raises(ParameterError, match="unknown study 'nope'; available: 04_haptic_wrist"):
        studies.get("nope")


def test_cli_rejects_before_running(tmp_path, capsys):
    code = main(["run", "04_haptic_wrist", "--profile", "ci", "--out", str(tmp_path), "-p", "epocs", "3"])
    assert code == 2
    assert "unknown parameter 'epocs'" in capsys.readouterr().err
    assert not any(tmp_path.iterdir()), "nothing may run or be written"


def test_cli_value_parsing():
    assert parse_cli_value("3") == 3 and parse_cli_value("0.5") == 0.5
    assert parse_cli_value("(0.7, 0.15, 0.15)") == (0.7, 0.15, 0.15)
    assert parse_cli_value("true") is True and parse_cli_value("hello") == "hello"


def test_parameters_cell_parser():
    assert parse_parameters_cell("a = 1  # note\nb = 'x'\n") == {"a": 1, "b": "x"}
    with pytest.raises(ParameterError):
        parse_parameters_cell("import os\n")


def test_list_command(capsys):
    assert main(["list"]) == 0
    out = capsys.readouterr().out
    assert "04_haptic_wrist" in out and "n_targets (int)" in out and "ci, default, paper" in out
