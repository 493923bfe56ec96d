"""`blc lsp` driven over stdio through the Language Server Protocol."""
import json
import subprocess
import sys

import pytest

from .conftest import ROOT

pytest.importorskip("pygls")

SRC = """sensor a: i16;
actuator y: i16;
enum Mode { Idle, Run }

behavior B {
    in x: i16;
    out o: i16;
    var m: Mode = Mode.Idle;
    on x(v) { send o(v + q); }
}

wire a -> B.x;
wire B.o -> y;
"""


class Client:
    def __init__(self):
        self.p = subprocess.Popen([sys.executable, "-m", "blc", "lsp"], cwd=ROOT,
                                  stdin=subprocess.PIPE, stdout=subprocess.PIPE)
        self.next_id = 0

    def send(self, method, params, notify=False):
        msg = {"jsonrpc": "2.0", "method": method, "params": params}
        if not notify:
            self.next_id += 1
            msg["id"] = self.next_id
        body = json.dumps(msg).encode()
        self.p.stdin.write(b"Content-Length: %d\r\n\r\n" % len(body) + body)
        self.p.stdin.flush()
        return msg.get("id")

    def read(self):
        length = None
        while True:
            line = self.p.stdout.readline()
            if not line:
                raise EOFError("the server closed its output")
            if line in (b"\r\n", b"\n"):
                break
            if line.lower().startswith(b"content-length:"):
                length = int(line.split(b":")[1])
        return json.loads(self.p.stdout.read(length))

    def wait(self, pred):
        while True:
            m = self.read()
            if pred(m):
                return m

    def request(self, method, params):
        i = self.send(method, params)
        return self.wait(lambda m: m.get("id") == i)["result"]

    def close(self):
        try:
            self.request("shutdown", None)
            self.send("exit", None, notify=True)
            self.p.wait(timeout=5)
        finally:
            if self.p.poll() is None:
                self.p.kill()


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    # one server for the file, as an editor keeps one: each test opens its own documents (its
    # own tmp_path), and waits only for messages about them
    c = Client()
    root = tmp_path_factory.mktemp("lsp-root")
    c.request("initialize", {"processId": None, "rootUri": root.as_uri(), "capabilities": {}})
    c.send("initialized", {}, notify=True)
    yield c
    c.close()


def open_doc(client, uri, text, version=1):
    client.send("textDocument/didOpen", {"textDocument": {
        "uri": uri, "languageId": "bl", "version": version, "text": text}}, notify=True)
    return client.wait(lambda m: m.get("method") == "textDocument/publishDiagnostics"
                       and m["params"]["uri"] == uri)["params"]["diagnostics"]


def test_diagnostic_then_fixed(client, tmp_path):
    uri = (tmp_path / "p.bl").as_uri()
    diags = open_doc(client, uri, SRC)
    assert len(diags) == 1
    d = diags[0]
    assert d["source"] == "blc" and d["code"].startswith("BL") and "`q`" in d["message"]
    assert d["range"]["start"] == {"line": 8, "character": 25}     # the `q`
    assert d["range"]["end"] == {"line": 8, "character": 26}
    client.send("textDocument/didChange", {"textDocument": {"uri": uri, "version": 2},
                                           "contentChanges": [{"text": SRC.replace(" + q", "")}]},
                notify=True)
    m = client.wait(lambda m: m.get("method") == "textDocument/publishDiagnostics"
                    and m["params"]["uri"] == uri)
    assert m["params"]["diagnostics"] == []


def test_definitions(client, tmp_path):
    uri = (tmp_path / "p.bl").as_uri()
    open_doc(client, uri, SRC)

    def goto(line, char):
        r = client.request("textDocument/definition", {
            "textDocument": {"uri": uri}, "position": {"line": line, "character": char}})
        return r and (r["range"]["start"]["line"], r["range"]["start"]["character"],
                      r["range"]["end"]["character"])
    assert goto(12, 6) == (4, 9, 10)      # `B` in `wire B.o` -> behavior B
    assert goto(12, 8) == (6, 8, 9)       # `o` in `B.o` -> out o
    assert goto(8, 8) == (5, 7, 8)        # `on x` -> in x
    assert goto(7, 12) == (2, 5, 9)       # the type `Mode`
    assert goto(7, 24) == (2, 12, 16)     # `Mode.Idle` -> the member
    assert goto(11, 5) == (0, 7, 8)       # sensor a
    assert goto(12, 12) == (1, 9, 10)     # actuator y


