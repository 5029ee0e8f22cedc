"""The temporary file an atomic write fills before renaming it over its target.

`tempfile.mkstemp` creates its file with mode 0600 whatever the umask, and a rename
keeps the mode, so a result written that way could be read by its owner only.
`temporary_sibling` creates the file as a plain `open(path, "w")` would, with mode
0o666 & ~umask (and the directory's default ACL where it has one), so the file the
rename leaves is the one `open` would have made; nothing else differs.
"""

import os
import pathlib
import secrets

_FLAGS = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_CLOEXEC", 0) | getattr(
    os, "O_BINARY", 0)


def temporary_sibling(path, suffix=".tmp"):
    """A new empty file beside `path`, named `.NAME.<random><suffix>`, created
    exclusively (never an existing file or link) with the mode `open` gives.

    Returns:
      (file descriptor open for writing, the file's path). The caller renames the
      file over `path` when it is complete, or removes it.
    """
    path = pathlib.Path(path)
    for _ in range(100):
        candidate = path.with_name(f".{path.name}.{secrets.token_hex(6)}{suffix}")
        try:
            return os.open(candidate, _FLAGS, 0o666), candidate
        except FileExistsError:
            continue
    raise FileExistsError(f"no unused temporary name beside {path}")
