"""Every layer of a map with its geometry in one numpy ``.npz`` file, and back.

The file is what ``numpy.savez_compressed`` writes, so any numpy (no offroad) reads it:

- one 2-D array per layer, shape (height, width), element [iy, ix], row 0 at the lowest y, in the
  layer's own dtype (float32; ``obstacle_mask`` uint8). From a ``TerrainMapper`` (or any object
  with its accessors, e.g. a pipeline's ``mapper()``) the layers are, where the object has them:
  ``height_filled``, ``certainty_filled``, ``slope``, ``gradient_x``, ``gradient_y``,
  ``step_height``, ``obstacle_mask``, ``cost`` (inf = lethal) and the fused layers
  ``fused_max_height_m``, ``fused_min_height_m``, ``fused_certainty``, ``fused_obstacle``.
  Unknown height is NaN, unknown certainty 0 (docs/conventions.md).
- the geometry, each a 0-d array: ``origin_x_m``, ``origin_y_m`` (float64, metres: the map-frame
  corner of cell (0, 0), its lowest x and y), ``resolution_m`` (float64, cell edge in metres),
  ``width``, ``height`` (int64, cells along x and rows), ``origin_gx``, ``origin_gy`` (int64, the
  global cell of cell (0, 0): gx = floor(x / resolution_m)) and ``frame`` (a string: the frame the
  map is placed in, e.g. ``"map"`` or ``"odom"``).
- any extra arrays given by keyword, stored as given (any shape).

``cell (ix, iy)`` covers x in [origin_x_m + ix * resolution_m, origin_x_m + (ix + 1) *
resolution_m), and likewise y: ``plt.imshow(layer, origin="lower", extent=(x0, x0 + width * r,
y0, y0 + height * r))`` draws it in place.
"""

import numpy as np

GEOMETRY_KEYS = ("origin_x_m", "origin_y_m", "resolution_m", "width", "height", "origin_gx",
                 "origin_gy", "frame")

_MAPPER_LAYERS = ("height_filled", "certainty_filled", "slope", "gradient_x", "gradient_y",
                  "step_height", "obstacle_mask", "cost")
_FUSED_LAYERS = ("max_height_m", "min_height_m", "certainty", "obstacle")
_INTEGER_KEYS = ("width", "height", "origin_gx", "origin_gy")


def _geometry_dict(geometry, frame):
    """The stored geometry of a GridGeometry (or of a dict with its fields, e.g. load_npz's)."""
    fields = ("width", "height", "resolution_m", "origin_gx", "origin_gy")
    if isinstance(geometry, dict):
        missing = [k for k in fields if k not in geometry]
        if missing:
            raise ValueError(f"geometry: missing {', '.join(missing)}")
        values = {k: geometry[k] for k in fields}
    else:
        values = {k: getattr(geometry, k) for k in fields}
    out = {k: int(values[k]) for k in _INTEGER_KEYS}
    out["resolution_m"] = float(values["resolution_m"])
    if not out["resolution_m"] > 0 or out["width"] < 1 or out["height"] < 1:
        raise ValueError(f"geometry: needs width, height >= 1 and resolution_m > 0, got {values}")
    # Computed as GridGeometry.origin_x_m computes it: the cell index times the resolution.
    out["origin_x_m"] = out["origin_gx"] * out["resolution_m"]
    out["origin_y_m"] = out["origin_gy"] * out["resolution_m"]
    out["frame"] = str(frame)
    return out


def _mapper_layers(mapper):
    """Every layer accessor a TerrainMapper-like object has, as (name, array) pairs."""
    layers = {name: np.asarray(getattr(mapper, name)()) for name in _MAPPER_LAYERS
              if callable(getattr(mapper, name, None))}
    if callable(getattr(mapper, "fused", None)):
        fused = mapper.fused()
        for name in _FUSED_LAYERS:
            if hasattr(fused, name):
                layers["fused_" + name] = np.asarray(getattr(fused, name))
    return layers


def save_npz(path, source, frame="map", geometry=None, **extra):
    """Writes every layer of ``source`` with its geometry to ``path`` (a .npz; keys in the module
    docstring).

    ``source``: a TerrainMapper (or an object with its layer accessors and ``geometry()``), whose
    layers are copied as they are now; or a dict {name: 2-D array} with ``geometry`` (a
    GridGeometry, or the geometry dict load_npz returns). ``frame``: the frame the map lies in.
    ``extra``: more arrays (or numbers) to store under their keyword names.

    Raises ValueError when a layer's shape is not (height, width), a key is used twice or is a
    geometry key, or a dict comes without ``geometry``; TypeError for another kind of source.
    """
    if isinstance(source, dict):
        if geometry is None:
            raise ValueError("geometry: required when source is a dict of arrays")
        layers = {str(k): np.asarray(v) for k, v in source.items()}
    elif callable(getattr(source, "geometry", None)):
        if geometry is not None:
            raise ValueError("geometry: a mapper gives its own; pass geometry only with a dict")
        geometry = source.geometry()
        layers = _mapper_layers(source)
    else:
        raise TypeError(f"source: expected a TerrainMapper or a dict of arrays, got "
                        f"{type(source).__name__}")
    stored = _geometry_dict(geometry, frame)
    shape = (stored["height"], stored["width"])
    for name, array in layers.items():
        if name in GEOMETRY_KEYS:
            raise ValueError(f"{name}: is a geometry key, not a layer name")
        if array.shape != shape:
            raise ValueError(f"{name}: expected shape {shape} (height, width), got {array.shape}")
    for name in extra:
        if name in GEOMETRY_KEYS or name in layers:
            raise ValueError(f"{name}: already stored (a geometry key or a layer)")
    extras = {k: np.asarray(v) for k, v in extra.items()}
    for name, array in list(layers.items()) + list(extras.items()):
        if array.dtype.hasobject:
            raise ValueError(f"{name}: holds Python objects; only numbers and strings are stored")
    arrays = {k: np.asarray(v) for k, v in stored.items()}
    arrays.update(layers)
    arrays.update(extras)
    np.savez_compressed(path, **arrays)


def load_npz(path):
    """Reads a file save_npz wrote: returns (arrays, geometry), arrays = {name: numpy array} (the
    layers and the extras), geometry = {origin_x_m, origin_y_m, resolution_m: float; width,
    height, origin_gx, origin_gy: int; frame: str}. Raises ValueError naming a missing geometry
    key (the file is then not one of save_npz's)."""
    with np.load(path, allow_pickle=False) as npz:
        missing = [k for k in GEOMETRY_KEYS if k not in npz.files]
        if missing:
            raise ValueError(f"{path}: not an offroad .npz, missing {', '.join(missing)}")
        geometry = {k: npz[k].item() for k in GEOMETRY_KEYS}
        arrays = {k: npz[k] for k in npz.files if k not in GEOMETRY_KEYS}
    geometry["frame"] = str(geometry["frame"])
    for key in _INTEGER_KEYS:
        geometry[key] = int(geometry[key])
    return arrays, geometry
