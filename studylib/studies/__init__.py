"""The studies: one module each, holding its typed parameters, profiles and study-only logic.

A :class:`Study` ties a notebook (``notebooks/<name>.ipynb``, whose ``parameters`` cell is the
``default`` profile) to its parameter class and to the ``ci``/``paper`` overrides declared in the
study's module. :func:`resolve` turns (study, profile, overrides) into validated parameters.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from ..params import ParameterError, StudyParams, parse_parameters_cell
from ..paths import notebooks_dir

PROFILES = ("ci", "default", "paper")


@dataclass(frozen=True)
class Study:
    name: str
    title: str
    citation: str
    params: type[StudyParams]
    profiles: dict[str, dict] = field(default_factory=dict)  # "ci" and "paper" overrides
    path: Path | None = None  # the notebook, when not notebooks/<name>.ipynb

    @property
    def notebook(self) -> Path:
        return self.path or notebooks_dir() / f"{self.name}.ipynb"

    def defaults(self) -> dict:
        """The values of the notebook's ``parameters`` cell (the default profile)."""
        nb = json.loads(self.notebook.read_text())
        cells = [c for c in nb["cells"] if "parameters" in c.get("metadata", {}).get("tags", [])]
        if len(cells) != 1:
            raise ParameterError(f"{self.notebook.name} must have exactly one 'parameters' cell, "
                                 f"found {len(cells)}")
        src = cells[0]["source"]
        return parse_parameters_cell("".join(src) if isinstance(src, list) else src)


def _registry() -> dict[str, Study]:
    from . import haptic_wrist

    studies = [haptic_wrist.STUDY]
    return {s.name: s for s in studies}


def all_studies() -> dict[str, Study]:
    return _registry()


def get(name: str) -> Study:
    studies = _registry()
    if name not in studies:
        raise ParameterError(f"unknown study {name!r}; available: {', '.join(studies)}")
    return studies[name]


def resolve(study: Study, profile: str = "default", overrides: dict | None = None) -> StudyParams:
    """Validated parameters: notebook defaults, then the profile's overrides, then ``overrides``."""
    if profile not in PROFILES:
        raise ParameterError(f"unknown profile {profile!r}; accepted: {', '.join(PROFILES)}")
    values = study.defaults()
    study.params.check_names(values)
    prof = dict(study.profiles.get(profile, {}))
    study.params.check_names(prof)
    values.update(prof)
    values["profile"] = profile
    overrides = dict(overrides or {})
    study.params.check_names(overrides)
    values.update(overrides)
    return study.params.from_values(values)
