"""The safe parser of typed potentials: text to a sympy expression, never evaluated.

:func:`parse_expression` turns a string such as ``"y - 0.5*sin(1.5*x)"`` into a sympy expression
in the real symbols :data:`x` and :data:`y` without handing the text to ``eval``, ``sympify`` or
``parse_expr``: typed text may come from a widget on a shared course server. The text is parsed
with :func:`ast.parse` (which only parses) and its syntax tree is checked against an allow-list
of numbers, the names ``x``, ``y``, ``pi`` and ``e``, arithmetic and the smooth functions in
:data:`ALLOWED_FUNCTIONS`; anything else is refused with a ``ValueError`` that says what is not
allowed and what is. :meth:`snaketutor.paths.Path.from_expression` builds a path from its result.

References
----------
(6) in the paper (the potential must be C^2, hence the smooth functions only).
"""

from __future__ import annotations

import ast
import math

import numpy as np
import sympy as sp

__all__ = ["x", "y", "ALLOWED_FUNCTIONS", "parse_expression"]

#: The real sympy symbols every potential is written in.
x, y = sp.symbols("x y", real=True)

#: The functions a typed potential may call, by name, with their number of arguments and their
#: sympy twin. All are smooth (C-infinity) on the open set where they are defined.
ALLOWED_FUNCTIONS = {
    "sin": (1, sp.sin),
    "cos": (1, sp.cos),
    "tan": (1, sp.tan),
    "exp": (1, sp.exp),
    "log": (1, sp.log),
    "sqrt": (1, sp.sqrt),
    "sinh": (1, sp.sinh),
    "cosh": (1, sp.cosh),
    "tanh": (1, sp.tanh),
    "asin": (1, sp.asin),
    "acos": (1, sp.acos),
    "atan": (1, sp.atan),
    "atan2": (2, sp.atan2),
}

_NAMES = {"x": x, "y": y, "pi": sp.pi, "e": sp.E, "E": sp.E}

# Functions people reach for that are not twice continuously differentiable everywhere.
_NOT_SMOOTH = {
    "abs": "abs(.) has a kink at 0",
    "Abs": "Abs(.) has a kink at 0",
    "sign": "sign(.) jumps at 0",
    "sgn": "sign(.) jumps at 0",
    "floor": "floor(.) jumps at every integer",
    "ceil": "ceil(.) jumps at every integer",
    "ceiling": "ceiling(.) jumps at every integer",
    "round": "round(.) jumps",
    "min": "min(.) has a kink where its arguments are equal",
    "max": "max(.) has a kink where its arguments are equal",
    "Min": "Min(.) has a kink where its arguments are equal",
    "Max": "Max(.) has a kink where its arguments are equal",
    "Heaviside": "Heaviside(.) jumps at 0",
    "heaviside": "Heaviside(.) jumps at 0",
    "mod": "mod(.) jumps",
}

MAX_EXPRESSION_LENGTH = 500   # characters
MAX_INT_LITERAL = 10**15      # largest integer literal
MAX_NUMERIC_EXPONENT = 100    # largest |b| in a ** b when b is a number
MAX_NODES = 60                # parts of the syntax tree (numbers, names, operations, calls)
MAX_CALLS = 10                # function calls in all
MAX_CALL_DEPTH = 3            # functions nested inside functions: sin(cos(exp(x))) is 3
MAX_DEPTH = 24                # nesting of the syntax tree (parentheses, operators, calls)
MAX_NUMBER = 1e300            # largest magnitude of any purely numeric part, e.g. 10**15 * 10**15

_ALLOWED_TEXT = (
    "Allowed: numbers, the variables x and y, the constants pi and e, + - * / ** and "
    "parentheses, and the functions " + ", ".join(f"{name}()" for name in ALLOWED_FUNCTIONS)
    + "."
)

_BINOPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}
_REFUSED_BINOPS = {ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.BitAnd: "&",
                   ast.BitOr: "|", ast.BitXor: "^ (use ** for powers)", ast.LShift: "<<",
                   ast.RShift: ">>"}

_NODE_WORDS = {
    ast.Attribute: "attribute access (a dot, as in a.b)",
    ast.Subscript: "indexing or slicing (brackets)",
    ast.Lambda: "a lambda function",
    ast.ListComp: "a comprehension",
    ast.SetComp: "a comprehension",
    ast.DictComp: "a comprehension",
    ast.GeneratorExp: "a generator expression",
    ast.List: "a list",
    ast.Tuple: "a tuple (a comma)",
    ast.Set: "a set",
    ast.Dict: "a dictionary",
    ast.IfExp: "a conditional expression (if/else)",
    ast.Compare: "a comparison",
    ast.BoolOp: "and/or",
    ast.NamedExpr: "an assignment expression (:=)",
    ast.Starred: "a starred argument",
    ast.JoinedStr: "a string",
    ast.Await: "await",
    ast.Yield: "yield",
    ast.YieldFrom: "yield",
}


