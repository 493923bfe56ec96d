"""BL programs as controllers: blc -> C -> a cached shared library, bound by its manifest."""
from __future__ import annotations

import ctypes
import fcntl
import glob
import hashlib
import json
import os
import shutil
import subprocess
import sys
import tempfile

import numpy as np

from .model import NLEGS
from .sensors import ANALOG_SLICES, SENSOR_SHAPES, SWITCH_SLICES, as_dict

from blc.paths import RUNTIME as _RUNTIME

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# bl_runtime.h and the platform sources: the installed blc's copy (blc/data/runtime_c), else the
# checkout's, where blc.paths finds them
RUNTIME = str(_RUNTIME)
# the built libraries: build/sim/ of a checkout; an installed sim_harness (ROOT is site-packages)
# builds into the user's cache
BUILD = (os.path.join(ROOT, "build", "sim") if os.path.isfile(os.path.join(ROOT, "pyproject.toml"))
         else os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"),
                           "blc", "sim"))
CFLAGS = ["-O2", "-std=c99", "-fPIC", "-shared"]
# 0.1 degree servo steps -> radians
UNIT_RAD = np.pi / 1800.0


class ControllerError(Exception):
    """A program could not be compiled, built or bound to the simulated robot."""


# --- the manifest's types as numpy dtypes ------------------------------------------------------

def _int_dtype(name: str) -> np.dtype:
    signed, bits = name[0] == "i", int(name[1:])
    return np.dtype(f"{'i' if signed else 'u'}{bits // 8}")


def dtype_of(t: dict) -> np.dtype:
    """The numpy dtype with the exact size and layout of a manifest TYPE."""
    k = t["kind"]
    if k == "int":
        dt = np.dtype(f"{'i' if t['signed'] else 'u'}{t['size']}")
    elif k == "bool":
        dt = np.dtype("u1")
    elif k == "float":
        dt = np.dtype({4: "f4", 8: "f8"}[t["size"]])
    elif k in ("fixed", "enum"):
        dt = _int_dtype(t["storage"])
    elif k == "array":
        dt = np.dtype((dtype_of(t["elem"]), (t["len"],)))
    elif k == "struct":
        dt = struct_dtype(t["fields"], t["size"])
    else:
        raise ControllerError(f"manifest type kind `{k}` is unknown to the harness")
    if dt.itemsize != t["size"]:
        raise ControllerError(f"manifest type {t} has size {t['size']}, numpy lays it out in {dt.itemsize}")
    return dt


def struct_dtype(fields: list, size: int) -> np.dtype:
    if not fields:
        return np.dtype((np.void, max(size, 1)))
    return np.dtype({"names": [f["name"] for f in fields], "formats": [dtype_of(f["type"]) for f in fields],
                     "offsets": [f["offset"] for f in fields], "itemsize": max(size, 1)})


def _scalar_kind(t: dict) -> dict:
    while t["kind"] == "array":
        t = t["elem"]
    return t


def _shape(t: dict) -> tuple:
    s = []
    while t["kind"] == "array":
        s.append(t["len"])
        t = t["elem"]
    return tuple(s)


def _scale(t: dict) -> float:
    t = _scalar_kind(t)
    return float(2 ** t["frac_bits"]) if t["kind"] == "fixed" else 1.0


# --- building --------------------------------------------------------------------------------

def find_blc() -> list:
    here = os.path.join(os.path.dirname(sys.executable), "blc")
    if os.path.exists(here):
        return [here]
    found = shutil.which("blc")
    if found:
        return [found]
    raise ControllerError("the BL compiler `blc` is not installed (expected next to "
                          f"{sys.executable}); run `pip install -e .` in the repository")


def _run(cmd: list, what: str) -> str:
    try:
        p = subprocess.run(cmd, capture_output=True, text=True)
    except OSError as e:
        raise ControllerError(f"{what}: cannot run {cmd[0]}: {e}") from None
    if p.returncode != 0:
        msg = (p.stderr or p.stdout).rstrip()
        raise ControllerError(f"{what} failed (exit {p.returncode}):\n{msg}")
    return p.stdout


