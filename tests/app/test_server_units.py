"""The server's parts on their own: the auth file, the signed cache (a forged entry is refused and
never unpickled), owner-only permissions, diagnosis slots, abandoned jobs, the body limit in Flask and
the windows checked against the log before a diagnosis starts."""

from __future__ import annotations

import errno
import importlib.util
import os
import stat
import subprocess
import sys
import time
import types
from pathlib import Path

import diskcache
import pytest
from app_fakes import FakeCore, synthetic_frame
from drilldiag_app import create_app
from drilldiag_app.engine import BUNDLED_WELL, NO_MAPPING, Engine
from drilldiag_app.server import limits as limits_module
from drilldiag_app.server.auth import Credentials, hash_password, read_auth_file, session_name
from drilldiag_app.server.cachedir import private_dir, signing_key
from drilldiag_app.server.jobs import WatchedDiskcacheManager
from drilldiag_app.server.limits import DiagnosisSlots, ServerBusyError, ServerLimits
from drilldiag_app.server.serve import check_exposure, is_loopback
from drilldiag_app.server.signed_disk import SignedDisk, UnsignedEntryError, private_cache, signed_disk

from drilldiag.errors import CalibrationError, DrilldiagError
from drilldiag.pipeline.settings import DiagnoserSettings


class Planted:
    """A pickle that, when loaded, creates a file: proof that it was unpickled."""

    def __init__(self, marker) -> None:
        self.marker = marker

    def __reduce__(self):
        return (open, (str(self.marker), "w"))


def test_an_auth_file_gives_plain_and_hashed_users(tmp_path):
    path = tmp_path / "users"
    path.write_text(f"# team\nana:pa:ss\n\nbo:{hash_password('s3cret')}\n")
    credentials = read_auth_file(path)
    assert credentials.check("ana", "pa:ss") and credentials.check("bo", "s3cret")
    assert credentials.check("bo", "s3cret"), "a remembered login still checks"
    assert not credentials.check("ana", "pa") and not credentials.check("bo", "S3cret")
    assert not credentials.check("carl", "pa:ss")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("ana:x\nbo\n", "line 2: expected 'user:password'"),
        ("ana:x\n:nouser\n", "line 2: expected"),
        ("ana:\n", "line 1: expected"),
        ("a na:x\n", "line 1: the user name 'a na' has a space"),
        ("ana:scrypt:32768:8:1$salt\n", "line 1: a damaged password hash"),
        ("ana:x\nana:y\n", "line 2: user 'ana' is listed twice"),
        ("# nobody\n", "no 'user:password' line"),
    ],
)
def test_a_malformed_auth_file_names_file_and_line(tmp_path, text, message):
    path = tmp_path / "users"
    path.write_text(text)
    with pytest.raises(DrilldiagError, match=f"auth file {path}") as err:
        read_auth_file(path)
    assert message in str(err.value)


def test_the_session_is_the_authenticated_user_else_the_address():
    import base64

    token = base64.b64encode(b"ana:pw").decode()
    assert session_name({"Authorization": f"Basic {token}"}, "10.0.0.1") == "user:ana"
    assert session_name({}, "10.0.0.1") == "address:10.0.0.1"


def test_only_loopback_is_served_without_credentials():
    assert is_loopback("127.0.0.1") and is_loopback("::1") and is_loopback("localhost")
    assert not is_loopback("0.0.0.0") and not is_loopback("192.168.1.5") and not is_loopback("example")
    check_exposure("127.0.0.1", has_credentials=False, debug=True)
    check_exposure("0.0.0.0", has_credentials=True, debug=False)
    with pytest.raises(DrilldiagError, match="without credentials"):
        check_exposure("0.0.0.0", has_credentials=False, debug=False)
    with pytest.raises(DrilldiagError, match="--debug is refused"):
        check_exposure("10.1.2.3", has_credentials=True, debug=True)


def test_a_forged_cache_entry_is_refused_and_never_unpickled(tmp_path):
    cache = private_cache(tmp_path / "root", "results")
    cache.set("run:mine", {"events": [1, 2]})
    assert cache.get("run:mine") == {"events": [1, 2]}
    marker = tmp_path / "unpickled"
    # Another writer on the same folder without the key: a plain diskcache, inline and as a file.
    forger = diskcache.Cache(cache.directory)
    forger.set("run:small", Planted(marker))
    forger.set("run:large", [Planted(marker), b"x" * 100_000])
    forger.set(("tuple", "key"), 1)  # keys that are not str/bytes/numbers are pickled too
    for key in ("run:small", "run:large"):
        with pytest.raises(UnsignedEntryError, match="not signed with this installation's key"):
            cache.get(key)
    with pytest.raises(UnsignedEntryError):
        list(cache.iterkeys())
    assert not marker.exists(), "the forged pickle was loaded"
    # Signed with another installation's key (a copied folder) is refused the same way.
    other = private_cache(tmp_path / "other", "results")
    other.set("run:theirs", Planted(marker))
    ours = diskcache.Cache(other.directory, disk=signed_disk(signing_key(tmp_path / "root")))
    with pytest.raises(UnsignedEntryError):
        ours.get("run:theirs")
    assert not marker.exists()


