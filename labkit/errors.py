"""The one error class for users' mistakes (bad files, impossible parameters)."""


class LabkitError(Exception):
    """A user's mistake: a malformed file, a missing option, an impossible parameter.

    The message names the file or option and says what was expected. The command
    line prints it as one line on stderr and exits with status 2.
    """
