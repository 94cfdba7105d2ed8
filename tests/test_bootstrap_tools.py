"""``scripts/ldraw_tools.sh`` (called by the bootstrap): the apt sources gain the 'non-free'
component in both formats, the packages are installed only when missing, and a failing apt
(no network) warns without failing. Run on copies and fakes: the machine is never touched."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

from tests.conftest import REPO

SCRIPT = REPO / "scripts" / "ldraw_tools.sh"

DEB822 = """Types: deb
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: http://deb.debian.org/debian-security
Suites: bookworm-security
Components: main contrib non-free
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: https://example.org/apt
Suites: stable
Components: main
"""

CLASSIC = """# deb cdrom:[Debian]/ bookworm main
deb http://deb.debian.org/debian bookworm main contrib
deb-src http://deb.debian.org/debian bookworm main
deb http://security.debian.org/debian-security bookworm-security main non-free
deb [arch=amd64] https://example.org/apt stable main
"""


def _run(*args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(SCRIPT), *args], capture_output=True, text=True, timeout=60,
                          env={**os.environ, **(env or {})})


def test_non_free_is_added_to_the_debian_stanzas_of_a_deb822_file_once(tmp_path):
    f = tmp_path / "debian.sources"
    f.write_text(DEB822)
    f.chmod(0o644)
    assert _run("add-non-free", str(f)).stdout.strip() == "changed"
    stanzas = f.read_text().split("\n\n")
    assert "Components: main non-free\n" in stanzas[0] + "\n"
    assert "Components: main contrib non-free" in stanzas[1]  # had it already
    assert "Components: main\n" in stanzas[2] + "\n"  # not a Debian archive
    assert oct(f.stat().st_mode & 0o777) == "0o644"
    assert _run("add-non-free", str(f)).stdout.strip() == "unchanged"


def test_non_free_is_added_to_the_debian_lines_of_a_classic_sources_list_once(tmp_path):
    f = tmp_path / "sources.list"
    f.write_text(CLASSIC)
    assert _run("add-non-free", str(f)).stdout.strip() == "changed"
    lines = f.read_text().splitlines()
    assert lines[0] == "# deb cdrom:[Debian]/ bookworm main"  # a comment stays
    assert lines[1] == "deb http://deb.debian.org/debian bookworm main contrib non-free"
    assert lines[2] == "deb-src http://deb.debian.org/debian bookworm main non-free"
    assert lines[3].endswith("main non-free") and lines[3].count("non-free") == 1
    assert lines[4] == "deb [arch=amd64] https://example.org/apt stable main"
    assert _run("add-non-free", str(f)).stdout.strip() == "unchanged"


def _fakes(tmp_path: Path, *, installed: bool, apt_fails: bool) -> dict:
    log = tmp_path / "apt.log"
    dpkg = tmp_path / "dpkg-query"
    status = "install ok installed" if installed else "unknown ok not-installed"
    dpkg.write_text(f"#!/bin/sh\nprintf '{status}'\n")
    apt = tmp_path / "apt-get"
    apt.write_text(f"#!/bin/sh\necho \"$@\" >> {log}\n" + ("exit 100\n" if apt_fails else "exit 0\n"))
    for p in (dpkg, apt):
        p.chmod(0o755)
    etc = tmp_path / "etc"
    (etc / "sources.list.d").mkdir(parents=True)
    (etc / "sources.list.d" / "debian.sources").write_text(DEB822)
    osr = tmp_path / "os-release"
    osr.write_text("PRETTY_NAME=\"Debian GNU/Linux 12\"\nID=debian\n")
    return {"AC_DPKG_QUERY": str(dpkg), "AC_APT_GET": str(apt), "AC_APT_ETC": str(etc), "AC_AS_ROOT": "1",
            "AC_OS_RELEASE": str(osr)}


def test_missing_packages_are_installed_after_non_free_is_added(tmp_path):
    env = _fakes(tmp_path, installed=False, apt_fails=False)
    proc = _run(env=env)
    assert proc.returncode == 0, proc.stderr
    calls = (tmp_path / "apt.log").read_text().splitlines()
    assert calls[0].endswith("update -qq")
    assert "install -y -qq --no-install-recommends ldraw-parts leocad xvfb libgl1-mesa-dri xauth" in calls[1]
    assert "Components: main non-free" in (tmp_path / "etc" / "sources.list.d" / "debian.sources").read_text()


def test_installed_packages_make_it_a_no_op(tmp_path):
    env = _fakes(tmp_path, installed=True, apt_fails=False)
    proc = _run(env=env)
    assert proc.returncode == 0 and not (tmp_path / "apt.log").exists() and proc.stderr == ""
    assert "non-free" not in (tmp_path / "etc" / "sources.list.d" / "debian.sources").read_text().split("\n\n")[0]


def test_apt_without_network_warns_and_does_not_fail(tmp_path):
    env = _fakes(tmp_path, installed=False, apt_fails=True)
    proc = _run(env=env)
    assert proc.returncode == 0
    assert "warning: apt-get update failed" in proc.stderr and "skip" in proc.stderr


def test_bootstrap_calls_it_without_letting_it_fail():
    text = (REPO / "scripts" / "bootstrap.sh").read_text()
    assert "bash scripts/ldraw_tools.sh || true" in text
    assert subprocess.run(["bash", "-n", str(SCRIPT)], capture_output=True).returncode == 0
