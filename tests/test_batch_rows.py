"""Batches keep their good rows (issue #23, items 5, 7 and 8).

A pose file's bad line is one ``invalid`` row naming its line, the good rows around it
analysed exactly as in a file without it; a sweep design that cannot be built is an
``invalid`` row, the first as any other; a cluster address that cannot be used is one
line and exit 2, quickly; a gate over no pose is bad input.

The independent check of the good rows is a second run over a clean file holding only
the good lines: their output rows must be the same, field for field.
"""

from __future__ import annotations

import csv
import io
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from typer.testing import CliRunner

from gcasing.cli import app
from gcasing.engine.cluster import ClusterError, parse_address
from gcasing.io.inputs import MAX_LINE_BYTES, MAX_POSE_FILE_BYTES

ROOT = Path(__file__).resolve().parent.parent
UPU = str(ROOT / "robots" / "3-upu.yaml")
runner = CliRunner()

GOOD = [b"0,0,0.35", b"0.01,0,0.35", b"0.02,0,0.34", b"0.03,0.01,0.35", b"0.04,0,0.35"]
# Line number -> (the bad line, a fragment of its reason). Each sits between good lines.
BAD = {
    3: (b"0,0,0.3\xff5", "not UTF-8 text (byte 8 of the line, 0xff)"),
    5: (b"0," + b"1" * (MAX_LINE_BYTES + 10) + b",0.35", "a line longer than 1024 KiB"),
    7: (b'0,"0,0.35', "not CSV: unexpected end of data"),  # a quote left open
    9: (b"0,0", "2 values for 3 columns"),
}


def run(*args: str) -> tuple[int, str, str]:
    """An in-process run; a gate or sweep may read the repository's robots (``--root``:
    its design files here are written in tmp_path, naming them by absolute path)."""
    rooted = ["--root", str(ROOT)] if args and args[0] in ("gate", "sweep") else []
    result = runner.invoke(app, [*args, *rooted])
    return result.exit_code, result.stdout, result.stderr


def mixed_file(path: Path) -> Path:
    """x,y,z then good and bad lines alternating: good lines 2, 4, 6, 8 and 10 (the last
    ends in CRLF), bad lines 3, 5, 7 and 9 (:data:`BAD`)."""
    lines = [b"x,y,z"]
    good = iter(GOOD)
    for number in range(2, 11):
        lines.append(BAD[number][0] if number in BAD else next(good))
    path.write_bytes(b"\n".join(lines[:-1]) + b"\n" + lines[-1] + b"\r\n")
    return path


def clean_file(path: Path, prefix: bytes = b"") -> Path:
    path.write_bytes(prefix + b"x,y,z\n" + b"\n".join(GOOD) + b"\n")
    return path


def csv_rows(text: str) -> list[dict[str, str]]:
    return list(csv.DictReader(io.StringIO(text)))


# --- pose files -------------------------------------------------------------------------


def test_a_pose_file_that_begins_with_a_bom_is_analysed(tmp_path: Path) -> None:
    bom = clean_file(tmp_path / "excel.csv", prefix=b"\xef\xbb\xbf")  # Excel "CSV UTF-8"
    plain = clean_file(tmp_path / "plain.csv")
    code, out, err = run("scan", UPU, "--poses", str(bom), "--format", "csv")
    assert (code, err) == (0, ""), err
    rows = csv_rows(out)
    assert [r["status"] for r in rows] == ["assembled"] * len(GOOD)
    assert rows == csv_rows(run("scan", UPU, "--poses", str(plain), "--format", "csv")[1])


def test_bad_lines_are_invalid_rows_naming_their_line_and_the_good_rows_stay(
    tmp_path: Path,
) -> None:
    mixed = mixed_file(tmp_path / "mixed.csv")
    out = tmp_path / "rows.csv"
    code, _, err = run("scan", UPU, "--poses", str(mixed), "--out", str(out))
    assert (code, err) == (1, ""), err  # an invalid row fails the scan
    rows = csv_rows(out.read_text(encoding="utf-8"))
    assert len(rows) == 9  # one row a line after the header, in file order
    for number, row in enumerate(rows, start=2):
        if number in BAD:
            assert (row["status"], row["kind"], row["x"]) == ("invalid", "invalid", "")
            assert row["message"].startswith(f"{mixed}:{number}: "), row["message"]
            assert BAD[number][1] in row["message"], row["message"]
            assert len(row["message"]) < 400  # the long line's content is not echoed
    good = [r for n, r in enumerate(rows, start=2) if n not in BAD]
    clean = tmp_path / "clean.csv"
    code, _, _ = run(
        "scan", UPU, "--poses", str(clean_file(tmp_path / "good.csv")), "--out", str(clean)
    )
    assert code == 0
    assert good == csv_rows(clean.read_text(encoding="utf-8"))


