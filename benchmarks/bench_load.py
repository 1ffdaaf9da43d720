"""A classroom on one dashboard server, without browsers: edit → result, a teacher's edit → its
followers, RSS, cross-talk.

Starts ``rehab-dashboard serve --classroom`` in a subprocess (this source tree, a temporary session
library, fixed ``--token`` and ``--student-token``) and drives tabs over viser's WebSocket with the
real protocol: viser's own message classes, msgpack (msgspec, as viser does), zstd-compressed
windows, the ``websockets`` package. Each tab opens its own address (``/TOKEN/t/KEY``, as a browser
tab does), sends the first camera message (which makes the server build that tab's dashboard),
and reads what the server sends: the widgets it creates for that tab, and their updates.

A tab finds its number fields (text fields) by the config key their hint names
(``controller.kp, allowed: [0, 10000]``), and edits one as a person pasting a number does: one
update of the field's text. The result of an edit is *on screen* when the line under the status
(``Result on screen: paper-variable-force; controller.kp = 10.2``) names exactly that tab's
config: latency is the time from sending the edit to receiving that line (it is sent in one
atomic window with the status, the traces and the convergence charts of the same result).

Three phases, on one server:

1. **alone**: one student tab edits its parameter every ``--think`` seconds (the baseline);
2. **load**: ``--clients`` student tabs, each editing a parameter of its own (a key and values no
   other tab uses) every ``--think`` seconds, started at random offsets;
3. **follow**: the students press *Follow the teacher*, a teacher tab turns *Follow me* on and
   edits K_P every ``--think`` seconds; measured: the teacher's edit → that result's line on
   every follower (the p95 over the teacher's edits of the time until the *last* follower has it).

Cross-talk (must be 0): an update for a widget the tab was never sent (another tab's), a result
line naming a config the tab did not ask for (another tab's edit, or while following anything
but the teacher's), and a result arriving while the tab waits for none. RSS of the server:
``rss_mb_idle`` fresh, ``rss_mb_before`` after the baseline tab has come and gone (the server at
rest once it has served a tab), ``rss_mb_peak`` with every tab connected, ``rss_mb_after`` once
every tab has left; the target is ``rss_mb_after - rss_mb_before`` ≤ 20 MB.

Run: ``.venv/bin/python benchmarks/bench_load.py`` (the server runs this source tree; defaults
``--clients 30 --edits 10 --think 2 --follow-edits 10``; ``--json`` prints one JSON object, with
the load average of the machine at the start and under load: the figures mean little on a
machine that other work keeps busy). Targets on a 2-core machine: p95 edit → result ≤ 300 ms per
tab with 30 tabs, teacher → all 30 followers ≤ 500 ms p95, no cross-talk, RSS after ≤ before +
20 MB.
"""

from __future__ import annotations

import argparse
import asyncio
import html
import json
import os
import random
import re
import secrets
import signal
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import msgspec
import viser
import websockets
import zstandard
from viser import _messages

ROOT = Path(__file__).resolve().parents[1]
TEACHER_TOKEN = "bench-load-teacher-0123456789"
STUDENT_TOKEN = "bench-load-student-0123456789"
GOAL_EDIT_MS = 300.0
GOAL_FOLLOW_MS = 500.0
GOAL_RSS_MB = 20.0
TEACHER_KEY = "controller.kp"
"""What the teacher edits (its values differ from every student's)."""
SKIP = {"session.iterations", "session.seed", "limb.recovery", "limb.recovery_end"}
"""Fields the students leave alone: the session's length (it changes the cost of a recompute),
integers, and fields that take effect only with *Set by recovery level*."""
TIMEOUT_S = 30.0
SERVE = [sys.executable, "-m", "rehab_dashboard", "serve"]
"""How the server is started (``serve``'s options follow)."""
_KEY = re.compile(
    r"Allowed: \[(?P<lo>[^,\]]+), (?P<hi>[^\]]+)\][^.]*\. Key: (?P<key>[a-z_]+\.[A-Za-z0-9_]+)\."
)
"""A number field's hover help: ``… Allowed: [0, 10000]. Key: controller.kp.``"""
_TAG = re.compile(r"<[^>]+>")