def test_the_cache_folder_and_its_files_are_the_owners_only(tmp_path, sample_dir):
    root = tmp_path / "cache"
    app = create_app(sample_dir, root)
    engine = app.engine
    engine.add_upload("mine.csv", synthetic_frame(900.0).to_csv(index=False).encode())
    for path in [root, *root.rglob("*")]:
        mode = stat.S_IMODE(path.stat().st_mode)
        if path.is_dir():
            assert mode == 0o700, path
        elif path.name != "cache.db-shm":  # SQLite's shared-memory index holds no data
            assert mode & 0o077 == 0, (path, oct(mode))
    assert isinstance(engine.cache.disk, SignedDisk)
    assert isinstance(app._background_manager.handle.disk, SignedDisk), "Dash's jobs are signed too"


def test_a_signing_key_readable_by_others_is_refused(tmp_path):
    folder = private_dir(tmp_path / "c")
    assert signing_key(folder) == signing_key(folder)
    (folder / "signing.key").chmod(0o644)
    with pytest.raises(DrilldiagError, match="readable by other users"):
        signing_key(folder)


def test_diagnosis_slots_per_session_and_per_server(tmp_path):
    slots = DiagnosisSlots(tmp_path / "slots", per_server=2, per_session=1)
    with slots.hold("user:ana"):
        with (
            pytest.raises(ServerBusyError, match="You already have 1 diagnosis running"),
            slots.hold("user:ana"),
        ):
            pass
        with (
            slots.hold("user:bo"),
            pytest.raises(ServerBusyError, match="The server is busy: 2 diagnoses running"),
            slots.hold("user:carl"),
        ):
            pass
    with slots.hold("user:carl"):
        pass


def test_a_killed_job_frees_its_slot(tmp_path):
    """The lock dies with its process: a job killed outright (as Dash cancels) leaks no slot."""
    slots = DiagnosisSlots(tmp_path / "slots", per_server=1, per_session=1)
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path; from drilldiag_app.server.limits import "
            "DiagnosisSlots\nwith DiagnosisSlots(Path(sys.argv[1]), 1, 1).hold('x'):\n"
            "    print('held', flush=True); time.sleep(600)",
            str(tmp_path / "slots"),
        ],
        stdout=subprocess.PIPE,
    )
    try:
        assert holder.stdout.readline().strip() == b"held"
        with pytest.raises(ServerBusyError, match="server is busy"), slots.hold("y"):
            pass
    finally:
        holder.kill()
        holder.wait()
    with slots.hold("y"):
        pass


def test_a_job_nobody_polls_is_abandoned(tmp_path):
    manager = WatchedDiskcacheManager(private_cache(tmp_path, "jobs"), abandoned_after_s=3600)
    pid = manager.call_job_fn("result-key", lambda *a, **k: time.sleep(600), (), {})
    try:
        start = time.monotonic()
        assert manager.abandoned(start) == []
        assert manager.abandoned(start + 3601) == [pid]
        manager.get_result("result-key", None)  # the page polls
        assert manager.abandoned(time.monotonic() + 3599) == []
    finally:
        manager.terminate_job(pid)
    assert manager.abandoned(time.monotonic() + 7200) == [], "a finished job is forgotten"
    assert manager._jobs == {}


def test_a_declared_body_over_the_limit_is_refused_before_it_is_read(sample_dir, tmp_path):
    limits = ServerLimits(max_upload_mb=1)
    app = create_app(sample_dir, tmp_path / "cache", limits=limits)
    client = app.server.test_client()
    body = b'{"x": "' + b"a" * limits.max_body_bytes + b'"}'
    reply = client.post("/_dash-update-component", data=body, content_type="application/json")
    assert reply.status_code == 413 and "The upload is too large" in reply.get_data(as_text=True)
    assert reply.headers["X-Content-Type-Options"] == "nosniff"
    assert limits.max_body_bytes == (4 * 1024 * 1024 + 2) // 3 + 1024 * 1024