def _refuse(what: str) -> ValueError:
    """The error for a refused construct; ``what`` names it ("a lambda function")."""
    return ValueError(f"expression refused: it uses {what}, which is not allowed. {_ALLOWED_TEXT}")


def _numeric_value(node: ast.AST):
    """Float value of an already-validated subtree without names x, y; None if it has them.

    Used only to bound exponents; overflow gives ``inf``.
    """
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.Name):
        if node.id in ("pi",):
            return math.pi
        if node.id in ("e", "E"):
            return math.e
        return None
    if isinstance(node, ast.UnaryOp):
        v = _numeric_value(node.operand)
        return None if v is None else (-v if isinstance(node.op, ast.USub) else v)
    if isinstance(node, ast.BinOp):
        a, b = _numeric_value(node.left), _numeric_value(node.right)
        if a is None or b is None:
            return None
        try:
            if isinstance(node.op, ast.Add):
                return a + b
            if isinstance(node.op, ast.Sub):
                return a - b
            if isinstance(node.op, ast.Mult):
                return a * b
            if isinstance(node.op, ast.Div):
                return a / b if b != 0 else math.inf
            if a == 0:                    # 0**b: 0 for b > 0, 1 for b = 0, 1/0 for b < 0
                return 0.0 if b > 0 else (1.0 if b == 0 else math.inf)
            value = abs(a) ** b           # magnitude only
            return value if isinstance(value, float) else math.inf
        except (OverflowError, ZeroDivisionError, ValueError):
            return math.inf
    if isinstance(node, ast.Call):
        args = [_numeric_value(a) for a in node.args]
        if any(a is None for a in args):
            return None
        try:
            value = getattr(math, node.func.id)(*args)
        except OverflowError:
            return math.inf
        except ValueError:   # at the edge of or outside the real domain: log(0), acos(2)
            return _numpy_value(node.func.id, args)
        return float(value)
    return None  # pragma: no cover - every validated node type is handled above


def _numpy_value(name: str, args) -> float:
    """numpy's value of ``name(*args)`` where math raises: -inf for log(0), nan for acos(2)."""
    f = getattr(np, {"asin": "arcsin", "acos": "arccos", "atan": "arctan",
                     "atan2": "arctan2"}.get(name, name))
    with np.errstate(all="ignore"):
        return float(f(*args))


def _check_tree(node: ast.AST) -> None:
    """Walk the syntax tree against the allow-list; raise ValueError naming what is refused."""
    if isinstance(node, ast.Expression):
        _check_tree(node.body)
        return
    if isinstance(node, ast.Constant):
        value = node.value
        if isinstance(value, bool) or value is None or value is Ellipsis:
            raise _refuse(f"the constant {value!r}")
        if isinstance(value, (str, bytes)):
            raise _refuse("a string")
        if isinstance(value, complex):
            raise _refuse("a complex number (such as 1j)")
        if isinstance(value, int) and abs(value) > MAX_INT_LITERAL:
            raise _refuse(f"an integer literal larger than {MAX_INT_LITERAL:.0e}")
        if isinstance(value, float) and not math.isfinite(value):
            raise _refuse("a non-finite number (such as 1e999)")
        if not isinstance(value, (int, float)):  # pragma: no cover - no other literal types
            raise _refuse(f"the constant {value!r}")
        return
    if isinstance(node, ast.Name):
        if node.id in _NAMES:
            return
        if node.id in ALLOWED_FUNCTIONS:
            raise _refuse(f"the function name {node.id!r} without a call")
        raise _refuse(f"the name {node.id!r} (a potential is a function of x and y only)")
    if isinstance(node, ast.UnaryOp):
        if not isinstance(node.op, (ast.UAdd, ast.USub)):
            op = {ast.Not: "not", ast.Invert: "~"}.get(type(node.op), type(node.op).__name__)
            raise _refuse(f"the operator {op!r}")
        _check_tree(node.operand)
        return
    if isinstance(node, ast.BinOp):
        if type(node.op) not in _BINOPS:
            symbol = _REFUSED_BINOPS.get(type(node.op), type(node.op).__name__)
            raise _refuse(f"the operator {symbol}")
        _check_tree(node.left)
        _check_tree(node.right)
        if isinstance(node.op, ast.Pow):
            exponent = _numeric_value(node.right)
            if exponent is not None and not abs(exponent) <= MAX_NUMERIC_EXPONENT:
                raise _refuse(f"a numeric exponent larger than {MAX_NUMERIC_EXPONENT} in "
                              "absolute value")
            base = _numeric_value(node.left)
            if base is not None and exponent is not None and base != 0:
                if exponent * math.log10(abs(base)) > 300:   # |base|**exponent > 1e300
                    raise _refuse("a power of numbers whose value exceeds 1e300")
        return
    if isinstance(node, ast.Call):
        func = node.func
        if not isinstance(func, ast.Name):
            raise _refuse("a call of something other than a function name (such as sin(x))")
        name = func.id
        if name in _NOT_SMOOTH:
            raise ValueError(
                f"expression refused: {_NOT_SMOOTH[name]}, so the potential would not be "
                "twice continuously differentiable (the paper's (6) asks for a C^2 potential: "
                "the guidance field (9) needs its gradient everywhere). "
                "Use a smooth function instead, e.g. sqrt(x**2 + 0.01) for a rounded |x|. "
                + _ALLOWED_TEXT
            )
        if name not in ALLOWED_FUNCTIONS:
            raise _refuse(f"the function {name!r}")
        if node.keywords:
            raise _refuse("keyword arguments")
        arity = ALLOWED_FUNCTIONS[name][0]
        if any(isinstance(a, ast.Starred) for a in node.args):
            raise _refuse("starred arguments")
        if len(node.args) != arity:
            raise ValueError(
                f"expression refused: {name}() takes {arity} argument"
                f"{'s' if arity > 1 else ''}, got {len(node.args)}"
            )
        for arg in node.args:
            _check_tree(arg)
        return
    raise _refuse(_NODE_WORDS.get(type(node), f"the Python construct {type(node).__name__!r}"))


