"""Values with first derivatives, vectorised over arrays: forward-mode
differentiation of the closed-form kinematics and path arithmetic.

Why not Drake's AutoDiffXd here: the plant's inverse dynamics *is*
differentiated with AutoDiffXd, in one C++ call for a whole grid
(robot/dynamics.py). But the closed-form IK and joint-path algebra around it
are numpy code; a numpy array of AutoDiffXd scalars runs every operation
element by element through Python (measured: 4.9 ms for the joint path of 30
points, against 0.3 ms in float). A :class:`Dual` keeps the value array and
the derivative array side by side, so each operation is two or three numpy
calls on whole arrays, whatever the number of points.

``Dual(value, grad)``: ``value`` has any shape S, ``grad`` has shape S + (k,),
the derivatives with respect to k parameters. Floats mix in as constants.
Supported: + - * / **, unary -, indexing, ``@`` with a float matrix or
between stacks of matrices, and the
numpy ufuncs the kinematics use (sqrt, sin, cos, tanh, exp, arctan2, arccos,
abs). :func:`stack`, :func:`where`, :func:`value` and :func:`apply` work on
floats and Duals alike, so one function serves both.
"""

from __future__ import annotations

import numpy as np


class Dual:
    """An array of values and their gradients over k parameters."""

    __array_priority__ = 100   # numpy defers to Dual in mixed operations

    __slots__ = ("value", "grad")

    def __init__(self, value, grad):
        self.value = np.asarray(value, float)
        self.grad = np.asarray(grad, float)
        if self.grad.shape[:-1] != self.value.shape:
            raise ValueError(f"gradient shape {self.grad.shape} does not extend value "
                             f"shape {self.value.shape}")

    @classmethod
    def _of(cls, value: np.ndarray, grad: np.ndarray) -> "Dual":
        """A Dual from arrays known to be float and of matching shapes (the
        operators' results: no conversion or check on this hot path)."""
        out = cls.__new__(cls)
        out.value = value
        out.grad = grad
        return out

    @staticmethod
    def seed(values) -> "Dual":
        """Independent parameters: d values_i / d values_j = identity."""
        values = np.asarray(values, float)
        return Dual(values, np.eye(len(values)))

    @staticmethod
    def constant(value, k: int) -> "Dual":
        value = np.asarray(value, float)
        return Dual(value, np.zeros(value.shape + (k,)))

    @property
    def shape(self) -> tuple:
        return self.value.shape

    @property
    def T(self) -> "Dual":
        """The transpose of a 2-D Dual."""
        return Dual._of(self.value.T, np.swapaxes(self.grad, 0, 1))

    @property
    def size(self) -> int:
        return self.grad.shape[-1]

    def __len__(self) -> int:
        return len(self.value)

    def __repr__(self) -> str:
        return f"Dual(value={self.value!r}, grad shape {self.grad.shape})"

    # ---------------------------------------------------------- arithmetic

    def __add__(self, other):
        if isinstance(other, Dual):
            return Dual._of(self.value + other.value, self.grad + other.grad)
        return Dual._of(self.value + other, _broadcast(self.grad, np.shape(other)))

    __radd__ = __add__

    def __neg__(self):
        return Dual._of(-self.value, -self.grad)

    def __sub__(self, other):
        return self + (-other)

    def __rsub__(self, other):
        return (-self) + other

    def __mul__(self, other):
        if isinstance(other, Dual):
            return Dual._of(self.value * other.value,
                            self.grad * other.value[..., None]
                            + other.grad * self.value[..., None])
        other = np.asarray(other, float)
        return Dual._of(self.value * other, self.grad * other[..., None])

    __rmul__ = __mul__

    def __truediv__(self, other):
        if isinstance(other, Dual):
            return self * other.reciprocal()
        return self * (1.0 / np.asarray(other, float))

    def __rtruediv__(self, other):
        return self.reciprocal() * other

    def reciprocal(self) -> "Dual":
        return Dual._of(1.0 / self.value, -self.grad / (self.value ** 2)[..., None])

    def __pow__(self, exponent: float):
        if isinstance(exponent, Dual):
            raise TypeError("Dual ** Dual is not supported")
        return Dual._of(self.value ** exponent,
                        self.grad * (exponent * self.value ** (exponent - 1))[..., None])

    def __matmul__(self, matrix):
        """(..., m) @ float (m, n); or stacks of matrices (..., m, l) @ (..., l, n),
        the other a Dual or floats."""
        if isinstance(matrix, Dual):
            return Dual._of(self.value @ matrix.value,
                            np.einsum("...ij,...jnk->...ink", self.value, matrix.grad)
                            + np.einsum("...ijk,...jn->...ink", self.grad, matrix.value))
        matrix = np.asarray(matrix, float)
        if matrix.ndim > 2:   # a stack of float matrices, one per matrix of this stack
            return Dual._of(self.value @ matrix,
                            np.einsum("...ijk,...jn->...ink", self.grad, matrix))
        return Dual(self.value @ matrix, np.einsum("...mk,mn->...nk", self.grad, matrix))

    def __rmatmul__(self, matrix):
        """float (..., m) @ Dual (m,) or (m, n)."""
        matrix = np.asarray(matrix, float)
        if matrix.ndim > 2:   # a stack of float matrices (..., m, l) @ this stack (..., l, n)
            return Dual._of(matrix @ self.value,
                            np.einsum("...ij,...jnk->...ink", matrix, self.grad))
        if self.value.ndim == 1:
            return Dual._of(matrix @ self.value, matrix @ self.grad)
        # (..., m) @ (m, n): the gradient's trailing axis rides along.
        return Dual._of(matrix @ self.value, np.einsum("...m,mnk->...nk", matrix, self.grad))

    def swap_last(self) -> "Dual":
        """Each matrix of a stack (..., m, n) transposed: (..., n, m)."""
        return Dual._of(np.swapaxes(self.value, -1, -2), np.swapaxes(self.grad, -2, -3))

    def __getitem__(self, index):
        index = index if isinstance(index, tuple) else (index,)
        return Dual._of(self.value[index], _index_grad(self.grad, index, self.value.ndim))

    def reshape(self, *shape) -> "Dual":
        shape = shape[0] if len(shape) == 1 and isinstance(shape[0], tuple) else shape
        value = self.value.reshape(shape)
        return Dual(value, self.grad.reshape(value.shape + (self.size,)))

    def sum(self, axis=None) -> "Dual":
        if axis is None:
            return Dual(self.value.sum(), self.grad.reshape(-1, self.size).sum(axis=0))
        axis = axis % self.value.ndim
        return Dual(self.value.sum(axis=axis), self.grad.sum(axis=axis))

    # ------------------------------------------------------ numpy functions

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if method != "__call__" or kwargs:
            return NotImplemented
        rule = _UFUNCS.get(ufunc)
        if rule is None:
            return NotImplemented
        return rule(*inputs)


