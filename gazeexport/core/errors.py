"""The one exception type for bad input: the CLI prints its message as one line, exit status 2."""


class InputError(ValueError):
    """A value the user gave (file, option, track content) is not usable; the message says why."""


class OverLimit(InputError):
    """An input past one of gazeexport.core.limits' bounds: nothing may read it further, nor be handed it
    (validate does not run the Khronos validator on it)."""


def missing_extra(needs: str, extra: str, error: ImportError) -> InputError:
    """The InputError for an optional dependency that is not installed: what needs it, the install line
    that works in a checkout of gazeexport (the package is not on a registry), and the import error."""
    return InputError(f"{needs} (in the gazeexport checkout: .venv/bin/pip install -e '.[{extra}]'): {error}")
