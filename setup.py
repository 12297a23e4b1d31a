"""The build step that ships ``problems/*.toml`` as package data (``mpsensor/_problems``).

Everything else is in pyproject.toml. ``problems/`` stays the one source of the
example scenarios and sweep specs: the wheel gets a copy made at build time
(``mpsensor.examples`` finds either), never a second file in the repository.
"""

from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent


class BuildPyWithExamples(build_py):
    """``build_py`` that also copies ``problems/**/*.toml`` to ``mpsensor/_problems``."""

    def run(self) -> None:
        super().run()
        source = ROOT / "problems"
        target = Path(self.build_lib) / "mpsensor" / "_problems"
        for file in sorted(source.rglob("*.toml")):
            out = target / file.relative_to(source)
            self.mkpath(str(out.parent))
            self.copy_file(str(file), str(out))


setup(cmdclass={"build_py": BuildPyWithExamples})
