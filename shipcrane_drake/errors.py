"""The one family of user-input errors, importable from every layer.

Anything wrong with what a person gave the tool (a scenario field, a
``--set`` override, a payload, a command-line flag) is a ``UserInputError``
or one of its subclasses. Its message names the field, the value and what
is allowed; ``problems`` lists each problem when there are several. The
``shipcrane`` command prints it without a traceback and exits 2
(``cli/main.py``). Every other exception is a bug and exits 4.

The subclasses only say where the input came from; code that reports to a
user catches ``UserInputError``.
"""


class UserInputError(ValueError):
    """A problem with a user's input: reported in one message, CLI exit code 2.

    Attributes:
        problems: every problem found, one line each (field, value, allowed range).
    """

    def __init__(self, message: str = "", problems=None):
        self.problems = list(problems) if problems else ([str(message)] if message else [])
        super().__init__(message)


class ConfigError(UserInputError):
    """One or more problems in a diagram configuration; ``problems`` lists them."""

    def __init__(self, problems: list[str]):
        super().__init__("invalid configuration:\n  - " + "\n  - ".join(problems), problems)


class ScenarioError(UserInputError):
    """One or more problems in a scenario (file, ``--set`` or generated segments)."""

    def __init__(self, name: str, problems: list[str]):
        super().__init__(f"scenario {name!r}:\n  - " + "\n  - ".join(problems), problems)


class PayloadError(UserInputError):
    """A payload name or specification that cannot be used."""


class ShipMotionError(UserInputError):
    """A ship-motion specification that cannot be used (names the field)."""