def _check_size(tree: ast.AST, nodes: list) -> None:
    """Refuse trees whose derivatives would be costly to build: too many nodes, functions nested
    too deeply, or nested too deeply overall (the limits above)."""
    n_nodes = sum(isinstance(node, ast.expr) for node in nodes)
    if n_nodes > MAX_NODES:
        raise ValueError(f"expression refused: it has {n_nodes} parts (numbers, names, "
                         f"operators, calls); at most {MAX_NODES} are allowed, so that its "
                         "derivatives stay quick to compute")
    calls = sum(isinstance(node, ast.Call) for node in nodes)
    if calls > MAX_CALLS:
        raise ValueError(f"expression refused: it calls {calls} functions; at most {MAX_CALLS} "
                         "are allowed, so that its derivatives stay quick to compute")
    stack = [(tree, 0, 0)]
    while stack:
        node, depth, calls = stack.pop()
        if depth > MAX_DEPTH:
            raise ValueError(f"expression refused: it is nested more than {MAX_DEPTH} levels "
                             "deep")
        if isinstance(node, ast.Call):
            calls += 1
            if calls > MAX_CALL_DEPTH:
                raise ValueError(f"expression refused: it nests functions more than "
                                 f"{MAX_CALL_DEPTH} deep (as in sin(cos(exp(tan(x)))) and "
                                 "deeper), which makes its second derivatives too large")
        stack.extend((child, depth + 1, calls) for child in ast.iter_child_nodes(node))


def _check_numbers(node: ast.AST) -> None:
    """Refuse a purely numeric part whose magnitude exceeds MAX_NUMBER (it would overflow to
    inf when evaluated), a lone number such as 1e301 included."""
    stack = [node]
    while stack:
        n = stack.pop()
        if isinstance(n, (ast.BinOp, ast.UnaryOp, ast.Call, ast.Constant)):
            value = _numeric_value(n)
            if value is not None:
                if math.isnan(value):
                    raise ValueError("expression refused: a purely numeric part of it is not a "
                                     "real number (such as acos(2) or log(-1))")
                if not abs(value) <= MAX_NUMBER:
                    raise ValueError("expression refused: a purely numeric part of it is not "
                                     f"finite or larger than {MAX_NUMBER:g} in magnitude (such "
                                     "as 1/0, log(0) or exp(10**15): inf when evaluated)")
                continue
        stack.extend(ast.iter_child_nodes(n))


