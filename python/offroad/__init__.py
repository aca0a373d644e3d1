"""offroad: fast local mapping and planning for ground robots in unknown off-road terrain.

The C++ library's components on numpy arrays (docs/python.md). Arrays of grids are float32,
shape (height, width), element [iy, ix], row 0 at the lowest y; a grid returned by an object is a
read-only view of that object's buffer, which its next update changes (copy it to keep it).
"""

from ._offroad import *  # noqa: F401,F403  (the compiled module's names are the package's)
from ._offroad import __version__  # noqa: F401
from .npz import save_npz, load_npz  # noqa: F401  (every layer with its geometry)