def decode_frame(raw: bytes, zstd: zstandard.ZstdDecompressor) -> dict[str, Any]:
    """One server window (viser's wire format: sizes, zstd msgpack, raw buffers after it)."""
    size = int.from_bytes(raw[0:8], "little")
    compressed = int.from_bytes(raw[8:16], "little")
    inner = zstd.decompress(raw[16 : 16 + compressed], max_output_size=size)
    return dict(msgspec.msgpack.decode(inner))


def _label_keys() -> dict[str, str]:
    """Each key by the label the result line names it with (``K_P`` → ``controller.kp``)."""
    from rehab_dashboard.core.config import Config, param_table
    from rehab_dashboard.dashboard.panel.summary import key_label

    return {key_label(row.key): row.key for row in param_table(Config())}


LABEL_KEYS = _label_keys()


def note_edits(text: str) -> dict[str, str] | None:
    """The edits a result line names, by key (``{}`` for the preset as loaded; None if it is no
    result line, or names more edits than it lists). The line reads ``Result on screen: PRESET;
    K_P = 10.2 1/s²; Limb damping B = 0.51 N·m·s/rad``: labels, values as typed, units."""
    if not text.startswith("Result on screen:"):
        return None
    parts = [p.strip() for p in text.split(";")[1:]]
    if parts == ["preset as loaded"]:
        return {}
    if parts and " more" in parts[-1]:
        return None
    edits = {}
    for part in parts:
        label, _, value = part.partition(" = ")
        key = LABEL_KEYS.get(label.strip())
        if key is None or not value:
            return None
        edits[key] = value.split()[0]
    return edits


def same_number(a: str, b: str) -> bool:
    """Whether two values as typed are the same number (or the same text)."""
    try:
        return abs(float(a) - float(b)) <= 1e-9 * max(1.0, abs(float(b)))
    except ValueError:
        return a == b


def edits_are(text: str, expected: dict[str, str]) -> bool:
    """Whether a result line names exactly ``expected``."""
    got = note_edits(text)
    return (
        got is not None
        and got.keys() == expected.keys()
        and all(same_number(got[k], v) for k, v in expected.items())
    )


@dataclass
class Note:
    """A result line received: when, the server's window time, its text."""

    at: float
    server_at: float
    text: str


