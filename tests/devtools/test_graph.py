"""`blc graph`: the network as DOT text (golden) and rendered by Graphviz."""
import pathlib
import shutil

import pytest

from blc import graph
from blc.cli import main
from blc.driver import compile_ir

from .conftest import GOLDEN, PROGRAMS


def dot_of(name, unfold=False):
    prog, rep = compile_ir(str(PROGRAMS / f"{name}.bl"))
    assert prog is not None, rep.render()
    return graph.to_dot(prog, unfold)


@pytest.mark.parametrize("unfold", [False, True], ids=["folded", "unfolded"])
def test_dot_matches_golden(unfold, update_golden):
    text = dot_of("net", unfold)
    path = GOLDEN / f"net{'_unfolded' if unfold else ''}.dot"
    if update_golden:
        path.write_text(text)
    assert text == path.read_text()


def test_dot_shows_the_network():
    text = dot_of("net")
    assert '"b_Src" [label=<' in text and "<B>Src</B> ×3" in text     # folded, with its count
    assert 'label="S"' in text and 'label="I"' in text
    assert 'xlabel="win ticks"' in text and 'xlabel="30 ms on [1]"' in text
    assert '"s_b":w:e -> "n0" [label="i16 @20"]' in text                 # through the S node
    assert '"n0" -> "b_Sink":i_v:w' in text
    assert "rank=source" in text and "rank=sink" in text
    unf = dot_of("net", unfold=True)
    assert all(f'"b_Src_{i}"' in unf for i in range(3))


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz `dot` is not installed")
@pytest.mark.parametrize("ext", ["svg", "png"])
def test_rendered(tmp_path, ext):
    out = tmp_path / f"net.{ext}"
    assert main(["graph", str(PROGRAMS / "net.bl"), "-o", str(out)]) == 0
    data = out.read_bytes()
    assert data.startswith(b"\x89PNG") if ext == "png" else b"<svg" in data


