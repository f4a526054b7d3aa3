"""Lumped mass–spring–damper networks and the linear systems they define.

A :class:`Network` has generalised coordinates (a wheel's heave, a body's pitch, ...) each with an
inertia (kg or kg·m²), road inputs (prescribed displacements, m), and springs and dampers between
*points*. A point is a linear combination of coordinates and inputs, so a rigid body's corner
(``z − a·θ + b·φ``) is a point just like a wheel centre. The quarter car and the whole vehicle are
different networks built with the same code.

Every parameter may be an array over a batch of designs; all matrices then carry the batch shape
in front, ``(..., n, n)``. Two equivalent views are produced:

* :meth:`mounttune.Network.state_space` — ``ẋ = A x + B u``, ``y = C x + D u`` with the *road velocity* u as
  input. The position states are the deviations ``q − G x0`` from the quasi-static position
  ``G x0 = K⁻¹ K_in x0`` (for a quarter car: every mass relative to the road), so the system is
  asymptotically stable and its H2 norm is finite for every relative output. Under white road
  velocity (ISO 8608 with w = 2) an RMS is then an H2 norm.
* :meth:`mounttune.Network.transfer` — the same outputs as ratios of polynomials in s, formed by cofactor
  expansion with structural zeros tracked (``mounttune.models.polynomials``). This is the fast exact
  path for small networks (n ≤ 5 coordinates).

Sign conventions: displacements and forces are positive upwards; the force of a link is
``k·(a − b)`` or ``c·(ȧ − ḃ)``, i.e. the tension-positive force that the link exerts on point b.

Inerters and massless nodes (for mount networks, ``mounttune.models.mounts``): an inerter of
inertance b (kg) between two coordinates exerts ``b·(ä − b̈)``; it adds ``b·t tᵀ`` to M (off-diagonal
terms included) and ``b·s²`` terms to the impedance matrix ``Z(s) = M s² + C s + K``. A coordinate
given the inertia ``0`` (a Python or NumPy scalar zero) with no inerter on it is a *massless node*:
its row of M is structurally zero, so its equation is first order (``C_z q̇ + K_z q = …``, a
spring and a damper in series), and the state space keeps its position as a first-order state
(:meth:`mounttune.Network.state_space`); the transfer polynomials simply have no s² term in its row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Iterator, Literal, Mapping, Sequence, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .linalg import batched_solve, broadcast_shape, stable_matrix
from .polynomials import Poly, adjugate_columns, determinant
from .straightline import Program, Tape, Workspace

__all__ = ["Link", "Network", "Output", "PointLike", "StateSpace", "steady_state_only", "Term", "Transfer", "transfer_structure", "TransferStructure", "Value"]

PointLike = Union[str, Mapping[str, float]]
Value = Union[float, NDArray[np.float64]]


def _point(p: PointLike) -> dict[str, float]:
    return {p: 1.0} if isinstance(p, str) else dict(p)


@dataclass(frozen=True)
class Link:
    """A spring (N/m), damper (N·s/m) or inerter (kg) between two points.

    ``force = value·(a − b)``, ``value·(ȧ − ḃ)`` or ``value·(ä − b̈)`` respectively.
    """

    name: str
    kind: Literal["spring", "damper", "inerter"]
    a: Mapping[str, float]
    b: Mapping[str, float]
    value: Value


@dataclass(frozen=True)
class Term:
    """``coef × d^order/dt^order (point)``; order 0 displacement, 1 velocity, 2 acceleration.

    Attributes
    ----------
    point : mapping of str to float
        The point: coefficients of coordinates and road inputs, e.g. ``{"x2": 1.0, "x1": -1.0}``
        for the travel x2 − x1 (a displacement in m, an angle in rad for a rotation).
    order : int
        Time derivative taken of the point: 0, 1 or 2 (a higher order is refused when the output
        matrices are formed).
    coef : float or array (...)
        Factor in SI units (e.g. a stiffness in N/m turns a deflection into a force); an array is
        over a batch of designs. Default 1.0.

    Examples
    --------
    >>> from mounttune import Term
    >>> Term({"x2": 1.0}, 2)  # the acceleration of coordinate x2 (m/s²)
    Term(point={'x2': 1.0}, order=2, coef=1.0)
    """

    point: Mapping[str, float]
    order: int
    coef: Value = 1.0


@dataclass(frozen=True)
class Output:
    """A named linear output of the network, in SI units (``unit`` is for display only).

    The output is the sum of its terms.

    Attributes
    ----------
    name : str
        The output's name (a key of ``mounttune.units.QUANTITIES`` for the built-in models).
    unit : str
        Its SI unit, for display.
    terms : tuple of Term
        The terms summed.
    description : str
        One line for tables (default empty).

    Examples
    --------
    >>> from mounttune import Output, Term
    >>> travel = Output("suspension_travel", "m", (Term({"x2": 1.0, "x1": -1.0}, 0),), "body − wheel")
    >>> travel.name, travel.unit, len(travel.terms)
    ('suspension_travel', 'm', 1)
    """

    name: str
    unit: str
    terms: tuple[Term, ...]
    description: str = ""


@dataclass
class Network:
    """Builder of a linear mass–spring–damper network. See the module docstring.

    Build it with :meth:`coordinate`, :meth:`spring`, :meth:`damper` and :meth:`inerter` (each
    returns the network, so calls chain), then form :meth:`state_space` or :meth:`transfer` for a
    list of :class:`Output`.

    Attributes
    ----------
    coordinates : dict of str to float or array (...)
        Generalised coordinates and their inertias (kg for heave, kg·m² for rotations); a scalar 0
        marks a massless node. Arrays are over a batch of designs.
    inputs : tuple of str
        Names of the road inputs (prescribed displacements, m); default ``("road",)``.
    links : list of Link
        Springs (N/m), dampers (N·s/m) and inerters (kg) between points, values scalars or arrays
        over the batch.

    Examples
    --------
    One mass (100 kg) on a spring (10 kN/m) and a damper (200 N·s/m) over the road:

    >>> from mounttune import Network, Output, Term
    >>> net = Network().coordinate("x", 100.0).spring("k", "x", "road", 1e4).damper("c", "x", "road", 200.0)
    >>> deflection = Output("deflection", "m", (Term({"x": 1.0, "road": -1.0}, 0),))
    >>> ss = net.state_space([deflection])
    >>> ss.A
    array([[   0.,    1.],
           [-100.,   -2.]])
    >>> net.transfer([deflection]).den.dense()  # 100 s² + 200 s + 10000
    array([10000.,   200.,   100.])
    """

    coordinates: dict[str, Value] = field(default_factory=dict)
    inputs: tuple[str, ...] = ("road",)
    links: list[Link] = field(default_factory=list)

    # ----- building -------------------------------------------------------------------------
    def coordinate(self, name: str, inertia: Value) -> "Network":
        """Add a generalised coordinate with its inertia (kg for heave, kg·m² for rotations)."""
        if name in self.coordinates or name in self.inputs:
            raise ValueError(f"duplicate coordinate {name!r}")
        self.coordinates[name] = inertia
        return self

    def spring(self, name: str, a: PointLike, b: PointLike, k: Value) -> "Network":
        """Add a spring ``name`` of stiffness ``k`` (N/m) between points ``a`` and ``b``; returns the network."""
        self.links.append(Link(name, "spring", _point(a), _point(b), k))
        return self

    def damper(self, name: str, a: PointLike, b: PointLike, c: Value) -> "Network":
        """Add a damper ``name`` of coefficient ``c`` (N·s/m) between points ``a`` and ``b``; returns the network."""
        self.links.append(Link(name, "damper", _point(a), _point(b), c))
        return self

    def inerter(self, name: str, a: PointLike, b: PointLike, b_value: Value) -> "Network":
        """An inerter of inertance ``b_value`` (kg) between two points of coordinates only.

        A road input on an inerter would need road acceleration as an input; it is refused.
        """
        pa, pb = _point(a), _point(b)
        if any(key in self.inputs for key in (*pa, *pb)):
            raise ValueError(f"inerter {name!r}: an inerter on a road input is not supported")
        self.links.append(Link(name, "inerter", pa, pb, b_value))
        return self

    def massless(self) -> list[str]:
        """Coordinates with structurally zero inertia (scalar 0) and no inerter on them."""
        on_inerter = {key for lk in self.links if lk.kind == "inerter" for key in (*lk.a, *lk.b)}
        return [q for q, m in self.coordinates.items() if _is_zero(m) and q not in on_inerter]

    def link(self, name: str) -> Link:
        """The spring, damper or inerter named ``name`` (KeyError if none)."""
        for lk in self.links:
            if lk.name == name:
                return lk
        raise KeyError(name)

    def link_force(self, name: str, unit: str = "N", description: str = "") -> Output:
        """Output: the force of link ``name`` (positive in tension a above b)."""
        lk = self.link(name)
        order = {"spring": 0, "damper": 1, "inerter": 2}[lk.kind]
        rel = dict(lk.a)
        for key, v in lk.b.items():
            rel[key] = rel.get(key, 0.0) - v
        return Output(name, unit, (Term(rel, order, lk.value),), description)

    # ----- matrices -------------------------------------------------------------------------
    @property
    def names(self) -> list[str]:
        """Names of the generalised coordinates, in order."""
        return list(self.coordinates)

    def batch_shape(self) -> tuple[int, ...]:
        """The broadcast shape of every inertia and link value (the batch of designs; () for one)."""
        return broadcast_shape([*self.coordinates.values(), *(lk.value for lk in self.links)])

    def _vectors(self, point: Mapping[str, float]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        idx = {n: i for i, n in enumerate(self.coordinates)}
        t = np.zeros(len(idx))
        e = np.zeros(len(self.inputs))
        for key, v in point.items():
            if key in idx:
                t[idx[key]] += v
            elif key in self.inputs:
                e[self.inputs.index(key)] += v
            else:
                raise KeyError(f"unknown coordinate or input {key!r}")
        return t, e

    def matrices(self) -> dict[str, NDArray[np.float64]]:
        """``M, C, K`` (…, n, n) and ``K_in, C_in`` (…, n, r): ``M q̈ + C q̇ + K q = K_in x0 + C_in ẋ0``."""
        shape = self.batch_shape()
        n, r = len(self.coordinates), len(self.inputs)
        mats = {
            "M": np.zeros(shape + (n, n)),
            "C": np.zeros(shape + (n, n)),
            "K": np.zeros(shape + (n, n)),
            "K_in": np.zeros(shape + (n, r)),
            "C_in": np.zeros(shape + (n, r)),
        }
        for i, m in enumerate(self.coordinates.values()):
            mats["M"][..., i, i] = m
        with np.errstate(all="ignore"):  # an inf value gives NaN entries: NaN for that design only
            for lk in self.links:
                ta, ea = self._vectors(lk.a)
                tb, eb = self._vectors(lk.b)
                t, e = ta - tb, ea - eb
                v = np.asarray(lk.value, dtype=float)[..., None, None]
                if lk.kind == "inerter":  # no road input on an inerter (refused when built)
                    mats["M"] += v * np.outer(t, t)
                    continue
                key, key_in = ("K", "K_in") if lk.kind == "spring" else ("C", "C_in")
                mats[key] += v * np.outer(t, t)
                mats[key_in] -= v * np.outer(t, e)
        return mats

    def quasi_static_gain(self) -> NDArray[np.float64]:
        """G = K⁻¹ K_in (…, n, r): the coordinates' static following of the road inputs.

        NaN for a design whose stiffness matrix is singular or not finite (the others unaffected).
        """
        mats = self.matrices()
        return np.asarray(batched_solve(mats["K"], mats["K_in"]), dtype=np.float64)

    def first_design(self, index: int = 0) -> "Network":
        """The same network with every parameter taken from design ``index`` of the flattened batch."""
        shape = self.batch_shape()

        def pick(v: Value) -> float:
            return float(np.broadcast_to(np.asarray(v, dtype=float), shape).ravel()[index])

        net = Network({q: pick(m) for q, m in self.coordinates.items()}, self.inputs)
        net.links = [Link(lk.name, lk.kind, lk.a, lk.b, pick(lk.value)) for lk in self.links]
        return net

    def representative_design(self, tries: int = 16) -> "Network":
        """One design of the batch that shows the topology: among the first ``tries`` designs whose
        inertias and link values are all finite and > 0, the first with a regular stiffness matrix
        (a finite quasi-static gain); failing that, the topology with every inertia and link value
        set to 1."""
        shape = self.batch_shape()
        good = np.ones(shape, dtype=bool)
        with np.errstate(invalid="ignore"):
            for v in list(self.coordinates.values()) + [lk.value for lk in self.links]:
                arr = np.asarray(v, dtype=float)
                good &= np.broadcast_to(np.isfinite(arr) & (arr > 0), shape)
        for i in np.flatnonzero(good.ravel())[:tries]:
            net = self.first_design(int(i))
            if np.all(np.isfinite(net.quasi_static_gain())):
                return net
        net = Network({q: 1.0 for q in self.coordinates}, self.inputs)
        net.links = [Link(lk.name, lk.kind, lk.a, lk.b, 1.0) for lk in self.links]
        return net

    def stationary_flags(self, outputs: Sequence[Output]) -> list[bool]:
        """Per output: True if it has finite variance under white road velocity.

        That holds for relative quantities: the order-0 part of the output must vanish when the
        network follows the road quasi-statically (DC gain zero). The topology, not the parameter
        values, decides it, so it is decided once per topology (cached, ``_structure``) on the
        topology's *generic design*, every inertia, link value and output coefficient set to a
        fixed value in [1, 2) (``_generic_flags``): no design of the batch, singular, NaN or
        unstable, can change the answer for the others, and the check costs nothing per call.
        """
        if not outputs:
            return []
        structure, _ = _structure(self, outputs, None)
        return list(structure.stationary)

    def _generic_flags(self, outputs: Sequence[Output]) -> list[bool]:
        """:meth:`stationary_flags` computed on this network (scalar values, the generic design)."""
        net = self
        springless = net.springless()
        free = np.zeros(len(net.coordinates), dtype=bool)
        with np.errstate(all="ignore"):
            if springless:  # their rows of K are zero: the gain of the stiff ones (their positions are no outputs)
                ri, _, _ = net._reduced_sets()
                free[:] = True
                free[ri] = False
                g = np.zeros((len(net.coordinates), len(net.inputs)))
                g[ri] = net._stiff_gain()
            else:
                g = net.quasi_static_gain()
        flags = []
        for out in outputs:
            res = np.zeros(len(self.inputs))
            scale = 0.0
            for term in out.terms:
                if term.order == 0:
                    t, e = self._vectors(term.point)
                    if np.any(t[free] != 0):
                        res += np.inf
                        continue
                    coef = float(np.ravel(np.asarray(term.coef, dtype=float))[0])
                    res += coef * (t @ g + e)
                    scale += abs(coef) * (np.abs(t).sum() + np.abs(e).sum())
            flags.append(bool(np.all(np.abs(res) <= 1e-9 * max(scale, 1e-300))))
        return flags

    # ----- state space ----------------------------------------------------------------------
    def state_space(self, outputs: Sequence[Output]) -> "StateSpace":
        """State-space model with road-velocity inputs; see the module docstring.

        Outputs that are not relative quantities (absolute displacements) cannot be written with
        road velocity as input: their rows are NaN. A network with massless nodes or springless
        coordinates is reduced by ``_state_space_reduced``.
        """
        if self.massless() or self.springless():
            return self._state_space_reduced(outputs)
        mats = self.matrices()
        shape = self.batch_shape()
        n, r = len(self.coordinates), len(self.inputs)
        # one solve with M for K, C and C_in, one with K for the quasi-static gain; a design with a
        # singular or non-finite M or K gets NaN matrices, the others are unaffected
        mk = batched_solve(mats["M"], np.concatenate([mats["K"], mats["C"], mats["C_in"]], axis=-1))
        g = batched_solve(mats["K"], mats["K_in"])
        with np.errstate(all="ignore"):
            a = np.zeros(shape + (2 * n, 2 * n))
            a[..., :n, n:] = np.eye(n)
            a[..., n:, :n] = -mk[..., :n]
            a[..., n:, n:] = -mk[..., n : 2 * n]
            b = np.zeros(shape + (2 * n, r))
            b[..., :n, :] = -g
            b[..., n:, :] = mk[..., 2 * n :]
            bad = ~(np.all(np.isfinite(a), axis=(-2, -1)) & np.all(np.isfinite(b), axis=(-2, -1)))
            a[bad] = np.nan
            b[bad] = np.nan
            c, d, _ = self.output_matrices(outputs, a, b)
            for row, ok in enumerate(self.stationary_flags(outputs)):
                if not ok:
                    c[..., row, :] = np.nan
                    d[..., row, :] = np.nan
        states = [f"{q}-static" for q in self.coordinates] + [f"d{q}/dt" for q in self.coordinates]
        return StateSpace(a, b, c, d, tuple(states), tuple(self.inputs), tuple(o.name for o in outputs))

    def output_matrices(
        self, outputs: Sequence[Output], a: NDArray[np.float64], b: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``y = C x + D u + E x0`` for the states of :meth:`state_space` with matrices ``a, b``.

        ``E`` is the output's static part, ``Σ coef·(t·G + e)`` over its displacement terms: zero for
        the relative (stationary) outputs, nonzero for absolute ones such as a body's pitch angle,
        which a time simulation can still report because it knows the road displacement x0.
        Shapes: C (..., p, 2n); D, E (..., p, r).
        """
        if self.massless() or self.springless():
            return self._output_matrices_reduced(outputs, a, b)
        n, r, p = len(self.coordinates), len(self.inputs), len(outputs)
        shape = a.shape[:-2]
        g = -b[..., :n, :]  # the quasi-static gain G: state_space stores B[:n] = −G
        c = np.zeros(shape + (p, 2 * n))
        d = np.zeros(shape + (p, r))
        e = np.zeros(shape + (p, r))
        for row, out in enumerate(outputs):
            for term in out.terms:
                tq, te = self._vectors(term.point)
                coef = np.asarray(term.coef, dtype=float)[..., None]
                if term.order == 0:
                    c[..., row, :n] += coef * tq
                    e[..., row, :] += coef * (tq @ g + te)
                elif term.order == 1:
                    c[..., row, n:] += coef * tq
                    d[..., row, :] += coef * te
                elif term.order == 2:
                    if np.any(te != 0):
                        raise ValueError(f"output {out.name!r}: road acceleration is not an output")
                    c[..., row, :] += coef * (tq @ a[..., n:, :])
                    d[..., row, :] += coef * (tq @ b[..., n:, :])
                else:
                    raise ValueError(f"output {out.name!r}: derivative order {term.order} > 2")
        return c, d, e

    # ----- transfer polynomials -------------------------------------------------------------
    def transfer(
        self, outputs: Sequence[Output], road: str | None = None, stationary: Mapping[str, bool] | None = None
    ) -> "Transfer":
        """Outputs over road displacement as polynomial ratios ``P_y(s)/Δ(s)`` (single road input).

        Parameters
        ----------
        outputs : the outputs to form.
        road : the road input (default the first).
        stationary : per output name, whether it has finite variance under white road velocity;
            by default computed by :meth:`stationary_flags`. Give it when the parameter values are
            symbolic (casadi), taken from a numeric design of the same topology.

        Notes
        -----
        The cofactor expansion (``_transfer``) depends only on the topology: it is recorded once
        per topology as a straight-line program (``mounttune.models.straightline``, cached by
        ``_structure``) and replayed on the parameter values, bit for bit the same arithmetic.
        """
        structure, values = _structure(self, outputs, road)
        with np.errstate(all="ignore"):  # NaN/inf parameters stay NaN/inf for their design, silently
            den, nums = structure.polynomials(values)
        if stationary is None:
            flags = dict(zip((o.name for o in outputs), structure.stationary))
        else:
            flags = {o.name: bool(stationary[o.name]) for o in outputs}
        return Transfer(Poly(den), {o.name: Poly(c) for o, c in zip(outputs, nums)}, flags, {o.name: o.unit for o in outputs})

    def transfer_chunks(
        self, outputs: Sequence[Output], chunk: int, road: str | None = None, buffered: bool = False
    ) -> tuple[tuple[int, ...], Iterator[tuple[slice, "Transfer"]]]:
        """:meth:`transfer` of the batch flattened, ``chunk`` designs at a time (numeric values).

        Returns ``(batch, chunks)``: the batch shape (the broadcast shape of every inertia, link
        value and output coefficient) and an iterator of ``(sl, transfer)``, ``sl`` a slice of the
        flattened batch and ``transfer`` that of its designs (one Transfer with scalar or
        broadcast coefficients when the batch has at most ``chunk`` designs and at most one axis;
        with scalar coefficients for a batch of one design).
        The topology's work is done once; a chunk costs the replay of the recorded arithmetic on
        its values. With ``buffered`` the replay writes into rows allocated once for the whole
        batch (``mounttune.models.straightline.Tape.compile``): each chunk's
        coefficient arrays are then valid only until the next chunk is drawn.
        """
        structure, values = _structure(self, outputs, road)
        return structure.chunks(values, [o.name for o in outputs], {o.name: o.unit for o in outputs}, chunk, buffered)

    def _transfer(
        self, outputs: Sequence[Output], road: str | None = None, stationary: Mapping[str, bool] | None = None
    ) -> "Transfer":
        road = road or self.inputs[0]
        col = self.inputs.index(road)
        names = self.names
        n = len(names)
        zero = Poly.zero()
        z: list[list[Poly]] = [[zero] * n for _ in range(n)]
        f: list[Poly] = [zero] * n

        def add(i: int, j: int, p: Poly) -> None:
            z[i][j] = z[i][j] + p

        massless, springless = set(self.massless()), set(self.springless())
        for i, (q, m) in enumerate(self.coordinates.items()):
            if q not in massless:  # a massless node's row has no s² term (structural zero)
                add(i, i, Poly((None, None, m)))
        for lk in self.links:
            ta, ea = self._vectors(lk.a)
            tb, eb = self._vectors(lk.b)
            t, e = ta - tb, ea - eb
            power = {"spring": 0, "damper": 1, "inerter": 2}[lk.kind]
            nz = [int(i) for i in np.flatnonzero(t)]
            for i in nz:
                for j in nz:
                    add(i, j, Poly((None,) * power + (lk.value * (t[i] * t[j]),)))
                if e[col] != 0:
                    f[i] = f[i] + Poly((None,) * power + (lk.value * (-t[i] * e[col]),))
        for i, q in enumerate(names):
            if q in springless:  # every entry of its row has the factor s: divide it out
                z[i] = [p.shift(-1) for p in z[i]]
                f[i] = f[i].shift(-1)
        det = determinant(z)
        forced = [j for j in range(n) if f[j].c]
        adj = adjugate_columns(z, forced)
        response = [Poly.zero() for _ in range(n)]  # adj(Z)·F: Δ·X/x0 per coordinate
        for i in range(n):
            for j in forced:
                response[i] = response[i] + adj[i][j] * f[j]
        nums: dict[str, Poly] = {}
        if stationary is None:
            stationary = dict(zip((o.name for o in outputs), self.stationary_flags(outputs)))
        else:
            stationary = {o.name: bool(stationary[o.name]) for o in outputs}
        for out in outputs:
            p = Poly.zero()
            for term in out.terms:
                t, e = self._vectors(term.point)
                body = Poly.zero()
                for i in (int(i) for i in np.flatnonzero(t)):
                    body = body + response[i].scale(float(t[i]))
                if e[col] != 0:
                    body = body + det.scale(float(e[col]))
                p = p + body.scale(term.coef).shift(term.order)
            nums[out.name] = p
        units = {o.name: o.unit for o in outputs}
        return Transfer(det, nums, stationary, units)


    # ----- massless nodes and springless coordinates ------------------------------------------
    def springless(self) -> list[str]:
        """Coordinates that no spring touches (their position does not matter, only their velocity).

        Such a coordinate needs inertia (its own or an inerter's): the joint of a damper and an
        inerter in series is one. Its equation ``Σ (m s² + c s)·X = …`` has the factor s, which
        :meth:`transfer` divides out; :meth:`state_space` keeps only its velocity as a state.
        """
        stiff = {key for lk in self.links if lk.kind == "spring" for key, v in {**lk.a, **lk.b}.items() if v != 0}
        return [q for q in self.coordinates if q not in stiff]

    def _reduced_sets(self) -> tuple[list[int], list[int], list[int]]:
        """Indices (stiff r, with inertia a, massless z) for ``_state_space_reduced``."""
        names = self.names
        zset, wset = set(self.massless()), set(self.springless())
        both = sorted(zset & wset)
        if both:
            raise ValueError(f"coordinate {both[0]!r} has neither inertia nor a spring: its motion is undetermined")
        r = [i for i, q in enumerate(names) if q not in wset]
        a = [i for i, q in enumerate(names) if q not in zset]
        z = [i for i, q in enumerate(names) if q in zset]
        return r, a, z

    def _stiff_gain(self, mats: Mapping[str, NDArray[np.float64]] | None = None) -> NDArray[np.float64]:
        """The quasi-static gain of the stiff coordinates, ``G_r = K_rr⁻¹ K_in,r`` (…, n_r, r)."""
        mats = mats if mats is not None else self.matrices()
        ri, _, _ = self._reduced_sets()
        k = mats["K"][..., ri, :][..., :, ri]
        return batched_solve(k, mats["K_in"][..., ri, :])

    def _state_space_reduced(self, outputs: Sequence[Output]) -> "StateSpace":
        """State space of a network with massless nodes z and/or springless coordinates w.

        Positions are kept for the stiff coordinates r (deviations ``p_r = q_r − G_r x0``, with
        ``G_r = K_rr⁻¹ K_in,r``), velocities for the coordinates with inertia a. A massless node's
        row of ``M q̈ + C q̇ + K q = K_in x0 + C_in ẋ0`` gives its velocity algebraically,
        ``v_z = C_zz⁻¹(−K_zr p_r − C_za v_a + C_in,z u)`` (each node needs a damper), so its position
        is a first-order state; a springless coordinate's position is not a state at all. With
        ``v = S X + T u``, ``X = [p_r, v_a]``, u = ẋ0:
        ``ṗ_r = S_r X + (T_r − G_r) u`` and ``M_aa v̇_a = −(K_ar·[I 0] + C_a S) X + (C_in,a − C_a T) u``.
        With no massless or springless coordinate this is exactly :meth:`state_space`'s system.
        Designs where C_zz, M_aa or K_rr is singular get NaN matrices (no exception).
        """
        mats = self.matrices()
        shape = self.batch_shape()
        names = self.names
        n, r = len(names), len(self.inputs)
        ri, ai, zi = self._reduced_sets()
        nr, na = len(ri), len(ai)
        m, c, k = mats["M"], mats["C"], mats["K"]
        g = self._stiff_gain(mats)
        s_mat = np.zeros(shape + (n, nr + na))
        t_mat = np.zeros(shape + (n, r))
        for col, i in enumerate(ai):
            s_mat[..., i, nr + col] = 1.0
        if zi:
            czz = c[..., zi, :][..., :, zi]
            rhs = np.concatenate([-k[..., zi, :][..., :, ri], -c[..., zi, :][..., :, ai], mats["C_in"][..., zi, :]], axis=-1)
            sol = batched_solve(czz, rhs)  # [P_z | Q_z | R_z]
            s_mat[..., zi, :] = sol[..., :, : nr + na]
            t_mat[..., zi, :] = sol[..., :, nr + na :]
        c_a = c[..., ai, :]
        k_full = np.zeros(shape + (na, nr + na))
        k_full[..., :, :nr] = k[..., ai, :][..., :, ri]
        m_aa = m[..., ai, :][..., :, ai]
        acc = batched_solve(m_aa, np.concatenate([-(k_full + c_a @ s_mat), mats["C_in"][..., ai, :] - c_a @ t_mat], axis=-1))
        a = np.concatenate([s_mat[..., ri, :], acc[..., :, : nr + na]], axis=-2)
        b = np.concatenate([t_mat[..., ri, :] - g, acc[..., :, nr + na :]], axis=-2)
        cc, d, _ = self._output_matrices_reduced(outputs, a, b, g)
        for row, ok in enumerate(self.stationary_flags(outputs)):
            if not ok:
                cc[..., row, :] = np.nan
                d[..., row, :] = np.nan
        states = [f"{names[i]}-static" for i in ri] + [f"d{names[i]}/dt" for i in ai]
        return StateSpace(a, b, cc, d, tuple(states), tuple(self.inputs), tuple(o.name for o in outputs))

    def _output_matrices_reduced(
        self,
        outputs: Sequence[Output],
        a: NDArray[np.float64],
        b: NDArray[np.float64],
        g: NDArray[np.float64] | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """:meth:`output_matrices` for the states of ``_state_space_reduced``.

        Velocities: a coordinate with inertia has its own state; a massless node's is
        ``A[p_z] X + (B[p_z] + G_z) u``. Accelerations of coordinates with inertia are the rows
        ``A[n_r:], B[n_r:]``. The position of a springless coordinate and the acceleration of a
        massless node are not outputs (ValueError).
        """
        names = self.names
        n, r, p = len(names), len(self.inputs), len(outputs)
        ri, ai, zi = self._reduced_sets()
        nr = len(ri)
        if g is None:
            g = self._stiff_gain()
        shape = a.shape[:-2]
        nx = a.shape[-1]
        vel_x = np.zeros(shape + (n, nx))
        vel_u = np.zeros(shape + (n, r))
        for col, i in enumerate(ai):
            vel_x[..., i, nr + col] = 1.0
        pos_row = {i: row for row, i in enumerate(ri)}
        for i in zi:
            vel_x[..., i, :] = a[..., pos_row[i], :]
            vel_u[..., i, :] = b[..., pos_row[i], :] + g[..., pos_row[i], :]
        acc_x = np.zeros(shape + (n, nx))
        acc_u = np.zeros(shape + (n, r))
        acc_x[..., ai, :] = a[..., nr:, :]
        acc_u[..., ai, :] = b[..., nr:, :]
        c = np.zeros(shape + (p, nx))
        d = np.zeros(shape + (p, r))
        e = np.zeros(shape + (p, r))
        free = [i for i in range(n) if i not in pos_row]
        for row, out in enumerate(outputs):
            for term in out.terms:
                tq, te = self._vectors(term.point)
                coef = np.asarray(term.coef, dtype=float)[..., None]
                if term.order == 0:
                    if any(tq[i] != 0 for i in free):
                        raise ValueError(f"output {out.name!r}: the position of a springless coordinate is not an output")
                    c[..., row, :nr] += coef * tq[ri]
                    e[..., row, :] += coef * (tq[ri] @ g + te)
                elif term.order == 1:
                    c[..., row, :] += coef * (tq @ vel_x)
                    d[..., row, :] += coef * (tq @ vel_u + te)
                elif term.order == 2:
                    if np.any(te != 0):
                        raise ValueError(f"output {out.name!r}: road acceleration is not an output")
                    if any(tq[i] != 0 for i in zi):
                        raise ValueError(f"output {out.name!r}: the acceleration of a massless node is not an output")
                    c[..., row, :] += coef * (tq @ acc_x)
                    d[..., row, :] += coef * (tq @ acc_u)
                else:
                    raise ValueError(f"output {out.name!r}: derivative order {term.order} > 2")
        return c, d, e


# ----- structure of a network: cached per topology ---------------------------------------------
_GOLDEN = 0.6180339887498949  # the generic design's values 1 + frac(k·φ) are distinct, in [1, 2)
_STRUCTURES: dict[Any, "TransferStructure"] = {}
_MAX_STRUCTURES = 256


def _slots(net: Network, outputs: Sequence[Output], road: str | None) -> tuple[Any, list[Any]]:
    """``(key, values)``: the topology of ``net`` with ``outputs`` and every parameter value replaced
    by its slot number in ``values`` (inertias that are not structural zeros, link values, output
    coefficients that are neither a link's value object nor the literal 1.0)."""
    values: list[Any] = []
    coords = []
    for q, m in net.coordinates.items():
        if _is_zero(m):
            coords.append((q, -1))  # a structural zero: part of the topology
        else:
            coords.append((q, len(values)))
            values.append(m)
    links = []
    by_identity: dict[int, int] = {}
    for lk in net.links:
        by_identity.setdefault(id(lk.value), len(values))
        links.append((lk.kind, tuple(lk.a.items()), tuple(lk.b.items())))
        values.append(lk.value)
    outs = []
    for out in outputs:
        terms = []
        for term in out.terms:
            coef = term.coef
            slot = by_identity.get(id(coef))  # a link's force: its value (the same object, alive)
            if slot is None:
                if type(coef) is float and coef == 1.0:
                    slot = -1
                else:
                    slot = len(values)
                    values.append(coef)
            terms.append((tuple(term.point.items()), term.order, slot))
        outs.append((out.name, tuple(terms)))
    return (tuple(coords), tuple(net.inputs), road or net.inputs[0], tuple(links), tuple(outs)), values


def _rebuild(key: Any, values: Sequence[Any]) -> tuple[Network, list[Output]]:
    """The network and outputs of topology ``key`` with parameter values ``values`` (by slot)."""
    coords, inputs, _, links, outs = key
    net = Network({q: 0.0 if slot < 0 else values[slot] for q, slot in coords}, inputs)
    first = sum(1 for _, slot in coords if slot >= 0)
    net.links = [Link(f"link{i}", kind, dict(a), dict(b), values[first + i]) for i, (kind, a, b) in enumerate(links)]
    outputs = [
        Output(name, "", tuple(Term(dict(p), order, 1.0 if slot < 0 else values[slot]) for p, order, slot in terms))
        for name, terms in outs
    ]
    return net, outputs


def transfer_structure(net: Network, outputs: Sequence[Output], road: str | None = None) -> tuple["TransferStructure", list[Any]]:
    """The cached :class:`TransferStructure` of the topology of ``net`` with ``outputs``, and the
    parameter values of its slots (inertias, link values, output coefficients)."""
    return _structure(net, outputs, road)


def _structure(net: Network, outputs: Sequence[Output], road: str | None) -> tuple["TransferStructure", list[Any]]:
    """The cached :class:`TransferStructure` of the topology of ``net`` with ``outputs``, and the values."""
    key, values = _slots(net, outputs, road)
    try:
        found = _STRUCTURES.get(key)
    except TypeError:  # an unhashable point coefficient: a structure of its own, not cached
        return TransferStructure(key, len(values)), values
    if found is None:
        if len(_STRUCTURES) >= _MAX_STRUCTURES:
            _STRUCTURES.pop(next(iter(_STRUCTURES)))
        found = _STRUCTURES[key] = TransferStructure(key, len(values))
    return found, values


class TransferStructure:
    """What depends on a network's topology only: its transfer polynomials as a straight-line
    program, and the stationarity of its outputs (both formed on first use).

    Built and cached by :func:`transfer_structure` (keyed on the topology: coordinates and their
    structural zeros, inputs, links' kinds and points, outputs' terms), used by
    :meth:`mounttune.Network.transfer`, :meth:`Network.transfer_chunks` and :meth:`Network.stationary_flags`.
    """

    def __init__(self, key: Any, slots: int) -> None:
        self.key = key
        self.slots = slots
        self._program: Program | None = None
        self._stationary: tuple[bool, ...] | None = None
        self._buffered: dict[frozenset[int], Program] = {}

    @property
    def stationary(self) -> tuple[bool, ...]:
        """Per output, :meth:`Network.stationary_flags` on the generic design."""
        if self._stationary is None:
            generic = [1.0 + ((k + 1) * _GOLDEN) % 1.0 for k in range(self.slots)]
            net, outputs = _rebuild(self.key, generic)
            self._stationary = tuple(net._generic_flags(outputs))
        return self._stationary

    @property
    def program(self) -> Program:
        """``program.function(values)`` → (denominator coefficients, numerator coefficients per output)."""
        if self._program is None:
            self._program = self._record(None)
        return self._program

    def buffered(self, scalars: frozenset[int]) -> Program:
        """The buffered form of :attr:`program` for 1-D float arrays at every slot but ``scalars``."""
        found = self._buffered.get(scalars)
        if found is None:
            found = self._buffered[scalars] = self._record(scalars)
        return found

    def _record(self, scalars: frozenset[int] | None) -> Program:
        tape = Tape()
        net, outputs = _rebuild(self.key, [tape.leaf() for _ in range(self.slots)])
        tr = net._transfer(outputs, self.key[2], {o.name: True for o in outputs})
        return tape.compile((tr.den.c, tuple(tr.num[o.name].c for o in outputs)), "transfer", scalars)

    def chunks(
        self, values: Sequence[Any], names: Sequence[str], units: Mapping[str, str], chunk: int, buffered: bool = False
    ) -> tuple[tuple[int, ...], Iterator[tuple[slice, "Transfer"]]]:
        """:meth:`Network.transfer_chunks` for the slot ``values`` of this topology; ``names`` and
        ``units`` are its outputs' (in order)."""
        structure = self
        batch = broadcast_shape(values)
        size = math.prod(batch)
        stationary = dict(zip(names, self.stationary))

        def make(den: Sequence[Any], nums: Sequence[Sequence[Any]]) -> Transfer:
            return Transfer(Poly(tuple(den)), {n: Poly(tuple(c)) for n, c in zip(names, nums)}, stationary, dict(units))

        def chunks() -> Iterator[tuple[slice, Transfer]]:
            if size == 1 and batch:  # one design in arrays: its scalars (a NumPy call per operation costs more)
                one = [float(v.flat[0]) if isinstance(v, np.ndarray) and v.ndim else v for v in values]
                with np.errstate(all="ignore"):
                    coefs = structure.polynomials(one)
                yield slice(None), make(*coefs)
                return
            if size <= chunk and len(batch) <= 1 and not (buffered and batch):
                if all(type(v) is float for v in values):  # + − × on Python floats never warn
                    yield slice(None), make(*structure.polynomials(values))
                else:
                    with np.errstate(all="ignore"):
                        coefs = structure.polynomials(values)
                    yield slice(None), make(*coefs)
                return
            # contiguous 1-D float arrays (a column of a design matrix is strided: copied once here,
            # not read with a stride by every operation)
            flat = [v if np.ndim(v) == 0 else np.ascontiguousarray(np.broadcast_to(np.asarray(v, dtype=float), batch).reshape(-1)) for v in values]
            scalars = frozenset(i for i, v in enumerate(flat) if np.ndim(v) == 0)
            program = structure.buffered(scalars) if buffered else None
            work = Workspace()
            for start in range(0, size, chunk):
                sl = slice(start, min(size, start + chunk))
                part = [v if np.ndim(v) == 0 else v[sl] for v in flat]
                with np.errstate(all="ignore"):
                    if program is None:
                        coefs = structure.polynomials(part)
                    else:
                        coefs = program.function(part, work.rows(program.registers, sl.stop - sl.start))
                yield sl, make(*coefs)

        return batch, chunks()

    def polynomials(self, values: Sequence[Any]) -> tuple[tuple[Any, ...], tuple[tuple[Any, ...], ...]]:
        """Coefficients (ascending; None for structural zeros) of Δ(s) and of each output's P_y(s)."""
        den, nums = self.program.function(values)
        return den, nums


def _is_zero(value: object) -> bool:
    """True for a Python or NumPy *scalar* zero (a structural zero inertia), False otherwise."""
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        return bool(value == 0)
    return isinstance(value, np.ndarray) and value.ndim == 0 and bool(value == 0)


@dataclass(frozen=True)
class Transfer:
    """Transfer functions from road displacement: ``Y(s)/X0(s) = num[y](s) / den(s)``.

    Built by :meth:`mounttune.Network.transfer`. The polynomials are exact (cofactor expansion, structural
    zeros tracked); evaluating them at s = j2πf gives the exact frequency response.

    Attributes
    ----------
    den : Poly
        The common denominator Δ(s) = det(M s² + C s + K), ascending coefficients, each an array over
        the batch of designs (``den.dense()`` has shape (..., n+1)).
    num : dict of str to Poly
        Numerator P_y(s) of each output (SI unit of the output per m of road).
    stationary : dict of str to bool
        Per output, whether its variance under white road velocity is finite (a relative quantity).
    units : dict of str to str
        Display unit of each output.

    Examples
    --------
    >>> from mounttune import Network, Output, Term, h2_integral
    >>> net = Network().coordinate("x", 100.0).spring("k", "x", "road", 1e4).damper("c", "x", "road", 200.0)
    >>> tr = net.transfer([Output("deflection", "m", (Term({"x": 1.0, "road": -1.0}, 0),))])
    >>> tr.num["deflection"].dense(), tr.stationary
    (array([   0.,    0., -100.]), {'deflection': True})
    >>> num_u = tr.velocity_numerator("deflection")  # over road velocity: −100 s
    >>> float(h2_integral(num_u.dense(), tr.den.dense()))  # ‖H_u‖₂² = b1²/(2·a1·a2), exact
    0.25
    """

    den: Poly
    num: dict[str, Poly]
    stationary: dict[str, bool]
    units: dict[str, str]

    def velocity_numerator(self, name: str) -> Poly | None:
        """Numerator over road *velocity* (``num/s``), or None if the output is not stationary.

        For a stationary output ``num(0) = 0`` exactly (the whole network follows the road
        quasi-statically), so the division by s drops a coefficient that is zero up to rounding.
        """
        if not self.stationary[name]:
            return None
        return self.num[name].shift(-1)


@dataclass(frozen=True)
class StateSpace:
    """Batch of linear systems ``ẋ = A x + B u, y = C x + D u`` (u: road velocities, m/s).

    Built by :meth:`mounttune.Network.state_space`; states are the deviations from the quasi-static position
    (m or rad) and the velocities (m/s or rad/s). A design whose matrices cannot be formed (a
    singular mass or stiffness matrix, a NaN parameter) has NaN matrices; an output that is not a
    relative quantity has NaN rows in C and D.

    Attributes
    ----------
    A : array (..., N, N)
        State matrix, batch of designs in the leading axes.
    B : array (..., N, r)
        Input matrix from the r road velocities.
    C : array (..., p, N)
        Output matrix (SI unit of each output per state unit).
    D : array (..., p, r)
        Feedthrough from road velocity (e.g. the tyre damper c1 into the total tyre force).
    states, inputs, outputs : tuple of str
        Names of the N states (``"<q>-static"``, ``"d<q>/dt"``), the r inputs and the p outputs.

    Examples
    --------
    >>> from mounttune import Network, Output, Term
    >>> net = Network().coordinate("x", 100.0).spring("k", "x", "road", 1e4).damper("c", "x", "road", 200.0)
    >>> ss = net.state_space([Output("deflection", "m", (Term({"x": 1.0, "road": -1.0}, 0),))])
    >>> ss.states, ss.B.shape, ss.C.shape
    (('x-static', 'dx/dt'), (2, 1), (1, 2))
    >>> ss.frequency_response([1.0, 100.0]).shape  # (F, outputs, inputs)
    (2, 1, 1)
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    states: tuple[str, ...]
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]

    def frequency_response(self, freqs_hz: ArrayLike) -> NDArray[np.complex128]:
        """Complex gain from road velocity, shape (..., F, outputs, inputs), by batched solves.

        A steady state exists only for a stable design: an unstable (or marginally stable) design
        gets ``inf`` gains (its response grows without bound), a design with non-finite matrices
        NaN; the other designs are unaffected.
        """
        w = 2j * np.pi * np.asarray(freqs_hz, dtype=float)
        n = self.A.shape[-1]
        lhs = w[:, None, None] * np.eye(n) - self.A[..., None, :, :]
        x = batched_solve(lhs, self.B[..., None, :, :])
        with np.errstate(all="ignore"):
            h = np.asarray(self.C[..., None, :, :] @ x + self.D[..., None, :, :], dtype=np.complex128)
        return steady_state_only(h, self.A, 3)


def steady_state_only(h: NDArray[np.complex128], a: NDArray[np.float64], trailing: int) -> NDArray[np.complex128]:
    """``h`` with inf where the design of ``a`` (batch, n, n) is unstable (no steady state) and NaN
    where ``a`` is not finite; ``h`` has ``trailing`` axes after the batch axes."""
    finite = np.all(np.isfinite(a), axis=(-2, -1))
    stable = stable_matrix(a)
    sel = (...,) + (None,) * trailing
    return np.where(finite[sel], np.where(stable[sel], h, np.inf), np.nan)
