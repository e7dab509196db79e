"""CasADi Functions as compiled C, cached on disk, callable from Python and from Numba.

:func:`compile_function` turns a ``casadi.Function`` into machine code once:
CasADi generates its C (``Function.generate``), a small wrapper gives it the
flat calling convention ``void f(const double* in, double* out)`` (every
input, dense and column-major, one after the other in ``in``; the outputs
likewise in ``out``), and the system C compiler (``$CC``, default ``gcc``;
:data:`CFLAGS`, no fast-math, so that the results equal CasADi's own
evaluation to round-off) builds a shared library.

The library is cached in the project's one cache folder
(:mod:`paretogait.diskcache`: ``$PARETOGAIT_CACHE_DIR`` or
``$XDG_CACHE_HOME/paretogait``), sub-folder ``codegen``, keyed by the SHA-256
of the generated source, the compiler command and the CasADi version: a
changed model parameter or equation changes the source and so the entry.

The same mechanism serves every compiled CasADi code of the project
(:func:`generate_c`, :func:`compile_c`, :func:`publish`, :func:`open_entry`;
the collocation solver's cached node derivatives use it with ``-O1`` and a
background compile): an entry is ``<key>.so`` plus ``<key>.json`` (the
SHA-256 of the library, written last) and any files the caller adds
(``<key>.<suffix>``); an entry whose library is missing, truncated or
altered is removed and rebuilt with :func:`paretogait.diskcache.warn_corrupt`'s
one-line :class:`CacheWarning`, never trusted.  Writes are atomic (a
temporary file renamed into place), so concurrent workers can share the
folder; the folder's size limit (``PARETOGAIT_CACHE_MAX_MB``, least recently
used entries evicted) and ``paretogait cache info/clear`` cover these entries.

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

from paretogait import diskcache
from paretogait.diskcache import CacheWarning

__all__ = [
    "CFLAGS",
    "CacheWarning",
    "CompiledFunction",
    "cache_dir",
    "clear_cache",
    "compile_c",
    "compile_function",
    "content_key",
    "generate_c",
    "open_entry",
    "publish",
    "symbol_address",
]

#: Compiler flags (with ``$CC``); part of the cache key.  ``-freciprocal-math`` turns the generated
#: code's divisions by constants into multiplications (about 8 % faster for gait2d's forces, results
#: within a few ulp of CasADi's own evaluation); no ``-ffast-math`` (it would also assume finite values).
CFLAGS = ("-O3", "-fno-math-errno", "-freciprocal-math", "-fPIC", "-shared")


def cache_dir() -> Path:
    """The code-generation cache folder: ``codegen`` in :func:`paretogait.diskcache.cache_dir` (created on use)."""
    return diskcache.cache_dir() / "codegen"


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
        from paretogait._flatcall import _call_rows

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


# ---------------------------------------------------------------- the one cache mechanism
def content_key(*parts: str) -> str:
    """SHA-256 (hex) of ``parts`` (each followed by a NUL byte): the content address of an entry."""
    h = hashlib.sha256()
    for part in parts:
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()


def compiler() -> list[str]:
    """The C compiler command (``$CC``, default ``gcc``), split into words."""
    return shlex.split(os.environ.get("CC", "gcc")) or ["gcc"]


def generate_c(functions: list[Any], c_name: str, folder: Path, *, casadi_real: str = "double") -> Path:
    """CasADi's C for ``functions`` (one file ``<folder>/<c_name>.c``, no header); returns its path."""
    import casadi as ca

    gen = ca.CodeGenerator(f"{c_name}.c", {"casadi_real": casadi_real, "with_header": False})
    for f in functions:
        gen.add(f)
    return Path(gen.generate(str(folder) + os.sep))


def compile_c(c_file: Path, out: Path, cflags: tuple[str, ...] | list[str]) -> list[str]:
    """Compile ``c_file`` into the shared library ``out`` with ``$CC`` and ``cflags``; returns the command.

    Raises ``RuntimeError`` (one line) when there is no compiler or it fails.
    """
    cc = compiler()
    if shutil.which(cc[0]) is None:
        raise RuntimeError(f"no C compiler {cc[0]!r} found (set CC) to compile {Path(c_file).stem!r}")
    cmd = [*cc, *cflags, str(c_file), "-o", str(out), "-lm"]
    proc = subprocess.run(cmd, check=False, capture_output=True, text=True, stdin=subprocess.DEVNULL)
    if proc.returncode != 0 or not Path(out).is_file():
        msg = " ".join(proc.stderr.strip().split())[:2000]
        raise RuntimeError(f"compiling {Path(c_file).stem!r} failed: {msg}")
    return cmd


def publish(folder: Path, key: str, library: Path, meta: dict[str, Any],
            extra: dict[str, bytes] | None = None) -> Path:
    """Move the built ``library`` to ``<folder>/<key>.so``, write ``extra`` files and ``<key>.json`` last.

    ``<key>.json`` holds ``meta`` and the library's SHA-256 (what :func:`open_entry`
    checks).  Every write is atomic; afterwards the cache folder's size limit is
    enforced (least recently used entries evicted).  Returns the library's path.
    """
    folder = Path(folder)
    lib = folder / f"{key}.so"
    digest = _sha256(library)
    os.replace(library, lib)
    for suffix, data in (extra or {}).items():
        diskcache.write_atomic(folder / f"{key}.{suffix}", data)
    diskcache.write_atomic(folder / f"{key}.json",
                           json.dumps({**meta, "key": key, "sha256": digest}, indent=1).encode())
    root = diskcache.cache_dir()
    if folder.resolve().is_relative_to(root.resolve()) if root.exists() else False:
        diskcache.enforce_limit(root)
    return lib


