"""Every plant is a plants.base.Plant: params, one data method named ``dataset``, a snapshot."""

import inspect

import pytest

from studylib import plants
from studylib.plants import Plant

CLASSES = ["WristPlant", "MicoPlant", "FetchPlant", "Arm2RPlant", "FinPlant", "FlexurePlant"]


@pytest.mark.parametrize("name", CLASSES)
def test_every_plant_follows_the_protocol(name):
    cls = getattr(plants, name)  # loaded on first use
    plant = cls()
    try:
        assert isinstance(plant, Plant)
        assert callable(plant.dataset) and callable(plant.snapshot)
        assert "dataset" in vars(cls) or any("dataset" in vars(b) for b in cls.__mro__[1:-1])
    finally:
        if hasattr(plant, "close"):
            plant.close()


@pytest.mark.parametrize("name", ["FinPlant", "FlexurePlant"])
def test_the_data_method_has_one_name(name):
    assert not hasattr(getattr(plants, name), "run")  # plants.base.Plant: ``dataset`` only


def test_importing_the_package_loads_no_plant():
    import subprocess
    import sys

    code = "import sys, studylib.plants; print(sorted(m for m in sys.modules if m.startswith('studylib.plants.')))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['studylib.plants.base']"
    with pytest.raises(AttributeError):
        plants.NoSuchPlant  # noqa: B018
