"""Files: atomic writes (never a half-written result) and the posed RGB-D recording format.

Below every other subpackage: scenes, memory, explore and eval all write files through it, and
the recording format is read by memory and written by explore.
"""

from .atomic import atomic_write_bytes, atomic_write_text
from .cache import cache_dir, cache_root
from .recording import Frame, Recording, RecordingError, RecordingWriter, read_recording

__all__ = ["Frame", "Recording", "RecordingError", "RecordingWriter", "atomic_write_bytes", "atomic_write_text",
           "cache_dir", "cache_root", "read_recording"]
