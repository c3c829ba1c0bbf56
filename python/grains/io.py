"""Readers of the files grains writes: checkpoints (.ckpt), accumulators (.acc), fields.csv and
per-particle dumps (.vtp, .xyz, .lammpstrj), as typed dataclasses holding numpy arrays.

The binary layouts are those of docs/formats.md, decoded here in Python; the engine itself
(through `grains._engine`) checks each binary file first (its blake3 seal and content
validators: a file `grains resume` or `grains fields` would refuse is refused here with the
engine's message) and gives a checkpoint's time and dt (dt follows from the lightest pair's
collision time, which only the engine computes).

    from grains.io import read_checkpoint, read_accumulator, read_fields, read_dump
    ck = read_checkpoint("runs/x/state.ckpt")
    ck.step, ck.time, ck.dt, ck.particles.x, ck.spec_toml
    acc = read_accumulator("runs/x/cg.acc")
    acc.blocks[0].sums["Mass"]          # one value per cell, cell-major (ix fastest)
    f = read_fields("runs/x/fields/fields.csv")
    f["vx"], f.grid("phi")              # a column; a field as an (ny, nx) array

Command line: `python -m grains FILE` prints a summary of the file (exit 2 on a bad file).
"""

from __future__ import annotations

import base64
import csv
import os
import re
import struct
import sys
import xml.etree.ElementTree as ET
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional, TypeVar, Union

import numpy as np

PathLike = Union[str, "os.PathLike[str]"]
T = TypeVar("T")

CHECKPOINT_MAGIC = b"GRAINSCK"
CHECKPOINT_VERSIONS = (2, 3)  # 3: a state with a moving wall (plane shear)
ACCUMULATOR_MAGIC = b"GRAINSCG"
ACCUMULATOR_VERSIONS = (3, 4, 5, 6)
# Format 6's coarse-graining kernel shapes, by their index (docs/fields.md).
KERNELS = ("box", "gaussian", "lucy")

# The per-cell sums of an accumulator block, in their order (engine/src/cg/accumulator.rs, Sum).
SUMS = (
    "Area", "Number", "Mass", "MomX", "MomY", "VvXX", "VvXY", "VvYY",
    "VrXX", "VrXY", "VrYX", "VrYY", "RX", "RY", "RrXX", "RrXY", "RrYY",
    "FrXX", "FrXY", "FrYX", "FrYY",
)


def _engine():
    # Imported on first use: `grains.io` itself imports without the compiled module.
    from grains import _engine as engine
    return engine


class _Bincode:
    """bincode 2 with its standard configuration: little endian, variable-length integers."""

    def __init__(self, data: bytes, at: int = 0) -> None:
        self.data = data
        self.at = at

    def take(self, n: int) -> bytes:
        if self.at + n > len(self.data):
            raise ValueError("truncated: %d bytes wanted at offset %d of %d"
                             % (n, self.at, len(self.data)))
        chunk = self.data[self.at:self.at + n]
        self.at += n
        return chunk

    def u8(self) -> int:
        return self.take(1)[0]

    def uint(self) -> int:
        """u16/u32/u64/u128/usize: one byte below 251, else a tag (251..254) and 2/4/8/16 bytes."""
        first = self.u8()
        if first < 251:
            return first
        width = {251: 2, 252: 4, 253: 8, 254: 16}.get(first)
        if width is None:
            raise ValueError("bad integer tag %d at offset %d" % (first, self.at - 1))
        return int.from_bytes(self.take(width), "little")

    def f64(self) -> float:
        return struct.unpack("<d", self.take(8))[0]

    def boolean(self) -> bool:
        b = self.u8()
        if b > 1:
            raise ValueError("bad bool %d" % b)
        return b == 1

    def string(self) -> str:
        return self.take(self.uint()).decode("utf-8")

    def byte_vec(self) -> bytes:
        return bytes(self.take(self.uint()))

    def option(self, read: Callable[[], T]) -> Optional[T]:
        return read() if self.boolean() else None

    def seq(self, read: Callable[[], T]) -> list[T]:
        return [read() for _ in range(self.uint())]

    def vec2(self) -> tuple[float, float]:
        return (self.f64(), self.f64())


