"""The bus-load tool against frame lengths worked out by hand, and the protocol's budget."""

import json
import math

import pytest

from conftest import ROOT
from varimp_tools import busload

DBC = ROOT / "firmware" / "protocol" / "varimp.dbc"


def test_classic_frame_bits_by_hand():
    # 8 bytes: 47 fixed + 64 data + floor((34 + 64 - 1) / 4) = 24 stuff bits = 135 (field notes: 111..135)
    assert busload.classic_frame_bits(8) == 135
    assert busload.classic_frame_bits(0) == 47 + 8
    with pytest.raises(ValueError):
        busload.classic_frame_bits(9)


def test_fd_frame_bits_by_hand():
    # 64 bytes: nominal 17 + 4 stuff + 13 = 34; data 1 + 4 + 512 + (floor(533 / 4) - 4 = 129) + 4 + 21
    # + ceil(25 / 4) = 7 -> 678 bits; at 1 and 5 Mbit/s: 34 + 135.6 = 169.6 us
    assert busload.fd_frame_bits(64) == (34, 678)
    # 8 bytes: data 1 + 4 + 64 + (floor(85 / 4) - 4 = 17) + 4 + 17 + ceil(21 / 4) = 6 -> 113
    assert busload.fd_frame_bits(8) == (34, 113)
    with pytest.raises(ValueError):
        busload.fd_frame_bits(33)


def test_cycle_load_under_half_of_can_fd(tmp_path):
    out = tmp_path / "bus.json"
    assert busload.main([str(DBC), "--json", str(out)]) == 0
    r = json.loads(out.read_text())
    assert r["fd_load_percent"] < 50.0
    # the same traffic cannot run on one classic bus at 1 kHz
    assert r["classic_load_percent"] > 100.0
    # recompute the FD total from the per-message rows by hand
    total = 0.0
    for m in r["messages"]:
        if m["cycle_ms"]:
            nom, dat = busload.fd_frame_bits(m["bytes"]) if m["fd"] else (busload.classic_frame_bits(m["bytes"]), 0)
            total += (nom / 1e6 + dat / 5e6) * 1e6 / (m["cycle_ms"] * 1000) * 100
    assert math.isclose(total, r["fd_load_percent"], rel_tol=1e-12)
    names = {m["name"] for m in r["messages"] if m["cycle_ms"] == 1}
    assert {"JointState", "TorqueCommand", "FtWrench"} <= names
    # with authentication: a 24-byte AuthTag (89.6 us by hand: 17 + 4 + 13 nominal bits, 1 + 4 + 192 + 49 + 4 + 21
    # + 7 data bits) after each of the 3,200 periodic frames a second: 3,200 x 89.6 us = 28.672 % more
    assert busload.fd_frame_bits(24) == (34, 278)
    assert math.isclose(r["fd_load_with_auth_percent"] - r["fd_load_percent"], 28.672, rel_tol=1e-12)
    # the README's figures
    assert (round(r["fd_load_percent"], 1), round(r["classic_load_percent"], 1)) == (38.0, 208.8)
    assert round(r["fd_load_with_auth_percent"], 1) == 66.7


def test_limit_and_bad_file(tmp_path, capsys):
    assert busload.main([str(DBC), "--limit-percent", "10"]) == 1
    bad = tmp_path / "broken.dbc"
    bad.write_text("BO_ 1 X: 8 A\n SG_ nonsense")  # cantools takes it, but nothing in it is periodic
    assert busload.main([str(bad)]) == 2
    assert "broken.dbc" in capsys.readouterr().err
    garbage = tmp_path / "garbage.dbc"
    garbage.write_text("{{{ not a dbc")
    assert busload.main([str(garbage)]) == 2
    assert "garbage.dbc" in capsys.readouterr().err
