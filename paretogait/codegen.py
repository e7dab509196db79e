"""CasADi Functions as compiled C, cached on disk, callable from Python and from Numba.

:func:`compile_function` turns a ``casadi.Function`` into machine code once:
CasADi generates its C (``Function.generate``), a small wrapper gives it the
flat calling convention ``void f(const double* in, double* out)`` (every
input, dense and column-major, one after the other in ``in``; the outputs
likewise in ``out``), and the system C compiler (``$CC``, default ``gcc``;
:data:`CFLAGS`, no fast-math, so that the results equal CasADi's own
evaluation to round-off) builds a shared library.

The library is cached in ``$PARETOGAIT_CACHE_DIR/codegen`` (default
``$XDG_CACHE_HOME/paretogait/codegen``, ``~/.cache/paretogait/codegen``),
keyed by the SHA-256 of the generated source, the compiler command and the
CasADi version: a changed model parameter or equation changes the source and
so the entry.  At most :data:`MAX_ENTRIES` entries are kept (least recently
used removed first); :func:`clear_cache` empties the folder.  Each entry's metadata records the SHA-256 of its library; an
entry whose library is missing, truncated or altered is rebuilt with a
one-line :class:`CacheWarning`, never trusted.  Writes are atomic (a
temporary file renamed into place), so concurrent workers can share the
folder.

A :class:`CompiledFunction` is called from Python with named inputs (a dict
of outputs by name comes back) or, inside Numba-compiled code, through its
:attr:`~CompiledFunction.address` with :func:`call_flat`; :func:`call_flat`
also runs as plain Python (ctypes) when Numba's JIT is disabled
(``NUMBA_DISABLE_JIT=1``), so compiled loops stay debuggable.

Nothing here knows a model or a solver.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shlex
import shutil
import subprocess
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "CacheWarning",
    "CompiledFunction",
    "cache_dir",
    "call_flat",
    "call_ptr2",
    "clear_cache",
    "compile_function",
    "symbol_address",
]

#: Compiler flags (with ``$CC``); part of the cache key.  ``-freciprocal-math`` turns the generated
#: code's divisions by constants into multiplications (about 8 % faster for gait2d's forces, results
#: within a few ulp of CasADi's own evaluation); no ``-ffast-math`` (it would also assume finite values).
CFLAGS = ("-O3", "-fno-math-errno", "-freciprocal-math", "-fPIC", "-shared")


#: Entries kept in the cache folder; the least recently used beyond this are removed after a build.
MAX_ENTRIES = 200


class CacheWarning(UserWarning):
    """A cache entry was unusable (missing, truncated or altered) and has been rebuilt."""


def cache_dir() -> Path:
    """The code-generation cache folder (created on first use)."""
    env = os.environ.get("PARETOGAIT_CACHE_DIR")
    if env:
        root = Path(env)
    else:
        xdg = os.environ.get("XDG_CACHE_HOME")
        root = (Path(xdg) if xdg else Path.home() / ".cache") / "paretogait"
    return root / "codegen"


@dataclass(frozen=True)
class _Slot:
    name: str
    offset: int
    shape: tuple[int, int]

    @property
    def size(self) -> int:
        return self.shape[0] * self.shape[1]


class CompiledFunction:
    """A compiled CasADi Function with the flat calling convention (see the module docstring).

    Attributes: ``name``, ``inputs`` / ``outputs`` (name -> ``(offset, shape)``
    in the flat arrays), ``n_in`` / ``n_out`` (flat sizes), ``address`` (the
    C function's address, for :func:`call_flat`), ``path`` (the library).
    The library stays loaded as long as the object (or the process) lives.
    """

    def __init__(self, name: str, path: Path, symbol: str, inputs: list[_Slot], outputs: list[_Slot]) -> None:
        self.name = name
        self.path = path
        self.symbol = symbol
        self._lib = ctypes.CDLL(str(path))
        fn = getattr(self._lib, symbol)
        fn.argtypes = (ctypes.c_void_p, ctypes.c_void_p)
        fn.restype = None
        self._fn = fn
        self.address: int = ctypes.cast(fn, ctypes.c_void_p).value or 0
        self.inputs = {s.name: (s.offset, s.shape) for s in inputs}
        self.outputs = {s.name: (s.offset, s.shape) for s in outputs}
        self.n_in = sum(s.size for s in inputs)
        self.n_out = sum(s.size for s in outputs)

    def __repr__(self) -> str:
        return f"CompiledFunction({self.name!r}, inputs={list(self.inputs)}, outputs={list(self.outputs)})"

    def flat_in(self, **inputs: Any) -> np.ndarray:
        """The flat input vector for named inputs (all of them; matrices column-major)."""
        missing = sorted(set(self.inputs) - set(inputs))
        extra = sorted(set(inputs) - set(self.inputs))
        if missing or extra:
            raise KeyError(f"{self.name}: missing inputs {missing}, unknown inputs {extra}")
        x = np.zeros(self.n_in)
        for k, (off, shape) in self.inputs.items():
            v = np.asarray(inputs[k], dtype=float)
            if v.size != shape[0] * shape[1]:
                raise ValueError(f"{self.name}: input {k!r} needs {shape[0]}x{shape[1]} values, got {v.shape}")
            x[off : off + v.size] = v.reshape(shape).ravel(order="F")
        return x

    def unpack(self, out: np.ndarray) -> dict[str, np.ndarray]:
        """Named outputs of one flat output vector (vectors 1-D, matrices 2-D)."""
        res = {}
        for k, (off, (r, c)) in self.outputs.items():
            v = out[off : off + r * c]
            res[k] = v.copy() if c == 1 else v.reshape((r, c), order="F").copy()
        return res

    def __call__(self, **inputs: Any) -> dict[str, np.ndarray]:
        """Evaluate on named inputs; returns the outputs by name."""
        x = self.flat_in(**inputs)
        out = np.zeros(self.n_out)
        self._fn(x.ctypes.data, out.ctypes.data)
        return self.unpack(out)

    def call_rows(self, X: np.ndarray) -> np.ndarray:
        """Evaluate on each row of ``X`` (n x n_in flat inputs); returns n x n_out."""
        X = np.ascontiguousarray(X, dtype=float)
        if X.ndim != 2 or X.shape[1] != self.n_in:
            raise ValueError(f"{self.name}: rows of {self.n_in} flat inputs expected, got {X.shape}")
        Y = np.zeros((X.shape[0], self.n_out))
        _call_rows(self.address, X, Y)
        return Y


# ---------------------------------------------------------------- compilation
def _slots(fn: Any, kind: str) -> list[_Slot]:
    n = fn.n_in() if kind == "in" else fn.n_out()
    out, off = [], 0
    for i in range(n):
        if kind == "in":
            name, shape = fn.name_in(i), (fn.size1_in(i), fn.size2_in(i))
        else:
            name, shape = fn.name_out(i), (fn.size1_out(i), fn.size2_out(i))
        out.append(_Slot(name, off, shape))
        off += shape[0] * shape[1]
    return out


def _dense(fn: Any, name: str) -> Any:
    """``fn`` with dense inputs and outputs and common subexpressions merged (SX)."""
    import casadi as ca

    syms = [ca.SX.sym(fn.name_in(i), fn.size1_in(i), fn.size2_in(i)) for i in range(fn.n_in())]
    outs = fn.call(syms)
    return ca.Function(
        name, syms, [ca.densify(o) for o in outs], fn.name_in(), fn.name_out(),
        {"cse": True, "allow_duplicate_io_names": True},
    )


def _wrapper(name: str, symbol: str, fn: Any, ins: list[_Slot], outs: list[_Slot]) -> str:
    sz_arg, sz_res, sz_iw, sz_w = fn.sz_arg(), fn.sz_res(), fn.sz_iw(), fn.sz_w()
    lines = [
        "",
        "/* paretogait: flat calling convention, void f(const double* in, double* out) */",
        f"void {symbol}(const casadi_real* in, casadi_real* out) {{",
        f"  const casadi_real* arg[{max(sz_arg, 1)}];",
        f"  casadi_real* res[{max(sz_res, 1)}];",
        f"  casadi_int iw[{max(sz_iw, 1)}];",
        f"  casadi_real w[{max(sz_w, 1)}];",
    ]
    lines += [f"  arg[{i}] = in + {s.offset};" for i, s in enumerate(ins)]
    lines += [f"  res[{i}] = out + {s.offset};" for i, s in enumerate(outs)]
    lines += [f"  {name}(arg, res, iw, w, 0);", "}", ""]
    return "\n".join(lines)


def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _atomic_write(path: Path, data: bytes) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def compile_function(fn: Any, *, name: str | None = None, folder: Path | None = None) -> CompiledFunction:
    """Compile ``fn`` (a ``casadi.Function``) to a shared library, or load it from the cache.

    ``name``: the C name (default ``fn.name()``); ``folder``: the cache folder
    (default :func:`cache_dir`).  Raises ``RuntimeError`` with the compiler's
    message when compilation fails.
    """
    import casadi as ca

    name = name or fn.name()
    dense = _dense(fn, name)
    ins, outs = _slots(dense, "in"), _slots(dense, "out")
    folder = _writable(Path(folder) if folder is not None else cache_dir())
    cc = shlex.split(os.environ.get("CC", "gcc"))
    with tempfile.TemporaryDirectory(dir=folder, prefix="gen.") as tmp:
        gen = ca.CodeGenerator(f"{name}.c", {"casadi_real": "double", "with_header": False})
        gen.add(dense)
        src_path = Path(gen.generate(tmp + os.sep))
        source = src_path.read_text()
        key = hashlib.sha256(
            "\n".join([source, " ".join(cc + list(CFLAGS)), ca.__version__, "flat-v1"]).encode()
        ).hexdigest()
        symbol = f"pg_flat_{name}_{key[:12]}"
        lib = folder / f"{name}_{key[:24]}.so"
        meta = lib.with_suffix(".json")
        problem = _check_entry(lib, meta)
        if problem is None:
            os.utime(meta)  # recently used (pruning keeps it)
            return CompiledFunction(name, lib, symbol, ins, outs)
        if problem != "absent":
            warnings.warn(f"code-generation cache entry {lib.name} {problem}; rebuilding it", CacheWarning,
                          stacklevel=2)
        src_path.write_text(source + _wrapper(name, symbol, dense, ins, outs))
        built = Path(tmp) / "lib.so"
        cmd = [*cc, *CFLAGS, str(src_path), "-o", str(built), "-lm"]
        if shutil.which(cc[0]) is None:
            raise RuntimeError(f"no C compiler {cc[0]!r} found (set CC) to compile the CasADi function {name!r}")
        proc = subprocess.run(cmd, check=False, capture_output=True, text=True)
        if proc.returncode != 0:
            raise RuntimeError(f"compiling the CasADi function {name!r} failed: {proc.stderr.strip()[:2000]}")
        os.replace(built, lib)
        _atomic_write(meta, json.dumps({"sha256": _sha256(lib), "function": name, "symbol": symbol,
                                        "casadi": ca.__version__, "command": cmd[:len(cc) + len(CFLAGS)]},
                                       indent=1).encode())
    _prune(folder, MAX_ENTRIES)
    return CompiledFunction(name, lib, symbol, ins, outs)


def _prune(folder: Path, keep: int) -> None:
    """Remove the least recently used entries beyond ``keep`` (a loaded library stays mapped on POSIX)."""
    metas = sorted(folder.glob("*.json"), key=lambda p: p.stat().st_mtime, reverse=True)
    for meta in metas[keep:]:
        for p in (meta.with_suffix(".so"), meta):
            p.unlink(missing_ok=True)


def clear_cache(folder: Path | None = None) -> int:
    """Remove every entry of the code-generation cache; returns how many were removed."""
    folder = Path(folder) if folder is not None else cache_dir()
    if not folder.exists():
        return 0
    n = 0
    for meta in folder.glob("*.json"):
        meta.with_suffix(".so").unlink(missing_ok=True)
        meta.unlink(missing_ok=True)
        n += 1
    for lib in folder.glob("*.so"):  # a library whose metadata was lost
        lib.unlink(missing_ok=True)
    return n


def _writable(folder: Path) -> Path:
    """``folder`` (created), or a private temporary folder with a one-line warning when it cannot be written."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if os.access(folder, os.W_OK | os.X_OK):
            return folder
    except OSError:
        pass
    alt = Path(tempfile.gettempdir()) / f"paretogait-codegen-{os.getuid() if hasattr(os, 'getuid') else 'user'}"
    warnings.warn(f"code-generation cache folder {folder} is not writable; using {alt}", CacheWarning, stacklevel=3)
    alt.mkdir(mode=0o700, parents=True, exist_ok=True)
    return alt


def _check_entry(lib: Path, meta: Path) -> str | None:
    """``None`` when the entry is usable, else what is wrong with it (``"absent"`` when it does not exist)."""
    if not lib.exists() and not meta.exists():
        return "absent"
    try:
        info = json.loads(meta.read_text())
    except (OSError, ValueError):
        return "has no readable metadata"
    if not lib.exists():
        return "has no library"
    if _sha256(lib) != info.get("sha256"):
        return "is truncated or altered (checksum mismatch)"
    return None


# ---------------------------------------------------------------- calls from compiled code
def symbol_address(library: str | os.PathLike[str], symbol: str) -> int:
    """Address of ``symbol`` in a shared library (loaded and kept for the process)."""
    lib = _LIBS.get(str(library))
    if lib is None:
        lib = _LIBS[str(library)] = ctypes.CDLL(str(library))
    return ctypes.cast(getattr(lib, symbol), ctypes.c_void_p).value or 0


_LIBS: dict[str, ctypes.CDLL] = {}
_VOID2 = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)