@dataclass(frozen=True)
class Particles:
    """Every particle of a state, mobile first (`fixed` 0) then fixed (`fixed` 1), one array
    entry each. Units: d, sqrt(g d), sqrt(g/d), m, m g."""

    id: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    omega: np.ndarray
    radius: np.ndarray
    inv_mass: np.ndarray
    inv_inertia: np.ndarray
    mass: np.ndarray
    fx: np.ndarray
    fy: np.ndarray
    torque: np.ndarray
    fixed: np.ndarray

    def __len__(self) -> int:
        return len(self.x)


@dataclass(frozen=True)
class Wall:
    """The plane shear's moving top wall (engine/src/wall_drive.rs)."""

    y: float
    vy: float
    x: float
    moved: tuple[float, float]


@dataclass(frozen=True)
class RngState:
    """The world's random stream (ChaCha12: key, stream, word position)."""

    key: bytes
    stream: int
    word_pos: int


@dataclass(frozen=True)
class Checkpoint:
    """A checkpoint: its scene, state and clock, and its attachments (name -> raw bytes)."""

    format_version: int
    engine_version: str
    spec_toml: str
    step: int
    time: float
    dt: float
    particles: Particles
    n_mobile: int
    ref_pos: np.ndarray
    neighbor_rebuilds: int
    rng: RngState
    discharged: int
    wall: Optional[Wall]
    attachments: dict[str, bytes]


def _state(r: _Bincode, version: int) -> dict:
    """WorldState (engine/src/world.rs) and Particles (engine/src/particles.rs); format 3 adds
    the moving wall (engine/src/wall_drive.rs: y, v_y, x, moved) after `discharged`."""
    step = r.uint()
    bodies = r.seq(lambda: (r.vec2(), r.vec2(), r.f64(), r.f64(), r.f64(), r.f64()))
    loads = r.seq(lambda: (r.vec2(), r.f64()))
    ids = r.seq(r.uint)
    mass = r.seq(r.f64)
    n_mobile = r.uint()
    ref_pos = r.seq(r.vec2)
    rebuilds = r.uint()
    key = bytes(r.take(32))
    stream = r.uint()
    word_pos = r.uint()
    discharged = r.uint()
    wall = None
    if version >= 3:
        wall = r.option(lambda: Wall(r.f64(), r.f64(), r.f64(), r.vec2()))
    f8 = np.float64
    particles = Particles(
        # From 1, as in every file grains writes (a checkpoint stores them from 0).
        id=np.asarray(ids, dtype=np.uint32) + 1,
        x=np.array([b[0][0] for b in bodies], dtype=f8),
        y=np.array([b[0][1] for b in bodies], dtype=f8),
        vx=np.array([b[1][0] for b in bodies], dtype=f8),
        vy=np.array([b[1][1] for b in bodies], dtype=f8),
        omega=np.array([b[2] for b in bodies], dtype=f8),
        radius=np.array([b[3] for b in bodies], dtype=f8),
        inv_mass=np.array([b[4] for b in bodies], dtype=f8),
        inv_inertia=np.array([b[5] for b in bodies], dtype=f8),
        mass=np.asarray(mass, dtype=f8),
        fx=np.array([ld[0][0] for ld in loads], dtype=f8),
        fy=np.array([ld[0][1] for ld in loads], dtype=f8),
        torque=np.array([ld[1] for ld in loads], dtype=f8),
        fixed=(np.arange(len(bodies)) >= n_mobile).astype(np.uint8),
    )
    return {
        "step": step,
        "particles": particles,
        "n_mobile": n_mobile,
        "ref_pos": np.asarray(ref_pos, dtype=f8).reshape(-1, 2),
        "neighbor_rebuilds": rebuilds,
        "rng": RngState(key, stream, word_pos),
        "discharged": discharged,
        "wall": wall,
    }


def _checked(path: PathLike, check: Callable[[bytes], T], data: bytes) -> T:
    """The engine's check of a file's bytes, its message prefixed with the path."""
    engine = _engine()
    try:
        return check(data)
    except engine.GrainsError as e:
        raise engine.InputError("%s: %s" % (path, e)) from None


