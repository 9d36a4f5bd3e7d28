"""Exercise checks, one module per unit: ``ke.checks.<unit>.<exercise>(your_function)``.

Each check compares a learner's function against koopedu's reference on random inputs
with stated tolerances, prints one PASS/FAIL line per property with a hint, and returns
a :class:`CheckReport`. It says "public checks passed", never "all tests passed".
"""

from ._core import Case, CheckReport, fallback, run_check

__all__ = ["Case", "CheckReport", "fallback", "run_check"]

# Unit modules are imported here as they are written:
# from . import unit01, unit02, ...
from . import unit04  # noqa: E402, F401
from . import unit00  # noqa: E402
from . import unit01  # noqa: E402
from . import unit02  # noqa: E402
from . import unit03  # noqa: E402
from . import unit07  # noqa: E402, F401
from . import unit05  # noqa: E402, F401
from . import unit06  # noqa: E402, F401