@dataclass
class Tab:
    """One browser tab at the protocol level (see the module docstring)."""

    name: str
    url: str
    widgets: dict[str, dict[str, Any]] = field(default_factory=dict)
    """Every widget this tab was sent, by uuid: ``{"type", "props", "value"}`` kept current."""
    config_uuid: str | None = None
    notes: list[Note] = field(default_factory=list)
    plotly: int = 0
    foreign: int = 0
    wrong: int = 0
    unsolicited: int = 0
    messages: int = 0
    bytes: int = 0
    error: str | None = None
    latencies_ms: list[float] = field(default_factory=list)
    server_ms: list[float] = field(default_factory=list)
    allowed: Callable[[dict[str, str]], bool] | None = None
    """What a result line may name now (None: anything)."""
    waiting: bool = False
    """Whether an edit of this tab waits for its result (phases that edit only)."""
    ws: Any = None
    _event: asyncio.Event = field(default_factory=asyncio.Event)
    _zstd: zstandard.ZstdDecompressor = field(default_factory=zstandard.ZstdDecompressor)
    _reader: asyncio.Task[None] | None = None

    # -- the connection --------------------------------------------------------------------
    async def open(self) -> None:
        self.ws = await websockets.connect(
            self.url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None
        )
        camera = _messages.ViewerCameraMessage(
            wxyz=(1.0, 0.0, 0.0, 0.0),
            position=(0.0, -2.5, 1.5),
            fov=1.0,
            near=0.01,
            far=100.0,
            image_height=600,
            image_width=800,
            look_at=(0.4, 0.0, 1.1),
            up_direction=(0.0, 0.0, 1.0),
        )
        await self.ws.send(msgspec.msgpack.encode(camera.as_serializable_dict()))
        self._reader = asyncio.create_task(self._read())

    async def close(self) -> None:
        if self.ws is not None:
            await self.ws.close()
        if self._reader is not None:
            self._reader.cancel()

    async def _read(self) -> None:
        try:
            async for raw in self.ws:
                if not isinstance(raw, bytes):
                    continue
                at = time.perf_counter()
                frame = decode_frame(raw, self._zstd)
                self.bytes += len(raw)
                for m in frame["messages"]:
                    self.messages += 1
                    self._take(m, at, float(frame.get("timestampSec", at)))
        except websockets.ConnectionClosed:
            pass

    def _take(self, m: dict[str, Any], at: float, server_at: float) -> None:
        kind, uuid = m.get("type", ""), m.get("uuid")
        if kind.startswith("Gui") and "props" in m:
            self.widgets[uuid] = {"type": kind, "props": dict(m["props"]), "value": m.get("value")}
            content = str(m["props"].get("content", ""))
            if kind == "GuiHtmlMessage" and "id='rehab-config'" in content:
                self.config_uuid = uuid
                self._note(content, at, server_at)
            self.plotly += kind == "GuiPlotlyMessage"
        elif kind == "GuiUpdateMessage":
            widget = self.widgets.get(uuid)
            if widget is None:
                self.foreign += 1
                return
            for name, value in m.get("updates", {}).items():
                if name == "value":
                    widget["value"] = value
                else:
                    widget["props"][name] = value
            if uuid == self.config_uuid and "content" in m.get("updates", {}):
                self._note(str(m["updates"]["content"]), at, server_at)
        elif kind == "GuiRemoveMessage" and uuid not in self.widgets:
            self.foreign += 1

    def _note(self, content: str, at: float, server_at: float) -> None:
        text = html.unescape(_TAG.sub("", content))
        self.notes.append(Note(at, server_at, text))
        edits = note_edits(text)
        if edits is not None and self.allowed is not None and not self.allowed(edits):
            self.wrong += 1
        if self.allowed is not None and not self.waiting:
            self.unsolicited += 1
        self._event.set()

    # -- reading -------------------------------------------------------------------------
    @property
    def note(self) -> str:
        return self.notes[-1].text if self.notes else ""

    def find(self, kind: str, label: str) -> dict[str, Any] | None:
        for uuid, w in self.widgets.items():
            if w["type"] == kind and str(w["props"].get("label", "")) == label:
                return {"uuid": uuid, **w}
        return None

    def fields(self) -> list[tuple[str, str, str, float, float]]:
        """The enabled number fields: (uuid, config key, text, lowest, highest allowed)."""
        out = []
        for uuid, w in self.widgets.items():
            match = _KEY.search(str(w["props"].get("hint", "")))
            if w["type"] != "GuiTextMessage" or match is None or w["props"].get("disabled"):
                continue
            try:
                lo, hi = float(match["lo"]), float(match["hi"])
                float(str(w["value"]))  # an empty field (no limit) is not one to edit
                out.append((uuid, match["key"], str(w["value"]), lo, hi))
            except ValueError:
                continue
        return out

    async def wait_note(self, since: int, ok: Callable[[str], bool], timeout: float) -> Note | None:
        """The first result line from ``notes[since]`` on that ``ok`` accepts."""
        deadline = time.perf_counter() + timeout
        i = since
        while True:
            while i < len(self.notes):
                if ok(self.notes[i].text):
                    return self.notes[i]
                i += 1
            left = deadline - time.perf_counter()
            if left <= 0:
                return None
            self._event.clear()
            try:
                await asyncio.wait_for(self._event.wait(), left)
            except TimeoutError:
                return None

    async def ready(self, timeout: float = 120.0) -> None:
        """Wait for the first result and the plotly figures (sent a little after it)."""
        deadline = time.perf_counter() + timeout
        while time.perf_counter() < deadline:
            if note_edits(self.note) is not None and self.plotly > 0:
                return
            await asyncio.sleep(0.05)
        self.error = self.error or "no dashboard within the time allowed"

    # -- acting ----------------------------------------------------------------------------
    async def send(self, uuid: str, value: Any) -> float:
        message = _messages.GuiUpdateMessage(uuid, {"value": value})
        sent = time.perf_counter()
        await self.ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))
        return sent

    async def edit(self, uuid: str, text: str, expected: dict[str, str]) -> Note | None:
        """Type ``text`` into a field and wait for the result line naming ``expected``."""
        since = len(self.notes)
        self.waiting = True
        sent = await self.send(uuid, text)
        note = await self.wait_note(since, lambda t: edits_are(t, expected), TIMEOUT_S)
        self.waiting = False
        if note is None:
            self.error = f"no result for {text!r} within {TIMEOUT_S:.0f} s (last: {self.note!r})"
            return None
        self.latencies_ms.append((note.at - sent) * 1000)
        self.server_ms.append((note.server_at - sent) * 1000)
        return note


