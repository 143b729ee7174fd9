"""rigidsweep: as-rigid-as-possible deformation of planar triangle/quad meshes and all-hex meshes
by sweeping, with numpy arrays in and out.

    import rigidsweep as rs
    V, F = rs.read_mesh("examples/bar.obj")
    X, report = rs.deform(V, F, handles, targets, method="paper")
    nodes, hexes, report = rs.sweep("examples/sweep_circle_to_square.json")

Functions: read_mesh, write_mesh, read_hex_mesh, write_hex_mesh, deform, read_handles,
default_options, sweep (also of CAD files), classify (a CAD file's volumes), quality,
has_outline_meshing, has_exodus_support. Classes: Deformer, HexMesh, SweepResult. Exceptions: Error and its subclasses InvalidInputError (a ValueError),
ParseError, InvalidMeshError, HandleError, NoValidResultError (a RuntimeError), SolverError,
IoError (an OSError; also rigidsweep.IOError). docs/PYTHON.md has the details; help() on each
name has its arguments and defaults.
"""
from ._rigidsweep import (  # noqa: F401
    __version__,
    Deformer,
    Error,
    HandleError,
    HexMesh,
    InvalidInputError,
    InvalidMeshError,
    IoError,
    IOError,
    NoValidResultError,
    ParseError,
    SolverError,
    SweepResult,
    classify,
    default_options,
    deform,
    has_exodus_support,
    has_outline_meshing,
    quality,
    read_handles,
    read_hex_mesh,
    read_mesh,
    sweep,
    write_hex_mesh,
    write_mesh,
)

# IOError is left out of __all__: `from rigidsweep import *` would shadow the builtin.
__all__ = [
    "Deformer", "Error", "HandleError", "HexMesh", "InvalidInputError", "InvalidMeshError", "IoError",
    "NoValidResultError", "ParseError", "SolverError", "SweepResult", "classify", "default_options", "deform",
    "has_exodus_support", "has_outline_meshing", "quality", "read_handles", "read_hex_mesh", "read_mesh",
    "sweep", "write_hex_mesh", "write_mesh",
]