def test_large_bodies_are_read_one_at_a_time(sample_dir, tmp_path, monkeypatch):
    from drilldiag_app.server import limits as limits_module

    app = create_app(sample_dir, tmp_path / "cache")
    client = app.server.test_client()
    body = b'{"x": "' + b"a" * (2 * 1024 * 1024) + b'"}'
    for _ in range(2):  # each releases its turn: the second is not kept waiting
        assert (
            client.post("/_dash-update-component", data=body, content_type="application/json").status_code
            != 503
        )
    monkeypatch.setattr(limits_module, "LARGE_BODY_WAIT_S", 0.0)
    reading = app.server.extensions[limits_module.LARGE_BODIES]
    assert reading.acquire(timeout=0)  # as if another upload were being read
    try:
        reply = client.post("/_dash-update-component", data=body, content_type="application/json")
        assert reply.status_code == 503 and "another large upload" in reply.get_data(as_text=True)
        small = client.post("/_dash-update-component", data=b"{}", content_type="application/json")
        assert small.status_code != 503, "small requests never wait"
    finally:
        reading.release()


def test_windows_longer_than_the_calibration_interval_are_refused_before_the_run(sample_dir, tmp_path):
    from app_fakes import FakeCore

    core = FakeCore()
    engine = Engine(sample_dir, tmp_path / "cache", core=core)
    too_long = DiagnoserSettings(window_detection=2000)  # 200 s at 10 Hz, in 150 s of H0
    with pytest.raises(CalibrationError, match="'window_detection' = 2000 samples"):
        engine.run("loss_demo", (0.0, 150.0), too_long)
    assert core.diagnoses == 0


def test_the_upload_limit_reaches_the_upload_component(sample_dir, tmp_path):
    app = create_app(sample_dir, tmp_path / "cache", limits=ServerLimits(max_upload_mb=5))
    layout = app.layout()
    upload = next(c for c in _walk(layout) if getattr(c, "id", None) == "upload")
    assert upload.max_size == 5 * 1024 * 1024
    assert "up to 5 MB" in str(upload.children)


def _walk(component):
    yield component
    children = getattr(component, "children", None)
    for child in children if isinstance(children, list) else [children]:
        if hasattr(child, "to_plotly_json"):
            yield from _walk(child)


def test_server_limits_are_checked():
    with pytest.raises(DrilldiagError, match="--max-upload-mb must be positive"):
        ServerLimits(max_upload_mb=0)
    with pytest.raises(DrilldiagError, match="diagnoses_per_server must be at least 1"):
        ServerLimits(diagnoses_per_server=0)


def test_credentials_are_never_in_their_repr():
    assert "secret" not in repr(Credentials({"ana": "secret"}))


def test_a_second_diagnosis_of_the_same_user_is_told_busy(sample_dir, tmp_path):
    """Through Dash's endpoint and its background process: the second run, while the first still
    runs, says the user's limit in the run status instead of waiting."""
    from app_fakes import FakeCore
    from http_dashboard import run_diagnosis_body

    app = create_app(sample_dir, tmp_path / "cache", core=FakeCore(delay_s=600))
    client = app.server.test_client()
    manager = app._background_manager

    def run_body(start_s: float) -> dict:
        return run_diagnosis_body(app, "loss_demo", start_s, 600.0)

    try:
        assert client.post("/_dash-update-component", json=run_body(0.0)).status_code == 200
        first = next(iter(manager._jobs))
        _wait_until(lambda: (tmp_path / "cache" / "slots").is_dir() and _holds_a_slot(tmp_path, first))
        handles = client.post("/_dash-update-component", json=run_body(10.0)).get_json()
        poll = f"/_dash-update-component?cacheKey={handles['cacheKey']}&job={handles['job']}"
        status = _wait_until(
            lambda: (client.post(poll, json=run_body(10.0)).get_json() or {}).get("response")
        )
        assert status["run-status"]["children"].startswith("You already have 1 diagnosis running")
        assert status["run-status"]["className"] == "message error"
    finally:
        for pid in list(manager._jobs):
            manager.terminate_job(pid)


def test_a_diagnosis_whose_page_is_gone_is_stopped(sample_dir, tmp_path):
    """Started through Dash's endpoint and never polled again (the page was closed): the watchdog
    ends its process."""
    from app_fakes import FakeCore
    from http_dashboard import run_diagnosis_body

    limits = ServerLimits(abandoned_after_s=1)
    app = create_app(sample_dir, tmp_path / "cache", core=FakeCore(delay_s=600), limits=limits)
    manager = app._background_manager
    body = run_diagnosis_body(app, "loss_demo", 0.0, 600.0)
    assert app.server.test_client().post("/_dash-update-component", json=body).status_code == 200
    pid = next(iter(manager._jobs))
    try:
        _wait_until(lambda: not manager.job_running(pid))
    finally:
        manager.terminate_job(pid)


