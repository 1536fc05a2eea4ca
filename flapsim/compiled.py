"""CasADi functions evaluated column by column on NumPy arrays, compiled to C when possible.

The steady-state Newton and the metrics evaluate one small SX function (an interval's
collocation residual and its Jacobian, or the quantities at one time) at thousands of points.
Calling a CasADi ``Function`` from Python converts every number between NumPy and ``DM``, which
costs more than the arithmetic.  :class:`Batched` instead generates C code for the function
(``casadi.CodeGenerator``), adds a loop over columns, compiles it once with the system's C
compiler and calls it through :mod:`ctypes` on the NumPy buffers, with no copies.  The shared
library is cached on disk under the hash of its source, so a second process or session loads
it in milliseconds.

Without a working C compiler, or with ``FLAPSIM_COMPILE=0`` in the environment, the same
interface evaluates the function with CasADi's virtual machine: slower (about 4× for a
steady state), same results.  A missing or failing compiler is said once per process, on
stderr (:func:`fallback_warning`); ``FLAPSIM_COMPILE=0`` is the user's own choice and stays
quiet.
"""

from __future__ import annotations

import ctypes
import hashlib
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

__all__ = ["Batched", "cache_directory", "compile_library", "fallback_warning"]

_LOOP = r"""
/* flapsim: evaluate the function on n columns; column i of input j starts at
   arg[j] + (i / arg_repeat[j]) * arg_stride[j] (a row of the input serves arg_repeat[j]
   consecutive columns), likewise for the outputs */
CASADI_SYMBOL_EXPORT int flapsim_batch(long long n, const double** arg, const long long* arg_stride,
                                       const long long* arg_repeat, double** res,
                                       const long long* res_stride) {
  const double* a[%(n_arg)d + 1];
  double* r[%(n_res)d + 1];
  casadi_int iw[%(sz_iw)d + 1];
  double w[%(sz_w)d + 1];
  long long i, j;
  for (j = 0; j < %(n_arg)d; ++j) a[j] = 0;
  for (j = 0; j < %(n_res)d; ++j) r[j] = 0;
  for (i = 0; i < n; ++i) {
    for (j = 0; j < %(n_in)d; ++j) a[j] = arg[j] + (i / arg_repeat[j]) * arg_stride[j];
    for (j = 0; j < %(n_out)d; ++j) r[j] = res[j] + i * res_stride[j];
    if (%(name)s(a, r, iw, w, 0)) return 1;
  }
  return 0;
}
"""


