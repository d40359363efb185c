"""Build the C core (csrc/) and its Cython wrapper into pykolm._core.

Environment switches:
  PYKOLM_OPENMP=0     build without OpenMP (serial)
  PYKOLM_NATIVE=1     add -march=native (never the default: wheels must run anywhere)
  PYKOLM_SANITIZE=1   AddressSanitizer + UBSan build (see README)
"""
import glob
import os
import shutil
import subprocess
import tempfile
import warnings

import numpy
from Cython.Build import cythonize
from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext


def compiler_accepts(compiler, flags):
    """Whether the C compiler compiles and links an OpenMP probe with flags."""
    tmp = tempfile.mkdtemp()
    try:
        src = os.path.join(tmp, "probe.c")
        with open(src, "w") as fh:
            fh.write("#include <omp.h>\nint main(void){return omp_get_max_threads() < 1;}\n")
        cmd = compiler + [src, "-o", os.path.join(tmp, "probe")] + flags
        return subprocess.run(cmd, capture_output=True).returncode == 0
    except OSError:
        return False
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


class BuildExt(build_ext):
    def build_extensions(self):
        cc = list(self.compiler.compiler_so[:1]) if hasattr(self.compiler, "compiler_so") else ["cc"]
        # -ffp-contract=off: the AVX2 clones of the hot loops (csrc/simd_internal.h,
        # PK_SIMD_CLONES) must give the same bits as the baseline code
        compile_args = ["-std=c99", "-O3", "-fno-math-errno", "-fno-trapping-math",
                        "-ffp-contract=off"]
        link_args = []
        if os.environ.get("PYKOLM_OPENMP", "1") != "0":
            if compiler_accepts(cc, ["-fopenmp"]):
                compile_args.append("-fopenmp")
                link_args.append("-fopenmp")
            else:
                warnings.warn("pykolm: the C compiler has no OpenMP; building the serial core")
        if "-fopenmp" not in compile_args and compiler_accepts(cc, ["-fopenmp-simd"]):
            compile_args.append("-fopenmp-simd")  # the serial core keeps its `omp simd` loops
        if os.environ.get("PYKOLM_NATIVE") == "1":
            compile_args.append("-march=native")
        if os.environ.get("PYKOLM_SANITIZE") == "1":
            san = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer",
                   "-fno-sanitize-recover=undefined", "-O1", "-g"]
            compile_args += san
            link_args += san[:1]
        for ext in self.extensions:
            ext.extra_compile_args = compile_args
            ext.extra_link_args = link_args
        super().build_extensions()


core = Extension(
    "pykolm._core",
    sources=["pykolm/_core.pyx"] + sorted(glob.glob("csrc/*.c")),
    # a header edit must rebuild: the hot kernels are inline functions in them
    depends=sorted(glob.glob("csrc/*.h")) + ["pykolm/_ccore.pxd"],
    include_dirs=["csrc", numpy.get_include()],
    define_macros=[("NPY_NO_DEPRECATED_API", "NPY_1_7_API_VERSION")],
)

setup(
    ext_modules=cythonize([core], language_level=3,
                          compiler_directives={"boundscheck": False, "wraparound": False}),
    cmdclass={"build_ext": BuildExt},
)