def _holds_a_slot(tmp_path, pid: int) -> bool:
    """The job has opened a lock file of the slots folder (it is inside its diagnosis)."""
    import psutil

    folder = str(tmp_path / "cache" / "slots")
    try:
        return any(f.path.startswith(folder) for f in psutil.Process(pid).open_files())
    except psutil.NoSuchProcess:
        return False


def _wait_until(predicate, attempts: int = 300):
    for _ in range(attempts):
        if value := predicate():
            return value
        time.sleep(0.1)
    raise AssertionError("the condition never held")


def test_the_slots_work_where_fcntl_is_missing(tmp_path, monkeypatch):
    """Without fcntl (Windows) the slots lock the slot file's first byte with msvcrt.locking; here a
    stand-in with its semantics (a byte locked by another holder raises OSError) replaces msvcrt, and
    a copy of the module is loaded with fcntl missing."""
    held = set()

    def locking(fd, mode, nbytes):
        key = os.fstat(fd).st_ino
        if mode == msvcrt.LK_UNLCK:
            held.remove(key)
        elif key in held:
            raise OSError(errno.EACCES, "locked")
        else:
            held.add(key)

    msvcrt = types.SimpleNamespace(LK_NBLCK=2, LK_UNLCK=0, locking=locking)
    monkeypatch.setitem(sys.modules, "fcntl", None)  # import fcntl now raises ImportError
    monkeypatch.setitem(sys.modules, "msvcrt", msvcrt)
    path = Path(limits_module.__file__)
    spec = importlib.util.spec_from_file_location("drilldiag_app.server.limits_without_fcntl", path)
    module = importlib.util.module_from_spec(spec)
    monkeypatch.setitem(sys.modules, spec.name, module)  # its dataclasses look themselves up there
    spec.loader.exec_module(module)
    assert module.fcntl is None
    slots = module.DiagnosisSlots(tmp_path / "slots", per_server=1, per_session=1)
    with slots.hold("user:ana"):
        assert len(held) == 2  # the session's slot and the server's
        with pytest.raises(module.ServerBusyError, match="server is busy"), slots.hold("user:bo"):
            pass
    assert not held
    with slots.hold("user:bo"):
        pass


def test_a_diagnosis_job_runs_in_a_clean_child_that_is_no_fork_of_the_server(sample_dir, tmp_path):
    import psutil
    from drilldiag_app.server.jobs import START_METHOD, ChildJob

    app = create_app(sample_dir, tmp_path / "cache", core=FakeCore())
    manager = app._background_manager
    (job,) = [fn for fn in manager.func_registry.values() if isinstance(fn, ChildJob)]
    inputs = {"clicked": 1, "log_id": "loss_demo", "start": 0, "end": 600, "well": BUNDLED_WELL}
    s = DiagnoserSettings()
    inputs |= {
        "mapping": NO_MAPPING,
        "settings": {
            "window_detection": s.window_detection,
            "window_localization": s.window_localization,
            "p_fa_detection": s.p_fa_detection,
            "p_fa_localization": s.p_fa_localization,
            "detector": s.detector,
            "isolation": s.isolation,
        },
    }
    pid = manager.call_job_fn("result-key", job, inputs, {"headers": {}, "remote": "127.0.0.1"})
    try:
        if START_METHOD == "forkserver":
            assert psutil.Process(pid).ppid() != os.getpid(), "started by the fork server, not forked here"
        deadline = time.monotonic() + 60
        while (result := manager.get_result("result-key", None)) is manager.UNDEFINED:
            assert time.monotonic() < deadline, "the job gave no result within 60 s"
            time.sleep(0.1)
    finally:
        manager.terminate_job(pid)
    assert result["status"].startswith("Diagnosis ready"), result
    # The child wrote the run to the disk cache that this process reads.
    assert app.engine.result(result["run"]["key"]).log_id == "loss_demo"
    # The fork server reaped the ended job: its pid is no process of ours any more, and asking or
    # stopping it (as Dash does with every result) neither fails nor signals whoever has that pid now.
    deadline = time.monotonic() + 30
    while manager._started[pid].is_running():
        assert time.monotonic() < deadline, "the job's process did not end"
        time.sleep(0.05)
    assert manager.job_running(pid) is False
    manager.terminate_job(pid)
