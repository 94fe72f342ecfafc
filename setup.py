"""The build step that records the source's git commit in the package (setuptools reads the rest
from pyproject.toml): a wheel or non-editable install made from a git checkout then carries the
commit it was built from in sphstudy/BUILD_COMMIT, which sphstudy.provenance reads where no
checkout is around the installed package."""
import subprocess
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py


class build_py_with_commit(build_py):
    def run(self):
        super().run()
        here = Path(__file__).parent

        def git(*args):
            return subprocess.run(["git", *args], cwd=here, capture_output=True, text=True,
                                  check=True).stdout.strip()

        try:
            commit = git("rev-parse", "HEAD")
            commit += "+dirty" if git("status", "--porcelain", "--", "src") else ""
        except (OSError, subprocess.CalledProcessError):
            return  # not a git checkout (an sdist): the version alone says the code
        target = Path(self.build_lib, "sphstudy", "BUILD_COMMIT")
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(commit + "\n")


setup(cmdclass={"build_py": build_py_with_commit})