def alternative(v0: float, lo: float, hi: float, i: int) -> str:
    """A value for tab ``i`` near ``v0`` within [lo, hi] that no other tab with the key uses."""
    for factor in (1 + 0.02 * (1 + i % 5), 1 - 0.02 * (1 + i % 5)):
        v = float(f"{v0 * factor:.6g}")
        if lo <= v <= hi and v != v0:
            return f"{v:.6g}"
    return f"{v0:.6g}"


# -- the server --------------------------------------------------------------------------------
def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def threads_of(pid: int) -> int:
    return len(os.listdir(f"/proc/{pid}/task"))


async def settled_rss(pid: int, seconds: float = 6.0) -> float:
    """The server's RSS once it and its thread count have stopped changing for three seconds (a
    server still closing the sessions of tabs that left is not at rest yet), or after
    ``seconds``."""
    last = (rss_mb(pid), threads_of(pid))
    steady = 0
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline and steady < 3:
        await asyncio.sleep(1.0)
        now = (rss_mb(pid), threads_of(pid))
        steady = steady + 1 if abs(now[0] - last[0]) < 1.0 and now[1] == last[1] else 0
        last = now
    return last[0]


def start_server(
    store: Path, server_env: dict[str, str] | None = None
) -> tuple[subprocess.Popen[str], str, str, list[str]]:
    cmd = [*SERVE, "--classroom", "--port", "0"]
    cmd += ["--token", TEACHER_TOKEN, "--student-token", STUDENT_TOKEN, "--store", str(store)]
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
        **(server_env or {}),
    }
    proc = subprocess.Popen(
        cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, env=env
    )
    assert proc.stdout is not None and proc.stderr is not None
    err: list[str] = []
    threading.Thread(target=lambda: err.extend(proc.stderr or []), daemon=True).start()
    teacher = student = ""
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not (teacher and student):
        line = proc.stdout.readline()
        if not line:
            break
        if m := re.search(r"the teacher opens (http://\S+)", line):
            teacher = m[1]
        if m := re.search(r"students open (http://\S+)", line):
            student = m[1]
    if not (teacher and student):
        proc.kill()
        raise RuntimeError("the server did not start:\n" + "".join(err[-30:]))
    threading.Thread(target=lambda: [None for _ in proc.stdout or []], daemon=True).start()
    return proc, teacher, student, err


def ws_url(page: str) -> str:
    """A new tab's WebSocket address under a page address (``…/TOKEN/`` → ``…/TOKEN/t/KEY``)."""
    return "ws" + page.removeprefix("http").rstrip("/") + "/t/" + secrets.token_urlsafe(16)


def p(values: list[float], q: float) -> float:
    if not values:
        return float("nan")
    s = sorted(values)
    return s[min(len(s) - 1, round(q * (len(s) - 1)))]


def log(*parts: Any) -> None:
    print(*parts, file=sys.stderr, flush=True)