def _index_grad(grad: np.ndarray, index: tuple, ndim: int) -> np.ndarray:
    """``grad[index]``: the value's index, never touching the gradient's last axis."""
    if Ellipsis in index:
        i = index.index(Ellipsis)
        explicit = len(index) - 1
        index = index[:i] + (slice(None),) * (ndim - explicit) + index[i + 1:]
    return grad[index + (slice(None),)]


def _broadcast(grad: np.ndarray, other_shape: tuple) -> np.ndarray:
    """``grad`` broadcast to the value shape of (value + other)."""
    value_shape = np.broadcast_shapes(grad.shape[:-1], other_shape)
    if value_shape == grad.shape[:-1]:
        return grad
    return np.broadcast_to(grad, value_shape + grad.shape[-1:])


def _chain(x, f_value, f_slope) -> Dual:
    """f(x) with f'(x) known, for an elementwise f."""
    return Dual._of(np.asarray(f_value, float), x.grad * np.asarray(f_slope)[..., None])


def _as_dual(x, like: Dual) -> Dual:
    if isinstance(x, Dual):
        return x
    return Dual.constant(x, like.size)


def _arctan2(y, x) -> Dual:
    like = y if isinstance(y, Dual) else x
    y, x = _as_dual(y, like), _as_dual(x, like)
    r2 = (x.value ** 2 + y.value ** 2)[..., None]
    return Dual(np.arctan2(y.value, x.value), (x.value[..., None] * y.grad
                                                - y.value[..., None] * x.grad) / r2)


