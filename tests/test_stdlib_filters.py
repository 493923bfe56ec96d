"""stdlib_bl/filters.bl, run through the generated C: lowpass equals y + floor((x - y) / 2^shift)
worked in 32 bits, for extreme and random readings and every shift that matters."""
import random

from blc.binding import load

PROGRAM = """
program lp at 100 hz;
import "filters.bl";
sensor x: i16;
sensor y: i16;
sensor shift: u8;
actuator got: i16 = 0 safe 0;
actuator want: i16 = 0 safe 0;
behavior F {
  in x: i16;
  in y: i16;
  in shift: u8;
  out got: i16;
  out want: i16;
  always {
    send got(lowpass(y, x, shift));
    let d: i32 = (x as i32) - (y as i32);
    send want(((y as i32) + (d >> shift)) as i16);
  }
}
wire x -> F.x;
wire y -> F.y;
wire shift -> F.shift;
wire F.got -> got;
wire F.want -> want;
"""


def test_lowpass_is_the_32_bit_formula(tmp_path):
    path = tmp_path / "lp.bl"
    path.write_text(PROGRAM)
    c = load(str(path), str(tmp_path / "build"))
    rng = random.Random(5)
    edge = [-32768, -32767, -2, -1, 0, 1, 2, 32766, 32767]
    cases = [(x, y, s) for x in edge for y in edge for s in (0, 1, 2, 3, 15, 16, 17, 255)]
    cases += [(rng.randint(-32768, 32767), rng.randint(-32768, 32767), rng.randint(0, 20))
              for _ in range(4000)]
    cases += [(rng.randint(-300, 300), rng.randint(-300, 300), rng.randint(0, 6))
              for _ in range(2000)]
    bad = []
    for x, y, s in cases:
        out = c.tick(x=x, y=y, shift=s)
        if out["got"] != out["want"]:
            bad.append((x, y, s, out["got"], out["want"]))
    assert not bad, bad[:10]
    # and the filter moves: half way from 0 to 100 with shift 1, and 1/8 of the way down
    assert c.tick(x=100, y=0, shift=1)["got"] == 50
    assert c.tick(x=-100, y=0, shift=3)["got"] == -13
