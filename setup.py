"""The Python module's build for pip: CMake builds the target mvemcal_python for the Python
that runs pip (in build/pip, apart from the presets' trees) and the module is copied into
the wheel. See pyproject.toml."""

import glob
import os
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        tree = os.path.join(ROOT, "build", "pip")
        subprocess.run(["cmake", "-S", ROOT, "-B", tree, "-DCMAKE_BUILD_TYPE=Release",
                        f"-DPython3_EXECUTABLE={sys.executable}", "-DMVEMCAL_BUILD_TESTS=OFF",
                        "-DMVEMCAL_BUILD_BENCH=OFF"], check=True)
        subprocess.run(["cmake", "--build", tree, "--target", "mvemcal_python", "-j",
                        str(os.cpu_count() or 2)], check=True)
        built = glob.glob(os.path.join(tree, "python", "mvemcal*.so"))
        if not built:
            raise RuntimeError(f"the build left no module in {tree}/python")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(built[0], target)


setup(ext_modules=[Extension("mvemcal", sources=[])], cmdclass={"build_ext": CMakeBuild})