def read_checkpoint(path: PathLike) -> Checkpoint:
    """A checkpoint file (a run's state.ckpt): refused (InputError) where `grains resume` would
    refuse it, ValueError where its layout is not the documented one."""
    data = Path(path).read_bytes()
    if data[:8] != CHECKPOINT_MAGIC:
        raise ValueError("%s: not a grains checkpoint (wrong magic bytes)" % path)
    step, time, dt = _checked(path, _engine().checkpoint_clock, data)
    r = _Bincode(data, 8)
    version = struct.unpack("<I", r.take(4))[0]
    if version not in CHECKPOINT_VERSIONS:
        raise ValueError("%s: checkpoint format %d; this reader knows %s"
                         % (path, version, CHECKPOINT_VERSIONS))
    engine_version = r.take(struct.unpack("<H", r.take(2))[0]).decode()
    spec_toml = r.take(struct.unpack("<I", r.take(4))[0]).decode()
    body_len = struct.unpack("<Q", r.take(8))[0]
    body_start = r.at
    state = _state(r, version)
    attachments = dict(r.seq(lambda: (r.string(), r.byte_vec())))
    if r.at != body_start + body_len or len(data) != r.at + 32:
        raise ValueError("%s: body length mismatch (corrupt or a newer layout)" % path)
    if state["step"] != step:
        raise ValueError("%s: step %d decoded, the engine's %d" % (path, state["step"], step))
    return Checkpoint(format_version=version, engine_version=engine_version,
                      spec_toml=spec_toml, time=time, dt=dt, attachments=attachments, **state)


@dataclass(frozen=True)
class Grid:
    """The coarse-graining grid: `nx` × `ny` cells of height `dy` from `y0`, over one period."""

    period: float
    nx: int
    y0: float
    ny: int
    dy: float

    @property
    def cells(self) -> int:
        return self.nx * self.ny


@dataclass(frozen=True)
class SteadyCriterion:
    """The steady-state criterion a run settled with (`--until-steady`)."""

    window: float
    windows: int
    tolerance: float
    max_settle: float


@dataclass(frozen=True)
class SteadyReference:
    """The mean speed (and its error) of the same case approached from above."""

    speed: float
    error: float


@dataclass(frozen=True)
class Branch:
    """Replicas branched from a mother state: its digest, its time, the velocity kick."""

    mother_digest: str
    mother_time: float
    kick: float


@dataclass(frozen=True)
class Kernel:
    """The coarse-graining kernel an accumulator's sums were made with: its shape ("box",
    "gaussian", "lucy") and width w in d (the grid's spacing is `Grid.dy`)."""

    shape: str
    width: float


@dataclass(frozen=True)
class AccumulatorHeader:
    """Who made an accumulator: the run's identity and its averaging settings. `kind` is
    "time_block" (one run, `time_blocks` blocks) or "replica" (`replicas` in the ensemble)."""

    spec_digest: str
    spec_toml: str
    ensemble_seed: int
    grid: Grid
    kind: str
    replicas: Optional[int]
    settle_time: float
    average_time: float
    sample_every: float
    time_blocks: int
    steady: Optional[SteadyCriterion]
    steady_reference: Optional[SteadyReference]
    branch: Optional[Branch]
    kernel: Kernel


@dataclass(frozen=True)
class Block:
    """One block of an accumulator (a time block or a replica): its per-cell sums by name
    (`SUMS`), each an array of one value per cell (cell = iy * nx + ix)."""

    index: int
    samples: int
    settled_at: float
    steady: Optional[bool]
    sums: dict[str, np.ndarray]


@dataclass(frozen=True)
class Accumulator:
    """A coarse-graining accumulator (a run's cg.acc, an ensemble's part)."""

    format_version: int
    header: AccumulatorHeader
    blocks: list[Block]