def test_missing_dot_is_one_line(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(shutil, "which", lambda _name: None)
    assert main(["graph", str(PROGRAMS / "net.bl"), "-o", str(tmp_path / "n.svg")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "`dot` is not installed" in err
    # DOT text needs no Graphviz
    assert main(["graph", str(PROGRAMS / "net.bl"), "-o", str(tmp_path / "n.dot")]) == 0
    assert (tmp_path / "n.dot").read_text().startswith('digraph "net"')


def test_compile_error_exits_1(tmp_path, capsys):
    bad = tmp_path / "bad.bl"
    bad.write_text("behavior B { out x: i16; always { send y(1); } }\n")
    assert main(["graph", str(bad)]) == 1
    assert "error[" in capsys.readouterr().err


# -- parts of a network, and the overview -------------------------------------------------
ROOT = PROGRAMS.parent.parent.parent
EXAMPLES = ROOT / "examples"


def _prog(path):
    prog, rep = compile_ir(str(path))
    assert prog is not None, rep.render()
    return prog


def _edges(text):
    return [line.strip() for line in text.splitlines() if " -> " in line]


def test_a_ring_of_delayed_wires_is_drawn_as_one_ring():
    text = graph.to_dot(_prog(EXAMPLES / "token_ring.bl"))
    ring = [e for e in _edges(text) if '"b_Station":o_pass:e -> "b_Station":i_token:w' in e]
    assert len(ring) == 1 and "ring 0→1→2→3→0" in ring[0] and "×4" not in ring[0]
    assert graph._ring([(0, 1), (1, 2), (2, 5), (5, 0), (3, 4), (4, 3)]) is None  # two cycles
    assert graph._ring([(0, 1), (1, 2), (2, 5), (5, 4), (4, 3), (3, 0)]) == "0→1→2→5→4→3→0"


def test_focus_draws_what_lies_within_the_depth():
    p = _prog(EXAMPLES / "follower.bl")
    near = graph.neighbourhood(p, "Escape", 1)
    assert near == {("b", "Escape"): 0, ("sensor", "bump"): 1, ("actuator", "speed"): 1,
                    ("actuator", "turn"): 1}
    text = graph.to_dot(p, focus=(near, 1))
    assert '"b_Escape" [label=<' in text
    assert '"b_Wander"' not in text and '"b_Follow"' not in text     # two wires away
    assert any(e.startswith('"s_bump":w:e -> "b_Escape":i_bump:w') for e in _edges(text))
    far = graph.neighbourhood(p, "Escape", 2)
    assert ("b", "Wander") in far and far[("b", "Wander")] == 2


def test_module_draws_its_behaviors_and_the_rest_as_context(tmp_path, capsys):
    net = ROOT / "tests" / "golden" / "modules.bl"
    p = _prog(net)
    mods = [m.name for m in p.modules]
    m = "Counting"
    inside = {b.name for b in p.behaviors if b.module == m}
    text = graph.to_dot(p, keep=inside)
    for b in p.behaviors:
        drawn = f'"b_{b.name}" [label=<' in text
        assert drawn == (b.name in inside), b.name
    assert f'"cluster_m_{m}"' in text
    assert '"x_Supervisor"' in text        # wired to the module, drawn as a context box
    assert main(["graph", str(net), "--module", "Nope"]) == 1
    assert f"no module `Nope`; the modules are {', '.join(mods)}" in capsys.readouterr().err
    assert main(["graph", str(EXAMPLES / "follower.bl"), "--focus", "Escpe"]) == 1
    assert "did you mean `Escape`?" in capsys.readouterr().err


def test_overview_folds_modules_into_boxes():
    p = _prog(ROOT / "controllers" / "walk.bl")
    text = graph.overview_dot(p)
    for m in p.modules:
        assert f'"g_{m.name}" [label=<' in text
    # no behavior of a module is a node of its own; every arrow joins two different boxes
    inside = [b.name for b in p.behaviors if b.module]
    assert not any(f'"b_{b}"' in text for b in inside)
    edges = _edges(text)
    assert all(e.split(" -> ")[0] != e.split(" -> ")[1].split(" [")[0].rstrip(";")
               for e in edges)
    assert len(edges) < len(_edges(graph.to_dot(p))) / 2


def _wires_between_boxes(p):
    """The overview's arrows counted from the network itself: every wire and every S/I node's
    control wire, one an instance, by (tail box, head box, kind, delayed)."""
    mod = {b.name: b.module for b in p.behaviors}

    def box(kind, name):
        if kind in ("out", "in") and mod.get(name):
            return "g_" + mod[name]
        return {"out": "b_", "in": "b_", "sensor": "s_", "actuator": "a_",
                "module": "g_"}[kind] + name
    want = {}
    for s in list(p.in_sinks.values()) + list(p.out_sinks.values()) + p.act_sinks + p.mod_sinks:
        head = box(s.kind, s.name)
        ends = [(x.src, "wire", x.delayed) for x in s.inbound]
        ends += [(n.control, n.kind, n.delayed) for n in s.nodes]
        for src, kind, delayed in ends:
            tail = box(src.kind, src.name)
            if tail != head:
                key = (tail, head, kind, delayed)
                want[key] = want.get(key, 0) + 1
    return want


@pytest.mark.parametrize("path", [PROGRAMS / "net.bl", ROOT / "controllers" / "walk.bl"])
def test_overview_counts_every_wire_once_an_instance(path):
    import re
    p = _prog(path)
    got = {}
    for e in _edges(graph.overview_dot(p)):
        a, b = re.match(r'"([^"]+)" -> "([^"]+)"', e).groups()
        label = re.search(r'label="([^"]*)"', e)
        label = label.group(1) if label else ""
        kind = {"S": "suppress", "I": "inhibit"}.get(label.split(" ")[0], "wire")
        n = re.search(r"×(\d+)", label)
        key = (a, b, kind, "dashed" in e)
        assert key not in got, e
        got[key] = int(n.group(1)) if n else 1
    # a wire out of an output with its own S/I nodes is counted too (net.bl's Src[1].y, walk.bl's
    # Step outputs under inhibition): Src -> Sink carries Src[0..2].y, three wires
    assert got == _wires_between_boxes(p)
    if path.name == "net.bl":
        assert got[("b_Src", "b_Sink", "wire", False)] == 3


def test_a_rendered_picture_has_a_legend(tmp_path):
    out = tmp_path / "f.dot"
    assert main(["graph", str(EXAMPLES / "follower.bl"), "-o", str(out)]) == 0
    assert "cluster_legend" not in out.read_text()          # DOT text stays lean
    p = _prog(EXAMPLES / "follower.bl")
    assert "cluster_legend" in graph.to_dot(p, legend=True)


@pytest.mark.skipif(shutil.which("dot") is None, reason="graphviz is not installed")
def test_the_readme_pictures_are_what_their_commands_draw(tmp_path):
    """README's two pictures, drawn again by the commands printed above them: the same boxes and
    arrows (graphviz's titles of nodes and edges), whatever it does with the layout. Labels (types,
    counts) are left out, so that a change of walk.bl's wiring, not of its numbers, asks for a
    new picture."""
    import re
    readme = (ROOT / "README.md").read_text()
    cmds = re.findall(r"`blc graph ([^`]*) -o (docs/img/[\w.-]+\.svg)`", readme)
    assert len(cmds) == 2, cmds
    for args, svg in cmds:
        assert f"]({svg})" in readme, svg        # shown, not only named
        out = tmp_path / pathlib.Path(svg).name
        assert main(["graph"] + [str(ROOT / a) if a.endswith(".bl") else a
                                 for a in args.split()] + ["-o", str(out)]) == 0

        def words(path):
            text = pathlib.Path(path).read_text()
            return sorted(re.findall(r"<title>([^<]*)</title>", text))
        assert words(out) == words(ROOT / svg), f"{svg} is stale: run `blc graph {args} -o {svg}`"
