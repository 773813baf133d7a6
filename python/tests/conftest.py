"""Run the tests against the installed package, wherever pytest is started from.

`python -m pytest` started inside python/ puts that folder first on sys.path, and its
`pulloff/` folder (the package's Python sources, without the compiled extension) would then
shadow the installed package. Drop it before any test imports `pulloff`.
"""

import os
import sys

_SOURCES = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path[:] = [p for p in sys.path if os.path.abspath(p or os.curdir) != _SOURCES]