def test_document_symbols(client, tmp_path):
    uri = (tmp_path / "p.bl").as_uri()
    open_doc(client, uri, SRC)
    syms = client.request("textDocument/documentSymbol", {"textDocument": {"uri": uri}})
    assert [s["name"] for s in syms] == ["a", "y", "Mode", "B"]
    b = syms[3]
    assert [c["name"] for c in b["children"]] == ["x", "o", "m"]
    assert b["selectionRange"]["start"] == {"line": 4, "character": 9}


def test_imports_resolve_across_files(client, tmp_path):
    uri = (tmp_path / "w.bl").as_uri()
    text = 'import "genghis.bl";\nbehavior L { in f: [i16; 6]; }\nwire force_beta -> L.f;\n'
    assert open_doc(client, uri, text) == []
    r = client.request("textDocument/definition", {
        "textDocument": {"uri": uri}, "position": {"line": 2, "character": 7}})
    assert r["uri"].endswith("stdlib_bl/genghis.bl") and r["range"]["start"]["character"] == 7


def _at(client, method, uri, line, char):
    return client.request(method, {"textDocument": {"uri": uri},
                                   "position": {"line": line, "character": char}})


def test_hover_shows_the_declaration_and_its_comment(client, tmp_path):
    uri = (tmp_path / "h.bl").as_uri()
    text = 'import "genghis.bl";\nbehavior L { in f: [bool; 2]; }\nwire whisker -> L.f;\n'
    open_doc(client, uri, text)
    h = _at(client, "textDocument/hover", uri, 2, 7)            # whisker, from genghis.bl
    v = h["contents"]["value"]
    assert "sensor whisker: [bool; 2]" in v and "(sensor)" in v
    assert "Front whiskers, 0 left, 1 right: true while deflected." in v  # its comment there
    h = _at(client, "textDocument/hover", uri, 2, 18)           # `f` of `L.f`
    assert "in f: [bool; 2]" in h["contents"]["value"]
    assert "(input port)" in h["contents"]["value"]


def test_completion_offers_what_is_in_scope(client, tmp_path):
    uri = (tmp_path / "c.bl").as_uri()
    open_doc(client, uri, SRC)

    def labels(line, char):
        r = _at(client, "textDocument/completion", uri, line, char)
        return {i["label"]: i["detail"] for i in r["items"]}
    after_b = labels(12, 7)                       # `wire B.|o -> y;`: B's ports
    assert after_b == {"x": "input port", "o": "output port", "m": "var"}
    inside = labels(8, 21)                        # `send o(|v` inside B: members and top names
    assert {"x", "m", "a", "y", "Mode", "B"} <= set(inside)
    enum = SRC.replace("Mode.Idle", "Mode.")
    client.send("textDocument/didChange", {"textDocument": {"uri": uri, "version": 2},
                                           "contentChanges": [{"text": enum}]}, notify=True)
    client.wait(lambda m: m.get("method") == "textDocument/publishDiagnostics"
                and m["params"]["uri"] == uri)
    assert labels(7, 23) == {"Idle": "member", "Run": "member"}


def test_formatting_gives_blc_fmt_layout(client, tmp_path):
    from blc.fmt import format_text
    uri = (tmp_path / "f.bl").as_uri()
    messy = "behavior B {\n  out o: i16;\n always {send o(1) ;}\n}\nactuator y: i16;\nwire B.o->y;\n"
    open_doc(client, uri, messy)
    edits = client.request("textDocument/formatting", {"textDocument": {"uri": uri},
                                                       "options": {"tabSize": 4,
                                                                   "insertSpaces": True}})
    assert len(edits) == 1 and edits[0]["range"]["start"] == {"line": 0, "character": 0}
    assert edits[0]["range"]["end"] == {"line": 6, "character": 0}
    assert edits[0]["newText"] == format_text(messy)


def test_notes_with_a_place_are_related_information(client, tmp_path):
    uri = (tmp_path / "r.bl").as_uri()
    text = ("actuator speed: i16;\nbehavior A { out o: i16; always { send o(1); } }\n"
            "behavior B { out o: i16; always { send o(2); } }\nwire A.o -> speed;\n"
            "wire B.o -> speed;\n")
    diags = open_doc(client, uri, text)
    d = next(x for x in diags if x["code"] == "BL0301")
    rel = d["relatedInformation"]
    assert [r["message"] for r in rel] == ["first writer"]
    assert rel[0]["location"]["uri"] == uri
    assert rel[0]["location"]["range"]["start"] == {"line": 3, "character": 0}
    assert "first writer" not in d["message"]        # no longer pasted into the text