def open_entry(folder: Path, key: str, *, need: tuple[str, ...] = ()) -> dict[str, Any] | None:
    """The metadata of entry ``key`` when it is whole, else ``None``.

    Absent: ``None`` silently.  Present but unusable (unreadable metadata, a
    library missing or failing its checksum, a missing ``need`` file): one
    :class:`CacheWarning`, the entry's files removed, ``None`` (the caller
    rebuilds).  A usable entry is marked as recently used.
    """
    folder = Path(folder)
    lib, meta_path = folder / f"{key}.so", folder / f"{key}.json"
    if not lib.exists() and not meta_path.exists():
        return None
    problem = None
    info: dict[str, Any] = {}
    try:
        info = json.loads(meta_path.read_text())
    except (OSError, ValueError):
        problem = "no readable metadata"
    if not isinstance(info, dict):
        info, problem = {}, "no readable metadata"
    if problem is None:
        if not lib.exists():
            problem = "no library"
        elif info.get("key") != key or _sha256(lib) != info.get("sha256"):
            problem = "truncated or altered: checksum mismatch"
        else:
            missing = [s for s in need if not (folder / f"{key}.{s}").is_file()]
            if missing:
                problem = f"missing {', '.join(missing)}"
    if problem is not None:
        diskcache.warn_corrupt(lib, problem)
        diskcache.remove_entry(key, folder)
        return None
    for p in (meta_path, lib, *(folder / f"{key}.{s}" for s in need)):
        diskcache.touch(p)
    return info


# ---------------------------------------------------------------- compiled functions
def compile_function(fn: Any, *, name: str | None = None, folder: Path | None = None,
                     cflags: tuple[str, ...] = CFLAGS) -> CompiledFunction:
    """Compile ``fn`` (a ``casadi.Function``) to a shared library, or load it from the cache.

    ``name``: the C name (default ``fn.name()``); ``folder``: the cache folder
    (default :func:`cache_dir`; a private temporary folder with
    ``PARETOGAIT_CACHE=off``); ``cflags``: the compiler flags (default
    :data:`CFLAGS`, part of the key).  Raises ``RuntimeError`` with the
    compiler's message when compilation fails.
    """
    import casadi as ca

    name = name or fn.name()
    dense = _dense(fn, name)
    ins, outs = _slots(dense, "in"), _slots(dense, "out")
    if folder is None and not diskcache.enabled():
        folder = _private_folder()
    folder = _writable(Path(folder) if folder is not None else cache_dir())
    cc = compiler()
    with tempfile.TemporaryDirectory(dir=folder, prefix=".gen.") as tmp:
        src_path = generate_c([dense], name, Path(tmp))
        source = src_path.read_text()
        digest = content_key(source, " ".join(cc + list(cflags)), ca.__version__, "flat-v1")
        symbol = f"pg_flat_{name}_{digest[:12]}"
        key = f"{name}_{digest[:24]}"
        if open_entry(folder, key) is not None:
            return CompiledFunction(name, folder / f"{key}.so", symbol, ins, outs)
        src_path.write_text(source + _wrapper(name, symbol, dense, ins, outs))
        built = Path(tmp) / "lib.so"
        try:
            cmd = compile_c(src_path, built, cflags)
        except RuntimeError as exc:
            raise RuntimeError(str(exc).replace(f"{name!r}", f"the CasADi function {name!r}", 1)) from None
        lib = publish(folder, key, built, {"function": name, "symbol": symbol, "casadi": ca.__version__,
                                           "command": cmd[: len(cc) + len(cflags)]})
    return CompiledFunction(name, lib, symbol, ins, outs)


def clear_cache(folder: Path | None = None) -> int:
    """Remove every entry of the code-generation cache; returns how many were removed."""
    folder = Path(folder) if folder is not None else cache_dir()
    n = len([k for k, files in diskcache.entries(folder).items() if any(f.suffix == ".so" for f in files)])
    diskcache.clear(folder)
    return n


def _private_folder() -> Path:
    return Path(tempfile.gettempdir()) / f"paretogait-codegen-{os.getuid() if hasattr(os, 'getuid') else 'user'}"


def _writable(folder: Path) -> Path:
    """``folder`` (created), or a private temporary folder with a one-line warning when it cannot be written."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        if os.access(folder, os.W_OK | os.X_OK):
            return folder
    except OSError:
        pass
    alt = _private_folder()
    warnings.warn(f"code-generation cache folder {folder} is not writable; using {alt}", CacheWarning, stacklevel=3)
    alt.mkdir(mode=0o700, parents=True, exist_ok=True)
    return alt


# ---------------------------------------------------------------- calls from compiled code
def symbol_address(library: str | os.PathLike[str], symbol: str) -> int:
    """Address of ``symbol`` in a shared library (loaded and kept for the process)."""
    lib = _LIBS.get(str(library))
    if lib is None:
        lib = _LIBS[str(library)] = ctypes.CDLL(str(library))
    return ctypes.cast(getattr(lib, symbol), ctypes.c_void_p).value or 0


_LIBS: dict[str, ctypes.CDLL] = {}
_VOID2 = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)


def __getattr__(name: str) -> Any:
    """``call_flat``, ``call_ptr2`` (Numba): imported on first use, so that code generation alone needs no Numba."""
    if name in ("call_flat", "call_ptr2", "_call_rows"):
        from paretogait import _flatcall

        return getattr(_flatcall, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