def test_check_and_gate_keep_the_good_rows_too(tmp_path: Path) -> None:
    mixed = mixed_file(tmp_path / "mixed.csv")
    clean = clean_file(tmp_path / "good.csv")
    code, out, _ = run("check", UPU, "--poses", str(mixed), "--format", "json")
    results = json.loads(out)["results"]
    assert code == 1 and len(results) == 9
    invalid = [r["message"] for r in results if r["status"] == "invalid"]
    assert [m.split(": ")[0] for m in invalid] == [f"{mixed}:{n}" for n in sorted(BAD)]
    _, out, _ = run("check", UPU, "--poses", str(clean), "--format", "json")
    assert [r for r in results if r["status"] != "invalid"] == json.loads(out)["results"]
    design = tmp_path / "gate.yaml"
    design.write_text(f"robot: {UPU}\nposes_file: mixed.csv\n", encoding="utf-8")
    code, out, _ = run("gate", str(design), "--format", "json")
    document = json.loads(out)
    assert code == 1  # a gate with an invalid row does not pass
    assert document["summary"]["poses"] == 9 and document["summary"]["invalid"] == 4


def test_the_size_limits_still_hold(tmp_path: Path) -> None:
    big = tmp_path / "big.csv"
    with big.open("wb") as f:  # sparse: larger than the limit without writing it
        f.write(b"x,y,z\n0,0,0.35\n")
        f.truncate(MAX_POSE_FILE_BYTES + 1)
    code, out, err = run("check", UPU, "--poses", str(big))
    assert (code, out) == (2, "")
    assert err == f"gcasing: {big}: larger than 256 MiB: not a pose file gcasing reads\n"


def test_a_bad_header_still_refuses_the_file(tmp_path: Path) -> None:
    poses = tmp_path / "p.csv"
    poses.write_bytes(b'x,"y\n0,0\n')
    code, _, err = run("check", UPU, "--poses", str(poses))
    assert code == 2 and err == f"gcasing: {poses}:1: not CSV: unexpected end of data\n"


# --- sweeps -----------------------------------------------------------------------------


def sweep(tmp_path: Path, name: str, a: list[float]) -> tuple[int, list[dict[str, str]]]:
    path = tmp_path / f"{name}.yaml"
    path.write_text(
        yaml.safe_dump(
            {"robot": UPU, "parameters": {"a": a}, "workspace": {"x": [0.0, 0.1, 3]}},
            sort_keys=False,
        ),
        encoding="utf-8",
    )
    out = tmp_path / f"{name}.csv"
    code, _, err = run("sweep", str(path), "--out", str(out), "--workers", "1")
    assert err == "", err
    return code, csv_rows(out.read_text(encoding="utf-8"))


def test_a_sweep_whose_first_design_cannot_be_built_keeps_the_others(tmp_path: Path) -> None:
    code, rows = sweep(tmp_path, "first-bad", [-0.1, 0.3, 3])  # a = -0.1, 0.1, 0.3
    assert code == 1
    assert [(r["design"], r["a"], r["status"]) for r in rows] == [
        ("0", "-0.1", "invalid"),
        ("1", "0.1", "evaluated"),
        ("2", "0.3", "evaluated"),
    ]
    assert rows[0]["passed"] == "false" and "length_scale" in rows[0]["message"]
    _, good = sweep(tmp_path, "good", [0.1, 0.3, 2])
    for row, same in zip(rows[1:], good, strict=True):
        assert {k: v for k, v in row.items() if k != "design"} == {
            k: v for k, v in same.items() if k != "design"
        }


# --- cluster addresses ------------------------------------------------------------------


@pytest.mark.parametrize(
    ("address", "scheme", "host", "port"),
    [
        ("tcp://127.0.0.1:8786", "tcp", "127.0.0.1", 8786),
        ("scheduler.example:1", "tcp", "scheduler.example", 1),
        ("TLS://[::1]:65535", "tls", "::1", 65535),
        ("inproc://192.0.2.2/77/1", "inproc", "192.0.2.2/77/1", None),
    ],
)
def test_cluster_addresses_that_are_read(
    address: str, scheme: str, host: str, port: int | None
) -> None:
    parsed = parse_address(address)
    assert (parsed.scheme, parsed.host, parsed.port) == (scheme, host, port)