def read_accumulator(path: PathLike) -> Accumulator:
    """An accumulator file: refused (InputError) where `grains fields` would refuse it."""
    data = Path(path).read_bytes()
    if data[:8] != ACCUMULATOR_MAGIC:
        raise ValueError("%s: not a grains accumulator (wrong magic bytes)" % path)
    _checked(path, _engine().check_accumulator, data)
    version = struct.unpack("<I", data[8:12])[0]
    if version not in ACCUMULATOR_VERSIONS:
        raise ValueError("%s: accumulator format %d; this reader knows %s"
                         % (path, version, ACCUMULATOR_VERSIONS))
    body_len = struct.unpack("<Q", data[12:20])[0]
    r = _Bincode(data, 20)
    spec_digest, spec_toml, ensemble_seed = r.string(), r.string(), r.uint()
    grid = Grid(period=r.f64(), nx=r.uint(), y0=r.f64(), ny=r.uint(), dy=r.f64())
    replicas = r.uint() if r.uint() == 0 else None
    settle_time, average_time, sample_every, time_blocks = r.f64(), r.f64(), r.f64(), r.uint()
    steady = r.option(lambda: SteadyCriterion(r.f64(), r.uint(), r.f64(), r.f64()))
    # Format 5: the mean speed of the case's run from above the runs settled against.
    steady_reference = (r.option(lambda: SteadyReference(r.f64(), r.f64()))
                        if version >= 5 else None)
    # Format 4: replicas branched from a mother state.
    branch = (r.option(lambda: Branch(r.string(), r.f64(), r.f64())) if version >= 4 else None)
    # Format 6: the kernel and its width (before it, the box at spacing = w = the grid's dy).
    kernel = (Kernel(KERNELS[r.uint()], r.f64()) if version >= 6 else Kernel("box", grid.dy))
    header = AccumulatorHeader(
        spec_digest=spec_digest, spec_toml=spec_toml, ensemble_seed=ensemble_seed, grid=grid,
        kind="time_block" if replicas is None else "replica", replicas=replicas,
        settle_time=settle_time, average_time=average_time, sample_every=sample_every,
        time_blocks=time_blocks, steady=steady, steady_reference=steady_reference,
        branch=branch, kernel=kernel)

    def block() -> Block:
        index, samples, settled_at = r.uint(), r.uint(), r.f64()
        steady_block = r.option(r.boolean)
        sums = np.asarray(r.seq(r.f64), dtype=np.float64)
        k = len(SUMS)
        if len(sums) != k * grid.cells:
            raise ValueError("%s: block %d holds %d sums, its grid (%d cells x %d sums) %d"
                             % (path, index, len(sums), grid.cells, k, k * grid.cells))
        return Block(index, samples, settled_at, steady_block,
                     {name: sums[i::k].copy() for i, name in enumerate(SUMS)})

    blocks = r.seq(block)
    if r.at != 20 + body_len or len(data) != r.at + 32:
        raise ValueError("%s: body length mismatch (corrupt or a newer layout)" % path)
    return Accumulator(format_version=version, header=header, blocks=blocks)


@dataclass(frozen=True)
class Fields:
    """Coarse-grained fields, one value per cell, cell-major (ix fastest): the columns of
    fields.csv (x, y, samples, keep where `grains fields` wrote it, then every field of
    `grains._engine.FIELD_NAMES` and its standard error NAME_err). `nx`, `ny`: the grid.
    `blocks`: the blocks the errors come from (None: not known, as from a CSV file)."""

    columns: dict[str, np.ndarray]
    nx: int
    ny: int
    blocks: Optional[int] = None

    def __getitem__(self, name: str) -> np.ndarray:
        return self.columns[name]

    def __contains__(self, name: str) -> bool:
        return name in self.columns

    def grid(self, name: str) -> np.ndarray:
        """Column `name` as an (ny, nx) array: [iy, ix]."""
        return self.columns[name].reshape(self.ny, self.nx)