_UFUNCS = {
    np.add: lambda a, b: a + b if isinstance(a, Dual) else b + a,
    np.subtract: lambda a, b: a - b if isinstance(a, Dual) else (-b) + a,
    np.multiply: lambda a, b: a * b if isinstance(a, Dual) else b * a,
    np.true_divide: lambda a, b: a / b if isinstance(a, Dual) else b.__rtruediv__(a),
    np.negative: lambda a: -a,
    np.matmul: lambda a, b: a @ b if isinstance(a, Dual) else b.__rmatmul__(a),
    np.sqrt: lambda x: _chain(x, np.sqrt(x.value), 0.5 / np.sqrt(x.value)),
    np.sin: lambda x: _chain(x, np.sin(x.value), np.cos(x.value)),
    np.cos: lambda x: _chain(x, np.cos(x.value), -np.sin(x.value)),
    np.exp: lambda x: _chain(x, np.exp(x.value), np.exp(x.value)),
    np.tanh: lambda x: _chain(x, np.tanh(x.value), 1.0 - np.tanh(x.value) ** 2),
    np.arccos: lambda x: _chain(x, np.arccos(x.value), -1.0 / np.sqrt(1.0 - x.value ** 2)),
    np.absolute: lambda x: _chain(x, np.abs(x.value), np.sign(x.value)),
    np.arctan2: _arctan2,
}


# ------------------------------------------------- float-or-Dual helpers


def value(x) -> np.ndarray:
    """The value array of a Dual, or the float array itself."""
    return x.value if isinstance(x, Dual) else np.asarray(x, float)


def gradient(x, k: int) -> np.ndarray:
    """The gradient of a Dual, or zeros of shape x.shape + (k,) for a float."""
    if isinstance(x, Dual):
        return x.grad
    return np.zeros(np.shape(x) + (k,))


def apply(x, f_value: np.ndarray, f_slope: np.ndarray):
    """An elementwise function's value at x, with its slope chained when x is Dual."""
    return _chain(x, f_value, f_slope) if isinstance(x, Dual) else f_value


def stack(items, axis: int = 0):
    """np.stack for floats and Duals mixed (floats become constants)."""
    items = list(items)
    duals = [x for x in items if isinstance(x, Dual)]
    if not duals:
        # np.array stacks along a new first axis, cheaper than np.stack (the
        # controller stacks three scalars every sample).
        values = np.array(items, float)
        return values if values.ndim == 1 or axis == 0 else np.moveaxis(values, 0, axis)
    k = duals[0].size
    items = [_as_dual(x, duals[0]) for x in items]
    shape = np.broadcast_shapes(*(x.shape for x in items))
    values = [x.value if x.shape == shape else np.broadcast_to(x.value, shape)
              for x in items]
    grads = [x.grad if x.shape == shape else np.broadcast_to(x.grad, shape + (k,))
             for x in items]
    ndim = len(shape) + 1
    axis = axis % ndim
    return Dual(np.stack(values, axis=axis), np.stack(grads, axis=axis))


def restricted(values: list) -> tuple[list, np.ndarray | None, int]:
    """``values`` (floats and Duals over the same k parameters) with each
    Dual's gradient cut to the parameters any of them depends on: the
    cheaper arithmetic of a few parameters where most of k do not enter
    (:func:`widened` restores them). Also the columns kept and k (None and
    0 when no value is a Dual)."""
    duals = [v for v in values if isinstance(v, Dual)]
    if not duals:
        return list(values), None, 0
    k = duals[0].size
    used = np.flatnonzero(np.any([d.grad.reshape(-1, k).any(axis=0) for d in duals], axis=0))
    return ([Dual._of(v.value, v.grad[..., used]) if isinstance(v, Dual) else v for v in values],
            used, k)


def widened(x, used: np.ndarray | None, k: int):
    """A value computed from :func:`restricted` ones, its gradient over all k
    parameters again (zero in the columns that were cut)."""
    if used is None or not isinstance(x, Dual):
        return x
    grad = np.zeros(x.value.shape + (k,))
    grad[..., used] = x.grad
    return Dual._of(x.value, grad)


def swap_last(x):
    """np.swapaxes(x, -1, -2) for floats and Duals: each matrix of a stack transposed."""
    return x.swap_last() if isinstance(x, Dual) else np.swapaxes(x, -1, -2)


def where(condition, a, b):
    """np.where for floats and Duals (the gradient follows the chosen side)."""
    if not isinstance(a, Dual) and not isinstance(b, Dual):
        return np.where(condition, a, b)
    like = a if isinstance(a, Dual) else b
    a, b = _as_dual(a, like), _as_dual(b, like)
    condition = np.asarray(condition)
    return Dual(np.where(condition, a.value, b.value),
                np.where(condition[..., None], a.grad, b.grad))
