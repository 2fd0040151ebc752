"""Build hook: the wheel carries the repository's models/ as ehgrn/models (one copy in git).

Everything else about the package is in pyproject.toml.
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

MODELS = Path(__file__).resolve().parent / "models"


class BuildWithModels(build_py):
    def run(self) -> None:
        super().run()
        target = Path(self.build_lib) / "ehgrn" / "models"
        target.mkdir(parents=True, exist_ok=True)
        for source in MODELS.iterdir():
            if source.suffix in {".xml", ".md"}:
                shutil.copy2(source, target / source.name)


setup(cmdclass={"build_py": BuildWithModels})
