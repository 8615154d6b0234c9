"""Repository-root shim, not the package (that is ``rus_bag/rus_bag``).

With the repository root on ``sys.path`` (``python -m pytest`` run from it, as scripts/test
does), ``import rus_bag`` finds this directory before the installed package and would make it an
empty namespace package, so ``from rus_bag import read_bag`` would fail. This file makes that
import the real package: its ``__path__`` is the package directory and it runs the package's
``__init__``. Nothing imports this file when the root is not on ``sys.path``.
"""

import os as _os

__path__ = [_os.path.join(_os.path.dirname(_os.path.abspath(__file__)), 'rus_bag')]
with open(_os.path.join(__path__[0], '__init__.py'), encoding='utf-8') as _f:
    exec(compile(_f.read(), _f.name, 'exec'))
del _f