def _to_sympy(node: ast.AST) -> sp.Expr:
    """Build the sympy expression of a validated tree node by node (sympy never sees text)."""
    if isinstance(node, ast.Expression):
        return _to_sympy(node.body)
    if isinstance(node, ast.Constant):
        return sp.Integer(node.value) if isinstance(node.value, int) else sp.Float(node.value)
    if isinstance(node, ast.Name):
        return _NAMES[node.id]
    if isinstance(node, ast.UnaryOp):
        operand = _to_sympy(node.operand)
        return -operand if isinstance(node.op, ast.USub) else operand
    if isinstance(node, ast.BinOp):
        a, b = _to_sympy(node.left), _to_sympy(node.right)
        if isinstance(node.op, ast.Add):
            return a + b
        if isinstance(node.op, ast.Sub):
            return a - b
        if isinstance(node.op, ast.Mult):
            return a * b
        if isinstance(node.op, ast.Div):
            return a / b
        return a**b
    if isinstance(node, ast.Call):
        return ALLOWED_FUNCTIONS[node.func.id][1](*[_to_sympy(a) for a in node.args])
    raise AssertionError("unvalidated node")  # pragma: no cover


def parse_expression(text: str) -> sp.Expr:
    """The sympy expression of a typed potential, parsed safely (never evaluated).

    The text is parsed with :func:`ast.parse` (which only parses), its syntax tree is walked
    against the allow-list (numbers, ``x``, ``y``, ``pi``, ``e``, ``+ - * / **``, parentheses and
    the smooth functions in :data:`ALLOWED_FUNCTIONS`), and the sympy expression is built node by
    node from the checked tree: neither ``eval`` nor ``sympify`` ever sees the text.

    Parameters
    ----------
    text : str
        The potential, e.g. ``"y - 0.5*sin(1.5*x)"``; at most ``MAX_EXPRESSION_LENGTH`` (500)
        characters.

    Returns
    -------
    sympy.Expr
        The expression in the real symbols :data:`x` and :data:`y`. It is not checked further:
        :class:`snaketutor.paths.Path` refuses expressions that do not depend on ``x`` or ``y``
        or are not finite (``1/0``).

    Raises
    ------
    ValueError
        Starting with "expression refused:" and saying in words what is not allowed (and what
        is): text that does not parse, is empty or too long, or uses anything outside the
        allow-list, such as a non-smooth function (``abs``, ``sign``, ``floor``,
        ``min``/``max``...), attribute access, a double-underscore name or a huge number.
    TypeError
        If ``text`` is not a string.

    Examples
    --------
    >>> parse_expression("y - 0.5*sin(1.5*x)")
    y - 0.5*sin(1.5*x)
    >>> parse_expression("().__class__")
    Traceback (most recent call last):
    ...
    ValueError: expression refused: it uses attribute access (a dot, as in a.b), ...
    """
    if not isinstance(text, str):
        raise TypeError(f"text must be a string, got {type(text).__name__}")
    if "#" in text:
        raise ValueError("expression refused: it contains '#', a comment; a potential is one "
                         "expression, e.g. y - sin(x)")
    if any(c in text for c in "\n\r;"):
        raise ValueError("expression refused: it has several lines or statements; a potential "
                         "is one expression, e.g. y - sin(x)")
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise ValueError(
            f"expression refused: it is {len(text)} characters long; at most "
            f"{MAX_EXPRESSION_LENGTH} are allowed"
        )
    stripped = text.strip()
    if not stripped:
        raise ValueError("expression refused: it is empty. Type a potential such as y - sin(x)")
    try:
        tree = ast.parse(stripped, mode="eval")  # parses only; nothing is executed
    except SyntaxError as exc:
        raise ValueError(
            f"expression refused: it does not parse ({exc.msg}). Write it in Python syntax, "
            "e.g. y - 0.5*sin(1.5*x), with ** for powers"
        ) from None
    except (RecursionError, MemoryError):
        raise ValueError("expression refused: it is nested too deeply") from None
    # The most telling refusals first: dunder names and attribute access anywhere in the tree
    # (the usual ways out of an expression sandbox), then the allow-list walk.
    nodes, i = [tree], 0    # ast.walk, without its function-level import
    while i < len(nodes):
        nodes.extend(ast.iter_child_nodes(nodes[i]))
        i += 1
    for node in nodes:
        if isinstance(node, ast.Name) and node.id.startswith("__"):
            raise _refuse(f"the name {node.id!r} (double-underscore names are internals)")
    if any(isinstance(node, ast.Attribute) for node in nodes):
        raise _refuse(_NODE_WORDS[ast.Attribute])
    _check_size(tree, nodes)
    _check_tree(tree)
    _check_numbers(tree)
    try:
        return _to_sympy(tree)
    except RecursionError:  # pragma: no cover - ast.parse refuses deeper nesting first
        raise ValueError("expression refused: it is nested too deeply") from None
