"""A block-structured NLP whose derivatives are derived per block, not per graph.

A collocation NLP is the same small function applied at every mesh node (and
interval midpoint), plus a few global terms (symmetry, objectives).  Handing
CasADi one large SX graph makes ``nlpsol`` differentiate it as a whole: the
Jacobian and the Lagrangian Hessian of the full graph, their sparsity and
colouring, which took ~23 s at N = 50 and grew with N.  Here the NLP is given
as *families* of blocks instead:

* a family is one SX function ``c = fun(z, p)`` of a block's variables ``z``
  (global indices ``var[:, k]`` of block ``k``) whose outputs are *added* to
  constraint rows ``row[:, k]`` (several blocks may add to the same row: the
  defect of interval ``k`` is the sum of what nodes ``k`` and ``k + 1``
  contribute);
* the global part is an SX expression ``(f, g_global)`` of the full decision
  vector, turned into one more block of the variables it uses.

CasADi derives each family's Jacobian and Hessian once, for one block (an SX
function of some 70 variables), and evaluates it over the mesh with
``Function.map``; constant sparse matrices add the block values into the
NLP's ``g``, constraint Jacobian and upper-triangular Lagrangian Hessian.
:meth:`BlockNLP.functions` returns the MX NLP and the three derivative
functions in the form ``nlpsol``'s IPOPT interface takes (``grad_f``,
``jac_g``, ``hess_lag``), so that ``nlpsol`` computes no derivative itself.
The build is linear in N and evaluation keeps the sparse, per-node cost.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = ["BlockNLP", "Family"]


@dataclass
class Family:
    """``count`` blocks of the same function: ``g[row[:, k]] += fun(V[var[:, k]], p)``."""

    name: str
    fun: Any
    var: np.ndarray  # (nz, count) global variable indices of block k's inputs
    row: np.ndarray  # (nc, count) global constraint rows; -1: output not used
    objective: bool = False  # the global family: output 0 is f, the rest constraint rows
    compiled: bool = True  # compile its derivatives into the persistent cache (cache.py)


@dataclass
class BlockNLP:
    """Families of blocks over ``n_var`` variables, ``n_p`` parameters, ``n_g`` constraints."""

    n_var: int
    n_p: int
    n_g: int = 0
    families: list[Family] = field(default_factory=list)
    #: how each family's derivatives were obtained: "built" (CasADi, now) or "cache"
    sources: dict[str, str] = field(default_factory=dict)
    #: persistent-cache key of each compiled family (cache.block_key)
    keys: dict[str, str] = field(default_factory=dict)

    def rows(self, n: int) -> np.ndarray:
        """Allocate the next ``n`` constraint rows (in order)."""
        out = np.arange(self.n_g, self.n_g + n)
        self.n_g += n
        return out

    def add(self, name: str, fun: Any, var: np.ndarray, row: np.ndarray) -> None:
        """Family ``name``: ``g[row[:, k]] += fun(V[var[:, k]], p)`` for every block ``k``.

        A block may list a variable twice: its derivatives are summed onto the
        variable (the Hessian is ``S^T H S`` for the block's selection ``S``).
        """
        var = np.asarray(var, dtype=np.int64).reshape(fun.size1_in(0), -1, order="F")
        row = np.asarray(row, dtype=np.int64).reshape(fun.size1_out(0), -1, order="F")
        if var.shape[1] != row.shape[1]:
            raise ValueError(f"family {name}: {var.shape[1]} variable and {row.shape[1]} row blocks")
        self.families.append(Family(name, fun, var, row))

    def add_global(self, V: Any, p: Any, f: Any, g: Any, row: np.ndarray) -> None:
        """The global part: SX expressions ``f`` and ``g`` (rows ``row``) of ``V`` and ``p``."""
        import casadi as ca

        out = ca.vertcat(f, g)
        used = np.unique(ca.Function("used", [V, p], [out]).sparsity_jac(0, 0).get_col())
        z = ca.SX.sym("z", used.size)
        Vz = ca.SX.zeros(self.n_var)
        for j, i in enumerate(used):
            Vz[int(i)] = z[j]
        expr = ca.Function("global_full", [V, p], [out])(Vz, p)
        fun = ca.Function("global", [z, p], [expr], ["z", "p"], ["c"])
        rows = np.concatenate([[-1], np.asarray(row, dtype=np.int64).ravel()])
        fam = Family("global", fun, used.reshape(-1, 1), rows.reshape(-1, 1), objective=True,
                     compiled=False)
        self.families.append(fam)

    # ------------------------------------------------------------------ derivatives
    @staticmethod
    def _block_derivatives(fam: Family) -> dict[str, Any]:
        """One block's Jacobian and (full, symmetric) Lagrangian Hessian, as nonzero vectors."""
        import casadi as ca

        fun = fam.fun
        z = ca.SX.sym("z", fun.size1_in(0))
        p = ca.SX.sym("p", fun.size1_in(1))
        c = fun(z, p)
        lam = ca.SX.sym("lam", c.numel())  # for the global family lam[0] multiplies f
        g_part = c[1:] if fam.objective else c
        Jg = ca.jacobian(g_part, z)
        H, _ = ca.hessian(ca.dot(lam, c), z)
        Jsp, Hsp = Jg.sparsity(), H.sparsity()
        jr, jc = Jsp.get_triplet()
        hr, hc = Hsp.get_triplet()
        out = {
            "jac": ca.Function(f"{fam.name}_jac", [z, p], [Jg.nz[:]]),
            "jac_rows": np.asarray(jr, dtype=np.int64),
            "jac_cols": np.asarray(jc, dtype=np.int64),
            "hess": ca.Function(f"{fam.name}_hess", [z, p, lam], [H.nz[:]]),
            "hess_rows": np.asarray(hr, dtype=np.int64),
            "hess_cols": np.asarray(hc, dtype=np.int64),
        }
        if fam.objective:
            out["grad"] = ca.Function(f"{fam.name}_grad", [z, p],
                                      [c[0], ca.densify(ca.gradient(c[0], z))])
        return out

    def _derivatives(self, fam: Family) -> dict[str, Any]:
        """From the persistent cache (compiled) when there, else built (and compiled for next time)."""
        from . import cache

        if fam.compiled:
            self.keys[fam.name] = cache.block_key(fam.fun)
            d = cache.load(fam.fun)
            if d is not None:
                self.sources[fam.name] = "cache"
                return d
        d = self._block_derivatives(fam)
        self.sources[fam.name] = "built"
        if fam.compiled:
            cache.store(fam.fun, d)
        return d

    def functions(self) -> tuple[dict[str, Any], dict[str, Any]]:
        """The MX NLP ``{"x", "p", "f", "g"}`` and the ``nlpsol`` options with its derivatives."""
        import casadi as ca

        n, ng = self.n_var, self.n_g
        x = ca.MX.sym("x", n)
        p = ca.MX.sym("p", self.n_p)
        lam_f = ca.MX.sym("lam_f")
        lam_g = ca.MX.sym("lam_g", ng)
        lam_ext = ca.vertcat(lam_g, ca.MX.zeros(1, 1))  # row -1 reads 0
        G = _Sum(ng, 1)  # g of the NLP (differentiable: CasADi derives nlp_grad from it)
        G_fast = _Sum(ng, 1)  # the same values, compiled where cached (jac_g's g output)
        J = _Sum(ng, n)
        Hs = _Sum(n, n)
        f = grad = None
        for fam in self.families:
            d = self._derivatives(fam)
            nz, count = fam.var.shape
            Z = ca.reshape(x[fam.var.ravel(order="F").tolist()], nz, count)

            def mapped(fun: Any, count: int = count) -> Any:
                return fun if count == 1 else fun.map(count)

            rows = fam.row[1:] if fam.objective else fam.row  # (n_g_part, count)
            C = mapped(fam.fun)(Z, p)
            C_fast = mapped(d["fun"])(Z, p) if "fun" in d else C
            if fam.objective:
                f, gz = d["grad"](Z, p)
                grad = ca.densify(ca.MX(ca.Sparsity.triplet(n, 1, fam.var[:, 0].tolist(),
                                                            [0] * nz), gz))
                C, C_fast = C[1:], C_fast[1:]
            # g: output i of block k adds to row rows[i, k]
            G.add(ca.vec(C), rows.T.ravel(), np.zeros(rows.size, dtype=np.int64))
            G_fast.add(ca.vec(C_fast), rows.T.ravel(), np.zeros(rows.size, dtype=np.int64))
            # Jacobian: nonzero e of block k is (rows[jr[e], k], var[jc[e], k])
            jr, jc = d["jac_rows"], d["jac_cols"]
            if jr.size:
                J.add(ca.vec(mapped(d["jac"])(Z, p)), rows[jr].T.ravel(), fam.var[jc].T.ravel())
            # Hessian of lam . c: the upper triangle in global indices
            hr, hc = d["hess_rows"], d["hess_cols"]
            if hr.size:
                lam_idx = np.where(rows >= 0, rows, ng)
                LAM = ca.reshape(lam_ext[lam_idx.ravel(order="F").tolist()], rows.shape[0], count)
                if fam.objective:
                    LAM = ca.vertcat(lam_f, LAM)
                gi, gj = fam.var[hr].T.ravel(), fam.var[hc].T.ravel()
                Hs.add(ca.vec(mapped(d["hess"])(Z, p, LAM)), np.where(gi <= gj, gi, -1), gj)
        if f is None:
            raise ValueError("the NLP has no objective: call add_global")
        g = ca.densify(G.matrix())
        g_fast = ca.densify(G_fast.matrix())
        nlp = {"x": x, "p": p, "f": f, "g": g}
        opts = {
            "grad_f": ca.Function("nlp_grad_f", [x, p], [f, grad], ["x", "p"], ["f", "grad_f_x"]),
            "jac_g": ca.Function("nlp_jac_g", [x, p], [g_fast, J.matrix()], ["x", "p"],
                                 ["g", "jac_g_x"]),
            "hess_lag": ca.Function("nlp_hess_l", [x, p, lam_f, lam_g], [Hs.matrix()],
                                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]),
        }
        return nlp, opts