@pytest.mark.parametrize(
    ("address", "problem"),
    [
        ("garbage", "(a host and a port)"),
        ("tls://", "(a host and a port)"),
        ("tcp://host:0", "the port '0' is not a number from 1 to 65535"),
        ("tcp://host:99999", "the port '99999' is not a number from 1 to 65535"),
        ("tcp://host:+1", "the port '+1' is not a number"),
        ("ws://host:1", "unknown protocol 'ws'"),
        ("tcp://bad_host!:1", "'bad_host!' is not a host name"),
        ("tcp://[::g]:1", "'[::g]' is not a host name"),
        ("tcp://a b:1", "without spaces"),
        ("tcp://\x1b[31m:1", "printable ASCII"),
        ("inproc://", "expected tcp://HOST:PORT"),
    ],
)
def test_bad_cluster_addresses_are_refused_before_connecting(address: str, problem: str) -> None:
    with pytest.raises(ClusterError, match=r"^--cluster ") as caught:
        parse_address(address)
    assert problem in str(caught.value) and "\x1b" not in str(caught.value)


def test_a_cluster_that_cannot_be_used_is_one_line_exit_2_and_quick(tmp_path: Path) -> None:
    """Each address in a process of its own (all at once), as GCASING_CLUSTER: exit 2,
    one line, no traceback at interpreter exit, well within the 10 s connect timeout
    (each process's start, Dask's import included, takes a few seconds)."""
    cases = {
        "garbage": "expected tcp://HOST:PORT",
        "tls://": "expected tcp://HOST:PORT",
        "tcp://127.0.0.1:1": "cannot connect to 127.0.0.1 (Connection refused)",
    }
    design = ROOT / "docs" / "examples" / "3-upu-sweep.yaml"
    begin = time.monotonic()
    started = {
        address: subprocess.Popen(
            [
                *(sys.executable, "-c", "from gcasing.cli import app; app()"),
                *("sweep", str(design), "--root", str(ROOT)),
            ],
            cwd=ROOT,
            env={**os.environ, "GCASING_CLUSTER": address},
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for address in cases
    }
    for address, process in started.items():
        out, err = process.communicate(timeout=60)
        assert (process.returncode, out) == (2, ""), (address, err)
        assert err.startswith(f"gcasing: --cluster {address}: "), err
        assert err.count("\n") == 1 and "Traceback" not in err, err
        assert cases[address] in err, err
    assert time.monotonic() - begin < 15.0  # was 20 s of waiting at exit, or a timeout


@pytest.mark.parametrize(
    ("address", "problem"),
    [
        ("tls://127.0.0.1:1", "tls:// needs the client's TLS files"),  # was a TypeError
        ("inproc://192.0.2.2/1/1", "no scheduler of this process"),
    ],
)
def test_a_cluster_without_what_it_needs_is_refused_before_connecting(
    tmp_path: Path, address: str, problem: str
) -> None:
    design = ROOT / "docs" / "examples" / "3-upu-sweep.yaml"
    code, out, err = run("sweep", str(design), "--cluster", address)
    assert (code, out) == (2, "")
    assert err.startswith(f"gcasing: --cluster {address}: {problem}") and err.count("\n") == 1


# --- a gate over no pose ----------------------------------------------------------------


@pytest.mark.parametrize(
    ("name", "content", "reason"),
    [
        ("header.csv", b"x,y,z\n", ":1: no poses after the header"),
        ("blank.csv", b"\xef\xbb\xbfx,y,z\n\n  \n\r\n", ":1: no poses after the header"),
        ("empty.csv", b"", ": empty pose file"),
        ("empty.yaml", b"[]\n", ": no poses: the list is empty"),
        ("listed.yaml", b"poses: []\n", ": no poses: the list is empty"),
    ],
)
def test_a_gate_over_no_pose_exits_2(
    tmp_path: Path, name: str, content: bytes, reason: str
) -> None:
    (tmp_path / name).write_bytes(content)
    design = tmp_path / "gate.yaml"
    design.write_text(f"robot: {UPU}\nposes_file: {name}\n", encoding="utf-8")
    code, out, err = run("gate", str(design))
    assert (code, out) == (2, "")
    assert err == f"gcasing: {tmp_path / name}{reason}\n"


def test_a_scan_and_a_check_over_no_pose_exit_2(tmp_path: Path) -> None:
    poses = tmp_path / "header.csv"
    poses.write_text("x,y,z\n", encoding="utf-8")
    for command in ("check", "scan"):
        code, out, err = run(command, UPU, "--poses", str(poses))
        assert (code, out, err) == (2, "", f"gcasing: {poses}:1: no poses after the header\n")


def test_a_gate_over_an_empty_grid_exits_2(tmp_path: Path) -> None:
    design = tmp_path / "gate.yaml"
    design.write_text(f"robot: {UPU}\nworkspace:\n  x: [0, 0.1, 0]\n", encoding="utf-8")
    code, out, err = run("gate", str(design))
    assert (code, out) == (2, "") and "workspace.x.2: a count is at least 1, got 0" in err
