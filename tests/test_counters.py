"""Timer and machine counters narrower than 32 bits where every duration has a bound (the
emitter's choice, not the language's): the same ticks as with 32-bit counters."""
from blc.binding import load

SRC = """
program counters at 100 hz;
sensor go: bool;
param w: {wt} = 1;
actuator st: u8;
actuator running: bool;
actuator fired: u16;
behavior M {{
  in go: bool;
  out st: u8;
  out running: bool;
  out fired: u16;
  var n: u16 = 0;
  timer t;
  always {{
    if go {{ start t for {dur} ticks; }}
    send running(t);
  }}
  on expire t {{ n = n + 1; send fired(n); }}
  machine {{
    state A {{
      during {{ send st(0); }}
      after w ticks -> B;
    }}
    state B {{
      during {{ send st(1); }}
      after 3 ticks -> C;
    }}
    state C {{
      during {{ send st(2); }}
      when go -> A;
    }}
  }}
}}
wire go -> M.go;
wire M.st -> st;
wire M.running -> running;
wire M.fired -> fired;
"""


def run(tmp_path, name, wt, dur, w, gos):
    d = tmp_path / name
    d.mkdir()
    (d / "c.bl").write_text(SRC.format(wt=wt, dur=dur))
    c = load(str(d / "c.bl"), str(d))
    c.set_param("w", w)
    out = [dict(c.tick(go=g)) for g in gos]
    return out, (d / "counters.h").read_text()


def test_narrow_counters_tick_as_wide_ones(tmp_path):
    gos = ([False] * 300 + [True] + [False] * 600) * 2 + [True, False] * 50
    for w in (0, 1, 2, 254, 255):
        narrow, h = run(tmp_path, f"n{w}", "u8", "200", w, gos)
        wide, h32 = run(tmp_path, f"w{w}", "i32", "w - w + 200", w, gos)
        assert narrow == wide, w
    assert "uint8_t m_time;" in h and "uint8_t t_t;" in h
    assert "uint32_t m_time;" in h32 and "uint32_t t_t;" in h32
