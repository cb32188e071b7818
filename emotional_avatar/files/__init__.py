"""Writing the files the project makes: one atomic writer, and checks on output paths before any work.

- ``write.py``   ``atomic_write`` (a context manager) and ``write_bytes``/``write_text``: a temp file
                 beside the target, flush + fsync, then ``os.replace``, so a kill or a full disk leaves
                 the previous file as it was; ``atomic_path`` for writers that want a file name (Blender,
                 OpenCV), with ``keep_backup`` keeping the previous ``.blend`` as ``.blend1``, ``.blend2``, ...
- ``check.py``   ``check_output``: the path can be written and is none of the command's inputs.
- ``read.py``    ``read_json``/``parse_json``: bounded size and nesting, no NaN/Infinity literals.
- ``temp.py``    ``private_temp_dir``/``unique_temp_file``: the user's own 0700 temp folder, fresh names.
"""

from .check import check_output, check_outputs, same_file
from .read import parse_json, read_json
from .temp import private_temp_dir, unique_temp_file
from .write import atomic_path, atomic_write, keep_backup, write_bytes, write_text

__all__ = ["atomic_path", "atomic_write", "check_output", "check_outputs", "keep_backup", "parse_json",
           "private_temp_dir", "read_json", "same_file", "unique_temp_file", "write_bytes", "write_text"]
