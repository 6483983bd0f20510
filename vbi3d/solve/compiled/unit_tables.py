"""The units' step matrices, one table entry per distinct state (model and contact set):
the condensed matrices of (5.1)-(5.2) of docs/theory.md padded for the kernel
(docs/kernel.md, "Units and their step matrices", "Nonlinear contact laws").
"""

from __future__ import annotations

import numpy as np

from vbi3d.solve.contact_law import N_CORR, N_OBS, N_PAR
from vbi3d.solve.wheels import unit_law


class _Tables:
    """The step matrices of the distinct unit states (model and contact set), shared by all
    units in that state.  Dense: [K_hat^-1 M_ff  K_hat^-1 C_ff], S, H; sparse rows (padded
    CSR): [M_rf C_rf -B] over a unit's [vm, vc, hu] (offsets 0, nmax, 2 nmax).

    For the iteration, H and S are also kept as H_x, S_x over the unit's *rail state* x: the
    entries of [r, r', r''] that a non-zero column of H_k or S_k multiplies (x_idx: k w + b for
    input b of the unit, w inputs in all); with creep dampers on the lateral inputs only, x is
    r and the lateral r'."""

    def __init__(self, nmax, rmax, w, built=None, wmax=0, c1=0.0, owidth=1):
        self.nmax, self.rmax, self.w = nmax, rmax, w
        self.wmax, self.c1 = max(wmax, 1), c1  # nonlinear contacts: wheels, Newmark's c1
        self.owidth = max(owidth, 1)  # entries of a sparse observation row
        self.index = {}
        self.by_state = {}  # (model, contact set) -> entry: skips building and comparing
        self.entries = []
        # (model, contact set) -> (entry, key) built before, shared by the rebuilt tables
        self.built = {} if built is None else built

    def _zero(self):
        nmax, rmax = self.nmax, self.rmax
        return dict(Uc=np.zeros(nmax), KMC=np.zeros((nmax, 2 * nmax)), Gr=np.zeros(rmax),
                    Hm=np.zeros((3, rmax, rmax)),
                    x_idx=np.zeros(0, dtype=np.int64), Hx=np.zeros((rmax, 0)),
                    Sx=np.zeros((nmax, 0)), ph=[], **self._law_arrays(None))

    def _law_arrays(self, unit):
        """A state's nonlinear-contact matrices (:mod:`vbi3d.solve.wheels`), padded: D, E, Jo,
        the sparse observation rows (columns of [free, rail], weights), the wheels' constants,
        treads and groups."""
        nmax, rmax, wm, ow = self.nmax, self.rmax, self.wmax, self.owidth
        nc, no = N_CORR * wm, N_OBS * wm
        out = dict(l_nw=np.zeros(1, dtype=np.int64), l_D=np.zeros((nmax, nc)),
                   l_E=np.zeros((rmax, nc)), l_Jo=np.zeros((no, nc)),
                   l_oc=np.zeros((no, ow), dtype=np.int64), l_ou=np.zeros((no, ow)),
                   l_ov=np.zeros((no, ow)), l_par=np.zeros((wm, N_PAR)),
                   l_tread=np.zeros(wm, dtype=np.bool_),
                   l_blk=np.zeros(wm + 1, dtype=np.int64), l_nb=np.zeros(1, dtype=np.int64))
        lw = unit_law(unit, self.c1) if unit is not None and self.laws else None
        if lw is None:
            return out
        laws, D, E, Jo, tread, blocks = lw
        n, nr, nw = unit.model.n_dofs, unit.model.n_rail, laws.n_wheels
        out["l_nw"][0] = nw
        out["l_D"][:n, :N_CORR * nw] = D
        out["l_E"][:nr, :N_CORR * nw] = E
        out["l_Jo"][:N_OBS * nw, :N_CORR * nw] = Jo
        kw = laws.obs_width
        out["l_oc"][:N_OBS * nw, :kw] = laws.obs_cols
        out["l_ou"][:N_OBS * nw, :kw] = laws.obs_u
        out["l_ov"][:N_OBS * nw, :kw] = laws.obs_v
        out["l_par"][:nw] = laws.par
        out["l_tread"][:nw] = tread
        out["l_blk"][:len(blocks)] = blocks
        out["l_nb"][0] = len(blocks) - 1
        return out

    def add(self, unit) -> int:
        # within one system a unit's matrices follow from its model and contact set alone
        state = (id(unit.model), tuple(unit.open_mask))
        if state not in self.by_state:
            self.by_state[state] = self._add(unit)
        return self.by_state[state]

    def _add(self, unit) -> int:
        state = (id(unit.model), tuple(unit.open_mask))
        if state not in self.built:
            if len(self.built) >= 256:  # bounded: drop the older half
                for k in list(self.built)[:128]:
                    del self.built[k]
            self.built[state] = self._build(unit)
        e, key = self.built[state]
        if key not in self.index:
            self.index[key] = len(self.entries)
            self.entries.append(e)
        return self.index[key]

    def _build(self, unit):
        nmax, rmax = self.nmax, self.rmax
        n, nr = unit.model.n_dofs, unit.model.n_rail
        Sm = np.zeros((3, nmax, rmax))
        Hm = np.zeros((3, rmax, rmax))
        for k in range(3):
            Sm[k, :n, :nr] = unit.S[k]
            Hm[k, :nr, :nr] = unit.H[k]
        KMC = np.zeros((nmax, 2 * nmax))
        KMC[:n, :n] = unit.Kinv @ unit.Mff
        KMC[:n, nmax:nmax + n] = unit.Kinv @ unit.Cff
        used = (np.any(Hm != 0, axis=1) | np.any(Sm != 0, axis=1))[:, :nr]  # (3, nr)
        cols = [(int(k), int(b)) for k, b in zip(*np.nonzero(used), strict=True)]
        x_idx = np.array([k * self.w + b for k, b in cols], dtype=np.int64)
        Hx = np.array([Hm[k, :, b] for k, b in cols]).T.reshape(rmax, len(cols))
        Sx = np.array([Sm[k, :, b] for k, b in cols]).T.reshape(nmax, len(cols))
        Uc = _pad(unit.Kinv @ unit.g_f + unit.u_const, nmax)
        e = dict(Uc=Uc, KMC=KMC, Gr=_pad(unit.g_r, rmax), Hm=Hm, x_idx=x_idx, Hx=Hx,
                 Sx=Sx, ph=_csr([unit.Mrf, unit.Crf, -unit.B], [0, nmax, 2 * nmax]),
                 **self._law_arrays(unit))
        key = b"".join(v.tobytes() for name, v in e.items() if name != "ph")
        key += b"".join(repr(x.shape).encode() + x.tobytes() for x in e["ph"])
        return e, key

    def arrays(self) -> dict:
        E = self.entries or [self._zero()]  # (no units: the kernel still wants the arrays)
        out = {name: np.stack([e[name] for e in E]) for name in
               ("Uc", "KMC", "Gr", "Hm", "l_D", "l_E", "l_Jo", "l_oc", "l_ou", "l_ov",
                "l_par", "l_tread", "l_blk")}
        out["l_nw"] = np.concatenate([e["l_nw"] for e in E])
        out["l_nb"] = np.concatenate([e["l_nb"] for e in E])
        # rail-state width padded to a multiple of 8 (zero columns): no scalar remainder
        xw = max(8, (max(len(e["x_idx"]) for e in E) + 7) // 8 * 8)
        out["x_n"] = np.array([len(e["x_idx"]) for e in E], dtype=np.int64)
        out["x_idx"] = np.zeros((len(E), xw), dtype=np.int64)
        out["Hx"] = np.zeros((len(E), self.rmax, xw))
        out["Sx"] = np.zeros((len(E), self.nmax, xw))
        for t, e in enumerate(E):
            nx = len(e["x_idx"])
            out["x_idx"][t, :nx] = e["x_idx"]
            out["Hx"][t, :, :nx] = e["Hx"]
            out["Sx"][t, :, :nx] = e["Sx"]
        width = max([e["ph"][1].shape[1] for e in E if len(e["ph"])] + [1])
        nnz = np.zeros((len(E), self.rmax), dtype=np.int64)
        col = np.zeros((len(E), self.rmax, width), dtype=np.int64)
        val = np.zeros((len(E), self.rmax, width))
        for t, e in enumerate(E):
            if not len(e["ph"]):  # the placeholder entry
                continue
            e_nnz, e_col, e_val = e["ph"]
            nr, nw = e_col.shape
            nnz[t, :nr] = e_nnz
            col[t, :nr, :nw] = e_col
            val[t, :nr, :nw] = e_val
        out["ph_nnz"], out["ph_col"], out["ph_val"] = nnz, col, val
        return out


def _pad(v, n):
    out = np.zeros(n)
    out[: len(v)] = v
    return out


def _csr(blocks, offsets):
    """The non-zeros of the rows of [A_0 A_1 ...], block k's columns shifted by offsets[k]:
    (nnz per row, columns, values), the last two padded to the widest row, columns ascending.
    Vectorised: a rough-track run packs a new contact state at every wheel lift."""
    n_rows = blocks[0].shape[0]
    found = [(np.nonzero(A), A, off) for A, off in zip(blocks, offsets, strict=True)]
    r = np.concatenate([rc[0] for rc, _, _ in found]).astype(np.int64)
    c = np.concatenate([rc[1] + off for rc, _, off in found]).astype(np.int64)
    v = np.concatenate([A[rc] for rc, A, _ in found])
    order = np.lexsort((c, r))
    r, c, v = r[order], c[order], v[order]
    nnz = np.bincount(r, minlength=n_rows).astype(np.int64)
    width = max(int(nnz.max()) if n_rows else 0, 1)
    pos = np.arange(len(r)) - np.repeat(np.cumsum(nnz) - nnz, nnz)
    col = np.zeros((n_rows, width), dtype=np.int64)
    val = np.zeros((n_rows, width))
    col[r, pos], val[r, pos] = c, v
    return nnz, col, val