def cache_directory() -> Path:
    """Where compiled functions are kept: ``$FLAPSIM_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/flapsim`` (default ``~/.cache/flapsim``)."""
    if os.environ.get("FLAPSIM_CACHE_DIR"):
        return Path(os.environ["FLAPSIM_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "flapsim"


def _disabled() -> bool:
    return os.environ.get("FLAPSIM_COMPILE", "1").strip().lower() in ("0", "no", "false", "off")


def _compiler() -> str | None:
    if _disabled():
        return None
    for name in (os.environ.get("CC"), "cc", "gcc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


_warned = False


def fallback_warning(reason: str) -> bool:
    """Say on stderr, once per process, that flapsim evaluates without compiled code, and
    why; later calls say nothing.

    Parameters
    ----------
    reason : str
        What went wrong (``"no C compiler found ..."``).

    Returns
    -------
    bool
        Whether this call printed the warning.
    """
    global _warned
    if _warned:
        return False
    _warned = True
    print(f"flapsim: warning: {reason}: evaluating with CasADi's virtual machine instead, the "
          f"same numbers about 4x slower; install a C compiler (gcc or clang, or name one in "
          f"CC), or set FLAPSIM_COMPILE=0 to choose this path and silence this warning",
          file=sys.stderr)
    return True


def _library_path(source: str, name: str, optimisation: str, compiler: str) -> Path:
    # the library depends on the source, the flags, the compiler and the machine
    key = "\0".join([optimisation, compiler, platform.machine(), sys.platform, source])
    digest = hashlib.sha256(key.encode()).hexdigest()[:20]
    suffix = ".dll" if sys.platform == "win32" else ".so"
    return cache_directory() / "compiled" / f"{name}_{digest}{suffix}"


def compile_library(source: str, name: str, optimisation: str = "-O1") -> ctypes.CDLL | None:
    """Load the shared library of ``source`` from the cache, compiling it first if needed;
    None if there is no compiler or compilation fails (said once, on stderr).

    Parameters
    ----------
    source : str
        C source.
    name : str
        The library's name (a C identifier).
    optimisation : str
        The compiler's optimisation flags.
    """
    compiler = _compiler()
    if compiler is None:
        if not _disabled():
            fallback_warning("no C compiler found (tried $CC, cc, gcc and clang on the PATH)")
        return None
    library = _library_path(source, name, optimisation, compiler)
    directory = library.parent
    for attempt in range(2):
        if not library.exists():
            try:
                directory.mkdir(parents=True, exist_ok=True)
                with tempfile.TemporaryDirectory(dir=directory) as work:
                    c_file = Path(work) / f"{name}.c"
                    c_file.write_text(source, encoding="utf-8")
                    built = Path(work) / library.name
                    subprocess.run([compiler, *optimisation.split(), "-shared", "-fPIC", "-o",
                                    str(built), str(c_file), "-lm"], check=True,
                                   capture_output=True, timeout=300)
                    os.replace(built, library)  # atomic: concurrent processes may race here
            except (OSError, subprocess.SubprocessError) as error:
                stderr = getattr(error, "stderr", None) or b""
                first = stderr.decode(errors="replace").strip().splitlines()[:1]
                fallback_warning(f"compiling {name} with {compiler} failed ({type(error).__name__}"
                                 f"{': ' + first[0] if first else ''})")
                return None
        try:
            return ctypes.CDLL(str(library))
        except OSError:  # a damaged cache entry: build it once more
            if attempt == 0:
                library.unlink(missing_ok=True)
    fallback_warning(f"the compiled library {library} cannot be loaded")
    return None


class Batched:
    """A CasADi function of dense inputs, evaluated on many columns at once.

    Parameters
    ----------
    function : casadi.Function
        An SX function; every input and output is treated as dense (outputs are densified).
    compile : bool
        Generate, compile and cache C code (see the module's notes).  If False, or if that
        fails, evaluate with CasADi's virtual machine.

    Notes
    -----
    Call it with one array per input, each of shape ``(rows, size)``: a row per column to
    evaluate, in the input's column-major order.  An input with fewer rows than the number of
    columns ``n`` (the largest ``rows``) must divide it: each of its rows then serves
    ``n // rows`` consecutive columns (one row, or shape ``(size,)``: all of them).  It returns
    one array per output of shape ``(n, size_out)``, each row column-major.  Units are those
    of the function.
    """

    def __init__(self, function: ca.Function, *, compile: bool = True):
        outputs = function.call(function.sx_in())
        self.function = ca.Function(function.name(), function.sx_in(),
                                    [ca.densify(o) for o in outputs])
        self.in_sizes = [self.function.numel_in(i) for i in range(self.function.n_in())]
        self.out_sizes = [self.function.numel_out(i) for i in range(self.function.n_out())]
        self.library = self._build() if compile else None

    @property
    def compiled(self) -> bool:
        """Whether calls run compiled C code."""
        return self.library is not None

    def _build(self):
        f = self.function
        name = "flapsim_" + "".join(c if c.isalnum() else "_" for c in f.name())
        renamed = ca.Function(name, f.sx_in(), f.call(f.sx_in()))
        generator = ca.CodeGenerator(name, {"with_header": False, "casadi_real": "double",
                                            "casadi_int": "long long int"})
        generator.add(renamed)
        source = generator.dump() + _LOOP % {
            "name": name, "n_in": f.n_in(), "n_out": f.n_out(), "n_arg": f.sz_arg(),
            "n_res": f.sz_res(), "sz_iw": f.sz_iw(), "sz_w": f.sz_w()}
        # -O1: straight-line arithmetic; higher levels take far longer to compile for no gain
        library = compile_library(source, name)
        if library is None:
            return None
        entry = library.flapsim_batch
        entry.restype = ctypes.c_int
        entry.argtypes = [ctypes.c_longlong] + [ctypes.c_void_p] * 5
        return entry

    def __call__(self, *inputs) -> list[np.ndarray]:
        if len(inputs) != len(self.in_sizes):
            raise TypeError(f"{self.function.name()} takes {len(self.in_sizes)} inputs, "
                            f"got {len(inputs)}")
        arrays = []
        for value, size in zip(inputs, self.in_sizes):
            a = np.ascontiguousarray(value, dtype=float)
            if a.ndim == 1:
                a = a.reshape(1, -1)
            if a.ndim != 2 or a.shape[1] != size:
                raise ValueError(f"{self.function.name()}: an input of shape {np.shape(value)} "
                                 f"does not have {size} entries per column")
            arrays.append(a)
        n = max(a.shape[0] for a in arrays)
        for a in arrays:
            if n % a.shape[0]:
                raise ValueError(f"{self.function.name()}: an input with {a.shape[0]} rows "
                                 f"does not divide {n} columns")
        outputs = [np.empty((n, size)) for size in self.out_sizes]
        if self.library is None:
            return self._interpreted([np.repeat(a, n // a.shape[0], axis=0) for a in arrays],
                                     outputs, n)
        pointers = (ctypes.c_void_p * len(arrays))(*[a.ctypes.data for a in arrays])
        strides = (ctypes.c_longlong * len(arrays))(*self.in_sizes)
        repeats = (ctypes.c_longlong * len(arrays))(*[n // a.shape[0] for a in arrays])
        results = (ctypes.c_void_p * len(outputs))(*[o.ctypes.data for o in outputs])
        out_strides = (ctypes.c_longlong * len(outputs))(*self.out_sizes)
        if self.library(n, pointers, strides, repeats, results, out_strides):
            raise ArithmeticError(f"{self.function.name()}: evaluation failed")
        return outputs

    def _interpreted(self, arrays, outputs, n):
        mapped = self.function.map(n)
        stacked = []
        for i, a in enumerate(arrays):  # row k is input k column-major: stack them side by side
            rows, cols = self.function.size_in(i)
            stacked.append(a.reshape(n, cols, rows).transpose(2, 0, 1).reshape(rows, n * cols))
        values = mapped(*stacked)
        values = values if isinstance(values, (list, tuple)) else [values]
        for i, (out, value) in enumerate(zip(outputs, values)):
            rows, cols = self.function.size_out(i)
            # the map stacks the columns' outputs side by side: (rows, n * cols)
            out[:] = np.asarray(value).reshape(rows, n, cols).transpose(1, 2, 0).reshape(n, -1)
        return outputs
