"""grains from Python: drive the engine (`Scene`, `Simulation`) and read the files it writes
(`read_checkpoint`, `read_accumulator`, `read_fields`, `read_dump`). Reference: docs/python.md.

    import grains
    scene = grains.Scene.builtin("silo")
    scene.set("orifice", 8.0)
    sim = grains.Simulation(scene)
    sim.step(1000)               # the GIL is released while stepping
    print(sim.digest())          # the digest `grains run` prints
"""

from grains._engine import (
    FIELD_NAMES,
    FaultError,
    GrainsError,
    InputError,
    Scene,
    Simulation,
    __version__,
)
from grains.io import (
    SUMS,
    Accumulator,
    AccumulatorHeader,
    Block,
    Branch,
    Checkpoint,
    Dump,
    Fields,
    Grid,
    Kernel,
    Particles,
    RngState,
    SteadyCriterion,
    SteadyReference,
    Wall,
    read_accumulator,
    read_checkpoint,
    read_dump,
    read_dumps,
    read_fields,
)

__all__ = [
    "FIELD_NAMES", "SUMS", "FaultError", "GrainsError", "InputError", "Scene", "Simulation",
    "__version__", "Accumulator", "AccumulatorHeader", "Block", "Branch", "Checkpoint", "Dump",
    "Fields", "Grid", "Kernel", "Particles", "RngState", "SteadyCriterion", "SteadyReference", "Wall",
    "read_accumulator", "read_checkpoint", "read_dump", "read_dumps", "read_fields",
]
