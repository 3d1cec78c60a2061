"""shipcrane_drake: position control of a heavy-lift shipboard manipulator on Drake.

The spec is Garretson (2005), "High-Precision Position Control of a Heavy-Lift
Manipulator in a Dynamic Environment" (MIT S.M. thesis).
"""

from shipcrane_drake.errors import PayloadError, UserInputError  # noqa: E402
from shipcrane_drake.version import __version__  # noqa: E402
from shipcrane_drake.model.manipulator import add_manipulator  # noqa: E402
from shipcrane_drake.diagram.builder import build_diagram  # noqa: E402

__all__ = ["__version__", "add_manipulator", "build_diagram", "PayloadError", "UserInputError"]