def runtime_sources() -> list:
    """The runtime's C files a simulation library links: its core and the sim platform."""
    srcs = sorted(glob.glob(os.path.join(RUNTIME, "src", "*.c")))
    srcs += sorted(glob.glob(os.path.join(RUNTIME, "*.c")))
    srcs += sorted(p for p in glob.glob(os.path.join(RUNTIME, "platform", "*.c"))
                   if "sim" in os.path.basename(p))
    return srcs


def build_library(c_path: str, manifest: dict, cc: str | None = None, runtime: bool = True) -> str:
    """Compile generated C with the runtime into build/sim/<program>-<hash>/, reusing a hit."""
    cc = cc or os.environ.get("CC", "cc")
    srcs = [os.path.abspath(c_path)] + (runtime_sources() if runtime else [])
    h = hashlib.sha256()
    for s in srcs:
        with open(s, "rb") as f:
            h.update(os.path.basename(s).encode() + b"\0" + f.read())
    for hdr in sorted(glob.glob(os.path.join(os.path.dirname(os.path.abspath(c_path)), "*.h"))
                      + glob.glob(os.path.join(RUNTIME, "include", "*.h"))):
        with open(hdr, "rb") as f:
            h.update(os.path.basename(hdr).encode() + b"\0" + f.read())
    h.update(" ".join([cc] + CFLAGS).encode())
    out_dir = os.path.join(BUILD, f"{manifest['program']}-{h.hexdigest()[:16]}")
    lib = os.path.join(out_dir, f"lib{manifest['program']}.so")
    if os.path.exists(lib):
        return lib
    os.makedirs(out_dir, exist_ok=True)
    # one build a machine: processes that want the same library at once (the workers of a batch on
    # a fresh node) wait for the first one's instead of compiling it again
    with open(os.path.join(out_dir, ".lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if os.path.exists(lib):
            return lib
        tmp = lib + f".tmp{os.getpid()}"
        inc = ["-I", os.path.join(RUNTIME, "include"), "-I", os.path.dirname(os.path.abspath(c_path))]
        _run([cc] + CFLAGS + inc + srcs + ["-o", tmp, "-lm"], f"building {os.path.basename(c_path)}")
        with open(os.path.join(out_dir, "manifest.json"), "w") as f:
            json.dump(manifest, f, indent=1, sort_keys=True)
        os.replace(tmp, lib)
    return lib


def program_sources(c_path: str) -> dict:
    """The generated C and the headers beside it, by file name: what a controller travels as."""
    out = {}
    for p in [c_path] + sorted(glob.glob(os.path.join(os.path.dirname(os.path.abspath(c_path)), "*.h"))):
        with open(p, "rb") as f:
            out[os.path.basename(p)] = f.read()
    return out


def compile_program(bl_path: str) -> tuple[str, dict]:
    """blc a .bl program to C and its manifest, then build the library; returns (lib, manifest)."""
    if not os.path.isfile(bl_path):
        raise ControllerError(f"program not found: {bl_path}")
    blc = find_blc()
    bl_abs = os.path.abspath(bl_path)
    with tempfile.TemporaryDirectory(prefix="blc-sim-") as tmp:
        stem = os.path.splitext(os.path.basename(bl_path))[0]
        c_path = os.path.join(tmp, f"{stem}.c")
        m_path = os.path.join(tmp, "manifest.json")
        _run(blc + [bl_abs, "-o", c_path, "--manifest", m_path], f"blc {bl_path}")
        try:
            with open(m_path) as f:
                manifest = json.load(f)
        except ValueError as e:
            raise ControllerError(f"blc --emit manifest {bl_path} printed no JSON: {e}") from None
        # blc names its outputs after the program, which may differ from the file's stem
        cs = glob.glob(os.path.join(tmp, "*.c"))
        if not os.path.exists(c_path) and len(cs) == 1:
            c_path = cs[0]
        lib = build_library(c_path, manifest)
        _SOURCES[lib] = program_sources(c_path)
        return lib, manifest


def load_program(path: str) -> "CController":
    """A .bl file through blc, or a .c file with its manifest beside it (P.manifest.json)."""
    if path.endswith(".c"):
        mpath = path[:-2] + ".manifest.json"
        if not os.path.isfile(path):
            raise ControllerError(f"program not found: {path}")
        try:
            with open(mpath) as f:
                manifest = json.load(f)
        except (OSError, ValueError) as e:
            raise ControllerError(f"cannot read the manifest {mpath}: {e}") from None
        lib = build_library(path, manifest)
        _SOURCES[lib] = program_sources(path)
        return CController(lib, manifest, name=path)
    lib, manifest = compile_program(path)
    return CController(lib, manifest, name=path)


# --- travelling: a controller pickled for another process (engine.py's Ray workers) ------------

_SOURCES: dict = {}     # library path -> the C it was built from (program_sources)
_SHIPPED: dict = {}     # (sources, manifest) digest -> the library built or found for them here


def _digest(sources: dict, manifest: dict) -> str:
    h = hashlib.sha256(json.dumps(manifest, sort_keys=True).encode())
    for k in sorted(sources):
        h.update(k.encode() + b"\0" + sources[k])
    return h.hexdigest()


def _arrive(name: str, manifest: dict, sources: dict | None, lib_path: str,
            param_values: dict | None = None) -> "CController":
    """A controller unpickled: its library found here, or built here once from the C it carries (a
    process keeps what it built or found; build_library's cache makes it once a machine)."""
    c = _arrive_lib(name, manifest, sources, lib_path)
    if param_values:
        c.set_params(param_values)
    return c


def _arrive_lib(name: str, manifest: dict, sources: dict | None, lib_path: str) -> "CController":
    if sources is None:
        return CController(lib_path, manifest, name)
    key = _digest(sources, manifest)
    lib = _SHIPPED.get(key)
    if lib is None:
        if os.path.exists(lib_path) and _SOURCES.get(lib_path) in (None, sources):
            lib = lib_path           # the same machine, or a shared disk: the library is there
        else:
            src_dir = os.path.join(BUILD, "shipped", f"{manifest['program']}-{key[:16]}")
            os.makedirs(src_dir, exist_ok=True)
            c_name = next(k for k in sources if k.endswith(".c"))
            for k, v in sources.items():
                tmp = os.path.join(src_dir, f"{k}.tmp{os.getpid()}")
                with open(tmp, "wb") as f:
                    f.write(v)
                os.replace(tmp, os.path.join(src_dir, k))
            lib = build_library(os.path.join(src_dir, c_name), manifest)
        _SHIPPED[key] = lib
        _SOURCES.setdefault(lib, sources)
    return CController(lib, manifest, name)


# --- running -----------------------------------------------------------------------------------

_LIBS: dict = {}


class CController:
    """One controller instance: its own state inside one loaded library (libraries are shared)."""

    def __init__(self, lib_path: str, manifest: dict, name: str = ""):
        self.name = name or manifest.get("program", "?")
        self.manifest, self.lib_path = manifest, lib_path
        if manifest.get("manifest_version") != 1:
            raise ControllerError(f"{self.name}: manifest_version {manifest.get('manifest_version')} "
                                  "is not 1, which this harness reads")
        c = manifest["c"]
        lib = _LIBS.get(lib_path)
        if lib is None:
            try:
                lib = _LIBS[lib_path] = ctypes.CDLL(lib_path)
            except OSError as e:
                raise ControllerError(f"cannot load {lib_path}: {e}") from None
        self.lib = lib

        def fn(key, res, *args):
            try:
                f = getattr(lib, c[key])
            except (AttributeError, KeyError):
                raise ControllerError(f"{self.name}: the library lacks `{c.get(key, key)}`") from None
            f.restype, f.argtypes = res, list(args)
            return f

        vp = ctypes.c_void_p
        self._state_size = fn("state_size", ctypes.c_size_t)
        self._init = fn("init", None, vp)
        self._tick = fn("tick", None, vp, vp, vp)
        self._safe = fn("safe", None, vp)
        self._params_of = fn("params_of", vp, vp)
        hz = getattr(lib, f"{c['prefix']}_tick_hz", None)
        if hz is not None:
            hz.restype, hz.argtypes = ctypes.c_ulong, []
            self.tick_hz = int(hz())
        else:
            self.tick_hz = int(manifest["tick_hz"])
        if self.tick_hz != int(manifest["tick_hz"]):
            raise ControllerError(f"{self.name}: library ticks at {self.tick_hz} Hz, manifest says "
                                  f"{manifest['tick_hz']}")

        self.sdt = struct_dtype(manifest["sensors"]["fields"], manifest["sensors"]["size"])
        self.adt = struct_dtype(manifest["actuators"]["fields"], manifest["actuators"]["size"])
        self.pdt = struct_dtype(manifest["params"]["fields"], manifest["params"]["size"])
        self.sensors = np.zeros(1, dtype=self.sdt)
        self.actuators = np.zeros(1, dtype=self.adt)
        # uint64 storage keeps the state 8-byte aligned for any field
        self.state = np.zeros((int(self._state_size()) + 7) // 8 + 1, dtype=np.uint64)
        self._p_state = self.state.ctypes.data
        self._p_sens = self.sensors.ctypes.data
        self._p_act = self.actuators.ctypes.data
        self.param_values = {}      # a parameter file's values, put in at every reset (set_params)
        self._bind()
        self.reset()

    def clone(self) -> "CController":
        """Another instance of the same program with its own state (the library is shared), with the
        same parameter file's values."""
        c = CController(self.lib_path, self.manifest, self.name)
        if self.param_values:
            c.set_params(self.param_values)
        return c

    def set_params(self, values: dict) -> None:
        """Parameters in place of the program's defaults ({scalar name: value}, as params.parse
        gives): now, and after every reset (P_init puts the defaults back), in clones too."""
        from .params import apply
        self.param_values = dict(values)
        apply(self.params(), self.manifest, self.param_values)

    def __reduce__(self):
        """Pickled, a controller is its program (the C source and the manifest) and its parameter
        file's values, not its state: the process that unpickles it gets a fresh instance, on a
        library it builds once (_arrive)."""
        return _arrive, (self.name, self.manifest, _SOURCES.get(self.lib_path), self.lib_path, self.param_values)

    def _bind(self) -> None:
        """Match the program's sensors and actuators to the robot's, by name and shape."""
        self.sensor_names = []
        self._sens = []       # (name, field view, scale)
        for f in self.manifest["sensors"]["fields"]:
            name, t = f["name"], f["type"]
            if name not in SENSOR_SHAPES:
                raise ControllerError(
                    f"{self.name}: the program reads sensor `{name}`, which the simulated Genghis II "
                    f"does not have (it has {', '.join(sorted(SENSOR_SHAPES))})")
            _dt, n = SENSOR_SHAPES[name]
            want = () if n is None else (n,)
            if _shape(t) != want:
                raise ControllerError(f"{self.name}: sensor `{name}` has shape {list(_shape(t))}, "
                                      f"the robot gives {list(want)}")
            robot_bool = _dt is np.bool_
            if robot_bool != (_scalar_kind(t)["kind"] == "bool"):
                raise ControllerError(f"{self.name}: sensor `{name}` must be "
                                      f"{'bool' if robot_bool else 'a number'} as in genghis.bl")
            self.sensor_names.append(name)
            self._sens.append((name, self.sensors[name], _scale(t)))
        self._plan()
        self._act = {}
        names = {f["name"]: f for f in self.manifest["actuators"]["fields"]}
        for req in ("alpha", "beta"):
            f = names.get(req)
            if f is None:
                raise ControllerError(f"{self.name}: the program lacks actuator `{req}`, which the "
                                      "robot's servos need (import \"genghis.bl\")")
            if _shape(f["type"]) != (NLEGS,) or _scalar_kind(f["type"])["kind"] == "bool":
                raise ControllerError(f"{self.name}: actuator `{req}` must be 6 numbers, one a leg")
            self._act[req] = (self.actuators[req][0], _scale(f["type"]))
        self.extra_actuators = [n for n in names if n not in ("alpha", "beta")]

    def _plan(self) -> None:
        """Where each sensor's values go in the struct's bytes: a 16-bit integer field is written
        straight from the analog vector and a byte field from the switch vector, in one move each;
        any other field (a wider or fixed-point type) goes through a dict."""
        size = self.manifest["sensors"]["size"]
        self._u8 = self.sensors.view(np.uint8)
        self._i16 = self._u8[:size - size % 2].view(np.int16)
        src_a, dst_a, src_s, dst_s, slow = [], [], [], [], []
        for f in self.manifest["sensors"]["fields"]:
            name, t = f["name"], f["type"]
            sk = _scalar_kind(t)
            n = int(np.prod(_shape(t))) if _shape(t) else 1
            width = sk.get("size", 0)
            plain = sk["kind"] in ("int", "bool", "enum") and _scale(t) == 1.0
            if plain and width == 2 and name in ANALOG_SLICES and f["offset"] % 2 == 0:
                sl = ANALOG_SLICES[name]
                src = list(range(sl.start, sl.stop)) if isinstance(sl, slice) else [sl]
                src_a += src
                dst_a += [f["offset"] // 2 + k for k in range(n)]
            elif plain and width == 1 and name in SWITCH_SLICES:
                sl = SWITCH_SLICES[name]
                src = list(range(sl.start, sl.stop)) if isinstance(sl, slice) else [sl]
                src_s += src
                dst_s += [f["offset"] + k for k in range(n)]
            else:
                slow.append(name)
        self._src_a, self._dst_a = np.array(src_a, dtype=np.intp), np.array(dst_a, dtype=np.intp)
        self._src_s, self._dst_s = np.array(src_s, dtype=np.intp), np.array(dst_s, dtype=np.intp)
        self._slow = [(n, v, sc) for (n, v, sc) in self._sens if n in slow]

    def tick_vec(self, analog: np.ndarray, switches: np.ndarray):
        """One tick from the sensors' vectors (sensors.read_vec); servo commands (0.1 degree) out."""
        if len(self._dst_a):
            self._i16[self._dst_a] = analog[self._src_a]
        if len(self._dst_s):
            self._u8[self._dst_s] = switches[self._src_s]
        if self._slow:
            r = as_dict(analog, switches, [n for n, _v, _s in self._slow])
            for name, view, scale in self._slow:
                view[...] = r[name] if scale == 1.0 else np.rint(np.asarray(r[name]) * scale)
        self._tick(self._p_state, self._p_sens, self._p_act)
        (a, sa), (b, sb) = self._act["alpha"], self._act["beta"]
        return (a / sa if sa != 1.0 else a), (b / sb if sb != 1.0 else b)

    def reset(self) -> None:
        self._init(self._p_state)
        self.actuators[...] = 0
        if self.param_values:
            from .params import apply
            apply(self.params(), self.manifest, self.param_values)

    def tick(self, readings: dict) -> tuple[np.ndarray, np.ndarray]:
        """One tick: the robot's readings in, servo commands (0.1 degree) out."""
        for name, view, scale in self._sens:
            view[...] = readings[name] if scale == 1.0 else np.rint(np.asarray(readings[name]) * scale)
        self._tick(self._p_state, self._p_sens, self._p_act)
        (a, sa), (b, sb) = self._act["alpha"], self._act["beta"]
        return (a / sa if sa != 1.0 else a), (b / sb if sb != 1.0 else b)

    def safe(self) -> tuple[np.ndarray, np.ndarray]:
        self._safe(self._p_act)
        (a, sa), (b, sb) = self._act["alpha"], self._act["beta"]
        return a.astype(float) / sa, b.astype(float) / sb

    def params(self) -> np.ndarray:
        """A live view of the program's parameters: assign fields between ticks."""
        size = self.manifest["params"]["size"]
        ptr = self._params_of(self._p_state)
        if not size or not ptr:
            return np.zeros(0, dtype=self.pdt)
        buf = (ctypes.c_char * size).from_address(ptr)
        return np.frombuffer(buf, dtype=self.pdt, count=1)

    def actuator(self, name: str):
        return self.actuators[name][0]


class PyController:
    """A controller written in Python, for physics tests before or beside BL programs."""

    def __init__(self, fn, tick_hz: int = 100, sensor_names=("force_beta",), name="python"):
        self.fn, self.tick_hz, self.sensor_names, self.name = fn, tick_hz, list(sensor_names), name
        self.extra_actuators = []
        self.t = 0

    def reset(self) -> None:
        self.t = 0

    def tick(self, readings: dict):
        a, b = self.fn(self.t / self.tick_hz, readings)
        self.t += 1
        return np.asarray(a), np.asarray(b)

    def tick_vec(self, analog, switches):
        return self.tick(as_dict(analog, switches, self.sensor_names))

    def clone(self) -> "PyController":
        return PyController(self.fn, self.tick_hz, self.sensor_names, self.name)