def cpu_s(pid: int) -> float:
    """CPU seconds the server has used (user + system)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


# -- the phases --------------------------------------------------------------------------------
async def join(urls: list[str], names: list[str]) -> list[Tab]:
    tabs = [Tab(name, url) for name, url in zip(names, urls, strict=True)]
    await asyncio.gather(*(t.open() for t in tabs))
    await asyncio.gather(*(t.ready() for t in tabs))
    return tabs


@dataclass
class Assignment:
    uuid: str
    key: str
    v0: str
    v1: str

    def expected(self, value: str) -> dict[str, str]:
        return {} if value == self.v0 else {self.key: value}

    def allows(self, edits: dict[str, str]) -> bool:
        return set(edits) <= {self.key} and all(
            same_number(v, self.v0) or same_number(v, self.v1) for v in edits.values()
        )


def assign(tab: Tab, i: int) -> Assignment | None:
    """Tab ``i``'s own parameter and its two values."""
    fields = sorted(
        (f for f in tab.fields() if f[1] not in SKIP and float(f[2]) != 0.0), key=lambda f: f[1]
    )
    for j in range(len(fields)):
        uuid, key, text, lo, hi = fields[(i + j) % len(fields)]
        v1 = alternative(float(text), lo, hi, i)
        if not same_number(v1, text):
            return Assignment(uuid, key, text, v1)
    return None


async def edit_phase(tabs: list[Tab], edits: int, think: float, rng: random.Random) -> None:
    """Every tab edits its own parameter ``edits`` times, every ``think`` seconds."""

    async def run(tab: Tab, i: int, offset: float) -> None:
        a = assign(tab, i)
        if a is None:
            tab.error = "no number field to edit"
            return
        tab.allowed = a.allows
        start = time.perf_counter() + offset
        for j in range(edits):
            await asyncio.sleep(max(0.0, start + j * think - time.perf_counter()))
            value = a.v1 if j % 2 == 0 else a.v0
            if await tab.edit(a.uuid, value, a.expected(value)) is None:
                break
        await asyncio.sleep(1.0)  # a result nobody asked for, still on its way, is counted

    await asyncio.gather(
        *(run(t, i, rng.uniform(0, think)) for i, t in enumerate(tabs) if t.error is None)
    )
    for t in tabs:
        t.allowed = None


@dataclass
class Follow:
    all_ms: list[float] = field(default_factory=list)
    """Per teacher edit: until the last follower had its result."""
    each_ms: list[float] = field(default_factory=list)
    """Per teacher edit and follower."""
    missed: int = 0
    teacher_ms: list[float] = field(default_factory=list)


async def follow_phase(teacher: Tab, students: list[Tab], edits: int, think: float) -> Follow:
    out = Follow()
    kp = next((f for f in teacher.fields() if f[1] == TEACHER_KEY), None)
    box = teacher.find("GuiCheckboxMessage", "Follow me")
    if kp is None or box is None:
        teacher.error = f"no {TEACHER_KEY} field or no Follow me checkbox"
        return out
    a = Assignment(kp[0], TEACHER_KEY, kp[2], f"{float(kp[2]) + 0.5:.6g}")
    for s in students:  # back to following (they left when they edited)
        button = s.find("GuiButtonMessage", "Follow the teacher")
        if button is not None:
            await s.send(button["uuid"], True)
    if await teacher.edit(a.uuid, a.v1, a.expected(a.v1)) is None:
        return out
    teacher.latencies_ms.clear()
    teacher.server_ms.clear()
    since = [len(s.notes) for s in students]
    await teacher.send(box["uuid"], True)
    caught = await asyncio.gather(
        *(
            s.wait_note(n, lambda t: edits_are(t, a.expected(a.v1)), TIMEOUT_S)
            for s, n in zip(students, since, strict=True)
        )
    )
    for s, c in zip(students, caught, strict=True):
        if c is None:
            s.error = f"did not show the teacher's session (last: {s.note!r})"
    for t in (teacher, *students):
        t.allowed, t.waiting = a.allows, True
    followers = [s for s in students if s.error is None]
    start = time.perf_counter()
    for j in range(edits):
        await asyncio.sleep(max(0.0, start + j * think - time.perf_counter()))
        value = a.v0 if j % 2 == 0 else a.v1
        since = [len(s.notes) for s in followers]
        mine = len(teacher.notes)
        expected = a.expected(value)

        def ok(t: str, e: dict[str, str] = expected) -> bool:
            return edits_are(t, e)

        sent = await teacher.send(a.uuid, value)
        own, *got = await asyncio.gather(
            teacher.wait_note(mine, ok, TIMEOUT_S),
            *(s.wait_note(n, ok, TIMEOUT_S) for s, n in zip(followers, since, strict=True)),
        )
        if own is None:
            teacher.error = f"no result for {value!r} within {TIMEOUT_S:.0f} s"
            break
        out.teacher_ms.append((own.at - sent) * 1000)
        arrivals = [(g.at - sent) * 1000 for g in got if g is not None]
        out.each_ms += arrivals
        out.missed += sum(g is None for g in got)
        if len(arrivals) == len(followers):
            out.all_ms.append(max(arrivals, default=0.0))
    await asyncio.sleep(1.0)
    return out


