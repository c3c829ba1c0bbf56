"""Read grains' files from Python: checkpoints (.ckpt), accumulators (.acc) and fields.csv.

Pure standard library; columns come back as numpy arrays when numpy is installed, as lists
otherwise. The binary layouts are documented in docs/formats.md; this module follows them and
refuses (ValueError) a file whose magic bytes, format version or length do not match.

    import grains_io
    ck = grains_io.read_checkpoint("runs/x/state.ckpt")
    ck["particles"]["x"], ck["spec_toml"], ck["step"]
    acc = grains_io.read_accumulator("runs/x/cg.acc")
    acc["blocks"][0]["sums"]["Mass"]          # one value per cell, cell-major (ix fastest)
    f = grains_io.read_fields("runs/x/fields.csv")

Command line: `python3 grains_io.py FILE` prints a summary of the file.
"""

import csv
import struct
import sys
import warnings

try:  # optional: arrays instead of lists
    import numpy as _np
except ImportError:  # pragma: no cover - exercised where numpy is missing
    _np = None

CHECKPOINT_MAGIC = b"GRAINSCK"
CHECKPOINT_VERSIONS = (2, 3)  # 3: a state with a moving wall (plane shear)
ACCUMULATOR_MAGIC = b"GRAINSCG"
ACCUMULATOR_VERSIONS = (3, 4, 5, 6)
# Format 6's kernel shapes, by their index.
KERNELS = ("box", "gaussian", "lucy")

# The per-cell sums of an accumulator block, in their order (engine/src/cg/accumulator.rs, Sum).
SUMS = (
    "Area", "Number", "Mass", "MomX", "MomY", "VvXX", "VvXY", "VvYY",
    "VrXX", "VrXY", "VrYX", "VrYY", "RX", "RY", "RrXX", "RrXY", "RrYY",
    "FrXX", "FrXY", "FrYX", "FrYY",
)


def _array(values, dtype):
    return _np.asarray(values, dtype=dtype) if _np is not None else list(values)


class _Bincode:
    """bincode 2 with its standard configuration: little endian, variable-length integers."""

    def __init__(self, data):
        self.data = data
        self.at = 0

    def take(self, n):
        if self.at + n > len(self.data):
            raise ValueError("truncated: %d bytes wanted at offset %d of %d"
                             % (n, self.at, len(self.data)))
        chunk = self.data[self.at:self.at + n]
        self.at += n
        return chunk

    def u8(self):
        return self.take(1)[0]

    def uint(self):
        """u16/u32/u64/u128/usize: one byte below 251, else a tag (251..254) and 2/4/8/16 bytes."""
        first = self.u8()
        if first < 251:
            return first
        width = {251: 2, 252: 4, 253: 8, 254: 16}.get(first)
        if width is None:
            raise ValueError("bad integer tag %d at offset %d" % (first, self.at - 1))
        return int.from_bytes(self.take(width), "little")

    def f64(self):
        return struct.unpack("<d", self.take(8))[0]

    def boolean(self):
        b = self.u8()
        if b > 1:
            raise ValueError("bad bool %d" % b)
        return b == 1

    def string(self):
        return self.take(self.uint()).decode("utf-8")

    def byte_vec(self):
        return bytes(self.take(self.uint()))

    def option(self, read):
        return read() if self.boolean() else None

    def seq(self, read):
        return [read() for _ in range(self.uint())]

    def vec2(self):
        return (self.f64(), self.f64())


