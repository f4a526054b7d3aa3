"""Straight-line programs: arithmetic recorded once on symbolic values, replayed as generated code.

The transfer polynomials of a network (:meth:`mounttune.models.network.Network.transfer`) are
formed by cofactor expansion with structural zeros tracked, and the H2 integral of each output by
Åström's recursion (:func:`mounttune.metrics.exact.h2_integrals`). Which products, sums and
quotients that takes depends only on the network's topology (and the structural zeros of the
polynomials), not on its parameter values, yet running it with
:class:`~mounttune.models.polynomials.Poly` objects and Python lists costs thousands of Python
calls per batch. So it is run **once per topology** on :class:`Symbol` values: every ``+``, ``−``,
``×`` and ``÷`` is recorded in a :class:`Tape`; constants are folded, unit factors and double
negations dropped, common subexpressions shared, unused results dropped. :meth:`Tape.compile`
turns the tape into one Python function of the parameter values whose body is the recorded
operations (``v7 = v3 * v5``), each value computed right before its first use and its name
dropped after its last, so that a replay costs one NumPy call per recorded operation. It works on
NumPy arrays over any batch shape, NumPy or Python scalars and casadi expressions alike.

The *buffered* form (``compile(..., scalars=...)``) is for 1-D float arrays of one length (a chunk
of a batch): every operation on arrays writes into a row of a :class:`Workspace` allocated once
(``np.multiply(a, b, row)``), rows being reused as soon as their value is dead. No array is
allocated per operation and the working set is one row per live value, which keeps a chunk of a
few thousand designs in the cache.

Exactness: every simplification is an IEEE identity (``x·1 = x``, ``x·(−1) = −x``, ``x/1 = x``,
``x + (−y) = x − y``, ``(−x)·y = −(x·y)``, ``(−x)/y = −(x/y)``, ``x + y = y + x``, ``x·y = y·x``)
and the four operations are correctly rounded, so a replay returns bit for bit what the recorded
arithmetic returns on the same values, NaN and inf included. Products by a constant 0 are kept
(``NaN·0`` is NaN, not 0).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Collection

import numpy as np

__all__ = ["Program", "Symbol", "Tape", "Workspace"]

# node kinds
_LEAF, _CONST, _ADD, _SUB, _MUL, _DIV, _NEG = "leaf", "const", "+", "-", "*", "/", "neg"
_BINARY = (_ADD, _SUB, _MUL, _DIV)
_UFUNC = {_ADD: "_add", _SUB: "_subtract", _MUL: "_multiply", _DIV: "_divide", _NEG: "_negative"}


class Symbol:
    """A value on a :class:`Tape`: arithmetic on it records the operation and returns a new Symbol.

    Python and NumPy real scalars mix in as constants. ``__array_ufunc__ = None`` makes NumPy
    scalars defer to the reflected operators (``np.float64(2) * s`` is recorded, not turned into
    an object array).
    """

    __slots__ = ("tape", "index")
    __array_ufunc__ = None

    def __init__(self, tape: "Tape", index: int) -> None:
        self.tape = tape
        self.index = index

    def __add__(self, other: Any) -> "Symbol":
        return self.tape.add(self, other)

    def __radd__(self, other: Any) -> "Symbol":
        return self.tape.add(other, self)

    def __sub__(self, other: Any) -> "Symbol":
        return self.tape.add(self, self.tape.neg(other))

    def __rsub__(self, other: Any) -> "Symbol":
        return self.tape.add(other, self.tape.neg(self))

    def __mul__(self, other: Any) -> "Symbol":
        return self.tape.mul(self, other)

    def __rmul__(self, other: Any) -> "Symbol":
        return self.tape.mul(other, self)

    def __truediv__(self, other: Any) -> "Symbol":
        return self.tape.div(self, other)

    def __rtruediv__(self, other: Any) -> "Symbol":
        return self.tape.div(other, self)

    def __neg__(self) -> "Symbol":
        return self.tape.neg(self)

    def __repr__(self) -> str:
        return f"Symbol({self.tape.describe(self.index)})"


@dataclass(frozen=True)
class Program:
    """A compiled tape: ``function(leaves)`` returns the recorded results for those leaf values.

    Attributes
    ----------
    function : callable
        ``function(leaves)`` with ``leaves`` a sequence of values (arrays over a batch of designs,
        scalars or casadi expressions), one per :meth:`Tape.leaf`; returns the results in the
        nested structure given to :meth:`Tape.compile` (``None`` entries stay ``None``).
    source : str
        The generated Python source of ``function`` (for inspection).
    operations : int
        Arithmetic operations per call (after simplification and dead-code removal).
    registers : int
        Rows the buffered form writes into (0 for the generic form).
    """

    function: Callable[..., Any]
    source: str
    operations: int
    registers: int = 0


class Tape:
    """Records arithmetic on :class:`Symbol` values; see the module docstring."""

    def __init__(self) -> None:
        self._nodes: list[tuple[str, Any, Any]] = []
        self._index: dict[tuple[str, Any, Any], int] = {}
        self.leaves = 0

    # ----- recording --------------------------------------------------------------------------
    def _node(self, kind: str, a: Any, b: Any = None) -> Symbol:
        key = (kind, a, b)
        i = self._index.get(key)
        if i is None:
            i = len(self._nodes)
            self._nodes.append(key)
            self._index[key] = i
        return Symbol(self, i)

    def leaf(self) -> Symbol:
        """A new input value (the ``leaves[k]`` of the compiled function, k counting from 0)."""
        self.leaves += 1
        return self._node(_LEAF, self.leaves - 1)

    def _as_symbol(self, x: Any) -> Symbol:
        if isinstance(x, Symbol):
            if x.tape is not self:
                raise ValueError("a Symbol of another tape")
            return x
        # a Python or NumPy real scalar (anything else raises); keyed by its repr, which is exact
        # and tells 0.0 from -0.0 (equal, one hash) and lets NaN equal itself
        return self._node(_CONST, repr(float(x)))

    def _const(self, s: Symbol) -> float | None:
        kind, a, _ = self._nodes[s.index]
        return float(a) if kind == _CONST else None

    def add(self, x: Any, y: Any) -> Symbol:
        a, b = self._as_symbol(x), self._as_symbol(y)
        ca, cb = self._const(a), self._const(b)
        if ca is not None and cb is not None:
            return self._as_symbol(ca + cb)
        ka, kb = self._nodes[a.index], self._nodes[b.index]
        if kb[0] == _NEG:  # a + (−y) = a − y
            return self._node(_SUB, a.index, kb[1])
        if ka[0] == _NEG:  # (−x) + b = b − x
            return self._node(_SUB, b.index, ka[1])
        return self._node(_ADD, min(a.index, b.index), max(a.index, b.index))

    def neg(self, x: Any) -> Symbol:
        a = self._as_symbol(x)
        ca = self._const(a)
        if ca is not None:
            return self._as_symbol(-ca)
        kind, p, q = self._nodes[a.index]
        if kind == _NEG:
            return Symbol(self, p)
        return self._node(_NEG, a.index)

    def _signs_out(self, a: Symbol, b: Symbol) -> tuple[Symbol, Symbol, bool]:
        """The operands without their negations and whether the result flips sign: (−x)·y = −(x·y)
        and (−x)/y = −(x/y), so the sign moves out, where it may fold into a difference."""
        sign = False
        ka = self._nodes[a.index]
        if ka[0] == _NEG:
            a, sign = Symbol(self, ka[1]), not sign
        kb = self._nodes[b.index]
        if kb[0] == _NEG:
            b, sign = Symbol(self, kb[1]), not sign
        return a, b, sign

    def mul(self, x: Any, y: Any) -> Symbol:
        a, b = self._as_symbol(x), self._as_symbol(y)
        ca, cb = self._const(a), self._const(b)
        if ca is not None and cb is not None:
            return self._as_symbol(ca * cb)  # Python floats: IEEE products (overflow to inf, no error)
        if ca is not None:
            a, b, ca, cb = b, a, cb, ca
        if cb == 1.0:
            return a
        if cb == -1.0:
            return self.neg(a)
        a, b, sign = self._signs_out(a, b)
        prod = self._node(_MUL, min(a.index, b.index), max(a.index, b.index))
        return self.neg(prod) if sign else prod

    def div(self, x: Any, y: Any) -> Symbol:
        a, b = self._as_symbol(x), self._as_symbol(y)
        ca, cb = self._const(a), self._const(b)
        if ca is not None and cb is not None:
            with np.errstate(all="ignore"):  # IEEE division (inf, NaN), as NumPy does at run time
                return self._as_symbol(float(np.float64(ca) / np.float64(cb)))
        if cb == 1.0:
            return a
        if cb == -1.0:
            return self.neg(a)
        a, b, sign = self._signs_out(a, b)
        quot = self._node(_DIV, a.index, b.index)
        return self.neg(quot) if sign else quot

    def describe(self, i: int) -> str:
        kind, a, b = self._nodes[i]
        if kind == _LEAF:
            return f"leaf {a}"
        if kind == _CONST:
            return str(a)
        return f"{kind} of nodes {a}" + ("" if b is None else f", {b}")

    # ----- compiling ----------------------------------------------------------------------------
    def _operands(self, i: int) -> tuple[int, ...]:
        kind, a, b = self._nodes[i]
        if kind in _BINARY:
            return (a, b)
        if kind == _NEG:
            return (a,)
        return ()

    def _flatten(self, results: Any) -> list[int]:
        if isinstance(results, (tuple, list)):
            return [i for r in results for i in self._flatten(r)]
        return [] if results is None else [self._as_symbol(results).index]

    def compile(self, results: Any, name: str = "program", scalars: Collection[int] | None = None) -> Program:
        """Generate the function returning ``results`` (Symbols, constants or None, nested in
        tuples and lists, which come back as tuples) from the leaf values.

        With ``scalars`` (the leaves that will be scalars; every other leaf a 1-D float array, all
        of one length), the function is ``function(leaves, rows)`` and writes every array result
        into ``rows`` (``Program.registers`` 1-D float arrays of that length, e.g. the rows of one
        ``np.empty``), reusing a row as soon as its value is dead: no allocation per call, and
        the working set stays one row per live value. Arithmetic on scalars only is done once,
        on the scalars. The results are then views of ``rows``, valid until the next call.
        """
        kept = self._flatten(results)
        # demand order: each value computed right before its first use (a depth-first post-order
        # from the results), which keeps few values alive at a time (few rows, in cache)
        order: list[int] = []
        done: set[int] = set()
        for root in kept:
            stack = [(root, False)]
            while stack:
                i, expanded = stack.pop()
                if i in done:
                    continue
                if expanded:
                    done.add(i)
                    order.append(i)
                    continue
                stack.append((i, True))
                stack += [(j, False) for j in reversed(self._operands(i)) if j not in done]
        last_use: dict[int, int] = {}
        for i in order:
            for j in self._operands(i):
                last_use[j] = i
        keep = set(kept)
        array: dict[int, bool] = {}  # buffered: which values are arrays
        for i in order:
            kind, a, _ = self._nodes[i]
            if kind == _LEAF:
                array[i] = scalars is not None and a not in scalars
            else:
                array[i] = any(array[j] for j in self._operands(i))
        consts: list[float] = []
        lines = [f"def {name}(leaves):" if scalars is None else f"def {name}(leaves, rows):"]
        ops = 0
        row_of: dict[int, int] = {}
        free: list[int] = []
        rows = 0
        for i in order:
            kind, a, b = self._nodes[i]
            if kind == _LEAF:
                lines.append(f"    v{i} = leaves[{a}]")
                continue
            if kind == _CONST:
                consts.append(float(a))
                lines.append(f"    v{i} = consts[{len(consts) - 1}]")
                continue
            ops += 1
            dead = sorted({j for j in self._operands(i) if last_use[j] == i and j not in keep})
            args = ", ".join(f"v{j}" for j in self._operands(i))
            if scalars is not None and array[i]:
                for j in dead:  # freed first: the result may take an operand's row (in place)
                    if j in row_of:
                        free.append(row_of.pop(j))
                if free:
                    row = free.pop()
                else:
                    row, rows = rows, rows + 1
                row_of[i] = row
                lines.append(f"    v{i} = {_UFUNC[kind]}({args}, rows[{row}])")
            elif kind == _NEG:
                lines.append(f"    v{i} = -v{a}")
            else:
                lines.append(f"    v{i} = v{a} {kind} v{b}")
            # drop the names of dead values: in the generic form their arrays are freed and the
            # live temporaries stay few (and in cache) instead of one array per operation
            if dead:
                lines.append("    del " + ", ".join(f"v{j}" for j in dead))

        def render(r: Any) -> str:
            if isinstance(r, (tuple, list)):
                return "(" + "".join(render(x) + ", " for x in r) + ")"
            return "None" if r is None else f"v{self._as_symbol(r).index}"

        lines.append(f"    return {render(results)}")
        source = "\n".join(lines) + "\n"
        scope: dict[str, Any] = {"consts": tuple(consts), "_add": np.add, "_subtract": np.subtract, "_multiply": np.multiply,
                                 "_divide": np.divide, "_negative": np.negative}
        exec(compile(source, f"<straight-line {name}>", "exec"), scope)  # noqa: S102 (our own generated code)
        return Program(scope[name], source, ops, rows)


class Workspace:
    """Rows for the buffered form of :meth:`Tape.compile`, allocated once and reused by every call."""

    def __init__(self) -> None:
        self._buffer: np.ndarray | None = None

    def rows(self, count: int, length: int) -> list[np.ndarray]:
        """``count`` float rows of ``length`` (views of one buffer; their values are not kept)."""
        buf = self._buffer
        if buf is None or buf.shape[0] < count or buf.shape[1] < length:
            buf = self._buffer = np.empty((max(count, 1), length))
        return [row[:length] for row in buf[:count]]
