"""Parameter validation: bad names, types or values stop a run before anything executes."""

import dataclasses
import typing

import pytest

from studylib import params, studies
from studylib.cli import main
from studylib.params import Bounds, ParameterError, StudyParams, bounded, parse_cli_value, parse_parameters_cell


@pytest.fixture(params=list(studies.all_studies()))
def study(request):
    return studies.get(request.param)


def test_parameters_cell_matches_declared_fields(study):
    defaults = study.defaults()
    assert list(defaults) == study.params.names(), "parameters cell and Params fields must agree, in order"
    assert defaults["profile"] == "default"


@pytest.mark.parametrize("profile", studies.PROFILES)
def test_every_profile_resolves(study, profile):
    P = studies.resolve(study, profile)
    assert P.profile == profile
    for name, value in study.profiles.get(profile, {}).items():
        assert P.as_dict()[name] == (list(value) if isinstance(value, tuple) else value)


def test_one_list_of_profiles():
    assert studies.PROFILES is params.PROFILES == ("ci", "default", "paper")
    P = studies.resolve(studies.get("04_haptic_wrist"), "ci")
    with pytest.raises(ParameterError, match="'profile' must be one of ci, default, paper, got 'custom'"):
        P.replace(profile="custom")


def _numeric(tp) -> bool:
    if typing.get_origin(tp) is tuple:
        tp = typing.get_args(tp)[0]
    return tp in (int, float)


def test_every_numeric_parameter_declares_its_bounds(study):
    hints = typing.get_type_hints(study.params)
    unbounded = [f.name for f in dataclasses.fields(study.params)
                 if _numeric(hints[f.name]) and "bounds" not in f.metadata]
    assert not unbounded, f"declare bounds with params.bounded(...) for {unbounded}"


@pytest.mark.parametrize("name", ["profile", "out_dir", "data_dir"])
def test_profile_and_folders_are_not_overrides(study, name):
    with pytest.raises(ParameterError, match=f"parameter '{name}' cannot be set in overrides: use --"):
        studies.resolve(study, "ci", {name: "paper" if name == "profile" else "/tmp/elsewhere"})


def test_folders_come_through_their_own_arguments(study, tmp_path):
    P = studies.resolve(study, "ci", out_dir=tmp_path / "out", data_dir=tmp_path / "data")
    assert (P.out_dir, P.data_dir, P.profile) == (str(tmp_path / "out"), str(tmp_path / "data"), "ci")
    assert studies.resolve(study, "ci").out_dir == study.defaults()["out_dir"]


def test_non_finite_floats_rejected_for_every_float_field(study):
    hints = typing.get_type_hints(study.params)
    base = studies.resolve(study, "ci")
    floats = [n for n in study.params.names()
              if hints[n] is float or typing.get_args(hints[n])[:1] == (float,)]
    assert floats or study.name != "04_haptic_wrist"
    for name in floats:
        for bad in (float("inf"), float("-inf"), float("nan")):
            value = bad if hints[name] is float else tuple(getattr(base, name)[:-1]) + (bad,)
            with pytest.raises(ParameterError, match=f"parameter '{name}(\\[\\d+\\])?' must be a finite float"):
                studies.resolve(study, "ci", {name: value})


@pytest.mark.parametrize("seed, ok", [(0, True), (2**32 - 1, True), (-1, False), (2**32, False)])
def test_seed_range(study, seed, ok):
    # a study that trains seeds seed .. seed + seeds - 1 (05; 02's n_seeds, sweep_seeds) needs them all
    # in range: one seed here
    counts = {n: int(study.params.bounds()[n].lo) for n in ("seeds", "n_seeds", "sweep_seeds")
              if n in study.params.names()}
    k = max(counts.values(), default=1)  # the fewest seeds the study trains: seed + k - 1 is the top one
    if seed == 2**32 - 1 and k > 1:
        with pytest.raises(ParameterError, match="must stay below 2\\*\\*32"):
            studies.resolve(study, "ci", {"seed": seed, **counts})
        seed -= k - 1  # the largest seed it accepts
    over = {"seed": seed, **counts}
    if ok:
        assert studies.resolve(study, "ci", over).seed == seed
    else:
        with pytest.raises(ParameterError, match=r"'seed' must be in \[0, 4294967295\]"):
            studies.resolve(study, "ci", over)


def test_int_beyond_its_bound_names_parameter_and_bound():
    from studylib.studies.haptic_wrist import STUDY

    for name, value in (("epochs", 10**9), ("hidden", 10**8), ("batch_size", 10**12)):
        bound = STUDY.params.bounds()[name]
        with pytest.raises(ParameterError) as err:
            studies.resolve(STUDY, "ci", {name: value})
        assert f"'{name}'" in str(err.value) and f"{bound.hi}" in str(err.value) and str(value) in str(err.value)
    # 1e9 is a float literal: a type error naming the parameter
    with pytest.raises(ParameterError, match="'epochs' must be an int, got 1000000000.0"):
        studies.resolve(STUDY, "ci", {"epochs": parse_cli_value("1e9")})


def test_bounded_fields():
    @dataclasses.dataclass(frozen=True)
    class _P(StudyParams):
        n: int = bounded(1, 10)
        x: float = bounded(0, 1, lo_open=True)
        fr: tuple[float, ...] = bounded(0, 1, hi_open=True, length=2)
        sizes: tuple[int, ...] = bounded(1, 9, min_length=1)

    ok = dict(profile="ci", out_dir="", data_dir="", seed=0, progress=False, n=10, x=1.0, fr=(0.0, 0.5), sizes=(3,))
    assert _P(**ok).n == 10
    for change, msg in [({"n": 0}, r"'n' must be in \[1, 10\], got 0"), ({"n": 11}, "'n' must be in"),
                        ({"x": 0.0}, r"'x' must be in \(0, 1\], got 0"), ({"fr": (0.5, 1.0)}, r"'fr\[1\]' must be in"),
                        ({"fr": (0.5,)}, "'fr' must have 2 values, got 1"),
                        ({"sizes": ()}, r"'sizes' must have at least 1 value, got \(\)")]:
        with pytest.raises(ParameterError, match=msg):
            _P(**{**ok, **change})
    assert _P.bounds()["x"] == Bounds(0, 1, lo_open=True) and "profile" not in _P.bounds()
    assert Bounds(lo=0).describe() == ">= 0" and Bounds(hi=5, hi_open=True).describe() == "< 5"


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
    with pytest.raises(ParameterError, match="unknown study 'nope'; available: ") as err:
        studies.get("nope")
    assert set(str(err.value).split("available: ")[1].split(", ")) == set(studies.all_studies())


def test_cli_rejects_before_running(tmp_path, capsys):
    code = main(["run", "04_haptic_wrist", "--profile", "ci", "--out", str(tmp_path), "-p", "epocs", "3"])
    assert code == 2
    assert "unknown parameter 'epocs'" in capsys.readouterr().err
    assert not any(tmp_path.iterdir()), "nothing may run or be written"


@pytest.mark.parametrize("name, value", [("lr", "1e999"), ("seed", "4294967296"), ("split", "(0.998, 0.001, 0.001)"),
                                         ("epochs", "1e9"), ("epochs", "1000000000"), ("hidden", "100000000"),
                                         ("batch_size", "1000000000000")])
def test_cli_rejects_bad_values_before_running(tmp_path, capsys, name, value):
    code = main(["run", "04_haptic_wrist", "--profile", "ci", "--out", str(tmp_path / "out"),
                 "--data-dir", str(tmp_path / "data"), "-p", name, value])
    assert code == 2
    assert f"'{name}" in capsys.readouterr().err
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