def _state(r, version=2):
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
        wall = r.option(lambda: dict(zip(("y", "vy", "x", "moved"),
                                         (r.f64(), r.f64(), r.f64(), r.vec2()))))
    n = len(bodies)
    particles = {
        "id": _array(ids, "u4"),
        "x": _array([b[0][0] for b in bodies], "f8"),
        "y": _array([b[0][1] for b in bodies], "f8"),
        "vx": _array([b[1][0] for b in bodies], "f8"),
        "vy": _array([b[1][1] for b in bodies], "f8"),
        "omega": _array([b[2] for b in bodies], "f8"),
        "radius": _array([b[3] for b in bodies], "f8"),
        "inv_mass": _array([b[4] for b in bodies], "f8"),
        "inv_inertia": _array([b[5] for b in bodies], "f8"),
        "mass": _array(mass, "f8"),
        "fx": _array([l[0][0] for l in loads], "f8"),
        "fy": _array([l[0][1] for l in loads], "f8"),
        "torque": _array([l[1] for l in loads], "f8"),
        "fixed": _array([0 if k < n_mobile else 1 for k in range(n)], "u1"),
    }
    return {
        "step": step,
        "particles": particles,
        "n_mobile": n_mobile,
        "ref_pos": ref_pos,
        "neighbor_rebuilds": rebuilds,
        "rng": {"key": key, "stream": stream, "word_pos": word_pos},
        "discharged": discharged,
        "wall": wall,
    }


def read_checkpoint(path):
    """A checkpoint: engine version, scene spec TOML, step, particles (columns), attachments
    (name -> raw bytes). The blake3 seal is checked when the `blake3` package is installed."""
    data = open(path, "rb").read()
    if data[:8] != CHECKPOINT_MAGIC:
        raise ValueError("%s: not a grains checkpoint (wrong magic bytes)" % path)
    r = _Bincode(data)
    r.at = 8
    version = struct.unpack("<I", r.take(4))[0]
    if version not in CHECKPOINT_VERSIONS:
        raise ValueError("%s: checkpoint format %d; this reader knows %s"
                         % (path, version, CHECKPOINT_VERSIONS))
    engine = r.take(struct.unpack("<H", r.take(2))[0]).decode()
    spec_toml = r.take(struct.unpack("<I", r.take(4))[0]).decode()
    body_len = struct.unpack("<Q", r.take(8))[0]
    body_start = r.at
    out = _state(r, version)
    out["attachments"] = dict(r.seq(lambda: (r.string(), r.byte_vec())))
    if r.at != body_start + body_len or len(data) != r.at + 32:
        raise ValueError("%s: body length mismatch (corrupt or a newer layout)" % path)
    out["seal_checked"] = _check_seal(path, data)
    out.update({"format_version": version, "engine_version": engine, "spec_toml": spec_toml})
    return out


def read_accumulator(path):
    """A coarse-graining accumulator part: its header (run identity, grid) and blocks, each
    with its per-cell sums by name (cell-major: cell = iy * nx + ix)."""
    data = open(path, "rb").read()
    if data[:8] != ACCUMULATOR_MAGIC:
        raise ValueError("%s: not a grains accumulator (wrong magic bytes)" % path)
    version = struct.unpack("<I", data[8:12])[0]
    if version not in ACCUMULATOR_VERSIONS:
        raise ValueError("%s: accumulator format %d; this reader knows %s"
                         % (path, version, ACCUMULATOR_VERSIONS))
    body_len = struct.unpack("<Q", data[12:20])[0]
    r = _Bincode(data)
    r.at = 20
    header = {
        "spec_digest": r.string(),
        "spec_toml": r.string(),
        "ensemble_seed": r.uint(),
        "grid": {"period": r.f64(), "nx": r.uint(), "y0": r.f64(), "ny": r.uint(),
                 "dy": r.f64()},
    }
    kind = r.uint()
    header["kind"] = {"replica": {"total": r.uint()}} if kind == 0 else "time_block"
    header["settle_time"] = r.f64()
    header["average_time"] = r.f64()
    header["sample_every"] = r.f64()
    header["time_blocks"] = r.uint()
    header["steady"] = r.option(lambda: {"window": r.f64(), "windows": r.uint(),
                                         "tolerance": r.f64(), "max_settle": r.f64()})
    # Format 5: the mean speed of the case's run from above the runs settled against (None:
    # the window criterion alone).
    header["steady_reference"] = (r.option(lambda: {"speed": r.f64(), "error": r.f64()})
                                  if version >= 5 else None)
    # Format 4: replicas branched from a mother state (None: each from its own preparation).
    header["branch"] = (r.option(lambda: {"mother_digest": r.string(), "mother_time": r.f64(),
                                          "kick": r.f64()})
                        if version >= 4 else None)
    # Format 6: the kernel and its width w (before it, the box at spacing = w, the grid's dy).
    header["kernel"] = ({"shape": KERNELS[r.uint()], "width": r.f64()} if version >= 6
                        else {"shape": "box", "width": header["grid"]["dy"]})

    def block():
        b = {"index": r.uint(), "samples": r.uint(), "settled_at": r.f64(),
             "steady": r.option(r.boolean)}
        sums = r.seq(r.f64)
        k = len(SUMS)
        cells = header["grid"]["nx"] * header["grid"]["ny"]
        if len(sums) != k * cells:
            raise ValueError("%s: block %d holds %d sums, its grid (%d cells x %d sums) %d"
                             % (path, b["index"], len(sums), cells, k, k * cells))
        b["sums"] = {name: _array(sums[i::k], "f8") for i, name in enumerate(SUMS)}
        return b

    blocks = r.seq(block)
    if r.at != 20 + body_len or len(data) != r.at + 32:
        raise ValueError("%s: body length mismatch (corrupt or a newer layout)" % path)
    seal = _check_seal(path, data)
    return {"format_version": version, "header": header, "blocks": blocks, "seal_checked": seal}


