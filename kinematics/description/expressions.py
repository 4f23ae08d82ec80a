"""Safe evaluation of the arithmetic expressions allowed in robot files."""

from __future__ import annotations

import ast
import math
import operator
from collections.abc import Mapping

FUNCTIONS = {
    "sin": math.sin, "cos": math.cos, "tan": math.tan, "asin": math.asin,
    "acos": math.acos, "atan": math.atan, "atan2": math.atan2, "sqrt": math.sqrt,
    "abs": abs, "radians": math.radians, "degrees": math.degrees,
}
CONSTANTS = {"pi": math.pi, "deg": math.pi / 180.0}
_BINARY = {
    ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
    ast.Div: operator.truediv, ast.Pow: operator.pow,
}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}


class ExpressionError(ValueError):
    """An expression is malformed or names an unknown parameter."""


def evaluate(text: str, names: Mapping[str, float]) -> float:
    """Evaluate ``text`` (numbers, + - * / **, parameters, sin cos sqrt ..., pi, deg)."""
    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError as e:
        raise ExpressionError(f"expression {text!r:.200} is not valid arithmetic ({e.msg})") from None
    except (RecursionError, MemoryError):
        raise ExpressionError(f"expression {text!r:.200} is nested too deep") from None

    def ev(node: ast.AST) -> float:
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, int | float):
            return float(node.value)
        if isinstance(node, ast.Name):
            if node.id in names:
                return float(names[node.id])
            if node.id in CONSTANTS:
                return CONSTANTS[node.id]
            known = sorted(names) + sorted(CONSTANTS)
            raise ExpressionError(
                f"unknown name {node.id!r} in {text!r}; defined: {', '.join(known)}"
            )
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            return _BINARY[type(node.op)](ev(node.left), ev(node.right))
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](ev(node.operand))
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in FUNCTIONS
            and not node.keywords
        ):
            return float(FUNCTIONS[node.func.id](*(ev(a) for a in node.args)))
        raise ExpressionError(
            f"{ast.unparse(node)!r} is not allowed in {text!r}; use numbers, parameters, "
            f"+ - * / **, {', '.join(FUNCTIONS)}, pi, deg"
        )

    try:
        value = ev(tree)
    except ExpressionError:
        raise
    except (ArithmeticError, ValueError, TypeError) as e:
        raise ExpressionError(f"cannot evaluate {text!r:.200}: {e}") from None
    except RecursionError:
        raise ExpressionError(f"expression {text!r:.200} is nested too deep") from None
    if not math.isfinite(value):
        raise ExpressionError(f"expression {text!r} is not finite ({value})")
    return value