class _Sum:
    """A sparse ``nrow x ncol`` MX matrix whose entries sum mapped block values."""

    def __init__(self, nrow: int, ncol: int) -> None:
        self.nrow, self.ncol = nrow, ncol
        self.values: list[Any] = []
        self.r: list[np.ndarray] = []
        self.c: list[np.ndarray] = []

    def add(self, values: Any, r: np.ndarray, c: np.ndarray) -> None:
        """``values[e]`` adds to entry ``(r[e], c[e])``; entries with ``r[e] < 0`` are dropped."""
        self.values.append(values)
        self.r.append(np.asarray(r, dtype=np.int64))
        self.c.append(np.asarray(c, dtype=np.int64))

    def matrix(self) -> Any:
        import casadi as ca

        if not self.values:
            return ca.MX(self.nrow, self.ncol)
        r, c = np.concatenate(self.r), np.concatenate(self.c)
        src = np.flatnonzero(r >= 0)
        key = c[src] * self.nrow + r[src]  # column-major (CCS) order
        uniq, dst = np.unique(key, return_inverse=True)
        sp = ca.Sparsity.triplet(self.nrow, self.ncol, (uniq % self.nrow).tolist(),
                                 (uniq // self.nrow).tolist())
        A = ca.DM(ca.Sparsity.triplet(uniq.size, r.size, dst.tolist(), src.tolist()), 1.0)
        return ca.MX(sp, ca.mtimes(A, ca.vertcat(*self.values)))
