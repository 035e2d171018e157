"""The build step that puts the bundled files inside the package (the rest is pyproject.toml).

The top-level ``mappings/``, ``plays/`` (with ``plays/stages/``) and ``sessions/`` folders are
the one copy in git. Building the package (a wheel, ``pip install .``, ``pipx install .``)
copies them into the built ``rhycap_live/bundled/`` folder, where
``rhycap_live.formats.bundled`` finds them through ``importlib.resources``. Nothing is written
into the source tree; an editable install reads the top-level folders.
"""

from __future__ import annotations

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
#: Source folder -> the files of it that are bundled (MANIFEST.in puts them in the sdist).
BUNDLED = {
    "mappings": ("*.toml", "README.md"),
    "plays": ("*.toml", "README.md"),
    "plays/stages": ("*.toml", "README.md"),
    "sessions": ("courtyard_jam.mid", "README.md"),
}
DATA_DIR = Path("rhycap_live", "bundled")  # rhycap_live.formats.bundled.DATA_DIR


class BuildPyWithBundled(build_py):
    """``build_py`` that also copies the bundled files into the build folder."""

    def run(self) -> None:
        super().run()
        if self.editable_mode:
            return
        # start empty: a file deleted from the source must not live on in a reused build/
        self.execute(shutil.rmtree, (str(Path(self.build_lib, DATA_DIR)), True), "clear bundled/")
        for folder, patterns in BUNDLED.items():
            sources = sorted({p for pattern in patterns for p in (HERE / folder).glob(pattern)})
            if not any(p.suffix in (".toml", ".mid") for p in sources):
                raise SystemExit(f"setup.py: no bundled files in {HERE / folder}")
            target = Path(self.build_lib, DATA_DIR, folder)
            self.mkpath(str(target))
            for source in sources:
                self.copy_file(str(source), str(target / source.name))


setup(cmdclass={"build_py": BuildPyWithBundled})
