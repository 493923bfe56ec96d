"""The C frame decoder against the Python one on arbitrary bytes (hypothesis), under sanitizers, and under AFL++."""
import ctypes
import os
import shutil
import subprocess

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from .conftest import ROOT, tool

HERE = os.path.dirname(os.path.abspath(__file__))
INC = os.path.join(ROOT, "runtime_c", "include")
SER = os.path.join(ROOT, "runtime_c", "platform", "bl_serial.c")


@pytest.fixture(scope="module")
def gen(tmp_path_factory):
    if not shutil.which("cc"):
        pytest.skip("no C compiler")
    out = str(tmp_path_factory.mktemp("fuzz"))
    _c, manifest = tool("build_target").generate_c(os.path.join(ROOT, "controllers", "tripod.bl"), out)
    from sim_harness.serial_proto import Program
    return out, Program.of(manifest)


def cc(out, flags, target, cc_="cc"):
    p = subprocess.run([cc_, "-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-I", INC, "-I", out, *flags, SER,
                        os.path.join(HERE, "fuzz_rx.c"), "-o", target], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return target


@pytest.fixture(scope="module")
def clib(gen):
    out, prog = gen
    lib = ctypes.CDLL(cc(out, ["-shared", "-fPIC"], os.path.join(out, "libfuzzrx.so")))
    lib.bl_fuzz_feed.restype = ctypes.c_long
    lib.bl_fuzz_feed.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.POINTER(ctypes.c_uint32)]
    return lib, prog


def py_feed(prog, data):
    from sim_harness import serial_proto as sp
    rx = sp.Rx(prog.max_frame + prog.max_frame // 254 + 2)
    seq = sp.Seq(rx.count)
    used = 0
    for ftype, s, payload in rx.feed(data):
        if ftype != sp.SENSORS:
            rx.count["type"] += 1
        elif len(payload) != prog.sensors.wire_size:
            rx.count["length"] += 1
        elif prog.sensors.unpack(payload) is None:
            rx.count["value"] += 1
        elif seq.accept(s):
            used += 1
    return used, [rx.count[k] for k in sp.COUNTERS]


def frames(prog):
    """Streams of good frames, damaged frames and noise."""
    from sim_harness import serial_proto as sp
    good = st.builds(lambda seq, b: sp.encode_frame(sp.SENSORS, seq, bytes(b)),
                     st.integers(0, 0xFFFF), st.binary(min_size=prog.sensors.wire_size,
                                                       max_size=prog.sensors.wire_size))
    other = st.builds(lambda t, seq, b: sp.encode_frame(t, seq, b), st.integers(0, 255), st.integers(0, 0xFFFF),
                      st.binary(max_size=300))
    noise = st.binary(max_size=80)

    def damage(f, i, v):
        f = bytearray(f)
        f[i % len(f)] ^= v
        return bytes(f)
    damaged = st.builds(damage, good, st.integers(0, 1000), st.integers(1, 255))
    return st.lists(st.one_of(good, good, other, noise, damaged), max_size=12).map(b"".join)


def test_c_and_python_decoders_agree(clib):
    lib, prog = clib

    @settings(max_examples=400, deadline=None)
    @given(frames(prog))
    def check(data):
        counts = (ctypes.c_uint32 * 11)()
        used = lib.bl_fuzz_feed(data, len(data), counts)
        assert (used, list(counts)) == py_feed(prog, data)
    check()


def test_cobs_round_trip_and_crc_check_value(gen):
    from sim_harness import serial_proto as sp
    import random
    rnd = random.Random(1)
    for n in (0, 1, 253, 254, 255, 300, 508, 600):
        for _ in range(5):
            data = bytes(rnd.choice([0, 0, 1, 255, rnd.randrange(256)]) for _ in range(n))
            assert sp.cobs_decode(sp.cobs_encode(data)) == data
            assert 0 not in sp.cobs_encode(data)
    assert sp.crc16(b"123456789") == 0x29B1


def test_sanitizers_on_random_streams(gen, tmp_path):
    out, prog = gen
    exe = cc(out, ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-DBL_FUZZ_MAIN"],
             str(tmp_path / "fuzz_asan"))
    import random
    from sim_harness import serial_proto as sp
    rnd = random.Random(2)
    good = sp.encode_frame(sp.SENSORS, 1, bytes(prog.sensors.wire_size))
    for k in range(150):
        parts = [good, bytes(rnd.randrange(256) for _ in range(rnd.randrange(0, 700))), good[:rnd.randrange(40)],
                 b"\xff" * rnd.randrange(600), b"\0" * rnd.randrange(3)]
        rnd.shuffle(parts)
        p = subprocess.run([exe], input=b"".join(parts), capture_output=True)
        assert p.returncode == 0, p.stderr.decode()[-2000:]


@pytest.mark.skipif(not shutil.which("afl-fuzz") or not shutil.which("afl-cc"),
                    reason="AFL++ is not installed (apt-get install -y --no-install-recommends afl++)")
def test_afl_finds_no_crash(gen, tmp_path):
    out, prog = gen
    exe = cc(out, ["-DBL_FUZZ_MAIN"], str(tmp_path / "fuzz_afl"), cc_="afl-cc")
    from sim_harness import serial_proto as sp
    seeds = tmp_path / "in"
    seeds.mkdir()
    (seeds / "good").write_bytes(sp.encode_frame(sp.SENSORS, 1, bytes(prog.sensors.wire_size)) * 3)
    (seeds / "hello").write_bytes(sp.encode_frame(sp.HELLO, 0, prog.hello(0)))
    env = dict(os.environ, AFL_SKIP_CPUFREQ="1", AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES="1", AFL_NO_UI="1",
               AFL_BENCH_UNTIL_CRASH="1", AFL_NO_AFFINITY="1")
    p = subprocess.run(["afl-fuzz", "-V", "8", "-i", str(seeds), "-o", str(tmp_path / "out"), "--", exe],
                       env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, (p.stdout + p.stderr)[-2000:]
    crashes = [f for f in (tmp_path / "out" / "default" / "crashes").iterdir() if f.name != "README.txt"]
    assert not crashes, crashes
