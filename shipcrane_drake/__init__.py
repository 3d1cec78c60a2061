"""shipcrane_drake: position control of a heavy-lift shipboard manipulator on Drake.

The spec is Garretson (2005), "High-Precision Position Control of a Heavy-Lift
Manipulator in a Dynamic Environment" (MIT S.M. thesis).
"""

__version__ = "0.1.0"

from shipcrane_drake.errors import PayloadError, UserInputError  # noqa: E402
from shipcrane_drake.model.manipulator import add_manipulator  # noqa: E402

__all__ = ["__version__", "add_manipulator", "PayloadError", "UserInputError"]
