"""pip's way in: `pip install --no-build-isolation .` builds the compiled module with CMake (the
same build as the executable's, Release, in build/pip) and installs the package from python/ductile
with its data (task presets, held-out goal sets, font).

The build is portable (no -march=native), as the wheel's tag linux_x86_64 says; DUCTILE_NATIVE=1
builds for this CPU only and marks the version so (0.1.0+native). `scripts/bootstrap.sh python`
builds build/pip in the foreground first, with its progress, so that pip finds it made.

The build needs what scripts/bootstrap.sh installs (Debian packages, pybind11-dev, python3-dev);
nothing is downloaded."""

import os
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))
NATIVE = os.environ.get("DUCTILE_NATIVE", "0") == "1"


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        out = os.path.abspath(os.path.dirname(self.get_ext_fullpath(ext.name)))  # .../ductile
        build = os.path.join(ROOT, "build", "pip")
        jobs = str(os.cpu_count() or 2)
        subprocess.run(
            ["cmake", "-S", ROOT, "-B", build, "-DCMAKE_BUILD_TYPE=Release", "-DDUCTILE_BUILD_TESTS=OFF",
             f"-DDUCTILE_NATIVE={'ON' if NATIVE else 'OFF'}", f"-DPython_EXECUTABLE={sys.executable}",
             f"-DDUCTILE_PYTHON_DIR={os.path.dirname(out)}"],
            check=True,
        )
        subprocess.run(["cmake", "--build", build, "-j", jobs, "--target", "_ductile"], check=True)


setup(
    name="ductile",
    version="0.1.0+native" if NATIVE else "0.1.0",
    description="Shape control of elastoplastic wires: Gymnasium-style environments in C++",
    packages=["ductile"],
    package_dir={"": "python"},
    ext_modules=[Extension("ductile._ductile", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    python_requires=">=3.9",
    install_requires=["numpy"],
    zip_safe=False,
)
