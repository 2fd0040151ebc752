"""One robot model source: the repository's models/, found from a checkout and a wheel."""

import importlib.util
import shutil
from pathlib import Path

from ehgrn import model_files

ROOT = Path(__file__).resolve().parents[1]


def test_a_checkout_reads_the_top_level_models_and_holds_no_second_copy():
    assert model_files.models_dir() == ROOT / "models"
    assert not (ROOT / "ehgrn" / "models" / "epuck.xml").exists()


def test_a_built_package_reads_the_copy_the_build_put_inside_it(tmp_path):
    installed = tmp_path / "site-packages" / "ehgrn"
    (installed / "models").mkdir(parents=True)
    shutil.copy(model_files.__file__, installed / "model_files.py")
    shutil.copy(ROOT / "models" / "epuck.xml", installed / "models" / "epuck.xml")
    spec = importlib.util.spec_from_file_location("packaged", installed / "model_files.py")
    packaged = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(packaged)
    assert packaged.models_dir() == installed / "models"


def test_the_build_hook_copies_every_model_file(tmp_path, monkeypatch):
    from setuptools.command.build_py import build_py

    spec = importlib.util.spec_from_file_location("setup_hook", ROOT / "setup.py")
    source = (ROOT / "setup.py").read_text().replace("setup(cmdclass=", "dict(cmdclass=")
    namespace = {"__file__": str(ROOT / "setup.py"), "__name__": spec.name}
    exec(compile(source, "setup.py", "exec"), namespace)
    hook = namespace["BuildWithModels"].__new__(namespace["BuildWithModels"])
    hook.build_lib = str(tmp_path)
    monkeypatch.setattr(build_py, "run", lambda self: None)  # the copy alone, no build
    hook.run()
    copied = sorted(p.name for p in (tmp_path / "ehgrn" / "models").iterdir())
    assert copied == sorted(
        p.name for p in (ROOT / "models").iterdir() if p.suffix in {".xml", ".md"}
    )