def read_fields(path: PathLike) -> Fields:
    """fields.csv (written by `grains fields` and `grains reproduce`), any column order; a
    truncated or malformed row is refused (ValueError naming its line)."""
    with open(path, newline="") as f:
        # Fields of a kernel other than the default begin with `# kernel=… spacing=…`.
        reader = csv.DictReader(line for line in f if not line.startswith("#"))
        rows = list(reader)
        names = list(reader.fieldnames or [])
    for k, row in enumerate(rows):
        # A short row has None for its missing columns; a long one, extra values under None.
        if None in row or any(v is None for v in row.values()):
            raise ValueError("%s:%d: expected %d fields (a truncated or malformed row)"
                             % (path, k + 2, len(names)))
    try:
        columns = {name: np.array([float(row[name]) for row in rows]) for name in names}
    except ValueError as e:
        raise ValueError("%s: a value is not a number (%s)" % (path, e)) from None
    # Cell-major rows: the first row of the second cell row is where y first changes.
    y = columns.get("y", np.zeros(0))
    nx = next((k for k in range(1, len(y)) if y[k] != y[0]), len(y))
    if nx == 0 or len(y) % nx:
        raise ValueError("%s: %d rows are not whole rows of %d cells" % (path, len(y), nx))
    return Fields(columns, nx, len(y) // nx)


@dataclass(frozen=True)
class Dump:
    """One per-particle dump (`grains run --dump`): every grain's columns, in one order. `step`
    and `time` from the file (a VTP file's step from its name particles-STEP.vtp). x is wrapped
    into the periodic cell."""

    step: int
    time: float
    id: np.ndarray
    radius: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    omega: np.ndarray
    fixed: np.ndarray
    speed: np.ndarray

    def __len__(self) -> int:
        return len(self.x)


def _dump(step: int, time: float, cols: dict[str, list]) -> Dump:
    f8 = np.float64
    return Dump(step=step, time=time, id=np.asarray(cols["id"], dtype=np.uint32),
                radius=np.asarray(cols["radius"], dtype=f8), x=np.asarray(cols["x"], dtype=f8),
                y=np.asarray(cols["y"], dtype=f8), vx=np.asarray(cols["vx"], dtype=f8),
                vy=np.asarray(cols["vy"], dtype=f8), omega=np.asarray(cols["omega"], dtype=f8),
                fixed=np.asarray(cols["fixed"], dtype=np.uint8),
                speed=np.asarray(cols["speed"], dtype=f8))


def _read_xyz(path: Path) -> Dump:
    lines = path.read_text().splitlines()
    n = int(lines[0])
    meta = dict(re.findall(r'(\w+)=("[^"]*"|\S+)', lines[1]))
    body = [ln.split() for ln in lines[2:2 + n]]
    if len(body) != n or any(len(r) != 12 for r in body):
        raise ValueError("%s: expected %d rows of 12 columns" % (path, n))
    # species x y z vx vy vz id radius omega fixed speed
    names = ("x", "y", None, "vx", "vy", None, "id", "radius", "omega", "fixed", "speed")
    cols = {name: [r[k + 1] for r in body] for k, name in enumerate(names) if name}
    return _dump(int(meta["Step"]), float(meta["Time"]), cols)


def _read_lammps(path: Path) -> Dump:
    lines = path.read_text().splitlines()

    def after(item: str) -> int:
        # The line after "ITEM: ITEM" (the ATOMS line goes on with the column names).
        return next(k for k, ln in enumerate(lines)
                    if ln == "ITEM: " + item or ln.startswith("ITEM: %s " % item)) + 1

    step, time = int(lines[after("TIMESTEP")]), float(lines[after("TIME")])
    n = int(lines[after("NUMBER OF ATOMS")])
    start = after("ATOMS")
    header = lines[start - 1].split()[2:]
    body = [ln.split() for ln in lines[start:start + n]]
    if len(body) != n or any(len(r) != len(header) for r in body):
        raise ValueError("%s: expected %d rows of %d columns" % (path, n, len(header)))
    cols = {name: [r[k] for r in body] for k, name in enumerate(header)}
    cols["omega"] = cols["omegaz"]
    return _dump(step, time, cols)


# VTK's DataArray types, as struct codes (little-endian).
_VTK_TYPES = {"Float64": "d", "Float32": "f", "Int64": "q", "Int32": "i", "UInt64": "Q",
              "UInt32": "I", "Int8": "b", "UInt8": "B"}


def _vtp_values(array: ET.Element, zlib_compressed: bool) -> list:
    """A DataArray's values: ascii text, or base64 binary with a UInt64 byte count
    (`--vtp-encoding binary`), or VTK's zlib blocks (`--vtp-encoding zlib`)."""
    text = (array.text or "").strip()
    if array.get("format", "ascii") == "ascii":
        return text.split()
    code = _VTK_TYPES[array.get("type", "Float64")]
    if zlib_compressed:
        # Header: blocks, block size, last block's size, each block's compressed size (UInt64).
        blocks = struct.unpack("<Q", base64.b64decode(text[:12])[:8])[0]
        header_len = -(-8 * (3 + blocks) // 3) * 4
        words = struct.unpack("<%dQ" % (3 + blocks),
                              base64.b64decode(text[:header_len])[:8 * (3 + blocks)])
        data = base64.b64decode(text[header_len:])
        raw, at = b"", 0
        for size in words[3:]:
            raw += zlib.decompress(data[at:at + size])
            at += size
    else:
        data = base64.b64decode(text)
        size = struct.unpack("<Q", data[:8])[0]
        raw = data[8:8 + size]
    width = struct.calcsize("<" + code)
    return list(struct.unpack("<%d%s" % (len(raw) // width, code), raw))


def _read_vtp(path: Path) -> Dump:
    root = ET.parse(path).getroot()
    zlib_compressed = root.get("compressor") == "vtkZLibDataCompressor"
    arrays = {a.get("Name"): _vtp_values(a, zlib_compressed) for a in root.iter("DataArray")}
    points_array = root.find(".//Points/DataArray")
    if points_array is None:
        raise ValueError("%s: a VTP dump without a Points array" % path)
    points = [float(v) for v in _vtp_values(points_array, zlib_compressed)]
    velocity = [float(v) for v in arrays["velocity"]]
    match = re.search(r"particles-(\d+)\.vtp$", path.name)
    if match is None:
        raise ValueError("%s: a VTP dump is named particles-STEP.vtp (its step)" % path)
    cols = {"x": points[0::3], "y": points[1::3], "vx": velocity[0::3], "vy": velocity[1::3]}
    for name in ("id", "radius", "omega", "fixed", "speed"):
        cols[name] = arrays[name]
    return _dump(int(match.group(1)), float(arrays["TIME"][0]), cols)


def read_dump(path: PathLike) -> Dump:
    """One dump file: .vtp (ParaView), .xyz (extended XYZ) or .lammpstrj (LAMMPS dump text)."""
    p = Path(path)
    readers = {".vtp": _read_vtp, ".xyz": _read_xyz, ".lammpstrj": _read_lammps}
    if p.suffix not in readers:
        raise ValueError("%s: a dump is .vtp, .xyz or .lammpstrj" % path)
    try:
        return readers[p.suffix](p)
    except (KeyError, IndexError, StopIteration, AttributeError, ET.ParseError) as e:
        raise ValueError("%s: not a grains dump (%s: %s)" % (path, type(e).__name__, e)) from None


def read_dumps(folder: PathLike) -> list[Dump]:
    """Every dump in a run's dump/ folder, by step."""
    files = sorted(p for p in Path(folder).glob("particles-*")
                   if p.suffix in (".vtp", ".xyz", ".lammpstrj"))
    return [read_dump(p) for p in files]


def _show(path: str) -> None:
    head = Path(path).read_bytes()[:8]
    if head == CHECKPOINT_MAGIC:
        ck = read_checkpoint(path)
        print("checkpoint format %d, engine %s, step %d (time %r, dt %r), %d grains (%d mobile)"
              % (ck.format_version, ck.engine_version, ck.step, ck.time, ck.dt,
                 len(ck.particles), ck.n_mobile))
    elif head == ACCUMULATOR_MAGIC:
        acc = read_accumulator(path)
        g = acc.header.grid
        print("accumulator format %d, %d blocks, grid %d x %d cells"
              % (acc.format_version, len(acc.blocks), g.nx, g.ny))
    elif Path(path).suffix in (".vtp", ".xyz", ".lammpstrj"):
        d = read_dump(path)
        print("dump: step %d, time %r, %d grains" % (d.step, d.time, len(d)))
    else:
        f = read_fields(path)
        print("fields: %d columns, %d x %d cells" % (len(f.columns), f.nx, f.ny))


def main(argv: list[str]) -> int:
    """`python -m grains FILE`: a one-line summary, or a one-line error and exit 2."""
    if len(argv) != 2:
        print("usage: python -m grains FILE.ckpt|FILE.acc|fields.csv|DUMP", file=sys.stderr)
        return 2
    try:
        _show(argv[1])
    except (OSError, ValueError, UnicodeDecodeError, _engine().GrainsError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 2
    return 0
