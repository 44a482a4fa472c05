"""Once, against the installed wheel rather than the editable checkout: the wheel is built from
this tree, installed into a folder of its own, and a smoke test imports every module from there
and runs the shared pieces (cache, executor, seeds, the simulator's model body, the command line)."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import studylib
from studylib.cache import code_digest

CHECKOUT = Path(studylib.__file__).resolve().parents[1]

SMOKE = r'''
import importlib, json, pkgutil, sys, tempfile
from pathlib import Path
import numpy as np
import studylib
expect = json.loads(sys.argv[1])
here = Path(studylib.__file__).resolve().parent
assert str(here).startswith(expect["site"]), here
names = sorted(m.name for m in pkgutil.walk_packages([str(here)], "studylib."))
assert names == expect["modules"], sorted(set(expect["modules"]) ^ set(names))
for name in ("studylib.cache", "studylib.parallel", "studylib.progress", "studylib.seeds", "studylib.sim",
             "studylib.runner", "studylib.cli", "studylib.plants", "studylib.learners", "studylib.claims"):
    assert importlib.import_module(name).__file__.startswith(str(here)), name
from studylib import cache, parallel, seeds
from studylib.plants.wrist import WristPlant
assert cache.code_digest(WristPlant) == expect["wrist_digest"], "a data key does not depend on where studylib lives"
with tempfile.TemporaryDirectory() as tmp:
    c = cache.Cache(tmp)
    got = c.map("smoke", [{"i": i} for i in range(3)], lambda i: {"y": np.array(i * 2.0)}, [0, 1, 2], jobs=1)
    assert [float(r["y"]) for r in got] == [0.0, 2.0, 4.0]
assert parallel.map(abs, [-1, 2], jobs=1) == [1, 2]
assert seeds.child_seed(3, "smoke") == expect["child_seed"]
plant = WristPlant()
assert plant.gravity(np.zeros(3)).tolist() == expect["gravity"]
plant.close()
print("smoke ok")
'''


def test_the_installed_wheel_imports_and_runs(tmp_path):
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(CHECKOUT / name, src / name)
    shutil.copytree(CHECKOUT / "studylib", src / "studylib", ignore=shutil.ignore_patterns("__pycache__"))
    quiet = dict(capture_output=True, text=True, check=True)
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                    "-w", str(tmp_path / "dist"), str(src)], **quiet)
    (wheel,) = (tmp_path / "dist").glob("studylib-*.whl")
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "--no-compile", "-q", "--target",
                    str(site), str(wheel)], **quiet)

    import pkgutil

    from studylib.plants.wrist import WristPlant
    from studylib.seeds import child_seed

    plant = WristPlant()
    expect = {"site": str(site.resolve()), "wrist_digest": code_digest(WristPlant),
              "child_seed": child_seed(3, "smoke"), "gravity": plant.gravity([0.0, 0.0, 0.0]).tolist(),
              "modules": sorted(m.name for m in pkgutil.walk_packages([str(src / "studylib")], "studylib."))}
    plant.close()
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "STUDYLIB_ROOT")}
    env["PYTHONPATH"] = str(site)
    out = subprocess.run([sys.executable, "-P", "-c", SMOKE, json.dumps(expect)], cwd=tmp_path, env=env,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-3000:]
    assert "smoke ok" in out.stdout
    cli = subprocess.run([sys.executable, "-P", "-m", "studylib.cli", "run", "--help"], cwd=tmp_path, env=env,
                         capture_output=True, text=True)
    assert cli.returncode == 0 and "--force" in cli.stdout, cli.stderr[-2000:]