# -- the run -----------------------------------------------------------------------------------
def summary(tabs: list[Tab]) -> dict[str, Any]:
    every = [x for t in tabs for x in t.latencies_ms]
    return {
        "p50": p(every, 0.5),
        "p95": p(every, 0.95),
        "max": max(every, default=float("nan")),
        "worst_tab_p95": max((p(t.latencies_ms, 0.95) for t in tabs), default=float("nan")),
        "server_p95": p([x for t in tabs for x in t.server_ms], 0.95),
        "edits": len(every),
    }


async def run(args: argparse.Namespace, pid: int, teacher_page: str, student_page: str) -> dict:
    rng = random.Random(args.seed)
    out: dict[str, Any] = {"clients": args.clients, "edits": args.edits, "think_s": args.think}
    out["server_env"] = list(args.server_env)
    out["cores"] = os.cpu_count()
    out["load_avg_start"] = round(os.getloadavg()[0], 2)
    peak = {"rss": 0.0, "threads": 0}
    sampling = True

    async def sample() -> None:
        while sampling:
            peak["rss"] = max(peak["rss"], rss_mb(pid))
            peak["threads"] = max(peak["threads"], threads_of(pid))
            await asyncio.sleep(0.25)

    sampler = asyncio.create_task(sample())
    out["rss_mb_idle"] = await settled_rss(pid, 10.0)
    out["threads_idle"] = threads_of(pid)

    log("alone: one student tab")
    cpu0 = cpu_s(pid)
    (alone,) = await join([ws_url(student_page)], ["alone"])
    await edit_phase([alone], args.edits, args.think, rng)
    await alone.close()
    a = summary([alone])
    out |= {
        "alone_p50_ms": a["p50"],
        "alone_p95_ms": a["p95"],
        "alone_server_p95_ms": a["server_p95"],
    }
    out["alone_server_cpu_ms_per_edit"] = 1000 * (cpu_s(pid) - cpu0) / max(1, a["edits"])
    out["alone_messages_per_edit"] = alone.messages / max(1, a["edits"])
    out["rss_mb_before"] = await settled_rss(pid, 20.0)
    out["threads_before"] = threads_of(pid)

    log(f"load: {args.clients} student tabs joining")
    t_join = time.perf_counter()
    students = await join(
        [ws_url(student_page) for _ in range(args.clients)], [f"s{i}" for i in range(args.clients)]
    )
    out["join_s"] = time.perf_counter() - t_join
    out["rss_mb_connected"] = rss_mb(pid)
    log(f"load: {args.clients} tabs editing")
    m0 = sum(t.messages for t in students)
    b0 = sum(t.bytes for t in students)
    cpu0, t0 = cpu_s(pid), time.perf_counter()
    await edit_phase(students, args.edits, args.think, rng)
    used = cpu_s(pid) - cpu0
    out["load_server_cpu_share"] = used / (time.perf_counter() - t0)
    out["server_cpu_ms_per_edit"] = 1000 * used / max(1, sum(len(t.latencies_ms) for t in students))
    s = summary([t for t in students if t.latencies_ms])
    out |= {
        "p50_edit_ms": s["p50"],
        "p95_edit_ms": s["p95"],
        "max_edit_ms": s["max"],
        "p95_edit_worst_client_ms": s["worst_tab_p95"],
        "server_p95_edit_ms": s["server_p95"],
        "edits_measured": s["edits"],
    }
    out["messages_per_edit"] = (sum(t.messages for t in students) - m0) / max(1, s["edits"])
    out["kb_per_edit"] = (sum(t.bytes for t in students) - b0) / 1024 / max(1, s["edits"])
    out["load_avg_load"] = round(os.getloadavg()[0], 2)

    log(f"follow: a teacher tab and {args.clients} followers")
    (teacher,) = await join([ws_url(teacher_page)], ["teacher"])
    cpu0, t0 = cpu_s(pid), time.perf_counter()
    f = await follow_phase(teacher, students, args.follow_edits, args.think)
    used = cpu_s(pid) - cpu0
    out["follow_server_cpu_share"] = used / (time.perf_counter() - t0)
    out |= {
        "p95_follow_ms": p(f.all_ms, 0.95),
        "p50_follow_ms": p(f.all_ms, 0.5),
        "max_follow_ms": max(f.all_ms, default=float("nan")),
        "p95_follow_each_ms": p(f.each_ms, 0.95),
        "follow_edits_measured": len(f.all_ms),
        "follow_missed": f.missed,
        "teacher_p95_ms": p(f.teacher_ms, 0.95),
        "server_cpu_ms_per_follow_edit": 1000 * used / max(1, len(f.teacher_ms)),
    }
    out["rss_mb_peak"] = peak["rss"]
    out["threads_peak"] = peak["threads"]

    everyone = [alone, *students, teacher]
    await asyncio.gather(*(t.close() for t in everyone))
    t_left = time.perf_counter()
    out["rss_mb_after"] = await settled_rss(pid, 60.0)
    out["settle_s"] = time.perf_counter() - t_left
    out["threads_after"] = threads_of(pid)
    sampling = False
    await sampler
    out["foreign_updates"] = sum(t.foreign for t in everyone)
    out["wrong_results"] = sum(t.wrong for t in everyone)
    out["unsolicited"] = sum(t.unsolicited for t in everyone)
    out["cross_talk"] = out["foreign_updates"] + out["wrong_results"] + out["unsolicited"]
    out["failures"] = [f"{t.name}: {t.error}" for t in everyone if t.error]
    out["load_avg_end"] = round(os.getloadavg()[0], 2)
    out["targets"] = {
        "p95_edit_ms<=300": out["p95_edit_ms"] <= GOAL_EDIT_MS,
        "p95_follow_ms<=500": out["p95_follow_ms"] <= GOAL_FOLLOW_MS,
        "cross_talk==0": out["cross_talk"] == 0,
        "rss_after-before<=20MB": out["rss_mb_after"] - out["rss_mb_before"] <= GOAL_RSS_MB,
    }
    return out