from numba import config as _numba_config
from numba import njit

if _numba_config.DISABLE_JIT:

    _PY_FUNCS: dict[int, Any] = {}

    def _py_func(fptr: int) -> Any:
        f = _PY_FUNCS.get(int(fptr))
        if f is None:
            f = _PY_FUNCS[int(fptr)] = _VOID2(int(fptr))
        return f

    def call_ptr2(fptr: int, a: int, b: int) -> None:
        """Call the C function ``void f(void*, void*)`` at address ``fptr`` (ctypes: JIT disabled)."""
        _py_func(fptr)(int(a), int(b))

    def call_flat(fptr: int, x: np.ndarray, y: np.ndarray) -> None:
        """``f(x, y)`` for the flat-convention function at ``fptr`` (ctypes: JIT disabled)."""
        _py_func(fptr)(x.ctypes.data, y.ctypes.data)

else:
    from llvmlite import ir
    from numba import types
    from numba.extending import intrinsic

    @intrinsic
    def call_ptr2(typingctx: Any, fptr: Any, a: Any, b: Any) -> Any:
        """Call the C function ``void f(void*, void*)`` at address ``fptr`` (all three integers)."""
        if not all(isinstance(t, types.Integer) for t in (fptr, a, b)):
            return None
        sig = types.void(fptr, a, b)

        def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
            i8p = ir.IntType(8).as_pointer()
            fnty = ir.FunctionType(ir.VoidType(), [i8p, i8p])
            f = builder.inttoptr(args[0], fnty.as_pointer())
            builder.call(f, [builder.inttoptr(args[1], i8p), builder.inttoptr(args[2], i8p)])
            return context.get_dummy_value()

        return sig, codegen

    @njit(cache=True, inline="always")
    def call_flat(fptr: int, x: np.ndarray, y: np.ndarray) -> None:
        """``f(x, y)`` for the flat-convention function at ``fptr`` (contiguous float64 arrays)."""
        call_ptr2(fptr, x.ctypes.data, y.ctypes.data)


@njit(cache=True)
def _call_rows(fptr: int, X: np.ndarray, Y: np.ndarray) -> None:
    for k in range(X.shape[0]):
        call_flat(fptr, X[k], Y[k])
