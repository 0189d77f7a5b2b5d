"""One exception type for every user-facing failure, so the CLI prints one line and exits 2."""


class ToolkitError(Exception):
    """A problem with the user's input: a file, a key or a value, named in the message."""

    def __init__(self, where: str, problem: str) -> None:
        super().__init__(f"{where}: {problem}")
        self.where = where
        self.problem = problem
