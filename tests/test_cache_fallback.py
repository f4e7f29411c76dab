"""Where the numba cache next to the package cannot be written (a read-only site-packages),
the compiled laws go to the user's cache folder and are loaded from there by the next process
(numba's user-wide cache locator, with the package's ``cache=True``)."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).parent.parent / "compressor_control"
RUN = ("from compressor_control import Actuator; "
       "print(Actuator(time_constant=0.1).derivative(0.5, 0.2))")


def read_only_python(site):
    """A command prefix that runs Python with ``site`` read-only: a read-only bind mount in
    a private mount namespace as root (root writes through permissions), else permissions."""
    if os.geteuid() != 0:
        for path in [site, *site.rglob("*")]:
            path.chmod(path.stat().st_mode & ~0o222)
        return [sys.executable]
    probe = subprocess.run(["unshare", "-m", "--propagation", "private", "true"],
                           capture_output=True)
    if probe.returncode != 0:
        pytest.skip("root without mount namespaces: no way to make a folder read-only")
    mount = f"mount --bind {site} {site} && mount -o remount,bind,ro {site} && exec \"$@\""
    return ["unshare", "-m", "--propagation", "private", "sh", "-c", mount, "sh",
            sys.executable]


def test_a_read_only_install_caches_in_the_user_folder(tmp_path):
    site = tmp_path / "site"
    shutil.copytree(PACKAGE, site / "compressor_control",
                    ignore=shutil.ignore_patterns("__pycache__"))
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(PYTHONPATH=str(site), HOME=str(tmp_path / "home"),
               XDG_CACHE_HOME=str(tmp_path / "cache"), NUMBA_DEBUG_CACHE="1")
    command = [*read_only_python(site), "-c", RUN]
    runs = [subprocess.run(command, capture_output=True, text=True, env=env, timeout=600,
                           cwd=tmp_path) for _ in range(2)]  # (not the source tree's folder)
    for run in runs:
        assert run.returncode == 0, run.stderr
        assert float(run.stdout.split()[-1]) == pytest.approx((0.5 - 0.2) / 0.1, rel=1e-12)
    cached = list((tmp_path / "cache").rglob("*.nbi"))
    assert any("actuators" in path.name for path in cached)
    assert not list(site.rglob("*.nbi"))  # nothing written into the install
    assert f"data saved to '{tmp_path / 'cache'}" in runs[0].stdout
    assert f"data loaded from '{tmp_path / 'cache'}" in runs[1].stdout


def test_a_change_to_any_compiled_layer_file_compiles_afresh(tmp_path):
    """numba checks a cache against its own function's file only; the package keys its
    caches by a fingerprint of every file compiled code can reach. Editing valves.py (not
    the actuator's file) makes the next process compile the actuator law afresh in a new
    folder, removes the earlier folder and the files numba wrote loose before the locator,
    and the process after loads from the new folder."""
    site = tmp_path / "site"
    package = site / "compressor_control"
    shutil.copytree(PACKAGE, package, ignore=shutil.ignore_patterns("__pycache__"))
    cache = package / "components" / "__pycache__"
    cache.mkdir()
    loose = cache / "actuators.old-1.py311.nbi"  # as numba wrote before the locator
    loose.write_bytes(b"stale")
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(PYTHONPATH=str(site), NUMBA_DEBUG_CACHE="1")

    def run():
        done = subprocess.run([sys.executable, "-c", RUN], capture_output=True, text=True,
                              env=env, timeout=600, cwd=tmp_path)
        assert done.returncode == 0, done.stderr
        assert float(done.stdout.split()[-1]) == pytest.approx(3.0, rel=1e-12)
        return done.stdout

    first = run()
    folders = sorted(p.name for p in cache.iterdir() if p.is_dir())
    assert len(folders) == 1 and folders[0].startswith("sources-")
    assert f"data saved to '{cache / folders[0]}" in first and not loose.exists()
    valves = package / "components" / "valves.py"
    valves.write_text(valves.read_text() + "\n# an edit\n")
    second = run()
    (after,) = [p.name for p in cache.iterdir() if p.is_dir()]
    assert after != folders[0] and f"data saved to '{cache / after}" in second
    assert f"data loaded from '{cache / after}" in run()
