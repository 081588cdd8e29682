"""Ships the course with the package: the notebooks of ``chapters/`` and ``exercises/`` (and the
README) are copied into ``rlbook/_course/`` of the build tree, so a wheel (``pip install .``)
carries them for ``rlbook lab`` while git keeps a single copy at the repository root. An editable
install copies nothing: ``rlbook lab`` then finds the checkout's own folders. Everything else
about the package is in pyproject.toml."""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent
COURSE = ("chapters", "exercises")  # never solutions/: the wheel is what students install


class build_py_with_course(build_py):
    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return  # the source tree is used as it is; see rlbook.cli.course_folder
        target = Path(self.build_lib) / "rlbook" / "_course"
        for folder in COURSE:
            for src in sorted((HERE / folder).glob("*.ipynb")):
                dst = target / folder / src.name
                dst.parent.mkdir(parents=True, exist_ok=True)
                shutil.copyfile(src, dst)
        shutil.copyfile(HERE / "README.md", target / "README.md")


setup(cmdclass={"build_py": build_py_with_course})
