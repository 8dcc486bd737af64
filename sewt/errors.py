"""The one exception type that reaches the user as a single line and exit code 2."""


class UserError(Exception):
    """Bad input from the user: a file, key, value or signal that is not what was expected.

    The message is printed as one line, without a traceback; the CLI exits with code 2.
    """

    exit_code = 2