def report(o: dict[str, Any]) -> str:
    ok = {True: "met", False: "NOT met"}
    t = o["targets"]
    return "\n".join(
        [
            f"{o['clients']} student tabs, {o['edits']} edits each every {o['think_s']} s; "
            f"{o['cores']} cores, load average {o['load_avg_start']} at the start, "
            f"{o['load_avg_load']} under load",
            f"alone (1 tab):   edit → result p50 {o['alone_p50_ms']:.0f} ms, "
            f"p95 {o['alone_p95_ms']:.0f} ms (the baseline)",
            f"{o['clients']} tabs: edit → result p50 {o['p50_edit_ms']:.0f} ms, p95 "
            f"{o['p95_edit_ms']:.0f} ms (worst tab's p95 {o['p95_edit_worst_client_ms']:.0f} ms, "
            f"max {o['max_edit_ms']:.0f} ms) = {o['p95_edit_ms'] / o['alone_p95_ms']:.1f}× alone; "
            f"goal ≤ {GOAL_EDIT_MS:.0f} ms: {ok[t['p95_edit_ms<=300']]}",
            f"  {o['messages_per_edit']:.0f} messages, {o['kb_per_edit']:.0f} KB and "
            f"{o['server_cpu_ms_per_edit']:.0f} ms of server CPU per result (alone "
            f"{o['alone_server_cpu_ms_per_edit']:.0f} ms); the server had "
            f"{100 * o['load_server_cpu_share']:.0f}% of one core",
            f"teacher → all {o['clients']} followers: p50 {o['p50_follow_ms']:.0f} ms, p95 "
            f"{o['p95_follow_ms']:.0f} ms (each follower's p95 {o['p95_follow_each_ms']:.0f} ms; "
            f"the teacher's own p95 {o['teacher_p95_ms']:.0f} ms); goal ≤ {GOAL_FOLLOW_MS:.0f} "
            f"ms: {ok[t['p95_follow_ms<=500']]}",
            f"  {o['server_cpu_ms_per_follow_edit']:.0f} ms of server CPU per teacher's edit "
            f"(one recompute, {o['clients'] + 1} tabs drawing it)",
            f"server RSS: idle {o['rss_mb_idle']:.0f} MB, before {o['rss_mb_before']:.0f} MB, "
            f"peak {o['rss_mb_peak']:.0f} MB, after all left {o['rss_mb_after']:.0f} MB "
            f"({o['rss_mb_after'] - o['rss_mb_before']:+.0f} MB; goal ≤ {GOAL_RSS_MB:.0f}: "
            f"{ok[t['rss_after-before<=20MB']]}); threads {o['threads_before']} before, "
            f"{o['threads_peak']} peak, {o['threads_after']} after",
            f"cross-talk: {o['foreign_updates']} foreign updates, {o['wrong_results']} wrong "
            f"results, {o['unsolicited']} unsolicited ({ok[t['cross_talk==0']]})",
            f"failures: {len(o['failures'])}" + "".join(f"\n  {x}" for x in o["failures"]),
        ]
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--clients", type=int, default=30, help="student tabs (default 30)")
    ap.add_argument("--edits", type=int, default=10, help="edits per tab (default 10)")
    ap.add_argument("--follow-edits", type=int, default=10, help="teacher's edits (default 10)")
    ap.add_argument("--think", type=float, default=2.0, help="seconds between edits (default 2)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the tabs' start offsets")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    ap.add_argument(
        "--server-env",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an environment variable for the server only (e.g. PYTHONMALLOC=malloc)",
    )
    args = ap.parse_args()
    for name, low in (("clients", 1), ("edits", 1), ("follow_edits", 1)):
        if getattr(args, name) < low:
            ap.error(f"--{name.replace('_', '-')}: {getattr(args, name)}; allowed: {low} or more")
    if not 0.05 <= args.think <= 60:
        ap.error(f"--think: {args.think}; allowed: [0.05, 60] s")
    tmp = Path(tempfile.mkdtemp(prefix="bench-load-"))
    server_env = dict(item.split("=", 1) for item in args.server_env)
    proc, teacher, student, err = start_server(tmp / "library.sqlite", server_env)
    log(f"server pid {proc.pid}: teacher at {teacher.split(TEACHER_TOKEN)[0]}…")
    try:
        out = asyncio.run(run(args, proc.pid, teacher, student))
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(20)
        except subprocess.TimeoutExpired:
            proc.kill()
    out["server_errors"] = [line.rstrip() for line in err if "Traceback" in line or "ERROR" in line]
    print(json.dumps(out, indent=1) if args.json else report(out))
    return 0 if out["cross_talk"] == 0 and not out["failures"] else 1


if __name__ == "__main__":
    sys.exit(main())
