"""lognav: reproducibility package of LOG-Nav (layout-aware object-goal navigation)."""

import os as _os

# open3d's OpenMP threads spin by default, which makes raycasting and TSDF many times slower when
# another process shares the two cores; a passive wait policy avoids it.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"