def read_fields(path):
    """fields.csv (written by `grains fields` and `grains reproduce`): column name -> array, any
    column order."""
    with open(path, newline="") as f:
        # Fields of a kernel other than the default begin with `# kernel=... spacing=...`.
        reader = csv.DictReader(line for line in f if not line.startswith("#"))
        rows = list(reader)
    if not rows:
        return {}
    for k, r in enumerate(rows):
        # A short row has None for its missing columns; a long one, extra values under None.
        if None in r or any(v is None for v in r.values()):
            raise ValueError("%s:%d: expected %d fields (a truncated or malformed row)"
                             % (path, k + 2, len(reader.fieldnames)))
    out = {}
    for name in rows[0]:
        try:
            out[name] = _array([float(r[name]) for r in rows], "f8")
        except ValueError:
            out[name] = [r[name] for r in rows]
    return out


def _check_seal(path, data):
    """Checks the file's blake3 seal; True if checked. Without the optional `blake3` package
    it cannot be, and a warning says so: a corrupt file then reads as wrong numbers."""
    try:
        import blake3  # optional
    except ImportError:
        warnings.warn("%s: blake3 seal NOT checked (pip install blake3): a corrupt file reads "
                      "as wrong numbers" % path, stacklevel=3)
        return False
    if blake3.blake3(data[:-32]).digest() != data[-32:]:
        raise ValueError("%s: blake3 seal does not match (corrupt file)" % path)
    return True


def _main(argv):
    if len(argv) != 2:
        print("usage: python3 grains_io.py FILE.ckpt|FILE.acc|fields.csv", file=sys.stderr)
        return 2
    try:
        return _show(argv[1])
    except (OSError, ValueError, UnicodeDecodeError) as e:
        print("error: %s" % e, file=sys.stderr)
        return 2


def _show(path):
    head = open(path, "rb").read(8)
    if head == CHECKPOINT_MAGIC:
        ck = read_checkpoint(path)
        print("checkpoint format %d, engine %s, step %d, %d grains (%d mobile)"
              % (ck["format_version"], ck["engine_version"], ck["step"],
                 len(ck["particles"]["x"]), ck["n_mobile"]))
    elif head == ACCUMULATOR_MAGIC:
        acc = read_accumulator(path)
        g = acc["header"]["grid"]
        print("accumulator format %d, %d blocks, grid %d x %d cells"
              % (acc["format_version"], len(acc["blocks"]), g["nx"], g["ny"]))
    else:
        f = read_fields(path)
        print("fields: %d columns, %d rows" % (len(f), len(next(iter(f.values()), []))))
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv))
